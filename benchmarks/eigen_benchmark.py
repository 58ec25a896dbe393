"""Fixed-interface modes (the eigen stage of a CB-UCI reduction): block shift-invert Lanczos with the inertia
count (``eigensolver="block"``, the default) against ARPACK one vector per solve (``"arpack"``, the earlier
path), on the link arm, the car body and the test structure's cross at two or more mesh sizes each.

Each case runs in its own process (so its peak memory is its own): meshing and FE assembly (not timed),
then what ``craig_bampton`` does for the modes below the part's limit: the Cholesky factorisation of K_ΛΛ
and the eigensolve (for the block method with the LDLᵀ factorisation of K_ΛΛ − λ_max M_ΛΛ that counts
the modes). Prints per case the inner DOFs, the modes, both times, their ratio, both processes' peak resident
memory and the largest difference of the frequencies; results in benchmarks/results/eigen.txt.

    python benchmarks/eigen_benchmark.py [--quick]
"""
from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from report import report  # noqa: E402  (benchmarks/, the script's own folder)

#: (part, mesh size, mode limit [Hz]); the shipped parts at their own limits, the cross at 16 × 1 kHz
CASES = [("arm", 0.016, 4000.0), ("arm", 0.012, 4000.0), ("arm", 0.009, 4000.0),
         ("car", (0.06, 0.03, 0.03), 2000.0), ("car", (0.04, 0.02, 0.02), 2000.0),
         ("cross", (0.01, 0.01, 0.02), 16000.0), ("cross", (0.005, 0.005, 0.01), 16000.0)]
QUICK = [CASES[0], CASES[3]]


def substructure(part: str, h):
    if part == "arm":
        from components.parts import link_arm

        return link_arm.build(link_arm.design(), h=h)
    if part == "car":
        from components.parts import car_body

        d = car_body.design("ladder")
        return car_body.build(h=tuple(h), d=d, loss_factor=0.04)
    from components.parts import cross_structure

    return cross_structure.build(h=tuple(h), e_rel=1e-4).substructures["sub3"]


def inner(sub):
    """K_ΛΛ, M_ΛΛ: every interface DOF clamped, as craig_bampton does."""
    import numpy as np

    from components.fe.solid import FEModel

    free = sub.free_dofs()
    pos = -np.ones(sub.model.ndof, int)
    pos[free] = np.arange(free.size)
    s_idx = np.concatenate([pos[FEModel.dofs_of(i.nodes)] for i in sub.interfaces])
    i_idx = np.setdiff1d(np.arange(free.size), s_idx)
    K = sub.model.K[free][:, free].tocsr()
    M = sub.model.M[free][:, free].tocsr()
    return K[i_idx][:, i_idx].tocsr(), M[i_idx][:, i_idx].tocsr()


def one(part: str, h, limit: float, method: str) -> dict:
    import numpy as np

    from components.fe.eigen import lowest_modes
    from components.fe.solvers import factorize

    K, M = inner(substructure(part, h))
    lam = (2 * np.pi * limit) ** 2
    t = time.perf_counter()
    fac = factorize(K, "spd")  # as craig_bampton; the block method also counts the modes below the limit
    w2, _ = lowest_modes(K, M, fac, lam_max=lam, method=method)
    seconds = time.perf_counter() - t
    fac.close()
    return {"n": K.shape[0], "seconds": seconds, "f_hz": (np.sqrt(np.maximum(w2, 0)) / (2 * np.pi)).tolist(),
            "maxrss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="one arm and one body mesh only")
    p.add_argument("--case", help=argparse.SUPPRESS)  # part:h:limit:method, run in a child process
    a = p.parse_args()
    if a.case:
        part, h, limit, method = json.loads(a.case)
        print(json.dumps(one(part, h, limit, method)))
        return
    lines = ["fixed-interface modes below the part's limit: block Lanczos + inertia count vs ARPACK "
             "(factorisation of K_ΛΛ and eigensolve; meshing and assembly excluded)",
             f"{'part':6} {'h [m]':>20} {'inner DOFs':>10} {'modes':>5} {'ARPACK [s]':>10} {'block [s]':>9} "
             f"{'ratio':>6} {'RSS ARPACK/block [MB]':>22} {'max |Δf|/f':>10}"]
    for part, h, limit in (QUICK if a.quick else CASES):
        got = {}
        for method in ("arpack", "block"):
            out = subprocess.run([sys.executable, __file__, "--case", json.dumps([part, h, limit, method])],
                                 capture_output=True, text=True)
            if out.returncode != 0:
                sys.exit(out.stderr)
            got[method] = json.loads(out.stdout.strip().splitlines()[-1])
        fa, fb = got["arpack"]["f_hz"], got["block"]["f_hz"]
        diff = (max(abs(x - y) / y for x, y in zip(fa, fb)) if len(fa) == len(fb) else float("nan"))
        lines.append(f"{part:6} {str(h):>20} {got['block']['n']:>10} {len(fb):>5} {got['arpack']['seconds']:>10.2f} "
                     f"{got['block']['seconds']:>9.2f} {got['arpack']['seconds'] / got['block']['seconds']:>6.2f} "
                     f"{got['arpack']['maxrss_mb']:>10.0f} / {got['block']['maxrss_mb']:<9.0f} {diff:>10.1e}")
        print(lines[-1], flush=True)
    report(lines, "eigen")


if __name__ == "__main__":
    main()
