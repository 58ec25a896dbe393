"""The result files of a system run: power into the receiver per path and DOF, interface forces, plots.

``uci run SYSTEM --out DIR`` is :func:`run_system`: power.csv (and power_<load>.csv), path_share.csv,
results.h5 (every quantity, global axes, units in the dataset names), power.png and power_dof.png.
"""
from __future__ import annotations

import numpy as np

from components.contract import DOF_NAMES

from . import provenance
from .io import all_or_nothing, atomic_path, prepare_output_folder, save_figure, write_csv
from .model import build_system
from .plotting import pyplot
from .report import finish
from .targets import bands as share_bands


def write_results(out: str, model, res) -> list[str]:
    import h5py

    plt = pyplot()
    prepare_output_folder(out)
    f = res.f_hz
    names = res.path_names
    written = []
    for li, load in enumerate(res.loads):
        header = ["frequency_hz", "power_total_w"] + [f"power_{p}_w" for p in names]
        rows = np.column_stack([f, res.power_total[:, li], res.power_path[:, :, li]])
        fname = "power.csv" if li == 0 else f"power_{load}.csv"
        write_csv(f"{out}/{fname}", header, rows.tolist())
        if li == 0 and len(res.loads) > 1:
            write_csv(f"{out}/power_{load}.csv", header, rows.tolist())
            written.append(f"power_{load}.csv")
        written.append(fname)
    with atomic_path(f"{out}/results.h5") as tmp:
        with h5py.File(tmp, "w") as h:
            h.attrs["system"] = model.spec.path
            h.attrs["receiver"] = model.spec.receiver
            h.attrs["loads"] = np.array(res.loads, dtype="S")
            h.attrs["paths"] = np.array(names, dtype="S")
            h.attrs["warnings"] = np.array(negative_power(res), dtype="S")
            h["frequency_hz"] = f
            h["interface_displacement"] = res.U  # (n_f, n_global, n_loads), global axes
            h["power_dof_w"] = res.power_dof  # (n_f, n_paths, 6, n_loads)
            h["power_path_w"] = res.power_path
            h["power_total_w"] = res.power_total
            for n, P in res.component_power().items():
                h[f"component_power_w/{n}"] = P
            for n, F in res.interface_forces().items():  # F = D′U + T′ on each component, global axes
                h[f"interface_force/{n}"] = F
    # share of the power through each path over the whole band and over 400–500 Hz (thesis Fig 5.5)

    bands = share_bands(f)
    rows = []
    for li, load in enumerate(res.loads):
        for lo, hi in bands:
            sel = (f >= lo) & (f <= hi)
            tot = res.power_total[sel, li].sum()
            rows += [[load, lo, hi, p, res.power_path[sel, pi, li].sum() / tot] for pi, p in enumerate(names)]
    write_csv(f"{out}/path_share.csv", ["load", "band_lo_hz", "band_hi_hz", "path", "share"], rows)
    written.append("path_share.csv")
    written.append("results.h5")
    fig, axes = plt.subplots(1, len(res.loads), figsize=(6 * len(res.loads), 4.2), squeeze=False)
    for li, load in enumerate(res.loads):
        ax = axes[0, li]
        ax.semilogy(f, np.abs(res.power_total[:, li]), "k", label="total")
        for pi, p in enumerate(names):
            ax.semilogy(f, np.abs(res.power_path[:, pi, li]), label=f"via {p}")
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"|power| into {model.spec.receiver} [W]")
        ax.set_title(f"load {load}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.tight_layout()
    save_figure(fig, f"{out}/power.png")
    plt.close(fig)
    written.append("power.png")
    dofs = DOF_NAMES
    fig, axes = plt.subplots(len(names), len(res.loads), figsize=(6 * len(res.loads), 3.4 * len(names)), squeeze=False)
    for li, load in enumerate(res.loads):
        for pi, p in enumerate(names):
            ax = axes[pi, li]
            for d in range(6):
                ax.plot(f, res.power_dof[:, pi, d, li], label=dofs[d])
            ax.set_yscale("symlog", linthresh=max(np.abs(res.power_dof[:, pi, :, li]).max() * 1e-6, 1e-30))
            ax.set_title(f"via {p}, load {load}: power per DOF [W] (can be negative)")
            ax.set_xlabel("frequency [Hz]")
            ax.legend(ncol=3, fontsize=7)
    fig.tight_layout()
    save_figure(fig, f"{out}/power_dof.png")
    plt.close(fig)
    written.append("power_dof.png")
    if res.ntf is not None:
        from .targets import write_targets

        written += write_targets(out, res)
    return written


def negative_power(res) -> list[str]:
    """Warnings for a passive receiver that takes negative total power at some lines (it can only come from
    an active or non-reciprocal component); per-DOF and per-path powers may be negative, the total may not."""
    out = []
    for li, load in enumerate(res.loads):
        P = res.power_total[:, li]
        tol = 1e-9 * np.abs(P).max() if P.size else 0.0
        bad = P < -tol
        if bad.any():
            k = int(np.argmin(P))
            out.append(f"warning: load {load}: the total power into {res.receiver} is negative at {int(bad.sum())} of "
                       f"{P.size} lines (min {P[k]:.3g} W at {res.f_hz[k]:g} Hz): an active or non-reciprocal component")
    return out


@all_or_nothing
def run_system(system: str, out: str, fmu_dir: str | None = None, progress: bool = True,
               strict: bool = False, targets=None, report: bool = False) -> list[str]:
    """``uci run``: evaluate a system (file or shipped name) and write its result files and
    ``provenance.json``; returns the report lines. ``targets``: a subset of the receiver's targets;
    ``report``: also ``report.html`` (:func:`orchestrator.report.write_report`)."""

    model = build_system(system, progress=progress, fmu_dir=fmu_dir, strict=strict, targets=targets)
    try:
        prepare_output_folder(out)
        res = model.evaluate()
        files = write_results(out, model, res)
        files += finish(out, report, provenance.system_inputs(model.spec))
    finally:
        model.close()
    lines = [f"wrote {out}/: {', '.join(files)}"]
    f = res.f_hz
    for li, load in enumerate(res.loads):
        if len(f) > 1:
            tot = np.trapezoid(res.power_total[:, li], f)
            parts = [np.trapezoid(res.power_path[:, pi, li], f) for pi in range(len(res.paths))]
            head = f"load {load}: ∫P df = {tot:.4g} W·Hz over {f[0]:g}–{f[-1]:g} Hz"
        else:
            tot, parts = float(res.power_total[0, li]), [float(v) for v in res.power_path[0, :, li]]
            head = f"load {load}: P = {tot:.4g} W at {f[0]:g} Hz"
        share = (", ".join(f"{p} {v / tot:.1%}" for p, v in zip(res.path_names, parts)) if tot != 0 else
                 "no power into the receiver (no shares)")
        lines.append(f"{head}; share {share}" if tot != 0 else f"{head}; {share}")
    return lines + negative_power(res)
