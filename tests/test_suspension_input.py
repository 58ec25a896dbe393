"""Bad suspension system files: one line naming the file and key, a binary file, a singular structure,
frequencies beyond a reduction."""
import subprocess
import sys

import numpy as np
import pytest

from components.errors import InputError, ModelError

from suspension_rig import (  # noqa: F401  (fixtures: model needs base_model needs system_file)
    base_model, COARSE, model, system_file,
)


@pytest.mark.parametrize("edit, match", [
    (lambda s: s.replace('["arm.eye2", "bushing2.outer"]', '["arm.eye3", "bushing2.outer"]'), "no interface 'eye3'"),
    (lambda s: s.replace('["arm.eye2", "bushing2.outer"]', '["arm.eye1", "bushing2.outer"]'), "connected twice"),
    (lambda s: s.replace(', ["bushing2.inner", "car.mount2"]', ''), "not connected"),
    (lambda s: s.replace('model = "car_body"', 'model = "car_bdy"'), "unknown model"),
    (lambda s: s.replace('angles_deg = [0.0, 90.0, 0.0]', 'angles_deg = [0.0, 900.0, 0.0]'), "angles"),
    (lambda s: s.replace('angles_deg = [0.0, 90.0, 0.0]', 'angles_deg = [0.0, "ninety", 0.0]'), "three numbers"),
    (lambda s: s.replace('position = [0.0, 0.4, 0.0]', 'position = [0.0, 0.5, 0.0]'), "apart"),
    (lambda s: s.replace("start = 1.0", "start = 0.0"), "singular at 0 Hz"),
    (lambda s: s.replace("[[loads]]", "[[loadz]]", 1), "top level: unknown key 'loadz' (did you mean 'loads'?)"),
    (lambda s: s.replace('case = "y"', 'case = "z"'), "no load case 'z'"),
    (lambda s: s.replace("step = 7.0", "step = 7.0\n[frequencies.extra"), "not valid TOML"),
    (lambda s: s.replace("[components.car]", '[components."../car"]'), "component name '../car' is not allowed"),
    (lambda s: s.replace("step = 7.0", "step = 7.0\nsteps = 3"), "[frequencies]: unknown key 'steps' (did you mean 'step'?)"),
    (lambda s: s.replace("n_radial = 3 }", 'n_radial = "six" }', 1), "parameter n_radial = 'six': expected a number (not text)"),
    (lambda s: s.replace("inner_radius = 0.012", 'inner_radius = "twelve"', 1), "inner_radius = 'twelve': expected a number"),
    (lambda s: s.replace("mesh_size = 0.02 }", 'mesh_size = "fine" }'), "mesh_size = 'fine': expected a number (not text)"),
    (lambda s: s.replace("mesh_size = [0.05, 0.025, 0.025]", "mesh_size = 0.05"), "must be three element sizes"),
    (lambda s: s.replace('name = "y"', 'name = "q/../../x"'), "load name 'q/../../x' is not allowed"),
    (lambda s: s.replace('model = "car_body"', "model = 5"), "model = 5: expected a model name"),
    (lambda s: s.replace("mesh_size = 0.02 }", "mesh_size = 0.0002 }"),
     "component 'arm' (link_arm): element size h = 0.0002, 0.0002, 0.0002 m asks for 1.56e+09 grid cells, more "
     "than the limit 2.5e+05"),
    (lambda s: s.replace("parameters = { mesh_size = 0.02 }", "parameters = 0.02"), "parameters = 0.02: expected a"),
    (lambda s: s.replace('receiver = "car"', 'receiver = ["car"]'), "receiver = ['car']: expected a string"),
    (lambda s: s.replace('case = "y"', "case = 2"), "load 'y': case = 2: expected a string"),
    (lambda s: s.replace('case = "y"', 'case = "y"\nspectrum = 5'), "load 'y': spectrum = 5: expected a string"),
    (lambda s: s.replace('case = "y"', 'case = "y"\nbrake = { pressure = "5 bar", pressure_ref = 2.5 }'),
     "load 'y': brake.pressure = '5 bar': expected a number"),
    (lambda s: s.replace('case = "y"', 'case = "y"\nspectrum = "load.csv"'), "load.csv: not a CSV file"),
    (lambda s: s.replace('[components.car]\nmodel = "car_body"', '[components.car]\nfile = "car.npz"'),
     "car.npz: array 'S_bb' has shape (11, 12)"),
])
def test_bad_system_files(tmp_path, edit, match, capsys):
    """One line naming the file, table and key, exit 2, nothing in --out (in-process: the CLI's main)."""
    from orchestrator.cli import main

    (tmp_path / "load.csv").write_bytes(b"PK\x03\x04\x00\x00 a zip, not a CSV")
    n = 12 + 4  # a damaged component file: one S_bb row missing
    np.savez(tmp_path / "car.npz", meta=np.array('{"format": "uci-component/1", "name": "car", "method": "cb-uci", '
                                                 '"interfaces": [{"name": "mount1", "ref_point": [0, 0, 0]}, '
                                                 '{"name": "mount2", "ref_point": [0, 0.4, 0]}]}'),
             S_bb=np.eye(12)[:-1], Se_bb=np.eye(12), W_bb=np.eye(12), Se_bi=np.zeros((12, n - 12)),
             W_bi=np.zeros((12, n - 12)), omega2=np.ones(n - 12), Se_ii=np.ones(n - 12))
    p = tmp_path / "bad.toml"
    p.write_text(edit(COARSE.format(start=1.0)))
    out = tmp_path / "out"
    assert main(["run", str(p), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("uci: error:") == 1 and err.strip().startswith("uci: error:"), err
    assert not out.exists()


def test_binary_system_file_is_refused(tmp_path):
    p = tmp_path / "bin.toml"
    p.write_bytes(b"\x00\x01\xff\xfe")
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(p), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "not valid TOML: not UTF-8" in proc.stderr and "Traceback" not in proc.stderr


def test_singular_structure_is_refused(model):
    parts = model.parts(model.coupling)
    Dg, _ = model.coupling.assemble(parts)
    Dg[3] = 0.0
    with pytest.raises(ModelError, match=f"{model.f_hz[3]:g} Hz"):
        model.coupling.check_regular(Dg, model.f_hz)


def test_frequencies_beyond_a_reduction_are_flagged(tmp_path):
    """The coarse body keeps its fixed-interface modes below 2 kHz, so it is declared valid to 2000/1.5 Hz: a
    system asking for 1.5 kHz is warned (naming the component and both ranges), and refused when strict."""
    from components.errors import UCIWarning
    from orchestrator.model import build_system

    p = tmp_path / "wide.toml"
    p.write_text(COARSE.format(start=1.0).replace("stop = 500.0\nstep = 7.0", "stop = 1501.0\nstep = 500.0"))
    with pytest.warns(UCIWarning, match=r"component 'car' \(built-in 'car_body'\) is declared valid over 0–1333.33 Hz; "
                                        r"the system asks for 1–1501 Hz"):
        build_system(str(p), progress=False).close()
    with pytest.raises(InputError, match="declared valid over"):
        build_system(str(p), progress=False, strict=True)
