"""Parameter studies: points → chunks → local processes or a Dask cluster, checkpointed.

A point sets placement parameters (``COMPONENT.x|y|z|angle_x|angle_y|angle_z``) and tunable
component parameters (``COMPONENT.rubber.G0``, ``COMPONENT.loss_scale`` …). Components are built
once in the parent; their D(ω), T(ω) travel to the workers with the model, so a placement change is
only a rotation and a batched solve, and a parameter change recomputes that one component.

Chunks are written atomically to ``DIR/.sweep/<key>/chunk_NNNNN.npz`` where ``key`` hashes, by
content, every component's D(ω) and T(ω), the placements, the frequencies, the points and the chunk size
(:func:`_key`): an interrupted sweep run again with the same inputs recomputes only the chunks that are
missing, and any changed input — a referenced file, an FMU, ``--chunk-size`` — starts a fresh key. ``scheduler`` = the address of an existing
``dask.distributed`` scheduler runs the chunks there; otherwise local processes.
"""
from __future__ import annotations

import hashlib
import json
import os
import pickle
from concurrent.futures import ProcessPoolExecutor, as_completed

import numpy as np

from components.contract import HasBatchedVariants, HasVariants
from components.coupling import PLACEMENT_PARAMS, path_names
from components.errors import InputError, complex_discard_is_an_error
from components.tpa import spl_db

from . import provenance
from .io import (
    all_or_nothing,
    atomic_path,
    check_point_budget,
    final_path,
    parse_range,
    prepare_output_folder,
    save_figure,
    write_block,
)
from .model import build_system
from .plotting import pyplot
from .report import finish
from .system import load_system
from .variants import Variants


def parse_vary(text: str) -> tuple[str, str, np.ndarray]:
    """``COMPONENT.PARAM=START:STOP:STEP`` (inclusive stop) → (component, param, values)."""
    try:
        target, rng = text.split("=", 1)
        comp, param = target.split(".", 1)
    except ValueError:
        raise InputError(f"--vary {text!r}: expected COMPONENT.PARAM=START:STOP:STEP") from None
    return comp, param, parse_range(rng, f"--vary {comp}.{param}", limit=100_000)


def unique_keys(keys: list, option: str) -> list:
    """``keys`` [(component, parameter)], refused with the names if one is given twice."""
    twice = sorted({f"{c}.{p}" for c, p in keys if keys.count((c, p)) > 1})
    if twice:
        raise InputError(f"{option}: {', '.join(twice)} given twice")
    return keys


def grid(varies) -> list[dict]:
    """Full factorial grid of several --vary ranges: [{(comp, param): value, ...}, ...]."""
    keys = unique_keys([(c, p) for c, p, _ in varies], "--vary")
    mesh = np.meshgrid(*[v for _, _, v in varies], indexing="ij")
    return [dict(zip(keys, vals)) for vals in zip(*[m.ravel() for m in mesh])]


def check_values(model, checks) -> None:
    """Set each parameter of ``checks`` [(component, parameter, values, what)] to each of its values, so that
    an unknown name or a value the component refuses stops a study before any work, then leave the model's
    placements and tunable parameters as they were. ``what`` (or None) prefixes a refused value's message."""
    placements = dict(model.placements)
    before = {c: model.components[c].tunable_parameters() for c, _, _, _ in checks if c in model.components}
    try:
        for comp, param, values, what in checks:
            c = model.components.get(comp)
            batched = (isinstance(c, HasBatchedVariants) and comp != model.spec.receiver
                       and param in before.get(comp, {}))  # its D checked without setting it (the same refusals)
            for v in values:
                try:
                    if batched:
                        c.variant_stiffness([dict(before[comp], **{param: float(v)})], model.f_hz)
                    else:
                        model.set_parameter(comp, param, float(v))
                except InputError as exc:
                    if what is None:
                        raise
                    raise InputError(f"{what} {float(v):.6g} is refused: {exc}") from None
    finally:
        model.placements = placements
        for comp, tun in before.items():
            if model.components[comp].tunable_parameters() != tun:
                model.set_parameters(comp, tun)


def evaluate_points(model, points: list[dict], condense: bool = True, keep=None, batched: bool = True) -> dict:
    """Power into the receiver for each point (the system's placements/parameters are set per point) and,
    when the receiver has noise transfer functions, the target pressures (``target_pressure``,
    (n_points, n_f, n_targets, n_loads) complex Pa).

    ``condense``: the components a point leaves alone are condensed, once per set of changed components,
    onto the changed ones' DOFs (:class:`orchestrator.variants.Variants`); the results equal the full
    solve's to round-off. Runs of points that vary the same components are evaluated as stacked batches
    (:meth:`orchestrator.variants.Variants.evaluate_batch`, :data:`BATCH` points at a time); ``batched``
    False: one point at a time (the baseline benchmarks/uncertainty_benchmark.py compares with).

    ``keep``: the names of the results to return (default all: ``power_total``, ``power_path``,
    ``power_dof`` and, with NTFs, ``target_pressure``); a Monte Carlo keeps the total (and pressures) only,
    1/24 of the per-DOF data of two bushings."""
    unknown = sorted({c for pt in points for (c, _) in pt if c not in model.components})
    if unknown:
        raise InputError(f"unknown component {unknown[0]!r} (components: {', '.join(model.components)})")
    base = dict(model.placements)
    tuned = {c for pt in points for (c, p) in pt if p not in PLACEMENT_PARAMS}
    before = {c: model.components[c].tunable_parameters() for c in tuned}
    dof, pressure = [], []
    condensed = {}  # the rest of the system condensed onto the DOFs of the components a point changes
    fast = [c for c in before if isinstance(model.components[c], HasVariants)]
    data = {c: model.local(c) for c in before}  # a component only batches touched keeps its D(ω) as it was
    try:
        for c in fast:  # e.g. a reduced bushing whose rubber varies: diagonalised once per line
            model.components[c].prepare_variants(model.f_hz)
        i = 0
        while i < len(points):
            pt = points[i]
            model.placements = dict(base)
            by_component = {}
            for (comp, param), v in pt.items():
                by_component.setdefault(comp, {})[param] = float(v)
            changing = tuple(sorted(by_component))
            batch = _batch_run(model, points, i, changing) if condense and batched else 0
            if batch:  # a run of points that vary the same components: stacked, BATCH points at a time
                for comp, values in before.items():  # the components these points leave alone: as in base
                    if comp not in changing and model.components[comp].tunable_parameters() != values:
                        model.set_parameters(comp, values)
                if changing not in condensed or not condensed[changing].is_current():
                    condensed[changing] = Variants(model, changing)
                for k in range(i, i + batch, BATCH):
                    block = [_variant(base, before, points[j], changing) for j in range(k, min(k + BATCH, i + batch))]
                    power, p = condensed[changing].evaluate_batch(block)
                    dof.extend(power)
                    if p is not None:
                        pressure.extend(p)
                i += batch
                continue
            for comp, values in before.items():  # a point is the base system with the point's parameters
                want = dict(values, **{p: v for p, v in by_component.get(comp, {}).items() if p not in PLACEMENT_PARAMS})
                if model.components[comp].tunable_parameters() != want:
                    model.set_parameters(comp, want)
            if condense and changing and len(changing) < len(model.components):
                if changing not in condensed or not condensed[changing].is_current():
                    condensed[changing] = Variants(model, changing)
                run = max(1, _placement_run(points, i, changing))  # a run of moves of the same components
                power, p = condensed[changing].evaluate([_moves(base, points[k], changing) for k in range(i, i + run)])
                dof.extend(power)
                if p is not None:
                    pressure.extend(p)
                i += run
                continue
            for comp, values in by_component.items():
                placement = {p: v for p, v in values.items() if p in PLACEMENT_PARAMS}
                if placement:
                    model.set_parameters(comp, placement)
            res = model.evaluate(check=False)
            dof.append(res.power_dof)
            if res.ntf is not None:
                pressure.append(res.target_pressure()[0])
            i += 1
    finally:  # leave the model as it was: placements, the varied components' parameters, direct solves
        model.placements = base
        for c in fast:
            model.components[c].end_variants()
        for c, values in before.items():
            if model.components[c].tunable_parameters() != values:
                model.components[c].set_parameters(values)
                model.refresh([c])
            elif c in fast and model.local(c) is not data[c]:
                model.refresh([c])  # its D(ω) as the direct solve gives it, as before the points
    dof = np.array(dof) if dof else np.zeros((0, len(model.f_hz), len(model.paths), 6, len(model.spec.loads)))
    out = {"power_total": np.einsum("nfpdl->nfl", dof), "power_path": np.einsum("nfpdl->nfpl", dof),
           "power_dof": dof}  # (einsum sums these axes 6× faster than ndarray.sum)
    if pressure:
        out["target_pressure"] = np.array(pressure)
    if keep is not None:
        unknown = sorted(set(keep) - set(RESULTS))
        if unknown:
            raise ValueError(f"evaluate_points: unknown result(s) {unknown} (known: {', '.join(RESULTS)})")
        out = {k: v for k, v in out.items() if k in keep}
    return out


#: what :func:`evaluate_points` gives
RESULTS = ("power_total", "power_path", "power_dof", "target_pressure")


#: points per stacked evaluation (:meth:`orchestrator.variants.Variants.evaluate_batch`): ~10 MB of arrays per
#: point of the shipped suspension (500 lines), so a batch stays below glibc's 32 MB mmap threshold and its
#: memory is reused, not faulted in afresh: 4 points 11-12 ms each, 16 points 14-16 ms, 64 points 21-24 ms
BATCH = 4


def _batch_run(model, points, i, changing) -> int:
    """How many points from ``i`` on vary exactly the components ``changing`` in a way one stacked
    evaluation takes: the receiver fixed, a tunable varied and every tuned component
    :class:`HasBatchedVariants`; 0: none. Runs of placements alone stay with :meth:`Variants.evaluate`, one
    move at a time: stacking them measured 1.1–1.4× slower (the orientation study's 240 points)."""
    if not changing or len(changing) == len(model.components) or model.spec.receiver in changing:
        return 0
    k = i
    while k < len(points) and tuple(sorted({c for c, _ in points[k]})) == changing and all(
            p in PLACEMENT_PARAMS or isinstance(model.components[c], HasBatchedVariants) for c, p in points[k]) \
            and any(p not in PLACEMENT_PARAMS for _, p in points[k]):
        k += 1
    return k - i


def _variant(base: dict, before: dict, point: dict, changing) -> dict:
    """{component: (Placement, tunable parameters)} of ``point`` for each of ``changing``: a component tuned by
    any point gets its base tunables ``before`` with the point's on top (a point is the base system with the
    point's values, whatever an earlier point left the component at); the others none ({})."""
    moves = _moves(base, point, changing)
    tuned = {c: {} for c in changing}
    for (comp, param), v in point.items():
        if param not in PLACEMENT_PARAMS:
            tuned[comp][param] = float(v)
    return {c: (moves[c], dict(before[c], **tuned[c]) if c in before else {}) for c in changing}


def _placement_run(points, i, changing) -> int:
    """How many points from ``i`` on only move (placements, no tunables) exactly the components ``changing``."""
    k = i
    while (k < len(points) and all(p in PLACEMENT_PARAMS for _, p in points[k])
           and tuple(sorted({c for c, _ in points[k]})) == changing):
        k += 1
    return k - i


def _moves(base: dict, point: dict, changing) -> dict:
    """{component: Placement} of each of ``changing``: the base placement with the point's placement values."""
    out = {c: base[c] for c in changing}
    for (comp, param), v in point.items():
        if param in PLACEMENT_PARAMS:
            out[comp] = out[comp].with_(param, float(v), f"component {comp!r}: placement")
    return out


_WORKER_MODEL = None


def _stop(ex) -> None:
    """Stop a process pool at once: pending chunks cancelled, running ones killed (their results are lost;
    the chunks finished before are already saved)."""
    procs = list(getattr(ex, "_processes", {}).values())  # no public handle on the workers
    ex.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        p.kill()
    for p in procs:
        p.join(timeout=5)


def _init_worker(model_bytes, parent_pid):
    from fmus.workers import die_with_parent, one_blas_thread

    die_with_parent(parent_pid)  # a killed sweep leaves no workers behind
    one_blas_thread()
    complex_discard_is_an_error()
    global _WORKER_MODEL
    _WORKER_MODEL = pickle.loads(model_bytes)


def _local_chunk(points, keep=None):
    return evaluate_points(_WORKER_MODEL, points, keep=keep)


def _dask_chunk(model, points, keep=None):
    complex_discard_is_an_error()  # in the Dask worker too
    return evaluate_points(model, points, keep=keep)


def _key(model, points, chunk_size: int, keep=None) -> str:
    """The checkpoint key: a hash of everything a result depends on, by content — every component's D(ω)
    and T(ω) as evaluated (so whatever file, FMU, table or parameter produced them), the placements, the
    connections and receiver, the frequencies, the points and the chunking. A changed input, even one the
    system file only refers to, gives a new key: stale chunks are never reused and chunkings never mix."""
    h = hashlib.sha256()
    h.update(np.asarray(model.f_hz, float).tobytes())
    h.update(json.dumps([model.spec.receiver, [list(c) for c in model.spec.connections],
                         [ld.name for ld in model.spec.loads], int(chunk_size),
                         None if keep is None else sorted(keep)]).encode())
    for name in sorted(model.components):
        D, T = model.local(name)
        pl = model.placements[name]
        h.update(name.encode())
        h.update(np.ascontiguousarray(D).tobytes())
        h.update(np.ascontiguousarray(T).tobytes())
        h.update(np.asarray(pl.position, float).tobytes() + np.asarray(pl.angles_deg, float).tobytes())
    if getattr(model, "ntf", None) is not None:  # the targets' NTFs, as evaluated
        h.update(json.dumps(model.ntf.targets).encode())
        h.update(np.ascontiguousarray(model.ntf_lines()).tobytes())
    h.update(json.dumps([[[c, p, float(v)] for (c, p), v in pt.items()] for pt in points]).encode())
    return h.hexdigest()[:16]


def _checkpoint_folder(out: str, key: str, create: bool = True) -> str:
    """``OUT/.sweep/KEY`` — inside ``OUT``: a ``.sweep`` (or key folder) that is a symbolic link, or resolves
    elsewhere, is refused, so checkpoints are never written or read outside ``--out``; made with ``create``
    (the sweep makes it with its first chunk, so a study refused before one leaves nothing)."""
    root = os.path.realpath(out)
    base = os.path.join(out, ".sweep")
    folder = os.path.join(base, key)
    for p in (base, folder):
        if os.path.islink(p) or (os.path.exists(p) and not os.path.isdir(p)):
            raise InputError(f"{p}: the sweep's checkpoint folder is a link or a file, not a folder inside the "
                             "output folder: refused (remove it)")
    if create:
        os.makedirs(folder, exist_ok=True)
    if os.path.exists(folder) and not os.path.realpath(folder).startswith(root + os.sep):
        raise InputError(f"{folder}: the sweep's checkpoint folder resolves outside the output folder: refused")
    return folder


def run_points(model, points: list[dict], out: str, scheduler: str | None = None, chunk_size: int = 8,
               workers: int | None = None, progress: bool = True, keep=None) -> dict:
    """Evaluate all points in chunks; returns the stacked results (see :func:`evaluate_points`, whose
    ``keep`` chooses the results computed, checkpointed and returned)."""

    from tqdm import tqdm

    if not points:
        raise InputError("sweep: no points to evaluate")
    model.evaluate()  # fail fast (singular system, bad data) before any worker starts
    out_final, key = final_path(out), _key(model, points, chunk_size, keep)
    folder = _checkpoint_folder(out_final, key, create=False)  # kept on interrupt; made with the first chunk
    chunks = [points[i:i + chunk_size] for i in range(0, len(points), chunk_size)]
    path_of = [os.path.join(folder, f"chunk_{k:05d}.npz") for k in range(len(chunks))]
    todo = [k for k, p in enumerate(path_of) if not os.path.exists(p)]
    bar = tqdm(total=len(chunks), initial=len(chunks) - len(todo), desc="sweep", unit="chunk", disable=not progress)

    def save(k, res):
        _checkpoint_folder(out_final, key)
        with atomic_path(path_of[k]) as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, **res)
        bar.update(1)

    if todo and scheduler:
        from distributed import Client

        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, ValueError, TypeError) as exc:
            raise InputError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        try:
            remote = client.scatter(model, broadcast=True)
            futs = {client.submit(_dask_chunk, remote, chunks[k], keep, pure=False): k for k in todo}
            from distributed import as_completed as dask_completed

            for fut in dask_completed(futs):
                save(futs[fut], fut.result())
        finally:
            client.close()
    elif todo:
        n = workers if workers is not None else min(os.cpu_count() or 1, len(todo))
        if n <= 1:
            for k in todo:
                save(k, evaluate_points(model, chunks[k], keep=keep))
        else:
            import multiprocessing as mp

            blob = pickle.dumps(model)
            ex = ProcessPoolExecutor(n, mp_context=mp.get_context("spawn"), initializer=_init_worker,
                                     initargs=(blob, os.getpid()))
            try:
                futs = {ex.submit(_local_chunk, chunks[k], keep): k for k in todo}
                for fut in as_completed(futs):
                    save(futs[fut], fut.result())  # each finished chunk is on disk at once
            except BaseException:  # Ctrl-C or a failed chunk: stop now, keep the saved chunks
                _stop(ex)
                raise
            ex.shutdown()
    bar.close()
    parts = []
    for p in path_of:
        with np.load(p) as z:
            parts.append({k: z[k] for k in z.files})
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


#: units of the parameters a sweep can vary, by the last part of the name (column-name suffixes)
PARAMETER_UNITS = {"x": "m", "y": "m", "z": "m", "angle_x": "deg", "angle_y": "deg", "angle_z": "deg",
                   "G0": "Pa", "Ginf": "Pa", "G": "Pa", "bulk": "Pa", "tau": "s", "rho": "kg_per_m3",
                   "alpha": "1", "eta": "1", "loss_scale": "1", "nu": "1"}


def parameter_column(comp: str, param: str) -> str:
    """``COMPONENT.PARAM_UNIT`` (``bushing2.angle_z_deg``, ``bushing1.rubber.G0_Pa``); ``_1`` is
    dimensionless; a parameter of unknown unit (an FMU's own) keeps its bare name."""
    unit = PARAMETER_UNITS.get(param.rsplit(".", 1)[-1])
    return f"{comp}.{param}_{unit}" if unit else f"{comp}.{param}"


def write_outputs(out, model, varies, points, res) -> list[str]:
    """sweep.csv (long form), sweep.h5 and sweep.png of :func:`run_points`' results."""
    import h5py

    plt = pyplot()
    f = model.f_hz
    loads = [ld.name for ld in model.spec.loads]
    paths = path_names(model.paths)
    names = [parameter_column(c, p) for c, p, _ in varies]
    vals = np.array([[pt[(c, p)] for c, p, _ in varies] for pt in points])
    targets = list(model.ntf.targets) if "target_pressure" in res else []
    spl = spl_db(res["target_pressure"]) if targets else None  # (n_points, n_f, n_targets, n_loads)
    with atomic_path(f"{out}/sweep.csv") as tmp:
        with open(tmp, "w") as fh:
            fh.write(",".join(names + ["load", "frequency_hz", "power_total_w"] + [f"power_{p}_w" for p in paths]
                              + [f"spl_{t}_db" for t in targets]) + "\n")
            for li, load in enumerate(loads):
                for k in range(len(points)):
                    pre = ",".join(f"{v:.10g}" for v in vals[k]) + f",{load},"
                    block = np.column_stack([f, res["power_total"][k, :, li], res["power_path"][k, :, :, li]]
                                            + ([spl[k, :, :, li]] if targets else []))
                    write_block(fh, pre, block)
    with atomic_path(f"{out}/sweep.h5") as tmp:
        with h5py.File(tmp, "w") as h:
            h["frequency_hz"] = f
            h["parameter_values"] = vals
            h.attrs["parameters"] = np.array(names, dtype="S")
            h.attrs["loads"] = np.array(loads, dtype="S")
            h.attrs["paths"] = np.array(paths, dtype="S")
            for k, v in res.items():
                h[k + ("_pa" if k == "target_pressure" else "_w")] = v
            if targets:
                h.attrs["targets"] = np.array(targets, dtype="S")
                h["spl_db"] = spl
    fig, axes = plt.subplots(2, len(loads), figsize=(6.5 * len(loads), 8), squeeze=False)
    for li, load in enumerate(loads):
        ax = axes[0, li]
        import matplotlib as mpl

        lo, hi = float(vals[:, 0].min()), float(vals[:, 0].max())
        norm = mpl.colors.Normalize(lo, hi if hi > lo else lo + 1.0)
        for k in range(len(points)):  # coloured by the first varied parameter
            ax.semilogy(f, res["power_total"][k, :, li], lw=0.5, alpha=0.6, color=mpl.cm.viridis(norm(vals[k, 0])))
        fig.colorbar(mpl.cm.ScalarMappable(norm=norm, cmap="viridis"), ax=ax, label=names[0])
        ax.set_title(f"power into {model.spec.receiver}, load {load}: {len(points)} points")
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("power [W]")
        ax.grid(True, which="both", alpha=0.3)
        ax2 = axes[1, li]
        band = np.trapezoid(res["power_total"][:, :, li], f, axis=1)
        groups = {}  # one line per combination of the other varied parameters
        for k in range(len(points)):
            groups.setdefault(tuple(vals[k, 1:]), []).append(k)
        for key, ks in groups.items():
            ks = sorted(ks, key=lambda k: vals[k, 0])
            label = ", ".join(f"{n} = {v:g}" for n, v in zip(names[1:], key)) or None
            ax2.semilogy(vals[ks, 0], band[ks], "o-", ms=3, label=label)
        if len(groups) > 1:
            ax2.legend(fontsize=7)
        ax2.set_xlabel(names[0])
        ax2.set_ylabel(f"∫ P df over {f[0]:g}–{f[-1]:g} Hz [W·Hz]")
        ax2.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    save_figure(fig, f"{out}/sweep.png")
    plt.close(fig)
    return ["sweep.csv", "sweep.h5", "sweep.png"]


@all_or_nothing
def run_sweep(system: str, vary: list[str], out: str, fmu_dir: str | None = None, scheduler: str | None = None,
              workers: int | None = None, chunk_size: int = 8, progress: bool = True, strict: bool = False,
              report: bool = False) -> list[str]:
    """``uci sweep``: the full-factorial grid of the ``vary`` ranges (``COMPONENT.PARAM=START:STOP:STEP``),
    checkpointed in ``out``, ``provenance.json`` and with ``report`` ``report.html``; returns the report
    lines."""

    varies = [parse_vary(v) for v in vary]

    n = float(np.prod([float(len(v)) for _, _, v in varies]))
    check_point_budget(n, load_system(system), len(varies),  # the grid's product, before a point is made
                       " × ".join(f"--vary {c}.{p} ({len(v)} values)" for c, p, v in varies))
    model = build_system(system, progress=progress, fmu_dir=fmu_dir, strict=strict)
    try:
        check_values(model, [(c, p, (v[0], v[-1]), None) for c, p, v in varies])  # before any work
        points = grid(varies)
        prepare_output_folder(out)
        res = run_points(model, points, out, scheduler=scheduler, chunk_size=chunk_size, workers=workers,
                         progress=progress)
        files = write_outputs(out, model, varies, points, res)
        files += finish(out, report, provenance.system_inputs(model.spec))
    finally:
        model.close()
    return [f"wrote {out}/: {', '.join(files)} ({len(points)} points)"]
