"""Sparse direct factorisations for symmetric FE matrices.

Two backends behind one interface, ``factorize(A, kind)`` → object with ``solve(B)``:

* **MKL PARDISO** through ctypes into the ``mkl`` wheel's ``libmkl_rt`` (real symmetric
  positive definite, mtype 2; real symmetric indefinite, mtype −2; complex symmetric, mtype 6).
  On a 2-core x86-64 machine it is 10–30× faster than scipy's SuperLU on 3D solids
  (docs/solvers.md). pypardiso is not used: its API is real-only and it
  re-hashes the matrix on every solve.
* **scipy SuperLU** (``splu`` with a symmetric ordering): the pure-scipy fallback.

Select with the environment variable ``UCI_SOLVER`` = ``auto`` (default: PARDISO when the
library loads, else SuperLU), ``pardiso`` or ``scipy``.

Symmetric systems only: every matrix we factor is K, M or (1+iη)K − ω²M, symmetric
(not Hermitian) by reciprocity.
"""
from __future__ import annotations

import ctypes
import glob
import os
import sys
import warnings

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..budget import check_memory
from ..errors import InputError, ModelError

__all__ = ["factorize", "available_backends", "backend_name", "SymmetricPencil", "CondensedPencil",
           "start_vector"]

_MTYPE = {"spd": 2, "symmetric": -2, "complex_symmetric": 6}
_LIB = None
_LIB_TRIED = False


def _load_mkl():
    global _LIB, _LIB_TRIED
    if _LIB_TRIED:
        return _LIB
    _LIB_TRIED = True
    names = []
    for prefix in {sys.prefix, sys.base_prefix, os.path.dirname(os.path.dirname(sys.executable))}:
        names += sorted(glob.glob(os.path.join(prefix, "lib", "libmkl_rt.so*")))
    names += ["libmkl_rt.so.3", "libmkl_rt.so.2", "libmkl_rt.so"]
    for name in names:
        try:
            lib = ctypes.CDLL(name)
            lib.pardiso  # noqa: B018  (symbol check)
        except (OSError, AttributeError):
            continue
        lib.pardiso.restype = None
        lib.pardisoinit.restype = None
        if "MKL_CBWR" not in os.environ:  # reproducible results: see _reproducible
            _reproducible(lib)
        _LIB = lib
        break
    return _LIB


MKL_CBWR_AUTO, MKL_CBWR_STRICT = 2, 0x10000


def _reproducible(lib) -> None:
    """Switch on MKL's conditional numerical reproducibility (as ``MKL_CBWR=AUTO,STRICT`` would): without it
    PARDISO's threaded factorisation and solves differ from run to run in the last digits, which ARPACK's
    shift-invert iteration amplifies to ~1e-10 in the modes and the D(ω) built on them. Measured at no cost
    in speed on a 2-core machine. Must precede every other MKL call; a failure only leaves MKL's default."""
    try:
        lib.MKL_CBWR_Set.restype = ctypes.c_int
        lib.MKL_CBWR_Set(ctypes.c_int(MKL_CBWR_AUTO | MKL_CBWR_STRICT))
    except AttributeError:
        pass


def available_backends() -> list[str]:
    return (["pardiso"] if _load_mkl() is not None else []) + ["scipy"]


def backend_name() -> str:
    """The backend ``factorize`` picks for the current ``UCI_SOLVER`` setting."""
    choice = os.environ.get("UCI_SOLVER", "auto").lower()
    if choice not in ("auto", "pardiso", "scipy"):
        raise ModelError(f"UCI_SOLVER={choice!r}: expected auto, pardiso or scipy")
    if choice == "pardiso" and _load_mkl() is None:
        raise ModelError("UCI_SOLVER=pardiso but libmkl_rt was not found (pip install mkl)")
    if choice == "auto":
        return "pardiso" if _load_mkl() is not None else "scipy"
    return choice


class _Pardiso:
    """One PARDISO factorisation (phase 12), many solves (phase 33), freed on ``close``."""

    def __init__(self, A: sp.spmatrix | None, kind: str, pattern=None, well_scaled: bool = False):
        self.lib = _load_mkl()
        self.mtype = _MTYPE[kind]
        self.complex = kind == "complex_symmetric"
        self.dtype = np.complex128 if self.complex else np.float64
        if pattern is None:
            pattern = _UpperPattern([A])
            data = pattern.data[0]
        else:
            data = np.zeros(pattern.nnz)
        self.n = pattern.n
        self.a = np.ascontiguousarray(data, dtype=self.dtype)
        self.ia = np.ascontiguousarray(pattern.indptr, dtype=np.int32)
        self.ja = np.ascontiguousarray(pattern.indices, dtype=np.int32)
        self.pt = np.zeros(64, dtype=np.int64)
        self.iparm = np.zeros(64, dtype=np.int32)
        mtype = ctypes.c_int32(self.mtype)
        self.lib.pardisoinit(self.pt.ctypes, ctypes.byref(mtype), self.iparm.ctypes)
        self.iparm[34] = 1  # zero-based ia/ja
        if self.mtype == 2:
            self.iparm[7] = 0  # SPD Cholesky needs no iterative refinement: solves 6x faster
        elif well_scaled:
            # caller guarantees comparable block magnitudes: no matching/scaling, and iterative
            # refinement only when pivots had to be perturbed (iparm[7] = 0): ~2x faster lines
            self.iparm[7] = 0
        else:
            self.iparm[10] = 1  # symmetric scaling + weighted matching: accuracy for
            self.iparm[12] = 1  # indefinite (above the first resonance) matrices
        self.open = True
        self._call(11, np.zeros(1, self.dtype), np.zeros(1, self.dtype), 1)  # reordering, symbolic
        # iparm(15–17) [KiB]: peak of the analysis, permanent memory, and what factorisation and solve add
        need = 1024.0 * max(int(self.iparm[14]), int(self.iparm[15]) + int(self.iparm[16]))
        try:  # before the numerical factorisation allocates it
            check_memory(need, f"a sparse factorisation of {self.n} unknowns (PARDISO's estimate after ordering)",
                         "use a coarser mesh, or a smaller model")
        except InputError:
            self.close()
            raise
        if A is not None:
            self.refactor(self.a)

    def refactor(self, data: np.ndarray) -> None:
        """Numerical factorisation (phase 22) of new values on the same pattern."""
        self.a[:] = data
        self._call(22, np.zeros(1, self.dtype), np.zeros(1, self.dtype), 1)

    def _call(self, phase, b, x, nrhs):
        err = ctypes.c_int32(0)
        i32 = ctypes.c_int32
        self.lib.pardiso(
            self.pt.ctypes, ctypes.byref(i32(1)), ctypes.byref(i32(1)), ctypes.byref(i32(self.mtype)),
            ctypes.byref(i32(phase)), ctypes.byref(i32(self.n)), self.a.ctypes, self.ia.ctypes,
            self.ja.ctypes, None, ctypes.byref(i32(nrhs)), self.iparm.ctypes, ctypes.byref(i32(0)),
            b.ctypes, x.ctypes, ctypes.byref(err),
        )
        if err.value != 0:
            hint = " (matrix singular or not positive definite)" if err.value in (-4, -3) else ""
            raise ModelError(f"PARDISO phase {phase} failed with error {err.value}{hint}")

    def solve(self, B):
        B = np.asarray(B)
        vec = B.ndim == 1
        Bf = np.asfortranarray(B.reshape(self.n, -1), dtype=self.dtype)
        X = np.zeros_like(Bf)
        self._call(33, Bf, X, Bf.shape[1])
        return X[:, 0] if vec else X

    def close(self):
        if getattr(self, "open", False):
            self._call(-1, np.zeros(1, self.dtype), np.zeros(1, self.dtype), 1)
            self.open = False

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001  (interpreter shutdown)
            pass


class _UpperPattern:
    """Upper triangles of several symmetric matrices on one common sorted CSR pattern
    (every diagonal entry present), so that Σ c_k A_k is a data update."""

    def __init__(self, mats):
        n = mats[0].shape[0]
        ups = []
        for A in mats:  # canonical upper triangles: rows sorted, no duplicates
            U = sp.triu(sp.csr_matrix(A), format="csr")
            U.sum_duplicates()
            ups.append(U)
        ones = [sp.csr_matrix((np.ones(U.nnz), U.indices, U.indptr), shape=(n, n)) for U in ups]
        S = sum(ones[1:], ones[0]) + sp.identity(n, format="csr")  # positive data: the union of the patterns
        S.sort_indices()
        self.n, self.nnz = n, S.nnz
        self.indices = S.indices.astype(np.int32)
        self.indptr = S.indptr.astype(np.int32)
        keys = np.repeat(np.arange(n, dtype=np.int64), np.diff(S.indptr)) * n + S.indices  # sorted: row-major
        self.data = []
        for U in ups:
            d = np.zeros(S.nnz, dtype=np.result_type(U.dtype, float))
            if U.nnz:
                d[np.searchsorted(keys, np.repeat(np.arange(n, dtype=np.int64), np.diff(U.indptr)) * n + U.indices)] = U.data
            self.data.append(d)

    def combine(self, coeffs) -> np.ndarray:
        return sum(c * d for c, d in zip(coeffs, self.data))

    def full(self, data) -> sp.csc_matrix:
        U = sp.csr_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))
        return (U + sp.triu(U, 1).T).tocsc()


class SymmetricPencil:
    """Solve (Σ_k c_k A_k) x = b for many coefficient sets c on one fixed sparsity pattern.

    The direct frequency response uses A(ω) = K + iK_η − ω²M: PARDISO's reordering and
    symbolic analysis run once; each line is one numerical factorisation and one solve.
    """

    def __init__(self, mats, backend: str | None = None, well_scaled: bool = False):
        self.pattern = _UpperPattern(mats)
        self.backend = backend or backend_name()
        self.well_scaled = well_scaled
        self._pardiso = None

    def solve(self, coeffs, B):
        data = self.pattern.combine(coeffs)
        if self.backend == "pardiso":
            if self._pardiso is None:
                self._pardiso = _Pardiso(None, "complex_symmetric", pattern=self.pattern,
                                         well_scaled=self.well_scaled)
            self._pardiso.refactor(data)
            return self._pardiso.solve(B)
        return _SuperLU(self.pattern.full(data), "complex_symmetric").solve(np.asarray(B, complex))

    def close(self):
        if self._pardiso is not None:
            self._pardiso.close()


class CondensedPencil:
    """Exact condensation of A = Σ_k c_k A_k onto a few boundary coordinates q, for many coefficient sets.

    The boundary DOFs Γ follow q through T (u_Γ = T q); the other DOFs I are condensed per call:

        D(c) = Tᵀ A_ΓΓ T − (A_IΓ T)ᵀ A_II⁻¹ (A_IΓ T),   A = Σ_k c_k A_k,

    with the blocks of every A_k split once, so a call is one sparse complex-symmetric factorisation
    (:class:`SymmetricPencil`, symbolic analysis reused) and one solve with len(q) right-hand sides.
    Used by the bushing harmonics, the 3D bushing reference and the unreduced (exact) interface stiffness.
    """

    def __init__(self, ii, iq, qq, well_scaled: bool = False):
        self.ii = [sp.csr_matrix(A) for A in ii]  # (n_I, n_I) per coefficient
        self.iq = [np.asarray(X) for X in iq]  # (n_I, n_q) dense
        self.qq = [np.asarray(X) for X in qq]  # (n_q, n_q) dense
        self.well_scaled = well_scaled
        self.n_inner = self.ii[0].shape[0]
        self._pencil = None

    @classmethod
    def from_matrices(cls, mats, inner, boundary, T, well_scaled: bool = False) -> "CondensedPencil":
        """Split full symmetric matrices ``mats`` on DOF index sets ``inner`` and ``boundary`` (T: boundary → q)."""
        mats = [sp.csr_matrix(A) for A in mats]
        T = T.toarray() if sp.issparse(T) else np.asarray(T)
        return cls([A[inner][:, inner] for A in mats],
                   [np.asarray(A[inner][:, boundary] @ T) for A in mats],
                   [T.T @ np.asarray(A[boundary][:, boundary] @ T) for A in mats], well_scaled)

    def __getstate__(self):  # the PARDISO handle stays in its process; rebuilt on first use
        state = dict(self.__dict__)
        state["_pencil"] = None
        return state

    def condense(self, coeffs) -> np.ndarray:
        if self._pencil is None:
            self._pencil = SymmetricPencil(self.ii, well_scaled=self.well_scaled)
        R = sum(c * X for c, X in zip(coeffs, self.iq))
        D = sum(c * X for c, X in zip(coeffs, self.qq)) - R.T @ self._pencil.solve(coeffs, R)
        return 0.5 * (D + D.T)

    def close(self):
        if self._pencil is not None:
            self._pencil.close()
            self._pencil = None


class _SuperLU:
    def __init__(self, A: sp.spmatrix, kind: str):
        self.complex = kind == "complex_symmetric"
        with warnings.catch_warnings():
            warnings.simplefilter("error", spla.MatrixRankWarning)
            try:
                self.lu = spla.splu(
                    sp.csc_matrix(A), permc_spec="MMD_AT_PLUS_A",
                    options={"SymmetricMode": True}, diag_pivot_thresh=0.01,
                )
            except (RuntimeError, spla.MatrixRankWarning) as exc:
                raise ModelError(f"sparse factorisation failed: {exc} (matrix singular)") from None

    def solve(self, B):
        B = np.asarray(B)
        if not self.complex and np.iscomplexobj(B):
            return self.lu.solve(np.ascontiguousarray(B.real)) + 1j * self.lu.solve(np.ascontiguousarray(B.imag))
        return self.lu.solve(np.ascontiguousarray(B))

    def close(self):
        pass


def start_vector(n: int) -> np.ndarray:
    """A fixed pseudo-random starting vector for ARPACK (``eigsh(v0=...)``): without one scipy draws a new
    random vector per call, so the modes — converged only to the solver tolerance — and every result
    built on them would differ from run to run in the tenth digit. Not a constant vector: one orthogonal
    to the antisymmetric modes of a symmetric part would never find them."""
    return np.random.default_rng(20130101).uniform(-1.0, 1.0, n)


def factorize(A: sp.spmatrix, kind: str = "spd", backend: str | None = None):
    """Factorise a symmetric sparse matrix.

    kind: ``spd`` (K_ΛΛ of a constrained solid), ``symmetric`` (real indefinite, e.g. K − σM)
    or ``complex_symmetric`` ((1+iη)K − ω²M); ``symmetric_inertia`` (PARDISO only): real indefinite
    without matching and scaling, so that ``iparm[22]`` counts the negative pivots (the inertia).
    Returns an object with ``solve(B)`` (B of shape (n,) or (n, k)) and ``close()``. Raises
    :class:`ModelError` for a singular matrix.
    """
    if kind not in _MTYPE and kind != "symmetric_inertia":
        raise ValueError(f"unknown matrix kind {kind!r}")
    backend = backend or backend_name()
    if kind == "complex_symmetric":
        A = sp.csr_matrix(A, dtype=np.complex128)
    if kind == "symmetric_inertia":  # real symmetric indefinite without matching: its pivots give the inertia
        if backend != "pardiso":
            raise ValueError("kind 'symmetric_inertia' needs the PARDISO backend (SuperLU reports no inertia)")
        return _Pardiso(A, "symmetric", well_scaled=True)
    cls = _Pardiso if backend == "pardiso" else _SuperLU
    return cls(A, kind)
