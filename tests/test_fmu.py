"""Component contract through FMUs: build → validate → load → D equals the in-process component."""
import zipfile

import numpy as np
import pytest

from components import checks
from components.contract import from_matrices, interfaces_of, load_component, save_component
from components.errors import InputError
from components.reduction import craig_bampton
from fmus.build import build_fmu, fmu_identifier
from orchestrator.fmu import FMUComponent

F = np.linspace(1.0, 1000.0, 37)


@pytest.fixture(scope="module")
def block(structure):
    return craig_bampton(structure.substructures["sub2"], "uci", modes=10)


@pytest.fixture(scope="module")
def block_fmu(block, tmp_path_factory):
    return build_fmu(block, tmp_path_factory.mktemp("fmu"), "block2")


def test_fmu_validates_and_matches_in_process(block, block_fmu):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(block_fmu)) == []
    with FMUComponent(block_fmu) as c:
        with pytest.raises(InputError, match="already instantiated"):
            FMUComponent(block_fmu, "second")
        assert [b.name for b in c.blocks] == ["cross", "connector"]
        for b, ref in zip(c.blocks, block.blocks):
            assert np.allclose(b.ref_point, ref.ref_point) and np.allclose(b.axes, ref.axes)
        D, T = c.dynamic_stiffness(F)
    D0, T0 = block.dynamic_stiffness(F)
    assert np.abs(D - D0).max() <= 1e-12 * np.abs(D0).max()
    checks.reciprocity(D).require()
    checks.passivity(D).require()


def _simulate(fmu, **kw):
    """fmpy's own master, in a fresh process: pythonfmu cannot load one FMU from two extraction
    folders in one process (upstream issue #228), and simulate_fmu extracts anew."""
    import json
    import subprocess
    import sys

    code = ("import json, sys, fmpy; kw = json.loads(sys.argv[2]); r = fmpy.simulate_fmu(sys.argv[1], **kw); "
            "print(json.dumps({n: r[n].tolist() for n in r.dtype.names}))")
    out = subprocess.run([sys.executable, "-c", code, str(fmu), json.dumps(kw)], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    return {k: np.array(v) for k, v in json.loads(out.stdout.strip().splitlines()[-1]).items()}


def test_time_as_frequency_gives_the_same_sweep(block, block_fmu):
    res = _simulate(block_fmu, start_time=10.0, stop_time=200.0, output_interval=10.0,
                    start_values={"time_is_frequency": True},
                    output=["frequency_echo", "D_re[1,1]", "D_im[3,9]", "D_re[4,10]"])
    assert np.allclose(res["frequency_echo"], res["time"])
    D, _ = block.dynamic_stiffness(res["time"])
    for name, (i, j, part) in {"D_re[1,1]": (0, 0, "real"), "D_im[3,9]": (2, 8, "imag"),
                               "D_re[4,10]": (3, 9, "real")}.items():
        ref = getattr(D[:, i, j], part)
        assert np.abs(res[name] - ref).max() <= 1e-12 * np.abs(D[:, i, j]).max()


def test_signal_interface_force_is_D_u_plus_T(block, block_fmu):
    n = block.nb
    rng = np.random.default_rng(3)
    u = rng.normal(size=n) * 1e-6 + 1j * rng.normal(size=n) * 1e-6
    start = {"frequency": 250.0}
    start.update({f"u_re[{i + 1}]": u[i].real for i in range(n)})
    start.update({f"u_im[{i + 1}]": u[i].imag for i in range(n)})
    out = [f"F_{p}[{i + 1}]" for p in ("re", "im") for i in range(n)]
    res = _simulate(block_fmu, start_time=0.0, stop_time=1.0, output_interval=1.0,
                    start_values=start, output=out)
    F = np.array([res[f"F_re[{i + 1}]"][-1] for i in range(n)]) + 1j * np.array(
        [res[f"F_im[{i + 1}]"][-1] for i in range(n)])
    D, T = block.dynamic_stiffness([250.0])
    assert np.allclose(F, D[0] @ u + T[0], rtol=1e-12, atol=1e-12 * np.abs(D[0] @ u).max())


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
    C = rng.normal(size=(block.nb, m)) * 1e-3  # mix interface motion into the internal coordinates
    Tm = np.block([[np.eye(block.nb), np.zeros((block.nb, m))], [C.T @ np.eye(block.nb) * 0 + Q.T @ C.T, Q]])
    K, M, Ke = (Tm.T @ X @ Tm for X in (block.S, block.W, block.S_eta))
    partner = from_matrices("partner", K, M, interfaces_of(block), K_eta=0.5 * (Ke + Ke.T))
    D1, _ = partner.dynamic_stiffness(F)
    assert np.abs(D1 - D0).max() <= 1e-8 * np.abs(D0).max()


def test_bad_fmus_are_refused(tmp_path, block_fmu):
    with pytest.raises(InputError, match="not found"):
        FMUComponent(tmp_path / "missing.fmu")
    evil = tmp_path / "evil.fmu"
    with zipfile.ZipFile(block_fmu) as src, zipfile.ZipFile(evil, "w") as dst:
        for info in src.infolist():
            dst.writestr(info, src.read(info))
        dst.writestr("../escape.txt", "x")
    with pytest.raises(InputError, match="escapes"):
        FMUComponent(evil)
    junk = tmp_path / "junk.fmu"
    junk.write_bytes(b"not a zip")
    with pytest.raises(InputError, match="not a readable FMU"):
        FMUComponent(junk)


def test_uci_build_cli(tmp_path):
    import subprocess
    import sys

    from fmpy.validation import validate_fmu

    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "build", "sub1", "sub2", "--quick",
                           "--no-progress", "--out", str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    for name in ("sub1", "sub2"):
        assert validate_fmu(str(tmp_path / f"{name}.fmu")) == []
    bad = subprocess.run([sys.executable, "-m", "orchestrator.cli", "build", "nope", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and "unknown component" in bad.stderr and "Traceback" not in bad.stderr


ASSEMBLY_SCRIPT = """
import sys, numpy as np
from components import test_structure as ts
from components.reduction import craig_bampton
from components.assembly import Assembly
from fmus.build import build_fmu
from orchestrator.fmu import FMUComponent
s = ts.build(h=0.02, e_rel=1e-4)
red = {k: craig_bampton(v, "uci", modes=6, keep_basis=False) for k, v in s.substructures.items()}
fmus = {k: FMUComponent(build_fmu(c, sys.argv[1], "asm_" + k)) for k, c in red.items()}
f = np.array([5.0, 80.0, 450.0, 900.0])
U_fmu = Assembly(fmus, s.connections).solve(f, "F").U
U_in = Assembly(red, s.connections).solve(f, "F").U
for c in fmus.values():
    c.close()
print(np.abs(U_fmu - U_in).max() / np.abs(U_in).max(), flush=True)
import os
os._exit(0)  # skip interpreter teardown: pythonfmu 0.7 can segfault there with several FMUs loaded
"""


def test_assembly_from_fmus_equals_in_process(tmp_path):
    """The seven substructures as seven FMUs in one process (unique module names) couple to the
    same interface response as the in-process reduced models. Run as a plain script: with several
    pythonfmu 0.7 FMUs loaded, the interpreter crashed intermittently inside pytest and reliably at
    teardown in a virtual environment (docs/component-contract.md)."""
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-c", ASSEMBLY_SCRIPT, str(tmp_path)], capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert float(proc.stdout.strip().splitlines()[-1]) <= 1e-12
