"""A fresh machine's first run: the shipped suspension's parts reduced into an empty cache, one after the other
and side by side (:func:`orchestrator.registry.prebuild`, one process per core), then the whole ``uci main``
into an empty cache; and the assembly of the arm's K and M (its first call in a process, as in a build:
first touching memory is a large part of its cost here). Each case in its own process, interleaved, so that
the ratios are measured in one run on this machine whose speed drifts. Target: cold ``uci main`` ≤ 60 s (the floor-panel body with its cabin is the default).
Results in benchmarks/results/cold_start.txt.

    python benchmarks/cold_start_benchmark.py
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from report import report  # noqa: E402  (benchmarks/, the script's own folder)

TARGET_S = 60.0  # the cold-main target with the floor-panel body (and its cabin) as the default body
ROOT = Path(__file__).resolve().parents[1]

BUILD = """
import sys, time
import orchestrator.registry as r
from orchestrator.system import load_system
if __name__ == "__main__":
    spec = load_system("suspension")
    parts = [(c.kind, c.parameters, n) for n, c in spec.components.items() if c.kind is not None]
    t = time.perf_counter()
    if sys.argv[1] == "side":
        r.prebuild(parts, progress=False)
    for kind, params, name in parts:
        r.make_builtin(kind, params, name)
    print(time.perf_counter() - t)
"""

ASSEMBLE = """
import time, resource
from components.parts import link_arm
from components.fe.mesh import box_union_mesh
from components.fe.solid import FEModel
from threadpoolctl import threadpool_limits
d = link_arm.DESIGNS["pressed_steel"].validate()
boxes, holes = link_arm.geometry(d)
mesh = box_union_mesh(boxes, link_arm.PARAMETERS["mesh_size"], holes=holes)
with threadpool_limits(1):
    t = time.perf_counter()
    FEModel(mesh, {"arm": link_arm.ARM_STEEL}, order=2)
    print(time.perf_counter() - t, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)
"""


def _python(code: str, *args, cache: str | None = None) -> str:
    env = dict(os.environ, UCI_CACHE=cache or "off")
    with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as fh:
        fh.write(code)
    try:
        proc = subprocess.run([sys.executable, fh.name, *args], capture_output=True, text=True, env=env, cwd=ROOT)
    finally:
        os.unlink(fh.name)
    if proc.returncode:
        sys.exit(proc.stderr)
    return proc.stdout.strip().splitlines()[-1]


def main() -> None:
    times = {"one": [], "side": []}
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(2):
            for how in ("one", "side"):
                times[how].append(float(_python(BUILD, how, cache=f"{tmp}/{how}{rep}")))
        t, rss = (float(x) for x in _python(ASSEMBLE).split())
        start = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "main", "--out", f"{tmp}/main", "--no-progress"],
                              capture_output=True, text=True, env=dict(os.environ, UCI_CACHE=f"{tmp}/main_cache"),
                              cwd=ROOT)
        cold = time.perf_counter() - start
        if proc.returncode:
            sys.exit(proc.stderr)
    one, side = min(times["one"]), min(times["side"])
    report(["A fresh machine's first run, the shipped suspension (2 cores; best of two, interleaved):",
            f"  its parts reduced into an empty cache one after the other: {one:6.1f} s; side by side, one process "
            f"per core: {side:6.1f} s ({one / side:.2f}x)",
            f"  the arm's FE model (K and M of 2 426 27-node hexahedra, first call in a process): {t:5.2f} s, "
            f"peak RSS {rss:.0f} MB",
            f"  uci main into an empty cache (reductions, FMU binaries compiled, the system and the orientation "
            f"study through the FMUs): {cold:6.1f} s (target {TARGET_S:.0f} s: {cold / TARGET_S:.2f} of it)"],
           "cold_start")


if __name__ == "__main__":
    main()
