"""Wheel rim: a parametric 3D FE wheel (16" × 7") with two UCIs, hub and bead seats (thesis ch. 6, paper D).

The section (r, z; z = wheel axis, z = 0 the rim's centre plane, +z outboard) of a drop-centre rim:
flanges (17.5 mm high) at |z| ≥ W/2, bead seats (20 mm wide, r = R_b − t … R_b, R_b = 8" = 203.2 mm),
well walls and a well at R_w = R_b − 22 mm; the disc (wheel centre) at z = ``disc_z``: a hub ring
(centre bore r_bore … r_hub, thickness ``hub_thickness``) and either N spokes (θ-sectors of
``spoke_width_deg``, pairs for "7 × 2") or, for a pressed steel wheel, a full disc with vent holes
— all generated as cylindrical boxes (:func:`components.fe.mesh.revolved_box_union_mesh`).
A cast spoke is hollow (cored): the outer sector box minus core boxes that leave walls of
``spoke_wall`` … 12 mm on every side (:data:`WALL_RANGE`, :func:`spoke_cores`, :func:`spoke_walls`).

Component frame: origin at the centre of the hub's mounting face, z = wheel axis (outboard).
Interfaces (UCI): ``hub`` — the contact annulus of the hub's inboard face, r_bore … ``hub_contact_radius``
(65 mm: where the mounting face bears on the brake-disc hat, outside the bolt circle of a 100–114.3 mm
PCD), not the whole hub face; ``bead`` — the bead-seat surfaces r = R_b of both seats (where the tyre sits). Both
have their reference point at the origin (so rims of different offset swap in a system without moving
anything) and the wheel axes. CB-UCI gives the 12 × 12 D(ω) [hub, bead].

Out-of-plane stiffness of the disc (thesis §6.2, Table 6.1): with the hub held, the bead seats'
axial stiffness D_bead[uz, uz] (kN/m, the quantity of Table 6.1's "static stiffness", its 0 Hz value)
and tilting stiffness D_bead[rx, rx] (out-of-plane torsion, kN·m/rad).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse.linalg as spla

from ..errors import InputError
from ..fe.interfaces import make_interface
from ..fe.materials import ALUMINIUM, STEEL
from ..fe.mesh import revolved_box_union_mesh
from ..fe.solid import FEModel
from ..fe.solvers import factorize, start_vector
from ..reduction.craig_bampton import Substructure, reduce_uci
from .base import take

PARAMETERS = {"rim": "rim2", "n_theta": 36, "mesh_size": 0.02, "freq_limit": 3000.0}
#: wall thickness of a cored cast-aluminium spoke [m]: the typical range of low-pressure-cast wheel walls
WALL_RANGE = (0.006, 0.012)
#: side of the square load patch on the flange face [m]: the contact of an impact-hammer tip / load cell
#: (10–20 mm), as in a measured rim stiffness; the mesh is refined to ``PATCH_SIZE / 3`` under it
PATCH_SIZE = 0.015
CACHED = True
INCH = 0.0254
# cast/forged wheel alloy and pressed wheel steel (ρ 7850 kg/m³); η = 0.003: a one-piece metal wheel
MATERIALS = {"steel": STEEL.with_(rho=7850.0, eta=0.003), "aluminium": ALUMINIUM.with_(eta=0.003)}
TWO_PI = 2 * np.pi


@dataclass(frozen=True)
class RimDesign:
    """Parameters of one wheel (lengths in m, angles in degrees)."""

    name: str
    material: str = "aluminium"
    diameter_in: float = 16.0  # bead-seat diameter
    width_in: float = 7.0  # between the flanges
    barrel_thickness: float = 0.005
    flange_height: float = 0.0175
    well_depth: float = 0.022
    disc_z: float = 0.045  # disc mid-plane (outboard of the centre plane)
    bore_radius: float = 0.033
    hub_radius: float = 0.080
    hub_thickness: float = 0.022
    n_spokes: int = 7  # 0: pressed full disc with vent holes
    spoke_pairs: bool = False  # "7 × 2": each spoke is a pair
    spoke_width_deg: float = 14.0
    spoke_thickness: float = 0.020  # axial depth of the spoke section
    spoke_wall: float = 0.0  # > 0: hollow (cored) spoke, walls spoke_wall … WALL_RANGE[1]; 0: solid
    pair_gap_deg: float = 6.0
    hub_contact_radius: float = 0.065  # outer radius of the clamped contact annulus on the mounting face
    disc_thickness: float = 0.004  # full disc (steel)
    n_holes: int = 0
    hole_width_deg: float = 20.0
    hole_r: tuple = (0.11, 0.15)

    def validate(self):
        if self.material not in MATERIALS:
            raise InputError(f"rim {self.name!r}: material {self.material!r}; use {sorted(MATERIALS)}")
        if self.n_spokes < 0 or self.n_holes < 0:
            raise InputError(f"rim {self.name!r}: spoke/hole counts must be ≥ 0")
        if self.n_spokes == 0 and self.disc_thickness <= 0:
            raise InputError(f"rim {self.name!r}: a rim without spokes needs a disc thickness > 0")
        if self.n_spokes:
            per = 360.0 / self.n_spokes
            span = self.spoke_width_deg * (2 if self.spoke_pairs else 1) + (self.pair_gap_deg if self.spoke_pairs else 0)
            if span >= per:
                raise InputError(f"rim {self.name!r}: spokes of {span:g}° do not fit {self.n_spokes} times around")
        if not 0 < self.bore_radius < self.hub_radius < self.well_radius - self.barrel_thickness:
            raise InputError(f"rim {self.name!r}: need 0 < bore radius < hub radius < well radius")
        if not self.bore_radius < self.hub_contact_radius <= self.hub_radius:
            raise InputError(f"rim {self.name!r}: the hub contact radius must lie between the bore and hub radii")
        if self.spoke_wall and self.n_spokes:
            w0, w1 = WALL_RANGE
            if not w0 - 1e-12 <= self.spoke_wall < w1:
                raise InputError(f"rim {self.name!r}: spoke wall {self.spoke_wall * 1e3:g} mm outside the cast-wall "
                                 f"range {w0 * 1e3:g} … {w1 * 1e3:g} mm")
            if self.spoke_thickness <= 2 * self.spoke_wall:
                raise InputError(f"rim {self.name!r}: spoke {self.spoke_thickness * 1e3:g} mm deep has no room for a "
                                 f"core with {self.spoke_wall * 1e3:g} mm walls")
            r0 = self.hub_radius + self.spoke_wall
            if np.radians(self.spoke_width_deg) * r0 <= 2 * self.spoke_wall * 1.05:
                raise InputError(f"rim {self.name!r}: a {self.spoke_width_deg:g}° spoke is too narrow at its root "
                                 f"for a core with {self.spoke_wall * 1e3:g} mm walls")
        return self

    @property
    def hub_face_z(self) -> float:
        """Axial position of the hub's mounting face in section coordinates: the component origin."""
        return self.disc_z - self.hub_thickness / 2

    @property
    def bead_radius(self) -> float:
        return self.diameter_in * INCH / 2

    @property
    def well_radius(self) -> float:
        return self.bead_radius - self.well_depth

    @property
    def half_width(self) -> float:
        return self.width_in * INCH / 2


def _sectors(centres_deg, width_deg):
    """θ intervals [rad] of sectors centred at ``centres_deg``, split at the 0/2π seam."""
    out = []
    for c in np.mod(np.asarray(centres_deg, float), 360.0):
        a, b = np.radians(c - width_deg / 2), np.radians(c + width_deg / 2)
        if a < 0:
            out += [(a + TWO_PI, TWO_PI), (0.0, b)]
        elif b > TWO_PI:
            out += [(a, TWO_PI), (0.0, b - TWO_PI)]
        else:
            out.append((a, b))
    return out


def _complement(intervals):
    """θ intervals of [0, 2π] not covered by ``intervals``."""
    cuts = sorted(intervals)
    out, t = [], 0.0
    for a, b in cuts:
        if a > t + 1e-12:
            out.append((t, a))
        t = max(t, b)
    if t < TWO_PI - 1e-12:
        out.append((t, TWO_PI))
    return out


def _spoke_centres(d: RimDesign) -> np.ndarray:
    """Angular centres [deg] of the individual spokes (both members of a "7 × 2" pair)."""
    centres = np.arange(d.n_spokes) * 360.0 / d.n_spokes
    if d.spoke_pairs:
        off = (d.spoke_width_deg + d.pair_gap_deg) / 2
        centres = np.concatenate([centres - off, centres + off])
    return centres


def _core_radii(d: RimDesign) -> np.ndarray:
    """Radial break points of a spoke's core, hub_radius + w … r_out − w, split geometrically so that on
    each piece the side wall r·δθ (δθ = w / r at the piece's inner radius) stays ≤ WALL_RANGE[1]."""
    w = d.spoke_wall
    r0, r1 = d.hub_radius + w, d.well_radius - d.barrel_thickness - w
    q = WALL_RANGE[1] / w
    n = max(1, int(np.ceil(np.log(r1 / r0) / np.log(q) - 1e-9)))
    return r0 * (r1 / r0) ** (np.arange(n + 1) / n)


def spoke_cores(d: RimDesign) -> list[tuple]:
    """The hollow spokes' cores as mesh holes ``[((r0, θ0, z0), (r1, θ1, z1)), …]``: per spoke, radial
    pieces of the sector box shrunk by the wall ``w`` at both radial ends, in depth (z) and, at each
    piece's inner radius, in width (its side walls thicken as r grows, within WALL_RANGE)."""
    if not (d.n_spokes and d.spoke_wall):
        return []
    w = d.spoke_wall
    zc = (d.disc_z - d.spoke_thickness / 2 + w, d.disc_z + d.spoke_thickness / 2 - w)
    rs = _core_radii(d)
    out = []
    for ra, rb in zip(rs[:-1], rs[1:]):
        width = d.spoke_width_deg - 2 * np.degrees(w / ra)
        for a, b in _sectors(_spoke_centres(d), width):
            out.append(((ra, a, zc[0]), (rb, b, zc[1])))
    return out


def spoke_walls(d: RimDesign) -> tuple[float, float]:
    """(thinnest, thickest) wall of the hollow spokes [m]: depth and end walls are ``spoke_wall``, the side
    walls r·δθ range over each core piece (exact geometry; cf. :data:`WALL_RANGE`)."""
    d = d.validate()
    if not (d.n_spokes and d.spoke_wall):
        raise InputError(f"rim {d.name!r}: solid spokes have no walls")
    rs = _core_radii(d)
    w = d.spoke_wall
    side = [w * rb / ra for ra, rb in zip(rs[:-1], rs[1:])]
    return w, max([w] + side)


def boxes(d: RimDesign):
    """Cylindrical boxes (region, (r0, θ0, z0), (r1, θ1, z1)) of the wheel."""
    t, Rb, Rw, W2 = d.barrel_thickness, d.bead_radius, d.well_radius, d.half_width
    zb = W2 - 0.02
    ring = (0.0, TWO_PI)
    out = [("rim", (Rw - t, ring[0], -zb + t), (Rw, ring[1], zb - t))]  # well
    for s in (+1, -1):
        zs = sorted([s * (zb - t), s * zb])
        out.append(("rim", (Rw - t, 0.0, zs[0]), (Rb, TWO_PI, zs[1])))  # well wall
        zs = sorted([s * zb, s * W2])
        out.append(("rim", (Rb - t, 0.0, zs[0]), (Rb, TWO_PI, zs[1])))  # bead seat
        zs = sorted([s * W2, s * (W2 + t)])
        out.append(("rim", (Rb - t, 0.0, zs[0]), (Rb + d.flange_height, TWO_PI, zs[1])))  # flange
    zh = (d.disc_z - d.hub_thickness / 2, d.disc_z + d.hub_thickness / 2)
    out.append(("rim", (d.bore_radius, 0.0, zh[0]), (d.hub_radius, TWO_PI, zh[1])))  # hub ring
    r_out = Rw - t
    if d.n_spokes:
        zs = (d.disc_z - d.spoke_thickness / 2, d.disc_z + d.spoke_thickness / 2)
        for a, b in _sectors(_spoke_centres(d), d.spoke_width_deg):
            out.append(("rim", (d.hub_radius, a, zs[0]), (r_out, b, zs[1])))
    else:
        zs = (d.disc_z - d.disc_thickness / 2, d.disc_z + d.disc_thickness / 2)
        r0, r1 = d.hole_r
        if d.n_holes:
            holes = _sectors(np.arange(d.n_holes) * 360.0 / d.n_holes + 180.0 / d.n_holes, d.hole_width_deg)
            out.append(("rim", (d.hub_radius, 0.0, zs[0]), (r0, TWO_PI, zs[1])))
            for a, b in _complement(holes):
                out.append(("rim", (r0, a, zs[0]), (r1, b, zs[1])))
            out.append(("rim", (r1, 0.0, zs[0]), (r_out, TWO_PI, zs[1])))
        else:
            out.append(("rim", (d.hub_radius, 0.0, zs[0]), (r_out, TWO_PI, zs[1])))
    return out


def _box_volume(lo, hi) -> float:
    return 0.5 * (hi[0] ** 2 - lo[0] ** 2) * (hi[1] - lo[1]) * (hi[2] - lo[2])


def volume(design: RimDesign) -> float:
    """Exact volume of the cylindrical boxes less the spoke cores, ½(r₁² − r₀²)(θ₁ − θ₀)(z₁ − z₀) each (the
    FE mesh is a polygon)."""
    d = design.validate()
    return float(sum(_box_volume(*b) for _, *b in boxes(d)) - sum(_box_volume(*c) for c in spoke_cores(d)))


def mass(design: RimDesign) -> float:
    return MATERIALS[design.material].rho * volume(design)


def patch_angles(d: RimDesign) -> tuple[float, float]:
    """Angular positions [deg] of the flange load patches: on a spoke (or a vent hole's bridge, 0°) and
    midway to the next."""
    return 0.0, 180.0 / max(d.n_spokes, d.n_holes, 1)


def patch_radius(d: RimDesign) -> float:
    """Radius of the load patch centre: the middle of the outboard flange face (R_b − t … R_b + flange)."""
    return d.bead_radius + (d.flange_height - d.barrel_thickness) / 2


def _patch_refinement(d: RimDesign, patch: float, h_patch: float, angles_deg) -> list[tuple]:
    """Mesh refinement ranges (axis, lo, hi, h_local) in (r, θ, z): h_patch under each square patch of side
    ``patch`` (its edges become grid lines), 2·h_patch over one patch width either side, h_patch through
    the flange's radial height and thickness."""
    rp = patch_radius(d)
    t, W2, Rb = d.barrel_thickness, d.half_width, d.bead_radius
    if patch > d.flange_height + t:
        raise InputError(f"rim {d.name!r}: a {patch * 1e3:g} mm load patch does not fit the flange face "
                         f"({(d.flange_height + t) * 1e3:g} mm high)")
    out = [(0, Rb - t, Rb + d.flange_height, h_patch), (0, rp - patch / 2, rp + patch / 2, h_patch),
           (2, W2, W2 + t, h_patch)]
    half = patch / (2 * rp)
    for a0 in np.radians(np.asarray(angles_deg, float)):
        for half_width, size in ((half, h_patch / rp), (3 * half, 2 * h_patch / rp)):
            lo, hi = a0 - half_width, a0 + half_width
            for a, b in ((lo, hi),) if lo >= 0 and hi <= TWO_PI else (((lo % TWO_PI, TWO_PI), (0.0, hi % TWO_PI))):
                out.append((1, a, b, size))
    return out


def build(design: RimDesign, n_theta: int = 72, h: float = 0.02, order: int = 2, patch: float | None = PATCH_SIZE,
          h_patch: float | None = None) -> Substructure:
    """The wheel as a substructure (interfaces hub, bead).

    Parameters
    ----------
    design : RimDesign
    n_theta : int
        Elements around the wheel (at least; spoke and core edges add grid lines).
    h : float
        Element size in r and z [m].
    order : int
        Element order (2: triquadratic hexahedra).
    patch : float or None
        Side [m] of the square flange load patches (:func:`flange_load`) at :func:`patch_angles`, whose
        edges become grid lines and around which the mesh is refined; None: no refinement (a rim in a
        system, where only the interfaces matter).
    h_patch : float, optional
        Element size under the patch [m]; default ``patch / 3``.
    """
    d = design.validate()
    # the contact annulus's edge is a grid line
    refine = [(0, d.bore_radius, d.hub_contact_radius, h)]
    if patch is not None:
        refine += _patch_refinement(d, patch, h_patch or patch / 3, patch_angles(d))
    md = revolved_box_union_mesh(boxes(d), (h, TWO_PI / n_theta, h), holes=spoke_cores(d), refine=refine)
    z0 = d.hub_face_z  # the component frame has its origin at the hub mounting face, z = wheel axis (outboard)
    md.mesh = type(md.mesh)(np.ascontiguousarray(md.mesh.p - np.array([[0.0], [0.0], [z0]])), md.mesh.t,
                            _subdomains=md.mesh._subdomains)
    model = FEModel(md, {"rim": MATERIALS[d.material]}, order=order)
    tol = 1e-7

    def hub(x, y, z):  # the contact annulus r_bore … hub_contact_radius of the mounting face
        r = np.hypot(x, y)
        return (np.abs(z) < tol) & (r <= d.hub_contact_radius + tol)

    zb, W2, Rb = d.half_width - 0.02, d.half_width, d.bead_radius

    def bead(x, y, z):  # vertices at R_b and the polygon's mid-side nodes just inside it
        r = np.hypot(x, y)
        on = r > Rb * np.cos(np.pi / n_theta) - tol
        return on & (r < Rb + tol) & (np.abs(z + z0) >= zb - tol) & (np.abs(z + z0) <= W2 + tol)

    # both reference points at the hub face centre: rims of different offset swap without re-placing
    # the tyre; rotations are about that point
    ifaces = [make_interface(model, "hub", where=hub, ref_point=(0.0, 0.0, 0.0)),
              make_interface(model, "bead", where=bead, ref_point=(0.0, 0.0, 0.0))]
    return Substructure(d.name, model, ifaces)


def disc_stiffness(D: np.ndarray) -> dict[str, np.ndarray]:
    """Out-of-plane stiffness of the disc from the 12 × 12 D with the hub held: the rigid bead-seat ring's
    axial [N/m] and tilting [N·m/rad] stiffness."""
    D = np.asarray(D)
    return {"axial": D[..., 8, 8], "tilting": D[..., 9, 9]}


def flange_load(sub: Substructure, design: RimDesign, angle_deg: float, patch: float = PATCH_SIZE) -> np.ndarray:
    """Consistent nodal forces of a unit total axial force spread uniformly over a square ``patch`` × ``patch``
    [m] of the outboard flange face, centred at :func:`patch_radius` and ``angle_deg`` — the contact of an
    impact-hammer tip (a point force has no mesh-converged stiffness in 3D elasticity)."""
    d = design
    zf = d.half_width + d.barrel_thickness - d.hub_face_z
    a0, rp = np.radians(angle_deg), patch_radius(d)

    def face(x, y, z):
        dth = np.angle(np.exp(1j * (np.arctan2(y, x) - a0)))
        return (np.abs(z - zf) < 1e-7) & (np.abs(np.hypot(x, y) - rp) <= patch / 2 + 1e-7) & \
            (np.abs(dth) <= patch / (2 * rp) + 1e-9)

    try:
        f = sub.model.traction_load(face, (0.0, 0.0, 1.0))
    except InputError:
        raise InputError(f"rim {d.name!r}: no flange facet inside the {patch * 1e3:g} mm patch at {angle_deg:g}°: "
                         "build the rim with this patch (rim.build(..., patch=...))") from None
    return f / f.sum()


def flange_stiffness(sub: Substructure, design: RimDesign, f_hz, angles_deg=None, freq_limit: float = 3000.0,
                     patch: float = PATCH_SIZE):
    """Axial dynamic stiffness [N/m] of the outboard flange with the hub's contact annulus held: total
    force over the work-conjugate mean displacement of a square ``patch`` (:func:`flange_load`), on a
    spoke (0°) and midway to the next — the out-of-plane disc stiffness of Table 6.1 at 0 Hz (paper D's
    exact load case is not in the thesis text; docs/rim.md).

    Modal superposition of the hub-clamped modes below ``freq_limit`` plus the static residual of the
    rest (exact at 0 Hz; uniform loss factor, so the modes decouple):
    Fᵀu = Σ (φᵀF)² / (ω_n²(1 + iη) − ω²) + (FᵀK⁻¹F − Σ (φᵀF)²/ω_n²) / (1 + iη).
    Returns (n_f, n_angles) complex.
    """

    m = sub.model
    d = design
    if angles_deg is None:
        angles_deg = patch_angles(d)
    free = np.setdiff1d(np.arange(m.ndof), FEModel.dofs_of(sub.interfaces[0].nodes))
    K, M = m.K[free][:, free].tocsc(), m.M[free][:, free].tocsc()
    eta = m.uniform_eta() or 0.0
    fac = factorize(K, "spd")
    F = np.column_stack([flange_load(sub, d, a, patch)[free] for a in angles_deg])
    static = np.einsum("ia,ia->a", F, fac.solve(F))
    f_hz = np.atleast_1d(np.asarray(f_hz, float))
    if not f_hz.any():  # 0 Hz only: the modal sum and the residual add up to the static compliance exactly
        return np.tile((1 + 1j * eta) / static, (f_hz.size, 1))
    op = spla.LinearOperator(K.shape, matvec=fac.solve, dtype=float)
    lam = (2 * np.pi * freq_limit) ** 2
    k = 16
    while True:
        w2, phi = spla.eigsh(K, k=k, M=M, sigma=0.0, which="LM", OPinv=op, tol=1e-9, v0=start_vector(K.shape[0]))
        if w2.max() > lam or k >= 256:
            break
        k *= 2
    keep = w2 <= lam
    pf = phi[:, keep].T @ F  # (n_modes, n_angles)
    w2 = w2[keep]
    res = static - np.einsum("ma,m->a", pf**2, 1.0 / w2)
    out = []
    for f in f_hz:
        w = 2 * np.pi * f
        out.append(1.0 / (np.einsum("ma,m->a", pf**2, 1.0 / (w2 * (1 + 1j * eta) - w * w)) + res / (1 + 1j * eta)))
    return np.array(out)


#: generated designs for the five rims of thesis Table 6.1: geometry chosen for the table's mass (±10 %); the
#: stiffness follows from it (docs/rim.md). The aluminium spokes are cored cast sections (walls 6–12 mm,
#: WALL_RANGE), the outer section (width, depth) and the wall chosen for the mass; the barrels are
#: unchanged from the mass fit. rim1 is a pressed steel disc.
DESIGNS = {
    "rim1": RimDesign("rim1", "steel", barrel_thickness=0.0023, n_spokes=0, disc_thickness=0.0042,
                      hub_thickness=0.0042, hub_radius=0.085, disc_z=0.040, n_holes=8, hole_width_deg=16.0,
                      hole_r=(0.115, 0.150)),
    "rim2": RimDesign("rim2", barrel_thickness=0.0062, spoke_width_deg=16.0, spoke_thickness=0.026,
                      spoke_wall=0.006),
    "rim3": RimDesign("rim3", barrel_thickness=0.0076, spoke_width_deg=24.0, spoke_thickness=0.034,
                      spoke_wall=0.008, hub_thickness=0.026),
    "rim4": RimDesign("rim4", barrel_thickness=0.0072, spoke_pairs=True, spoke_width_deg=12.0, pair_gap_deg=5.0,
                      spoke_thickness=0.026, spoke_wall=0.006),
    "rim5": RimDesign("rim5", n_spokes=10, barrel_thickness=0.0062, spoke_width_deg=12.0, spoke_thickness=0.024,
                      spoke_wall=0.006),
}


def design(name: str, **changes) -> RimDesign:
    if name not in DESIGNS:
        raise InputError(f"unknown rim {name!r}; the package ships {', '.join(DESIGNS)}")
    return replace(DESIGNS[name], **changes) if changes else DESIGNS[name]


def make(parameters: dict, name: str = "rim"):
    """A shipped rim design (``rim`` = rim1 … rim5), CB-UCI reduced (modes below ``freq_limit``)."""
    p = take(parameters, PARAMETERS, f"component {name!r}")
    d = design(p["rim"])
    return reduce_uci(build(d, n_theta=int(p["n_theta"]), h=p["mesh_size"], patch=None), p["freq_limit"], name)
