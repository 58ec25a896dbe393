"""Model checks that any component's D(ω) must pass (reusable by every later component).

* **Rigid body** (grounding): a free component's static stiffness D(0) annihilates every
  consistent rigid motion of all its interfaces — for a body motion (t, θ) about the origin,
  interface i with reference point x_i and axes R_i moves by
  U_i = [R_iᵀ(t + θ × x_i), R_iᵀθ]. Also: the strain energy ½ ΨᵀKΨ of a rigid field is ≈ 0.
* **Reciprocity**: D = Dᵀ.
* **Passivity**: Im D ⪰ 0 for ω > 0 (time dependence e^{+iωt}; the power absorbed at
  interface motion U is ½ ω Uᴴ (Im D) U ≥ 0).

Each check returns a :class:`CheckResult`; ``.require()`` raises :class:`ModelError`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError, ModelError


@dataclass
class CheckResult:
    name: str
    passed: bool
    value: float
    tol: float
    detail: str = ""

    def require(self) -> "CheckResult":
        if not self.passed:
            raise ModelError(f"{self.name} check failed: {self.detail} ({self.value:.3g} > tolerance {self.tol:.1g})")
        return self


def rigid_interface_motions(interfaces) -> np.ndarray:
    """(n_Σ, 6) interface displacements of the six unit rigid-body motions of the component."""
    cols = []
    for i in interfaces:
        if i.kind != "uci":
            raise ModelError(f"rigid-body check needs UCI interfaces ({i.name!r} is {i.kind})")
        R, x = i.axes, i.ref_point
        skew = np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])  # skew @ θ = x × θ
        block = np.zeros((6, 6))
        block[:3, :3] = R.T
        block[:3, 3:] = -R.T @ skew  # θ × x = −x × θ
        block[3:, 3:] = R.T
        cols.append(block)
    return np.vstack(cols)


def rigid_body(D0: np.ndarray, interfaces, tol: float = 1e-6) -> CheckResult:
    """‖D(0) U_rigid‖ / (‖D(0)‖ ‖U_rigid‖) for the six rigid motions (should be ≈ 0)."""
    U = rigid_interface_motions(interfaces)
    D0 = np.asarray(D0)
    val = float(np.linalg.norm(D0 @ U) / (np.linalg.norm(D0) * np.linalg.norm(U)))
    return CheckResult("rigid-body", bool(val <= tol), val, tol,
                       "D(0) does not annihilate rigid motions: the component is grounded or its interfaces inconsistent")


def strain_energy_of_rigid_motion(K, psi: np.ndarray, M=None, tol: float = 1e-9) -> CheckResult:
    """max_k ψ_kᵀKψ_k relative to the mean stiffness scale ‖K‖·‖ψ‖²: ≈ 0 for rigid fields ψ."""
    e = np.abs(np.einsum("ik,ik->k", psi, K @ psi))
    scale = abs(K).max() * np.einsum("ik,ik->k", psi, psi)
    val = float((e / scale).max())
    return CheckResult("rigid strain energy", bool(val <= tol), val, tol, "a rigid motion stores strain energy")


def asymmetry_per_line(D: np.ndarray) -> np.ndarray:
    """‖D − Dᵀ‖ / ‖D‖ (Frobenius) of each (…, n, n) matrix: 0 for a reciprocal component."""
    D = np.asarray(D).reshape((-1,) + np.shape(D)[-2:])
    num = np.linalg.norm(D - np.swapaxes(D, -1, -2), axis=(-2, -1))
    return num / np.maximum(np.linalg.norm(D, axis=(-2, -1)), 1e-300)


def activity_per_line(D: np.ndarray) -> np.ndarray:
    """−min eig(Im D) / max(|eig Re D|, |eig Im D|) of each (…, n, n) matrix, ≤ 0 for a passive component
    (Im D ⪰ 0 with e^{+iωt}, ω > 0)."""
    D = np.asarray(D).reshape((-1,) + np.shape(D)[-2:])
    ev = np.linalg.eigvalsh(0.5 * (D.imag + np.swapaxes(D.imag, -1, -2)))
    er = np.linalg.eigvalsh(0.5 * (D.real + np.swapaxes(D.real, -1, -2)))
    scale = np.maximum(np.maximum(np.abs(er).max(axis=-1), np.abs(ev).max(axis=-1)), 1e-300)
    return -ev.min(axis=-1) / scale


def passive_within(D: np.ndarray, tol: float) -> bool:
    """True if every line's :func:`activity_per_line` is below ``tol``, shown cheaply (one batched Cholesky,
    ~10× faster than the eigenvalues): Im D + tol·s·I ≻ 0 with s = max(‖Re D‖_F, ‖Im D‖_F)/√n, a lower bound
    of the activity's scale. False means "perhaps not": then compute :func:`activity_per_line`."""
    D = np.asarray(D).reshape((-1,) + np.shape(D)[-2:])
    if D.shape[0] == 0:
        return True
    H = 0.5 * (D.imag + np.swapaxes(D.imag, -1, -2))
    R = 0.5 * (D.real + np.swapaxes(D.real, -1, -2))
    s = np.maximum(np.linalg.norm(R, axis=(-2, -1)), np.linalg.norm(H, axis=(-2, -1))) / np.sqrt(D.shape[-1])
    try:
        np.linalg.cholesky(H + (tol * s)[:, None, None] * np.eye(D.shape[-1]))
    except np.linalg.LinAlgError:
        return False
    return True


def reciprocity(D: np.ndarray, tol: float = 1e-8) -> CheckResult:
    """max over frequencies of ‖D − Dᵀ‖ / ‖D‖."""
    val = float(asymmetry_per_line(D).max())
    return CheckResult("reciprocity", bool(val <= tol), val, tol, "D is not symmetric")


def passivity(D: np.ndarray, tol: float = 1e-9) -> CheckResult:
    """−min eig(Im D) / max |eig(Re D, Im D)| over frequencies (should be ≤ tol)."""
    worst = max(0.0, float(activity_per_line(D).max()))
    return CheckResult("passivity", bool(worst <= tol), worst, tol, "Im D has a negative eigenvalue: the component is active")


# -- the data checks every route into a system gets ----------------------------------------------------------
#: the tolerance of a system's reciprocity and passivity checks of each component's D(ω)
DATA_TOL = 1e-6


def check_finite(where: str, f_hz, D, T) -> None:
    """Refuse non-finite D or T, naming ``where`` and the first frequency."""

    f_hz = np.atleast_1d(f_hz)
    for label, X in (("D", D), ("T", T)):
        if not np.all(np.isfinite(X)):
            k = int(np.flatnonzero(~np.isfinite(X.reshape(len(f_hz), -1)).all(axis=1))[0])
            raise InputError(f"{where}: non-finite {label} at {f_hz[k]:g} Hz")


def suspicious_data(where: str, f_hz, D, tol: float = DATA_TOL) -> list[str]:
    """What is wrong with a component's D(ω) on lines ``f_hz`` without being impossible: not reciprocal
    (D ≠ Dᵀ) or active (Im D has a negative eigenvalue at ω > 0) beyond ``tol`` — one message per rule,
    naming ``where``, the count of lines and the worst. The cheap passivity proof
    (:func:`passive_within`) runs first."""
    f_hz = np.atleast_1d(f_hz)
    pos = f_hz > 0
    active = (np.zeros(len(f_hz)) if passive_within(D[pos], tol)
              else np.where(pos, activity_per_line(D), 0.0))
    out = []
    for what, values in (("not reciprocal (D ≠ Dᵀ)", asymmetry_per_line(D)),
                         ("active (Im D has a negative eigenvalue)", active)):
        bad = values > tol
        if bad.any():
            k = int(np.argmax(values))
            out.append(f"{where}: D(ω) is {what} at {int(bad.sum())} of {len(values)} lines, worst "
                       f"{values[k]:.3g} at {f_hz[k]:g} Hz")
    return out


def outside_validity(where: str, valid, f_hz) -> str | None:
    """A message when lines ``f_hz`` leave the declared validity ``valid`` = (lo, hi) [Hz], else None."""
    lo, hi = float(valid[0]), float(valid[1])
    f0, f1 = float(np.min(f_hz)), float(np.max(f_hz))
    if f1 > hi * (1 + 1e-9) or f0 < lo * (1 - 1e-9) - 1e-12:
        return f"{where} is declared valid over {lo:g}–{hi:g} Hz; the system asks for {f0:g}–{f1:g} Hz"
    return None


def undamped(Ds, f_hz) -> bool:
    """True when no D of ``Ds`` dissipates (Im D = 0 at every line above 0 Hz)."""
    pos = np.atleast_1d(f_hz) > 0
    return bool(pos.any() and all(not np.any(D[pos].imag) for D in Ds))
