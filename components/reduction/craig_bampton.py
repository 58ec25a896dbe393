"""Craig–Bampton reduction with nodal (classic) or undeformed (UCI) coupling interfaces.

Thesis ch. 4. Partition the free DOFs of a substructure into interface DOFs Σ and the rest Λ
(Eq 4.1). The projection basis (Eq 4.7) is

    Θ = [Ψ, Φ] = [[Ψ_Σ, 0], [Ψ_Λ, Φ_Λ]],

* Φ_Λ — fixed-interface normal modes, (K_ΛΛ − ω_n² M_ΛΛ) φ_n = 0 (Eq 4.2–4.3), mass-normalised;
* Ψ_Λ = −K_ΛΛ⁻¹ K_ΣΛᵀ Ψ_Σ — static constraint modes (Eq 4.5), with
  Ψ_Σ = I for **classic CB** (one mode per interface DOF) or Ψ_Σ = blockdiag(rigid modes) for
  **CB-UCI** (six modes per interface, :func:`components.fe.interfaces.rigid_modes`).

Projected matrices (Eq 4.8–4.10): S = ΘᵀKΘ, S_η = ΘᵀK_ηΘ, W = ΘᵀMΘ, G = ΘᵀF, and for each
observation y = O u of the substructure (panel motion seen by a cavity, …) its reduced form OΘ. With
mass-normalised modes W_ΛΛ = I and S_ΛΛ = diag(ω_n²), and S_ΣΛ = 0 since Ψ is static: the block
form of :class:`components.reduction.ReducedModel`, which condenses it to D(ω), T(ω) (Eq 5.1).

Examples
--------
>>> import numpy as np
>>> from components.fe import FEModel, STEEL, box_union_mesh, make_interface
>>> bar = FEModel(box_union_mesh([("bar", (0, 0, 0), (0.2, 0.04, 0.02))], 0.02), STEEL, order=1)
>>> ends = [make_interface(bar, n, where=lambda x, y, z, x0=x0: np.isclose(x, x0))
...         for n, x0 in (("left", 0.0), ("right", 0.2))]
>>> red = craig_bampton(Substructure("bar", bar, ends), "uci", modes=4)
>>> red.n_dofs, red.n_modes
(12, 4)

See also
--------
components.reduction.from_matrices : the same block form from a partner's reduced matrices.
components.reduction.exact_dynamic_stiffness : the unreduced reference D(ω) for truncation checks.
"""
from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from ..contract import Interface
from ..errors import InputError, ModelError
from ..fe.interfaces import MeshInterface, rigid_modes
from ..fe.solid import FEModel
from ..fe.eigen import DENSE_LIMIT, lowest_modes
from ..fe.solvers import factorize
from .reduced_model import UNLIMITED_HZ, ReducedModel

DENSE_EIGEN_LIMIT = DENSE_LIMIT  # inner DOFs above which "all modes" is refused (dense eigh)


@dataclass
class Substructure:
    """An FE model with its coupling interfaces, fixed (Dirichlet) nodes and named load cases."""

    name: str
    model: FEModel
    interfaces: list[MeshInterface]
    fixed: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    loads: dict[str, np.ndarray] = field(default_factory=dict)
    outputs: dict = field(default_factory=dict)  # {name: (n_out, ndof) observation matrix O, y = O u}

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
        for k, o in self.outputs.items():
            if o.ndim != 2 or o.shape[1] != self.model.ndof:
                raise InputError(f"substructure {self.name!r}: output {k!r} has shape {o.shape}, "
                                 f"expected (n, {self.model.ndof})")

    def free_dofs(self) -> np.ndarray:
        return np.setdiff1d(np.arange(self.model.ndof), FEModel.dofs_of(self.fixed))



def _digest(*matrices) -> str:
    """A content key of sparse matrices (their pattern and values): two inner problems share fixed-interface
    modes only when they are the same problem, whatever objects hold them."""
    h = hashlib.sha256()
    for A in matrices:
        A = A.tocsr()
        for part in (np.asarray(A.shape), A.indptr, A.indices, A.data):
            h.update(np.ascontiguousarray(part).tobytes())
    return h.hexdigest()

def _inner_modes(K_ii, M_ii, factor, modes, freq_limit, eigensolver: str = "block"):
    """Fixed-interface modes (Eq 4.2): ``modes`` = "all" | int, or ``freq_limit`` [Hz] (every mode below it,
    counted by Sylvester's inertia first: :func:`components.fe.eigen.lowest_modes`). Returns λ, φ and the
    lowest λ (for the rigid-motion check)."""
    n = K_ii.shape[0]
    if modes == "all":
        if n > DENSE_EIGEN_LIMIT:
            raise ModelError(f"'all modes' needs a dense eigen solve of {n} inner DOFs "
                             f"(limit {DENSE_EIGEN_LIMIT}); truncate by count or frequency")
        w2, phi = sla.eigh(K_ii.toarray(), M_ii.toarray(), driver="gvd")
        return w2, phi, w2[0]
    k = max(min(int(modes), n), 1) if freq_limit is None else None  # ≥ 1: the lowest mode is always checked
    if n > DENSE_EIGEN_LIMIT and (k or 0) >= n // 4:
        raise ModelError(f"{k} of {n} inner modes requested: too many for the sparse eigensolver "
                         f"and too large a problem for a dense one (limit {DENSE_EIGEN_LIMIT})")
    lam_max = (2 * np.pi * freq_limit) ** 2 if freq_limit is not None else None
    w2, phi = lowest_modes(K_ii, M_ii, factor, k=k, lam_max=lam_max, method=eigensolver)
    lowest = w2[0]  # computed for the check even when no mode is kept (modes = 0, or none below the limit)
    keep = w2 <= lam_max if lam_max is not None else np.arange(len(w2)) < int(modes)
    return w2[keep], phi[:, keep], lowest


def craig_bampton(sub: Substructure, interface: str = "uci", modes="all", freq_limit: float | None = None,
                  keep_basis: bool = True, load_modes: bool = True, inner_cache: dict | None = None,
                  eigensolver: str = "block") -> ReducedModel:
    """Reduce ``sub`` by Craig–Bampton (Eq 4.2–4.10).

    Parameters
    ----------
    sub : Substructure
        FE model, its coupling interfaces (disjoint node sets), fixed nodes and load cases.
    interface : ``"uci"`` or ``"nodal"``
        ``"uci"`` — six rigid constraint modes per interface, Ψ_Σ = blockdiag(rigid modes) (CB-UCI);
        ``"nodal"`` — one constraint mode per interface DOF, Ψ_Σ = I (classic CB).
    modes : ``"all"``, int or None
        ``"all"`` (dense eigen solve of K_ΛΛ, M_ΛΛ), a number of inner modes, or ``None`` with
        ``freq_limit``.
    freq_limit : float, optional
        Keep every fixed-interface mode below this frequency [Hz] (1.5–2 × f_max is usual).
    keep_basis : bool
        Keep Θ on the free DOFs, to recover physical displacements.
    load_modes : bool
        With a truncated set, add one static load-correction mode K_ΛΛ⁻¹ f_Λ per internal load case
        (:func:`_add_load_modes`); without it a loaded, sparsely-moded part (the test structure's
        cross has 3 fixed-interface modes below 2 kHz) loses the static flexibility of its discarded
        modes at the load.
    inner_cache : dict, optional
        Shared between calls: the fixed-interface modes depend only on which DOFs are clamped —
        identical for classic CB and CB-UCI of one substructure — so they are computed once.
    eigensolver : ``"block"`` or ``"arpack"``
        Block shift-invert Lanczos (default) or scipy's ARPACK, one vector per solve
        (:mod:`components.fe.eigen`).

    Returns
    -------
    ReducedModel
        The block form of Eq 4.10, with ``timings`` of the factorisation, constraint modes, eigen
        solve and projection.

    Raises
    ------
    ModelError
        If the inner problem (all interfaces and fixed nodes clamped) is unconstrained: K_ΛΛ singular
        or a zero-frequency fixed-interface mode.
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
    sigma, interfaces, psi_cols = [], [], []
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
        interfaces.append(Interface(iface.name, iface.ref_point, iface.axes, interface, start, size, coords))
        start += size
    s_idx = np.concatenate(sigma) if sigma else np.zeros(0, int)
    i_idx = np.setdiff1d(np.arange(free.size), s_idx)
    nb = start
    nS = s_idx.size
    if interface == "uci":
        psi_S = sla.block_diag(*psi_cols) if psi_cols else np.zeros((0, 0))
    else:
        psi_S = np.eye(nS)

    restrict = (lambda X: X.tocsr()) if free.size == model.ndof else (lambda X: X[free][:, free].tocsr())  # noqa: E731
    K, M = restrict(model.K), restrict(model.M)
    eta = model.uniform_eta()
    Ke = restrict(model.K_eta) if eta is None else None  # K_η = ηK otherwise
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
    key = (_digest(K_ii, M_ii), str(modes), freq_limit, eigensolver)  # the inner problem itself, by content
    if inner_cache is not None and key in inner_cache:
        w2, phi, lowest = inner_cache[key]
    else:
        w2, phi, lowest = _inner_modes(K_ii, M_ii, fac, modes, freq_limit, eigensolver)
    timings["eigen"] = time.perf_counter() - t
    # unconstrained check: a (near-)zero fixed-interface eigenvalue is a rigid motion of Λ
    lam_ref = max(float(np.abs(K_ii.diagonal() / M_ii.diagonal()).max()), 1e-300)
    # a rigid motion that got past the factorisation shows as round-off, ~1e-16 λ_ref; a real soft mode can be far
    # below 1e-12 λ_ref when thin elements set λ_ref (a 3 Hz body pitch with 1 mm panels: 1e-13)
    if lowest < 1e-15 * lam_ref:
        raise ModelError(f"substructure {sub.name!r}: the inner problem has a zero-frequency mode "
                         f"(ω² = {lowest:.3g}): its interfaces and fixed nodes do not prevent every rigid motion")
    phi = phi / np.sqrt(np.einsum("ij,ij->j", phi, M_ii @ phi))
    if inner_cache is not None:
        inner_cache[key] = (w2, phi, lowest)

    if modes == "all":
        valid = UNLIMITED_HZ
    elif freq_limit is not None:
        valid = freq_limit / 1.5
    else:
        valid = float(np.sqrt(max(w2.max(initial=0.0), 0.0)) / (2 * np.pi)) / 1.5
    if load_modes and modes != "all" and sub.loads:
        w2, phi = _add_load_modes(K_ii, M_ii, fac, phi, [f[free][i_idx] for f in sub.loads.values()])
    fac.close()

    t = time.perf_counter()
    psi = np.zeros((free.size, nb))
    psi[s_idx] = psi_S
    psi[i_idx] = psi_L
    sym = lambda X: 0.5 * (X + X.T)  # noqa: E731
    S_bb = sym(psi.T @ (K @ psi))
    W_bb = sym(psi.T @ (M @ psi))
    W_bi = psi.T @ (M[:, i_idx] @ phi)
    if eta is not None:  # K_η = ηK: S^η = ηS exactly, modal block diagonal
        Se_bb, Se_bi, Se_ii = eta * S_bb, np.zeros_like(W_bi), eta * w2
    else:
        KeP = Ke[:, i_idx] @ phi
        Se_bb, Se_bi, Se_ii = sym(psi.T @ (Ke @ psi)), psi.T @ KeP, sym(phi.T @ KeP[i_idx])
    G = {name: np.concatenate([psi.T @ f[free], phi.T @ f[free][i_idx]]) for name, f in sub.loads.items()}
    outputs = {}
    for name, o in sub.outputs.items():  # observations y = O u = (O Θ) q, projected like the loads
        o = o.tocsr()[:, free] if hasattr(o, "tocsr") else np.asarray(o)[:, free]
        outputs[name] = np.hstack([np.asarray(o @ psi), np.asarray(o[:, i_idx] @ phi)])
    theta = np.hstack([psi, _embed(phi, i_idx, free.size)]) if keep_basis else None
    timings["projection"] = time.perf_counter() - t
    timings["total"] = time.perf_counter() - t0
    return ReducedModel(sub.name, f"cb-{interface}", interfaces, S_bb, Se_bb, W_bb, Se_bi, W_bi, w2, Se_ii, G,
                        theta, free, model.ndof, timings, valid, outputs)


def _embed(phi, rows, n):
    out = np.zeros((n, phi.shape[1]))
    out[rows] = phi
    return out


def _add_load_modes(K_ii, M_ii, fac, phi, loads):
    """Static load correction for a truncated modal set: append K_ΛΛ⁻¹ f_Λ for each internal
    load case, then re-diagonalise the span by Rayleigh–Ritz so that W_ΛΛ = I and S_ΛΛ stays
    diagonal. Restores the static flexibility of the discarded modes at the load."""
    extra = np.column_stack([fac.solve(f) for f in loads])
    extra /= np.sqrt(np.einsum("ij,ij->j", extra, M_ii @ extra))
    V = np.hstack([phi, extra])
    Kr, Mr = V.T @ (K_ii @ V), V.T @ (M_ii @ V)
    # drop directions already spanned (the load may be nearly in span(Φ))
    d, Q = np.linalg.eigh(0.5 * (Mr + Mr.T))
    keep = d > 1e-10 * d.max()
    T = Q[:, keep] / np.sqrt(d[keep])
    w2, Z = sla.eigh(T.T @ Kr @ T)
    return w2, V @ (T @ Z)


def reduce_uci(sub: Substructure, freq_limit: float, name: str | None = None, keep_basis: bool = False,
               **kw) -> ReducedModel:
    """CB-UCI with every fixed-interface mode below ``freq_limit`` [Hz] (1.5–2 × the highest frequency
    of interest, plus static load-correction modes): how the shipped steel parts are reduced."""
    red = craig_bampton(sub, "uci", modes=None, freq_limit=freq_limit, keep_basis=keep_basis, **kw)
    red.name = name or sub.name
    return red
