"""Bushing sweep speed: 500 frequency lines of the exact 12 × 12 D(ω), and the mesh it needs.

Prints, measured in this run: assembly time, time for 500 lines (1–500 Hz) at the default mesh
and at finer ones, and the change of the four terms against the finest mesh, so that speed and
accuracy are read together. Results: benchmarks/results/bushing.txt.

    python benchmarks/bushing_benchmark.py
"""
from __future__ import annotations

import time

import numpy as np

from components.parts.bushing import TERMS, Bushing
from components.fe.rubber import default_rubber
from report import report  # benchmarks/, the script's own folder

A, B, L = 0.012, 0.03, 0.06  # a typical suspension bushing: Ø24/Ø60 mm, 60 mm long
F = np.arange(1.0, 501.0)


def main() -> None:
    lines = [f"bushing a={A} m, b={B} m, L={L} m, default rubber (fractional Zener, ν=0.4995); 500 lines 1–500 Hz"]
    res = {}
    for nr in (3, 6, 12, 24):
        t0 = time.perf_counter()
        bush = Bushing(A, B, L, default_rubber(), n_radial=nr)
        t1 = time.perf_counter()
        D, _ = bush.dynamic_stiffness(F)
        t2 = time.perf_counter()
        res[nr] = (bush.ndof, t1 - t0, t2 - t1, D)
    Dref = res[24][3]
    lines.append(f"{'n_radial':>8} {'DOFs':>7} {'assembly s':>11} {'500 lines s':>12} {'ms/line':>8}   "
                 "max |ΔD/D| vs n_radial=24 (axial radial torsion conical)")
    for nr, (ndof, ta, ts, D) in res.items():
        errs = [np.max(np.abs(D[:, i, j] / Dref[:, i, j] - 1)) for i, j in TERMS.values()]
        lines.append(f"{nr:>8} {ndof:>7} {ta:>11.2f} {ts:>12.2f} {1e3 * ts / len(F):>8.2f}   "
                     + " ".join(f"{e:.1e}" for e in errs))
    report(lines, "bushing")


if __name__ == "__main__":
    main()
