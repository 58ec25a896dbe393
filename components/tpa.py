"""Transfer path analysis at the receiver: noise transfer functions, target pressure, path and DOF
contributions, SPL with and without A-weighting.

A receiver (the car body) carries noise transfer functions (NTFs) ``H[t, j] = p_t / F_j``: the sound
pressure at target ``t`` (driver's ear, rear passenger) per unit force or moment ``F_j`` applied to the
receiver at interface DOF ``j`` (6 per interface, [fx, fy, fz, mx, my, mz] in the receiver's own
interface axes; Pa/N and Pa/(N·m)). With the interface forces of the coupled system (Eq 5.1,
``F = D U + T`` on the receiver) the target pressure is the sum of the path contributions

    p_t(ω) = Σ_paths Σ_DOF H[t, j](ω) F_j(ω)        (the classic TPA sum; thesis Eq 3.4 is its
                                                     special case with accelerations as the inputs)

Contributions are complex phasors: they interfere, their magnitudes do not add. Each is ranked by its
band level and by its projection on the total, Re(c p*) / |p|, which does add up to |p| (a negative
projection cancels part of the total).

Amplitudes are peak phasors of e^{+iωt} (as F and U everywhere); levels use p_rms = |p| / √2.

Examples
--------
>>> import numpy as np
>>> f = np.array([100.0, 1000.0])
>>> np.round(a_weighting_db(f), 2)
array([-19.14,   0.  ])
>>> H = np.ones((2, 1, 6)) * 1e-3               # 1 mPa/N from every DOF of one interface, one target
>>> F = np.zeros((2, 6, 1), complex); F[:, 2, 0] = 2.0        # 2 N along z, one load case
>>> c = contributions(H, F)                     # (n_f, n_targets, n_dofs, n_loads)
>>> complex(c.sum(axis=2)[0, 0, 0])
(0.002+0j)
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .contract import NAME_RE, NAME_RULE
from .errors import InputError

P_REF = 20e-6  # Pa, the reference of sound pressure levels
DOF_NAMES = ("fx", "fy", "fz", "mx", "my", "mz")  # the input of each NTF column, per interface
DOF_UNITS = ("Pa_per_N",) * 3 + ("Pa_per_Nm",) * 3

# IEC 61672-1:2013 Annex E: the A-weighting's pole frequencies [Hz]
_F1, _F2, _F3, _F4 = 20.598997, 107.65265, 737.86223, 12194.217


def _ra(f_hz):
    f2 = np.asarray(f_hz, float) ** 2
    return (_F4**2 * f2**2) / ((f2 + _F1**2) * np.sqrt((f2 + _F2**2) * (f2 + _F3**2)) * (f2 + _F4**2))


def a_weighting_db(f_hz) -> np.ndarray:
    """A-weighting [dB] at ``f_hz``: IEC 61672-1 Annex E's closed form, normalised to exactly 0 dB at
    1 kHz (the standard's A_1000 = −2.000 dB is that normalisation rounded: −1.99966 dB)."""
    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(_ra(f_hz) / _ra(1000.0))


def spl_db(p, a_weighted: bool = False, f_hz=None) -> np.ndarray:
    """Sound pressure level [dB re 20 µPa] of peak phasors ``p`` (p_rms = |p|/√2); with ``a_weighted``
    the A-weighting at ``f_hz`` (broadcast along the first axis) is added."""
    L = 20.0 * np.log10(np.maximum(np.abs(np.asarray(p)) / np.sqrt(2.0), 1e-30) / P_REF)
    if a_weighted:
        if f_hz is None:
            raise InputError("an A-weighted level needs the frequencies")
        L = L + a_weighting_db(f_hz).reshape((-1,) + (1,) * (L.ndim - 1))
    return L


def band_level_db(levels_db, axis: int = 0) -> np.ndarray:
    """Energetic sum of narrow-band levels along ``axis``: 10 log₁₀ Σ 10^{L/10}."""
    return 10.0 * np.log10(np.sum(10.0 ** (np.asarray(levels_db, float) / 10.0), axis=axis))


def contributions(H, F) -> np.ndarray:
    """Contribution phasors c[f, t, j, l] = H[f, t, j] F[f, j, l] of every input DOF ``j`` to every
    target ``t``, for every load case ``l``; their sum over ``j`` is the target pressure."""
    H, F = np.asarray(H), np.asarray(F)
    if H.ndim != 3 or F.ndim != 3 or H.shape[0] != F.shape[0] or H.shape[2] != F.shape[1]:
        raise InputError(f"contributions: NTFs {H.shape} (n_f, n_targets, n_dofs) and forces {F.shape} "
                         "(n_f, n_dofs, n_loads) do not match")
    return H[:, :, :, None] * F[:, None, :, :]


def projection(c, p) -> np.ndarray:
    """Re(c p*)/|p|: the part of contribution ``c`` in phase with the total ``p`` (they sum to |p|)."""
    p = np.asarray(p)
    return np.real(np.asarray(c) * np.conj(p)) / np.maximum(np.abs(p), 1e-300)


def unique_targets(targets) -> list:
    """``targets`` as a list, refused if one is named twice."""
    targets = list(targets)
    twice = sorted({t for t in targets if targets.count(t) > 1})
    if twice:
        raise InputError(f"targets {twice} named twice")
    return targets


@dataclass
class NoiseTransferFunctions:
    """p/F of the receiver's interface DOFs to named targets, tabulated on frequency.

    Attributes
    ----------
    f_hz : (n_f,) strictly increasing table frequencies [Hz]
    targets : target names (driver_ear, rear_left, …)
    interfaces : the receiver's interface names, 6 input DOFs each (:data:`DOF_NAMES`)
    H : (n_f, n_targets, 6 n_interfaces) complex [Pa/N, Pa/(N·m)]
    source : where the table came from (for messages)
    """

    f_hz: np.ndarray
    targets: list[str]
    interfaces: list[str]
    H: np.ndarray
    source: str = ""
    whole: "NoiseTransferFunctions | None" = field(default=None, repr=False, compare=False)  # of a selection

    def __post_init__(self):
        self.f_hz = np.atleast_1d(np.asarray(self.f_hz, float))
        self.H = np.asarray(self.H, complex)
        if isinstance(self.targets, str) or isinstance(self.interfaces, str):
            raise InputError(f"{self.source or 'NTF table'}: targets and interfaces must be lists of names")
        self.targets, self.interfaces = [str(t) for t in self.targets], [str(i) for i in self.interfaces]
        where = self.source or "NTF table"

        for t in self.targets:  # target names become file names (tpa_<target>.png) and CSV columns
            if not NAME_RE.fullmatch(t):
                raise InputError(f"{where}: target name {t!r} is not allowed: use {NAME_RULE}")
        for what, names in (("target", self.targets), ("interface", self.interfaces)):
            twice = sorted({n for n in names if names.count(n) > 1})
            if twice:
                raise InputError(f"{where}: {what}(s) {twice} named twice")
        if not self.targets:
            raise InputError(f"{where}: no targets")
        shape = (len(self.f_hz), len(self.targets), 6 * len(self.interfaces))
        if self.H.shape != shape:
            raise InputError(f"{where}: H has shape {self.H.shape}, expected {shape} (lines, targets, 6 × interfaces)")
        if len(self.f_hz) < 1 or np.any(np.diff(self.f_hz) <= 0) or not np.all(np.isfinite(self.f_hz)):
            raise InputError(f"{where}: the frequencies must increase strictly")
        if not np.all(np.isfinite(self.H)):
            k = int(np.flatnonzero(~np.isfinite(self.H).all(axis=(1, 2)))[0])
            raise InputError(f"{where}: non-finite NTF at {self.f_hz[k]:g} Hz")

    def check_receiver(self, interfaces, receiver: str) -> None:
        """The table's interfaces must be the receiver's, in any order, and all of them."""
        names = [i if isinstance(i, str) else i.name for i in interfaces]  # names or Interfaces
        missing, extra = sorted(set(names) - set(self.interfaces)), sorted(set(self.interfaces) - set(names))
        if missing or extra:
            raise InputError(f"{self.source or 'NTF table'}: its interfaces {self.interfaces} do not match the "
                             f"interfaces {names} of receiver {receiver!r}" + (f" (missing {missing})" if missing else "")
                             + (f" (unknown {extra})" if extra else ""))

    def at(self, f_hz, interfaces=None) -> np.ndarray:
        """H (n_f, n_targets, 6 n_interfaces) at ``f_hz``, real and imaginary parts interpolated
        linearly between table lines, columns in the order of ``interfaces`` (default the table's);
        a frequency outside the table is an error naming it (never an extrapolation)."""
        f = np.atleast_1d(np.asarray(f_hz, float))
        lo, hi = self.f_hz[0], self.f_hz[-1]
        out = f[(f < lo * (1 - 1e-12)) | (f > hi * (1 + 1e-12))]
        if out.size:
            raise InputError(f"{self.source or 'NTF table'}: {out[0]:g} Hz is outside its table {lo:g}–{hi:g} Hz")
        if len(self.f_hz) == 1:
            H = np.repeat(self.H, len(f), axis=0)
        else:
            k = np.clip(np.searchsorted(self.f_hz, f, side="right") - 1, 0, len(self.f_hz) - 2)
            w = ((np.clip(f, lo, hi) - self.f_hz[k]) / (self.f_hz[k + 1] - self.f_hz[k]))[:, None, None]
            H = (1 - w) * self.H[k] + w * self.H[k + 1]
        if interfaces is not None:
            names = [i if isinstance(i, str) else i.name for i in interfaces]  # names or Interfaces
            cols = np.concatenate([6 * self.interfaces.index(n) + np.arange(6) for n in names])
            H = H[:, :, cols]
        return H

    def select(self, targets) -> "NoiseTransferFunctions":
        """The table restricted to ``targets``, each one in the whole table (a selection selects again from
        all of it)."""
        whole = self.whole or self
        targets = unique_targets(targets)
        unknown = [t for t in targets if t not in whole.targets]
        if unknown:
            raise InputError(f"{whole.source or 'NTF table'}: no target(s) {unknown} (it has {whole.targets})")
        idx = [whole.targets.index(t) for t in targets]
        return NoiseTransferFunctions(whole.f_hz, targets, whole.interfaces, whole.H[:, idx], whole.source, whole)


# -- blocked forces ---------------------------------------------------------------------------------------
#: singular values below this fraction of the largest make an indicator set rank-deficient
RANK_TOL = 1e-10
METHODS = ("none", "tsvd", "tikhonov")


@dataclass
class Identification:
    """Blocked forces identified in situ, with what the inversion saw at every line."""

    F: np.ndarray  # (n_f, n_unknowns, n_loads)
    condition: np.ndarray  # (n_f,) σ_max/σ_min of the scaled indicator FRF matrix
    rank: np.ndarray  # (n_f,) numerical rank (σ ≥ RANK_TOL σ_max)
    kept: np.ndarray  # (n_f,) singular values used (TSVD) or n_unknowns
    method: str
    reg: float


def identify_blocked_forces(Y, u, method: str = "tikhonov", reg: float = 1e-3) -> Identification:
    """In-situ blocked forces F_bl = Y⁺ u, line by line, from operational responses ``u`` (n_f, m, n_loads)
    at m indicator DOFs and the assembled FRFs ``Y`` (n_f, m, n) from unit forces at the n interface DOFs
    to the indicators (m ≥ n: over-determined; the indicators on the passive side of the interface).

    The system is solved in equilibrated form, Ys = diag(R) Y diag(C) with unit row norms and equal column
    norms (:func:`equilibrate`): the columns so newtons and newton-metres weigh alike, the rows so every
    indicator counts alike whatever its unit (metres, radians) — a row-weighted least squares, not the plain
    Y⁺u, when m > n. The scaling is unique, so the condition number, the rank and every regularised force do
    not depend on the units of the responses or the forces (a change of units D₁ Y D₂ gives the same Ys);
    ``method``: ``"none"`` (no regularisation; a rank-deficient set is refused with its rank and condition
    number), ``"tsvd"`` (singular values below ``reg`` σ_max
    dropped) or ``"tikhonov"`` (filter σ/(σ² + λ²), λ = ``reg`` σ_max, or ``reg = "gcv"``: λ per line by
    generalised cross-validation, :func:`gcv_lambda`)."""
    Y, u = np.asarray(Y, complex), np.asarray(u, complex)
    if method not in METHODS:
        raise InputError(f"blocked forces: method {method!r}; use one of {', '.join(METHODS)}")
    if Y.ndim != 3 or u.ndim != 3 or Y.shape[:2] != u.shape[:2]:
        raise InputError(f"blocked forces: FRFs {Y.shape} (n_f, m, n) and responses {u.shape} (n_f, m, n_loads) "
                         "do not match")
    n_f, m, n = Y.shape
    for what, X in (("FRFs", Y), ("responses", u)):
        bad = ~np.isfinite(X)
        if bad.any():
            k, j = np.argwhere(bad)[0][:2]
            raise InputError(f"blocked forces: non-finite {what} at line {k} of {n_f}, indicator row {j}")
    if m < n:
        raise InputError(f"blocked forces: {m} indicator DOFs for {n} unknowns; need at least as many indicators")
    if reg == "gcv":
        if method != "tikhonov":
            raise InputError("blocked forces: reg = 'gcv' chooses Tikhonov's λ; use it with method tikhonov")
    elif not (np.isfinite(reg) and reg >= 0) or (method != "none" and reg == 0):
        raise InputError(f"blocked forces: regularisation {reg!r} must be > 0 for {method}")
    if np.any(np.linalg.norm(Y, axis=2) == 0) or np.any(np.linalg.norm(Y, axis=1) == 0):
        raise InputError("blocked forces: an indicator sees none of the interface forces, or a force reaches no "
                         "indicator (a zero row or column of the FRF matrix)")
    R, C = equilibrate(Y)
    r, c = 1.0 / R, 1.0 / C  # Ys = diag(R) Y diag(C): Y F = u  ⇔  Ys (F / C) = R u
    Ys = Y / r[:, :, None] / c[:, None, :]
    Uu, s, Vh = np.linalg.svd(Ys, full_matrices=False)
    rank = np.sum(s >= RANK_TOL * s[:, :1], axis=1)
    cond = s[:, 0] / np.maximum(s[:, -1], 1e-300)
    if method == "none":
        bad = np.flatnonzero(rank < n)
        if bad.size:
            k = bad[0]
            raise InputError(f"blocked forces: the indicator set is rank-deficient (rank {rank[k]} of {n} unknowns, "
                             f"condition number {cond[k]:.3g}) at line {k} of {n_f}: add or move indicators, or "
                             "regularise (tsvd, tikhonov)")
        filt = 1.0 / s
        kept = np.full(n_f, n)
    elif method == "tsvd":
        keep = s >= reg * s[:, :1]
        filt = np.where(keep, 1.0 / s, 0.0)
        kept = keep.sum(axis=1)
    else:
        us0 = u / r[:, :, None]
        lam = reg * s[:, :1] if reg != "gcv" else gcv_lambda(Uu, s, us0)[:, None]
        filt = s / (s**2 + lam**2)
        kept = np.full(n_f, n)
    us = u / r[:, :, None]
    Fs = np.einsum("fkn,fk,fmk,fml->fnl", np.conj(Vh), filt, np.conj(Uu), us)  # V diag(filt) Uᴴ u
    F = Fs / c[:, :, None]
    return Identification(F, cond, rank, kept, method, reg if reg == "gcv" else float(reg))


def equilibrate(Y, tol: float = 1e-12, max_iter: int = 500):
    """Row and column scalings R (n_f, m), C (n_f, n) > 0 per line such that Ys = diag(R) Y diag(C) has
    every row of unit 2-norm and every column of 2-norm √(m/n): Sinkhorn–Knopp iteration on |Y|² (Sinkhorn
    and Knopp 1967), whose scaled matrix is unique for an FRF matrix without zero rows or columns — hence
    the same for Y and for D₁ Y D₂ (any change of units). Iterated to ``tol`` in the row and column sums
    (linear convergence; a few tens of sweeps for a dense FRF matrix)."""
    A = np.abs(np.asarray(Y)) ** 2  # (n_f, m, n)
    n_f, m, n = A.shape
    r, c = np.ones((n_f, m)), np.ones((n_f, n))
    for _ in range(max_iter):
        r = 1.0 / np.einsum("fmn,fn->fm", A, c)
        c = (m / n) / np.einsum("fmn,fm->fn", A, r)
        rows = r * np.einsum("fmn,fn->fm", A, c)  # after the column step; columns are exact now
        if np.max(np.abs(rows - 1.0)) <= tol:
            break
    return np.sqrt(r), np.sqrt(c)


def gcv_lambda(U, s, b, grid=np.logspace(-6, 0, 61)) -> np.ndarray:
    """Tikhonov's λ per line by generalised cross-validation (Golub, Heath & Wahba 1979): the λ on
    ``grid`` × σ_max minimising ‖(I − A A_λ⁺) b‖² / tr(I − A A_λ⁺)², from the SVD A = U diag(s) Vᴴ of each
    line (U (n_f, m, k), s (n_f, k)) and the right-hand sides b (n_f, m, n_loads), all loads together."""
    beta = np.einsum("fmk,fml->fkl", np.conj(U), b)  # (n_f, k, n_loads)
    outside = np.maximum(np.sum(np.abs(b) ** 2, axis=(1, 2)) - np.sum(np.abs(beta) ** 2, axis=(1, 2)), 0.0)
    m = U.shape[1]
    lam = grid[None, :] * s[:, :1]  # (n_f, n_grid)
    phi = s[:, None, :] ** 2 / (s[:, None, :] ** 2 + lam[:, :, None] ** 2)  # (n_f, n_grid, k)
    resid = np.einsum("fgk,fkl->fg", (1 - phi) ** 2, np.abs(beta) ** 2) + outside[:, None]
    dof = m - phi.sum(axis=2)
    score = resid / np.maximum(dof, 1e-12) ** 2
    return lam[np.arange(len(s)), np.argmin(score, axis=1)]


def relative_error(Y, F, u) -> np.ndarray:
    """Per line ‖Y F − u‖ / ‖u‖ over indicators and load cases: an on-board validation on held-out
    indicators (Y, u not used in the identification)."""
    pred = np.einsum("fmn,fnl->fml", np.asarray(Y), np.asarray(F))
    return np.linalg.norm(pred - u, axis=(1, 2)) / np.maximum(np.linalg.norm(u, axis=(1, 2)), 1e-300)
