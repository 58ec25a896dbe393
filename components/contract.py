"""The component contract: what every substructure model gives the coupling engine.

A **component** is a substructure seen through its coupling interfaces. Each interface is an
undeformed coupling interface (UCI, thesis §4.2): it moves as a rigid body with six DOFs
[ux, uy, uz, rx, ry, rz] about its reference point, in its own axes. For frequencies in Hz a
component returns the interface dynamic stiffness D(ω), (n_f, n, n) complex, and the internal
loads T(ω), (n_f, n) complex, such that

    F = D U + T                                                   (thesis Eq 5.1)

is the force the surroundings apply to the component at its interfaces for interface motion U.
SI units, time dependence e^{+iωt}, D = Dᵀ (reciprocity) and Im D ⪰ 0 for ω > 0 (passivity).

Every kind implements :class:`Component` exactly — Craig–Bampton / CB-UCI reductions and partner
matrices (:class:`components.reduction.ReducedModel`), the rubber bushing, tables and measured
FRFs, FMU proxies — so the coupling engine, the FMU slave and the studies never ask a component
what it is.

Examples
--------
>>> import numpy as np
>>> from components.parts import tyre
>>> c = tyre.make({}, "tyre")
>>> isinstance(c, Component), [i.name for i in c.interfaces], c.n_dofs, c.load_cases
(True, ['rim'], 6, ('fx', 'fy', 'fz'))
>>> D, T = c.dynamic_stiffness([10.0, 20.0], "fy")
>>> D.shape, T.shape
((2, 6, 6), (2, 6))
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from .errors import InputError
from .values import axes_matrix, numbers

DOF_NAMES = ("ux", "uy", "uz", "rx", "ry", "rz")
#: names that become file names (components, loads, targets): portable, and no path can leave an output folder
NAME_RE = re.compile(r"[A-Za-z][A-Za-z0-9_-]{0,63}")
NAME_RULE = "a letter, then up to 63 letters, digits, '_' or '-'"
DOF_UNITS = ("m", "m", "m", "rad", "rad", "rad")
FORCE_UNITS = ("N", "N", "N", "N·m", "N·m", "N·m")


@dataclass
class Interface:
    """One coupling interface of a component, as the coupling engine sees it.

    Attributes
    ----------
    name : interface name, unique within the component
    ref_point : (3,) reference point [m] in the component frame
    axes : (3, 3) rotation whose columns are the interface's local x, y, z axes in the component
        frame (identity: component axes)
    kind : ``"uci"`` (six rigid DOFs) or ``"nodal"`` (three DOFs per node: classic Craig–Bampton)
    start, size : the interface's rows in the component's interface DOFs
    coords : (n_nodes, 3) node coordinates of a nodal interface (None for a UCI)
    """

    name: str
    ref_point: np.ndarray
    axes: np.ndarray = field(default_factory=lambda: np.eye(3))
    kind: str = "uci"
    start: int = 0
    size: int = 6
    coords: np.ndarray | None = None

    def __post_init__(self):
        where = f"interface {self.name!r}"
        self.ref_point = numbers(self.ref_point, 3, f"{where}: ref_point")
        self.axes = axes_matrix(self.axes, f"{where}: axes")  # orthonormal, right-handed: a rotation

    @property
    def slice(self) -> slice:
        return slice(self.start, self.start + self.size)


def uci_interfaces(metadata) -> list[Interface]:
    """UCIs from metadata ``[{"name", "ref_point", "axes" (optional)}, ...]``, six DOFs each, in order."""
    return [Interface(str(m["name"]), m["ref_point"], m.get("axes", np.eye(3)), "uci", 6 * k, 6)
            for k, m in enumerate(metadata)]


def check_interface_metadata(metadata, where: str) -> list[dict]:
    """Interface metadata from a file — a list of ``{"name", "ref_point", "axes" (optional)}`` objects with
    unique names — or an InputError naming ``where`` and what is wrong (the values are checked again when
    the interfaces are made)."""
    if not isinstance(metadata, list) or not metadata:
        raise InputError(f"{where} = {metadata!r}: expected a list of interfaces [{{name, ref_point, axes}}, …]")
    for k, m in enumerate(metadata):
        if not isinstance(m, dict) or not isinstance(m.get("name"), str) or "ref_point" not in m \
                or set(m) - {"name", "ref_point", "axes"}:
            raise InputError(f"{where}: interface {k + 1} = {m!r}: expected {{name (text), ref_point, axes (optional)}}")
    names = [m["name"] for m in metadata]
    if len(set(names)) != len(names):
        raise InputError(f"{where}: interface names {names} repeat")
    return metadata


def interface_metadata(interfaces) -> list[dict]:
    """The inverse of :func:`uci_interfaces`: plain (JSON-able) name, reference point and axes."""
    return [{"name": i.name, "ref_point": i.ref_point.tolist(), "axes": i.axes.tolist()} for i in interfaces]


def check_load_case(component, load) -> None:
    """Refuse a load case the component does not have (``None``: no internal load, T = 0)."""
    if load is not None and load not in component.load_cases:
        raise InputError(f"component {component.name!r} has no load case {load!r} "
                         f"(it has {', '.join(component.load_cases) or 'none'})")


@runtime_checkable
class Component(Protocol):
    """A substructure as the coupling engine, the FMU slave and the studies see it.

    Attributes
    ----------
    name : str
    interfaces : list of :class:`Interface`, in the order of the interface DOFs
    n_dofs : int — number of interface DOFs (6 per UCI)
    load_cases : tuple of str — the internal load cases T(ω) can be asked for
    """

    name: str
    interfaces: list[Interface]

    @property
    def n_dofs(self) -> int: ...

    @property
    def load_cases(self) -> tuple[str, ...]: ...

    def dynamic_stiffness(self, f_hz, load: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """D (n_f, n_dofs, n_dofs) and T (n_f, n_dofs) at frequencies ``f_hz`` [Hz] (Eq 5.1); T of the
        internal load case ``load`` (None: T = 0; an unknown name is an :class:`InputError`)."""

    def reference_stiffness(self) -> np.ndarray:
        """(n_dofs,) ≥ 0: each interface DOF's stiffness magnitude [N/m, N·m/rad] where D itself may
        vanish (a free body at 0 Hz), the scale against which the coupling engine judges an assembly
        singular; zeros where the component cannot tell (tables, FMUs)."""

    def tunable_parameters(self) -> dict[str, float]:
        """Parameters :meth:`set_parameters` accepts, with their current values."""

    def set_parameters(self, values: dict[str, float]) -> None:
        """Change tunable parameters; an unknown name or a bad value is an :class:`InputError`."""

    def close(self) -> None:
        """Release what the component holds (worker processes, FMU instances); a no-op in-process."""



# -- optional capabilities: declared here, asked with isinstance (never a hasattr probe) -------------------

@runtime_checkable
class HasValidity(Protocol):
    """A component that declares the frequency range its D(ω) is valid over (a reduction's truncation, a
    reduced bushing's validated range, an FMU's frequency_min/max)."""

    @property
    def valid_range_hz(self) -> tuple[float, float]: ...


@runtime_checkable
class HasOutputs(Protocol):
    """A component that keeps linear outputs y = O q of its motion through the reduction (a body's cabin
    pressures): ``outputs`` {name: O}, and their FRFs per unit interface motion."""

    outputs: dict

    def output_frf(self, f_hz, output: str) -> np.ndarray: ...


@runtime_checkable
class HasVariants(Protocol):
    """A component that evaluates many parameter variants on fixed lines faster once prepared (a reduced
    bushing's rubber: diagonalised once per line)."""

    def prepare_variants(self, f_hz) -> None: ...

    def end_variants(self) -> None: ...


@runtime_checkable
class HasBatchedVariants(HasVariants, Protocol):
    """A component that gives D (n_variants, n_f, n, n) of many parameter sets in one call, leaving its own
    parameters alone (a reduced bushing's rubbers in a Monte Carlo batch), with data that need no
    reciprocity or passivity check per variant (proven by construction)."""

    def variant_stiffness(self, variants: list[dict], f_hz) -> np.ndarray: ...


@runtime_checkable
class Recoverable(Protocol):
    """A reduced component whose inner motion can be recovered from its interface motion (Eq 4.8)."""

    def recover(self, f_hz: float, q_b: np.ndarray, load: str | None = None) -> np.ndarray: ...


@runtime_checkable
class Tabulated(Protocol):
    """A component given on frequency lines of its own (a D(ω) table): ``f_table`` [Hz]."""

    f_table: np.ndarray


def valid_range(component) -> tuple[float, float]:
    """The range [Hz] ``component`` declares itself valid over; (0, ∞) when it declares none."""
    if isinstance(component, HasValidity):
        lo, hi = component.valid_range_hz
        return float(lo), float(hi)
    return 0.0, float("inf")


def outputs_of(component) -> dict:
    """The outputs a component keeps ({} for one without)."""
    return component.outputs if isinstance(component, HasOutputs) else {}

# -- names of complex interface quantities: FMU variables and table columns share them -----------------

def complex_names(symbol: str, n: int, matrix: bool) -> tuple[list[str], list[str]]:
    """Names of the real and imaginary parts of an n × n matrix (``D_re[i,j]``, ``D_im[i,j]``) or an
    n-vector (``T_re[i]`` …), 1-based, row-major: the one naming of FMU variables and table columns."""
    idx = [f"{i + 1},{j + 1}" for i in range(n) for j in range(n)] if matrix else [f"{i + 1}" for i in range(n)]
    return [f"{symbol}_re[{k}]" for k in idx], [f"{symbol}_im[{k}]" for k in idx]
