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

from ..errors import InputError
from ..fe.interfaces import make_interface
from ..fe.materials import STEEL
from ..fe.mesh import box_union_mesh
from ..fe.solid import FEModel
from ..reduction.craig_bampton import Substructure, reduce_uci
from .base import number, take

PARAMETERS = {"design": "ladder", "loss_factor": 0.04, "mesh_size": None, "freq_limit": None}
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


DESIGNS = {
    "ladder": CarBodyDesign("ladder"),
    # the panel's bending wave at 500 Hz is 0.14 m long: 40 mm triquadratic elements (3.5 per wavelength);
    # modes up to 2 × 500 Hz
    "floor_panel": CarBodyDesign("floor_panel", floor_thickness=0.001, mesh_size=(0.04, 0.04, 0.02),
                                 freq_limit=1000.0),
}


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


def make(parameters: dict, name: str = "car"):
    """The CB-UCI reduced body (fixed-interface modes below ``freq_limit``)."""
    where = f"component {name!r}"
    p = take(parameters, PARAMETERS, where)
    try:
        d = design(p["design"])
        ms = p["mesh_size"]
        if ms is not None and not (isinstance(ms, (list, tuple)) and len(ms) == 3):
            raise InputError(f"parameter mesh_size = {ms!r} must be three element sizes [m] (x, y, z)")
        h = d.mesh_size if ms is None else tuple(number(v, "mesh_size") for v in ms)
        limit = d.freq_limit if p["freq_limit"] is None else float(p["freq_limit"])
        return reduce_uci(build(h=h, d=d, loss_factor=float(p["loss_factor"])), limit, name)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None
