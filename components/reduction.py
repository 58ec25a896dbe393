"""Craig–Bampton reduction with nodal (classic) or undeformed (UCI) coupling interfaces.

Thesis ch. 4. Partition the free DOFs of a substructure into interface DOFs Σ and the rest Λ
(Eq 4.1). The projection basis (Eq 4.7) is

    Θ = [Ψ, Φ] = [[Ψ_Σ, 0], [Ψ_Λ, Φ_Λ]],

* Φ_Λ — fixed-interface normal modes, (K_ΛΛ − ω_n² M_ΛΛ) φ_n = 0 (Eq 4.2–4.3), mass-normalised;
* Ψ_Λ = −K_ΛΛ⁻¹ K_ΣΛᵀ Ψ_Σ — static constraint modes (Eq 4.5), with
  Ψ_Σ = I for **classic CB** (one mode per interface DOF) or Ψ_Σ = blockdiag(rigid modes) for
  **CB-UCI** (six modes per interface, :func:`components.interfaces.rigid_modes`).

Projected matrices (Eq 4.8–4.10): S = ΘᵀKΘ, S_η = ΘᵀK_ηΘ, W = ΘᵀMΘ, G = ΘᵀF. With
mass-normalised modes W_ΛΛ = I and S_ΛΛ = diag(ω_n²), and S_ΣΛ = 0 since Ψ is static.

Condensation to the interface (Eq 5.1), with A(ω) = S + iS_η − ω²W:

    D(ω) = A_ΣΣ − A_ΣΛ A_ΛΛ⁻¹ A_ΛΣ,       T(ω) = −(G_Σ − A_ΣΛ A_ΛΛ⁻¹ G_Λ),

so that F = D U + T is the force the surroundings apply to the substructure at its interface.
When the loss factor is uniform over the substructure A_ΛΛ is diagonal and each frequency
line costs O(n_Σ² m).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla

from .errors import InputError, ModelError
from .fe import FEModel
from .interfaces import Interface, rigid_modes
from .solvers import factorize

DENSE_EIGEN_LIMIT = 8000  # inner DOFs above which "all modes" is refused (dense eigh)


@dataclass
class Substructure:
    """An FE model with its coupling interfaces, fixed (Dirichlet) nodes and named load cases."""

    name: str
    model: FEModel
    interfaces: list[Interface]
    fixed: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    loads: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self):
        self.fixed = np.unique(np.asarray(self.fixed, int))
        names = [i.name for i in self.interfaces]
        if len(set(names)) != len(names):
            raise InputError(f"substructure {self.name!r}: duplicate interface names {names}")
        seen = {}
        for iface in self.interfaces:
            for other, nodes in seen.items():
                common = np.intersect1d(iface.nodes, nodes)
                if common.size:
                    raise InputError(f"substructure {self.name!r}: interfaces {other!r} and {iface.name!r} "
                                     f"share {common.size} node(s); interface node sets must be disjoint")
            clash = np.intersect1d(iface.nodes, self.fixed)
            if clash.size:
                raise InputError(f"substructure {self.name!r}: interface {iface.name!r} has {clash.size} "
                                 "fixed node(s); a node is either fixed or on an interface")
            seen[iface.name] = iface.nodes
        for k, f in self.loads.items():
            if np.shape(f) != (self.model.ndof,):
                raise InputError(f"substructure {self.name!r}: load {k!r} has shape {np.shape(f)}, "
                                 f"expected ({self.model.ndof},)")

    def free_dofs(self) -> np.ndarray:
        return np.setdiff1d(np.arange(self.model.ndof), FEModel.dofs_of(self.fixed))


@dataclass
class BoundaryBlock:
    """One interface in reduced coordinates: its slice of the boundary DOFs."""

    name: str
    kind: str  # "uci" (6 rigid DOFs) or "nodal" (3 DOFs per node)
    start: int
    size: int
    ref_point: np.ndarray
    axes: np.ndarray
    coords: np.ndarray | None = None  # nodal: (n_nodes, 3)

    @property
    def slice(self) -> slice:
        return slice(self.start, self.start + self.size)


@dataclass
class ReducedModel:
    """Reduced substructure: generalised coordinates q = [q_Σ (boundary), q_Λ (modal)]."""

    name: str
    method: str
    blocks: list[BoundaryBlock]
    S: np.ndarray
    S_eta: np.ndarray
    W: np.ndarray
    G: dict[str, np.ndarray]
    omega2: np.ndarray
    basis: np.ndarray | None = None  # Θ on the free DOFs (n_free, n)
    free_dofs: np.ndarray | None = None
    ndof_fe: int = 0
    timings: dict = field(default_factory=dict)

    def __post_init__(self):
        self.nb = sum(b.size for b in self.blocks)
        m = self.S.shape[0] - self.nb
        ii = slice(self.nb, None)
        off = lambda X: np.abs(X - np.diag(np.diag(X))).max(initial=0.0)  # noqa: E731
        scale = max(np.abs(self.S[ii, ii]).max(initial=0.0), 1e-300)
        self.diagonal = m == 0 or (off(self.S_eta[ii, ii]) <= 1e-10 * scale and off(self.S[ii, ii]) <= 1e-10 * scale
                                   and off(self.W[ii, ii]) <= 1e-10)

    @property
    def n_modes(self) -> int:
        return self.S.shape[0] - self.nb

    def block(self, name: str) -> BoundaryBlock:
        for b in self.blocks:
            if b.name == name:
                return b
        raise InputError(f"component {self.name!r} has no interface {name!r} "
                         f"(it has {[b.name for b in self.blocks]})")

    def _A(self, omega: float) -> np.ndarray:
        return self.S + 1j * self.S_eta - omega**2 * self.W

    def _inner_solve(self, A: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        nb = self.nb
        if self.n_modes == 0:
            return np.zeros((0,) + rhs.shape[1:], complex)
        if self.diagonal:
            return rhs / np.diag(A)[nb:][:, None]
        return np.linalg.solve(A[nb:, nb:], rhs)

    def load_vector(self, load: str | None) -> np.ndarray:
        if load is None or load not in self.G:
            return np.zeros(self.S.shape[0])
        return self.G[load]

    def dynamic_stiffness(self, f_hz, load: str | None = None):
        """D(ω) (n_f, n_Σ, n_Σ) and T(ω) (n_f, n_Σ) for frequencies in Hz (Eq 5.1)."""
        f_hz = np.atleast_1d(np.asarray(f_hz, float))
        nb = self.nb
        g = self.load_vector(load)
        D = np.empty((len(f_hz), nb, nb), complex)
        T = np.empty((len(f_hz), nb), complex)
        for k, f in enumerate(f_hz):
            A = self._A(2 * np.pi * f)
            X = self._inner_solve(A, np.column_stack([A[nb:, :nb], g[nb:]]))
            D[k] = A[:nb, :nb] - A[:nb, nb:] @ X[:, :nb]
            T[k] = -(g[:nb] - A[:nb, nb:] @ X[:, nb])
        return D, T

    def recover(self, f_hz: float, q_b: np.ndarray, load: str | None = None) -> np.ndarray:
        """Full generalised coordinates q for boundary motion q_b at one frequency."""
        A = self._A(2 * np.pi * f_hz)
        nb = self.nb
        g = self.load_vector(load)
        q_i = self._inner_solve(A, (g[nb:] - A[nb:, :nb] @ q_b)[:, None])[:, 0]
        return np.concatenate([q_b, q_i])

    def displacement(self, q: np.ndarray) -> np.ndarray:
        """Physical FE displacement vector (fixed DOFs zero) of generalised coordinates q."""
        if self.basis is None:
            raise ModelError(f"component {self.name!r} was reduced without keeping its basis Θ")
        u = np.zeros(self.ndof_fe, complex)
        u[self.free_dofs] = self.basis @ q
        return u

    def mass_matrix_rms(self, q: np.ndarray, mass: float) -> float:
        """Spatial RMS displacement magnitude sqrt(∫|u|²ρ dV / m) = sqrt(qᴴWq / m)."""
        return float(np.sqrt(max(np.real(np.conj(q) @ (self.W @ q)), 0.0) / mass))


def _inner_modes(K_ii, M_ii, factor, modes, freq_limit):
    """Fixed-interface modes (Eq 4.2): ``modes`` = "all" | int, or ``freq_limit`` [Hz]."""
    n = K_ii.shape[0]
    if modes == "all":
        if n > DENSE_EIGEN_LIMIT:
            raise ModelError(f"'all modes' needs a dense eigen solve of {n} inner DOFs "
                             f"(limit {DENSE_EIGEN_LIMIT}); truncate by count or frequency")
        w2, phi = sla.eigh(K_ii.toarray(), M_ii.toarray(), driver="gvd")
        return w2, phi
    lam_max = (2 * np.pi * freq_limit) ** 2 if freq_limit is not None else None
    k = int(modes) if modes is not None else 20
    op = spla.LinearOperator((n, n), matvec=factor.solve, matmat=factor.solve, dtype=float)
    while True:
        if k >= n // 3 or n <= 600:
            w2, phi = sla.eigh(K_ii.toarray(), M_ii.toarray(), driver="gvd") if n <= DENSE_EIGEN_LIMIT else (None, None)
            if w2 is None:
                raise ModelError(f"{k} modes requested of {n} inner DOFs: too many for the sparse eigensolver")
        else:
            w2, phi = spla.eigsh(K_ii, k=k, M=M_ii, sigma=0.0, which="LM", OPinv=op, tol=1e-10)
            order = np.argsort(w2)
            w2, phi = w2[order], phi[:, order]
        if lam_max is None:
            return w2[:k], phi[:, :k]
        if w2[-1] > lam_max or len(w2) == n:
            keep = w2 <= lam_max
            return w2[keep], phi[:, keep]
        k = min(2 * k, n)


def craig_bampton(sub: Substructure, interface: str = "uci", modes="all", freq_limit: float | None = None,
                  keep_basis: bool = True) -> ReducedModel:
    """Reduce ``sub`` by Craig–Bampton (Eq 4.2–4.10).

    interface : ``"uci"`` — six rigid constraint modes per interface (CB-UCI);
                ``"nodal"`` — one constraint mode per interface DOF (classic CB, Ψ_Σ = I).
    modes     : ``"all"`` (dense eigen solve), a number of inner modes, or ``None`` with
                ``freq_limit`` [Hz] — keep every inner mode below it (e.g. 1.5–2 × f_max).
    Raises :class:`ModelError` if the inner problem (all interfaces and fixed nodes clamped)
    is unconstrained.
    """
    if interface not in ("uci", "nodal"):
        raise InputError(f"interface={interface!r}: expected 'uci' or 'nodal'")
    if modes is None and freq_limit is None:
        raise InputError("give modes ('all' or a count) or freq_limit [Hz]")
    t0 = time.perf_counter()
    model = sub.model
    if not sub.interfaces and sub.fixed.size == 0:
        raise ModelError(f"substructure {sub.name!r} has neither interfaces nor fixed nodes: "
                         "it is free, so its inner problem K_ΛΛ is singular")
    free = sub.free_dofs()
    pos = -np.ones(model.ndof, int)
    pos[free] = np.arange(free.size)
    sigma, blocks, psi_cols = [], [], []
    start = 0
    for iface in sub.interfaces:
        dofs = FEModel.dofs_of(iface.nodes)
        sigma.append(pos[dofs])
        if interface == "uci":
            psi_cols.append(rigid_modes(model.nodes[iface.nodes], iface.ref_point, iface.axes))
            size, coords = 6, None
        else:
            psi_cols.append(None)
            size, coords = dofs.size, model.nodes[iface.nodes]
        blocks.append(BoundaryBlock(iface.name, interface, start, size, iface.ref_point, iface.axes, coords))
        start += size
    s_idx = np.concatenate(sigma) if sigma else np.zeros(0, int)
    i_idx = np.setdiff1d(np.arange(free.size), s_idx)
    nb = start
    nS = s_idx.size
    if interface == "uci":
        psi_S = sla.block_diag(*psi_cols) if psi_cols else np.zeros((0, 0))
    else:
        psi_S = np.eye(nS)

    K = model.K[free][:, free].tocsr()
    Ke = model.K_eta[free][:, free].tocsr()
    M = model.M[free][:, free].tocsr()
    K_ii, M_ii, K_is = K[i_idx][:, i_idx], M[i_idx][:, i_idx], K[i_idx][:, s_idx]
    timings = {}
    t = time.perf_counter()
    try:
        fac = factorize(K_ii, "spd")
    except ModelError as exc:
        raise ModelError(f"substructure {sub.name!r}: the inner problem K_ΛΛ (interfaces and fixed nodes "
                         f"clamped) is singular: {exc}. Its interfaces/fixed nodes do not prevent every rigid "
                         "motion (a part not connected to any interface, or collinear interface nodes)") from None
    timings["factor"] = time.perf_counter() - t
    t = time.perf_counter()
    psi_L = -fac.solve(np.asarray(K_is @ psi_S)) if nS else np.zeros((i_idx.size, 0))
    psi_L = psi_L.reshape(i_idx.size, -1)
    timings["constraint_modes"] = time.perf_counter() - t
    t = time.perf_counter()
    w2, phi = _inner_modes(K_ii, M_ii, fac, modes, freq_limit)
    timings["eigen"] = time.perf_counter() - t
    # unconstrained check: a (near-)zero fixed-interface eigenvalue is a rigid motion of Λ
    lam_ref = max(float(np.abs(K_ii.diagonal() / M_ii.diagonal()).max()), 1e-300)
    if len(w2) and w2[0] < 1e-10 * lam_ref:
        raise ModelError(f"substructure {sub.name!r}: the inner problem has a zero-frequency mode "
                         f"(ω² = {w2[0]:.3g}): its interfaces and fixed nodes do not prevent every rigid motion")
    phi = phi / np.sqrt(np.einsum("ij,ij->j", phi, M_ii @ phi))
    fac.close()

    t = time.perf_counter()
    theta = np.zeros((free.size, nb + len(w2)))
    theta[s_idx, :nb] = psi_S
    theta[i_idx, :nb] = psi_L
    theta[i_idx, nb:] = phi
    sym = lambda X: 0.5 * (X + X.T)  # noqa: E731
    S = sym(theta.T @ (K @ theta))
    Se = sym(theta.T @ (Ke @ theta))
    W = sym(theta.T @ (M @ theta))
    # exact structure of the modal block (Eq 4.10): W_ΛΛ = I, S_ΛΛ = diag(ω²), S_ΣΛ = 0
    W[nb:, nb:] = np.eye(len(w2))
    S[nb:, nb:] = np.diag(w2)
    S[:nb, nb:] = S[nb:, :nb] = 0.0
    G = {name: theta.T @ f[free] for name, f in sub.loads.items()}
    timings["projection"] = time.perf_counter() - t
    timings["total"] = time.perf_counter() - t0
    return ReducedModel(sub.name, f"cb-{interface}", blocks, S, Se, W, G, w2,
                        theta if keep_basis else None, free, model.ndof, timings)


def frequency_response(model: FEModel, fixed_nodes, f_hz, loads: np.ndarray, progress=None) -> np.ndarray:
    """Direct FE solution of [(K + iK_η) − ω²M] u = f, one sparse complex solve per line.

    loads: (ndof,) or (ndof, k). Returns (n_f, ndof[, k]) with fixed DOFs zero. The symbolic
    factorisation pattern is shared by all lines.
    """
    from .solvers import SymmetricPencil

    f_hz = np.atleast_1d(np.asarray(f_hz, float))
    free = np.setdiff1d(np.arange(model.ndof), FEModel.dofs_of(np.asarray(fixed_nodes, int)))
    loads = np.asarray(loads)
    B = loads[free].reshape(free.size, -1)
    K, Ke, M = (X[free][:, free] for X in (model.K, model.K_eta, model.M))
    pencil = SymmetricPencil([K, Ke, M])
    out = np.zeros((len(f_hz), model.ndof, B.shape[1]), complex)
    for k, f in enumerate(f_hz):
        w2 = (2 * np.pi * f) ** 2
        x = pencil.solve([1.0, 1j, -w2], B)
        out[k, free] = x.reshape(free.size, -1)
        if progress is not None:
            progress(1)
    pencil.close()
    return out if loads.ndim == 2 else out[..., 0]

