"""Sweeps of the suspension: the CLI's outputs, local and Dask runs, checkpoints keyed by every input, a
killed or interrupted sweep resumed to identical files, units in the outputs, bad sweep options."""
import csv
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
    _sweep_cmd,
    _wait_for_chunks,
    base_model,
    model,
    system_file,
)


def test_run_cli_outputs(system_file, tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(system_file), "--out", str(out),
                           "--no-progress"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    with open(out / "power.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["frequency_hz", "power_total_w", "power_bushing1_w", "power_bushing2_w"]
    for r in rows:
        assert np.isclose(float(r["power_total_w"]), float(r["power_bushing1_w"]) + float(r["power_bushing2_w"]),
                          rtol=1e-8, atol=1e-30)
    import h5py

    with h5py.File(out / "results.h5") as h:
        assert h["power_dof_w"].shape == (len(rows), 2, 6, 2)
    for png in ("power.png", "power_dof.png"):
        assert (out / png).stat().st_size > 10_000
    assert (out / "power_y.csv").exists()


def test_sweep_local_dask_and_resume(model, tmp_path):
    """Same results from local processes and a Dask LocalCluster; an interrupted sweep resumes."""
    from distributed import LocalCluster

    from orchestrator.sweep import run_points

    pts = [{("bushing2", "angle_z"): a, ("bushing1", "rubber.G0"): g} for a in (0.0, 30.0) for g in (0.4e6, 0.6e6)]
    local = run_points(model, pts, str(tmp_path / "local"), chunk_size=1, workers=2, progress=False)
    chunks = sorted((tmp_path / "local" / ".sweep").rglob("chunk_*.npz"))
    assert len(chunks) == 4
    stamp = {p: p.stat().st_mtime_ns for p in chunks}
    chunks[2].unlink()  # an interrupted run: one chunk missing
    again = run_points(model, pts, str(tmp_path / "local"), chunk_size=1, workers=1, progress=False)
    assert all(p.stat().st_mtime_ns == stamp[p] for p in chunks if p != chunks[2])  # only the missing one redone
    assert np.array_equal(again["power_total"], local["power_total"])
    with LocalCluster(n_workers=1, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                      processes=True) as cluster:
        dask = run_points(model, pts, str(tmp_path / "dask"), scheduler=cluster.scheduler_address, chunk_size=2,
                          progress=False)
    assert _rel(dask["power_total"], local["power_total"]) < 1e-12
    # the sweep's own answer: the second point differs from the first; the model is left as it was
    assert _rel(local["power_total"][1], local["power_total"][0]) > 1e-3
    assert model.components["bushing1"].tunable_parameters()["rubber.G0"] == 0.5e6


def test_sweep_checkpoints_follow_every_input(model, tmp_path):
    """The checkpoint key covers the components' data by content and the chunking: a changed referenced
    input (here the body's D through its loss scale, as a changed partner file would change it) or another
    --chunk-size never reuses old chunks; the results equal a fresh run's."""
    from orchestrator.sweep import run_points

    pts = [{("bushing2", "angle_z"): a} for a in (0.0, 20.0, 40.0)]
    out = str(tmp_path / "s")
    first = run_points(model, pts, out, chunk_size=1, workers=1, progress=False)
    other_chunks = run_points(model, pts, out, chunk_size=2, workers=1, progress=False)
    assert np.array_equal(other_chunks["power_total"], first["power_total"])
    assert len(list((tmp_path / "s" / ".sweep").iterdir())) == 2
    model.set_parameters("car", {"loss_scale": 2.0})
    changed = run_points(model, pts, out, chunk_size=1, workers=1, progress=False)
    fresh = run_points(model, pts, str(tmp_path / "fresh"), chunk_size=1, workers=1, progress=False)
    assert np.array_equal(changed["power_total"], fresh["power_total"])
    assert _rel(changed["power_total"], first["power_total"]) > 1e-2
    assert len(list((tmp_path / "s" / ".sweep").iterdir())) == 3


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_killed_sweep_resumes_to_identical_files(system_file, tmp_path):
    """kill -9 of a running uci sweep at several points (workers just started, after a few chunks, after
    most): the workers end within seconds (parent-death signal and a watchdog), nothing but checkpoints
    is left in --out, and the rerun resumes to sweep.csv, sweep.h5 and sweep.png byte-identical to an
    uninterrupted run's."""
    import signal
    import time

    ref = subprocess.run(_sweep_cmd(system_file, tmp_path / "ref"), capture_output=True, text=True)
    assert ref.returncode == 0, ref.stderr
    out, env = tmp_path / "cut", _slow_chunks(tmp_path, 0.25)
    for n in (0, 3, 12):  # of 20 chunks
        proc = subprocess.Popen(_sweep_cmd(system_file, out), env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        try:
            _wait_for_chunks(out, n, proc)
            workers = _children(proc.pid)
            assert workers
        finally:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait()
        deadline = time.time() + 10
        while time.time() < deadline and any(_alive(w) for w in workers):
            time.sleep(0.2)
        assert not any(_alive(w) for w in workers)
        assert not (out / "sweep.csv").exists()
        assert len(list(out.rglob("chunk_*.npz"))) < 20
    done = subprocess.run(_sweep_cmd(system_file, out), capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    for name in ("sweep.csv", "sweep.h5", "sweep.png"):
        assert (out / name).read_bytes() == (tmp_path / "ref" / name).read_bytes(), name
    assert sorted(p.name for p in out.iterdir()) == [".sweep", "provenance.json", "sweep.csv", "sweep.h5", "sweep.png"]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_interrupted_sweep_stops_at_once_and_keeps_its_chunks(system_file, tmp_path):
    """Ctrl-C (SIGINT) of a running uci sweep: exits within a few seconds with one line, the chunks finished so
    far stay on disk (a rerun resumes from them: test_killed_sweep_resumes_to_identical_files), no worker
    survives, no result file is written."""
    import signal
    import time

    out = tmp_path / "s"
    proc = subprocess.Popen(_sweep_cmd(system_file, out), env=_slow_chunks(tmp_path, 0.25), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    _wait_for_chunks(out, 3, proc)
    workers = _children(proc.pid)
    t0 = time.time()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert time.time() - t0 < 5.0 and proc.returncode == 130
    assert err.strip().splitlines()[-1] == "uci: interrupted" and "Traceback" not in err
    kept = list(out.rglob("chunk_*.npz"))
    assert 3 <= len(kept) < 20
    assert sorted(p.name for p in out.iterdir()) == [".sweep"]
    time.sleep(0.5)
    assert not any(_alive(w) for w in workers)


def test_sweep_outputs_carry_units(system_file, tmp_path):
    """sweep.csv names each varied parameter with its unit; sweep.h5 and sweep.png are written."""
    from orchestrator.sweep import parameter_column, run_sweep

    assert parameter_column("bushing2", "angle_z") == "bushing2.angle_z_deg"
    assert parameter_column("bushing1", "rubber.G0") == "bushing1.rubber.G0_Pa"
    assert parameter_column("car", "loss_scale") == "car.loss_scale_1"
    run_sweep(str(system_file), ["bushing2.angle_z=0:30:30", "bushing1.rubber.G0=0.4e6:0.6e6:0.2e6"],
              str(tmp_path / "s"), workers=1, progress=False)
    with open(tmp_path / "s" / "sweep.csv") as fh:
        header = fh.readline().strip().split(",")
    assert header[:4] == ["bushing2.angle_z_deg", "bushing1.rubber.G0_Pa", "load", "frequency_hz"]
    assert (tmp_path / "s" / "sweep.png").stat().st_size > 10_000


def test_bad_sweep_arguments(model):
    from orchestrator.sweep import grid, parse_vary

    for text in ("bushing1.angle_x=1:180", "bushing1.angle_x=10:1:3", "nodot=1:2:1"):
        with pytest.raises(InputError):
            parse_vary(text)
    with pytest.raises(InputError, match="unknown component"):
        model.set_parameter("bushing9", "angle_x", 1.0)
    with pytest.raises(InputError, match="unknown parameter"):
        model.set_parameter("bushing1", "colour", 1.0)
    with pytest.raises(InputError, match="angles"):
        model.set_parameter("bushing1", "angle_x", 400.0)
    with pytest.raises(InputError, match="twice"):
        grid([parse_vary("bushing1.angle_x=1:2:1"), parse_vary("bushing1.angle_x=1:2:1")])
    assert len(grid([parse_vary("bushing1.angle_x=1:10:3"), parse_vary("car.loss_scale=0.5:1:0.5")])) == 8


@pytest.mark.parametrize("args, match", [
    (["--chunk-size", "0"], "--chunk-size: '0': expected a whole number ≥ 1"),
    (["--workers", "-3"], "--workers: '-3': expected a whole number ≥ 1"),
])
def test_bad_sweep_options(tmp_path, args, match):
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "sweep", "suspension", "--vary",
                           "bushing2.angle_z=0:10:10", "--out", str(tmp_path / "o")] + args,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and match in proc.stderr and not (tmp_path / "o").exists()
