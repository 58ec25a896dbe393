"""Dense reduction of given matrices: a partner's reduced K, M (K_η) brought into the block form of Eq 4.10.

Every partner route (:mod:`components.formats.partner`: .npz, MatrixMarket, OP4, DMIG) and every small
lumped part (the tyre) ends here, so one condensation (:class:`ReducedModel`) serves all.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..contract import uci_interfaces
from ..errors import InputError
from .reduced_model import UNLIMITED_HZ, ReducedModel


def from_matrices(name: str, K, M, interfaces, K_eta=None, eta: float | None = None,
                  loads: dict | None = None, interface_rows=None) -> ReducedModel:
    """A component from reduced (or small physical) matrices: an exact dense Craig–Bampton.

    Parameters
    ----------
    name : str
    K, M : (n, n) array_like
        Symmetric stiffness and mass. The first 6n rows/columns are the interface DOFs (interface by
        interface, [ux, uy, uz, rx, ry, rz] each), the rest internal (modal or physical) DOFs — or, with
        ``interface_rows`` (6n row indices in that DOF order), any order.
    interfaces : list of dict
        ``{"name", "ref_point", "axes" (optional)}`` per interface (:func:`components.contract.uci_interfaces`).
    K_eta : (n, n) array_like, optional
        The imaginary part of the stiffness (real); or ``eta``, a uniform loss factor (K_η = ηK); or K given
        complex as K + iK_η. Two of these at once are refused. A complex M is refused.
    loads : dict, optional
        ``{load case: (n,) force vector}``: internal load cases, real or complex (a load with phase).

    Returns
    -------
    ReducedModel
        The internal block condensed exactly — static constraint modes Ψ_Λ = −K_ΛΛ⁻¹K_ΛΣ (Eq 4.5) and all
        internal eigenvectors (Eq 4.2) — which puts any such model in the block form of Eq 4.10.

    Raises
    ------
    InputError
        Shapes that do not match the interfaces, non-finite or non-symmetric matrices (reciprocity), a
        singular internal stiffness block.

    Examples
    --------
    A grounded spring-mass on one UCI (six DOFs, no internal DOFs):

    >>> import numpy as np
    >>> c = from_matrices("spring", 1e6 * np.eye(6), 0.1 * np.eye(6), [{"name": "a", "ref_point": [0, 0, 0]}],
    ...                   eta=0.1)
    >>> D, T = c.dynamic_stiffness([0.0])
    >>> bool(np.allclose(D[0], 1e6 * (1 + 0.1j) * np.eye(6)))
    True
    """
    K, M, K_eta, loads = _numeric(name, K, M, K_eta, eta, loads)
    nb = 6 * len(interfaces)
    n = K.shape[0] if K.ndim == 2 else -1
    if K.shape != (n, n) or M.shape != (n, n):
        raise InputError(f"component {name!r}: K {K.shape} and M {M.shape} must be square and equal")
    if K_eta is not None and K_eta.shape != (n, n):
        raise InputError(f"component {name!r}: K_eta {K_eta.shape} must have the shape of K {K.shape}")
    for k, v in loads.items():
        if v.size != n:
            raise InputError(f"component {name!r}: load {k!r} has {v.size} entries; K has {n} rows")
    loads = {k: v.reshape(n) for k, v in loads.items()}
    if interface_rows is not None:
        rows = np.asarray(interface_rows).ravel()
        if rows.dtype.kind == "f" and np.all(np.isfinite(rows)) and np.all(rows == np.round(rows)):
            rows = rows.astype(int)  # whole numbers stored as floats
        if rows.dtype.kind not in "iu" or rows.size != nb or len(np.unique(rows)) != nb or rows.min() < 0 or rows.max() >= n:
            raise InputError(f"component {name!r}: interface_rows must be {nb} distinct row indices in 0..{n - 1}")
        order = np.concatenate([rows, np.setdiff1d(np.arange(n), rows)])
        K, M = K[np.ix_(order, order)], M[np.ix_(order, order)]
        K_eta = None if K_eta is None else K_eta[np.ix_(order, order)]
        loads = {k: v[order] for k, v in loads.items()}
    if n < nb:
        raise InputError(f"component {name!r}: {n} DOFs but {len(interfaces)} interfaces need {nb}")
    if K_eta is None:
        K_eta = (eta or 0.0) * K
    for label, X in (("K", K), ("M", M), ("K_eta", K_eta)):
        if not np.all(np.isfinite(X)):
            raise InputError(f"component {name!r}: {label} has non-finite entries")
        if np.abs(X - X.T).max() > 1e-9 * max(np.abs(X).max(), 1e-300):
            raise InputError(f"component {name!r}: {label} is not symmetric (reciprocity)")
    for k, v in loads.items():
        if not np.all(np.isfinite(v)):
            raise InputError(f"component {name!r}: load {k!r} has non-finite entries")
    b, i = slice(0, nb), slice(nb, n)
    if n > nb:
        try:
            psi_i = -np.linalg.solve(K[i, i], K[i, b])
            w2, phi = sla.eigh(K[i, i], M[i, i])
        except (np.linalg.LinAlgError, sla.LinAlgError):
            raise InputError(f"component {name!r}: the internal block of K is singular or M not "
                             "positive definite") from None
    else:
        psi_i, w2, phi = np.zeros((0, nb)), np.zeros(0), np.zeros((0, 0))
    P = np.zeros((n, nb))
    P[b] = np.eye(nb)
    P[i] = psi_i
    Phi = np.zeros((n, n - nb))
    Phi[i] = phi
    sym = lambda X: 0.5 * (X + X.T)  # noqa: E731
    Se_ii = phi.T @ K_eta[i, i] @ phi
    diag_e = np.diag(Se_ii)
    if np.abs(Se_ii - np.diag(diag_e)).max(initial=0) <= 1e-10 * max(np.abs(diag_e).max(initial=0), 1e-300):
        Se_ii = diag_e
    G = {k: np.concatenate([P.T @ f, Phi.T @ f]) for k, f in loads.items()}
    # every internal mode is kept: the condensation is exact at every frequency (no truncation to warn of)
    return ReducedModel(name, "matrices", uci_interfaces(interfaces), sym(P.T @ K @ P), sym(P.T @ K_eta @ P),
                        sym(P.T @ M @ P), P.T @ K_eta @ Phi, P.T @ M @ Phi, w2, Se_ii, G, valid_hz=UNLIMITED_HZ)


def _numeric(name: str, K, M, K_eta, eta, loads):
    """K, M, K_η as real arrays and the loads as (possibly complex) vectors, from what a partner gives.

    A complex K is K + iK_η (the hysteretic form): its imaginary part is K_η, and another K_η or η beside it
    is refused as ambiguous; K_η together with η is refused likewise. A complex M or K_η is refused (a mass
    with an imaginary part is not a model of any passive structure; damping belongs in K_η). Load vectors
    may be complex: an operational load with phase. Arrays that are not numbers are refused by name."""
    def array(label, X):
        try:
            A = np.asarray(X)
        except (TypeError, ValueError) as exc:
            raise InputError(f"component {name!r}: {label} is not an array of numbers ({exc})") from None
        if A.dtype.kind not in "biufc":
            raise InputError(f"component {name!r}: {label} holds {A.dtype} data, not numbers")
        return A

    K, M = array("K", K), array("M", M)
    if K_eta is not None and eta is not None:
        raise InputError(f"component {name!r}: give K_eta or eta, not both (which damping is meant?)")
    if eta is not None:
        kind = np.asarray(eta).dtype.kind
        if isinstance(eta, bool) or np.ndim(eta) != 0 or kind not in "iuf" or not np.isfinite(float(eta)):
            raise InputError(f"component {name!r}: eta = {eta!r} must be one finite real loss factor")
        eta = float(eta)
    if np.iscomplexobj(M):
        raise InputError(f"component {name!r}: M is complex: a complex mass is not a passive structure's; give "
                         "the damping as K_eta (or a complex K = K + iK_eta)")
    if K_eta is not None:
        K_eta = array("K_eta", K_eta)
        if np.iscomplexobj(K_eta):
            raise InputError(f"component {name!r}: K_eta is complex: it is the imaginary part of the stiffness, a "
                             "real matrix (or give K complex, K + iK_eta)")
    if np.iscomplexobj(K):
        if K_eta is not None or eta is not None:
            raise InputError(f"component {name!r}: K is complex (K + iK_eta) and K_eta or eta is given too: "
                             "give the damping one way")
        K, K_eta = K.real.copy(), K.imag.copy()
    loads = {k: array(f"load {k!r}", v).ravel() for k, v in (loads or {}).items()}
    loads = {k: (v.astype(complex) if np.iscomplexobj(v) else v.astype(float)) for k, v in loads.items()}
    return (K.astype(float), M.astype(float), None if K_eta is None else K_eta.astype(float), loads)
