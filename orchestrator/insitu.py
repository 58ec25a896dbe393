"""A system as a test rig for component-based TPA (docs/tpa.md): interface DOFs by name, a source's blocked
forces, receptances at indicator DOFs, the response to unit forces, and the system driven by given blocked
forces. The linear algebra is :meth:`components.coupling.Coupling.unit_response` and
:meth:`~components.coupling.Coupling.solve`; the identification itself is
:func:`components.tpa.identify_blocked_forces`.
"""
from __future__ import annotations

import numpy as np

from components.contract import DOF_NAMES
from components.coupling import Response
from components.errors import InputError


def _component(system, name: str, what: str):
    if name not in system.components:
        raise InputError(f"{what} {name!r} is not a component of {system.spec.name!r} "
                         f"({', '.join(system.components)})")
    return system.components[name]


def dofs(system, ref: str) -> np.ndarray:
    """Global DOF indices of ``COMPONENT.INTERFACE`` (its six DOFs) or ``COMPONENT.INTERFACE.DOF`` (one of
    ux, uy, uz, rx, ry, rz), global axes."""
    comp_name, _, rest = str(ref).partition(".")
    iface, _, dof = rest.partition(".")
    comp = _component(system, comp_name, "indicator component")
    match = [i for i in comp.interfaces if i.name == iface]
    if not match:
        raise InputError(f"indicator {ref!r}: {comp_name!r} has no interface {iface!r} "
                         f"({', '.join(i.name for i in comp.interfaces)})")
    if dof and dof not in DOF_NAMES:
        raise InputError(f"indicator {ref!r}: DOF {dof!r} is not one of {', '.join(DOF_NAMES)}")
    i = match[0]
    idx = system.coupling_now().maps[comp_name][i.start:i.start + i.size]
    return idx[[DOF_NAMES.index(dof)]] if dof else idx


def blocked_forces(system, source: str) -> np.ndarray:
    """F_bl (n_f, nb, n_loads) of component ``source`` at its interfaces, global axes: the force its operation
    puts on rigidly held interfaces, −T′ (Eq 5.1 at U = 0) — a property of the source alone."""
    _component(system, source, "source")
    return -system.parts(system.coupling_now())[source][1]


def receptance(system, source: str, indicators) -> np.ndarray:
    """Y (n_f, m, nb): the assembled system's response at the indicator DOFs (``COMPONENT.INTERFACE`` names,
    six DOFs each) to unit forces at ``source``'s interface DOFs, global axes."""
    _component(system, source, "source")
    rows = np.concatenate([dofs(system, r) for r in indicators])
    coupling = system.coupling_now()
    return coupling.unit_response(system.parts(coupling), coupling.maps[source], system.f_hz)[:, rows, :]


def unit_force_response(system, point: str):
    """The system under a unit force (or moment) at each DOF of ``point`` (``COMPONENT.INTERFACE`` or one DOF
    of it), one "load" per DOF, no other load: (result, the DOFs' global indices). Its target pressures are
    the system's own p/F, its ``U`` at those DOFs the driving-point receptance."""
    coupling = system.coupling_now()
    idx = dofs(system, point)
    parts = {n: (D, np.zeros(D.shape[:2] + (len(idx),), complex)) for n, (D, _) in system.parts(coupling).items()}
    U = coupling.unit_response(parts, idx, system.f_hz)
    names = [f"{point}.{DOF_NAMES[k % 6]}" if point.count(".") == 1 else point for k in range(len(idx))]
    return system.result(coupling, Response(coupling, system.f_hz, names, U, parts)), idx


def evaluate_blocked(system, source: str, F_bl):
    """The system driven by blocked forces ``F_bl`` (n_f, nb, n_loads; global axes) at ``source``'s
    interfaces in place of the source's own load: U = Y F_bl. With F_bl = :func:`blocked_forces` this is
    ``system.evaluate()``; with a receiver side changed (another body, turned bushings) it is the source's
    response there — the reason blocked forces exist."""
    coupling = system.coupling_now()
    parts = dict(system.parts(coupling))
    D, T = parts[source]
    F_bl = np.asarray(F_bl, complex)
    if F_bl.shape != T.shape:
        raise InputError(f"blocked forces of {source!r}: shape {F_bl.shape}, expected {T.shape} (lines, "
                         "interface DOFs, loads)")
    parts[source] = (D, -F_bl)
    U = coupling.solve(parts, system.f_hz)
    return system.result(coupling, Response(coupling, system.f_hz, [ld.name for ld in system.spec.loads], U, parts))
