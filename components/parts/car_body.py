"""An embedded generic car body: a steel ladder-frame concept body with two bushing mounts.

Not an OEM body-in-white (the thesis's car-body ROM came from a car maker's full BIW FE model and is
not public): a concept body of solid rectangular steel members, big enough to have body modes
inside 0–500 Hz and attachment-point dynamic stiffness of real bodies (10⁶–10⁸ N/m;
docs/suspension.md gives its numbers). Frame in the suspension's global frame:

* two rails along x at y = −0.25 and y = 0.65 (x = −1.10 … 0.60), section 0.04 (y) × 0.06 (z);
* three cross members along y at x = −1.00, −0.08, 0.50, section 0.04 (x) × 0.06 (z), at z = −0.17 … −0.11;
* under each bushing (E1 = (0, 0, 0), E2 = (0, 0.40, 0)) an L-shaped mount bracket of 16 × 16 mm steel:
  a 70 mm leg rising from the cross member at x = −0.08 and an arm reaching along +x to under the
  bushing. Any mount force bends one of its legs, which puts the mounts' driving-point stiffness
  in the range of real body attachment points in every direction (a post on a solid member would
  be ~10⁹ N/m along the member's axis);
* design ``floor_panel`` only: a 1 mm steel floor panel under the whole frame (1.70 × 0.94 m, bonded to
  the rails' and cross members' lower faces), which adds the panel modal density of a body-in-white —
  ~170 modes below 500 Hz instead of ~23 — at 65 000 FE DOFs and a reduction of a few minutes.

Design ``floor_panel`` also has a **cabin**: the air cavity on the far side of the floor panel from the frame
and the suspension (z < −0.171 in body axes), a rigid-walled box of a small car's passenger compartment,
2.50 × 1.40 × 1.10 m, whose wall is the panel over 1.70 × 0.94 m of it and elsewhere moves with the body's
rigid-body motion (:mod:`components.acoustics`). Its NTFs p/F from the mounts to the targets
:data:`TARGETS_XY` (driver's and rear passenger's ear, 0.70 m from the floor) make the system file's
``ntf = "model"``. The air is coupled both ways (its stiffness and mass load the panel, which changes the mount
dynamic stiffness below ~150 Hz): the reduced body carries the cabin's acoustic modes as inner coordinates.

Interfaces ``mount1``/``mount2``: the top-face nodes of the brackets, rigid (UCI), with the reference
point at the bushing centre above (the bracket/bolt is taken rigid), component axes. CB-UCI with all
fixed-interface modes below ``freq_limit``.

Parameters (:data:`PARAMETERS`): ``design`` (:data:`DESIGNS`), ``loss_factor`` (structural η of the body:
0.04, a trimmed body; 0.01–0.02 is a body-in-white without trim; docs/suspension.md), ``mesh_size`` [m] per
axis (hex2) and ``freq_limit`` [Hz] (``None``: the design's). The tunable ``loss_scale`` multiplies η
without a new reduction.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..acoustics import BoxCavity, wall_coupling, with_cavity
from ..contract import outputs_of
from ..errors import InputError
from ..fe.interfaces import make_interface
from ..fe.materials import STEEL
from ..fe.mesh import Surface, box_union_mesh, outer_surface
from ..fe.solid import FEModel
from ..reduction.craig_bampton import Substructure, reduce_uci
from ..tpa import NoiseTransferFunctions
from .base import number, take

# cabin_loss_factor: the cabin air with its trim, η = 2ζ with ζ = 5 % of critical for the low acoustic modes of
# a trimmed cabin (2–10 % is the range of modal tests of passenger compartments; docs/acoustics.md)
PARAMETERS = {"design": "ladder", "loss_factor": 0.04, "mesh_size": None, "freq_limit": None,
              "cabin_loss_factor": 0.10}
OUTPUT = "cabin_pressure"  # the reduced body's output: pressure at TARGETS_XY, per unit interface force
CACHED = True
TRIMMED_ETA = 0.04  # trimmed body (0.03–0.05); a bare body-in-white 0.01–0.02
MOUNTS = {"mount1": np.array([0.0, 0.0, 0.0]), "mount2": np.array([0.0, 0.40, 0.0])}
RAILS_Y = (-0.25, 0.65)
CROSS_X = (-1.00, -0.08, 0.50)
X0, X1 = -1.10, 0.60
Z0, Z1 = -0.17, -0.11
W = 0.04
LEG = 0.016  # bracket section
ARM_TOP = -0.024  # top face of the bracket arm = the mount interface (bushing centre 24 mm above)
ARM_END = 0.02


@dataclass(frozen=True)
class CarBodyDesign:
    """A stand-in body: the ladder frame, optionally a floor panel, and its default mesh and mode limit."""

    name: str
    floor_thickness: float = 0.0  # 0: no floor panel
    mesh_size: tuple = (0.04, 0.02, 0.02)
    freq_limit: float = 2000.0
    cabin: bool = False  # a cabin cavity on the floor panel (needs one)


DESIGNS = {
    "ladder": CarBodyDesign("ladder"),
    # the panel's bending wave at 500 Hz is 0.14 m long: 40 mm triquadratic elements (3.5 per wavelength);
    # modes up to 2 × 500 Hz
    "floor_panel": CarBodyDesign("floor_panel", floor_thickness=0.001, mesh_size=(0.04, 0.04, 0.02),
                                 freq_limit=1000.0, cabin=True),
}
CABIN_LENGTHS = (2.50, 1.40, 1.10)  # a small car's compartment: first longitudinal mode 69 Hz
CABIN_X0, CABIN_Y0 = -1.50, -0.50  # the floor panel (x −1.10 … 0.60, y −0.27 … 0.67) centred in its floor
EAR_HEIGHT = 0.70  # a seated occupant's ear above the floor [m]
TARGETS_XY = {"driver_ear": (0.10, -0.15), "rear_ear": (-0.85, 0.55)}


def design(name: str) -> CarBodyDesign:
    if name not in DESIGNS:
        raise InputError(f"unknown car body design {name!r}; the package ships {', '.join(DESIGNS)}")
    return DESIGNS[name]


def boxes(d: CarBodyDesign | None = None):
    d = d or DESIGNS["ladder"]
    out = []
    for y in RAILS_Y:
        out.append(("body", (X0, y - W / 2, Z0), (X1, y + W / 2, Z1)))
    for x in CROSS_X:
        out.append(("body", (x - W / 2, RAILS_Y[0] + W / 2, Z0), (x + W / 2, RAILS_Y[1] - W / 2, Z1)))
    xl = CROSS_X[1] - LEG / 2
    for p in MOUNTS.values():
        y0, y1 = p[1] - LEG / 2, p[1] + LEG / 2
        out.append(("body", (xl, y0, Z1), (xl + LEG, y1, ARM_TOP - LEG)))  # leg
        out.append(("body", (xl, y0, ARM_TOP - LEG), (ARM_END, y1, ARM_TOP)))  # arm
    if d.floor_thickness > 0:
        out.append(("body", (X0, RAILS_Y[0] - W / 2, Z0 - d.floor_thickness), (X1, RAILS_Y[1] + W / 2, Z0)))
    return out


CABIN_MODES_MAX = 5000  # cabin air modes the coupled body carries at most (freq_limit 1400 Hz: 4171)


def cabin(d: CarBodyDesign, eta: float = PARAMETERS["cabin_loss_factor"], f_max: float | None = None):
    """The cabin cavity of design ``d`` (modes to ``f_max``, default 1.5 × its freq_limit) and its targets
    {name: point}."""
    if not d.cabin:
        raise InputError(f"car body design {d.name!r} has no cabin (no floor panel for the air to see); design "
                         "'floor_panel' has one, or give the receiver an NTF table (ntf = \"FILE\")")
    top = Z0 - d.floor_thickness  # the panel's cabin-side face
    cav = BoxCavity((CABIN_X0, CABIN_Y0, top - CABIN_LENGTHS[2]), CABIN_LENGTHS,
                    f_max=1.5 * d.freq_limit if f_max is None else f_max, eta=eta)
    if cav.n_modes > CABIN_MODES_MAX:  # they grow as f³, and the coupled body's matrices are dense in them
        def modes(limit):
            return BoxCavity(cav.origin, cav.lengths, f_max=1.5 * limit).n_modes

        top = next(x for x in range(int(cav.f_max / 1.5) // 100 * 100, 0, -100) if modes(x) <= CABIN_MODES_MAX)
        raise InputError(f"car body design {d.name!r}: freq_limit = {cav.f_max / 1.5:g} Hz needs {cav.n_modes} cabin air "
                         f"modes (below {cav.f_max:g} Hz), more than {CABIN_MODES_MAX}: the coupled body's dense "
                         f"matrices would not fit in memory; give freq_limit ≤ {top} Hz (its default "
                         f"{d.freq_limit:g} Hz gives {modes(d.freq_limit)})")
    return cav, {t: (x, y, top - EAR_HEIGHT) for t, (x, y) in TARGETS_XY.items()}


def cabin_coupling(model: FEModel, d: CarBodyDesign, cav: BoxCavity):
    """How the floor panel's cabin-side face drives the cabin (:func:`components.acoustics.wall_coupling`)."""
    face = Z0 - d.floor_thickness
    return wall_coupling(model, lambda x, y, z: np.abs(z - face) < 1e-9, 2, -1.0, cav)


def build(h=None, order: int = 2, d: CarBodyDesign | None = None, loss_factor: float = TRIMMED_ETA) -> Substructure:
    d = d or DESIGNS["ladder"]
    if not (np.isfinite(loss_factor) and loss_factor >= 0):
        raise InputError(f"car body: loss_factor {loss_factor!r} must be ≥ 0")
    h = d.mesh_size if h is None else h
    model = FEModel(box_union_mesh(boxes(d), h), {"body": STEEL.with_(eta=float(loss_factor))}, order=order)
    tol = 1e-9
    ifaces = []
    for name, p in MOUNTS.items():
        pred = (lambda x, y, z, p=p: (np.abs(z - ARM_TOP) < tol) & (np.abs(x - p[0]) <= 0.02 + tol)
                & (np.abs(y - p[1]) <= LEG / 2 + tol))
        ifaces.append(make_interface(model, name, where=pred, ref_point=p))
    return Substructure("car", model, ifaces)


def _settings(p: dict):
    """(design, mesh size, mode limit [Hz]) of checked parameters ``p``."""
    d = design(p["design"])
    ms = p["mesh_size"]
    if ms is not None and not (isinstance(ms, (list, tuple)) and len(ms) == 3):
        raise InputError(f"parameter mesh_size = {ms!r} must be three element sizes [m] (x, y, z)")
    h = d.mesh_size if ms is None else tuple(number(v, "mesh_size") for v in ms)
    return d, h, d.freq_limit if p["freq_limit"] is None else number(p["freq_limit"], "freq_limit")  # > 0


def substructure(parameters: dict, name: str = "car") -> tuple[Substructure, float] | None:
    """The body's FE substructure and mode limit [Hz] as :func:`make` reduces it; None for a design with a
    cabin, whose reduction carries the air (the structure's own coordinates are not kept)."""
    where = f"component {name!r}"
    p = take(parameters, PARAMETERS, where)
    try:
        d, h, limit = _settings(p)
        return None if d.cabin else (build(h=h, d=d, loss_factor=float(p["loss_factor"])), limit)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None


def make(parameters: dict, name: str = "car"):
    """The CB-UCI reduced body (fixed-interface modes below ``freq_limit``)."""
    where = f"component {name!r}"
    p = take(parameters, PARAMETERS, where)
    try:
        d, h, limit = _settings(p)
        # with a cabin: the air in cavity modes to 1.5 × the structure's mode limit (2.25 × its validity):
        # ≤ 0.1 % truncation in p at a third of the modes' limit, ~1.5 % at the validity limit (docs/acoustics.md)
        if d.cabin:  # (refused before any FE work if there would be too many)
            cav, targets = cabin(d, number(p["cabin_loss_factor"], "cabin_loss_factor", positive=False), 1.5 * limit)
        sub = build(h=h, d=d, loss_factor=float(p["loss_factor"]))
        if not d.cabin:
            return reduce_uci(sub, limit, name)
        # the panel's motion as the cabin sees it, kept through the reduction, then the air coupled in
        wall = cabin_coupling(sub.model, d, cav)
        sub.outputs = wall.observations()
        red = reduce_uci(sub, limit, name)
        return with_cavity(red, wall.reduced(red.outputs), cav, list(targets.values()), OUTPUT)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None


def ntf_targets(parameters: dict, name: str = "car") -> list[str]:
    """The cabin targets of a body built with ``parameters`` (refused for a design without a cabin)."""
    p = take({k: v for k, v in parameters.items() if k in PARAMETERS}, PARAMETERS, f"component {name!r}")
    cabin(design(p["design"]))
    return list(TARGETS_XY)


def noise_transfer_functions(component, parameters: dict, f_hz, name: str = "car"):
    """The NTFs p/F from the body's mounts to its cabin's :data:`TARGETS_XY` at ``f_hz`` (``ntf = "model"``),
    from a body :func:`make` built with ``parameters``: the output of the body and its air coupled both ways."""

    where = f"component {name!r}"
    p = take({k: v for k, v in parameters.items() if k in PARAMETERS}, PARAMETERS, where)
    try:
        cabin(design(p["design"]))
        if OUTPUT not in outputs_of(component):
            raise InputError("the body was reduced without its cabin")
        f_hz = np.atleast_1d(np.asarray(f_hz, float))
        if np.any(f_hz <= 0):
            raise InputError(f"the cabin model's NTFs need frequencies > 0 Hz (a free body has no static response; "
                             f"got {f_hz.min():g} Hz)")
        H = component.output_frf(f_hz, OUTPUT)
        return NoiseTransferFunctions(f_hz, list(TARGETS_XY), [i.name for i in component.interfaces], H,
                                      f"{where} cabin model")
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None


def surface(parameters: dict, name: str = "car") -> Surface:
    """The body's outer surface for a view (a coarse grid of its boxes; the floor panel's cabin is not
    drawn)."""
    p = take({k: v for k, v in parameters.items() if k in PARAMETERS}, PARAMETERS, f"component {name!r}")
    return outer_surface(box_union_mesh(boxes(design(p["design"])), 0.1).mesh)
