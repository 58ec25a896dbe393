"""A steel link arm with two bushing eyes and a loaded knuckle face (thesis Fig 5.2, paper C).

Layout (arm frame = the suspension's global frame at nominal placement), a closed U of rectangular
members in the x–y plane (box-union hex mesh, :func:`components.fe.mesh.box_union_mesh`):

* eye 1 at E1 = (0, 0, 0), bore axis **z** (bushing 1), square bore of half-width ``bore`` (the bushing's
  outer radius);
* eye 2 at E2 = (0, 0.40, 0), bore axis **x** (bushing 2), joined to its member by an end plate
  (``cap`` thick) beyond the bore end;
* members along y = 0 and y = 0.40 from the eyes to x = 0.40 and one along x = 0.40 joining them;
* a knuckle plate on the outer side of the x = 0.40 member whose outer face (the red surface of Fig 5.2)
  carries a uniformly distributed unit traction: load cases ``x`` and ``y`` (1 Pa along global x or y).

A design (:class:`LinkArmDesign`) gives the sections: closed thin-walled box members (``member_wall``;
``None`` for solid bars) and square-tube eyes (``eye_wall``). Two are shipped (:data:`DESIGNS`):

* ``pressed_steel`` (default) — the section of a pressed/welded steel link arm: 35 × 30 mm box members of
  2.5 mm sheet, tube eyes of 4 mm wall for Ø44 mm bushings, a 10 mm knuckle plate; 3.7 kg;
* ``solid_bar`` — solid 30 × 24 mm bars and 12 mm-wall eyes for Ø60 mm bushings; 11.3 kg (the first
  stand-in arm, kept for comparison).

docs/suspension.md tabulates each dimension with the range seen in real arms.

Interfaces ``eye1``/``eye2``: the bore-wall nodes, rigid (UCI), reference point at the eye centre,
component axes. Reduced by CB-UCI (thesis ch. 4) with every fixed-interface mode below
``freq_limit`` (≥ 1.5 × 500 Hz) plus static load-correction modes.

Parameters (:data:`PARAMETERS`): ``design`` (a name in :data:`DESIGNS`), ``geometry`` (a table of
:class:`LinkArmDesign` fields overriding the design's), ``mesh_size`` [m] (hex2 elements, one through a
thin wall; docs/suspension.md gives the mesh convergence), ``freq_limit`` [Hz], ``knuckle`` (add the
knuckle face as a third interface, where a wheel hub mounts).

Examples
--------
>>> from components.parts import link_arm
>>> round(link_arm.mass(link_arm.design("pressed_steel")), 2), round(link_arm.mass(link_arm.design("solid_bar")), 2)
(3.72, 11.31)
"""
from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from ..errors import InputError
from ..fe.interfaces import make_interface
from ..fe.materials import STEEL
from ..fe.mesh import Surface, box_union_mesh, outer_surface
from ..fe.solid import FEModel
from ..reduction.craig_bampton import Substructure, reduce_uci
from .base import take

PARAMETERS = {"design": "pressed_steel", "geometry": None, "mesh_size": 0.012, "freq_limit": 4000.0,
              "knuckle": False}
CACHED = True
ARM_STEEL = STEEL.with_(eta=0.005)  # a welded/bolted steel arm: structural loss factor 0.005
E1 = np.array([0.0, 0.0, 0.0])
E2 = np.array([0.0, 0.40, 0.0])
KNUCKLE_X = 0.40  # axis of the member joining the two side members
PAD_Y, PAD_Z = 0.06, 0.04  # knuckle plate, y × z


@dataclass(frozen=True)
class LinkArmDesign:
    """Sections of the link arm [m]; the layout (eye centres, member axes) is fixed."""

    name: str
    bore: float = 0.022  # bore half-width = the bushing's outer radius
    eye_wall: float = 0.004
    eye_length: float = 0.06  # along the bore axis = the bushing length
    member_width: float = 0.035  # in the x–y plane
    member_height: float = 0.030  # along z
    member_wall: float | None = 0.0025  # None: solid bars
    cap: float = 0.006  # end plate joining eye 2 (bore along x) to its member
    pad: float = 0.010  # knuckle plate thickness (x)

    def validate(self) -> "LinkArmDesign":
        where = f"link arm design {self.name!r}"
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "name" or (f.name == "member_wall" and v is None):
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (np.isfinite(v) and v > 0):
                raise InputError(f"{where}: {f.name} = {v!r} must be a length > 0 [m]")
        o = self.bore + self.eye_wall
        if self.member_wall is not None and not 2 * self.member_wall < min(self.member_width, self.member_height):
            raise InputError(f"{where}: member_wall {self.member_wall} m leaves no hollow in a "
                             f"{self.member_width} × {self.member_height} m member (solid bars: design \"solid_bar\")")
        if not self.member_height / 2 <= min(o, self.eye_length / 2):
            raise InputError(f"{where}: a member {self.member_height} m high does not fit on an eye of outer "
                             f"half-width {o} m and length {self.eye_length} m")
        if not self.member_width / 2 <= o:
            raise InputError(f"{where}: a member {self.member_width} m wide does not fit on an eye of outer "
                             f"half-width {o} m")
        if not self.eye_length / 2 + self.cap < KNUCKLE_X - self.member_width:
            raise InputError(f"{where}: eye 2 and its end plate reach the far member")
        return self


DESIGNS = {
    "pressed_steel": LinkArmDesign("pressed_steel"),
    "solid_bar": LinkArmDesign("solid_bar", bore=0.03, eye_wall=0.012, member_width=0.03, member_height=0.024,
                               member_wall=None, cap=0.02, pad=0.04),
}


def design(name: str = "pressed_steel", geometry: dict | None = None) -> LinkArmDesign:
    """A shipped design, optionally with fields overridden by ``geometry``."""
    if name not in DESIGNS:
        raise InputError(f"unknown link arm design {name!r}; the package ships {', '.join(DESIGNS)}")
    d = DESIGNS[name]
    if geometry:
        if not isinstance(geometry, dict):
            raise InputError(f"link arm geometry must be a table of dimensions, got {geometry!r}")
        known = {f.name for f in fields(LinkArmDesign)} - {"name"}
        unknown = sorted(set(geometry) - known)
        if unknown:
            raise InputError(f"link arm geometry: unknown field(s) {unknown}; known: {', '.join(sorted(known))}")
        d = replace(d, **geometry)
    return d.validate()


def _eye(d: LinkArmDesign, axis: int, centre, name="arm"):
    """Outer box and bore (hole) of a square tube of inner half-width ``d.bore`` along ``axis``."""
    c = np.asarray(centre, float)
    o, r = d.bore + d.eye_wall, d.bore
    lo, hi = np.full(3, -o), np.full(3, o)
    lo[axis], hi[axis] = -d.eye_length / 2, d.eye_length / 2
    hlo, hhi = np.full(3, -r), np.full(3, r)
    hlo[axis], hhi[axis] = lo[axis], hi[axis]
    return (name, tuple(c + lo), tuple(c + hi)), (tuple(c + hlo), tuple(c + hhi))


def _member(d: LinkArmDesign, lo, hi, axis: int):
    """A member box and, for a thin-walled design, its hollow (open along ``axis``: the ends close on the
    neighbouring eye wall, end plate or member)."""
    box = ("arm", tuple(lo), tuple(hi))
    if d.member_wall is None:
        return box, None
    t = d.member_wall
    hlo, hhi = np.array(lo, float) + t, np.array(hi, float) - t
    hlo[axis], hhi[axis] = lo[axis], hi[axis]
    return box, (tuple(hlo), tuple(hhi))


def geometry(d: LinkArmDesign):
    """(boxes, holes) of the arm for :func:`components.fe.mesh.box_union_mesh`."""
    o = d.bore + d.eye_wall
    hw, ht = d.member_width / 2, d.member_height / 2
    K = KNUCKLE_X
    parts = [_eye(d, 2, E1), _eye(d, 0, E2),
             _member(d, (o, -hw, -ht), (K - hw, hw, ht), 0),  # member y = 0
             _member(d, (d.eye_length / 2 + d.cap, E2[1] - hw, -ht), (K - hw, E2[1] + hw, ht), 0),  # y = 0.40
             _member(d, (K - hw, -hw, -ht), (K + hw, E2[1] + hw, ht), 1)]  # member x = 0.40
    boxes = [p[0] for p in parts]
    holes = [p[1] for p in parts if p[1] is not None]
    if d.member_wall is not None:  # the cross member is closed at its two ends
        t = d.member_wall
        lo, hi = holes[-1]
        holes[-1] = ((lo[0], -hw + t, lo[2]), (hi[0], E2[1] + hw - t, hi[2]))
    boxes.append(("arm", (d.eye_length / 2, E2[1] - o, -o), (d.eye_length / 2 + d.cap, E2[1] + o, o)))  # end plate
    boxes.append(("arm", (K + hw, 0.2 - PAD_Y / 2, -PAD_Z / 2), (K + hw + d.pad, 0.2 + PAD_Y / 2, PAD_Z / 2)))
    return boxes, holes


def _box_volume(lo, hi) -> float:
    return float(np.prod(np.asarray(hi) - np.asarray(lo)))


def mass(d: LinkArmDesign) -> float:
    """Exact mass [kg] of the design's boxes minus its holes (steel, ρ = 7800 kg/m³)."""
    boxes, holes = geometry(d.validate())
    return ARM_STEEL.rho * (sum(_box_volume(b[1], b[2]) for b in boxes) - sum(_box_volume(*h) for h in holes))


def knuckle_point(d: LinkArmDesign) -> np.ndarray:
    """Centre of the knuckle face (where the traction acts and a wheel hub mounts)."""
    return np.array([KNUCKLE_X + d.member_width / 2 + d.pad, 0.2, 0.0])


def build(d: LinkArmDesign | None = None, h: float = 0.012, order: int = 2, knuckle: bool = False) -> Substructure:
    """The link arm as a substructure: interfaces eye1, eye2 (and with ``knuckle`` a third, ``knuckle``:
    the knuckle face, where a wheel's hub mounts); loads x, y."""
    d = (d or DESIGNS["pressed_steel"]).validate()
    boxes, holes = geometry(d)
    model = FEModel(box_union_mesh(boxes, h, holes=holes), {"arm": ARM_STEEL}, order=order)
    tol = 1e-9

    def bore(axis, centre):
        others = [k for k in range(3) if k != axis]

        def pred(x, y, z):
            X = np.vstack([x, y, z]) - np.asarray(centre)[:, None]
            a, b = np.abs(X[others[0]]), np.abs(X[others[1]])
            on_wall = (((np.abs(a - d.bore) < tol) & (b <= d.bore + tol))
                       | ((np.abs(b - d.bore) < tol) & (a <= d.bore + tol)))
            return on_wall & (np.abs(X[axis]) <= d.eye_length / 2 + tol)
        return pred

    ifaces = [make_interface(model, "eye1", where=bore(2, E1), ref_point=E1),
              make_interface(model, "eye2", where=bore(0, E2), ref_point=E2)]
    kp = knuckle_point(d)
    face = lambda x, y, z: np.abs(x - kp[0]) < tol  # noqa: E731
    if knuckle:
        ifaces.append(make_interface(model, "knuckle", where=face, ref_point=kp))
    loads = {"x": model.traction_load(face, (1.0, 0.0, 0.0)), "y": model.traction_load(face, (0.0, 1.0, 0.0))}
    return Substructure("arm", model, ifaces, loads=loads)


def substructure(parameters: dict, name: str = "arm") -> tuple[Substructure, float]:
    """The arm's FE substructure and the mode limit [Hz] it is reduced with (:func:`make`)."""
    p = take(parameters, PARAMETERS, f"component {name!r}")
    try:
        d = design(p["design"], p["geometry"])
    except InputError as exc:
        raise InputError(f"component {name!r}: {exc}") from None
    return build(d, h=p["mesh_size"], knuckle=bool(p["knuckle"])), p["freq_limit"]


def make(parameters: dict, name: str = "arm"):
    """The CB-UCI reduced arm (fixed-interface modes below ``freq_limit``, static load modes)."""
    return reduce_uci(*substructure(parameters, name), name)


def surface(parameters: dict, name: str = "arm") -> Surface:
    """The arm's outer surface for a view (a coarse grid of its boxes: every face of the design is a grid
    line) and where its loads act: the knuckle face's centre, along +x (load ``x``) and +y (load ``y``)."""
    p = take(parameters, PARAMETERS, f"component {name!r}")
    d = design(p["design"], p["geometry"])
    boxes, holes = geometry(d)
    kp = knuckle_point(d)
    return outer_surface(box_union_mesh(boxes, 0.05, holes=holes).mesh,
                         {"x": (kp, np.array([1.0, 0.0, 0.0])), "y": (kp, np.array([0.0, 1.0, 0.0]))})
