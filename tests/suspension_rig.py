"""The coarse suspension every test_suspension*.py file runs on: the system file, the model built once per
module, a fresh copy of it per test, and its nominal result."""
import os
import sys
import time

import numpy as np
import pytest

COARSE = """
name = "coarse-suspension"
receiver = "car"
connections = [["arm.eye1", "bushing1.outer"], ["bushing1.inner", "car.mount1"],
               ["arm.eye2", "bushing2.outer"], ["bushing2.inner", "car.mount2"]]
[frequencies]
start = {start}
stop = 500.0
step = 7.0
[components.arm]
model = "link_arm"
parameters = {{ mesh_size = 0.02 }}
[components.bushing1]
model = "bushing"
parameters = {{ inner_radius = 0.012, outer_radius = 0.022, length = 0.06, n_radial = 3 }}
[components.bushing2]
model = "bushing"
parameters = {{ inner_radius = 0.012, outer_radius = 0.022, length = 0.06, n_radial = 3 }}
placement = {{ position = [0.0, 0.4, 0.0], angles_deg = [0.0, 90.0, 0.0] }}
[components.car]
model = "car_body"
parameters = {{ mesh_size = [0.05, 0.025, 0.025] }}
[[loads]]
name = "x"
component = "arm"
case = "x"
[[loads]]
name = "y"
component = "arm"
case = "y"
"""


@pytest.fixture(scope="module")
def system_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("system")  # parts come from the session's cache (conftest), subprocesses too
    p = d / "coarse.toml"
    p.write_text(COARSE.format(start=1.0))
    return p


@pytest.fixture(scope="module")
def base_model(system_file):
    from orchestrator.model import build_system

    m = build_system(str(system_file), progress=False)
    yield m
    m.close()


@pytest.fixture
def model(base_model):
    """A fresh copy of the coarse suspension for each test (1 ms): a test that tunes or turns it changes
    nothing another test sees."""
    import copy

    return copy.deepcopy(base_model)


@pytest.fixture(scope="module")
def nominal(base_model):
    return base_model.evaluate()


def _rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def _children(pid: int) -> list[int]:
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as fh:
                    fields = fh.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z":
                out.append(int(d))
    return out


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _slow_chunks(tmp_path, seconds: float) -> dict:
    """Environment for a ``uci sweep`` subprocess whose every chunk takes at least ``seconds`` (a
    ``sitecustomize`` on PYTHONPATH wraps the chunk evaluation in the parent and in every spawned
    worker), so a fault can be injected at a chosen point whatever the machine's speed."""
    site = tmp_path / "slow_site"
    site.mkdir(exist_ok=True)
    (site / "sitecustomize.py").write_text(
        "import time\n"
        "import orchestrator.sweep as s\n"
        "_evaluate = s.evaluate_points\n"
        f"def _slow(model, points, **kw):\n    time.sleep({seconds!r})\n    return _evaluate(model, points, **kw)\n"
        "s.evaluate_points = _slow\n")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(site)] + [p for p in [env.get("PYTHONPATH")] if p])
    return env


def _sweep_cmd(system_file, out, vary="bushing2.angle_z=0:95:5"):
    return [sys.executable, "-m", "orchestrator.cli", "sweep", str(system_file), "--vary", vary, "--workers", "2",
            "--chunk-size", "1", "--no-progress", "--out", str(out)]


def _wait_for_chunks(out, n: int, proc, timeout: float = 120.0) -> None:
    import time

    deadline = time.time() + timeout
    while len(list(out.rglob("chunk_*.npz"))) < n or (n == 0 and not _children(proc.pid)):
        assert time.time() < deadline and proc.poll() is None, "the sweep did not reach the fault point"
        time.sleep(0.05)
