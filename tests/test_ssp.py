"""`uci export-ssp`: an SSP 1.0 archive that fmpy validates and libcosim loads and runs."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from components.parts import cross_structure as ts

LIBCOSIM_SSP = """
import json, sys, zipfile, tempfile, os
from fmpy import read_model_description
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimObserver import CosimObserver
ssp, comp, names = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
tmp = tempfile.mkdtemp()
with zipfile.ZipFile(ssp) as z:
    z.extract(f"resources/{comp}.fmu", tmp)
vr = {v.name: v.valueReference for v in read_model_description(os.path.join(tmp, "resources", comp + ".fmu")).modelVariables}
ex = CosimExecution.from_ssp_file(ssp_path=ssp, step_size=int(100e9))
obs = CosimObserver.create_last_value()
ex.add_observer(observer=obs)
idx = ex.slave_index_from_instance_name(comp)
rows = []
for _ in range(5):
    ex.step()
    rows.append(obs.last_real_values(slave_index=idx, variable_references=[vr[n] for n in names]))
print("RESULT " + json.dumps(rows), flush=True)
"""


@pytest.fixture(scope="module")
def ssp(tmp_path_factory):
    out = tmp_path_factory.mktemp("ssp") / "test-structure.ssp"
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "export-ssp", "test-structure", "--quick",
                           "--no-progress", "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return out


def test_ssd_is_valid_and_carries_the_pairing(ssp):
    from fmpy.ssp.ssd import read_ssd

    from fmus.ssp import read_pairs

    ssd = read_ssd(str(ssp), validate=True)
    assert sorted(c.name for c in ssd.system.elements) == ["frequency_sweep"] + [f"sub{k}" for k in range(1, 8)]
    assert read_pairs(ssp) == ts.connections()


def test_libcosim_runs_the_ssp_as_a_frequency_sweep(ssp):
    pytest.importorskip("libcosimpy")
    from orchestrator.registry import make_builtin

    names = ["frequency_echo", "D_re[1,1]", "D_im[2,2]", "D_re[3,9]"]
    proc = subprocess.run([sys.executable, "-c", LIBCOSIM_SSP, str(ssp), "sub2", json.dumps(names)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    rows = np.array(json.loads(next(ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT "))[7:]))
    f = rows[:, 0]
    assert np.allclose(f, 1.0 + 100.0 * np.arange(1, 6))  # DefaultExperiment starts at 1 Hz
    D, _ = make_builtin("cross_structure", {"part": "sub2", "mesh_size": 0.02}, "sub2").dynamic_stiffness(f)
    scale = np.abs(D).max()
    assert np.abs(rows[:, 1] - D[:, 0, 0].real).max() <= 1e-8 * scale
    assert np.abs(rows[:, 2] - D[:, 1, 1].imag).max() <= 1e-8 * scale
    assert np.abs(rows[:, 3] - D[:, 2, 8].real).max() <= 1e-8 * scale


def test_export_errors(tmp_path):
    from components.errors import InputError
    from fmus.ssp import export_ssp

    with pytest.raises(InputError, match="not found"):
        export_ssp({"a": str(tmp_path / "a.fmu")}, [], tmp_path / "x.ssp")
    bad = subprocess.run([sys.executable, "-m", "orchestrator.cli", "export-ssp", "nope", "--out",
                          str(tmp_path / "y.ssp")], capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "not a shipped system" in bad.stderr and "Traceback" not in bad.stderr
    assert not (tmp_path / "y.ssp").exists()
    from orchestrator.exports import export_ssp_file

    (tmp_path / "afile").write_text("")
    with pytest.raises(InputError, match="'.*afile' is a file, not a folder"):  # before any FMU is built
        export_ssp_file("suspension", str(tmp_path / "afile" / "s.ssp"))
    with pytest.raises(InputError, match="is a folder"):
        (tmp_path / "d.ssp").mkdir()
        export_ssp_file("suspension", str(tmp_path / "d.ssp"))


SYSTEM = """
name = "coarse-suspension"
receiver = "car"
connections = [["arm.eye1", "bushing1.outer"], ["bushing1.inner", "car.mount1"],
               ["arm.eye2", "bushing2.outer"], ["bushing2.inner", "car.mount2"]]
[frequencies]
start = 2.0
stop = 400.0
step = 9.0
[components.arm]
model = "link_arm"
parameters = { mesh_size = 0.02 }
[components.bushing1]
model = "bushing"
parameters = { inner_radius = 0.012, outer_radius = 0.03, length = 0.06, n_radial = 3, loss_scale = 1.2 }
[components.bushing2]
model = "bushing"
parameters = { inner_radius = 0.012, outer_radius = 0.03, length = 0.06, n_radial = 3 }
placement = { position = [0.0, 0.4, 0.0], angles_deg = [10.0, 90.0, 0.0] }
[components.car]
file = "car.npz"
ntf = "ntf.csv"
[[loads]]
name = "x"
component = "arm"
case = "x"
spectrum = "spectrum.csv"
[[loads]]
name = "y"
component = "arm"
case = "y"
scale = 2.5
"""


def test_any_system_as_ssp_runs_like_its_system_file(tmp_path):
    """A system with built-in kinds, a component file, a rotated placement, a load spectrum and a scaled load:
    exported as SSP (fmpy validates it, libcosim loads it), then run from the archive: the result of the
    system file."""
    from fmpy.ssp.ssd import read_ssd

    from components.formats import save_component
    from fmus.ssp import read_system
    from orchestrator.model import build_system
    from orchestrator.registry import make_builtin

    save_component(make_builtin("car_body", {"mesh_size": [0.05, 0.025, 0.025]}, "car"), tmp_path / "car.npz")
    (tmp_path / "spectrum.csv").write_text("frequency_hz,amplitude\n0,1\n200,2\n1000,2\n")
    from components.formats.ntf import write_ntf
    from components.tpa import NoiseTransferFunctions

    rng = np.random.default_rng(4)
    fn = np.linspace(0.0, 500.0, 11)
    write_ntf(NoiseTransferFunctions(fn, ["driver_ear"], ["mount1", "mount2"],
                                     rng.normal(size=(11, 1, 12)) + 1j * rng.normal(size=(11, 1, 12))),
              tmp_path / "ntf.csv")
    toml = tmp_path / "s.toml"
    toml.write_text(SYSTEM)
    ssp = tmp_path / "s.ssp"
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "export-ssp", str(toml), "--out", str(ssp),
                           "--no-progress"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    ssd = read_ssd(str(ssp), validate=True)
    assert sorted(c.name for c in ssd.system.elements) == ["arm", "bushing1", "bushing2", "car", "frequency_sweep"]
    s = read_system(ssp)
    assert s["receiver"] == "car" and s["placements"]["bushing2"][1] == [10.0, 90.0, 0.0]
    assert [ld[:4] for ld in s["loads"]] == [("x", "arm", "x", 1.0), ("y", "arm", "y", 2.5)]
    assert s["components"]["bushing1"][1] == {"loss_scale": 1.2}  # in the parameter set, not the FMU
    assert s["components"]["bushing2"][1] == {} and s["components"]["arm"][1] == {}
    with build_system(str(toml), progress=False) as a, build_system(str(ssp), progress=False) as b:
        ra, rb = a.evaluate(), b.evaluate()
        assert all(type(c).__name__ == "RemoteFMU" for c in b.components.values())
    assert np.array_equal(ra.f_hz, rb.f_hz)
    assert np.abs(rb.power_dof - ra.power_dof).max() <= 1e-12 * np.abs(ra.power_dof).max()
    pa, pb = ra.target_pressure()[0], rb.target_pressure()[0]  # the receiver's targets travel with the archive
    assert rb.targets == ["driver_ear"] and np.abs(pb - pa).max() <= 1e-12 * np.abs(pa).max()
    if __import__("importlib").util.find_spec("libcosimpy") is not None:
        code = ("import sys\nfrom libcosimpy.CosimExecution import CosimExecution\n"
                "ex = CosimExecution.from_ssp_file(ssp_path=sys.argv[1], step_size=int(10e9))\n"
                "ex.step()\nprint('RESULT ' + str(ex.num_slaves()))\n")  # the parts and the sweep
        out = subprocess.run([sys.executable, "-c", code, str(ssp)], capture_output=True, text=True, timeout=300)
        assert out.returncode == 0 and "RESULT 5" in out.stdout, out.stderr[-1000:]


HOSTS_SSP = r"""
import json, os, sys, types
import numpy as np
ssp, which = sys.argv[1], sys.argv[2]
out = {}
if which == "fmpy":
    from fmpy.ssp.simulation import simulate_ssp
    from fmus.ssp import read_system
    s = read_system(ssp)  # fmpy applies only a parameter set its caller passes, named <component>.<variable>
    P = types.SimpleNamespace
    pset = P(parameters=[P(name=f"{c}.{k}", value=v) for c, (_, params) in s["components"].items()
                         for k, v in params.items()])
    r = simulate_ssp(ssp, start_time=10.0, stop_time=50.0, step_size=10.0, parameter_set=pset)
    for c in ("a", "b"):
        out[c] = [r[f"{c}.frequency_echo"].tolist(), r[f"{c}.D_im[2,3]"].tolist()]
    out["sweep"] = r["frequency_sweep.frequency"].tolist()
else:
    from fmpy import read_model_description
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    import zipfile, tempfile
    ex = CosimExecution.from_ssp_file(ssp_path=ssp)  # no step size given: the archive's own
    obs = CosimObserver.create_last_value()
    ex.add_observer(observer=obs)
    tmp = tempfile.mkdtemp()
    with zipfile.ZipFile(ssp) as z:
        z.extract("resources/a.fmu", tmp)
    vr = {v.name: v.valueReference for v in read_model_description(os.path.join(tmp, "resources", "a.fmu")).modelVariables}
    rows = {c: [[], []] for c in ("a", "b")}
    for _ in range(4):
        ex.step()
        for c in rows:
            f, d = obs.last_real_values(slave_index=ex.slave_index_from_instance_name(c),
                                        variable_references=[vr["frequency_echo"], vr["D_im[2,3]"]])
            rows[c][0].append(f)
            rows[c][1].append(d)
    out = rows
print("RESULT " + json.dumps(out), flush=True)
"""


@pytest.fixture(scope="module")
def two_parts(tmp_path_factory):
    """An archive of two native parts whose FMUs keep their defaults, 'b' tuned to loss_scale = 2 by the
    archive's parameter set; and the in-process parts (a at its default, b tuned)."""
    from fmus.build import build_fmu
    from fmus.ssp import export_ssp
    from test_fmi_conformance import _part

    d = tmp_path_factory.mktemp("two")
    a, b = _part(), _part()
    fmus = {k: str(build_fmu(c, d, k, native=True)) for k, c in (("a", a), ("b", b))}
    ssp = export_ssp(fmus, [("a.a", "b.a")], d / "two.ssp", name="two", start_hz=10.0, stop_hz=2000.0,
                     parameters={"b": {"loss_scale": 2.0}}, system={"receiver": "b", "frequencies": (10.0, 2000.0, 10.0),
                                                                   "placements": {}, "loads": []})
    b.set_parameters({"loss_scale": 2.0})
    return ssp, {"a": a, "b": b}


def test_the_archive_is_standard_signal_flow_with_one_parameter_set(two_parts):
    """SSP 1.0 carries what it can: a frequency-sweep element wired to every component's frequency input,
    units defined for every connector, one parameter set named 'system' on every component with the
    tunables the system sets (the FMUs' own start values stay the defaults), the DefaultExperiment with
    its step as the OSP annotation; fmpy validates it against the schema."""
    import xml.etree.ElementTree as ET
    import zipfile

    from fmpy import read_model_description
    from fmpy.ssp.ssd import read_ssd

    from fmus.ssp import NS, PARAMETER_SET, SWEEP

    ssp, _ = two_parts
    ssd = read_ssd(str(ssp), validate=True)
    assert sorted(c.name for c in ssd.system.elements) == ["a", "b", SWEEP]
    wires = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    assert wires == {(SWEEP, "frequency", c, "frequency") for c in ("a", "b")}
    with zipfile.ZipFile(ssp) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
        z.extract("resources/b.fmu", os.path.dirname(ssp))
    sets = {el.get("name"): {p.get("name"): p[0].get("value") for p in el.iter(f"{{{NS['ssv']}}}Parameter")}
            for el in root.iter(f"{{{NS['ssd']}}}Component") if el.get("name") != SWEEP}
    names = {s.get("name") for s in root.iter(f"{{{NS['ssv']}}}ParameterSet")}
    assert names == {PARAMETER_SET}
    assert sets == {"a": {"time_is_frequency": "true"}, "b": {"time_is_frequency": "true", "loss_scale": "2.0"}}
    start = {v.name: v.start for v in read_model_description(os.path.join(os.path.dirname(ssp), "resources",
                                                                            "b.fmu")).modelVariables}
    assert float(start["loss_scale"]) == 1.0  # the FMU keeps its default; the set tunes it
    units = {u.get("name") for u in root.iter(f"{{{NS['ssc']}}}Unit")}
    used = {r.get("unit") for r in root.iter(f"{{{NS['ssc']}}}Real") if r.get("unit")}
    assert used and used <= units
    step = root.find(f".//{{{NS['osp']}}}FixedStepAlgorithm")
    assert step is not None and float(step.get("baseStepSize")) == 10.0
    exp = root.find(f"{{{NS['ssd']}}}DefaultExperiment")
    assert (float(exp.get("startTime")), float(exp.get("stopTime"))) == (10.0, 2000.0)


@pytest.mark.parametrize("host", ["fmpy", "libcosim"])
def test_ssp_hosts_run_the_archive(two_parts, host):
    """fmpy's simulate_ssp (given the archive's parameter set, the one way it takes parameters) and
    libcosim (with no step size but the archive's) run it: every component's D at the frequency it echoes
    equals the in-process part's, b at the set's loss_scale."""
    if host == "libcosim":
        pytest.importorskip("libcosimpy")
    ssp, parts = two_parts
    proc = subprocess.run([sys.executable, "-c", HOSTS_SSP, str(ssp), host], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = json.loads(next(ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT "))[7:])
    for c, part in parts.items():
        f, d = (np.array(x) for x in res[c])
        assert len(f) >= 4 and np.all(np.diff(f) == 10.0)
        want = part.dynamic_stiffness(f)[0][:, 1, 2].imag
        assert np.abs(d - want).max() <= 1e-12 * np.abs(want).max(), c
    if host == "fmpy":
        assert res["sweep"] == res["a"][0]  # the frequency signal is the frequency the parts computed


def test_the_ecos_command_line_runs_the_archive_with_its_one_parameter_set(two_parts, tmp_path):
    """``ecos simulate --parameterSet system`` on the archive: every component configured by the one set
    (b at loss_scale = 2), D at the echoed frequency as in process (ecos writes %f)."""
    import importlib.util
    import os as _os
    import shutil

    from test_fmu import _ecos_env

    env = _ecos_env()
    ssp, parts = two_parts
    folder = _os.path.join(importlib.util.find_spec("ecospy").submodule_search_locations[0], "binaries")
    for exe in ("ecos", "proxyfmu"):
        shutil.copy(_os.path.join(folder, exe), tmp_path / exe)
        _os.chmod(tmp_path / exe, 0o755)
    clean = {"PATH": "/usr/bin:/bin", "LD_LIBRARY_PATH": env["LD_LIBRARY_PATH"], "HOME": str(tmp_path)}
    proc = subprocess.run([str(tmp_path / "ecos"), "simulate", "--path", str(ssp), "--stopTime", "1200",
                           "--stepSize", "10", "--parameterSet", "system"], capture_output=True, text=True,
                          timeout=300, env=clean, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout[-1000:] + proc.stderr[-1000:]
    lines = next(tmp_path.glob("*.csv")).read_text().splitlines()
    head = [h.strip() for h in lines[0].split(", ")]
    rows = [[x.strip() for x in ln.split(", ")] for ln in lines[1:]]
    for c, part in parts.items():
        col = {h.split("::")[1].rsplit("[", 1)[0]: k for k, h in enumerate(head) if h.startswith(f"{c}::")}
        f = np.array([float(r[col["frequency_echo"]]) for r in rows])
        d = np.array([float(r[col["D_im[2,3]"]]) for r in rows])
        want = part.dynamic_stiffness(f)[0][:, 1, 2].imag
        assert f.max() >= 1000.0 and np.abs(d - want).max() <= 1e-5 * np.abs(want).max(), c


def test_the_same_system_gives_a_byte_identical_archive(two_parts, tmp_path):
    """Exported twice from the same FMUs: the same bytes (fixed time stamps and modes, as the FMUs), so an
    archive's sha256 pin survives a re-export."""
    import zipfile

    from fmus.ssp import export_ssp

    ssp, _ = two_parts
    with zipfile.ZipFile(ssp) as z:
        z.extractall(tmp_path / "x")
    fmus = {c: str(tmp_path / "x" / "resources" / f"{c}.fmu") for c in ("a", "b")}
    kw = dict(name="two", start_hz=10.0, stop_hz=2000.0, parameters={"b": {"loss_scale": 2.0}},
              system={"receiver": "b", "frequencies": (10.0, 2000.0, 10.0), "placements": {}, "loads": []})
    one = export_ssp(fmus, [("a.a", "b.a")], tmp_path / "one.ssp", **kw)
    two = export_ssp(fmus, [("a.a", "b.a")], tmp_path / "two.ssp", **kw)
    assert open(one, "rb").read() == open(two, "rb").read() == open(ssp, "rb").read()
