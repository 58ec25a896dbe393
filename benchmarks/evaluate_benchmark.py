"""One ``System.evaluate()`` of the suspension (``suspension_ladder`` by default: its lines × its loads):
with the singularity rule applied from the solve's own factorisation, without any check, with the rule by an SVD per line (the plain
way to apply it), and against the dual formulation on the same component data — LM-FBS with SVD
pseudo-inverses, u = Y f − Y Bᵀ (B Y Bᵀ)⁺ B Y f, Y the block-diagonal receptance.

    python benchmarks/evaluate_benchmark.py [--system suspension] [--repeat 20]

Prints the best time of each (ms) and the ratios measured in this run; the dual result is checked against the
primal one first (interface DOFs, relative to the largest motion).
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from orchestrator.model import build_system


def best(fn, repeat: int) -> float:
    fn()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def lm_fbs(coupling, parts) -> np.ndarray:
    """Dual assembly of the same parts: U (n_f, n, n_loads) at the global DOFs."""
    names = list(parts)
    sizes = [parts[n][0].shape[1] for n in names]
    start = np.concatenate([[0], np.cumsum(sizes)])
    nf, nb = parts[names[0]][0].shape[0], int(start[-1])
    owner = {}
    for k, n in enumerate(names):
        for j, g in enumerate(coupling.maps[n]):
            owner.setdefault(int(g), []).append(int(start[k] + j))
    rows = [(a, b) for blocks in owner.values() for a, b in zip(blocks, blocks[1:])]
    Bm = np.zeros((len(rows), nb))
    for r, (a, b) in enumerate(rows):
        Bm[r, a], Bm[r, b] = 1.0, -1.0
    Y = np.zeros((nf, nb, nb), complex)
    f = np.zeros((nf, nb, parts[names[0]][1].shape[-1]), complex)
    for k, n in enumerate(names):
        D, T = parts[n]
        sl = slice(start[k], start[k + 1])
        Y[:, sl, sl] = np.linalg.pinv(D)
        f[:, sl, :] = -T
    u0 = Y @ f
    YB = Y @ Bm.T
    lam = np.linalg.pinv(Bm @ YB) @ (Bm @ u0)
    u = u0 - YB @ lam
    first = np.array([blocks[0] for g, blocks in sorted(owner.items())])
    return u[:, first, :]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--system", default="suspension_ladder")
    p.add_argument("--repeat", type=int, default=20)
    a = p.parse_args()
    m = build_system(a.system, progress=False)
    coupling = m.coupling_now()
    parts = m.parts(coupling)
    U = coupling.solve(parts, m.f_hz)
    Ud = lm_fbs(coupling, parts)
    err = np.abs(Ud - U).max() / np.abs(U).max()
    print(f"{a.system}: {len(m.f_hz)} lines, {coupling.n} global DOFs, {U.shape[-1]} loads; "
          f"LM-FBS vs primal: {err:.1e} relative")
    t_check = best(lambda: m.evaluate(), a.repeat)
    t_none = best(lambda: m.evaluate(check=False), a.repeat)
    t_svd = best(lambda: (coupling.check_regular(*coupling.assemble(parts)[:1], m.f_hz), m.evaluate(check=False)),
                 a.repeat)
    t_dual = best(lambda: lm_fbs(coupling, parts), max(3, a.repeat // 4))
    print(f"evaluate, rule from the solve's LU  {1e3 * t_check:8.1f} ms")
    print(f"evaluate, no check                  {1e3 * t_none:8.1f} ms")
    print(f"evaluate, rule by SVD per line      {1e3 * t_svd:8.1f} ms")
    print(f"LM-FBS (pinv), the solve alone      {1e3 * t_dual:8.1f} ms")
    print(f"ratios: checked/unchecked {t_check / t_none:.2f}; SVD rule/unchecked {t_svd / t_none:.2f}; "
          f"LM-FBS/checked {t_dual / t_check:.1f}")
    m.close()


if __name__ == "__main__":
    main()
