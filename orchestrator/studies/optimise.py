"""``uci optimise``: the combination of placements / parameters that minimises a band objective.

Objective (``--objective``), energetically summed over the system's load cases (independent excitations):

* ``power:LO:HI`` — the band power into the receiver, L_W = 10 log₁₀(Σ_lines Σ_loads P / 1 pW);
* ``spl:TARGET:LO:HI`` (or ``spla:…``, A-weighted) — the band SPL at a target of the receiver's NTFs.

Search: scipy's differential evolution over the box ``--vary COMPONENT.PARAM=LO:HI``. It is global and
derivative-free, and the power against the angles has many resonance-driven local minima, which is why
it is used. The population is evaluated as one batch, so the untouched components are condensed once
(:func:`orchestrator.sweep.evaluate_points`), and the best member is polished by L-BFGS-B at the end. A
seed reproduces the search.

``--robust DEG`` optimises the *mean* power over a mounting tolerance instead: every varied angle off by
up to ±DEG, the same M Latin-hypercube offsets for every candidate (``--robust-samples``, default 16;
``--quantile Q`` takes the Q-quantile of the offsets' levels instead of the mean).

Outputs: ``optimum.csv``, ``convergence.csv``/``.png`` and ``landscape.csv``/``.png``. ``optimum.csv`` has
the optimum, the nominal system and the best single-parameter optimum (each varied parameter alone over
its range, the others nominal: what the orientation study finds), in dB and as differences. The landscape
is the objective along each parameter through the optimum. ``optimise.h5`` holds all of it.
"""
from __future__ import annotations

import re
import warnings

import numpy as np

from components.coupling import PLACEMENT_PARAMS
from components.errors import InputError, UCIWarning

from ..io import all_or_nothing, atomic_path, check_point_budget, prepare_output_folder, save_figure, write_csv
from ..model import build_system
from ..plotting import pyplot
from ..sweep import check_values, evaluate_points, parameter_column, unique_keys
from ..system import load_system

#: the robust criterion's estimate may differ this much [dB] at the optimum from one with 4 × the offsets
#: before the study says so (the differences the study reports are tenths of a dB)
ROBUST_TOLERANCE_DB = 0.05

ANGLES = ("angle_x", "angle_y", "angle_z")


def parse_bounds(text: str):
    """``COMPONENT.PARAM=LO:HI`` → (component, parameter, lo, hi)."""
    m = re.fullmatch(r"\s*([^.=\s]+)\.([^=\s]+)\s*=\s*([^:]+):([^:]+)\s*", text)
    if not m:
        raise InputError(f"--vary {text!r}: expected COMPONENT.PARAM=LO:HI")
    comp, param, lo, hi = m.groups()
    try:
        lo, hi = float(lo), float(hi)
    except ValueError:
        raise InputError(f"--vary {text!r}: LO and HI must be numbers") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise InputError(f"--vary {comp}.{param}: the range {lo:g}:{hi:g} is empty (need LO < HI)")
    return comp, param, lo, hi


def parse_objective(text: str, model):
    """(kind, target, lo, hi) of ``power:LO:HI`` / ``spl:TARGET:LO:HI`` / ``spla:TARGET:LO:HI``."""
    parts = text.split(":")
    kind = parts[0]
    if kind == "power" and len(parts) == 3:
        target, band = None, parts[1:]
    elif kind in ("spl", "spla") and len(parts) == 4:
        target, band = parts[1], parts[2:]
        if model.ntf is None:
            raise InputError(f"--objective {text}: the receiver {model.spec.receiver!r} has no noise transfer "
                             "functions (ntf in the system file)")
        if target not in model.ntf.targets:
            raise InputError(f"--objective {text}: unknown target {target!r} (the receiver has "
                             f"{', '.join(model.ntf.targets)})")
    else:
        raise InputError(f"--objective {text!r}: expected power:LO:HI, spl:TARGET:LO:HI or spla:TARGET:LO:HI")
    try:
        lo, hi = (float(x) for x in band)
    except ValueError:
        raise InputError(f"--objective {text!r}: the band LO:HI must be numbers [Hz]") from None
    f = model.f_hz
    if not (lo < hi and np.any((f >= lo) & (f <= hi))):
        raise InputError(f"--objective {text}: no line of the system's {f[0]:g}–{f[-1]:g} Hz in {lo:g}–{hi:g} Hz")
    return kind, target, lo, hi


class Objective:
    """The band objective [dB] of a batch of parameter vectors, counting evaluations."""

    def __init__(self, model, keys, objective, robust=None):
        self.model, self.keys, self.objective = model, keys, objective
        self.offsets = robust["offsets"] if robust else None  # (M, d) added to the angles, zeros elsewhere
        self.quantile = robust.get("quantile") if robust else None
        self.evaluations = 0
        kind, target, lo, hi = objective
        f = model.f_hz
        self.sel = (f >= lo) & (f <= hi)
        if kind != "power":
            from components.tpa import a_weighting_db

            self.t = model.ntf.targets.index(target)
            self.weight = 10 ** (a_weighting_db(f[self.sel]) / 10) if kind == "spla" else np.ones(self.sel.sum())

    def levels(self, X) -> np.ndarray:
        """Band levels [dB] of the parameter vectors X (n, d), nominal placements otherwise."""
        X = np.atleast_2d(X)
        pts = [dict(zip(self.keys, row)) for row in X.tolist()]
        res = evaluate_points(self.model, pts, keep=("power_total", "target_pressure"))
        self.evaluations += len(pts)
        kind = self.objective[0]
        if kind == "power":
            e = res["power_total"][:, self.sel].sum(axis=(1, 2))
            return 10 * np.log10(np.maximum(e, 1e-300) / 1e-12)
        p = res["target_pressure"][:, self.sel, self.t, :]  # (n, lines, loads) peak Pa
        e = (np.abs(p) ** 2 / 2 / (2e-5) ** 2 * self.weight[None, :, None]).sum(axis=(1, 2))
        return 10 * np.log10(np.maximum(e, 1e-300))

    def __call__(self, X) -> np.ndarray:
        X = np.atleast_2d(X)
        if self.offsets is None:
            return self.levels(X)
        M = len(self.offsets)
        L = self.levels(np.repeat(X, M, axis=0) + np.tile(self.offsets, (len(X), 1))).reshape(len(X), M)
        if self.quantile is not None:
            return np.quantile(L, self.quantile, axis=1)
        return 10 * np.log10(np.mean(10 ** (L / 10), axis=1))  # the mean power, in dB


@all_or_nothing
def run_study(system: str, vary: list[str], objective: str, out: str, robust: float | None = None,
              robust_samples: int = 16, quantile: float | None = None, seed: int = 0, maxiter: int = 60,
              popsize: int = 12, fmu_dir: str | None = None, progress: bool = True, strict: bool = False) -> list[str]:
    """``uci optimise``; returns the report lines."""
    from scipy.optimize import differential_evolution

    specs = [parse_bounds(v) for v in vary]
    keys = unique_keys([(c, p) for c, p, _, _ in specs], "--vary")
    if robust is not None and not (np.isfinite(robust) and robust > 0):
        raise InputError(f"--robust {robust!r}: expected a tolerance > 0 [deg]")
    if quantile is not None and not (0 < quantile < 1):
        raise InputError(f"--quantile {quantile!r}: expected 0 < Q < 1")
    if quantile is not None and robust is None:
        raise InputError("--quantile needs --robust DEG")
    if robust is not None and not any(p in ANGLES for _, p in keys):
        raise InputError("--robust DEG perturbs the varied angles, and no angle is varied")

    per_generation = popsize * len(keys) * (robust_samples if robust is not None else 1)  # DE's population
    check_point_budget(per_generation, load_system(system), len(keys),
                       f"--popsize {popsize} × {len(keys)} parameters" + (f" × {robust_samples} robust samples"
                                                                          if robust is not None else ""))
    model = build_system(system, progress=progress, fmu_dir=fmu_dir, strict=strict)
    try:
        obj_spec = parse_objective(objective, model)
        check_values(model, [(c, p, (lo, hi), None) for c, p, lo, hi in specs])  # before any search
        nominal_x = [model.placements[c].value(p) if p in PLACEMENT_PARAMS
                     else float(model.components[c].tunable_parameters()[p]) for c, p, _, _ in specs]
        if robust is not None:  # the tolerance set reaches past the range's ends (and the nominal's)
            check_values(model, [(c, p, (min(lo, x0) - robust, max(hi, x0) + robust),
                                  f"{c}.{p} with the ±{robust:g}° tolerance:")
                                 for (c, p, lo, hi), x0 in zip(specs, nominal_x) if p in ANGLES])
        rob = None
        if robust is not None:
            from scipy.stats import qmc

            u = qmc.LatinHypercube(d=len(keys), seed=np.random.default_rng(seed + 1)).random(robust_samples)
            mask = np.array([p in ANGLES for _, p in keys], float)
            rob = {"offsets": (2 * u - 1) * robust * mask, "quantile": quantile}
        f_obj = Objective(model, keys, obj_spec, rob)
        bounds = [(lo, hi) for _, _, lo, hi in specs]
        history = []

        def callback(intermediate_result):
            history.append([len(history), f_obj.evaluations, float(intermediate_result.fun),
                            *np.asarray(intermediate_result.x, float).tolist()])

        prepare_output_folder(out)
        res = differential_evolution(lambda X: f_obj(X.T), bounds, seed=seed, maxiter=maxiter, popsize=popsize,
                                     tol=1e-6, polish=True, vectorized=True, updating="deferred", callback=callback,
                                     init="latinhypercube")
        x_opt, L_opt = np.asarray(res.x, float), float(res.fun)
        L_nom = float(f_obj(np.array(nominal_x))[0])
        check = None
        if rob is not None:  # the criterion's own error: again at the optimum with 4 × as many fresh offsets
            u = qmc.LatinHypercube(d=len(keys), seed=np.random.default_rng(seed + 2)).random(4 * robust_samples)
            fine = Objective(model, keys, obj_spec, {"offsets": (2 * u - 1) * robust * mask, "quantile": quantile})
            L_fine = float(fine(x_opt)[0])
            check = {"offsets": rob["offsets"], "fine_objective": L_fine, "estimate_error_db": abs(L_opt - L_fine)}
            if check["estimate_error_db"] > ROBUST_TOLERANCE_DB:
                warnings.warn(f"uci optimise --robust {robust:g}: the criterion from {robust_samples} offsets is "
                              f"{L_opt:.3f} dB at the optimum, from {4 * robust_samples} fresh ones {L_fine:.3f} dB "
                              f"({check['estimate_error_db']:.3f} dB apart, more than {ROBUST_TOLERANCE_DB:g} dB): "
                              "the search may have followed the estimate's noise; give more --robust-samples",
                              UCIWarning, stacklevel=2)
        # each parameter alone over its range (the others nominal), and the landscape through the optimum
        n_cut = 61
        single, cuts = [], []
        for k, (comp, param, lo, hi) in enumerate(specs):
            grid = np.linspace(lo, hi, n_cut)
            X = np.tile(np.array(nominal_x), (n_cut, 1))
            X[:, k] = grid
            Ls = f_obj(X)
            single.append((float(grid[np.argmin(Ls)]), float(Ls.min())))
            X = np.tile(x_opt, (n_cut, 1))
            X[:, k] = grid
            cuts.append((grid, f_obj(X)))
        best_k = int(np.argmin([s[1] for s in single]))
        files = _write(out, model, specs, obj_spec, x_opt, L_opt, nominal_x, L_nom, single, best_k, history, cuts,
                       res, robust, quantile, seed, check)
    finally:
        model.close()
    names = [f"{c}.{p}" for c, p, _, _ in specs]
    what = "power" if obj_spec[0] == "power" else f"{obj_spec[0]} at {obj_spec[1]}"
    lines = [f"wrote {out}/: {', '.join(files)} ({f_obj.evaluations} system evaluations, seed {seed})",
             f"objective: {what}, {obj_spec[2]:g}–{obj_spec[3]:g} Hz"
             + (f", robust over ±{robust:g}° ({'mean' if quantile is None else f'{quantile:g}-quantile'})"
                if robust else ""),
             f"  optimum {L_opt:.2f} dB at " + ", ".join(f"{n} = {v:.4g}" for n, v in zip(names, x_opt))
             + (f" (the robust criterion's estimate: ±{check['estimate_error_db']:.3f} dB against "
                f"{4 * robust_samples} fresh offsets)" if check else ""),
             f"  nominal {L_nom:.2f} dB: optimum {L_opt - L_nom:+.2f} dB",
             f"  best single parameter: {names[best_k]} = {single[best_k][0]:.4g} gives {single[best_k][1]:.2f} dB: "
             f"optimum {L_opt - single[best_k][1]:+.2f} dB"]
    return lines


def _write(out, model, specs, obj_spec, x_opt, L_opt, x_nom, L_nom, single, best_k, history, cuts, res, robust,
           quantile, seed, check=None) -> list[str]:
    import h5py

    names = [parameter_column(c, p) for c, p, _, _ in specs]
    unit = "db_re_1pw" if obj_spec[0] == "power" else ("dba" if obj_spec[0] == "spla" else "db")
    label = {"db_re_1pw": "dB re 1 pW", "dba": "dB(A) re 20 µPa", "db": "dB re 20 µPa"}[unit]
    write_csv(f"{out}/optimum.csv", ["case"] + names + [f"objective_{unit}", "difference_to_optimum_db"],
              [["optimum", *x_opt.tolist(), L_opt, 0.0], ["nominal", *x_nom, L_nom, L_nom - L_opt]]
              + [[f"best_single_{names[k]}", *[single[k][0] if j == k else x_nom[j] for j in range(len(specs))],
                  single[k][1], single[k][1] - L_opt] for k in range(len(specs))])
    write_csv(f"{out}/convergence.csv", ["generation", "evaluations", f"best_objective_{unit}"] + names, history)
    write_csv(f"{out}/landscape.csv", ["parameter", "value", f"objective_{unit}"],
              [[names[k], v, L] for k, (g, Ls) in enumerate(cuts) for v, L in zip(g, Ls)])
    with atomic_path(f"{out}/optimise.h5") as tmp:
        with h5py.File(tmp, "w") as h:
            h.attrs["parameters"] = np.array(names, dtype="S")
            h.attrs["objective"] = ":".join(str(x) for x in obj_spec if x is not None)
            h.attrs["seed"] = int(seed)
            h.attrs["robust_deg"] = -1.0 if robust is None else float(robust)
            h.attrs["quantile"] = -1.0 if quantile is None else float(quantile)
            h["optimum"], h["optimum_objective"] = x_opt, L_opt
            h["nominal"], h["nominal_objective"] = np.asarray(x_nom), L_nom
            h["history"] = np.asarray(history, float).reshape(len(history), -1)
            if check is not None:  # the criterion reproducible from the outputs, and its own error
                h["robust_offsets_deg"] = check["offsets"]
                h["robust_check_objective"] = check["fine_objective"]
                h.attrs["robust_estimate_error_db"] = check["estimate_error_db"]
            for k, (g, Ls) in enumerate(cuts):
                h[f"landscape/{names[k]}"] = np.column_stack([g, Ls])
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4))
    hist = np.asarray(history, float).reshape(len(history), -1)
    if len(hist):
        ax.plot(hist[:, 1], hist[:, 2], "o-", ms=3)
    ax.axhline(L_nom, color="k", ls="--", lw=0.8, label="nominal")
    ax.set_xlabel("system evaluations")
    ax.set_ylabel(f"best objective [{label}]")
    ax.set_title(f"differential evolution (seed {seed}): convergence")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, f"{out}/convergence.png")
    plt.close(fig)
    n = len(specs)
    fig, axes = plt.subplots(1, n, figsize=(4.5 * n, 3.8), squeeze=False)
    for k, (g, Ls) in enumerate(cuts):
        ax = axes[0, k]
        ax.plot(g, Ls, "C0")
        ax.plot([x_opt[k]], [L_opt], "r*", ms=10, label="optimum")
        ax.axvline(x_nom[k], color="k", ls="--", lw=0.8, label="nominal")
        ax.set_xlabel(names[k])
        ax.set_ylabel(f"objective [{label}]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("objective along each parameter through the optimum")
    fig.tight_layout()
    save_figure(fig, f"{out}/landscape.png")
    plt.close(fig)
    return ["optimum.csv", "convergence.csv", "convergence.png", "landscape.csv", "landscape.png", "optimise.h5"]
