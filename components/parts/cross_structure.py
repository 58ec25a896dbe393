"""The seven-substructure test structure of thesis Fig 4.2 (paper B).

A steel cross (substructure 3) resembling a triangular link arm; soft blocks (2, 4, 6) — the
"bushings" — on three of its arms; steel connectors (1, 5, 7) behind the blocks, their outer
faces fixed (R); a unit surface traction in all three directions on the fourth arm's end face (F).

Dimensions (chosen, documented in docs/cms-study.md): the cross lies in the x–y plane,
thickness 20 mm, arm width 40 mm, arms reaching 150 mm from the centre; each block is
40 × 40 × 20 mm (its whole cross-section bonded to the arm end face: a fairly large interface,
as in the thesis); each connector 20 × 40 × 20 mm.

    arm +x: block 2, connector 1        arm +y: block 4, connector 5
    arm −x: block 6, connector 7        arm −y: load face F

Two layouts of the blocks (``layout``):

* ``"end"`` (default) — block and connector continue the arm beyond its end; the interface is the arm's
  end cross-section (40 × 20 mm). In bending a beam's cross-section stays plane, so the rigid-interface
  assumption of CB-UCI (thesis §4.2, Ψ_Σ of Eq 4.5 = rigid motions) is nearly exact on the cross's side of it.
* ``"side"`` — the same block lies flat on the arm's upper face (z = 20 mm) over the last 40 mm of the
  arm (footprint 40 × 40 mm), the connector (40 × 40 × 20 mm) on top of it, its upper face fixed. The
  interface is then a patch of the arm's surface that curves with the arm's bending and shears with
  its torsion: not a plane section, so the rigid-interface assumption is genuinely approximate. The
  load F stays on the end face of arm −y.

Materials: steel E = 210 GPa, ν = 0.3, ρ = 7800 kg/m³, η = 0.01; blocks E = E_rel·E_steel,
ν = 0.45, ρ = 1100 kg/m³ (rubber-like), η = 0.05.

As a part (``model = "cross_structure"``, ``uci build sub1 … sub7``): ``part`` = sub1 … sub7, CB-UCI
with the steel parts' inner modes to 16 kHz and the soft blocks' to 2 kHz (docs/cms-study.md), at
E_rel = 1e-4 on a 15 mm mesh (``mesh_size``), ``layout`` "end" (default) or "side" — a parameter,
so it is part of the disk-cache key.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..fe.interfaces import make_interface
from ..fe.materials import STEEL as _STEEL
from ..fe.mesh import Surface, box_union_mesh, outer_surface
from ..fe.solid import FEModel
from ..reduction.craig_bampton import Substructure, reduce_uci
from .base import REQUIRED, take

PARAMETERS = {"part": REQUIRED, "mesh_size": 0.015, "e_rel": 1e-4, "layout": "end"}
CACHED = True
PARTS = tuple(f"sub{k}" for k in range(1, 8))
SOFT = ("sub2", "sub4", "sub6")
LAYOUTS = ("end", "side")

THICKNESS = 0.02
WIDTH = 0.04
REACH = 0.15
BLOCK = 0.04
CONNECTOR = 0.02
SIDE_BLOCK = 0.02  # the block's thickness normal to the arm face in the "side" layout (40 × 40 × 20 mm)

STEEL = _STEEL.with_(eta=0.01)


def block_material(e_rel: float):
    """The soft blocks: E = E_rel·E_steel, ν = 0.45, ρ = 1100 kg/m³, η = 0.05 (rubber-like)."""
    return STEEL.with_(name="soft", E=e_rel * STEEL.E, nu=0.45, rho=1100.0, eta=0.05)


# arm directions (unit vector in the x-y plane) with the numbers of their block and connector
ARMS = {"px": ((1, 0), 2, 1), "py": ((0, 1), 4, 5), "mx": ((-1, 0), 6, 7)}
LOAD_ARM = (0, -1)
TRACTION = (1.0, 1.0, 1.0)  # Pa, "unit surface force in all the spatial directions"


def _arm_box(direction, r0, r1):
    """Box along ``direction`` from radius r0 to r1, arm cross-section WIDTH × THICKNESS."""
    d = np.array(direction, float)
    a = np.array([d[0] * r0, d[1] * r0, 0.0])
    b = np.array([d[0] * r1, d[1] * r1, THICKNESS])
    half = WIDTH / 2
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    lateral = 1 if d[0] != 0 else 0  # the axis across the arm
    lo[lateral], hi[lateral] = -half, half
    return lo, hi


def _check_layout(layout: str) -> str:
    if layout not in LAYOUTS:
        raise InputError(f"test structure layout {layout!r}: choose one of {', '.join(LAYOUTS)}")
    return layout


def _side_box(direction, z0, z1):
    """Box on the arm's upper face over its last BLOCK of length, the full arm width, from z0 to z1."""
    lo, hi = _arm_box(direction, REACH - BLOCK, REACH)
    lo[2], hi[2] = z0, z1
    return lo, hi


def boxes(layout: str = "end"):
    """(region, lower corner, upper corner) of every box; region ``sub<k>`` is substructure k.

    In the ``"side"`` layout the blocked arms are split at the block's inner edge (two boxes of
    region sub3), so the cross's own mesh has the grid line the assembled mesh has there and the
    substructure meshes stay conforming with the direct model.
    """
    _check_layout(layout)
    half = WIDTH / 2
    out = [("sub3", (-half, -half, 0.0), (half, half, THICKNESS))]
    for d in list(v[0] for v in ARMS.values()) + [LOAD_ARM]:
        if layout == "side" and d != LOAD_ARM:
            out.append(("sub3", *_arm_box(d, half, REACH - BLOCK)))
            out.append(("sub3", *_arm_box(d, REACH - BLOCK, REACH)))
        else:
            out.append(("sub3", *_arm_box(d, half, REACH)))
    for d, blk, con in ARMS.values():
        if layout == "end":
            out.append((f"sub{blk}", *_arm_box(d, REACH, REACH + BLOCK)))
            out.append((f"sub{con}", *_arm_box(d, REACH + BLOCK, REACH + BLOCK + CONNECTOR)))
        else:
            out.append((f"sub{blk}", *_side_box(d, THICKNESS, THICKNESS + SIDE_BLOCK)))
            out.append((f"sub{con}", *_side_box(d, THICKNESS + SIDE_BLOCK, THICKNESS + SIDE_BLOCK + CONNECTOR)))
    return out


def faces(direction, layout: str = "end"):
    """The three faces of one blocked arm: [(predicate, reference point)] for arm ↔ block,
    block ↔ connector and the connector's fixed face (its reference point unused).

    ``"end"``: the planes at radius REACH, REACH + BLOCK, REACH + BLOCK + CONNECTOR along the arm;
    ``"side"``: the planes z = THICKNESS, + SIDE_BLOCK, + CONNECTOR within the block's footprint. The
    reference point is the face centre.
    """
    d = np.array(direction, float)
    if _check_layout(layout) == "end":
        return [(lambda x, y, z, r=r: _plane(d, r)(x, y, z) & _in_arm(d, x, y), _face_centre(d, r))
                for r in (REACH, REACH + BLOCK, REACH + BLOCK + CONNECTOR)]
    tol = 1e-9
    mid = REACH - BLOCK / 2

    def on(z0):
        def pred(x, y, z):
            along = d[0] * x + d[1] * y
            return (np.abs(z - z0) < tol) & (np.abs(along - mid) <= BLOCK / 2 + tol) & _in_arm(d, x, y)

        return pred

    return [(on(z0), np.array([d[0] * mid, d[1] * mid, z0]))
            for z0 in (THICKNESS, THICKNESS + SIDE_BLOCK, THICKNESS + SIDE_BLOCK + CONNECTOR)]


def _plane(direction, r, tol=1e-9):
    """Predicate: points on the plane at radius r along ``direction`` (within the arm)."""
    d = np.array(direction, float)

    def pred(x, y, z):
        return np.abs(d[0] * x + d[1] * y - r) < tol

    return pred


def _face_centre(direction, r):
    return np.array([direction[0] * r, direction[1] * r, THICKNESS / 2])


@dataclass
class CrossStructure:
    """The assembled FE model (direct reference) and its seven substructures."""

    full: FEModel
    full_fixed: np.ndarray
    full_load: np.ndarray
    substructures: dict[str, Substructure]
    connections: list[tuple[str, str]]

    def set_e_rel(self, e_rel: float) -> None:
        """Set the blocks' Young's modulus to E_rel·E_steel (no re-assembly: K is linear in E)."""
        mat = block_material(e_rel)
        for blk in (2, 4, 6):
            self.full.set_material(f"sub{blk}", mat)
            self.substructures[f"sub{blk}"].model.set_material(f"sub{blk}", mat)

    @property
    def cross_mass(self) -> float:
        return self.full.mass(["sub3"])



def build(h=0.02, order: int = 2, e_rel: float = 1e-4, h_sub: dict | None = None,
          layout: str = "end") -> CrossStructure:
    """Mesh the test structure (thesis Fig 4.2) and set up its direct model and seven substructures.

    Parameters
    ----------
    h : float or tuple
        Element size (scalar or per axis).
    order : int
        Element order, 1 or 2 (27-node hexahedra).
    e_rel : float
        The blocks' relative Young's modulus E_soft / E_steel.
    h_sub : dict, optional
        Substructures' own element sizes: their meshes then do not conform across interfaces
        (allowed by CB-UCI); the assembled direct model is always meshed with ``h``.
    layout : ``"end"`` or ``"side"``
        Blocks on the arms' end faces or on their upper faces (module docstring).

    Returns
    -------
    CrossStructure
        With ``h_sub`` not given, the substructure meshes have the direct model's nodes, so classic
        CB couples node to node.
    """
    allboxes = boxes(layout)
    full_mesh = box_union_mesh(allboxes, h)
    mats = {f"sub{k}": STEEL for k in (1, 3, 5, 7)}
    mats.update({f"sub{k}": block_material(e_rel) for k in (2, 4, 6)})
    full = FEModel(full_mesh, mats, order=order)
    arm_faces = {name: faces(d, layout) for name, (d, _, _) in ARMS.items()}

    fixed = np.concatenate([full.nodes_where(arm_faces[name][2][0]) for name in ARMS])
    load_pred = _facet_on_arm_end(LOAD_ARM, REACH)
    full_load = full.traction_load(load_pred, TRACTION)

    subs: dict[str, Substructure] = {}
    for k in range(1, 8):
        region = f"sub{k}"
        hk = (h_sub or {}).get(region, h)
        md = box_union_mesh([b for b in allboxes if b[0] == region], hk)
        model = FEModel(md, {region: mats[region]}, order=order)
        subs[region] = Substructure(region, model, [])
    cross = subs["sub3"]
    for name, (d, blk, con) in ARMS.items():
        (arm, arm_ref), (back, back_ref), (outer, _) = arm_faces[name]
        cross.interfaces.append(make_interface(cross.model, f"arm_{name}", where=arm, ref_point=arm_ref))
        b, c = subs[f"sub{blk}"], subs[f"sub{con}"]
        b.interfaces += [make_interface(b.model, "cross", where=arm, ref_point=arm_ref),
                         make_interface(b.model, "connector", where=back, ref_point=back_ref)]
        c.interfaces.append(make_interface(c.model, "block", where=back, ref_point=back_ref))
        c.fixed = c.model.nodes_where(outer)
    cross.loads["F"] = cross.model.traction_load(load_pred, TRACTION)
    for s in subs.values():  # re-run the consistency checks on the completed substructures
        s.__post_init__()
    return CrossStructure(full, fixed, full_load, subs, connections())


def connections() -> list[tuple[str, str]]:
    """The interface pairs of the assembled structure: arm ↔ block ↔ connector on each arm."""
    out = []
    for name, (_d, blk, con) in ARMS.items():
        out += [(f"sub3.arm_{name}", f"sub{blk}.cross"), (f"sub{blk}.connector", f"sub{con}.block")]
    return out


def _in_arm(direction, x, y):
    lateral = y if direction[0] != 0 else x
    return np.abs(lateral) <= WIDTH / 2 + 1e-9


def _facet_on_arm_end(direction, r):
    def pred(x, y, z):
        return _plane(direction, r, tol=1e-9)(x, y, z) & _in_arm(direction, x, y)

    return pred


@functools.lru_cache(maxsize=2)
def _structure(h: float, e_rel: float, layout: str) -> CrossStructure:
    return build(h=h, e_rel=e_rel, layout=layout)


def substructure(parameters: dict, name: str | None = None) -> tuple[Substructure, float]:
    """One part's FE substructure and the mode limit [Hz] it is reduced with (:func:`make`)."""
    p = take(parameters, PARAMETERS, f"component {name or parameters.get('part')!r}")
    if p["part"] not in PARTS:
        raise InputError(f"component {name!r}: part {p['part']!r}; the test structure has {', '.join(PARTS)}")
    layout = _check_layout(str(p["layout"]))
    sub = _structure(float(p["mesh_size"]), float(p["e_rel"]), layout).substructures[p["part"]]
    return sub, 2000.0 if p["part"] in SOFT else 16000.0


def make(parameters: dict, name: str | None = None):
    """One substructure ``part`` (sub1 … sub7), CB-UCI reduced: steel to 16 kHz, soft blocks to 2 kHz."""
    return reduce_uci(*substructure(parameters, name), name or parameters.get("part"))


def surface(parameters: dict, name: str | None = None) -> Surface:
    """One substructure's outer surface for a view (its boxes in the structure's frame); the cross carries
    the load F: the traction on the end face of arm −y."""
    p = take(parameters, PARAMETERS, f"component {name or parameters.get('part')!r}")
    if p["part"] not in PARTS:
        raise InputError(f"component {name!r}: part {p['part']!r}; the test structure has {', '.join(PARTS)}")
    own = [b for b in boxes(_check_layout(str(p["layout"]))) if b[0] == p["part"]]
    loads = {}
    if p["part"] == "sub3":
        t = np.asarray(TRACTION, float)
        loads["F"] = (np.array([0.0, -REACH, THICKNESS / 2]), t / np.linalg.norm(t))
    return outer_surface(box_union_mesh(own, 0.02).mesh, loads)
