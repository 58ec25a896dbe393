"""Disc-brake roughness noise: source laws and transfer-path analysis (thesis ch. 2–3, paper A).

Level laws (ΔL in dB relative to a reference operating point):

* Eq 2.1 (Yokoi & Nakai 1982), surface roughness H:      ΔL_p = 20 log₁₀ (H/H_ref)^m,
  m = 0.8 for the overall SPL, 1.2 for the peak SPL at the rod resonances;
* Eq 2.2 (Yokoi & Nakai 1982), sliding speed V:          ΔL_p = 20 log₁₀ (V/V_ref)^n,   0.6 ≤ n ≤ 1.1;
* Eq 2.3 (Ben Abdelounis et al. 2010), both separated:   ΔL_p = 20 log₁₀ [(V/V_ref)^n (H/H_ref)^m],
  0.8 ≤ m ≤ 1.16, 0.7 ≤ n ≤ 0.96;
* Eq 3.1, contact pressure P (Hertz normal stiffness ∝ F^{2/3}, Coulomb-analogy tangential ∝ F):
  ΔL_a = 10 log₁₀ (P^α / P_ref^α), α = 2/3 normal, α = 1 tangential;
* Eq 3.2, the combined model for the interior SPL:  ΔL_p = 10 log₁₀ [(P^{2/3} + γP) / (P_ref^{2/3} + γP_ref)],
  γ = H_t/H_n (γ → 0: ∝ P^{2/3}; γ → ∞: ∝ P). γ carries the unit of P^{−1/3}: the thesis's
  γ = 0.10 is for pressures in **bar**, so pass P and P_ref in the unit γ was determined with;
* Eq 3.3: γ = sqrt(∫ |H_t|² df / ∫ |H_n|² df) over 100–1000 Hz from measured transfer functions;
* Eq 3.4: interior pressure from calliper accelerations and shaker transfer functions, the directions
  taken as uncorrelated: |p_est|² = Σ_d |a_d|² |H_{p,a_d}|² (with or without the static load).

Band totals (0.1–1 kHz) are energetic sums of the lines in the band; normalised levels are differences
to a reference case (Figs 3.2–3.7). Measured spectra are read by :mod:`components.formats.spectra`.
"""
from __future__ import annotations

import numpy as np

from .errors import InputError

P_REF_SPL = 20e-6  # Pa
M_RANGES = {"eq2.1_overall": (0.8, 0.8), "eq2.1_peak": (1.2, 1.2), "eq2.3": (0.8, 1.16)}
N_RANGES = {"eq2.2": (0.6, 1.1), "eq2.3": (0.7, 0.96)}
ALPHA = {"normal": 2.0 / 3.0, "tangential": 1.0}


def _positive(name, x):
    a = np.asarray(x, float)
    if not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise InputError(f"{name} must be positive and finite, got {x!r}")
    return a


def roughness_level_change(H, H_ref, m: float = 0.8):
    """Eq 2.1: ΔL_p [dB] for surface roughness H relative to H_ref (same statistic, e.g. Ra)."""
    return 20.0 * m * np.log10(_positive("roughness H", H) / _positive("reference roughness", H_ref))


def speed_level_change(V, V_ref, n: float = 0.8):
    """Eq 2.2: ΔL_p [dB] for sliding speed V relative to V_ref."""
    return 20.0 * n * np.log10(_positive("speed V", V) / _positive("reference speed", V_ref))


def roughness_speed_level_change(V, V_ref, H, H_ref, n: float = 0.8, m: float = 1.0):
    """Eq 2.3: ΔL_p [dB] = 20 log₁₀ [(V/V_ref)^n (H/H_ref)^m]."""
    return speed_level_change(V, V_ref, n) + roughness_level_change(H, H_ref, m)


def speed_limits(V, V_ref, law: str = "eq2.2"):
    """(low, high) ΔL_p [dB] of Eq 2.2 or 2.3 over the literature range of n (Fig 3.7's limits)."""
    if law not in N_RANGES:
        raise InputError(f"unknown speed law {law!r}; use {sorted(N_RANGES)}")
    lo, hi = N_RANGES[law]
    a, b = speed_level_change(V, V_ref, lo), speed_level_change(V, V_ref, hi)
    return np.minimum(a, b), np.maximum(a, b)


def contact_level_change(pressure, pressure_ref, direction: str | float = "normal"):
    """Eq 3.1: ΔL_a [dB] = 10 log₁₀ (P^α / P_ref^α), α = 2/3 (normal) or 1 (tangential) or a number."""
    alpha = ALPHA.get(direction, direction) if isinstance(direction, str) else float(direction)
    if isinstance(alpha, str):
        raise InputError(f"direction {direction!r}: use 'normal', 'tangential' or an exponent α")
    P = _positive("brake pressure", pressure)
    return 10.0 * alpha * np.log10(P / _positive("reference pressure", pressure_ref))


def combined_level_change(pressure, pressure_ref, gamma: float):
    """Eq 3.2: ΔL_p [dB] = 10 log₁₀ [(P^{2/3} + γP) / (P_ref^{2/3} + γP_ref)] (P, P_ref in γ's unit)."""
    if not (np.isfinite(gamma) and gamma >= 0):
        raise InputError(f"γ = {gamma!r} must be ≥ 0 (a ratio of transfer-function magnitudes)")
    P, P0 = _positive("brake pressure", pressure), _positive("reference pressure", pressure_ref)
    return 10.0 * np.log10((P ** (2 / 3) + gamma * P) / (P0 ** (2 / 3) + gamma * P0))


def band_lines(f_hz, band, what: str) -> np.ndarray:
    """The lines of ``f_hz`` inside ``band`` (lo, hi) as a mask, or an InputError naming ``what``."""
    return _band(f_hz, band, what)


def _band(f, band, what, min_lines: int = 1):
    f = np.asarray(f, float)
    lo, hi = band
    if not (lo < hi):
        raise InputError(f"{what}: band {band} must have low < high")
    if f.size < 2 or np.any(np.diff(f) <= 0):
        raise InputError(f"{what}: frequencies must be increasing (≥ 2 lines)")
    if f[0] > lo * (1 + 1e-9) or f[-1] < hi * (1 - 1e-9):
        raise InputError(f"{what}: the data cover {f[0]:g}–{f[-1]:g} Hz, not the band {lo:g}–{hi:g} Hz")
    sel = (f >= lo) & (f <= hi)
    if sel.sum() < min_lines:
        raise InputError(f"{what}: {int(sel.sum())} frequency line(s) inside the band {lo:g}–{hi:g} Hz; "
                         f"need {min_lines}")
    return sel


def gamma_from_frf(f_hz, H_t, H_n, band=(100.0, 1000.0)) -> float:
    """Eq 3.3: γ = sqrt(∫|H_t|² df / ∫|H_n|² df) over ``band`` (trapezoidal rule on the lines)."""
    sel = _band(f_hz, band, "γ (Eq 3.3)", min_lines=2)
    f = np.asarray(f_hz, float)[sel]
    Ht, Hn = np.asarray(H_t)[sel], np.asarray(H_n)[sel]
    if Ht.shape != f.shape or Hn.shape != f.shape:
        raise InputError("γ (Eq 3.3): H_t and H_n need one value per frequency")
    den = np.trapezoid(np.abs(Hn) ** 2, f)
    if not den > 0:
        raise InputError("γ (Eq 3.3): H_n is zero over the band")
    return float(np.sqrt(np.trapezoid(np.abs(Ht) ** 2, f) / den))


def interior_pressure_estimate(accelerations, transfer_functions) -> np.ndarray:
    """Eq 3.4: |p_est| per line from calliper accelerations a_d (n_dir, n_f) and transfer functions
    H_{p,a_d} = p/a_d (n_dir, n_f) [Pa/(m/s²)], directions uncorrelated."""
    a, H = np.atleast_2d(accelerations), np.atleast_2d(transfer_functions)
    if a.shape != H.shape:
        raise InputError(f"Eq 3.4: accelerations {a.shape} and transfer functions {H.shape} must match "
                         "(one row per direction, one column per frequency)")
    return np.sqrt(np.sum(np.abs(a) ** 2 * np.abs(H) ** 2, axis=0))


def spl_db(p_rms) -> np.ndarray:
    """Sound pressure level [dB re 20 µPa] of an RMS pressure [Pa]."""
    return 20.0 * np.log10(np.maximum(np.abs(np.asarray(p_rms, float)), 1e-30) / P_REF_SPL)


def band_level(f_hz, level_db, band=(100.0, 1000.0)) -> float:
    """Total level [dB] of the narrow-band levels in ``band``: 10 log₁₀ Σ 10^{L/10}."""
    sel = _band(f_hz, band, "band level")
    L = np.asarray(level_db, float)
    if L.shape != np.shape(f_hz):
        raise InputError("band level: one level per frequency line needed")
    return float(10.0 * np.log10(np.sum(10.0 ** (L[sel] / 10.0))))


def source_amplitude_scale(pressure=None, pressure_ref=None, gamma: float = 0.1, speed=None, speed_ref=None,
                           n: float = 0.8) -> float:
    """Amplitude factor 10^{ΔL/20} of a brake source relative to its reference operating point,
    from Eq 3.2 (pressure) and Eq 2.2 (speed); a unit load spectrum times this factor drives the
    suspension (powers then scale with its square)."""
    dL = 0.0
    if pressure is not None or pressure_ref is not None:
        if pressure is None or pressure_ref is None:
            raise InputError("brake source: give both pressure and pressure_ref")
        dL += float(combined_level_change(pressure, pressure_ref, gamma))
    if speed is not None or speed_ref is not None:
        if speed is None or speed_ref is None:
            raise InputError("brake source: give both speed and speed_ref")
        dL += float(speed_level_change(speed, speed_ref, n))
    return float(10.0 ** (dL / 20.0))
