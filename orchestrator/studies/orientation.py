"""The bushing-orientation study of thesis §5.2 (Figs 5.3–5.6, paper C).

Bushing 1 (axis global z) is turned about global x (Ω1x) and y (Ω1y), bushing 2 (axis global x)
about global y (Ω2y) and z (Ω2z) — tilts, never about a bushing's own axis — each by 1 … 180° in 3°
steps, one angle at a time, the others nominal; a turn θ about a global axis composes with the nominal
orientation, R = R_axis(θ) R₀, whatever the nominal angles (not θ added to one Euler angle); excitation: the unit traction on the arm's knuckle
face along x and along y; 1–500 Hz at 1 Hz. 4 × 60 angles × 500 lines × 2 loads = 240 000 coupled
solves on cached component data (a rotation needs no new FE).
"""
from __future__ import annotations

import functools
import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from components.contract import DOF_NAMES
from components.coupling import path_names
from components.errors import InputError
from components.parts import car_body
from components.tpa import band_level_db, spl_db

from .. import provenance
from ..io import all_or_nothing, atomic_path, prepare_output_folder, save_figure, write_block, write_csv
from ..model import build_system
from ..plotting import curves, fixed_layout, pyplot
from ..report import finish
from ..sweep import run_points

FAMILIES = (("omega1x", "bushing1", "angle_x"), ("omega1y", "bushing1", "angle_y"),
            ("omega2y", "bushing2", "angle_y"), ("omega2z", "bushing2", "angle_z"))
GREEK = {"omega1x": "Ω1x", "omega1y": "Ω1y", "omega2y": "Ω2y", "omega2z": "Ω2z"}
ANGLES = np.arange(1.0, 181.0, 3.0)  # 1, 4, …, 178: 60 angles
PATH_COLOURS = ("red", "blue", "tab:green", "tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:olive")
BAND = (400.0, 500.0)  # Fig 5.5: path shares of the power summed over this band


def points(model, angles=ANGLES) -> tuple[list[dict], list[tuple[str, float]]]:
    """The study's points: each family's bushing turned about its global axis by each angle from its
    nominal placement, R = R_axis(θ) R₀ (:meth:`components.coupling.Placement.turned`), as the three
    placement angles that give it; and their (family, θ) labels."""
    pts, labels = [], []
    for label, comp, param in FAMILIES:
        nominal = model.placements[comp]
        for a in angles:
            turned = nominal.turned(param[-1], a).angles_deg
            pts.append({(comp, f"angle_{x}"): float(v) for x, v in zip("xyz", turned)})
            labels.append((label, float(a)))
    return pts, labels


def mounted_modes(model, f_ref: float = 100.0) -> tuple[list[dict], np.ndarray]:
    """The loaded component (the arm) as a rigid body on the rest of the system with the receiver held:
    the mounted modes that decide where turning a bushing matters (docs/suspension.md).

    M (6 × 6, about the loaded component's first interface point, global axes) is the rigid-body projection
    of its D′ at the lowest line, M = −Re GᵀD′G / ω² (a free body's D has no static part along rigid motions);
    K is the rest of the system at the line nearest ``f_ref`` (bushings: their D′; every DOF off the loaded
    component condensed statically, the receiver's held), Re GᵀK G. G maps the 6 rigid coordinates onto the
    component's interface DOFs (u = u₀ + θ × (p − p₀)). Returns, per mode, its frequency [Hz], the rigid
    coordinate with the largest share of its kinetic energy and that share; and M."""

    loaded = sorted({ld.component for ld in model.spec.loads})
    receiver = model.spec.receiver
    if len(loaded) != 1 or loaded[0] == receiver:
        raise InputError("mounted modes: need exactly one loaded component that is not the receiver")
    src = loaded[0]
    cpl = model.coupling
    parts = model.parts(cpl)
    f = model.f_hz
    i_lo, i_ref = 0, int(np.argmin(np.abs(f - f_ref)))
    place = model.placements[src]
    ifaces = [i for i in model.components[src].interfaces if i.kind == "uci"]
    if len(ifaces) != len(model.components[src].interfaces):
        raise InputError(f"mounted modes: component {src!r} has a nodal interface")
    pts = [place.position + place.R @ i.ref_point for i in ifaces]
    dofs = np.concatenate([cpl.maps[src][i.slice] for i in ifaces])
    G = np.zeros((len(dofs), 6))
    for k, p in enumerate(pts):
        r = p - pts[0]
        G[6 * k:6 * k + 6, :] = np.eye(6)
        G[6 * k:6 * k + 3, 3:] = -np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    D_src = parts[src][0]
    local = {int(g): j for j, g in enumerate(cpl.maps[src])}
    Ds = D_src[i_lo][np.ix_([local[int(g)] for g in dofs], [local[int(g)] for g in dofs])]
    w = 2 * np.pi * f[i_lo]
    M = -(G.T @ Ds @ G).real / w**2
    held = set(int(g) for g in cpl.maps[receiver])
    Kg = np.zeros((cpl.n, cpl.n), complex)
    for n, (D, _) in parts.items():
        if n in (src, receiver):
            continue
        m = cpl.maps[n]
        Kg[np.ix_(m, m)] += D[i_ref]
    free = [g for g in range(cpl.n) if g not in held]
    a = [free.index(int(g)) for g in dofs]
    b = [j for j in range(len(free)) if j not in a]
    K = Kg[np.ix_(free, free)]
    Kc = K[np.ix_(a, a)] - (K[np.ix_(a, b)] @ np.linalg.solve(K[np.ix_(b, b)], K[np.ix_(b, a)]) if b else 0)
    Kr = (G.T @ Kc @ G).real

    lam, phi = scipy.linalg.eigh(0.5 * (Kr + Kr.T), 0.5 * (M + M.T))
    rows = []
    for k in range(6):
        e = phi[:, k] * (M @ phi[:, k])
        share = np.abs(e) / np.abs(e).sum()
        j = int(np.argmax(share))
        rows.append(dict(mode=k + 1, frequency_hz=float(np.sqrt(max(lam[k], 0.0)) / (2 * np.pi)),
                         dominant=DOF_NAMES[j], energy_share=float(share[j])))
    return rows, M


def summary(f, labels, res, loads, paths=()) -> list[dict]:
    """Max/min ratio of the total power over the angles of each family, per excitation; with ``paths`` also
    the range over the angles of each path's share of the power summed over 400–500 Hz (Fig 5.5) [%]."""
    rows = []
    fam = np.array([lb[0] for lb in labels])
    band = (f >= BAND[0]) & (f <= BAND[1])
    nan = float("nan")
    for li, load in enumerate(loads):
        for label, _c, _p in FAMILIES:
            P = res["power_total"][fam == label][:, :, li]  # (n_angles, n_f)
            ratio = P.max(axis=0) / P.min(axis=0)
            lo, hi = f < 200.0, f >= 200.0
            row = dict(excitation=load, angle_name=label, max_ratio=float(ratio.max()),
                       f_at_max_ratio_hz=float(f[np.argmax(ratio)]),
                       median_ratio_below_200hz=float(np.median(ratio[lo])) if lo.any() else nan,
                       median_ratio_above_200hz=float(np.median(ratio[hi])) if hi.any() else nan,
                       max_ratio_above_200hz=float(ratio[hi].max()) if hi.any() else nan)
            for pi, p in enumerate(paths):
                share = (100 * res["power_path"][fam == label][:, band, pi, li].sum(axis=1) / P[:, band].sum(axis=1)
                         if band.any() else np.full(1, nan))
                row[f"share_{p}_400_500hz_min_percent"] = float(share.min())
                row[f"share_{p}_400_500hz_max_percent"] = float(share.max())
            rows.append(row)
    return rows


def receiver_loss_factor(model) -> float:
    """The loss factor of the system's receiver as built (a built-in ``car_body``: its ``loss_factor`` ×
    ``loss_scale``), the reference of ``--loss-factors``."""

    spec = model.spec.components[model.spec.receiver]
    if spec.kind != "car_body":
        raise InputError(f"--loss-factors: the receiver {model.spec.receiver!r} is not a built-in car_body, so its "
                         "loss factor is not known; vary its loss_scale with uci sweep instead")
    return float(spec.parameters.get("loss_factor", car_body.PARAMETERS["loss_factor"])) * float(
        spec.parameters.get("loss_scale", 1.0))


def loss_points(model, loss_factors, angles=ANGLES):
    """The rotation points once per receiver loss factor (its ``loss_scale`` = η / η as built)."""
    eta0 = receiver_loss_factor(model)
    pts, labels = points(model, angles)
    out_pts, out_labels = [], []
    for eta in loss_factors:
        for pt, lb in zip(pts, labels):
            out_pts.append({**pt, (model.spec.receiver, "loss_scale"): eta / eta0})
            out_labels.append((lb[0], lb[1], float(eta)))
    return out_pts, out_labels


def write_loss_sensitivity(out, model, labels, res) -> list[str]:
    """loss_sensitivity.csv/.png: the orientation summary per receiver loss factor."""
    plt = pyplot()
    f = model.f_hz
    loads = [ld.name for ld in model.spec.loads]
    paths = path_names(model.paths)
    etas = sorted({lb[2] for lb in labels})
    eta_of = np.array([lb[2] for lb in labels])
    rows = []
    for eta in etas:
        sel = eta_of == eta
        sub = {k: v[sel] for k, v in res.items()}
        for r in summary(f, [lb[:2] for lb, s in zip(labels, sel) if s], sub, loads, paths):
            rows.append({"receiver_loss_factor": eta, **r})
    with atomic_path(f"{out}/loss_sensitivity.csv") as tmp:
        with open(tmp, "w") as fh:
            fh.write(",".join(rows[0]) + "\n")
            for r in rows:
                fh.write(",".join(str(v) for v in r.values()) + "\n")
    fig, axes = plt.subplots(len(loads), 3, figsize=(15, 3.8 * len(loads)), squeeze=False)
    colours = {"omega1x": "tab:blue", "omega1y": "tab:green", "omega2y": "tab:grey", "omega2z": "tab:red"}
    for li, load in enumerate(loads):
        for label, _, _ in FAMILIES:
            rr = [r for r in rows if r["excitation"] == load and r["angle_name"] == label]
            e = [r["receiver_loss_factor"] for r in rr]
            for c, key in enumerate(("median_ratio_below_200hz", "median_ratio_above_200hz", "max_ratio_above_200hz")):
                axes[li, c].plot(e, [r[key] for r in rr], "o-", color=colours[label], label=GREEK[label])
                axes[li, c].set_title(f"{key.replace('_', ' ')}, excitation {load}")
                axes[li, c].set_xlabel("receiver (car body) loss factor η")
                axes[li, c].set_ylabel("max/min power over the angles")
                axes[li, c].grid(True, alpha=0.3)
        axes[li, 0].legend(fontsize=7)
    fig.suptitle("Orientation effect vs the car body's loss factor")
    fixed_layout(fig)
    save_figure(fig, f"{out}/loss_sensitivity.png")
    plt.close(fig)
    return ["loss_sensitivity.csv", "loss_sensitivity.png"]


COLOURS = {"omega1x": "tab:blue", "omega1y": "tab:green", "omega2y": "tab:grey", "omega2z": "tab:red"}


@dataclass
class _Outputs:
    """What every output file of the study is written from."""
    out: str
    f: np.ndarray  # (n_f,) Hz
    loads: list
    paths: list
    labels: list  # (family, angle) per point
    res: dict
    nominal: object

    @functools.cached_property
    def fam(self) -> np.ndarray:
        """(n_points,) rotation family per point."""
        return np.array([lb[0] for lb in self.labels])

    @functools.cached_property
    def ang(self) -> np.ndarray:
        """(n_points,) angle per point, degrees."""
        return np.array([lb[1] for lb in self.labels])

    @property
    def band(self) -> np.ndarray:
        return (self.f >= BAND[0]) & (self.f <= BAND[1])


def _table(o: "_Outputs") -> list[str]:
    """orientation.csv: the long form, one row per load, point and line."""
    out, f, loads, paths, fam, ang, res = o.out, o.f, o.loads, o.paths, o.fam, o.ang, o.res
    n_pt, n_f = res["power_total"].shape[:2]
    with atomic_path(f"{out}/orientation.csv") as tmp:
        with open(tmp, "w") as fh:
            fh.write("excitation,angle_name,angle_deg,frequency_hz,power_total_w,"
                     + ",".join(f"power_{p}_w" for p in paths) + "\n")
            for li, load in enumerate(loads):
                for k in range(n_pt):
                    block = np.column_stack([np.full(n_f, ang[k]), f, res["power_total"][k, :, li],
                                             res["power_path"][k, :, :, li]])
                    write_block(fh, f"{load},{fam[k]},", block)
    return ["orientation.csv"]


def _summary(o: "_Outputs") -> list[str]:
    """orientation_summary.csv: the max/min ratios and path-share ranges per family."""
    out, f, loads, paths, res, labels = o.out, o.f, o.loads, o.paths, o.res, o.labels
    rows = summary(f, labels, res, loads, paths)
    with atomic_path(f"{out}/orientation_summary.csv") as tmp:
        with open(tmp, "w") as fh:
            fh.write(",".join(rows[0]) + "\n")
            for r in rows:
                fh.write(",".join(str(v) for v in r.values()) + "\n")
    return ["orientation_summary.csv"]


def _hdf5(o: "_Outputs") -> list[str]:
    """orientation.h5: everything, per-DOF powers and the nominal system too."""
    import h5py

    out, f, loads, paths, fam, ang, res, nominal = o.out, o.f, o.loads, o.paths, o.fam, o.ang, o.res, o.nominal
    with atomic_path(f"{out}/orientation.h5") as tmp:
        with h5py.File(tmp, "w") as h:
            h["frequency_hz"] = f
            h["angle_name"] = np.array(fam, dtype="S")
            h["angle_deg"] = ang
            h.attrs["loads"] = np.array(loads, dtype="S")
            h.attrs["paths"] = np.array(paths, dtype="S")
            for k, v in res.items():
                h[k + ("_pa" if k == "target_pressure" else "_w")] = v
            if "target_pressure" in res:
                h.attrs["targets"] = np.array(nominal.targets, dtype="S")
                h["spl_db"] = spl_db(res["target_pressure"])  # (n_points, n_f, n_targets, n_loads)
            h["nominal/power_total_w"] = nominal.power_total
            h["nominal/power_dof_w"] = nominal.power_dof
    return ["orientation.h5"]


def _targets(o: "_Outputs") -> list[str]:
    """orientation_targets.csv: each target's band SPL per angle (with NTFs only)."""
    out, f, loads, fam, ang, res, nominal = o.out, o.f, o.loads, o.fam, o.ang, o.res, o.nominal
    if "target_pressure" not in res:
        return []
    L = spl_db(res["target_pressure"])  # unweighted and A-weighted
    LA = spl_db(np.moveaxis(res["target_pressure"], 1, 0), a_weighted=True, f_hz=f)
    rows = [[load, fam[k], ang[k], t, float(band_level_db(L[k, :, ti, li])), float(band_level_db(LA[:, k, ti, li]))]
            for li, load in enumerate(loads) for k in range(len(fam)) for ti, t in enumerate(nominal.targets)]
    write_csv(f"{out}/orientation_targets.csv", ["excitation", "angle_name", "angle_deg", "target",
                                                 f"band_spl_db_{f[0]:g}_{f[-1]:g}hz",
                                                 f"band_spl_dba_{f[0]:g}_{f[-1]:g}hz"], rows)
    return ["orientation_targets.csv"]


def _fig5_3(o: "_Outputs") -> list[str]:
    """Fig 5.3: power vs frequency for all angles, per family; nominal dashed."""
    plt = pyplot()
    out, f, loads, fam, res, nominal = o.out, o.f, o.loads, o.fam, o.res, o.nominal
    fig, axes = plt.subplots(len(loads), 4, figsize=(18, 4.2 * len(loads)), squeeze=False, sharex=True)
    for li, load in enumerate(loads):
        for c, (label, _, _) in enumerate(FAMILIES):
            ax = axes[li, c]
            P = res["power_total"][fam == label][:, :, li]
            curves(ax, f, P, log=True, color=COLOURS[label], lw=0.4, alpha=0.5)
            ax.semilogy(f, nominal.power_total[:, li], "k--", lw=1.2, label="original")
            ax.set_title(f"{GREEK[label]}, excitation {load}")
            ax.set_ylabel("power into car [W]")
            ax.grid(True, which="both", alpha=0.3)
        axes[li, 0].legend()
    for ax in axes[-1]:
        ax.set_xlabel("frequency [Hz]")
    fig.suptitle("Total power into the car body for bushing rotations 1–180° (3° steps) — cf. thesis Fig 5.3")
    fixed_layout(fig)
    save_figure(fig, f"{out}/fig5_3_power_vs_frequency.png")
    plt.close(fig)
    return ["fig5_3_power_vs_frequency.png"]


def _fig5_4(o: "_Outputs") -> list[str]:
    """Fig 5.4: the angles of max and min power, and the max/min ratio, per line."""
    plt = pyplot()
    out, f, loads, fam, ang, res = o.out, o.f, o.loads, o.fam, o.ang, o.res
    fig, axes = plt.subplots(2 * len(loads), 4, figsize=(18, 6 * len(loads)), squeeze=False, sharex=True)
    for li, load in enumerate(loads):
        for c, (label, _, _) in enumerate(FAMILIES):
            sel = fam == label
            P, A = res["power_total"][sel][:, :, li], ang[sel]
            ax = axes[2 * li, c]
            ax.plot(f, A[np.argmax(P, axis=0)], "k.", ms=2, label="max")
            ax.plot(f, A[np.argmin(P, axis=0)], "g.", ms=2, label="min")
            ax.set_ylabel("angle [deg]")
            ax.set_title(f"{GREEK[label]}, excitation {load}")
            ax.legend(fontsize=7)
            ax2 = axes[2 * li + 1, c]
            ax2.semilogy(f, P.max(axis=0) / P.min(axis=0), color=COLOURS[label])
            ax2.set_ylabel("max/min power")
            ax2.grid(True, which="both", alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("frequency [Hz]")
    fig.suptitle("Angles of maximum and minimum power, and their ratio — cf. thesis Fig 5.4")
    fixed_layout(fig)
    save_figure(fig, f"{out}/fig5_4_max_min.png")
    plt.close(fig)
    return ["fig5_4_max_min.png"]


def _fig5_5(o: "_Outputs") -> list[str]:
    """Fig 5.5: each path's share of the 400–500 Hz power vs angle."""
    plt = pyplot()
    out, loads, paths, fam, ang, res, band = o.out, o.loads, o.paths, o.fam, o.ang, o.res, o.band
    fig, axes = plt.subplots(len(loads), 4, figsize=(18, 3.8 * len(loads)), squeeze=False)
    for li, load in enumerate(loads):
        for c, (label, _, _) in enumerate(FAMILIES):
            sel = fam == label
            Pp = res["power_path"][sel][..., li][:, band].sum(axis=1)  # (n_angles, n_paths)
            Pt = res["power_total"][sel][..., li][:, band].sum(axis=1)
            ax = axes[li, c]
            for pi, p in enumerate(paths):  # every path (red, blue for the thesis's two, then the cycle)
                ax.plot(ang[sel], 100 * Pp[:, pi] / Pt, color=PATH_COLOURS[pi % len(PATH_COLOURS)], label=p)
            ax.axvline(ang[sel][np.argmax(Pt)], color="k", ls="--", lw=1)
            ax.axvline(ang[sel][np.argmin(Pt)], color="g", ls="-.", lw=1)
            ax.set_title(f"{GREEK[label]}, excitation {load}")
            ax.set_xlabel("angle [deg]")
            ax.set_ylabel(f"% of power {BAND[0]:g}–{BAND[1]:g} Hz")
            ax.legend(fontsize=7)
    fig.suptitle("Portion of power through each bushing (400–500 Hz); dashed: max, dash-dot: min total — cf. Fig 5.5")
    fixed_layout(fig)
    save_figure(fig, f"{out}/fig5_5_path_share.png")
    plt.close(fig)
    return ["fig5_5_path_share.png"]


def _fig5_6(o: "_Outputs") -> list[str]:
    """Fig 5.6: per-DOF power (400–500 Hz) vs angle, x excitation, per path."""
    plt = pyplot()
    out, loads, paths, fam, ang, res, band = o.out, o.loads, o.paths, o.fam, o.ang, o.res, o.band
    li = 0
    dofs = DOF_NAMES
    fig, axes = plt.subplots(len(paths), 4, figsize=(18, 3.8 * len(paths)), squeeze=False)
    for c, (label, _, _) in enumerate(FAMILIES):
        sel = fam == label
        for pi, p in enumerate(paths):
            ax = axes[pi, c]
            Pd = res["power_dof"][sel][..., li][:, band][:, :, pi].sum(axis=1)  # (n_angles, 6)
            for d in range(6):
                ax.plot(ang[sel], Pd[:, d], label=dofs[d])
            ax.axhline(0, color="k", lw=0.5)
            ax.set_yscale("symlog", linthresh=max(np.abs(Pd).max() * 1e-4, 1e-30))
            ax.set_title(f"{GREEK[label]}, via {p}, excitation {loads[li]}")
            ax.set_xlabel("angle [deg]")
            ax.set_ylabel("power per DOF [W]")
            ax.legend(ncol=3, fontsize=7)
    fig.suptitle("Per-DOF power into the car, 400–500 Hz (negative values: power flowing back) — cf. Fig 5.6")
    fixed_layout(fig)
    save_figure(fig, f"{out}/fig5_6_power_per_dof.png")
    plt.close(fig)
    return ["fig5_6_power_per_dof.png"]


#: the study's outputs in the order they are written, one function per file
STAGES = (_table, _summary, _hdf5, _targets, _fig5_3, _fig5_4, _fig5_5, _fig5_6)


def write_outputs(out, model, labels, res, nominal, timings: dict | None = None) -> list[str]:
    """Every output file of the study (:data:`STAGES`) in ``out``; returns their names. ``timings``: a dict
    that receives each stage's wall time in seconds (benchmarks/orientation_benchmark.py)."""
    prepare_output_folder(out)
    o = _Outputs(out, model.f_hz, [ld.name for ld in model.spec.loads], nominal.path_names, list(labels), res,
                 nominal)
    files = []
    for stage in STAGES:
        t = time.perf_counter()
        files += stage(o)
        if timings is not None:
            timings[stage.__name__.lstrip("_")] = time.perf_counter() - t
    return files


@all_or_nothing
def run_study(system: str, out: str, fmu_dir: str | None = None, scheduler: str | None = None,
              workers: int | None = None, chunk_size: int = 20, progress: bool = True,
              loss_factors=None, strict: bool = False, report: bool = False) -> list[str]:
    """``uci orientation-study``: the four rotation families on ``system`` (default the shipped
    suspension), checkpointed in ``out``; with ``loss_factors`` the same once per car-body loss factor
    (loss_sensitivity.csv/.png); ``provenance.json``, and with ``report`` ``report.html``; returns the
    report lines."""

    for eta in loss_factors or ():
        if not (np.isfinite(eta) and eta >= 0):
            raise InputError(f"--loss-factors: {eta!r} is not a loss factor ≥ 0")
    t0 = time.perf_counter()
    model = build_system(system, progress=progress, fmu_dir=fmu_dir, strict=strict)
    try:
        prepare_output_folder(out)
        t1 = time.perf_counter()
        nominal = model.evaluate()
        pts, labels = points(model)
        lpts, llabels = loss_points(model, loss_factors) if loss_factors else ([], [])
        res = run_points(model, pts + lpts, out, scheduler=scheduler, chunk_size=chunk_size, workers=workers,
                         progress=progress)
        t2 = time.perf_counter()
        main = {k: v[:len(pts)] for k, v in res.items()}
        files = write_outputs(out, model, labels, main, nominal)
        if lpts:
            files += write_loss_sensitivity(out, model, llabels, {k: v[len(pts):] for k, v in res.items()})
        modes = mounted_modes(model)[0]
        write_csv(f"{out}/mounted_modes.csv", ["mode", "frequency_hz", "dominant_dof", "energy_share"],
                  [list(r.values()) for r in modes])
        files.append("mounted_modes.csv")
        files += finish(out, report, provenance.system_inputs(model.spec))
    finally:
        model.close()
    n = (len(pts) + len(lpts)) * len(model.f_hz) * len(model.spec.loads)
    lines = [f"wrote {out}/: {', '.join(files)}",
             f"{n} coupled solves in {t2 - t1:.1f} s (components {t1 - t0:.1f} s, outputs {time.perf_counter() - t2:.1f} s)",
             "mounted modes (rigid arm on the bushings at 100 Hz, body held): "
             + ", ".join(f"{r['frequency_hz']:.0f} Hz ({r['dominant']})" for r in modes),
             "max/min power over the angles of one rotation (median below / above 200 Hz; maximum; max above 200 Hz):"]
    for r in summary(model.f_hz, labels, main, [ld.name for ld in model.spec.loads]):
        lines.append(f"  excitation {r['excitation']} {r['angle_name']}: {r['median_ratio_below_200hz']:8.3g} / "
                     f"{r['median_ratio_above_200hz']:8.3g}; max {r['max_ratio']:.3g} at {r['f_at_max_ratio_hz']:g} Hz; "
                     f"{r['max_ratio_above_200hz']:.3g}")
    return lines
