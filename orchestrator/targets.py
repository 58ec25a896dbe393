"""Target outputs of a run whose receiver carries noise transfer functions: SPL per target, path and DOF
contributions (complex phasors, :mod:`components.tpa`), their ranking, and the classic TPA plots.

Files (``uci run``): ``spl.csv`` (per target and load: SPL [dB re 20 µPa] and A-weighted [dB(A)]),
``tpa_ranking.csv`` (per band, target, load, path and DOF: contribution level, A-weighted level, and the
share of the target's energy projected on the total, Σ Re(c p*) / Σ |p|², which sums to 1), ``tpa.h5``
(every phasor) and ``tpa_<target>.png`` (target spectrum with the path contributions, a path-DOF ×
frequency contribution map, a per-DOF bar chart of the projected shares in a band).
"""
from __future__ import annotations

import numpy as np

from components.tpa import DOF_NAMES, a_weighting_db, band_level_db, spl_db

from .io import atomic_path, save_figure, write_csv
from .plotting import pyplot


def bands(f) -> list[tuple[float, float]]:
    """The whole run, and 400–500 Hz when it is covered (thesis Fig 5.5's band)."""
    out = [(float(f[0]), float(f[-1]))]
    inside = np.any((f >= 400.0) & (f <= 500.0))
    return out + ([(400.0, 500.0)] if f[0] <= 400.0 and f[-1] >= 500.0 and inside and len(f) > 1 else [])


def ranking(f, p, c, paths) -> list[list]:
    """Rows (band lo, hi, target index, load index, path, dof, level dB, level dB(A), projected share)."""
    rows = []
    n_f, n_t, n_j, n_l = c.shape
    A = a_weighting_db(f)
    for lo, hi in bands(f):
        sel = (f >= lo) & (f <= hi)
        for t in range(n_t):
            for li in range(n_l):
                energy = np.sum(np.abs(p[sel, t, li]) ** 2)
                for j in range(n_j):
                    cj = c[sel, t, j, li]
                    L = spl_db(cj)
                    share = np.sum(np.real(cj * np.conj(p[sel, t, li]))) / energy if energy > 0 else 0.0
                    rows.append([lo, hi, t, li, paths[j // 6], DOF_NAMES[j % 6], float(band_level_db(L)),
                                 float(band_level_db(L + A[sel])), float(share)])
    return rows


def write_targets(out: str, res) -> list[str]:
    """Write the target files of ``res`` (a :class:`orchestrator.model.SystemResult` with NTFs)."""
    import h5py

    f, targets, loads, paths = res.f_hz, res.targets, res.loads, res.path_names
    p, c = res.target_pressure()
    L, LA = spl_db(p), spl_db(p, a_weighted=True, f_hz=f)
    header, cols = ["frequency_hz"], [f]
    for t, target in enumerate(targets):
        for li, load in enumerate(loads):
            header += [f"{target}.{load}.spl_db", f"{target}.{load}.spl_dba"]
            cols += [L[:, t, li], LA[:, t, li]]
    write_csv(f"{out}/spl.csv", header, np.column_stack(cols).tolist())
    rows = ranking(f, p, c, paths)
    write_csv(f"{out}/tpa_ranking.csv", ["band_lo_hz", "band_hi_hz", "target", "load", "path", "dof",
                                         "level_db", "level_dba", "projected_share"],
              [[lo, hi, targets[t], loads[li], *rest] for lo, hi, t, li, *rest in rows])
    with atomic_path(f"{out}/tpa.h5") as tmp:
        with h5py.File(tmp, "w") as h:
            h.attrs["targets"] = np.array(targets, dtype="S")
            h.attrs["loads"] = np.array(loads, dtype="S")
            h.attrs["paths"] = np.array(paths, dtype="S")
            h.attrs["dofs"] = np.array(DOF_NAMES, dtype="S")
            h.attrs["convention"] = ("peak phasors of e^{+iwt}; p = sum of contributions; contribution = NTF x force on "
                                     "the receiver, its interface axes; levels from p_rms = |p|/sqrt(2)")
            h["frequency_hz"] = f
            h["pressure_pa"] = p  # (n_f, n_targets, n_loads)
            h["contribution_pa"] = c.reshape(len(f), len(targets), len(paths), 6, len(loads))
            h["ntf_pa_per_n"] = res.ntf  # (n_f, n_targets, 6 n_paths): Pa/N (f*), Pa/(N m) (m*)
            h["spl_db"] = L
            h["spl_dba"] = LA
    written = ["spl.csv", "tpa_ranking.csv", "tpa.h5"]
    for t, target in enumerate(targets):
        _figure(out, target, t, f, p, c, L, loads, paths, rows)
        written.append(f"tpa_{target}.png")
    return written


def _figure(out, target, t, f, p, c, L, loads, paths, rows) -> None:
    plt = pyplot()
    n_l = len(loads)
    fig, axes = plt.subplots(3, n_l, figsize=(6.5 * n_l, 11), squeeze=False)
    lo, hi = bands(f)[-1]
    for li, load in enumerate(loads):
        ax = axes[0, li]
        ax.plot(f, L[:, t, li], "k", lw=2, label="total")
        for k, path in enumerate(paths):
            ax.plot(f, spl_db(c[:, t, 6 * k:6 * k + 6, li].sum(axis=1)), label=f"via {path}")
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("SPL [dB re 20 µPa]")
        ax.set_title(f"{target}, load {load}: SPL and path contributions")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        ax = axes[1, li]
        level = spl_db(c[:, t, :, li]).T  # (n_dofs, n_f)
        mid = 0.5 * (f[1:] + f[:-1])
        step = f[1] - f[0] if len(f) > 1 else 1.0
        edges = np.concatenate([[f[0] - 0.5 * (mid[0] - f[0] if len(f) > 1 else step)], mid,
                                [f[-1] + 0.5 * (f[-1] - mid[-1] if len(f) > 1 else step)]])
        if len(f) > 2 and np.allclose(np.diff(f), step):  # uniform lines: one image (3× faster to draw)
            im = ax.imshow(level, aspect="auto", origin="lower", interpolation="nearest", cmap="viridis",
                           extent=(edges[0], edges[-1], -0.5, level.shape[0] - 0.5), vmin=level.max() - 60,
                           vmax=level.max())
        else:
            im = ax.pcolormesh(edges, np.arange(level.shape[0] + 1) - 0.5, level, shading="flat", cmap="viridis",
                               vmin=level.max() - 60, vmax=level.max())
        ax.set_yticks(range(level.shape[0]), [f"{paths[j // 6]}.{DOF_NAMES[j % 6]}" for j in range(level.shape[0])],
                      fontsize=7)
        ax.set_xlabel("frequency [Hz]")
        ax.set_title("contribution per path and DOF [dB]")
        fig.colorbar(im, ax=ax, label="dB re 20 µPa")
        ax = axes[2, li]
        sel = [r for r in rows if r[0] == lo and r[1] == hi and r[2] == t and r[3] == li]  # path-major, 6 DOFs each
        x = np.arange(len(DOF_NAMES))
        for k, path in enumerate(paths):
            ax.bar(x + (k - (len(paths) - 1) / 2) * 0.8 / len(paths), [r[8] for r in sel[6 * k:6 * k + 6]],
                   0.8 / len(paths), label=f"via {path}")
        ax.set_xticks(x, DOF_NAMES)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_ylabel("share of the band's energy (projected)")
        ax.set_title(f"per DOF, {lo:g}–{hi:g} Hz (shares sum to 1; negative: cancels)")
        ax.legend(fontsize=8)
    # fixed margins (1.1 in left for the map's path.DOF labels): tight_layout would draw the figure twice
    fig.subplots_adjust(left=1.1 / (6.5 * n_l), right=1 - 0.2 / (6.5 * n_l), bottom=0.05, top=0.97, hspace=0.3,
                        wspace=0.45)
    save_figure(fig, f"{out}/tpa_{target}.png")
    plt.close(fig)
