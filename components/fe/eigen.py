"""The lowest modes of a sparse generalised eigenproblem K φ = λ M φ (K positive definite, M positive
semi-definite): the fixed-interface modes of a Craig–Bampton reduction (thesis Eq 4.2–4.3).

Two methods behind :func:`lowest_modes`:

* ``"block"`` (default): **block shift-invert Lanczos** about σ = 0 with full reorthogonalisation in the
  M-inner product. The operator Op = K⁻¹M is M-self-adjoint with eigenvalues θ = 1/λ, so the lowest modes
  are its largest θ and converge first. Each step solves K W = M Q for a block of :data:`BLOCK` vectors
  with the one factorisation of K — a multi-right-hand-side solve reads the factor once for the whole
  block (8× the throughput of single-vector solves on the 45k-DOF car body). The Krylov basis grows
  without restarts until every wanted Ritz pair satisfies ‖Op x − θ x‖_M ≤ tol·θ, ARPACK's criterion.
* ``"arpack"``: scipy's ``eigsh`` (implicitly restarted Lanczos, one vector per solve) in shift-invert
  mode, the count doubled until the highest mode found lies above the limit — the earlier path, kept
  selectable as the baseline of ``benchmarks/eigen_benchmark.py``.

With a frequency limit the number of modes below it is counted first by **Sylvester's law of inertia**:
the number of negative pivots of the LDLᵀ factorisation of K − λ_max M (PARDISO, real symmetric
indefinite) is the number of eigenvalues below λ_max (:func:`count_below`). The block method then knows
how many to converge, and a mode the iteration would miss is an error rather than a silently truncated
basis.

Examples
--------
>>> import numpy as np, scipy.sparse as sp
>>> from components.fe.solvers import factorize
>>> n = 400
>>> K = sp.diags([2.0 * np.ones(n), -np.ones(n - 1), -np.ones(n - 1)], [0, 1, -1], format="csc")
>>> M = sp.identity(n, format="csc")
>>> w2, phi = lowest_modes(K, M, factorize(K), k=3)
>>> exact = 2 - 2 * np.cos(np.pi * np.arange(1, 4) / (n + 1))
>>> bool(np.allclose(w2, exact, rtol=1e-9))
True
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import ModelError
from .solvers import backend_name, factorize, start_vector

__all__ = ["lowest_modes", "count_below", "METHODS", "BLOCK", "DENSE_LIMIT"]

METHODS = ("block", "arpack")
BLOCK = 16  # vectors per block: the multi-RHS solve's throughput has levelled off by here (docs/benchmark.md)
DENSE_LIMIT = 8000  # DOFs up to which a dense eigen solve (scipy.linalg.eigh) is allowed
TOL = 1e-8  # ‖Op x − θ x‖_M ≤ TOL·θ for every converged pair (ARPACK's criterion)


def count_below(K, M, lam: float) -> int | None:
    """The number of eigenvalues of (K, M) below ``lam`` — the negative pivots of LDLᵀ(K − lam M), by
    Sylvester's law of inertia — or None where the factorisation reports no inertia (the SuperLU backend).

    The count is trusted only when no pivot had to be perturbed; otherwise the factorisation is repeated with
    PARDISO's matching and scaling, and a count that is still not clean is None."""
    if backend_name() != "pardiso":
        return None
    A = (sp.csr_matrix(K) - lam * sp.csr_matrix(M)).tocsr()
    for well_scaled in (True, False):
        fac = factorize(A, "symmetric_inertia" if well_scaled else "symmetric")
        try:
            perturbed, negative = int(fac.iparm[13]), int(fac.iparm[22])
        finally:
            fac.close()
        if perturbed == 0:
            return negative
    return None


def lowest_modes(K, M, factor, k: int | None = None, lam_max: float | None = None, method: str = "block",
                 tol: float = TOL, block: int = BLOCK, count="auto") -> tuple[np.ndarray, np.ndarray]:
    """The ``k`` lowest modes, or every mode with λ ≤ ``lam_max`` (at least the lowest one, which callers
    check for a rigid motion), of K φ = λ M φ; ``factor`` = the factorisation of K (``solve(B)``);
    ``count``: the number of modes below ``lam_max`` when the caller has it (None: not known), else
    counted here (``"auto"``, :func:`count_below`).

    Returns λ (ascending) and φ (n, m), not normalised. A block basis that reaches its size bound before
    the wanted modes converge hands over to ARPACK; a small problem (or one asking for a quarter of its
    modes or more) is solved densely."""
    if method not in METHODS:
        raise ValueError(f"method {method!r}: expected one of {METHODS}")
    if (k is None) == (lam_max is None):
        raise ValueError("give k or lam_max")
    n = K.shape[0]
    if method == "arpack":  # the earlier path as it was: no count unless the caller has one
        return _arpack(K, M, factor, k, lam_max, None if count == "auto" else count)
    if lam_max is None:
        count = None
    elif count == "auto":
        count = count_below(K, M, lam_max)
    want = k if k is not None else max(count if count is not None else 0, 1)
    if (n <= 600 or want >= n // 3) and n <= DENSE_LIMIT:  # small, or a third of the modes: dense is exact
        return _dense(K, M, k, lam_max)
    try:
        return _block_lanczos(K, M, factor, want, lam_max, count, tol, block)
    except _NotConverged:
        return _arpack(K, M, factor, k, lam_max, count)


class _NotConverged(Exception):
    """The block basis reached its size bound: ARPACK (restarted, bounded memory) takes over."""


def _dense(K, M, k, lam_max):
    w2, phi = sla.eigh(K.toarray(), M.toarray(), driver="gvd")
    if lam_max is None:
        return w2[:k], phi[:, :k]
    keep = w2 <= lam_max
    keep[0] = True
    return w2[keep], phi[:, keep]


def _arpack(K, M, factor, k, lam_max, count):
    n = K.shape[0]
    op = spla.LinearOperator((n, n), matvec=factor.solve, matmat=factor.solve, dtype=float)
    m = k if k is not None else 32
    while True:
        w2, phi = spla.eigsh(K, k=m, M=M, sigma=0.0, which="LM", OPinv=op, tol=TOL, v0=start_vector(n))
        order = np.argsort(w2)
        w2, phi = w2[order], phi[:, order]
        if lam_max is None:
            return w2, phi
        if w2[-1] > lam_max or m == n - 1:
            keep = w2 <= lam_max
            if count is not None and int(keep.sum()) != count:
                raise ModelError(f"{int(keep.sum())} modes below the limit found, {count} by the inertia count")
            keep[0] = True
            return w2[keep], phi[:, keep]
        m = min(2 * m, n - 1)


def _m_orthonormal(W, M):
    """W = X B with X M-orthonormal (XᵀMX = I): X, M X, B; (None, None, None) when W has lost rank.

    Two passes of a Gram-matrix orthonormalisation (the second on a nearly orthonormal block): one pass
    leaves an error of ~ε·cond(WᵀMW), 1e-8 and more for a Krylov block."""
    B = np.eye(W.shape[1])
    MW = M @ W
    for _ in range(2):
        G = W.T @ MW
        d, V = np.linalg.eigh(0.5 * (G + G.T))
        if not (d > 1e-24 * max(d.max(initial=0.0), 1e-300)).all():
            return None, None, None
        Rinv = V / np.sqrt(d)
        W, MW, B = W @ Rinv, MW @ Rinv, (np.sqrt(d)[:, None] * V.T) @ B  # G = (V√d)(V√d)ᵀ
    return W, MW, B


def _block_lanczos(K, M, factor, want, lam_max, count, tol, block):
    n = K.shape[0]
    b = max(1, min(block, n // 4 if n >= 8 else 1))
    # basis size bound: the shipped parts converge at 2–3× the wanted modes, a rim's lowest mode (in a dense
    # cluster above 3.5 kHz) at 9 blocks; pages of Q and MQ are touched only as the basis grows
    limit = min(n, 4 * want + 16 * b)
    rng = np.random.default_rng(20130101)
    Q = np.empty((n, limit))
    MQ = np.empty((n, limit))
    T = np.zeros((limit, limit))
    X = rng.uniform(-1.0, 1.0, (n, b))
    X, MX, _ = _m_orthonormal(X, M)
    dim = 0
    while True:
        if dim + X.shape[1] > limit:
            raise _NotConverged
        j = slice(dim, dim + X.shape[1])
        Q[:, j], MQ[:, j] = X, MX
        dim += X.shape[1]
        W = factor.solve(MX).reshape(n, -1)  # Op X = K⁻¹ M X
        C = MQ[:, :dim].T @ W  # projections on the basis (the new column block of T)
        W -= Q[:, :dim] @ C
        C2 = MQ[:, :dim].T @ W  # second Gram–Schmidt pass: the basis stays M-orthonormal to round-off
        W -= Q[:, :dim] @ C2
        T[:dim, j] = C + C2
        Xn, MXn, B = _m_orthonormal(W, M)
        if Xn is None:  # invariant subspace or lost rank: restart the block with fresh random directions
            W = rng.uniform(-1.0, 1.0, (n, b))
            for _ in range(2):
                W -= Q[:, :dim] @ (MQ[:, :dim].T @ W)
            Xn, MXn, B = _m_orthonormal(W, M)
            B = np.zeros_like(B)  # not coupled to the basis through Op
            if Xn is None:
                raise _NotConverged
        if dim >= min(want + b, n - b) or dim + Xn.shape[1] > limit:
            done, out = _converged(T[:dim, :dim], Q[:, :dim], B, X.shape[1], want, lam_max, count, tol)
            if done:
                return out
        if dim + Xn.shape[1] > limit:
            raise _NotConverged
        T[dim:dim + Xn.shape[1], j] = B  # Op Q_j = Q T[:, j] + X_next B
        X, MX = Xn, MXn


def _converged(T, Q, B, last, want, lam_max, count, tol):
    """Rayleigh–Ritz on the basis: (done, (λ, φ)). The residual of a Ritz pair (θ, Q s) is
    ‖B s_last‖ (the Lanczos relation Op Q = Q T + X_next B E_lastᵀ, X_next M-orthonormal)."""
    Ts = 0.5 * (T + T.T)
    theta, S = sla.eigh(Ts)
    order = np.argsort(theta)[::-1]  # largest θ = lowest λ first
    theta, S = theta[order], S[:, order]
    pos = theta > 0
    theta, S = theta[pos], S[:, pos]
    lam = 1.0 / theta
    res = np.linalg.norm(B @ S[-last:, :], axis=0)
    ok = res <= tol * theta
    if lam_max is None:
        m = want
    elif count is not None:
        m = max(count, 1)
    else:  # no inertia: every Ritz value below the limit, and the first above it, converged
        m = max(int(np.count_nonzero(lam <= lam_max)) + 1, 1)
    if len(lam) < m or not ok[:m].all():
        return False, None
    if lam_max is not None:
        keep = lam[:m] <= lam_max
        keep[0] = True
        if count is not None and int(np.count_nonzero(lam[:m] <= lam_max)) != count:
            return False, None  # the inertia says a mode below the limit is still missing
        m_idx = np.flatnonzero(keep)
    else:
        m_idx = np.arange(m)
    return True, (lam[m_idx], Q @ S[:, m_idx])
