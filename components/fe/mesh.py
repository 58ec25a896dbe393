"""Meshes generated in code: parametric geometry of the shipped parts.

* :func:`box_union_mesh` — a structured hexahedral mesh of a union of axis-aligned boxes
  (each box a named region), conforming across every box face. Used for the test structure of
  thesis Fig 4.2, the link arm, the car body and slender verification beams.
* :func:`revolved_box_union_mesh` — the same in cylindrical coordinates (r, θ, z), mapped and closed
  at θ = 2π: wheels and other bodies of revolution with spokes or holes.

Both return a :class:`MeshData`: the scikit-fem mesh (regions as ``mesh.subdomains``) plus the
named node sets (indices into ``mesh.p``). Partner meshes are read by
:func:`components.formats.mesh.read_mesh` into the same form.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np
import skfem

from ..errors import InputError


@dataclass
class MeshData:
    mesh: skfem.Mesh
    point_sets: dict[str, np.ndarray] = field(default_factory=dict)  # name -> vertex indices

    @property
    def regions(self) -> list[str]:
        return list((self.mesh.subdomains or {}).keys())


#: the most cells a generated mesh's tensor grid may have before it is refused (the shipped parts use
#: ≤ 31 000; 250 000 quadratic hexahedra are ~1 M unknowns). ``UCI_MAX_ELEMENTS`` raises it.
MAX_CELLS = 250_000


def max_elements(default: int) -> int:
    """The element limit of a generated mesh: ``UCI_MAX_ELEMENTS`` if set, else ``default``."""

    text = os.environ.get("UCI_MAX_ELEMENTS")
    if text is None:
        return default
    try:
        value = int(float(text))
    except (ValueError, OverflowError):
        value = 0
    if value < 1:
        raise InputError(f"UCI_MAX_ELEMENTS={text!r}: expected a whole number ≥ 1")
    return value


def _intervals(bounds: list[float], h: float, refine=()) -> list[tuple[float, float, int]]:
    """The grid's intervals between break points (box faces, refinement ends) and how many pieces ≤ h
    (or ≤ h_local inside a refinement range (lo, hi, h_local)) each is split into."""
    b = np.unique(np.round(np.concatenate([np.asarray(bounds, float)] + [np.asarray(r[:2], float) for r in refine]), 12))
    out = []
    for lo, hi in zip(b[:-1], b[1:]):
        mid = 0.5 * (lo + hi)
        size = min([h] + [r[2] for r in refine if r[0] <= mid <= r[1]])
        out.append((lo, hi, max(1, int(min(np.ceil((hi - lo) / size - 1e-9), 2**62)))))
    return out


def _grid_lines(intervals) -> np.ndarray:
    """Sorted break points with every interval split into its pieces."""
    lines = [np.array([intervals[0][0]])] if intervals else [np.zeros(0)]
    for lo, hi, n in intervals:
        lines.append(np.linspace(lo, hi, n + 1)[1:])
    return np.concatenate(lines)


def _check_refine(refine) -> list[list[tuple]]:
    per_axis = [[], [], []]
    for item in refine:
        try:
            axis, lo, hi, size = item
            axis, lo, hi, size = int(axis), float(lo), float(hi), float(size)
        except (TypeError, ValueError):
            raise InputError(f"mesh refinement {item!r}: give (axis, lo, hi, h_local)") from None
        if axis not in (0, 1, 2) or not hi > lo or not size > 0:
            raise InputError(f"mesh refinement {item!r}: need axis 0, 1 or 2, hi > lo and h_local > 0")
        per_axis[axis].append((lo, hi, size))
    return per_axis


def box_union_mesh(boxes: list[tuple], h, holes=(), refine=(), max_cells: int | None = None) -> MeshData:
    """Structured hex mesh of axis-aligned boxes ``[(region, (x0,y0,z0), (x1,y1,z1)), ...]``.

    The tensor grid contains every box face, each interval split into segments of length ≤ h
    (a scalar or one size per axis), and keeps the cells whose centroid lies in a box; a region
    is the union of its boxes. Boxes must not overlap (a cell in two boxes is an error).

    ``holes`` — boxes ``[((x0,y0,z0), (x1,y1,z1)), ...]`` cut out of the union (hollow sections: a
    closed tube is its outer box minus its bore); ``refine`` — ``[(axis, lo, hi, h_local), ...]``: the
    grid along ``axis`` is split into pieces ≤ h_local within lo … hi (e.g. under a load patch).
    A grid of more than ``max_cells`` cells (default :data:`MAX_CELLS`, or ``UCI_MAX_ELEMENTS``) is
    refused before it is allocated.

    >>> md = box_union_mesh([("tube", (0, 0, 0), (0.3, 0.04, 0.04))], 0.01, holes=[((0, 0.004, 0.004), (0.3, 0.036, 0.036))])
    >>> round(float(np.ptp(md.mesh.p[:, md.mesh.t], axis=1).prod(axis=0).sum()) * 1e6, 3)  # (0.04² − 0.032²) · 0.3 in cm³
    172.8
    """
    if not boxes:
        raise InputError("box_union_mesh: no boxes given")
    h = np.broadcast_to(np.asarray(h, float), (3,))
    if not np.all(h > 0):
        raise InputError(f"box_union_mesh: element size h={h} must be > 0")
    lo = [np.asarray(b[1], float) for b in boxes]
    hi = [np.asarray(b[2], float) for b in boxes]
    for (name, *_), a, b in zip(boxes, lo, hi):
        if np.any(b <= a):
            raise InputError(f"box of region {name!r}: upper corner {b} not above lower corner {a}")
    hole_lo, hole_hi = [], []
    for k, hole in enumerate(holes):
        try:
            a, b = (np.asarray(c, float).reshape(3) for c in hole)
        except (TypeError, ValueError):
            raise InputError(f"mesh hole {k}: give ((x0, y0, z0), (x1, y1, z1)), got {hole!r}") from None
        if np.any(b <= a):
            raise InputError(f"mesh hole {k}: upper corner {b} not above lower corner {a}")
        hole_lo.append(a), hole_hi.append(b)
    per_axis = _check_refine(refine)
    corners = list(zip(lo, hi)) + list(zip(hole_lo, hole_hi))
    intervals = [_intervals([c for a, b in corners for c in (a[d], b[d])], h[d], per_axis[d]) for d in range(3)]
    cells = float(np.prod([sum(n for *_, n in iv) for iv in intervals]))
    limit = max_elements(MAX_CELLS) if max_cells is None else max_cells
    if cells > limit:  # before any allocation: a mistyped element size must not exhaust the memory
        raise InputError(f"element size h = {', '.join(f'{x:g}' for x in h)} m asks for {cells:.3g} grid cells, "
                         f"more than the limit {limit:.3g} (the shipped parts need ≤ 31 000); check the mesh size or "
                         "raise the limit with UCI_MAX_ELEMENTS")
    axes = [_grid_lines(iv) for iv in intervals]
    mesh = skfem.MeshHex.init_tensor(*axes)
    mid = mesh.p[:, mesh.t].mean(axis=1)
    owner = np.full(mesh.nelements, -1)
    for i, (a, b) in enumerate(zip(lo, hi)):
        inside = np.all((mid >= a[:, None]) & (mid <= b[:, None]), axis=0)
        if np.any(inside & (owner >= 0)):
            other = boxes[owner[inside & (owner >= 0)][0]][0]
            raise InputError(f"a box of region {boxes[i][0]!r} overlaps a box of region {other!r}")
        owner[inside] = i
    for a, b in zip(hole_lo, hole_hi):
        owner[np.all((mid >= a[:, None]) & (mid <= b[:, None]), axis=0)] = -1
    keep = np.flatnonzero(owner >= 0)
    if keep.size == 0:
        raise InputError("box_union_mesh: the holes remove every element")
    t = mesh.t[:, keep]
    used, t = np.unique(t, return_inverse=True)
    sub = skfem.MeshHex(np.ascontiguousarray(mesh.p[:, used]), np.ascontiguousarray(t.reshape(8, -1)))
    region_of = np.array([boxes[i][0] for i in owner[keep]])
    subdomains = {name: np.flatnonzero(region_of == name) for name in dict.fromkeys(b[0] for b in boxes)}
    subdomains = {k: v for k, v in subdomains.items() if v.size}
    return MeshData(sub.with_subdomains(subdomains))


def revolved_box_union_mesh(boxes: list[tuple], h, holes=(), refine=()) -> MeshData:
    """Structured hex mesh of a union of *cylindrical* boxes ``[(region, (r0, θ0, z0), (r1, θ1, z1)), …]``
    (θ in radians within [0, 2π]): :func:`box_union_mesh` in (r, θ, z), mapped to x = r cos θ,
    y = r sin θ, z, with the nodes at θ = 2π merged onto θ = 0 (a closed ring). ``h`` = (h_r, h_θ, h_z),
    h_θ in radians. Elements are straight-sided: the circumference is a polygon of side ≤ r h_θ.
    ``holes`` and ``refine`` as for :func:`box_union_mesh`, in (r, θ, z) (axis 1 = θ, radians).
    """
    md = box_union_mesh(boxes, h, holes, refine)
    m = md.mesh
    r, th, z = m.p
    if np.any(r <= 0):
        raise InputError("revolved_box_union_mesh: radii must be > 0")
    if th.min() < -1e-12 or th.max() > 2 * np.pi + 1e-12:
        raise InputError("revolved_box_union_mesh: θ must lie in [0, 2π]")
    seam = np.isclose(th, 2 * np.pi, atol=1e-12)
    scale = max(float(np.abs(m.p).max()), 1.0)
    key = np.round(np.c_[r, np.where(seam, 0.0, th), z] / (scale * 1e-10)).astype(np.int64)
    _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    inv = inv.ravel()
    p = np.vstack([r * np.cos(th), r * np.sin(th), z])[:, first]
    mesh = skfem.MeshHex(np.ascontiguousarray(p), np.ascontiguousarray(inv[m.t]))
    return MeshData(mesh.with_subdomains(m.subdomains) if m.subdomains else mesh)


@dataclass
class Surface:
    """A part's outer surface for viewing, in its own frame: ``points`` (n, 3) [m], ``triangles`` (k, 3)
    indices, ``loads`` {load case: (application point (3,), unit direction (3,))} and, for a surface of an FE
    mesh, ``vertices``: each point's vertex index in that mesh (its displacement DOFs 3v … 3v + 2)."""

    points: np.ndarray
    triangles: np.ndarray
    loads: dict = field(default_factory=dict)
    vertices: np.ndarray | None = None


def outer_surface(mesh: skfem.Mesh, loads: dict | None = None) -> Surface:
    """The boundary faces of a hexahedral mesh as triangles (two per quadrilateral face), for a view: each
    face's four corners are put in cyclic order about its centre in its plane."""
    facets = mesh.facets[:, mesh.boundary_facets()]  # (4, nf) corner indices
    used, inverse = np.unique(facets, return_inverse=True)
    quads = inverse.reshape(facets.shape).T
    pts = mesh.p[:, used].T
    corners = pts[quads]  # (nf, 4, 3)
    centre = corners.mean(axis=1, keepdims=True)
    rel = corners - centre
    normal = np.cross(rel[:, 0], rel[:, 1])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    e1 = rel[:, 0] / np.maximum(np.linalg.norm(rel[:, 0], axis=1, keepdims=True), 1e-300)
    e2 = np.cross(normal, e1)
    angle = np.arctan2(np.einsum("fkd,fd->fk", rel, e2), np.einsum("fkd,fd->fk", rel, e1))
    q = np.take_along_axis(quads, np.argsort(angle, axis=1), axis=1)
    tri = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
    return Surface(pts, tri, dict(loads or {}), used)


def annulus_surface(inner_radius: float, outer_radius: float, length: float, n: int = 32) -> Surface:
    """The surface of a tube along z over −L/2 … L/2 (a bushing's rubber between its sleeves) as triangles."""
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    ring = lambda r, z: np.column_stack([r * np.cos(t), r * np.sin(t), np.full(n, z)])  # noqa: E731
    L2 = length / 2
    pts = np.vstack([ring(inner_radius, -L2), ring(inner_radius, L2), ring(outer_radius, -L2), ring(outer_radius, L2)])
    k = np.arange(n)
    k1 = (k + 1) % n
    tri = []
    for a, b in ((0, 1), (2, 3), (0, 2), (1, 3)):  # inner wall, outer wall, the two end rings
        A, B = a * n, b * n
        tri += [np.column_stack([A + k, A + k1, B + k1]), np.column_stack([A + k, B + k1, B + k])]
    return Surface(pts, np.vstack(tri))

