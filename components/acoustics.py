"""A box-shaped air cavity with rigid walls, by its closed-form modes, driven by the motion of its walls.

The interior-noise model of a receiver: noise transfer functions (NTFs) p/F from the receiver's interface
DOFs to target points in the cavity. :func:`wall_coupling` says how a structure's motion drives the air
(one way); :func:`with_cavity` couples a reduced structure and the air both ways — the air's stiffness and
mass load the panel — into one reduced model whose output is the pressure at the targets.

Modes of a rigid-walled box [x₀, x₀ + L] (each axis):

    ψ_m(x) = Π_a cos(n_a π (x_a − x₀,a) / L_a),   k_m² = Σ_a (n_a π / L_a)²,   N_m = ∫ψ_m² dV = V Π_a ε_a,

ε = 1 for n_a = 0, 1/2 otherwise. With a complex sound speed c̃² = c²(1 + iη) (a loss factor η of the air
and trim) the Helmholtz equation ∇²p + (ω/c̃)² p = 0 with the wall condition ∂p/∂n = −ρ a·n gives, for an
inward normal wall displacement u_n (e^{+iωt}),

    p(x) = Σ_m ψ_m(x) P_m,   P_m = −ρ c̃² ω² c_m / (N_m (c̃² k_m² − ω²)),   c_m = ∫_S ψ_m u_n dS.

m = 0 (ψ = 1) is the cavity's compliance: P₀ = ρc̃² ΔV/V for a volume ΔV pushed in, the static
pressure rise of a closed box. A rigid motion of the whole enclosure moves every wall; its coupling is
c_m = −∫_V ∇ψ_m · u dV (divergence theorem, ∇·u = 0), so a translation makes the gradient p = −ρ a·x of an
accelerated box of air and no volume change.

A structure that forms part of the wall (a floor panel) couples through c_m = ∫_panel ψ_m u_n dS, and the
rest of the enclosure is taken to move with the structure's rigid-body part: with r = (RᵀMR)⁻¹RᵀM u the
mass-weighted rigid-body fit of the structure's displacement u,

    c = Ψ_qᵀ B u + (H − Ψ_qᵀ B R) r

(B: the panel's normal displacement at facet quadrature points times their weights; H: the enclosure's
rigid-motion coupling above). A rigid motion u = R r gives c = H r, as it must.

Examples
--------
>>> import numpy as np
>>> cav = BoxCavity(origin=(0, 0, 0), lengths=(2.0, 1.0, 1.0), f_max=200.0)
>>> round(float(cav.f_hz[1]), 2)  # first longitudinal mode c / 2L
85.8
>>> p = cav.pressure([1.0], np.eye(cav.n_modes)[:1] * 1e-6, [(1.0, 0.5, 0.5)])  # ΔV = 1 cm³ at 1 Hz
>>> round(float(p.real[0, 0, 0]), 1)  # ≈ ρc²ΔV/V = 142 kPa × 1e-6 / 2
0.1
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import skfem

from .errors import InputError
from .fe.interfaces import rigid_modes
from .reduction.reduced_model import ReducedModel

RHO_AIR = 1.204  # kg/m³, air at 20 °C, 101.325 kPa
C_AIR = 343.2  # m/s, air at 20 °C


@dataclass
class BoxCavity:
    """Rigid-walled rectangular cavity [origin, origin + lengths] with every mode below ``f_max`` [Hz].

    ``eta`` is the loss factor of the air with its absorbing trim (c̃² = c²(1 + iη)): η = 2ζ of the acoustic
    modes, η ≈ 2.2 / (f T₆₀) from a reverberation time.
    """

    origin: tuple
    lengths: tuple
    f_max: float
    c: float = C_AIR
    rho: float = RHO_AIR
    eta: float = 0.1
    n: np.ndarray = field(init=False, repr=False)  # (m, 3) mode indices

    def __post_init__(self):
        self.origin = np.asarray(self.origin, float).reshape(3)
        self.lengths = np.asarray(self.lengths, float).reshape(3)
        if not (np.all(np.isfinite(self.lengths)) and np.all(self.lengths > 0)):
            raise InputError(f"cavity: lengths {self.lengths.tolist()} must be > 0 [m]")
        for k in ("f_max", "c", "rho"):
            v = getattr(self, k)
            if not (np.isfinite(v) and v > 0):
                raise InputError(f"cavity: {k} = {v!r} must be > 0")
        if not (np.isfinite(self.eta) and self.eta >= 0):
            raise InputError(f"cavity: loss factor {self.eta!r} must be ≥ 0 (a negative one is active)")
        kmax = 2 * np.pi * self.f_max / self.c
        top = np.floor(kmax * self.lengths / np.pi).astype(int)
        grid = np.stack(np.meshgrid(*(np.arange(t + 1) for t in top), indexing="ij"), -1).reshape(-1, 3)
        k2 = ((grid * np.pi / self.lengths) ** 2).sum(1)
        keep = k2 <= kmax**2
        order = np.argsort(k2[keep], kind="stable")
        self.n = grid[keep][order]

    # -- modes ------------------------------------------------------------------------------------
    @property
    def n_modes(self) -> int:
        return len(self.n)

    @property
    def volume(self) -> float:
        return float(np.prod(self.lengths))

    @property
    def k2(self) -> np.ndarray:
        return ((self.n * np.pi / self.lengths) ** 2).sum(1)

    @property
    def f_hz(self) -> np.ndarray:
        """Undamped mode frequencies c k_m / 2π [Hz]."""
        return self.c * np.sqrt(self.k2) / (2 * np.pi)

    @property
    def norms(self) -> np.ndarray:
        """N_m = ∫ψ_m² dV [m³]."""
        return self.volume * np.prod(np.where(self.n == 0, 1.0, 0.5), axis=1)

    def shapes(self, points) -> np.ndarray:
        """ψ_m at points: (n_points, m)."""
        s = np.atleast_2d(np.asarray(points, float)) - self.origin
        kappa = self.n * np.pi / self.lengths  # (m, 3)
        return np.prod(np.cos(s[:, None, :] * kappa[None]), axis=2)

    def contains(self, points, tol: float = 1e-9) -> np.ndarray:
        s = np.atleast_2d(np.asarray(points, float)) - self.origin
        return np.all((s >= -tol) & (s <= self.lengths + tol), axis=1)

    # -- coupling to wall motion ------------------------------------------------------------------
    def rigid_coupling(self, ref_point) -> np.ndarray:
        """H (m, 6): c_m of unit rigid motions of the whole enclosure — translations along x, y, z, then
        rotations [rad] about x, y, z through ``ref_point`` — c_m = −∫_V ∇ψ_m · u dV, in closed form."""
        L, o = self.lengths, self.origin
        kappa = self.n * np.pi / L
        odd = (-1.0) ** self.n - 1.0  # ∫_0^L d/ds cos(κs) ds
        I0 = np.where(self.n == 0, L, 0.0)  # ∫ cos(κs) ds
        with np.errstate(divide="ignore", invalid="ignore"):  # ∫ cos(κs)(s + o − s_ref) ds
            I1 = np.where(self.n == 0, L**2 / 2, odd / kappa**2) + (o - np.asarray(ref_point, float)) * I0
        D0 = odd  # ∫ ∂_a ψ ds along axis a, the other axes integrated with I0 / I1

        def grad_dot(a, lever=None):  # ∫ ∂_a ψ · (x_l − x_ref,l if lever is l else 1) dV
            parts = []
            for b in range(3):
                parts.append(D0[:, b] if b == a else (I1[:, b] if b == lever else I0[:, b]))
            return parts[0] * parts[1] * parts[2]

        H = np.zeros((self.n_modes, 6))
        for a in range(3):
            H[:, a] = -grad_dot(a)
        # rotation about axis j: u = e_j × r; (e_x × r) = (0, −r_z, r_y), (e_y × r) = (r_z, 0, −r_x), (e_z × r) = (−r_y, r_x, 0)
        H[:, 3] = -(-grad_dot(1, 2) + grad_dot(2, 1))
        H[:, 4] = -(grad_dot(0, 2) - grad_dot(2, 0))
        H[:, 5] = -(-grad_dot(0, 1) + grad_dot(1, 0))
        return H

    # -- response ---------------------------------------------------------------------------------
    def modal_factor(self, f_hz) -> np.ndarray:
        """P_m / c_m = −ρc̃²ω² / (N_m(c̃²k_m² − ω²)): (n_f, m) [Pa/m³]."""
        w2 = (2 * np.pi * np.atleast_1d(np.asarray(f_hz, float))) ** 2
        if np.any(w2 <= 0):
            raise InputError("cavity: the response to wall motion needs frequencies > 0 Hz")
        c2 = self.c**2 * (1 + 1j * self.eta)
        return -self.rho * c2 * w2[:, None] / (self.norms[None] * (c2 * self.k2[None] - w2[:, None]))

    def pressure(self, f_hz, c, points) -> np.ndarray:
        """Pressure at points for modal wall couplings c (n_f, m, …) or (m, …): (n_f, n_points, …) [Pa]."""
        fac = self.modal_factor(f_hz)
        c = np.asarray(c)
        if c.ndim == 1 or c.shape[0] != fac.shape[0] or c.shape[1] != self.n_modes:
            c = np.broadcast_to(c, (fac.shape[0],) + c.shape)
        P = fac.reshape(fac.shape + (1,) * (c.ndim - 2)) * c
        return np.einsum("pm,fm...->fp...", self.shapes(points), P)


@dataclass
class WallCoupling:
    """How a structure's FE displacement u drives a cavity: c = Ψ_qᵀ B u + (H − Ψ_qᵀ B R) r(u).

    Made by :func:`wall_coupling`; ``observations`` are the two linear maps of u to reduce with the
    structure (:class:`components.reduction.Substructure` ``outputs``), :meth:`reduced` combines their
    reduced forms into the cavity coupling of the reduced coordinates.
    """

    psi_q: np.ndarray  # (n_q, m) cavity modes at the panel's quadrature points
    B: object  # (n_q, ndof) sparse: weighted normal displacement at the quadrature points
    BR: np.ndarray  # (n_q, 6) B of the structure's rigid-body modes
    H: np.ndarray  # (m, 6) the whole enclosure's rigid-motion coupling
    rigid_fit: np.ndarray  # (6, ndof) (RᵀMR)⁻¹RᵀM
    area: float  # the panel's area [m²]

    WALL, RIGID = "_wall", "_rigid"

    def observations(self) -> dict:
        return {self.WALL: self.B, self.RIGID: self.rigid_fit}

    def full(self, u) -> np.ndarray:
        """c (m, …) of FE displacement vectors u (ndof, …) — the unreduced reference."""
        r = self.rigid_fit @ u
        return self.psi_q.T @ (self.B @ u) + (self.H - self.psi_q.T @ self.BR) @ r

    def reduced(self, outputs: dict) -> np.ndarray:
        """The cavity coupling C (m, n_red) of reduced coordinates from the reduced observations."""
        return self.psi_q.T @ outputs[self.WALL] + (self.H - self.psi_q.T @ self.BR) @ outputs[self.RIGID]


def wall_coupling(model, facet_predicate, normal_axis: int, inward: float, cavity: BoxCavity,
                  ref_point=None) -> WallCoupling:
    """The coupling of a cavity to the boundary facets of ``model`` (an FEModel) whose midpoints satisfy
    ``facet_predicate(x, y, z)`` — a panel whose normal is ``normal_axis`` (0, 1, 2), ``inward`` = ±1
    the sign of that axis pointing into the cavity. The panel must lie on the cavity's boundary; the rest
    of the enclosure moves with the structure's rigid-body fit."""

    facets = model.mesh.facets_satisfying(lambda x: facet_predicate(*x), boundaries_only=True)
    if len(facets) == 0:
        raise InputError("cavity coupling: no boundary facet satisfies the panel selection")
    # the cavity's modes vary on the scale of the shortest acoustic wavelength: 4th-order rule per facet
    fb = skfem.FacetBasis(model.mesh, model.element, facets=facets, intorder=max(4, 2 * model.order))
    x_q = np.asarray(fb.global_coordinates())  # (3, n_facets, n_qp)
    pts = x_q.reshape(3, -1).T
    if not cavity.contains(pts, tol=1e-6 * float(np.max(cavity.lengths))).all():
        raise InputError("cavity coupling: the panel lies outside the cavity")
    dx = fb.dx  # (n_facets, n_qp)
    rows = np.arange(dx.size).reshape(dx.shape)
    r_idx, c_idx, vals = [], [], []
    for j in range(fb.Nbfun):
        phi = np.asarray(fb.basis[j][0])[normal_axis]  # (n_facets, n_qp)
        r_idx.append(rows.ravel())
        c_idx.append(np.repeat(fb.element_dofs[j], dx.shape[1]))
        vals.append((inward * phi * dx).ravel())

    B = sp.csr_matrix((np.concatenate(vals), (np.concatenate(r_idx), np.concatenate(c_idx))),
                      shape=(dx.size, model.ndof))
    B.sum_duplicates()
    B.eliminate_zeros()
    ref = cavity.origin + cavity.lengths / 2 if ref_point is None else np.asarray(ref_point, float)
    R = rigid_modes(model.nodes, ref)  # (ndof, 6), DOF order 3·node + component
    MR = model.M @ R
    fit = np.linalg.solve(R.T @ MR, MR.T)
    return WallCoupling(cavity.shapes(pts), B, np.asarray(B @ R), cavity.rigid_coupling(ref), fit, float(dx.sum()))


def with_cavity(red, C: np.ndarray, cavity: BoxCavity, points, name: str = "cabin_pressure"):
    """The reduced structure and its cavity, strongly coupled, as one reduced model in the block form of
    thesis Eq 4.10, with the pressure at ``points`` as the output ``name``.

    The air of each mode m ≥ 1 becomes an inner coordinate y_m with stiffness K̃_m = c̃²k_m² and unit mass,
    coupled to the structure's reduced coordinates x by B̃ = diag(√(Λ̃_m K̃_m)) C, Λ̃_m = ρc̃²/N_m; the
    cavity's static stiffness Cᵀ Λ̃ C adds to the structure's. Condensing y gives back the air's load
    Cᵀ diag(P_m / c_m) C of the module's modal solution exactly, and the pressure is P = Λ̃ C x + √(Λ̃K̃) y.
    The real and imaginary parts (η of the air) split into S and S_η; static constraint modes of the
    interface and an eigen-solve of the inner block restore S_ΣΛ = 0, W_ΛΛ = I, S_ΛΛ diagonal — an exact
    change of coordinates. S^η_ΛΛ stays full: structure and air have different loss factors, and keeping
    only its diagonal (modal damping) is 20–90 % off in the pressure (measured on the coarse cabin).
    """

    nb, ns = red.n_dofs, red.n_dofs + red.n_modes
    keep = cavity.k2 > 0  # the m = 0 (compliance) mode is static: in Cᵀ Λ̃ C only
    lam = cavity.rho * cavity.c**2 / cavity.norms  # Λ_m
    K = cavity.c**2 * cavity.k2[keep]
    Br = np.sqrt(lam[keep] * K)[:, None] * C[keep]
    eta = cavity.eta
    ma = int(keep.sum())
    CLC = C.T @ (lam[:, None] * C)
    S = np.block([[red.S + CLC, Br.T], [Br, np.diag(K)]])
    Se = np.block([[red.S_eta + eta * CLC, eta * Br.T], [eta * Br, eta * np.diag(K)]])
    W = np.block([[red.W, np.zeros((ns, ma))], [np.zeros((ma, ns)), np.eye(ma)]])
    O = np.zeros((len(points), ns + ma), complex)
    psi_t = cavity.shapes(points)
    O[:, :ns] = (1 + 1j * eta) * (psi_t * lam) @ C
    O[:, ns:] = (1 + 1j * eta) * (psi_t[:, keep] * np.sqrt(lam[keep] * K))
    b, i = slice(0, nb), slice(nb, None)
    psi = -np.linalg.solve(S[i, i], S[i, b])  # static constraint modes: S_ΣΛ = 0 after the change
    T = np.eye(ns + ma)
    T[i, b] = psi
    S, Se, W, O = T.T @ S @ T, T.T @ Se @ T, T.T @ W @ T, O @ T
    w2, V = sla.eigh(0.5 * (S[i, i] + S[i, i].T), 0.5 * (W[i, i] + W[i, i].T))
    Se_bi, W_bi = Se[b, i] @ V, W[b, i] @ V
    Se_ii = V.T @ Se[i, i] @ V
    Se_ii = 0.5 * (Se_ii + Se_ii.T)
    O = np.hstack([O[:, b], O[:, i] @ V])
    sym = lambda X: 0.5 * (X + X.T)  # noqa: E731
    out = ReducedModel(red.name, red.method + "+cavity", red.interfaces, sym(S[b, b]), sym(Se[b, b]), sym(W[b, b]),
                       Se_bi, W_bi, w2, Se_ii, {}, valid_hz=red.valid_hz, outputs={name: O})
    out._complex_modes()  # the full S^η_ΛΛ decomposed once, here (it travels in the component file and FMUs)
    return out
