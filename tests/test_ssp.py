"""`uci export-ssp`: an SSP 1.0 archive that fmpy validates and libcosim loads and runs."""
import json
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
    assert sorted(c.name for c in ssd.system.elements) == [f"sub{k}" for k in range(1, 8)]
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
    assert sorted(c.name for c in ssd.system.elements) == ["arm", "bushing1", "bushing2", "car"]
    s = read_system(ssp)
    assert s["receiver"] == "car" and s["placements"]["bushing2"][1] == [10.0, 90.0, 0.0]
    assert [ld[:4] for ld in s["loads"]] == [("x", "arm", "x", 1.0), ("y", "arm", "y", 2.5)]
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
                "ex.step()\nprint('RESULT ' + str(ex.num_slaves()))\n")
        out = subprocess.run([sys.executable, "-c", code, str(ssp)], capture_output=True, text=True, timeout=300)
        assert out.returncode == 0 and "RESULT 4" in out.stdout, out.stderr[-1000:]
