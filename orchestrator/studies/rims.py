"""``uci rim-study``: the five rims of thesis Table 6.1 — mass, static and dynamic out-of-plane disc
stiffness — and the SPL correlation of Eq 6.1 / Fig 6.3 on user-supplied per-rim SPL data."""
from __future__ import annotations

import csv

import numpy as np

from components.errors import InputError
from components.parts import rim

from ..io import all_or_nothing, frequency_grid, prepare_output_folder, save_figure, write_csv
from ..model import build_system
from ..plotting import pyplot as _plt
from ..pool import run_jobs
from ..registry import make_builtin, prebuild
from ..report import finish

#: the five rims of thesis Table 6.1 (description, mass kg, static stiffness kN/m)
TABLE_6_1 = {
    "rim1": ("steel, no spokes", 8.0, 1379.0),
    "rim2": ("aluminium, 7 spokes", 7.5, 3619.0),
    "rim3": ("aluminium, 7 spokes", 10.3, 6866.0),
    "rim4": ("aluminium, 7 × 2 spokes", 9.3, 5430.0),
    "rim5": ("aluminium, 10 spokes", 7.4, 5007.0),
}


def trend_r2(x, y) -> dict:
    """Thesis Eq 6.1 on a least-squares trend line y ≈ a x + b:
    R² = Σ(v₁ − v̄₁)(v₂ − v̄₂) / sqrt(Σ(v₁ − v̄₁)² Σ(v₂ − v̄₂)²) with v₁ the values and v₂ the trend-line
    values (as written in the thesis this is the correlation of the values with their trend, which for a
    least-squares line equals |r|; the coefficient of determination r² is returned too)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if x.shape != y.shape or x.ndim != 1 or x.size < 3:
        raise InputError("trend/R²: need the same number (≥ 3) of x and y values")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise InputError("trend/R²: values must be finite")
    if np.ptp(x) == 0:
        raise InputError("trend/R²: the x values are all equal")
    a, b = np.polyfit(x, y, 1)
    v1, v2 = y, a * x + b
    num = np.sum((v1 - v1.mean()) * (v2 - v2.mean()))
    den = np.sqrt(np.sum((v1 - v1.mean()) ** 2) * np.sum((v2 - v2.mean()) ** 2))
    eq61 = float(num / den) if den > 0 else float("nan")
    return {"slope": float(a), "intercept": float(b), "eq6_1": eq61, "r2": float(np.corrcoef(x, y)[0, 1] ** 2)}


def read_spl(path, rims) -> dict[str, dict[str, float]]:
    """SPL CSV: column ``rim`` plus one column per frequency range / quantity (dB)."""
    try:
        with open(path, newline="") as fh:
            rows = list(csv.DictReader(fh))
    except OSError as exc:
        raise InputError(f"{path}: {exc.strerror}") from None
    if not rows or "rim" not in rows[0] or len(rows[0]) < 2:
        raise InputError(f"{path}: expected a column 'rim' and ≥ 1 SPL column (dB)")
    cols = [c for c in rows[0] if c != "rim"]
    out = {}
    for r in rows:
        if r["rim"] not in rims:
            raise InputError(f"{path}: unknown rim {r['rim']!r} (rims: {', '.join(rims)})")
        try:
            out[r["rim"]] = {c: float(r[c]) for c in cols}
        except (TypeError, ValueError):
            raise InputError(f"{path}: rim {r['rim']!r}: a value is not a number or a column is missing") from None
    if len(out) < 3:
        raise InputError(f"{path}: a trend line needs SPL values for ≥ 3 rims")
    return out


def ranks(values) -> list[int]:
    """1-based rank of each value, 1 = the smallest."""
    order = np.argsort(np.asarray(values, float), kind="stable")
    out = np.empty(len(order), int)
    out[order] = np.arange(1, len(order) + 1)
    return out.tolist()


@all_or_nothing
def run_study(out: str, rims=None, spl: str | None = None, fmin: float = 10.0, fmax: float = 300.0, df: float = 2.0,
              n_theta: int = 36, mesh_size: float = 0.02, system: str | None = None,
              progress: bool = True, patch: float | None = None, patch_mesh: float | None = None,
              report: bool = False) -> list[str]:
    """``uci rim-study``: rims.csv, rim_dynamic_stiffness.csv/.png, the Eq 6.1 correlation with ``spl`` and
    the power into the car per rim for ``system``; returns the report lines.

    Parameters
    ----------
    patch : float, optional
        Side of the square flange load patch [m] (default :data:`components.parts.rim.PATCH_SIZE`).
    patch_mesh : float, optional
        Element size under the patch [m] (default ``patch / 3``).
    """

    names = list(rims or rim.DESIGNS)
    for n in names:
        rim.design(n)
    patch = rim.PATCH_SIZE if patch is None else patch
    if not patch > 0 or (patch_mesh is not None and not patch_mesh > 0):
        raise InputError("--patch and --patch-mesh must be > 0")
    if isinstance(n_theta, bool) or not isinstance(n_theta, int) or n_theta < 8:
        raise InputError(f"--n-theta {n_theta!r}: give a whole number of elements around the wheel ≥ 8")
    if not (np.isfinite(mesh_size) and mesh_size > 0):
        raise InputError(f"--mesh-size {mesh_size!r}: give an element size > 0 [m]")
    spl_data = read_spl(spl, names) if spl else None
    f = frequency_grid(fmin, fmax, df, "--fmin/--fmax/--df")
    if system:  # every argument and referenced file is checked before the first rim is computed
        from ..system import load_system

        spec = load_system(system)
        if "rim" not in spec.components or spec.components["rim"].kind != "rim":
            raise InputError(f"--system {system}: the system needs a built-in component named 'rim'")
    prepare_output_folder(out)
    rows, dyn = [], {}
    done = run_jobs(_rim, [(n, n_theta, mesh_size, patch, patch_mesh, f) for n in names], "rims", progress)
    for n, (mass, k) in zip(names, done):  # the rims side by side, one process per core
        k0 = float(np.mean(k[0].real))
        dyn[n] = np.abs(k[1:]).mean(axis=1)
        label, m_tab, k_tab = TABLE_6_1[n]
        rows.append([n, mass, k0 / 1e3, m_tab, k_tab, label, rim.design(n).material])
    for r, rk, rt in zip(rows, ranks([r[2] for r in rows]), ranks([r[4] for r in rows])):
        r += [rk, rt]
    write_csv(f"{out}/rims.csv", ["rim", "mass_kg", "static_stiffness_kn_per_m", "table_mass_kg",
                                  "table_static_stiffness_kn_per_m", "description", "material",
                                  "stiffness_rank", "table_stiffness_rank"], rows)
    write_csv(f"{out}/rim_dynamic_stiffness.csv", ["frequency_hz"] + [f"{n}_kn_per_m" for n in names],
              np.column_stack([f] + [dyn[n] / 1e3 for n in names]).tolist())
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for n in names:
        ax.semilogy(f, dyn[n] / 1e3, label=f"{n} ({TABLE_6_1[n][0]})")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("|axial flange stiffness| [kN/m], hub held")
    ax.set_title("Dynamic out-of-plane stiffness of the rim disc — cf. thesis Figs 6.1/6.2")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, f"{out}/rim_dynamic_stiffness.png")
    plt.close(fig)
    files = ["rims.csv", "rim_dynamic_stiffness.csv", "rim_dynamic_stiffness.png"]
    if spl_data is not None:
        files += correlate(out, rows, spl_data)
    if system:
        files += power_per_rim(out, system, names)
    files += finish(out, report, [p for p in (spl,) if p])
    lines = [f"wrote {out}/: {', '.join(files)}",
             f"  load patch {patch * 1e3:g} mm square, {(patch_mesh or patch / 3) * 1e3:g} mm elements under it; "
             "hub held on its contact annulus"]
    for r in rows:
        lines.append(f"  {r[0]}: {r[1]:.2f} kg (table {r[3]:g}, {(r[1] / r[3] - 1) * 100:+.1f} %), static stiffness "
                     f"{r[2]:.0f} kN/m (table {r[4]:g}, ×{r[2] / r[4]:.2f}), rank {r[7]} (table {r[8]})")
    by_k = lambda i: " < ".join(r[0] for r in sorted(rows, key=lambda r: r[i]))  # noqa: E731
    lines.append(f"  stiffness ranking: {by_k(2)} (table: {by_k(4)})")
    return lines


def _rim(name: str, n_theta: int, mesh_size: float, patch: float, patch_mesh, f) -> tuple[float, np.ndarray]:
    """One rim's FE mass [kg] and flange stiffness (1 + len(f), n_points) [N/m] at 0 Hz and ``f``: modes up to
    10 × f_max (at least 1 kHz), the static residual carrying the rest to O((f/f_c)²) — 0.08 % at 100 Hz
    against modes to 3 kHz (docs/rim.md)."""
    d = rim.design(name)
    sub = rim.build(d, n_theta=n_theta, h=mesh_size, patch=patch, h_patch=patch_mesh)
    k = rim.flange_stiffness(sub, d, np.concatenate([[0.0], f]), patch=patch, freq_limit=max(10.0 * float(f[-1]), 1000.0))
    return sub.model.mass(), k


def power_per_rim(out: str, system: str, names) -> list[str]:
    """The rim's influence on the power into the car: the system run once per rim (only the rim's D(ω)
    is recomputed; the rim frame's origin is the hub face, so the placements stay)."""

    model = build_system(system, progress=False)
    try:
        if "rim" not in model.components or model.spec.components["rim"].kind != "rim":
            raise InputError(f"{system}: the system needs a built-in component named 'rim'")
        base = dict(model.spec.components["rim"].parameters)
        f, P = model.f_hz, {}
        prebuild([("rim", dict(base, rim=n), "rim") for n in names], progress=False)  # side by side
        for n in names:
            model.components["rim"] = make_builtin("rim", dict(base, rim=n), "rim")
            model.refresh(["rim"])
            P[n] = model.evaluate().power_total
    finally:
        model.close()
    loads = [ld.name for ld in model.spec.loads]
    write_csv(f"{out}/rim_power.csv", ["frequency_hz"] + [f"{n}_{ld}_w" for n in names for ld in loads],
              np.column_stack([f] + [P[n][:, li] for n in names for li in range(len(loads))]).tolist())
    plt = _plt()
    fig, axes = plt.subplots(1, len(loads), figsize=(6.5 * len(loads), 4.2), squeeze=False)
    for li, ld in enumerate(loads):
        for n in names:
            axes[0, li].semilogy(f, P[n][:, li], label=n)
        axes[0, li].set_title(f"power into {model.spec.receiver}, load {ld}")
        axes[0, li].set_xlabel("frequency [Hz]")
        axes[0, li].set_ylabel("power [W]")
        axes[0, li].grid(True, which="both", alpha=0.3)
        axes[0, li].legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, f"{out}/rim_power.png")
    plt.close(fig)
    return ["rim_power.csv", "rim_power.png"]


def correlate(out, rows, spl) -> list[str]:
    """Fig 6.3: SPL vs static stiffness and vs mass per SPL column, trend lines, Eq 6.1."""
    by = {r[0]: r for r in rows}
    rims = [n for n in spl if n in by]
    cols = list(next(iter(spl.values())))
    res = []
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for c in cols:
        y = np.array([spl[n][c] for n in rims])
        for ax, (xname, xi) in zip(axes, (("static_stiffness_kn_per_m", 2), ("mass_kg", 1))):
            x = np.array([by[n][xi] for n in rims])
            t = trend_r2(x, y)
            res.append([c, xname, t["slope"], t["intercept"], t["eq6_1"], t["r2"]])
            line = ax.plot(x, y, "o", label=f"{c}: Eq 6.1 = {t['eq6_1']:.2f}")[0]
            xs = np.linspace(x.min(), x.max(), 2)
            ax.plot(xs, t["slope"] * xs + t["intercept"], "-", color=line.get_color())
            ax.set_xlabel(xname.replace("_", " "))
    axes[0].set_ylabel("SPL [dB]")
    for ax in axes:
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
    fig.suptitle("Interior SPL vs rim static stiffness and mass — cf. thesis Fig 6.3")
    fig.tight_layout()
    save_figure(fig, f"{out}/rim_correlation.png")
    plt.close(fig)
    write_csv(f"{out}/rim_correlation.csv", ["spl_column", "versus", "slope", "intercept", "eq6_1", "r_squared"], res)
    return ["rim_correlation.csv", "rim_correlation.png"]
