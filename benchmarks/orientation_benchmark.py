"""The full orientation study (4 × 60 angles × 500 lines × 2 load cases = 240 000 coupled solves), end to
end, in-process components vs the same components through their FMUs (each in a worker process), for
both FMU kinds (pythonfmu, native C).

Also the 240 points' coupled solves in one process, with the untouched components condensed onto the
turned bushing's DOFs (the study's path) against the full 24-DOF solve of every point: target ≥ 3×, the
same results to round-off.

Target: ≤ 60 s end to end once the FMUs are built; each FMU path ≤ 2 × in-process, orientation.csv
identical to the in-process one for the pythonfmu kind (it runs the same kernels), and within the native
kind's round-off for the native one (its C sums in another order than LAPACK: ~1e-12 on the bushings' D,
whose condensation cancels a penalty term ~1e3 times larger). Prints the ratios measured in this run; results in
benchmarks/results/orientation.txt. Component reductions are taken from the disk cache (``UCI_CACHE``)
when present, as in a user's second run.

    python benchmarks/orientation_benchmark.py
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from regression import compare  # noqa: E402
from report import report  # noqa: E402  (benchmarks/, the script's own folder)

#: the system studied: the ladder body (the recorded results' system); its coupled solves are the default's
SYSTEM = "suspension_ladder"


def timed(cmd) -> float:
    t = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        sys.exit(proc.stderr)
    return time.perf_counter() - t, proc.stdout


def condensed_vs_full() -> str:
    """The 240 points of the study evaluated in this process, condensed and in full (best of 3 each)."""
    import numpy as np

    from orchestrator.model import build_system
    from orchestrator.studies import orientation
    from orchestrator.sweep import evaluate_points

    model = build_system(SYSTEM, progress=False)
    pts, _ = orientation.points(model)
    times, res = {}, {}
    for condense in (True, False, True, False, True, False):
        t = time.perf_counter()
        res[condense] = evaluate_points(model, pts, condense=condense)
        times[condense] = min(times.get(condense, np.inf), time.perf_counter() - t)
    model.close()
    rel = max(float(np.abs(res[True][k] - res[False][k]).max() / np.abs(res[False][k]).max()) for k in res[False])
    return (f"  240 points in one process: condensed {times[True]:.2f} s, full {times[False]:.2f} s: "
            f"full / condensed {times[False] / times[True]:.2f}; largest difference {rel:.1e} of the largest value")


def output_stages() -> list[str]:
    """Each output file of the study written from the same results in this process: seconds per stage."""
    from orchestrator.model import build_system
    from orchestrator.studies import orientation
    from orchestrator.sweep import evaluate_points

    model = build_system(SYSTEM, progress=False)
    pts, labels = orientation.points(model)
    res, nominal = evaluate_points(model, pts), model.evaluate()
    timings = {}
    with tempfile.TemporaryDirectory() as tmp:
        orientation.write_outputs(tmp, model, labels, res, nominal, timings=timings)
    model.close()
    return [f"  outputs of the study, written in this process: {sum(timings.values()):.2f} s — "
            + ", ".join(f"{k} {v:.2f} s" for k, v in timings.items())]


def main() -> None:
    argparse.ArgumentParser(description=__doc__).parse_args()
    uci = [sys.executable, "-m", "orchestrator.cli"]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        t_in, out_in = timed(uci + ["orientation-study", "--system", SYSTEM, "--out", str(tmp / "in"), "--no-progress"])
        lines = ["orientation study, 240 000 coupled solves (4 x 60 angles x 500 lines x 2 loads), end to end:",
                 f"  in-process components:                 {t_in:6.1f} s   ({out_in.splitlines()[1]})"]
        ref = (tmp / "in" / "orientation.csv").read_bytes()
        for kind, flag in (("pythonfmu", []), ("native", ["--native"])):
            t_build, _ = timed(uci + ["build", "--system", SYSTEM, *flag, "--out", str(tmp / kind), "--no-progress"])
            t_fmu, out_fmu = timed(uci + ["orientation-study", "--system", SYSTEM, "--fmus", str(tmp / kind), "--out", str(tmp / f"o_{kind}"),
                                          "--no-progress"])
            same = (tmp / f"o_{kind}" / "orientation.csv").read_bytes() == ref
            rel, _ = compare(tmp / f"o_{kind}" / "orientation.csv", tmp / "in" / "orientation.csv")
            lines += [f"  {kind} FMUs: build (once) {t_build:5.1f} s; study {t_fmu:6.1f} s ({out_fmu.splitlines()[1]})",
                      f"    {kind} / in-process: {t_fmu / t_in:5.2f}; orientation.csv identical: {same} "
                      f"(largest difference {rel:.1e} of a column's largest value)"]
    lines.append(condensed_vs_full())
    lines += output_stages()
    report(lines, "orientation")


if __name__ == "__main__":
    main()
