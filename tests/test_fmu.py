"""Component FMUs of both kinds (pythonfmu, native C): build → validate → load → D equals the in-process
component; reuse in one process; a fresh environment with fmpy and numpy only; metadata; third-party hosts;
bad input."""
import json
import os
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from components import checks
from components.contract import interface_metadata
from components.errors import InputError
from components.formats import load_component, save_component
from components.reduction import craig_bampton, from_matrices
from fmus.build import build_fmu, fmu_identifier
from fmus.loader import FMUComponent

from fmu_process import run_script

F = np.linspace(1.0, 1000.0, 37)
KINDS = ("python", "native")
TOL = {"python": 0.0, "native": 1e-12}  # pythonfmu runs the in-process kernels; C follows them to round-off


@pytest.fixture(scope="module")
def block(structure):
    return craig_bampton(structure.substructures["sub2"], "uci", modes=10)


@pytest.fixture(scope="module", params=KINDS)
def kind(request):
    return request.param


@pytest.fixture(scope="module")
def fmus(block, tmp_path_factory):
    d = tmp_path_factory.mktemp("fmu")
    return {k: build_fmu(block, d / k, "block2", native=k == "native") for k in KINDS}


LOADER_SCRIPT = """
import json, os, sys
import numpy as np
from fmus.loader import FMUComponent
f = np.array(json.loads(sys.argv[2]))
c = FMUComponent(sys.argv[1])
second = FMUComponent(sys.argv[1], "second")  # a second instance of the same FMU in one process
D, T = c.dynamic_stiffness(f)
D2, _ = second.dynamic_stiffness(f[::-1])
c.close(); second.close()
again = FMUComponent(sys.argv[1], "again")  # and again after freeing both
D3, _ = again.dynamic_stiffness(f)
again.close()
out = dict(interfaces=[[i.name, i.ref_point.tolist(), i.axes.tolist()] for i in c.interfaces],
           same=bool(np.array_equal(D2[::-1], D) and np.array_equal(D3, D)), valid=c.valid_hz,
           D_re=D.real.tolist(), D_im=D.imag.tolist(), T_re=T.real.tolist(), T_im=T.imag.tolist())
print("RESULT " + json.dumps(out), flush=True)
"""


VALGRIND_SCRIPT = """
import sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
for path in sys.argv[1:]:
    d = extract(path)
    md = read_model_description(d)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="x")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    s.setReal([vr["frequency"]], [120.0])
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.0)
    print("RESULT", s.getReal([vr["D_re[1,1]"]])[0], flush=True)
    s.terminate()
    s.freeInstance()
"""


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind not installed")
def test_fmu_binaries_have_no_memory_errors(fmus, tmp_path):
    """A host instantiates, uses and frees an FMU of each kind, then exits normally, under valgrind's
    memcheck: no invalid read, write or free inside the FMUs' binaries, at run time or in their library
    destructors at exit. (pythonfmu's own export library fails this on every exit: its static interpreter
    state is released twice, a heap corruption that aborts a host only now and then;
    docs/component-contract.md.)"""
    import re

    from fmus.build import export_library

    if export_library() is None:
        pytest.skip("no C++ compiler here: the pythonfmu FMU carries pythonfmu's own (faulty) binary")
    proc = subprocess.run(["valgrind", "--error-limit=no", "--num-callers=20", sys.executable, "-c", VALGRIND_SCRIPT,
                           *(str(fmus[k]) for k in KINDS)], capture_output=True, text=True, timeout=600,
                          env={**os.environ, "PYTHONMALLOC": "malloc"}, cwd=tmp_path)
    assert proc.returncode == 0 and proc.stdout.count("RESULT") == len(KINDS), proc.stderr[-2000:]
    reports = re.split(r"\n==\d+== \n", proc.stderr)
    ours = [r for r in reports if re.search(r"Invalid (read|write|free)|Mismatched free|free'd", r)
            and "binaries/linux64" in r]
    assert not ours, ours[0][-3000:]


def _complex(res, key):
    return np.array(res[f"{key}_re"]) + 1j * np.array(res[f"{key}_im"])


def test_fmu_validates_and_matches_in_process(block, fmus, kind):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmus[kind])) == []
    res = run_script(LOADER_SCRIPT, fmus[kind], json.dumps(F.tolist()))
    assert res["same"]  # three instances in one process, the second while the first lives
    assert [i[0] for i in res["interfaces"]] == ["cross", "connector"]
    for (name, ref, axes), i in zip(res["interfaces"], block.interfaces):
        assert np.allclose(ref, i.ref_point) and np.allclose(axes, i.axes)
    assert res["valid"] == [0.0, pytest.approx(block.valid_hz)]
    D0, T0 = block.dynamic_stiffness(F)
    assert np.abs(_complex(res, "D") - D0).max() <= TOL[kind] * np.abs(D0).max()
    assert np.abs(_complex(res, "T") - T0).max() <= TOL[kind] * max(np.abs(T0).max(), 1e-300)
    checks.reciprocity(_complex(res, "D")).require()
    checks.passivity(_complex(res, "D")).require()


REUSE_SCRIPT = """
import json, sys
import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu
paths = json.loads(sys.argv[1])
dirs = {p: extract(p) for p in paths}
seen = {}
for rnd in range(5):
    for p in paths:
        assert validate_fmu(p) == [], p
        md = read_model_description(p)
        vr = {v.name: v.valueReference for v in md.modelVariables}
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=dirs[p], modelIdentifier=md.coSimulation.modelIdentifier,
                        instanceName=f"i{rnd}")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.setReal([vr["frequency"]], [150.0])
        d = fmu.getReal([vr["D_re[1,1]"], vr["D_im[2,2]"], vr["frequency_echo"]])
        assert seen.setdefault(p, d) == d, (p, d)
        fmu.terminate()
        fmu.freeInstance()
print("RESULT " + json.dumps(seen), flush=True)
sys.exit(0)  # a normal interpreter exit: the FMUs must not crash the teardown
"""


@pytest.fixture(scope="module")
def mixed(fmus, tmp_path_factory):
    """Three different FMUs of each kind: the block, a tyre, a bushing."""
    from components.parts import bushing, tyre

    d = tmp_path_factory.mktemp("mixed")
    b = bushing.make({"inner_radius": 0.012, "outer_radius": 0.03, "length": 0.06, "n_radial": 2}, "bush")
    out = {k: [str(fmus[k])] for k in KINDS}
    for k in KINDS:
        for c in (tyre.make({}, "tyre"), b):
            out[k].append(str(build_fmu(c, d / k, c.name, native=k == "native")))
    return out


@pytest.fixture(scope="module")
def reuse_here(mixed):
    """The reuse script's numbers in this environment."""
    return run_script(REUSE_SCRIPT, json.dumps(mixed["python"] + mixed["native"]))


def test_fmus_are_reusable_in_one_process(reuse_here):
    """validate → load → use → free, five rounds over three FMUs of each kind in one process, then a normal
    exit: no failed instantiation, the same numbers every round, no crash (run_script fails on any of
    them; the fresh-environment test below runs the same script once more)."""
    assert len(reuse_here) == 6


@pytest.fixture(scope="session")
def bare_python(tmp_path_factory):
    """A fresh virtual environment with fmpy and numpy only: no scipy, no pythonfmu, not this project."""
    venv = tmp_path_factory.mktemp("venv")
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    py = str(venv / "bin" / "python")
    proc = subprocess.run([py, "-m", "pip", "install", "--quiet", "fmpy", "numpy"], capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    missing = subprocess.run([py, "-c", "import scipy"], capture_output=True).returncode
    assert missing != 0
    return py


def test_fmus_run_where_this_project_is_not_installed(mixed, bare_python, reuse_here, tmp_path):
    """Both kinds in a fresh environment with fmpy + numpy only, reused in one process, give the numbers
    they give here."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    proc = subprocess.run([bare_python, "-c", REUSE_SCRIPT, json.dumps(mixed["python"] + mixed["native"])],
                          capture_output=True, text=True, timeout=600, cwd=tmp_path, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    there = json.loads(next(ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT "))[7:])
    assert there == reuse_here


def _simulate(fmu, **kw):
    """fmpy's own master, in a fresh process."""
    code = ("import json, sys, fmpy; kw = json.loads(sys.argv[2]); r = fmpy.simulate_fmu(sys.argv[1], **kw); "
            "print('RESULT ' + json.dumps({n: r[n].tolist() for n in r.dtype.names}), flush=True)")
    return {k: np.array(v) for k, v in run_script(code, fmu, json.dumps(kw)).items()}


def test_time_as_frequency_gives_the_same_sweep(block, fmus, kind):
    res = _simulate(fmus[kind], start_time=10.0, stop_time=200.0, output_interval=10.0,
                    start_values={"time_is_frequency": True},
                    output=["frequency_echo", "D_re[1,1]", "D_im[3,9]", "D_re[4,10]"])
    assert np.allclose(res["frequency_echo"], res["time"])
    D, _ = block.dynamic_stiffness(res["time"])
    for name, (i, j, part) in {"D_re[1,1]": (0, 0, "real"), "D_im[3,9]": (2, 8, "imag"),
                               "D_re[4,10]": (3, 9, "real")}.items():
        ref = getattr(D[:, i, j], part)
        assert np.abs(res[name] - ref).max() <= 1e-12 * np.abs(D[:, i, j]).max()


def test_signal_interface_force_is_D_u_plus_T(block, fmus, kind):
    n = block.n_dofs
    rng = np.random.default_rng(3)
    u = rng.normal(size=n) * 1e-6 + 1j * rng.normal(size=n) * 1e-6
    start = {"frequency": 250.0, "time_is_frequency": False}  # the frequency driven as an input, not the time
    start.update({f"u_re[{i + 1}]": u[i].real for i in range(n)})
    start.update({f"u_im[{i + 1}]": u[i].imag for i in range(n)})
    out = [f"F_{p}[{i + 1}]" for p in ("re", "im") for i in range(n)]
    res = _simulate(fmus[kind], start_time=0.0, stop_time=1.0, output_interval=1.0, start_values=start, output=out)
    F_ = np.array([res[f"F_re[{i + 1}]"][-1] for i in range(n)]) + 1j * np.array(
        [res[f"F_im[{i + 1}]"][-1] for i in range(n)])
    D, T = block.dynamic_stiffness([250.0])
    assert np.allclose(F_, D[0] @ u + T[0], rtol=1e-12, atol=1e-12 * np.abs(D[0] @ u).max())


def test_metadata_a_tool_can_read(fmus, kind):
    """Units defined and used, a description on every variable, the conventions and the declared frequency
    range in the model description; the capability flags say the FMU can be instantiated again."""
    from fmpy import read_model_description

    md = read_model_description(str(fmus[kind]))
    units = {u.name for u in md.unitDefinitions}
    assert {"Hz", "N/m", "N/rad", "N.m/m", "N.m/rad", "N", "N.m", "m", "rad"} <= units
    by = {v.name: v for v in md.modelVariables}
    assert all(v.description for v in md.modelVariables)
    assert (by["D_re[1,1]"].unit, by["D_re[1,4]"].unit, by["D_re[4,1]"].unit, by["D_re[4,4]"].unit) == (
        "N/m", "N/rad", "N.m/m", "N.m/rad")
    assert (by["T_re[3]"].unit, by["T_re[6]"].unit, by["u_re[2]"].unit, by["u_re[5]"].unit) == ("N", "N.m", "m", "rad")
    assert by["frequency"].unit == "Hz" and by["interface_ref[1,1]"].unit == "m"
    assert "F = D U + T" in md.description and "exp(+i omega t)" in md.description
    assert "[ux, uy, uz, rx, ry, rz]" in md.description
    assert float(by["frequency_max"].start) > 0 and "declared validity" in by["frequency"].description
    assert md.coSimulation.canBeInstantiatedOnlyOncePerProcess is False
    assert md.coSimulation.needsExecutionTool is (kind == "python")


AXES_SCRIPT = """
import json, sys
import numpy as np
from components.coupling import Coupling
from fmus.loader import FMUComponent
c = FMUComponent(sys.argv[1])
out = dict(axes=c.interfaces[0].axes.tolist())
print("RESULT " + json.dumps(out), flush=True)
"""


def test_interface_axes_mean_the_local_axes_in_the_component_frame(tmp_path, kind):
    """interface_axes[k,r,c] = component-frame coordinate r of local axis c: an FMU of a spring given in
    rotated interface axes carries those axes, and couples like the same spring in global axes."""
    from components.coupling import Coupling, interface_transform, rotation

    Kg = np.diag([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]) * 1e6
    Kg[0, 4] = Kg[4, 0] = 2e5
    Q = rotation([20.0, -35.0, 50.0])
    iface = [{"name": "p", "ref_point": [0.0, 0.0, 0.0], "axes": Q.tolist()}]
    Tc = interface_transform(from_matrices("x", Kg, np.eye(6), iface).interfaces, np.eye(3))
    rotated = from_matrices("rot", Tc @ Kg @ Tc.T, 1e-3 * np.eye(6), iface, eta=0.1)
    res = run_script(AXES_SCRIPT, build_fmu(rotated, tmp_path, "rot", native=kind == "native"))
    assert np.allclose(res["axes"], Q, atol=0)
    f = np.eye(6)[0] + 0.3 * np.eye(6)[4]
    a = from_matrices("a", Kg, 1e-3 * np.eye(6), [{"name": "p", "ref_point": [0, 0, 0]}], eta=0.1, loads={"f": f})
    U = Coupling({"a": a, "b": rotated}, [("a.p", "b.p")]).response([0.0], "f").U[0, :, 0]
    assert np.allclose(U, np.linalg.solve(2 * Kg * (1 + 0.1j), f), rtol=1e-10)


def test_unique_identifiers():
    assert fmu_identifier("bushing 1") != fmu_identifier("bushing 2")
    with pytest.raises(InputError):
        fmu_identifier("***")


def test_component_file_roundtrip_and_matrices_route(block, tmp_path):
    p = tmp_path / "c.npz"
    save_component(block, p)
    again = load_component(p)
    D0, _ = block.dynamic_stiffness(F)
    assert np.abs(again.dynamic_stiffness(F)[0] - D0).max() == 0
    # partner route: the same model as plain reduced matrices in a scrambled internal basis
    rng = np.random.default_rng(0)
    m = block.n_modes
    Q = np.linalg.qr(rng.normal(size=(m, m)))[0]
    C = rng.normal(size=(block.n_dofs, m)) * 1e-3  # mix interface motion into the internal coordinates
    Tm = np.block([[np.eye(block.n_dofs), np.zeros((block.n_dofs, m))], [C.T @ np.eye(block.n_dofs) * 0 + Q.T @ C.T, Q]])
    K, M, Ke = (Tm.T @ X @ Tm for X in (block.S, block.W, block.S_eta))
    partner = from_matrices("partner", K, M, interface_metadata(block.interfaces), K_eta=0.5 * (Ke + Ke.T))
    D1, _ = partner.dynamic_stiffness(F)
    assert np.abs(D1 - D0).max() <= 1e-8 * np.abs(D0).max()


def _rewrite(src, dst, drop=(), replace=None):
    with zipfile.ZipFile(src) as zi, zipfile.ZipFile(dst, "w") as zo:
        for info in zi.infolist():
            if info.filename in drop:
                continue
            data = zi.read(info)
            if replace and info.filename in replace:
                data = replace[info.filename]
            zo.writestr(info, data)
    return dst


def test_bad_fmus_are_refused(tmp_path, fmus, kind):
    with pytest.raises(InputError, match="not found"):
        FMUComponent(tmp_path / "missing.fmu")
    evil = _rewrite(fmus[kind], tmp_path / "evil.fmu")
    with zipfile.ZipFile(evil, "a") as z:
        z.writestr("../escape.txt", "x")
    with pytest.raises(InputError, match="escapes|is not a path inside the archive"):
        FMUComponent(evil)
    junk = tmp_path / "junk.fmu"
    junk.write_bytes(b"not a zip")
    with pytest.raises(InputError, match="not a readable FMU"):
        FMUComponent(junk)
    # resources missing or corrupt: a clear message naming the FMU, in a subprocess (it loads the FMU)
    code = ("import sys\nfrom components.errors import InputError\nfrom fmus.loader import FMUComponent\n"
            "try:\n    FMUComponent(sys.argv[1]); print('RESULT \"accepted\"')\n"
            "except InputError as exc:\n    import json; print('RESULT ' + json.dumps(str(exc)))\n")
    for label, path in (("missing", _rewrite(fmus[kind], tmp_path / "nores.fmu", drop=("resources/component.res",))),
                        ("corrupt", _rewrite(fmus[kind], tmp_path / "bad.fmu",
                                             replace={"resources/component.res": b"UCIRES01\x05"}))):
        msg = run_script(code, path)
        assert str(path) in msg and "failed to instantiate" in msg, (label, msg)


def test_native_build_needs_a_compiler_and_an_expressible_component(block, tmp_path, monkeypatch):
    from components.fe.rubber import default_rubber
    from components.parts.bushing3d import Bushing3D
    from fmus import build

    monkeypatch.setattr(build, "_cache_dir", lambda: tmp_path / "cache")  # nothing compiled yet
    monkeypatch.setenv("CC", "/nonexistent/cc")
    with pytest.raises(InputError, match="needs a C compiler"):
        build_fmu(block, tmp_path, "x", native=True)
    b3 = Bushing3D(0.01, 0.02, 0.03, default_rubber(), n_radial=1, n_theta=8, n_axial=2, name="b3d")
    with pytest.raises(InputError, match="cannot be expressed as a component FMU"):
        build_fmu(b3, tmp_path, "b3d")


def test_uci_build_cli(tmp_path):
    from fmpy.validation import validate_fmu

    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "build", "sub1", "tyre", "--quick", "--native",
                           "--no-progress", "--out", str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    for name in ("sub1", "tyre"):
        assert validate_fmu(str(tmp_path / f"{name}.fmu")) == []
    bad = subprocess.run([sys.executable, "-m", "orchestrator.cli", "build", "nope", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and "unknown component" in bad.stderr and "arm" in bad.stderr
    assert "Traceback" not in bad.stderr


ASSEMBLY_SCRIPT = """
import json, sys, numpy as np
from components.parts import cross_structure as ts
from components.reduction import craig_bampton
from components.coupling import Coupling
from fmus.build import build_fmu
from fmus.loader import FMUComponent
s = ts.build(h=0.02, e_rel=1e-4)
red = {k: craig_bampton(v, "uci", modes=6, keep_basis=False) for k, v in s.substructures.items()}
f = np.array([5.0, 80.0, 450.0, 900.0])
U_in = Coupling(red, s.connections).response(f, "F").U
out = {}
for kind in ("python", "native"):
    fmus = {k: FMUComponent(build_fmu(c, sys.argv[1] + "/" + kind, "asm_" + k, native=kind == "native"))
            for k, c in red.items()}
    U = Coupling(fmus, s.connections).response(f, "F").U
    for c in fmus.values():
        c.close()
    out[kind] = float(np.abs(U - U_in).max() / np.abs(U_in).max())
print("RESULT " + json.dumps(out), flush=True)
"""


def test_assembly_from_fmus_equals_in_process(tmp_path):
    """The seven substructures as seven FMUs of each kind, fourteen in one process, couple to the in-process
    interface response."""
    res = run_script(ASSEMBLY_SCRIPT, tmp_path)
    assert res["python"] == 0.0 and res["native"] <= 1e-12


LIBCOSIM_SCRIPT = """
import json, sys
from fmpy import read_model_description
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave
path, names = sys.argv[1], json.loads(sys.argv[2])
vr = {v.name: v.valueReference for v in read_model_description(path).modelVariables}
ex = CosimExecution.from_step_size(step_size=int(25e9))  # 25 s = 25 Hz per step (nanoseconds)
idx = ex.add_local_slave(local_slave=CosimLocalSlave(fmu_path=path, instance_name="c"))
obs = CosimObserver.create_last_value()
ex.add_observer(observer=obs)
ex.boolean_initial_value(slave_index=idx, variable_reference=vr["time_is_frequency"], value=True)
rows = []
for _ in range(12):
    ex.step()
    rows.append(obs.last_real_values(slave_index=idx, variable_references=[vr[n] for n in names]))
print("RESULT " + json.dumps(rows), flush=True)
"""


def _agree(rows, block, names):
    rows = np.array(rows)
    D, T = block.dynamic_stiffness(rows[:, 0])
    scale = np.abs(D).max()
    for k, name in enumerate(names[1:], start=1):
        sym, idx = name.split("[")
        ij = [int(x) - 1 for x in idx.rstrip("]").split(",")]
        ref = D[:, ij[0], ij[1]] if sym.startswith("D") else T[:, ij[0]]
        ref = ref.real if "_re" in sym else ref.imag
        assert np.abs(rows[:, k] - ref).max() <= 1e-12 * scale, name
    return rows[:, 0]


def test_libcosim_time_sweep_agrees_with_fmpy(block, fmus, kind):
    """An ordinary third-party master (libcosim, C++) sweeping time drives the FMU through the same
    frequency response as the in-process component."""
    pytest.importorskip("libcosimpy")
    names = ["frequency_echo", "D_re[1,1]", "D_im[3,9]", "D_re[7,2]", "T_re[3]"]
    f = _agree(run_script(LIBCOSIM_SCRIPT, fmus[kind], json.dumps(names)), block, names)
    assert np.allclose(f, 25.0 * np.arange(1, 13))


def test_fmutool_check_passes(fmus, kind):
    exe = shutil.which("fmutool")
    if exe is None:
        pytest.skip("fmu-manipulation-toolbox not installed")
    proc = subprocess.run([exe, "-input", str(fmus[kind]), "-check"], capture_output=True, text=True, timeout=300)
    text = proc.stdout + proc.stderr
    assert proc.returncode == 0, text
    assert "compliant with FMI-2.0" in text and "No semantic error" in text


ECOS_SCRIPT = """
import json, sys
from ecospy import EcosSimulation, EcosSimulationStructure
ss = EcosSimulationStructure()
ss.add_model("b", sys.argv[1])
sim = EcosSimulation(structure=ss, step_size=25.0)
sim.set_bool("b::time_is_frequency", True)
sim.init(start_time=0)
names = json.loads(sys.argv[2])
rows = []
for _ in range(8):
    sim.step()
    rows.append([sim.get_real("b::" + n) for n in names])
sim.terminate()
print("RESULT " + json.dumps(rows), flush=True)
"""


def _ecos_env():
    """ecos' native library needs libtbb.so.12, which the tbb wheel (a dependency of mkl) puts in
    <prefix>/lib: found through LD_LIBRARY_PATH — ecos' need, not the FMU's."""
    env = dict(os.environ)
    env["LD_LIBRARY_PATH"] = os.pathsep.join(p for p in (os.path.join(sys.prefix, "lib"), env.get("LD_LIBRARY_PATH")) if p)
    probe = subprocess.run([sys.executable, "-c", "import ecospy"], capture_output=True, text=True, env=env)
    if probe.returncode != 0:
        pytest.skip(f"ecospy not importable: {probe.stderr.strip().splitlines()[-1:]}")
    return env


def test_ecos_time_sweep_agrees(block, fmus, kind):
    env = _ecos_env()
    names = ["frequency_echo", "D_re[1,1]", "D_im[3,9]", "T_re[2]"]
    proc = subprocess.run([sys.executable, "-c", ECOS_SCRIPT, str(fmus[kind]), json.dumps(names)],
                          capture_output=True, text=True, timeout=300, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    rows = json.loads(next(ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT "))[7:])
    assert np.allclose(_agree(rows, block, names), 25.0 * np.arange(1, 9))


def test_ecos_command_line_runs_the_native_fmu_without_any_setup(block, fmus, tmp_path):
    """The C++ ``ecos`` command line (no Python in the process, no LD_PRELOAD or PYTHONPATH) sweeps a native
    FMU through an SSP whose parameter set switches time_is_frequency on. (ecos' progress display divides by
    the step count / 100: fewer than 100 steps crash ecos itself, so 120 are run.)"""
    import importlib.util

    from fmus.ssp import export_ssp

    env = _ecos_env()
    folder = os.path.join(importlib.util.find_spec("ecospy").submodule_search_locations[0], "binaries")
    for exe in ("ecos", "proxyfmu"):
        shutil.copy(os.path.join(folder, exe), tmp_path / exe)
        os.chmod(tmp_path / exe, 0o755)
    ssp = export_ssp({"b": str(fmus["native"])}, [], tmp_path / "one.ssp", name="one", start_hz=0.0, stop_hz=1200.0)
    clean = {"PATH": "/usr/bin:/bin", "LD_LIBRARY_PATH": env["LD_LIBRARY_PATH"], "HOME": str(tmp_path)}
    proc = subprocess.run([str(tmp_path / "ecos"), "simulate", "--path", str(ssp), "--stopTime", "1200",
                           "--stepSize", "10", "--parameterSet", "system"], capture_output=True, text=True,
                          timeout=300, env=clean, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout[-1000:] + proc.stderr[-1000:]
    csvs = [p for p in tmp_path.glob("*.csv")]
    assert csvs, proc.stdout[-1000:]
    lines = csvs[0].read_text().splitlines()
    head = [h.strip() for h in lines[0].split(", ")]
    col = {h.split("::")[-1].rsplit("[", 1)[0]: k for k, h in enumerate(head)}  # name[TYPE]
    rows = [[x.strip() for x in ln.split(", ")] for ln in lines[1:]]
    f = np.array([float(r[col["frequency_echo"]]) for r in rows])
    got = np.array([float(r[col["D_re[1,1]"]]) for r in rows])
    assert f.max() >= 1000.0
    D, _ = block.dynamic_stiffness(f)
    assert np.abs(got - D[:, 0, 0].real).max() <= 1e-5 * np.abs(D[:, 0, 0]).max()  # ecos writes %f


def test_ecos_command_line_runs_a_pythonfmu_fmu_with_the_documented_recipe(block, fmus, tmp_path):
    """A pythonfmu FMU in a host without Python (the ecos command line), with exactly the recipe of
    docs/component-contract.md: LD_PRELOAD of the shared libpython, PYTHONHOME and PYTHONPATH. (Without
    PYTHONHOME the embedded interpreter finds no standard library and the host segfaults.)"""
    import importlib.util
    import re
    import site
    import sysconfig

    from fmus.ssp import export_ssp

    env = _ecos_env()
    doc = open(os.path.join(os.path.dirname(__file__), "..", "docs", "component-contract.md")).read()
    exports = set(re.findall(r"^    export (\w+)=", doc, re.M))
    assert exports == {"LD_PRELOAD", "PYTHONHOME", "PYTHONPATH"}, exports  # what the test below sets
    libpy = os.path.join(sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("LDLIBRARY") or "")
    if not sysconfig.get_config_var("Py_ENABLE_SHARED") or not os.path.isfile(libpy):
        pytest.skip("this Python is not a shared build (the recipe needs libpython)")
    folder = os.path.join(importlib.util.find_spec("ecospy").submodule_search_locations[0], "binaries")
    for exe in ("ecos", "proxyfmu"):
        shutil.copy(os.path.join(folder, exe), tmp_path / exe)
        os.chmod(tmp_path / exe, 0o755)
    ssp = export_ssp({"b": str(fmus["python"])}, [], tmp_path / "one.ssp", name="one", start_hz=0.0,
                     stop_hz=1200.0)
    clean = {"PATH": "/usr/bin:/bin", "LD_LIBRARY_PATH": env["LD_LIBRARY_PATH"], "HOME": str(tmp_path),
             "LD_PRELOAD": libpy, "PYTHONHOME": sys.base_prefix, "PYTHONPATH": site.getsitepackages()[0]}
    proc = subprocess.run([str(tmp_path / "ecos"), "simulate", "--path", str(ssp), "--stopTime", "1200",
                           "--stepSize", "10", "--parameterSet", "system"], capture_output=True, text=True,
                          timeout=300, env=clean, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout[-1000:] + proc.stderr[-1000:]
    lines = next(tmp_path.glob("*.csv")).read_text().splitlines()
    head = [h.strip() for h in lines[0].split(", ")]
    col = {h.split("::")[-1].rsplit("[", 1)[0]: k for k, h in enumerate(head)}
    rows = [[x.strip() for x in ln.split(", ")] for ln in lines[1:]]
    f = np.array([float(r[col["frequency_echo"]]) for r in rows])
    D, _ = block.dynamic_stiffness(f)
    got = np.array([float(r[col["D_re[1,1]"]]) for r in rows])
    assert f.max() >= 1000.0 and np.abs(got - D[:, 0, 0].real).max() <= 1e-5 * np.abs(D[:, 0, 0]).max()


FOREIGN_SCRIPT = """
import json, os, sys
from pythonfmu.builder import FmuBuilder
from components.errors import InputError
from fmus.loader import FMUComponent

tmp = sys.argv[1]
results = []
script = os.path.join(tmp, "uci_test_incomplete.py")
with open(script, "w") as fh:
    fh.write(
        "from pythonfmu import Fmi2Slave, Real, Integer, Fmi2Causality, Fmi2Variability\\n"
        "from pythonfmu.enums import Fmi2Initial\\n"
        "class UciTestIncomplete(Fmi2Slave):\\n"
        "    def __init__(self, **kw):\\n"
        "        super().__init__(**kw)\\n"
        "        self.frequency = 0.0\\n"
        "        self.frequency_echo = 0.0\\n"
        "        self.n_interfaces = 1\\n"
        "        self.register_variable(Real('frequency', causality=Fmi2Causality.input))\\n"
        "        self.register_variable(Real('frequency_echo', causality=Fmi2Causality.output, initial=Fmi2Initial.exact))\\n"
        "        self.register_variable(Integer('n_interfaces', causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))\\n"
        "    def do_step(self, t, h):\\n"
        "        return True\\n")
foreign = FmuBuilder.build_FMU(script, dest=tmp)  # pythonfmu's own build: its buggy export library
for _ in range(2):  # the first is instantiated (then refused), the second is refused without instantiating
    try:
        FMUComponent(foreign)
        results.append("accepted")
    except InputError as exc:
        results.append(str(exc))
print("RESULT " + json.dumps(results), flush=True)
"""

NAN_SCRIPT = """
import dataclasses, json, os, sys
import numpy as np
from components.parts import cross_structure as ts
from components.errors import InputError
from components.reduction import craig_bampton
from fmus.build import build_fmu
from fmus.loader import FMUComponent

tmp = sys.argv[1]
results = []
block = craig_bampton(ts.build(h=0.02, e_rel=1e-4).substructures["sub2"], "uci", modes=10)
w2 = block.omega2.copy()
w2[0] = (2 * np.pi * 100.0) ** 2  # undamped inner mode exactly at 100 Hz
broken = dataclasses.replace(block, name="nan_block", omega2=w2, Se_ii=np.zeros_like(block.Se_ii),
                             Se_bi=np.zeros_like(block.Se_bi), Se_bb=np.zeros_like(block.Se_bb))
for native in (False, True):
    c = FMUComponent(build_fmu(broken, os.path.join(tmp, str(native)), "nan_block", native=native), checks="off")
    with np.errstate(divide="ignore", invalid="ignore"):
        c.dynamic_stiffness([0.0])
        try:
            c.dynamic_stiffness([100.0])
            results.append("accepted")
        except InputError as exc:
            results.append(str(exc))
print("RESULT " + json.dumps(results), flush=True)
"""


def test_fmu_breaking_the_contract_is_refused(tmp_path):
    """An FMU without the interface metadata, a second instance of an FMU carrying pythonfmu's own export
    library, and FMUs (both kinds) whose outputs turn non-finite at 100 Hz are refused with messages naming
    the file, the variables and the frequency.

    pythonfmu's own export library corrupts the heap of the process that instantiates it (it releases a
    borrowed reference to the slave module's dict), so the foreign FMU gets a process of its own that does
    nothing else after the instantiation."""
    missing, second = run_script(FOREIGN_SCRIPT, tmp_path, teardown=False)
    assert "missing contract variable" in missing and "interface_name[1]" in missing
    assert "instantiated once per process" in second
    nan_py, nan_native = run_script(NAN_SCRIPT, tmp_path)
    for nan in (nan_py, nan_native):
        assert "nan_block.fmu" in nan and "non-finite outputs at 100 Hz" in nan


SAME_NAME_SCRIPT = """
import dataclasses, json, os, sys, warnings
import numpy as np
from components.parts import cross_structure as ts
from components.errors import InputError
from components.reduction import craig_bampton
from fmus.build import build_fmu
from fmus.loader import FMUComponent
tmp = sys.argv[1]
s = ts.build(h=0.02, e_rel=1e-4)
red = {k: craig_bampton(s.substructures[k], "uci", modes=3) for k in ("sub1", "sub5")}
a = FMUComponent(build_fmu(red["sub1"], os.path.join(tmp, "a"), "twin"))
b = FMUComponent(build_fmu(red["sub5"], os.path.join(tmp, "b"), "twin"))
f = [10.0, 500.0]
own = bool(np.array_equal(a.dynamic_stiffness(f)[0], red["sub1"].dynamic_stiffness(f)[0])
           and np.array_equal(b.dynamic_stiffness(f)[0], red["sub5"].dynamic_stiffness(f)[0]))
out = [own]
# an active component (negative damping) is flagged: warning by default, error on request
active = dataclasses.replace(craig_bampton(s.substructures["sub2"], "uci", modes=5), name="active")
active = dataclasses.replace(active, Se_bb=-active.Se_bb, Se_ii=-active.Se_ii)
for native in (False, True):
    p = build_fmu(active, os.path.join(tmp, "c" + str(native)), "active", native=native)
    try:
        FMUComponent(p, checks="error")
        out.append("accepted")
    except InputError as exc:
        out.append(str(exc))
print("RESULT " + json.dumps(out), flush=True)
"""


def test_same_name_fmus_load_together_and_active_ones_are_refused(tmp_path):
    own, *active = run_script(SAME_NAME_SCRIPT, tmp_path)
    assert own  # two FMUs built under one name give each its own component
    for msg in active:
        assert "active.fmu" in msg and "passivity" in msg


@pytest.fixture(scope="module")
def fmusim(tmp_path_factory):
    """fmusim, the Modelica Association's reference FMI host (C), built from tests/hosts/reference-fmus;
    skipped with the reason where its build dependencies are missing."""
    missing = [d for d in ("/usr/include/libxml2", "/usr/include/minizip", "/usr/include/sundials")
               if not os.path.isdir(d)]
    if missing or shutil.which("gcc") is None:
        pytest.skip(f"fmusim cannot be built here (needs gcc and apt-get install libxml2-dev libminizip-dev "
                    f"libsundials-dev; missing {missing or ['gcc']})")
    exe = tmp_path_factory.mktemp("fmusim") / "fmusim"
    proc = subprocess.run(["bash", os.path.join(os.path.dirname(__file__), "hosts", "build_fmusim.sh"), str(exe)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return exe


def test_fmusim_runs_both_kinds(block, fmus, fmusim, tmp_path):
    """The reference host runs both kinds with its defaults of the model description (the default
    experiment: the spectrum): the native FMU in a bare environment (no Python anywhere), the pythonfmu
    FMU through the recipe of docs/component-contract.md run literally; D at the echoed frequencies as in
    process."""
    import re

    from fmpy import read_model_description

    doc = open(os.path.join(os.path.dirname(__file__), "..", "docs", "component-contract.md")).read()
    recipe = "\n".join(x.strip() for x in re.findall(r"^    export \w+=.*$", doc, re.M))
    names = ["frequency_echo", "D_re[1,1]", "D_im[3,9]"]
    for kind in KINDS:
        out = tmp_path / f"{kind}.csv"
        cmd = [str(fmusim), *sum((["--output-variable", n] for n in names), []), "--output-interval", "50",
               "--output-file", str(out), str(fmus[kind])]
        bare = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}
        if kind == "native":
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=bare, cwd=tmp_path)
        else:  # the documented recipe, then the host
            script = recipe + "\nexec " + " ".join(f"'{c}'" for c in cmd)
            proc = subprocess.run(["bash", "-c", script], capture_output=True, text=True, timeout=300,
                                  env={**bare, "PATH": os.path.dirname(sys.executable) + ":/usr/bin:/bin"},
                                  cwd=tmp_path)
        assert proc.returncode == 0, (kind, proc.stdout[-1000:], proc.stderr[-1000:])
        rows = np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2)
        assert np.array_equal(rows[:, 0], rows[:, 1]), kind  # time is frequency, by default
        experiment = read_model_description(str(fmus[kind])).defaultExperiment
        assert rows[-1, 1] == float(experiment.stopTime) and len(rows) >= 10
        D, _ = block.dynamic_stiffness(rows[:, 1])
        scale = np.abs(D).max()
        assert np.abs(rows[:, 2] - D[:, 0, 0].real).max() <= 1e-12 * scale, kind
        assert np.abs(rows[:, 3] - D[:, 2, 8].imag).max() <= 1e-12 * scale, kind


MODAL_SCRIPT = """
import json, sys
import numpy as np
from fmus.loader import FMUComponent
f = np.array(json.loads(sys.argv[2]))
c = FMUComponent(sys.argv[1])
out = {}
for s in (1.0, 1.7):
    c.set_parameters({"loss_scale": s})
    for load in (None, "push"):
        D, T = c.dynamic_stiffness(f, load)
        out[f"{s}/{load}"] = dict(D_re=D.real.tolist(), D_im=D.imag.tolist(), T_re=T.real.tolist(), T_im=T.imag.tolist())
c.close()
print("RESULT " + json.dumps(out), flush=True)
"""


def test_a_full_inner_damping_block_runs_through_its_complex_modes_in_both_fmu_kinds(tmp_path):
    """A partner's chain of 241 masses whose two halves have different loss factors: S^η_ΛΛ is full and
    large enough to go through its complex modes (computed once; at loss_scale 1 the FMU carries them).
    Both FMU kinds equal the in-process lines, with an internal complex load, at loss_scale 1 and 1.7."""
    from components.evaluation import COMPLEX_MODES_MIN

    n = 247  # 6 interface DOFs + a chain of 241 internal DOFs
    rng = np.random.default_rng(7)
    k = 1e6 * (1 + 0.3 * rng.random(n))
    K = np.diag(k + np.roll(k, 1)) - np.diag(k[:-1], 1) - np.diag(k[:-1], -1)
    K[:6, :6] += 1e7 * np.eye(6)  # the interface held by springs: no rigid body in K
    eta = np.where(np.arange(n) < n // 2, 0.02, 0.15)  # two loss factors: a non-proportional K_η
    K_eta = np.sqrt(eta)[:, None] * K * np.sqrt(eta)[None, :]
    M = np.diag(0.01 * (1 + rng.random(n)))
    load = np.zeros(n, complex)
    load[200] = 3.0 - 2.0j
    comp = from_matrices("chain", K, M, [{"name": "a", "ref_point": [0, 0, 0]}], K_eta=K_eta, loads={"push": load})
    assert comp.Se_ii.ndim == 2 and comp.n_modes >= COMPLEX_MODES_MIN and comp.modal_form() is not None
    f = np.linspace(5.0, 900.0, 23)
    ref = {}
    for s in (1.0, 1.7):
        comp.set_parameters({"loss_scale": s})
        for ld in (None, "push"):
            ref[f"{s}/{ld}"] = comp.dynamic_stiffness(f, ld)
    # the complex modes equal the direct solve of the inner block (the kernel the lines came from)
    from components import evaluation

    comp.set_parameters({"loss_scale": 1.0})
    a = {k_: getattr(comp, k_) for k_ in ("S_bb", "Se_bb", "W_bb", "Se_bi", "W_bi", "omega2", "Se_ii")}
    g = comp.loads["push"]
    for j in (0, 11, 22):
        D, T = evaluation.reduced_line(f[j], *a.values(), g)
        assert np.abs(ref["1.0/push"][0][j] - D).max() < 1e-9 * np.abs(D).max()
        assert np.abs(ref["1.0/push"][1][j] - T).max() < 1e-9 * np.abs(T).max()
    # the component file keeps the modes (checked on reading: damaged ones are refused, naming the file)
    save_component(comp, tmp_path / "chain.npz")
    again = load_component(tmp_path / "chain.npz")
    assert again._cmodes is not None and np.array_equal(again._cmodes[1][1], comp._complex_modes()[1])
    assert np.array_equal(again.dynamic_stiffness(f, "push")[0], ref["1.0/push"][0])
    with np.load(tmp_path / "chain.npz") as z:
        arrays = dict(z)
    arrays["cm_V"][3, 5] += 1e-3
    np.savez(tmp_path / "bad.npz", **arrays)
    with pytest.raises(InputError, match=r"bad\.npz: the complex modes"):
        load_component(tmp_path / "bad.npz")
    for kind_ in KINDS:
        res = run_script(MODAL_SCRIPT, build_fmu(comp, tmp_path / kind_, "chain", native=kind_ == "native"),
                         json.dumps(f.tolist()))
        for key, (D0, T0) in ref.items():
            # pythonfmu runs the same kernels bit for bit; C follows them to round-off — on its complex-modes
            # path at loss_scale 1, by a direct solve of the inner block at another (it has no eigensolver)
            tol = 0.0 if kind_ == "python" else (1e-12 if key.startswith("1.0") else 1e-9)
            assert np.abs(_complex(res[key], "D") - D0).max() <= tol * np.abs(D0).max(), (kind_, key)
            assert np.abs(_complex(res[key], "T") - T0).max() <= tol * max(np.abs(T0).max(), 1e-300), (kind_, key)
