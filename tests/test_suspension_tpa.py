"""Component-based TPA on the suspension: blocked forces identified in situ predict another assembly."""
import csv

import numpy as np
import pytest

from suspension_rig import (  # noqa: F401  (the fixture)
    system_file,
)


@pytest.fixture(scope="module")
def tpa_rig(system_file, tmp_path_factory):
    """uci tpa on the coarse suspension: the arm the source, the body with a (synthetic) NTF, assembly b with
    bushing 2 turned 30°; ``run(out, *options)`` → (tpa_transfer.csv rows, identification.csv rows)."""
    from components.formats.ntf import write_ntf
    from components.tpa import NoiseTransferFunctions
    from orchestrator.cli import main
    from orchestrator.system import load_system

    d = tmp_path_factory.mktemp("tpa")
    f = load_system(str(system_file)).frequencies
    rng = np.random.default_rng(11)
    H = 1e-2 * (rng.normal(size=(len(f), 1, 12)) + 1j * rng.normal(size=(len(f), 1, 12)))
    write_ntf(NoiseTransferFunctions(f, ["driver_ear"], ["mount1", "mount2"], H), d / "ntf.csv")
    text = system_file.read_text().replace('model = "car_body"', 'model = "car_body"\nntf = "ntf.csv"')
    (d / "a.toml").write_text(text)
    (d / "b.toml").write_text(text.replace("angles_deg = [0.0, 90.0, 0.0]", "angles_deg = [0.0, 90.0, 30.0]"))
    args = ["tpa", str(d / "a.toml"), "--source", "arm", "--transfer", str(d / "b.toml"),
            "--indicators", "car.mount1,car.mount2,arm.eye1,arm.eye2.ux,arm.eye2.uy,arm.eye2.uz",
            "--validate", "arm.eye2.rx,arm.eye2.ry,arm.eye2.rz", "--no-progress"]

    def run(out, *extra, code=0):
        assert main(args + ["--out", str(d / out), *extra]) == code
        if code:
            return None
        with open(d / out / "tpa_transfer.csv") as fh:
            rows = list(csv.DictReader(fh))
        with open(d / out / "identification.csv") as fh:
            ident = list(csv.DictReader(fh))
        return rows, ident

    return dict(dir=d, f=f, args=args, run=run)


def _worst_db(rows):
    return max(abs(float(r["difference_db"])) for r in rows)


def test_blocked_forces_without_noise_are_the_models_and_predict_another_assembly(tpa_rig, capsys):
    """The model's blocked forces (−T of the arm) drive any assembly exactly; identified from 21 indicator
    DOFs without noise they are the model's and predict the power and target SPL of the assembly with
    bushing 2 turned 30° to round-off."""
    rows, ident = tpa_rig["run"]("exact", "--method", "none")
    assert {r["assembly"] for r in rows} == {"coarse-suspension"} and len(rows) == 8  # both systems share a name
    assert _worst_db(rows) < 1e-6
    assert max(float(r["f_bl_error_rel"]) for r in ident) < 1e-8


def test_regularised_blocked_forces_survive_noise(tpa_rig):
    """With 1 % noise the plain inverse misses by dB; Tikhonov (λ = 0.1 σ_max) predicts the turned assembly's
    band levels within 1.5 dB, GCV (λ per line) within 1 dB, and both beat the plain inverse on the held-out
    DOFs by 10×."""
    run, d = tpa_rig["run"], tpa_rig["dir"]
    rows, ident = run("noisy", "--noise", "0.01", "--method", "none")
    assert _worst_db(rows) > 2.0
    plain = np.median([float(r["validation_error_rel"]) for r in ident])
    rows, ident = run("tikhonov", "--noise", "0.01", "--method", "tikhonov", "--reg", "0.1")
    turned = rows[len(rows) // 2:]
    assert _worst_db(turned) < 1.5, turned
    assert np.median([float(r["validation_error_rel"]) for r in ident]) < 0.1 * plain
    for name in ("blocked_forces.h5", "blocked_forces.png"):
        assert (d / "tikhonov" / name).stat().st_size > 0
    rows, ident = run("gcv", "--noise", "0.01", "--method", "tikhonov", "--reg", "gcv")
    assert _worst_db(rows) < 1.0, rows
    assert np.median([float(r["validation_error_rel"]) for r in ident]) < 0.1 * plain


def _measured(tpa_rig):
    """The direct run's responses at the indicator DOFs (u.h5) and the model's FRFs from the source's DOFs
    (y.h5; y_bad.h5 with its inputs listed in reverse), as a test rig would deliver them."""
    import json

    import h5py

    from components.contract import DOF_NAMES
    from orchestrator import insitu
    from orchestrator.model import build_system

    d, f = tpa_rig["dir"], tpa_rig["f"]
    dofs = [f"{c}.{i}.{x}" for c, i in (("car", "mount1"), ("car", "mount2"), ("arm", "eye1"), ("arm", "eye2"))
            for x in DOF_NAMES]
    with build_system(str(d / "a.toml"), progress=False) as m:
        U = m.evaluate().U
        rows = np.concatenate([insitu.dofs(m, x) for x in dofs])
        Y = insitu.receptance(m, "arm", ["car.mount1", "car.mount2", "arm.eye1", "arm.eye2"])
    with h5py.File(d / "u.h5", "w") as h:
        h["frequency_hz"], h["response_m"] = f, U[:, rows]
        h.attrs["dofs"], h.attrs["loads"] = json.dumps(dofs), json.dumps(["x", "y"])
    inputs = [f"arm.{i}.{x}" for i in ("eye1", "eye2") for x in DOF_NAMES]
    for name, cols in (("y.h5", inputs), ("y_bad.h5", inputs[::-1])):
        with h5py.File(d / name, "w") as h:
            h["frequency_hz"], h["frf_m_per_n"] = f, Y
            h.attrs["dofs"], h.attrs["inputs"] = json.dumps(dofs), json.dumps(cols)
    with h5py.File(d / "short.h5", "w") as h:
        h["frequency_hz"], h["response_m"] = f, U[:, rows][:, :3]
        h.attrs["dofs"], h.attrs["loads"] = json.dumps(dofs[:3]), json.dumps(["x", "y"])


def test_blocked_forces_from_measured_responses_and_frfs(tpa_rig):
    """Responses (and FRFs) from files — here the direct run's and the model's — identify exactly again."""
    _measured(tpa_rig)
    d, run = tpa_rig["dir"], tpa_rig["run"]
    rows, _ = run("measured", "--method", "none", "--responses", str(d / "u.h5"))
    assert _worst_db(rows) < 1e-6
    rows, _ = run("measured_frfs", "--method", "none", "--responses", str(d / "u.h5"), "--frfs", str(d / "y.h5"))
    assert _worst_db(rows) < 1e-6


BAD_TPA = {
    "too few indicators": (lambda d: ["--indicators", "car.mount1"], "6 indicator DOFs for 12 unknowns"),
    "FRFs from other DOFs": (lambda d: ["--frfs", str(d / "y_bad.h5")], "expected the source's DOFs ['arm.eye1.ux'"),
    "responses missing DOFs": (lambda d: ["--responses", str(d / "short.h5")],
                               "no response for ['car.mount1.rx', 'car.mount1.ry'"),
}


@pytest.mark.parametrize("case", sorted(BAD_TPA))
def test_bad_tpa_inputs_are_refused_with_nothing_written(tpa_rig, capsys, case):
    from orchestrator.cli import main

    _measured(tpa_rig)
    d = tpa_rig["dir"]
    extra, message = BAD_TPA[case]
    out = d / f"bad_{case.replace(' ', '_')}"
    args = list(tpa_rig["args"])
    if extra(d)[0] == "--indicators":
        args = args[:args.index("--indicators")] + args[args.index("--indicators") + 2:]
    assert main(args + extra(d) + ["--out", str(out)]) == 2
    assert message in capsys.readouterr().err and not out.exists()
