"""Physics of the UCI toolkit: FE substructures, Craig–Bampton / CB-UCI reduction,
component dynamic stiffness D(ω) and internal loads T(ω) (Lindberg 2013, Eq 4.1–4.10, 5.1).

Nothing in this package knows about FMI; ``fmus/`` wraps it and ``orchestrator/`` drives it.
Conventions: SI units, interface DOF order [ux, uy, uz, rx, ry, rz], time dependence e^{+iωt},
frequencies in Hz at every API boundary.
"""
from .errors import InputError, InterfaceError, ModelError, UCIError  # noqa: F401
from .materials import Material  # noqa: F401
