"""The suspension through FMUs of both kinds and partner files: equal to in process, flawed data flagged on
every route, sha256 pins."""
import os
import subprocess
import sys

import numpy as np
import pytest

from components.errors import InputError

from suspension_rig import (  # noqa: F401  (fixtures: model needs base_model needs system_file)
    _alive,
    _children,
    _rel,
    _slow_chunks,
    _wait_for_chunks,
    base_model,
    model,
    nominal,
    system_file,
)


@pytest.mark.parametrize("kind", ["pythonfmu", "native"])
def test_fmus_equal_in_process(system_file, model, nominal, tmp_path, kind, monkeypatch):
    """Build the four FMUs, run the same system through them (each FMU in its own worker process): the
    pythonfmu kind runs the in-process kernels (bit for bit), the native C within round-off (the bushings'
    condensation cancels a penalty term ~1e3 larger than its result, so 1e-12 on D becomes ~1e-10 here)."""
    from orchestrator.model import build_system

    fmus = tmp_path / "fmus"
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "build", "--system", str(system_file),
                           "--out", str(fmus), "--no-progress"] + (["--native"] if kind == "native" else []),
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert sorted(os.listdir(fmus)) == ["SHA256SUMS", "arm.fmu", "bushing1.fmu", "bushing2.fmu", "car.fmu"]
    tol = 0.0 if kind == "pythonfmu" else 1e-9
    import glob

    # the FMU worker processes (and the study's) unpack into a folder of this test alone: other tests may run
    # at the same time in another process
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    monkeypatch.setenv("TMPDIR", str(scratch))
    unpacked = set(glob.glob(os.path.join(scratch, "uci_fmu_*")))
    m2 = build_system(str(system_file), progress=False, fmu_dir=str(fmus))
    try:
        assert all(type(c).__name__ == "RemoteFMU" for c in m2.components.values())
        r2 = m2.evaluate()
        assert _rel(r2.power_dof, nominal.power_dof) <= tol
        assert set(glob.glob(os.path.join(scratch, "uci_fmu_*"))) - unpacked  # the workers' unpacked FMUs
        m2.set_parameter("bushing1", "rubber.G0", 0.8e6)  # tunable through the FMU
        model.set_parameter("bushing1", "rubber.G0", 0.8e6)
        assert _rel(m2.evaluate().power_total, model.evaluate().power_total) <= tol
    finally:
        m2.close()
    # the workers remove the FMUs they unpacked
    assert set(glob.glob(os.path.join(scratch, "uci_fmu_*"))) <= unpacked
    if kind == "pythonfmu" and sys.platform.startswith("linux"):
        # Ctrl-C of a study running on these FMUs: one line, exit 130, only checkpoints kept, no process left
        import signal
        import time

        out = tmp_path / "orientation"
        proc = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "orientation-study", "--system",
                                 str(system_file), "--fmus", str(fmus), "--out", str(out), "--chunk-size", "2",
                                 "--no-progress"], env=_slow_chunks(tmp_path, 0.25), stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        _wait_for_chunks(out, 2, proc)
        children = _children(proc.pid)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 130 and err.strip() == "uci: interrupted", err
        assert sorted(p.name for p in out.iterdir()) == [".sweep"]
        time.sleep(0.5)
        assert children and not any(_alive(c) for c in children)
        assert set(glob.glob(os.path.join(scratch, "uci_fmu_*"))) <= unpacked


def test_partner_routes_for_the_car_body(system_file, model, nominal, tmp_path):
    """A partner's car body as reduced matrices (.npz) or a tabulated D(ω) (HDF5) in the system file
    gives the built-in result."""
    from components.formats import save_component
    from components.formats.tables import write_hdf5
    from orchestrator.model import build_system

    car = model.components["car"]
    save_component(car, tmp_path / "car.npz")
    write_hdf5(car, model.f_hz, tmp_path / "car.h5")
    for fname in ("car.npz", "car.h5"):
        text = system_file.read_text().replace('model = "car_body"\nparameters = { mesh_size = [0.05, 0.025, 0.025] }',
                                               f'file = "{fname}"')
        assert f'file = "{fname}"' in text
        p = tmp_path / f"sys_{fname}.toml"
        p.write_text(text)
        m = build_system(str(p), progress=False)
        try:
            assert _rel(m.evaluate().power_dof, nominal.power_dof) < 1e-9, fname
        finally:
            m.close()
    res = nominal
    F = res.interface_forces()
    # force balance at every connection: the two sides' forces on a shared DOF sum to zero (no external load there)
    maps = res.response.coupling.maps
    tot = np.zeros_like(res.U)
    for n, Fc in F.items():
        tot[:, maps[n], :] += Fc
    assert np.abs(tot).max() < 1e-9 * np.abs(F["car"]).max()


@pytest.mark.parametrize("flaw", ["active", "non-reciprocal"])
def test_flawed_partner_data_is_flagged_on_every_route(system_file, model, tmp_path, flaw):
    """A partner file whose D is active (Im D ≺ 0) or not symmetric gets the same check as an FMU's: a warning
    naming the component, the line count and the worst frequency (and, where the total power into the body
    turns negative, a warning in the report and in results.h5); an error with --strict, nothing written."""
    import h5py

    from components.formats.tables import write_hdf5

    car = model.components["car"]
    write_hdf5(car, model.f_hz, tmp_path / "car.h5")
    with h5py.File(tmp_path / "car.h5", "r+") as h:
        D = h["D"][()]
        if flaw == "active":
            D = D.real - 1j * D.imag
        else:
            A = np.zeros_like(D)
            A[:, 0, 1], A[:, 1, 0] = 0.2 * D[:, 0, 0], -0.2 * D[:, 0, 0]
            D = D + A
        h["D"][...] = D
    text = system_file.read_text().replace('model = "car_body"\nparameters = { mesh_size = [0.05, 0.025, 0.025] }',
                                           'file = "car.h5"')
    p = tmp_path / "sys.toml"
    p.write_text(text)
    run = [sys.executable, "-m", "orchestrator.cli", "run", str(p), "--no-progress", "--out"]
    proc = subprocess.run(run + [str(tmp_path / "warn")], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    word = "active" if flaw == "active" else "not reciprocal"
    assert proc.stderr.startswith("uci: warning: component 'car' (file ") and "Traceback" not in proc.stderr
    assert f"car.h5): D(ω) is {word}" in proc.stderr and " lines, worst " in proc.stderr and " Hz; " in proc.stderr
    if flaw == "active":
        assert "total power into car is negative" in proc.stdout
        with h5py.File(tmp_path / "warn" / "results.h5") as h:
            assert any(b"negative" in w for w in h.attrs["warnings"])
    proc = subprocess.run(run + [str(tmp_path / "strict"), "--strict"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 2 and word in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "strict" / "power.csv").exists()


def test_sha256_pins_a_partner_file(system_file, model, tmp_path):
    """``sha256 = "…"`` on an fmu/file component: the right digest loads, another is refused by name."""
    import hashlib

    from components.formats.tables import write_hdf5
    from orchestrator.system import load_system

    write_hdf5(model.components["car"], model.f_hz, tmp_path / "car.h5")
    digest = hashlib.sha256((tmp_path / "car.h5").read_bytes()).hexdigest()
    base = system_file.read_text().replace('model = "car_body"\nparameters = { mesh_size = [0.05, 0.025, 0.025] }',
                                           'file = "car.h5"\nsha256 = "{}"')
    p = tmp_path / "pinned.toml"
    p.write_text(base.replace("{}", digest))
    assert load_system(str(p)).components["car"].file.endswith("car.h5")
    p.write_text(base.replace("{}", "0" * 64))
    with pytest.raises(InputError, match=f"component 'car': .*car.h5 has SHA-256 {digest}, not the pinned 0000"):
        load_system(str(p))
    p.write_text(base.replace("{}", "abc"))
    with pytest.raises(InputError, match="64 hexadecimal digits"):
        load_system(str(p))
