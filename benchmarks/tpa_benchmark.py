"""Cost of targets: ``uci run suspension_ladder`` (the ladder body, which has no target of its own) and the
full orientation study (240 000 coupled solves), each without and with one target on the body (a tabulated
NTF), end to end in fresh processes.

Targets: the target outputs add ≤ 20 % to ``uci run``; the orientation study with one target ≤ 1.5 × its
time without. Prints the ratios measured in this run; results in benchmarks/results/tpa.txt. The NTF is
synthetic (seeded random p/F of 1e-2 Pa/N magnitude on the body's two mounts): the cost does not depend
on its values. Component reductions come from the disk cache (``UCI_CACHE``) when present.

    python benchmarks/tpa_benchmark.py
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from orientation_benchmark import timed  # noqa: E402  (one command, timed in a fresh process)
from report import report  # noqa: E402  (benchmarks/, the script's own folder)


def main() -> None:
    argparse.ArgumentParser(description=__doc__).parse_args()
    from components.formats.ntf import write_ntf
    from components.tpa import NoiseTransferFunctions
    from orchestrator.system import load_system, resolve

    uci = [sys.executable, "-m", "orchestrator.cli"]
    spec = load_system("suspension_ladder")
    f = spec.frequencies
    rng = np.random.default_rng(0)
    H = 1e-2 * (rng.normal(size=(len(f), 1, 12)) + 1j * rng.normal(size=(len(f), 1, 12)))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        write_ntf(NoiseTransferFunctions(f, ["driver_ear"], ["mount1", "mount2"], H), tmp / "ntf.h5")
        text = Path(resolve("suspension_ladder")).read_text()
        (tmp / "with_target.toml").write_text(text.replace('model = "car_body"', f'model = "car_body"\nntf = "{tmp / "ntf.h5"}"', 1))
        timed(uci + ["run", "suspension_ladder", "--out", str(tmp / "warm"), "--no-progress"])  # fill the cache
        # a run takes a few seconds and varies by ±0.3 s from run to run here: the best of three of each
        t_run = min(timed(uci + ["run", "suspension_ladder", "--out", str(tmp / f"r0_{k}"), "--no-progress"])[0]
                    for k in range(3))
        t_run_t = min(timed(uci + ["run", str(tmp / "with_target.toml"), "--out", str(tmp / f"r1_{k}"),
                                   "--no-progress"])[0] for k in range(3))
        t_or, _ = timed(uci + ["orientation-study", "--system", "suspension_ladder", "--out", str(tmp / "o0"), "--no-progress"])
        t_or_t, _ = timed(uci + ["orientation-study", "--system", str(tmp / "with_target.toml"), "--out",
                                 str(tmp / "o1"), "--no-progress"])
    lines = ["targets (one target on the body, synthetic NTF), end to end:",
             f"  uci run suspension_ladder:     {t_run:6.1f} s; with the target {t_run_t:6.1f} s; "
             f"ratio {t_run_t / t_run:4.2f} (target ≤ 1.20)",
             f"  orientation study:             {t_or:6.1f} s; with the target {t_or_t:6.1f} s; "
             f"ratio {t_or_t / t_or:4.2f} (target ≤ 1.50)"]
    report(lines, "tpa")


if __name__ == "__main__":
    main()
