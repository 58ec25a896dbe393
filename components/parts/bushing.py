"""Rubber bushing: rubber bonded between a rigid inner and a rigid outer sleeve (thesis ch. 5, paper C).

Two undeformed coupling interfaces, ``inner`` and ``outer``, both with their reference point at the
bushing centre and the bushing frame as axes (axis = local z). The rubber section in the r–z
plane (a ≤ r ≤ b, bonded to the sleeves along r = a and r = b) is meshed with P2 triangles and
solved per Fourier harmonic (:mod:`components.fe.axisym`): n = 0 carries axial (t_z) and torsion
(φ_z), n = 1 radial (t_x, t_y) and tilting/conical (φ_x, φ_y) motion and their coupling.

The 12 × 12 interface dynamic stiffness is exact for the FE model — no modal truncation, which
the rubber's frequency-dependent, non-proportional damping would not allow (thesis §5.1). Per
harmonic the constrained sleeve nodes follow the rigid sleeve coordinates q (four per harmonic)
and the rest (displacements and pressure) is condensed,

    D_q(ω) = A_qq(ω) − A_qi(ω) A_ii(ω)⁻¹ A_iq(ω),
    A(ω) = G*(ω) A_dev + B + C / K − ω² ρ M        (mixed u–p; pure displacement: K A_vol),

each A_k assembled once, so a frequency line is one sparse complex-symmetric factorisation per
harmonic (two per line). The 12 × 12 D is then assembled from the harmonic blocks,
D = Σ_h E_hᵀ D_h E_h, the n = 1 block entering twice (x–φ_y and, turned by 90°, y–φ_x).
With F = D U + T (thesis Eq 5.1) and no internal loads, T = 0.

As a part (:func:`make`, system files ``model = "bushing"``): the geometry is required; ``n_radial``
(default 6: < 1 % from the converged stiffness, docs/bushing.md), ``rubber = {...}`` (a rubber model's
parameters, default :func:`components.fe.rubber.default_rubber`), ``f_max`` and ``rubber_range`` (the
reduced form's validity) are optional; ``rubber.NAME`` and ``loss_scale`` are its tunables.
"""
from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import skfem

from ..contract import check_load_case, uci_interfaces
from ..errors import InputError
from ..fe.axisym import HarmonicFE, rigid_sleeve_map, volume
from ..fe.mesh import annulus_surface, max_elements as mesh_limit
from ..fe.rubber import Rubber, default_rubber, from_parameters, split_coefficients
from ..fe.solvers import CondensedPencil
from .base import REQUIRED, number, take
from .bushing_reduced import ReducedBushing, reduce_bushing

PARAMETERS = {"inner_radius": REQUIRED, "outer_radius": REQUIRED, "length": REQUIRED, "n_radial": 6, "rubber": None,
              "f_max": 2000.0, "rubber_range": None}
CACHED = True  # the reduced form takes a few seconds to build and is deterministic in the parameters

FORMAT = "uci-bushing/1"
INTERFACES = ("inner", "outer")
#: 12×12 index and sign of each harmonic coordinate (inner sleeve: 0–5, outer: 6–11)
_MAPS = {
    "n0": ([2, 5, 8, 11], [1, 1, 1, 1]),  # (t_z, φ_z) inner, outer
    "n1x": ([0, 4, 6, 10], [1, 1, 1, 1]),  # (t_x, φ_y)
    "n1y": ([1, 3, 7, 9], [1, -1, 1, -1]),  # (t_y, −φ_x): the x problem turned by +90° about z
}
#: inner-sleeve driving-point terms: (row, column) in the 12×12 D
TERMS = {"axial": (2, 2), "radial": (0, 0), "torsion": (5, 5), "conical": (4, 4)}


def _selection(which: str) -> np.ndarray:
    idx, sign = _MAPS[which]
    E = np.zeros((4, 12))
    E[np.arange(4), idx] = sign
    return E


@dataclass(frozen=True)
class Profile:
    """Free end surfaces of the rubber section: axial recess [m] of each end face from ±L/2 as a
    piecewise-linear function of r, given as ((r, recess), ...) points covering [a, b].

    A chamfer at the outer sleeve is ((a, 0), (b, c)); a voided (concave) end ((a, 0), (r_m, d),
    (b, 0)). ``bottom`` defaults to the mirror image of ``top`` (a mid-plane-symmetric bushing).
    """

    top: tuple = ()
    bottom: tuple | None = None

    def recess(self, r: np.ndarray, a: float, b: float, L: float):
        def one(points, label):
            if not points:
                return np.zeros_like(r)
            pts = np.asarray(points, float)
            if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
                raise InputError(f"bushing profile {label}: give ≥ 2 (r, recess) points")
            if np.any(np.diff(pts[:, 0]) <= 0):
                raise InputError(f"bushing profile {label}: radii must increase")
            if pts[0, 0] > a + 1e-12 * b or pts[-1, 0] < b - 1e-12 * b:
                raise InputError(f"bushing profile {label}: points span r = {pts[0, 0]:g}…{pts[-1, 0]:g} m "
                                 f"but must cover the rubber a = {a:g} … b = {b:g} m")
            d = np.interp(r, pts[:, 0], pts[:, 1])
            if np.any(d < 0):
                raise InputError(f"bushing profile {label}: recesses must be ≥ 0")
            return d

        top = one(self.top, "top")
        bot = one(self.top if self.bottom is None else self.bottom, "bottom")
        if np.any(top + bot >= 0.95 * L):
            raise InputError("bushing profile: end recesses leave less than 5 % of the length L somewhere")
        return L / 2 - top, -L / 2 + bot


MAX_ELEMENTS = 20_000  # section triangles (the default bushing has 432, n_radial = 12 on a shipped wall 1728);
# ~120 000 unknowns per harmonic. Measured: a 0.1 mm wall (43 200 triangles) ran 4.8 s and 2 GB a line, 40 min
# for a 500-line table; raise UCI_MAX_ELEMENTS (or Bushing(max_elements=...)) for such a part on purpose


def section_mesh(a: float, b: float, L: float, profile: Profile | None = None, n_radial: int = 8,
                 n_axial: int | None = None) -> skfem.MeshTri:
    """Triangle mesh of the rubber section, graded (cosine spacing) towards the sleeves and the
    ends where the bonded-edge stress concentrates; end faces follow ``profile``."""
    if n_axial is None:
        n_axial = max(8, int(np.ceil(n_radial * L / (b - a) / 2.0)) * 2)
    n_half = max(1, (int(n_axial) + 1) // 2)
    s = 0.5 * (1 - np.cos(np.linspace(0, np.pi, n_radial + 1)))
    t = 0.5 * (1 - np.cos(np.linspace(0, np.pi / 2, n_half + 1)))  # 0 … ½: the lower half
    half = skfem.MeshTri.init_tensor(a + (b - a) * s, t)
    # mirror the lower half about the mid-plane (t = ½) so that the triangulation itself is
    # mid-plane symmetric: a symmetric bushing then has exactly no radial–conical coupling
    p2 = np.hstack([half.p, np.vstack([half.p[0], 1.0 - half.p[1]])])
    t2 = np.hstack([half.t, half.t[[0, 2, 1]] + half.nvertices])  # mirrored: keep counter-clockwise order
    key = np.round(p2 / np.array([[b], [1.0]]) * 1e10).astype(np.int64)
    _, first, inv = np.unique(key.T, axis=0, return_index=True, return_inverse=True)
    m = skfem.MeshTri(np.ascontiguousarray(p2[:, first]), np.ascontiguousarray(inv.ravel()[t2]))
    r, tt = m.p
    z_hi, z_lo = (profile or Profile()).recess(r, a, b, L)
    return skfem.MeshTri(np.vstack([r, z_lo + (z_hi - z_lo) * tt]), m.t)


def harmonic_condensation(fe: HarmonicFE, a: float, b: float) -> CondensedPencil:
    """One harmonic's matrices with the bonded nodes on the sleeves r = a, b following the four rigid
    sleeve coordinates q (two per sleeve, :func:`components.fe.axisym.rigid_sleeve_map`)."""
    r, z = fe.nodes.T
    scale = b - a
    sleeves = [np.flatnonzero(np.abs(r - a) < 1e-9 * scale), np.flatnonzero(np.abs(r - b) < 1e-9 * scale)]
    rows, cols, vals = [], [], []
    for s, nodes in enumerate(sleeves):
        if nodes.size < 2:
            raise InputError("bushing mesh: a sleeve has fewer than two bonded nodes")
        T = rigid_sleeve_map(r[nodes], z[nodes], fe.n)  # (k, 3, 2)
        for c in range(3):
            for j in range(2):
                nz = np.abs(T[:, c, j]) > 0
                rows.append(fe.u_dofs[nodes[nz], c]), cols.append(np.full(nz.sum(), 2 * s + j))
                vals.append(T[nz, c, j])
    gamma = np.unique(np.concatenate([fe.u_dofs[n].ravel() for n in sleeves]))
    inner = np.setdiff1d(np.arange(fe.ndof), gamma)
    Tg = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(fe.ndof, 4))
    cp = CondensedPencil.from_matrices(list(fe.matrices.values()), inner, gamma, Tg[gamma],
                                       well_scaled=True)  # pressure scaled by |G*|: see components.fe.rubber.split_coefficients
    cp.names = list(fe.matrices)
    return cp


class Bushing:
    """Cylindrical rubber bushing between rigid sleeves, as a contract component.

    Parameters
    ----------
    inner_radius, outer_radius : a < b [m], the bonded radii
    length : L [m], the axial length of the rubber (sleeves bonded over −L/2 … L/2)
    material : a :class:`components.fe.rubber.Rubber` (default: :func:`~components.fe.rubber.default_rubber`)
    profile : optional :class:`Profile` of the free end faces (chamfers, voided ends)
    n_radial : elements across the rubber wall (the axial count follows the aspect ratio)
    mixed : Taylor–Hood u–p (default) or pure displacement P2 (locks as ν → ½; for comparison)
    """

    def __init__(self, inner_radius: float, outer_radius: float, length: float, material: Rubber | None = None,
                 profile: Profile | None = None, name: str = "bushing", n_radial: int = 6,
                 n_axial: int | None = None, mixed: bool = True, max_elements: int | None = None):
        a, b, L = (float(x) for x in (inner_radius, outer_radius, length))
        if not all(np.isfinite([a, b, L])):
            raise InputError(f"bushing {name!r}: radii and length must be finite numbers")
        if not a > 0:
            raise InputError(f"bushing {name!r}: inner radius {a} m must be > 0 (the inner sleeve needs a surface)")
        if not a < b:
            raise InputError(f"bushing {name!r}: inner radius {a} m must be smaller than outer radius {b} m")
        if not L > 0:
            raise InputError(f"bushing {name!r}: length {L} m must be > 0")
        if int(n_radial) < 1:
            raise InputError(f"bushing {name!r}: n_radial must be ≥ 1")
        n_ax = int(n_axial) if n_axial is not None else max(8, int(np.ceil(int(n_radial) * L / (b - a) / 2.0)) * 2)
        n_el = 2 * int(n_radial) * n_ax
        max_elements = mesh_limit(MAX_ELEMENTS) if max_elements is None else max_elements
        if n_el > max_elements:  # before meshing: a 0.1 µm wall once asked for 24 GB
            raise InputError(f"bushing {name!r}: a {b - a:.3g} m rubber wall over a {L:g} m length with n_radial = "
                             f"{int(n_radial)} needs {n_el:.3g} section elements (~{6 * n_el:.2g} unknowns per "
                             f"harmonic), more than the limit {max_elements:.3g}; check the radii (a degenerate wall?) "
                             "or raise the limit (Bushing(max_elements=...) or UCI_MAX_ELEMENTS)")
        self.name = name
        self.inner_radius, self.outer_radius, self.length = a, b, L
        self.profile = profile
        self.mixed = bool(mixed)
        self.mesh = section_mesh(a, b, L, profile, int(n_radial), n_axial)
        self.n_radial, self.n_axial = int(n_radial), n_axial
        self.volume = volume(self.mesh)
        self.harmonics = {n: harmonic_condensation(HarmonicFE(self.mesh, n, self.mixed), a, b) for n in (0, 1)}
        self._init_common(material)

    def _init_common(self, material):
        self.interfaces = uci_interfaces([{"name": k, "ref_point": [0.0, 0.0, 0.0]} for k in INTERFACES])
        self._E = {k: _selection(k) for k in _MAPS}
        self.loss_scale = 1.0
        self._memo = None  # (key, the last D(ω) grid)
        self.set_material(material or default_rubber())

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_memo"] = None
        return state

    # -- material -------------------------------------------------------------------------------
    def set_material(self, material: Rubber) -> None:
        if not isinstance(material, Rubber):
            raise InputError(f"bushing {self.name!r}: material must be a components.fe.rubber model, got {material!r}")
        self.material = material
        self._memo = None

    @property
    def mass(self) -> float:
        """Rubber mass ρV [kg] (the sleeves are rigid and massless here)."""
        return self.material.rho * self.volume

    @property
    def n_dofs(self) -> int:
        return 12

    @property
    def load_cases(self) -> tuple[str, ...]:
        return ()

    def reference_stiffness(self) -> np.ndarray:
        return np.zeros(12)  # D itself never vanishes: the sleeves are bonded through the rubber

    def close(self) -> None:
        pass

    @property
    def ndof(self) -> int:
        return sum(h.n_inner + 4 for h in self.harmonics.values())

    def shear_modulus(self, f_hz) -> np.ndarray:
        G = np.asarray(self.material.shear_modulus(f_hz), complex)
        return G.real + 1j * self.loss_scale * G.imag

    # -- the contract ---------------------------------------------------------------------------
    def condense(self, f_hz: float, g=None):
        """One line: the 12 × 12 D(ω) and T(ω) = 0 (no internal loads)."""
        f_hz = float(f_hz)
        if not (np.isfinite(f_hz) and f_hz >= 0):
            raise InputError(f"bushing {self.name!r}: frequency {f_hz} Hz must be ≥ 0")
        m = self.material
        c = split_coefficients(complex(self.shear_modulus(f_hz)), m.bulk_modulus, m.rho, f_hz, self.mixed)
        D0 = self.harmonics[0].condense(c)
        D1 = self.harmonics[1].condense(c)
        E = self._E
        D = E["n0"].T @ D0 @ E["n0"] + E["n1x"].T @ D1 @ E["n1x"] + E["n1y"].T @ D1 @ E["n1y"]
        return D, np.zeros(12, complex)

    def dynamic_stiffness(self, f_hz, load: str | None = None, progress: bool = False):
        """D (n_f, 12, 12) and T (n_f, 12) for frequencies in Hz; memoised on the last grid."""
        check_load_case(self, load)
        f_hz = np.atleast_1d(np.asarray(f_hz, float))
        key = (f_hz.tobytes(), json.dumps(self.material.parameters()), self.loss_scale)
        memo = self._memo
        if memo is not None and memo[0] == key:
            return memo[1]
        self.material.shear_modulus(f_hz)  # a table that does not cover the grid fails before any solve
        D = np.empty((len(f_hz), 12, 12), complex)
        it = range(len(f_hz))
        if progress:
            from tqdm import tqdm

            it = tqdm(it, desc=f"bushing {self.name}", unit="line", leave=False)
        for k in it:
            D[k] = self.condense(f_hz[k])[0]
        out = (D, np.zeros((len(f_hz), 12), complex))
        self._memo = (key, out)
        return out

    def terms(self, f_hz) -> dict[str, np.ndarray]:
        """Inner-sleeve driving-point terms [N/m, N·m/rad]: axial, radial, torsion, conical."""
        D, _ = self.dynamic_stiffness(f_hz)
        return {k: D[:, i, j] for k, (i, j) in TERMS.items()}

    # -- tunable parameters (the FMU's) ----------------------------------------------------------
    def tunable_parameters(self) -> dict[str, float]:
        p = {"loss_scale": self.loss_scale}
        for k, v in self.material.parameters().items():
            if isinstance(v, (int, float)) and k not in ("model",):
                p[f"rubber.{k}"] = float(v)
        return p

    def set_parameters(self, values: dict[str, float]) -> None:
        """Set ``loss_scale`` and ``rubber.<name>`` parameters (validated by the material model)."""
        params = self.material.parameters()
        changed = False
        for k, v in values.items():
            if k == "loss_scale" or (k.startswith("rubber.") and k[7:] in params):
                v = number(v, k, f"bushing {self.name!r}", positive=False)
            if k == "loss_scale":
                if not (np.isfinite(v) and v >= 0):
                    raise InputError(f"bushing {self.name!r}: loss_scale={v} must be ≥ 0 (a negative one is active)")
                changed |= v != self.loss_scale
                self.loss_scale = float(v)
            elif k.startswith("rubber.") and k[7:] in params:
                changed |= params[k[7:]] != v
                params[k[7:]] = float(v)
            else:
                raise InputError(f"bushing {self.name!r}: unknown parameter {k!r}")
        if changed:
            self.set_material(from_parameters(params))

    def reduced(self, f_max: float = 2000.0, rubber_range: dict | None = None, tol: float = 1e-8):
        """The accuracy-controlled reduced form (:func:`components.parts.bushing_reduced.reduce_bushing`)."""
        return reduce_bushing(self, f_max, rubber_range, tol)

    # -- file form (matrices, no mesh; written by components.formats) --------------------------------
    def to_arrays(self) -> tuple[dict, dict]:
        """(meta, arrays) of the file form: the split harmonic matrices and the material."""
        meta = {"format": FORMAT, "name": self.name, "mixed": self.mixed, "material": self.material.parameters(),
                "geometry": {"inner_radius": self.inner_radius, "outer_radius": self.outer_radius,
                             "length": self.length, "volume": self.volume}, "loss_scale": self.loss_scale}
        arrays = {}
        for n, h in self.harmonics.items():
            meta[f"names{n}"] = h.names
            for k, name in enumerate(h.names):
                A = h.ii[k]
                arrays.update({f"h{n}_{name}_data": A.data, f"h{n}_{name}_indices": A.indices,
                               f"h{n}_{name}_indptr": A.indptr, f"h{n}_{name}_iq": h.iq[k], f"h{n}_{name}_qq": h.qq[k]})
        return meta, arrays

    @classmethod
    def from_arrays(cls, meta: dict, arrays: dict) -> "Bushing":
        """The inverse of :meth:`to_arrays`."""
        self = cls.__new__(cls)
        self.name, self.mixed = meta["name"], meta["mixed"]
        g = meta["geometry"]
        self.inner_radius, self.outer_radius, self.length = g["inner_radius"], g["outer_radius"], g["length"]
        self.volume, self.profile, self.mesh = g["volume"], None, None
        self.harmonics = {}
        for n in (0, 1):
            names = meta[f"names{n}"]
            h = CondensedPencil(
                [sp.csr_matrix((arrays[f"h{n}_{k}_data"], arrays[f"h{n}_{k}_indices"], arrays[f"h{n}_{k}_indptr"]))
                 for k in names], [arrays[f"h{n}_{k}_iq"] for k in names], [arrays[f"h{n}_{k}_qq"] for k in names],
                well_scaled=True)
            h.names = names
            self.harmonics[n] = h
        self._init_common(from_parameters(meta["material"]))
        self.loss_scale = float(meta.get("loss_scale", 1.0))
        return self


def make(parameters: dict, name: str = "bushing") -> ReducedBushing:
    """A bushing from system-file parameters: geometry, ``n_radial``, ``rubber = {model, ...}``, the reduced
    form's validity ``f_max`` [Hz] and ``rubber_range`` (factors, ``bushing_reduced.DEFAULT_RANGE``).
    Systems get the reduced form (:mod:`components.parts.bushing_reduced`), validated against this FE model
    to 1e-8; its tunables are ``rubber.NAME`` and ``loss_scale``."""
    where = f"component {name!r}"
    p = take(parameters, PARAMETERS, where)
    for k in ("inner_radius", "outer_radius", "length"):
        number(p[k], k, where)
    mat = p["rubber"]
    if mat is None:
        material = default_rubber()
    else:
        if not isinstance(mat, dict):
            raise InputError(f"{where}: rubber must be a table {{model = ..., ...}}, got {mat!r}")
        try:
            material = from_parameters(dict(mat, name=mat.get("name", name)))
        except (KeyError, TypeError) as exc:
            raise InputError(f"{where}: rubber table {mat!r} is incomplete ({exc})") from None
    fe = Bushing(p["inner_radius"], p["outer_radius"], p["length"], material, name=name, n_radial=int(p["n_radial"]))
    return fe.reduced(float(p["f_max"]), p["rubber_range"])


def surface(parameters: dict, name: str = "bushing"):
    """The rubber tube between the sleeves (along the bushing's z axis, −L/2 … L/2) for a view."""
    p = take(parameters, PARAMETERS, f"component {name!r}")
    a, b, L = (number(p[k], k, f"component {name!r}") for k in ("inner_radius", "outer_radius", "length"))
    return annulus_surface(a, b, L)
