"""Monte Carlo on the suspension (its ladder-body variant, suspension_ladder): 10 000 samples × 500 lines × 2 loads,
end to end (`uci uncertainty`,
local processes, Latin hypercube), with the four bushing angles the orientation study turns sampled (±3°
mounting tolerance) and the rubber of both bushings: G0 ±15 % (its static modulus) and the loss factor
(``loss_scale``) ±20 %, the batch variation of the issue — eight parameters.

Target: ≤ 30 s in-process; through the parts' native FMUs ≤ 1.5 × that. In process the samples are evaluated
as stacked batches (:meth:`orchestrator.variants.Variants.evaluate_batch`); the per-sample cost is also
measured one sample at a time (the previous path, ``batched=False``) and against its floor, the stacked
condensed solve alone (24 DOFs × 500 lines per sample), each on one core in this process. Every rubber
change makes a bushing FMU
give its D on every line again; with ``rubber_variants`` (which the sweep switches on) it does so from
per-line spectra cached in the FMU. The native FMUs run all the samples; the pythonfmu FMUs, whose every
line costs a call into Python, a twentieth of them, compared per sample with the same count in-process.
The angles alone are also run both ways (pythonfmu, same samples), whose uncertainty.csv must be
identical. Prints the times and ratios measured in this run; results in benchmarks/results/uncertainty.txt.
The parts come from the disk cache (``UCI_CACHE``) when present.

    python benchmarks/uncertainty_benchmark.py [--samples 10000]
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from regression import compare  # noqa: E402
from report import report  # noqa: E402  (benchmarks/, the script's own folder)

ANGLES = ["bushing1.angle_x=uniform(-3,3)", "bushing1.angle_y=uniform(-3,3)",
          "bushing2.angle_y=uniform(87,93)", "bushing2.angle_z=uniform(-3,3)"]
RUBBER = [f"bushing{k}.{p}" for k in (1, 2) for p in ("rubber.G0=uniform(425000,575000)", "loss_scale=uniform(0.8,1.2)")]
TARGET_S = 30.0


def _per_sample(n: int = 200) -> tuple[float, float, float]:
    """ms per sample on one core: batched, one at a time, and the stacked solve alone."""
    from threadpoolctl import threadpool_limits

    from orchestrator.model import build_system
    from orchestrator.studies.uncertainty import draw, parse_sample
    from orchestrator.sweep import BATCH, evaluate_points

    specs = [parse_sample(s) for s in ANGLES + RUBBER]
    values = draw([d for _, _, d, _ in specs], n, "lhs", 1)
    pts = [dict(zip([(c, p) for c, p, _, _ in specs], row)) for row in values.tolist()]
    model = build_system("suspension_ladder", progress=False)
    keep = ("power_total",)
    with threadpool_limits(1):
        evaluate_points(model, pts[:8], keep=keep)
        t = time.perf_counter()
        evaluate_points(model, pts, keep=keep)
        batched = (time.perf_counter() - t) / n
        t = time.perf_counter()
        evaluate_points(model, pts, keep=keep, batched=False)
        single = (time.perf_counter() - t) / n
        from orchestrator.variants import Variants

        cond = Variants(model, ["bushing1", "bushing2"]).condensed
        rng = np.random.default_rng(0)
        A = cond.S + 1e3 * (rng.normal(size=(BATCH,) + cond.S.shape) + 1j * rng.normal(size=(BATCH,) + cond.S.shape))
        b = np.broadcast_to(cond.s, (BATCH,) + cond.s.shape)
        t = time.perf_counter()
        for _ in range(n // BATCH):
            np.linalg.solve(A + 0, b)
        floor = (time.perf_counter() - t) / (n // BATCH * BATCH)
    model.close()
    return 1e3 * batched, 1e3 * single, 1e3 * floor


def _run(args, out, fmus=None) -> tuple[float, str]:
    cmd = [sys.executable, "-m", "orchestrator.cli", "uncertainty", "suspension_ladder", *args, "--method", "lhs",
           "--chunk-size", "250", "--no-progress", "--out", out] + (["--fmus", fmus] if fmus else [])
    t = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode:
        sys.exit(proc.stderr)
    return time.perf_counter() - t, proc.stdout


def _spec(n, params):
    return ["--samples", str(n)] + [x for s in params for x in ("--sample", s)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--samples", type=int, default=10_000)
    n = ap.parse_args().samples
    n_fmu = max(n // 20, 10)
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", "suspension_ladder", "--out", f"{tmp}/warm",
                        "--no-progress"], capture_output=True, check=True)  # the parts into the cache
        for kind, flag in (("fmus", []), ("native", ["--native"])):
            subprocess.run([sys.executable, "-m", "orchestrator.cli", "build", "--system", "suspension_ladder", *flag,
                            "--out", f"{tmp}/{kind}", "--no-progress"], capture_output=True, check=True)
        t_all, out_all = _run(_spec(n, ANGLES + RUBBER), f"{tmp}/all")
        t_all_native, _ = _run(_spec(n, ANGLES + RUBBER), f"{tmp}/all_native", f"{tmp}/native")
        rel, col = compare(Path(f"{tmp}/all_native/uncertainty.csv"), Path(f"{tmp}/all/uncertainty.csv"))
        t_all_fmu, _ = _run(_spec(n_fmu, ANGLES + RUBBER), f"{tmp}/all_fmu", f"{tmp}/fmus")
        t_small, _ = _run(_spec(n_fmu, ANGLES + RUBBER), f"{tmp}/all_small")
        t_ang, _ = _run(_spec(n, ANGLES), f"{tmp}/ang")
        t_ang_fmu, _ = _run(_spec(n, ANGLES), f"{tmp}/ang_fmu", f"{tmp}/fmus")
        same = Path(f"{tmp}/ang/uncertainty.csv").read_bytes() == Path(f"{tmp}/ang_fmu/uncertainty.csv").read_bytes()
    batched, single, floor = _per_sample()
    lines = [f"Monte Carlo on suspension_ladder, 500 lines x 2 loads, Latin hypercube, 2 cores:",
             f"  {n} samples of eight parameters (four angles; G0 and eta of both bushings), end to end: "
             f"{t_all:7.1f} s  (target {TARGET_S:.0f} s: {t_all / TARGET_S:.2f} of it)",
             f"  per sample on one core: {batched:.1f} ms batched, {single:.1f} ms one at a time "
             f"(batched {single / batched:.2f}x faster); the stacked condensed solve alone {floor:.1f} ms "
             f"({floor / batched:.0%} of a batched sample)",
             f"  the same through the parts' native FMUs: {t_all_native:7.1f} s: FMU / in-process "
             f"{t_all_native / t_all:.2f} (target <= 1.5); uncertainty.csv within {rel:.1e} of a column's largest value",
             f"  {n_fmu} samples of the same, in-process {t_small:6.1f} s, through the parts' pythonfmu FMUs "
             f"{t_all_fmu:6.1f} s: FMU / in-process {t_all_fmu / t_small:.1f}",
             f"  {n} samples of the four angles only: in-process {t_ang:6.1f} s, through FMUs {t_ang_fmu:6.1f} s: "
             f"FMU / in-process {t_ang_fmu / t_ang:.2f}; uncertainty.csv identical: {same}",
             "  " + out_all.strip().splitlines()[1].strip()]
    report(lines, "uncertainty")


if __name__ == "__main__":
    main()
