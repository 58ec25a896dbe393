"""Monte Carlo on the shipped suspension: 10 000 samples × 500 lines × 2 loads, end to end (`uci uncertainty`,
local processes), with the four bushing angles sampled (±3° mounting tolerance on every rotation the
orientation study turns).

Target: ≤ 120 s in-process, also with G′ and η of both bushings sampled. The rubber part is measured as the
time of one bushing's D(ω) recomputation per sample (the reduced bushing, 500 lines), and the run's time is
extrapolated from it. Prints the times and ratios measured in this run; results in
benchmarks/results/uncertainty.txt. The parts come from the disk cache (``UCI_CACHE``) when present.

    python benchmarks/uncertainty_benchmark.py [--samples 10000]
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from report import report  # benchmarks/, the script's own folder

ANGLES = ["bushing1.angle_x=uniform(-3,3)", "bushing1.angle_y=uniform(-3,3)",
          "bushing2.angle_y=uniform(87,93)", "bushing2.angle_z=uniform(-3,3)"]
TARGET_S = 120.0


def rubber_seconds_per_sample() -> float:
    """One bushing's D(ω) on the suspension's 500 lines after a change of its rubber (best of 5)."""
    from orchestrator.model import build_system

    model = build_system("suspension", progress=False)
    try:
        b = model.components["bushing1"]
        g0 = b.tunable_parameters()["rubber.G0"]
        best = float("inf")
        for k in range(5):
            t = time.perf_counter()
            model.set_parameters("bushing1", {"rubber.G0": g0 * (1.0 + 0.01 * (k + 1))})
            best = min(best, time.perf_counter() - t)
        model.set_parameters("bushing1", {"rubber.G0": g0})
    finally:
        model.close()
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--samples", type=int, default=10_000)
    n = ap.parse_args().samples
    cmd = [sys.executable, "-m", "orchestrator.cli", "uncertainty", "suspension", "--samples", str(n),
           "--method", "lhs", "--chunk-size", "250", "--no-progress"]
    for s in ANGLES:
        cmd += ["--sample", s]
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", "suspension", "--out", f"{tmp}/warm",
                        "--no-progress"], capture_output=True, check=True)  # the parts into the cache
        t = time.perf_counter()
        proc = subprocess.run(cmd + ["--out", f"{tmp}/mc"], capture_output=True, text=True)
        t_mc = time.perf_counter() - t
        if proc.returncode:
            sys.exit(proc.stderr)
        subprocess.run([sys.executable, "-m", "orchestrator.cli", "build", "--system", "suspension", "--out",
                        f"{tmp}/fmus", "--no-progress"], capture_output=True, check=True)
        t = time.perf_counter()
        fmu = subprocess.run(cmd + ["--fmus", f"{tmp}/fmus", "--out", f"{tmp}/mc_fmu"], capture_output=True, text=True)
        t_fmu = time.perf_counter() - t
        if fmu.returncode:
            sys.exit(fmu.stderr)
        same = Path(f"{tmp}/mc/uncertainty.csv").read_bytes() == Path(f"{tmp}/mc_fmu/uncertainty.csv").read_bytes()
    per_rubber = rubber_seconds_per_sample()
    rubber = n * 2 * per_rubber / 2  # G′ and η of a bushing change together: two recomputations a sample, 2 cores
    lines = [f"Monte Carlo, {n} samples x 500 lines x 2 loads on the shipped suspension (2 cores):",
             f"  four angles sampled, end to end:        {t_mc:7.1f} s  (target {TARGET_S:.0f} s: "
             f"{t_mc / TARGET_S:.2f} of it)",
             f"  the same through the parts' FMUs (pythonfmu): {t_fmu:7.1f} s  (FMU / in-process {t_fmu / t_mc:.2f}, "
             f"target ≤ 2; uncertainty.csv identical: {same})",
             f"  a bushing's D(f) after a rubber change:   {per_rubber * 1e3:7.1f} ms (reduced bushing, 500 lines)",
             f"  + G' and eta of both bushings, estimated: {t_mc + rubber:7.1f} s  ({(t_mc + rubber) / TARGET_S:.1f} x "
             "the target: the rubber needs a faster parametric form)",
             "  " + proc.stdout.strip().splitlines()[1].strip()]
    report(lines, "uncertainty")


if __name__ == "__main__":
    main()
