"""Brake roughness-noise analyses of thesis ch. 2–3 (paper A): the laws against measurements (Figs 3.3,
3.7), γ from transfer functions (Eq 3.3) and the interior SPL estimate (Eq 3.4)."""
from __future__ import annotations

import numpy as np

from components import brake
from components.errors import InputError
from components.formats.spectra import read_csv_rows, read_spectra
from components.tpa import spl_db as spl_peak

from .. import insitu
from ..io import all_or_nothing, parse_range, prepare_output_folder, save_figure, write_csv
from ..model import build_system
from ..plotting import pyplot as _plt

#: the units an operating point may be given in: (name for the user, column-name suffix)
UNITS = {"pressure": {"bar": "bar", "MPa": "MPa", "kPa": "kPa", "Pa": "Pa", "psi": "psi"},
         "speed": {"m/s": "m_per_s", "km/h": "km_per_h"}}


#: bar per unit: Eq 3.2 is not homogeneous in P (γ carries the unit bar^(−1/3)), so the pressures are
#: converted to bar before it, whatever unit they are given in
BAR_PER = {"bar": 1.0, "MPa": 10.0, "kPa": 1e-2, "Pa": 1e-5, "psi": 6894.757293168361e-5}


def _column(what: str, unit: str) -> str:
    """``pressure_bar``, ``speed_m_per_s``: the operating point's column name with its unit."""
    if unit not in UNITS[what]:
        raise InputError(f"--{what}-unit {unit!r}: use one of {', '.join(UNITS[what])}")
    return f"{what}_{UNITS[what][unit]}"


def _measured(path, xcol):
    """Optional measured normalised levels: CSV with ``xcol`` (or its bare name, e.g. ``pressure``)
    and ``level_db``."""
    rows = read_csv_rows(path)
    bare = xcol.split("_", 1)[0]
    if rows and xcol not in rows[0] and bare in rows[0]:
        rows = [dict(r, **{xcol: r[bare]}) for r in rows]
    if not rows or xcol not in rows[0] or "level_db" not in rows[0]:
        raise InputError(f"{path}: expected columns {xcol} (or {bare}), level_db")
    try:
        return np.array([[float(r[xcol]), float(r["level_db"])] for r in rows])
    except ValueError as exc:
        raise InputError(f"{path}: {exc}") from None


def _from_spectra(path, ref, band, what):
    """Normalised band totals (Figs 3.2–3.7) of measured narrow-band spectra: CSV ``frequency_hz`` plus
    one column of levels [dB] per operating point, the column name its value (e.g. ``2.5``)."""
    rows = read_csv_rows(path)
    if not rows or "frequency_hz" not in rows[0] or len(rows[0]) < 2:
        raise InputError(f"{path}: expected frequency_hz and one level column [dB] per {what} value")
    cols = [c for c in rows[0] if c != "frequency_hz"]
    try:
        values = [float(c) for c in cols]
        f = np.array([float(r["frequency_hz"]) for r in rows])
        L = {c: np.array([float(r[c]) for r in rows]) for c in cols}
    except (TypeError, ValueError):
        raise InputError(f"{path}: column names must be {what} values and entries numbers") from None
    if not np.any(np.isclose(values, ref)):
        raise InputError(f"{path}: no column for the reference {what} {ref:g} (columns: {', '.join(cols)})")
    tot = np.array([brake.band_level(f, L[c], band) for c in cols])
    ref_tot = tot[int(np.argmin(np.abs(np.array(values) - ref)))]
    order = np.argsort(values)
    return np.column_stack([np.array(values)[order], tot[order], tot[order] - ref_tot])


def _observations(out, measured, spectra, band, what: str, ref: float, law=None, column=None):
    """Measured normalised levels to plot with a law: ``--measured`` points and/or ``--spectra`` band
    totals (written to ``brake_<what>_measured.csv``, with the law's value if given). Read before the
    output folder is made, so bad files fail first; returns (points or None, writer)."""
    meas = _measured(measured, column or what) if measured else None
    spec = _from_spectra(spectra, ref, band, what) if spectra else None

    def write():
        if spec is None:
            return meas
        cols, data = [column or what, "band_level_db", "normalised_db"], spec
        if law is not None:
            cols, data = cols + [law[0]], np.column_stack([spec, law[1](spec[:, 0])])
        write_csv(f"{out}/brake_{what}_measured.csv", cols, data.tolist())
        return spec[:, [0, 2]] if meas is None else np.vstack([meas, spec[:, [0, 2]]])

    return write


def _law_figure(out, what: str, ref: float, curves, meas, marker: str, unit: str) -> None:
    """Normalised level vs operating point: the law's curves, the measurements, brake_<what>.png."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for x, y, style, label in curves:
        ax.plot(x, y, style, label=label)
    if meas is not None:
        ax.plot(meas[:, 0], meas[:, 1], marker, label="measured")
    ax.set_xlabel({"pressure": "brake pressure", "speed": "sliding speed"}[what] + f" [{unit}]")
    ax.set_ylabel(f"level re {what} {ref:g} {unit} [dB]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    save_figure(fig, f"{out}/brake_{what}.png")
    plt.close(fig)


@all_or_nothing
def pressure_study(pressure: str, pressure_ref: float, out: str, gamma: float = 0.10, measured=None, spectra=None,
                   fmin: float = 100.0, fmax: float = 1000.0, unit: str = "bar") -> list[str]:
    """Fig 3.3: normalised level vs brake pressure by Eq 3.1 (α = 2/3, 1) and Eq 3.2 (γ), pressures in
    ``unit``; ``gamma`` in bar^(−1/3) (the thesis's γ = 0.10 was determined with pressures in bar), the
    pressures converted to bar for Eq 3.2, so one physical range gives one answer in every unit."""
    column = _column("pressure", unit)
    P = parse_range(pressure, "--pressure")
    bar = BAR_PER[unit]
    eq32 = lambda p: brake.combined_level_change(np.asarray(p, float) * bar, pressure_ref * bar, gamma)  # noqa: E731
    rows = np.column_stack([P, brake.contact_level_change(P, pressure_ref, "normal"),
                            brake.contact_level_change(P, pressure_ref, "tangential"), eq32(P)])
    observed = _observations(out, measured, spectra, (fmin, fmax), "pressure", pressure_ref, law=("eq3_2_db", eq32),
                            column=column)
    prepare_output_folder(out)
    meas = observed()
    write_csv(f"{out}/brake_pressure.csv", [column, "dl_alpha_2_3_db", "dl_alpha_1_db", "dl_combined_db"],
              rows.tolist())
    _law_figure(out, "pressure", pressure_ref,
                [(P, rows[:, 1], "-.", "Eq 3.1, α = 2/3 (normal)"), (P, rows[:, 2], "--", "Eq 3.1, α = 1 (tangential)"),
                 (P, rows[:, 3], "k-", f"Eq 3.2, γ = {gamma:g}")], meas, "o", unit)
    return [f"wrote {out}/brake_pressure.csv, brake_pressure.png",
            f"Eq 3.2, γ = {gamma:g}: {P[0]:g} → {P[-1]:g} {unit}: {rows[-1, 3] - rows[0, 3]:+.2f} dB"]


@all_or_nothing
def speed_study(speed: str, speed_ref: float, out: str, measured=None, spectra=None, fmin: float = 100.0,
                fmax: float = 1000.0, unit: str = "m/s") -> list[str]:
    """Fig 3.7: normalised level vs speed, the limits of Eq 2.2 and Eq 2.3 over their n ranges (the laws
    use V/V_ref only; ``unit`` names the speeds in the outputs)."""
    column = _column("speed", unit)
    V = parse_range(speed, "--speed")
    lo2, hi2 = brake.speed_limits(V, speed_ref, "eq2.2")
    lo3, hi3 = brake.speed_limits(V, speed_ref, "eq2.3")
    observed = _observations(out, measured, spectra, (fmin, fmax), "speed", speed_ref, column=column)
    prepare_output_folder(out)
    meas = observed()
    write_csv(f"{out}/brake_speed.csv", [column, "eq2_2_low_db", "eq2_2_high_db", "eq2_3_low_db", "eq2_3_high_db"],
              np.column_stack([V, lo2, hi2, lo3, hi3]).tolist())
    _law_figure(out, "speed", speed_ref,
                [(V, lo2, "k:", "Eq 2.2 limits (0.6 ≤ n ≤ 1.1)"), (V, hi2, "k:", None),
                 (V, lo3, "k--", "Eq 2.3 limits (0.7 ≤ n ≤ 0.96)"), (V, hi3, "k--", None)], meas, "x", unit)
    return [f"wrote {out}/brake_speed.csv, brake_speed.png"]


@all_or_nothing
def gamma_study(frf: str, ht: str = "Ht", hn: str = "Hn", fmin: float = 100.0, fmax: float = 1000.0,
                out: str | None = None) -> list[str]:
    """Eq 3.3 from measured transfer functions H_t, H_n (CSV or UFF58)."""
    f, H = read_spectra(frf, [ht, hn])
    g = brake.gamma_from_frf(f, H[ht], H[hn], band=(fmin, fmax))
    if out:
        prepare_output_folder(out)
        plt = _plt()
        fig, ax = plt.subplots(figsize=(6, 4.2))
        ax.semilogy(f, np.abs(H[ht]), label=f"|H_t| ({ht})")
        ax.semilogy(f, np.abs(H[hn]), label=f"|H_n| ({hn})")
        ax.axvspan(fmin, fmax, color="0.9")
        ax.set_title(f"γ = {g:.4g} (Eq 3.3, {fmin:g}–{fmax:g} Hz)")
        ax.set_xlabel("frequency [Hz]")
        ax.legend()
        fig.tight_layout()
        save_figure(fig, f"{out}/brake_gamma.png")
        plt.close(fig)
        write_csv(f"{out}/brake_gamma.csv", ["gamma", "band_lo_hz", "band_hi_hz"], [[g, fmin, fmax]])
    return [f"γ = {g:.6g} ({fmin:g}–{fmax:g} Hz)"]


@all_or_nothing
def estimate_study(accel: str, tf: str, out: str, tf_loaded: str | None = None, measured: str | None = None,
                   fmin: float = 100.0, fmax: float = 1000.0) -> list[str]:
    """Eq 3.4: interior SPL from calliper accelerations and shaker transfer functions."""
    dirs = ["ax", "ay", "az"]
    fa, a = read_spectra(accel, dirs)
    cases = {"unloaded": tf}
    if tf_loaded:
        cases["loaded"] = tf_loaded
    spl = {}
    for case, path in cases.items():
        fh, H = read_spectra(path, [f"H_{d}" for d in dirs])
        if len(fh) != len(fa) or not np.allclose(fh, fa):
            raise InputError(f"{path}: its frequencies differ from those of {accel}")
        p = brake.interior_pressure_estimate(np.array([a[d] for d in dirs]), np.array([H[f"H_{d}"] for d in dirs]))
        spl[case] = brake.spl_db(p)
    if measured:
        fm, m = read_spectra(measured, ["p"])
        if len(fm) != len(fa) or not np.allclose(fm, fa):
            raise InputError(f"{measured}: its frequencies differ from those of {accel}")
        spl["measured"] = brake.spl_db(np.abs(m["p"]))
    band = (fmin, fmax)
    totals = {k: brake.band_level(fa, v, band) for k, v in spl.items()}
    prepare_output_folder(out)
    keys = list(spl)
    write_csv(f"{out}/brake_estimate.csv", ["frequency_hz"] + [f"spl_{k}_db" for k in keys],
              np.column_stack([fa] + [spl[k] for k in keys]).tolist())
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for k in keys:
        ax.plot(fa, spl[k], label=f"{k}: {totals[k]:.1f} dB ({band[0]:g}–{band[1]:g} Hz)")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("interior SPL [dB re 20 µPa]")
    ax.legend()
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    save_figure(fig, f"{out}/brake_estimate.png")
    plt.close(fig)
    return [f"wrote {out}/brake_estimate.csv, brake_estimate.png"] + [f"  {k}: band total {totals[k]:.2f} dB"
                                                                      for k in keys]




@all_or_nothing
def system_estimate_study(system: str, point: str, out: str, target: str | None = None, fmin: float = 100.0,
                          fmax: float = 1000.0, progress: bool = True) -> list[str]:
    """Eq 3.4 inside a system: the interior pressure estimated from the operating accelerations at
    ``point`` (``COMPONENT.INTERFACE``: a calliper, a knuckle; its three translations) and the system's own
    p/a transfer functions there (a unit force per direction, as a hammer test would; Eq 3.4 sums the
    directions in power), against the exact target pressure of the coupled system (every path and DOF,
    in phase): brake_estimate_system.csv/.png."""

    model = build_system(system, progress=progress)
    try:
        if model.ntf is None:
            raise InputError(f"{system}: its receiver {model.spec.receiver!r} has no noise transfer functions "
                             "(ntf = \"FILE\"): Eq 3.4 needs a target")
        targets = model.ntf.targets
        t = targets.index(target) if target in targets else None
        if target is not None and t is None:
            raise InputError(f"--target {target!r}: the receiver's targets are {targets}")
        t = t or 0
        f = model.f_hz
        brake.band_lines(f, (fmin, fmax), "--fmin/--fmax")
        if len(insitu.dofs(model, point)) != 6:
            raise InputError(f"--point {point!r}: give an interface (COMPONENT.INTERFACE), not one DOF")
        if np.any(f <= 0):
            raise InputError(f"{system}: Eq 3.4 divides by accelerations, which vanish at 0 Hz: start the "
                             "frequencies above 0")
        res = model.evaluate()
        unit, dofs = insitu.unit_force_response(model, point)
        w2 = (2 * np.pi * f) ** 2
        p_unit = unit.target_pressure()[0][:, t, :3]  # p per unit force along x, y, z
        acc_unit = -w2[:, None] * np.stack([unit.U[:, dofs[k], k] for k in range(3)], axis=1)
        H_pa = p_unit / acc_unit  # Pa/(m/s²), the "measured" transfer functions of Eq 3.4
        p_exact = res.target_pressure()[0][:, t, :]
        prepare_output_folder(out)
        header, cols, lines = ["frequency_hz"], [f], []
        for li, load in enumerate(res.loads):
            acc = -w2[:, None] * res.U[:, dofs[:3], li]
            est = brake.interior_pressure_estimate(acc.T, H_pa.T)
            L_est, L_ex = spl_peak(est), spl_peak(p_exact[:, li])
            header += [f"spl_eq34_{load}_db", f"spl_exact_{load}_db"]
            cols += [L_est, L_ex]
            b_est, b_ex = brake.band_level(f, L_est, (fmin, fmax)), brake.band_level(f, L_ex, (fmin, fmax))
            lines.append(f"  load {load}: Eq 3.4 {b_est:.2f} dB, exact {b_ex:.2f} dB ({b_est - b_ex:+.2f} dB, "
                         f"{fmin:g}–{fmax:g} Hz)")
        write_csv(f"{out}/brake_estimate_system.csv", header, np.column_stack(cols).tolist())
        plt = _plt()
        fig, ax = plt.subplots(figsize=(7, 4.2))
        for k in range(1, len(header), 2):
            ax.plot(f, cols[k], "--", label=header[k].replace("spl_", "").replace("_db", "") + " (Eq 3.4)")
            ax.plot(f, cols[k + 1], label=header[k + 1].replace("spl_", "").replace("_db", ""))
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"SPL at {targets[t]} [dB re 20 µPa]")
        ax.set_title(f"Eq 3.4 from the accelerations at {point} vs the coupled system")
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
        fig.tight_layout()
        save_figure(fig, f"{out}/brake_estimate_system.png")
        plt.close(fig)
    finally:
        model.close()
    return [f"wrote {out}/brake_estimate_system.csv, brake_estimate_system.png"] + lines
