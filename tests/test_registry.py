"""A new component kind is one module plus one registry line: it runs in a TOML system and through
``uci build --system``, and files written by version 0.1 still load and give the same numbers."""
import importlib.util
import os

import numpy as np
import pytest

from fmu_process import run_script

FIXTURES = os.path.join(os.path.dirname(__file__), "fixtures", "v0_1")

SPRING_MASS = '''"""A lumped spring-mass on one UCI: K = k I, M = m I, loss factor eta, a unit push along x."""
import numpy as np

from components.parts.base import take
from components.reduction import from_matrices

PARAMETERS = {"k": 1.0e6, "m": 2.0, "eta": 0.05}
CACHED = False


def make(parameters, name="spring_mass"):
    p = take(parameters, PARAMETERS, f"component {name!r}")
    return from_matrices(name, p["k"] * np.eye(6), p["m"] * np.eye(6), [{"name": "a", "ref_point": [0.0, 0.0, 0.0]}],
                         eta=p["eta"], loads={"push": np.eye(6)[0]})
'''

SYSTEM = """
name = "two-springs"
receiver = "s2"
connections = [["s1.a", "s2.a"]]
[frequencies]
start = 1.0
stop = 300.0
step = 1.0
[components.s1]
model = "spring_mass"
[components.s2]
model = "spring_mass"
parameters = { k = 3.0e6, m = 0.5 }
[[loads]]
name = "push"
component = "s1"
case = "push"
"""


@pytest.fixture
def spring_mass(tmp_path, monkeypatch):
    """The new kind: a module file and one registry line."""
    from components.parts import BUILTIN

    path = tmp_path / "spring_mass.py"
    path.write_text(SPRING_MASS)
    spec = importlib.util.spec_from_file_location("spring_mass", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    monkeypatch.setitem(BUILTIN, "spring_mass", module)
    return module


def test_a_new_kind_runs_in_a_system_and_as_an_fmu(spring_mass, tmp_path):
    from orchestrator.cli import main
    from orchestrator.model import build_system

    p = tmp_path / "springs.toml"
    p.write_text(SYSTEM)
    with build_system(str(p), progress=False) as s:
        res = s.evaluate()
    # closed form: two grounded oscillators in parallel, unit force on one; power into the second
    w = 2 * np.pi * res.f_hz
    d1, d2 = 1.0e6 * (1 + 0.05j) - w**2 * 2.0, 3.0e6 * (1 + 0.05j) - w**2 * 0.5
    u = 1.0 / (d1 + d2)
    P2 = 0.5 * np.real(d2 * u * np.conj(1j * w * u))
    assert np.allclose(res.power_total[:, 0], P2, rtol=1e-10)

    assert main(["run", str(p), "--out", str(tmp_path / "run"), "--no-progress"]) == 0
    assert (tmp_path / "run" / "power.csv").exists()
    assert main(["build", "--system", str(p), "--out", str(tmp_path / "fmus"), "--no-progress"]) == 0
    assert sorted(os.listdir(tmp_path / "fmus")) == ["SHA256SUMS", "s1.fmu", "s2.fmu"]
    code = ("import json, os, sys\nfrom fmus.loader import FMUComponent\nc = FMUComponent(sys.argv[1])\n"
            "D, T = c.dynamic_stiffness([10.0, 200.0], 'push')\n"
            "print('RESULT ' + json.dumps([D.real.tolist(), D.imag.tolist(), T.real.tolist()]), flush=True)\n")
    D_re, D_im, T_re = run_script(code, tmp_path / "fmus" / "s1.fmu")
    D0, T0 = spring_mass.make({}, "s1").dynamic_stiffness([10.0, 200.0], "push")
    assert np.array_equal(np.array(D_re) + 1j * np.array(D_im), D0)
    assert np.array_equal(np.array(T_re), T0.real)


def test_component_files_of_version_0_1_still_load():
    """.npz (CB-UCI block, tyre, bushing) and .h5 files written by version 0.1 give its D(ω), T(ω)."""
    from components.formats import load_component, read_component

    ref = np.load(os.path.join(FIXTURES, "reference.npz"))
    f = ref["frequency_hz"]
    for name, tol in (("cb_uci_block", 1e-12), ("tyre", 1e-12), ("bushing_coarse", 1e-9)):
        c = load_component(os.path.join(FIXTURES, f"{name}.npz"))
        D, T = c.dynamic_stiffness(f)
        assert np.abs(D - ref[f"{name}__D"]).max() <= tol * np.abs(ref[f"{name}__D"]).max(), name
        assert np.abs(T - ref[f"{name}__T"]).max() <= tol * max(np.abs(ref[f"{name}__D"]).max(), 1.0), name
    tyre = load_component(os.path.join(FIXTURES, "tyre.npz"))
    D, T = tyre.dynamic_stiffness(f, "fy")
    assert np.array_equal(D, ref["tyre_fy__D"]) and np.array_equal(T, ref["tyre_fy__T"])
    table = read_component(os.path.join(FIXTURES, "tyre_table.h5"))
    assert [i.name for i in table.interfaces] == ["rim"] and table.load_cases == ()
    D, _ = table.dynamic_stiffness(f[1:])
    assert np.abs(D - ref["tyre__D"][1:]).max() <= 1e-12 * np.abs(D).max()


def test_system_files_of_version_0_1_still_load_and_run(tmp_path):
    from orchestrator.cli import main
    from orchestrator.system import load_system

    for name in ("suspension", "rim_suspension"):
        spec = load_system(os.path.join(FIXTURES, f"{name}.toml"))
        assert spec.receiver == "car" and spec.connections
    assert main(["run", os.path.join(FIXTURES, "two_tyres.toml"), "--out", str(tmp_path / "o"), "--no-progress"]) == 0
    new = np.loadtxt(tmp_path / "o" / "power.csv", delimiter=",", skiprows=1)
    old = np.loadtxt(os.path.join(FIXTURES, "two_tyres_power.csv"), delimiter=",", skiprows=1)
    assert np.abs(new - old).max() <= 1e-12 * np.abs(old).max()
    assert sorted(os.listdir(tmp_path / "o")) == ["path_share.csv", "power.csv", "power.png", "power_dof.png",
                                                  "provenance.json", "results.h5"]


def test_missing_parts_are_reduced_side_by_side_into_the_cache(tmp_path, monkeypatch):
    """prebuild reduces the cached parts the cache lacks in worker processes (one per core, identical build
    parameters once), so the builds that follow load them; a part that cannot be built there is left to its
    own build, which reports it with the usual message; with no cache it does nothing."""
    import glob
    import time

    from components.errors import InputError
    from orchestrator import registry

    monkeypatch.setenv("UCI_CACHE", str(tmp_path / "cache"))
    parts = [("cross_structure", {"part": "sub1", "mesh_size": 0.02}, "a"),
             ("cross_structure", {"part": "sub2", "mesh_size": 0.02}, "b"),
             ("cross_structure", {"part": "sub1", "mesh_size": 0.02}, "c"),  # the same as a
             ("tyre", {}, "t")]  # not cached
    registry.prebuild(parts, progress=False)
    assert len(glob.glob(str(tmp_path / "cache" / "cross_structure-*.npz"))) == 2
    made = {n: registry.make_builtin(k, p, n) for k, p, n in parts[:2]}
    fresh = registry.make_builtin("cross_structure", {"part": "sub2", "mesh_size": 0.02}, "b")
    assert np.array_equal(made["b"].dynamic_stiffness([50.0])[0], fresh.dynamic_stiffness([50.0])[0])
    bad = [("cross_structure", {"part": "sub3", "mesh_size": 0.02, "e_rel": -1.0}, "x"),
           ("cross_structure", {"part": "sub4", "mesh_size": 0.02, "e_rel": -1.0}, "y")]
    registry.prebuild(bad, progress=False)  # the workers fail: nothing cached, no error here …
    with pytest.raises(InputError, match="component 'x'"):  # … the build where it is asked for reports it
        registry.make_builtin(*bad[0][:2], "x")
    monkeypatch.setenv("UCI_CACHE", "off")
    t = time.perf_counter()
    registry.prebuild([("cross_structure", {"part": "sub5", "mesh_size": 0.02}, "z")] * 2, progress=False)
    assert time.perf_counter() - t < 0.5


def test_the_first_process_to_cache_a_part_wins_and_every_process_uses_its_copy(tmp_path):
    """Two processes that reduce the same part at once (a worker's one BLAS thread against two in process can
    change the last digits): the second finds the entry written and returns the first's copy, so a run never
    mixes them; a damaged entry is replaced."""
    import os

    from components.formats import load_component
    from components.reduction import from_matrices
    from orchestrator.cache import publish

    K = np.diag([2e6, 3e6, 4e6, 5e6, 6e6, 7e6, 1e6, 1e6]) - 1e5 * (np.eye(8, k=1) + np.eye(8, k=-1))
    M = np.diag(np.linspace(1.0, 2.0, 8))
    one, other = (from_matrices("p", K * s, M, [{"name": "a", "ref_point": [0, 0, 0]}], eta=0.01) for s in (1.0, 1.0 + 1e-15))
    path = str(tmp_path / "part.npz")
    first = publish(one, path)
    second = publish(other, path)
    assert first is one and np.array_equal(second.S_bb, one.S_bb) and not np.array_equal(other.S_bb, one.S_bb)
    assert os.listdir(tmp_path) == ["part.npz"]  # no temporary file left
    (tmp_path / "part.npz").write_bytes(b"damaged")
    assert publish(other, path) is other and np.array_equal(load_component(path).S_bb, other.S_bb)


def test_jobs_on_processes_keep_their_order_and_their_errors():
    """run_jobs: the results in job order whichever finishes first; a failing job's error is raised as it
    was (errors="raise") or kept in its place (errors="keep")."""
    import math

    from orchestrator.pool import run_jobs

    assert run_jobs(math.sqrt, [(9.0,), (4.0,), (1.0,)], "jobs", progress=False) == [3.0, 2.0, 1.0]
    with pytest.raises(ValueError, match="math domain error"):
        run_jobs(math.sqrt, [(4.0,), (-1.0,)], "jobs", progress=False)
    kept = run_jobs(math.sqrt, [(-1.0,), (4.0,)], "jobs", progress=False, errors="keep")
    assert isinstance(kept[0], ValueError) and kept[1] == 2.0
