"""``uci uncertainty``: Monte Carlo (or Latin hypercube) over placements and tunable parameters.

Each ``--sample COMPONENT.PARAM=DIST`` gives a parameter a distribution of its *absolute* value:

* ``uniform(lo, hi)``;
* ``normal(mean, sd)``;
* ``triangular(lo, mode, hi)``;
* ``lognormal(median, sd_log)``, with sd_log the standard deviation of ln x.

A mounting tolerance of ±3° on bushing 2's nominal 90° is ``bushing2.angle_y=uniform(87,93)``. A rubber
batch spread of 15 % on the shipped G0 = 0.5 MPa is ``bushing1.rubber.G0=normal(5e5,7.5e4)``, and one of
20 % on its loss factor ``bushing1.loss_scale=uniform(0.8,1.2)``.

Samples
-------
Samples u ∈ [0, 1)^d are drawn from numpy's PCG64 (``mc``) or from scipy's Latin hypercube (``lhs``, one
sample in each of N equal-probability strata per parameter), both seeded. They are then mapped through
each distribution's inverse CDF, so a seed reproduces the samples exactly. The points are evaluated like a
sweep's (:func:`orchestrator.sweep.run_points`): in chunks, checkpointed in ``--out`` and resumable,
either on local processes or on a Dask scheduler (``--scheduler``). The untouched components are
condensed onto the varied ones' DOFs.

Statistics
----------
Per line and load case: the median, the 5 % and 95 % quantiles and the mean of the power into the
receiver (and of the SPL at each target).

Per band (:func:`orchestrator.targets.bands`, or ``--band LO:HI``): the band power level
L_W = 10 log₁₀(Σ_lines P / 1 pW) of every sample, and its histogram. Also per band: Spearman's rank
correlation of every parameter with L_W, which says which tolerance matters most for it.

Outputs
-------
``uncertainty.csv`` and ``uncertainty.h5`` hold the per-line statistics. ``samples.csv`` holds every
sample's parameters and band levels. ``rank_correlation.csv`` holds the rank correlations.
``uncertainty.png`` shows the median spectrum with its 5–95 % band, the band-level histograms and the
rank correlations.
"""
from __future__ import annotations

import re

import numpy as np

from components.errors import InputError
from components.tpa import spl_db

from ..io import all_or_nothing, atomic_path, check_point_budget, prepare_output_folder, save_figure, write_csv
from ..model import build_system
from ..plotting import fixed_layout, pyplot
from ..sweep import check_values, parameter_column, run_points, unique_keys
from ..system import load_system
from ..targets import bands as default_bands

DISTRIBUTIONS = {"uniform": 2, "normal": 2, "triangular": 3, "lognormal": 2}
METHODS = ("mc", "lhs")
QUANTILES = (0.05, 0.5, 0.95)


def parse_sample(text: str):
    """``COMPONENT.PARAM=DIST(a, b[, c])`` → (component, parameter, frozen scipy distribution, text)."""
    from scipy import stats

    m = re.fullmatch(r"\s*([^.=\s]+)\.([^=\s]+)\s*=\s*(\w+)\s*\((.*)\)\s*", text)
    if not m:
        raise InputError(f"--sample {text!r}: expected COMPONENT.PARAM=DIST(ARGS), e.g. bushing2.angle_y=uniform(87,93)")
    comp, param, dist, args = m.groups()
    where = f"--sample {comp}.{param}"
    if dist not in DISTRIBUTIONS:
        raise InputError(f"{where}: unknown distribution {dist!r} (use {', '.join(DISTRIBUTIONS)})")
    try:
        a = [float(x) for x in args.split(",")] if args.strip() else []
    except ValueError:
        raise InputError(f"{where}: {dist}({args}) needs numbers") from None
    if len(a) != DISTRIBUTIONS[dist] or not np.all(np.isfinite(a)):
        raise InputError(f"{where}: {dist} takes {DISTRIBUTIONS[dist]} finite numbers, got ({args})")
    if dist == "uniform":
        if not a[0] < a[1]:
            raise InputError(f"{where}: uniform(lo, hi) needs lo < hi, got ({args})")
        d = stats.uniform(a[0], a[1] - a[0])
    elif dist == "normal":
        if not a[1] > 0:
            raise InputError(f"{where}: normal(mean, sd) needs sd > 0, got ({args})")
        d = stats.norm(a[0], a[1])
    elif dist == "triangular":
        lo, mode, hi = a
        if not (lo <= mode <= hi and lo < hi):
            raise InputError(f"{where}: triangular(lo, mode, hi) needs lo ≤ mode ≤ hi and lo < hi, got ({args})")
        d = stats.triang((mode - lo) / (hi - lo), lo, hi - lo)
    else:
        if not (a[0] > 0 and a[1] > 0):
            raise InputError(f"{where}: lognormal(median, sd_log) needs median > 0 and sd_log > 0, got ({args})")
        d = stats.lognorm(a[1], scale=a[0])
    return comp, param, d, f"{dist}({', '.join(f'{x:g}' for x in a)})"


def draw(dists, n: int, method: str = "mc", seed: int = 0) -> np.ndarray:
    """(n, d) samples of the frozen distributions ``dists`` by inverse CDF of seeded uniforms."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise InputError(f"--samples {n!r}: expected a whole number ≥ 1")
    if method not in METHODS:
        raise InputError(f"--method {method!r}: expected {' or '.join(METHODS)}")
    d = len(dists)
    if method == "lhs":
        from scipy.stats import qmc

        u = qmc.LatinHypercube(d=d, seed=np.random.default_rng(seed)).random(n)
    else:
        u = np.random.default_rng(seed).random((n, d))
    u = np.clip(u, 1e-12, 1 - 1e-12)  # a normal's ppf(0) is −∞
    return np.column_stack([dist.ppf(u[:, k]) for k, dist in enumerate(dists)])


def band_levels(f, P, bands) -> np.ndarray:
    """Band power levels [dB re 1 pW] (n_samples, n_bands, n_loads) of P (n_samples, n_f, n_loads) [W/line]."""
    out = np.empty((P.shape[0], len(bands), P.shape[2]))
    for b, (lo, hi) in enumerate(bands):
        sel = (f >= lo) & (f <= hi)
        out[:, b] = 10 * np.log10(np.maximum(P[:, sel].sum(axis=1), 1e-300) / 1e-12)
    return out


def rank_correlation(values, levels) -> np.ndarray:
    """Spearman's ρ (d, n_bands, n_loads) of each parameter's samples with each band level."""
    from scipy.stats import spearmanr

    n, d = values.shape
    out = np.full((d,) + levels.shape[1:], np.nan)
    if n < 3:
        return out
    for k in range(d):
        if np.ptp(values[:, k]) == 0:
            continue
        for b in range(levels.shape[1]):
            for li in range(levels.shape[2]):
                if np.ptp(levels[:, b, li]) > 0:
                    out[k, b, li] = spearmanr(values[:, k], levels[:, b, li]).statistic
    return out


@all_or_nothing
def run_study(system: str, samples: list[str], n: int, out: str, method: str = "mc", seed: int = 0,
              band_specs=None, fmu_dir: str | None = None, scheduler: str | None = None, workers: int | None = None,
              chunk_size: int = 50, progress: bool = True, strict: bool = False) -> list[str]:
    """``uci uncertainty``: ``n`` samples of the ``samples`` distributions on ``system``, their power (and
    target SPL) statistics per line and band, written to ``out``; returns the report lines."""

    if not samples:
        raise InputError("uncertainty: give at least one --sample COMPONENT.PARAM=DIST")
    specs = [parse_sample(s) for s in samples]
    keys = unique_keys([(c, p) for c, p, _, _ in specs], "--sample")

    check_point_budget(n, load_system(system), len(keys), f"--samples {n}")  # before a sample is drawn
    values = draw([d for _, _, d, _ in specs], n, method, seed)
    model = build_system(system, progress=progress, fmu_dir=fmu_dir, strict=strict)
    try:
        f = model.f_hz
        bands = default_bands(f) if not band_specs else [_band(s, f) for s in band_specs]
        check_values(model, [(comp, param, (col.min(), col.max()), f"--sample {comp}.{param}={text}: the sampled value")
                             for (comp, param, _, text), col in zip(specs, values.T)])  # before any work
        points = [dict(zip(keys, row)) for row in values.tolist()]
        prepare_output_folder(out)
        res = run_points(model, points, out, scheduler=scheduler, chunk_size=chunk_size, workers=workers,
                         progress=progress, keep=("power_total", "target_pressure"))
        P = res["power_total"]  # (n, n_f, n_loads)
        levels = band_levels(f, P, bands)
        rho = rank_correlation(values, levels)
        spl = spl_db(res["target_pressure"]) if "target_pressure" in res else None  # (n, n_f, n_t, n_loads)
        files = _write(out, model, specs, values, P, spl, bands, levels, rho, method, seed)
    finally:
        model.close()
    lines = [f"wrote {out}/: {', '.join(files)} ({n} samples, {method}, seed {seed})"]
    loads = [ld.name for ld in model.spec.loads]
    for b, (lo, hi) in enumerate(bands):
        for li, load in enumerate(loads):
            q = np.quantile(levels[:, b, li], QUANTILES)
            top = np.nanargmax(np.abs(rho[:, b, li])) if np.any(np.isfinite(rho[:, b, li])) else None
            most = (f"; most influential {keys[top][0]}.{keys[top][1]} (ρ = {rho[top, b, li]:+.2f})"
                    if top is not None else "")
            lines.append(f"  {lo:g}–{hi:g} Hz, load {load}: band power {q[1]:.1f} dB re 1 pW, 5–95 % "
                         f"{q[0]:.1f}–{q[2]:.1f} dB{most}")
    return lines


def _band(text: str, f) -> tuple[float, float]:
    lo, hi = _lohi(text)
    if not (f[0] <= hi and lo <= f[-1]) or not np.any((f >= lo) & (f <= hi)):
        raise InputError(f"--band {text}: no line of the system's {f[0]:g}–{f[-1]:g} Hz inside")
    return lo, hi


def _lohi(text: str) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in text.split(":"))
    except ValueError:
        raise InputError(f"--band {text!r}: expected LO:HI in Hz") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo < hi):
        raise InputError(f"--band {text!r}: expected 0 ≤ LO < HI")
    return lo, hi


def _write(out, model, specs, values, P, spl, bands, levels, rho, method, seed) -> list[str]:
    import h5py

    f = model.f_hz
    loads = [ld.name for ld in model.spec.loads]
    targets = list(model.ntf.targets) if spl is not None else []
    names = [parameter_column(c, p) for c, p, _, _ in specs]
    q = np.quantile(P, QUANTILES, axis=0)  # (3, n_f, n_loads)
    mean = P.mean(axis=0)
    header = ["frequency_hz"]
    cols = [f]
    for li, load in enumerate(loads):
        header += [f"{load}.power_p05_w", f"{load}.power_median_w", f"{load}.power_p95_w", f"{load}.power_mean_w"]
        cols += [q[0, :, li], q[1, :, li], q[2, :, li], mean[:, li]]
        for t, target in enumerate(targets):
            qs = np.quantile(spl[:, :, t, li], QUANTILES, axis=0)
            header += [f"{load}.{target}.spl_p05_db", f"{load}.{target}.spl_median_db", f"{load}.{target}.spl_p95_db"]
            cols += list(qs)
    write_csv(f"{out}/uncertainty.csv", header, np.column_stack(cols).tolist())
    band_names = [f"{lo:g}_{hi:g}hz" for lo, hi in bands]
    write_csv(f"{out}/samples.csv", ["sample"] + names
              + [f"{load}.band_{b}_power_db_re_1pw" for load in loads for b in band_names],
              [[k] + values[k].tolist() + [levels[k, b, li] for li in range(len(loads)) for b in range(len(bands))]
               for k in range(len(values))])
    write_csv(f"{out}/rank_correlation.csv", ["parameter", "band_lo_hz", "band_hi_hz", "load", "spearman_rho"],
              [[names[k], lo, hi, load, rho[k, b, li]] for k in range(len(names))
               for b, (lo, hi) in enumerate(bands) for li, load in enumerate(loads)])
    hist = []  # the band-level histograms of the figure, as data: the same bins
    for li, load in enumerate(loads):
        for b, (lo, hi) in enumerate(bands):
            counts, edges = np.histogram(levels[:, b, li], bins=histogram_bins(len(P)))
            hist += [[lo, hi, load, edges[k], edges[k + 1], int(counts[k])] for k in range(len(counts))]
    write_csv(f"{out}/band_histogram.csv", ["band_lo_hz", "band_hi_hz", "load", "bin_lo_db_re_1pw",
                                            "bin_hi_db_re_1pw", "samples"], hist)
    with atomic_path(f"{out}/uncertainty.h5") as tmp:
        with h5py.File(tmp, "w") as h:
            h.attrs["method"], h.attrs["seed"] = method, int(seed)
            h.attrs["parameters"] = np.array(names, dtype="S")
            h.attrs["distributions"] = np.array([s[3] for s in specs], dtype="S")
            h.attrs["loads"] = np.array(loads, dtype="S")
            h.attrs["bands_hz"] = np.array(bands, float)
            h["frequency_hz"] = f
            h["parameter_values"] = values
            h["power_w"] = P
            h["power_quantiles_w"] = q
            h.attrs["quantiles"] = np.array(QUANTILES)
            h["band_power_db_re_1pw"] = levels
            h["spearman_rho"] = rho
            if targets:
                h.attrs["targets"] = np.array(targets, dtype="S")
                h["spl_db"] = spl
    _figure(out, model, names, P, q, bands, levels, rho, loads)
    return ["uncertainty.csv", "samples.csv", "rank_correlation.csv", "band_histogram.csv", "uncertainty.h5",
            "uncertainty.png"]


def histogram_bins(n_samples: int) -> int:
    """Bins of the band-level histograms (figure and ``band_histogram.csv``): n/10, 5 … 50."""
    return max(5, min(50, n_samples // 10))


def _figure(out, model, names, P, q, bands, levels, rho, loads) -> None:
    plt = pyplot()
    f = model.f_hz
    n_l = len(loads)
    fig, axes = plt.subplots(3, n_l, figsize=(6.5 * n_l, 12), squeeze=False)
    for li, load in enumerate(loads):
        ax = axes[0, li]
        ax.fill_between(f, q[0, :, li], q[2, :, li], alpha=0.3, label="5–95 %")
        ax.semilogy(f, q[1, :, li], "k", lw=1.2, label="median")
        ax.set_title(f"power into {model.spec.receiver}, load {load}: {len(P)} samples")
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("power [W]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        ax = axes[1, li]
        for b, (lo, hi) in enumerate(bands):
            ax.hist(levels[:, b, li], bins=histogram_bins(len(P)), alpha=0.6, label=f"{lo:g}–{hi:g} Hz")
        ax.set_xlabel("band power [dB re 1 pW]")
        ax.set_ylabel("samples")
        ax.legend(fontsize=8)
        ax = axes[2, li]
        width = 0.8 / len(bands)
        x = np.arange(len(names))
        for b, (lo, hi) in enumerate(bands):
            ax.bar(x + b * width, np.nan_to_num(rho[:, b, li]), width, label=f"{lo:g}–{hi:g} Hz")
        ax.set_xticks(x + 0.4 - width / 2, names, rotation=20, fontsize=7)
        ax.axhline(0, color="k", lw=0.8)
        ax.set_ylim(-1, 1)
        ax.set_ylabel("Spearman ρ with the band power")
        ax.legend(fontsize=8)
    fixed_layout(fig, right=0.5, bottom=1.0, hspace=0.35)  # room for the parameter names under the last row
    save_figure(fig, f"{out}/uncertainty.png")
    plt.close(fig)
