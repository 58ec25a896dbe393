"""Outputs are all-or-nothing per command: a staging folder inside --out, published on success,
removed on failure, interrupt or (by the next run) after a kill."""
import os
import subprocess
import sys

import pytest

from components.errors import InputError
from orchestrator.io import STAGE_PREFIX, all_or_nothing, final_path, write_csv

FIXTURES = os.path.join(os.path.dirname(__file__), "fixtures", "v0_1")


@all_or_nothing
def _study(out, fail=None, nested=False):
    write_csv(f"{out}/a.csv", ["k"], [[1]])
    os.makedirs(f"{out}/sub", exist_ok=True)
    write_csv(f"{out}/sub/b.csv", ["k"], [[2]])
    if nested:
        _study(os.path.join(out, "inner"))
    if fail is not None:
        raise fail
    return [f"wrote {out}/a.csv", f"checkpoints in {final_path(out)}"]


def _files(folder):
    return sorted(os.path.relpath(os.path.join(d, f), folder) for d, _, fs in os.walk(folder) for f in fs)


def test_success_publishes_everything_and_names_the_real_folder(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / "a.csv").write_text("old")
    (out / "keep.txt").write_text("mine")
    lines = _study(str(out), nested=True)
    assert lines == [f"wrote {out}/a.csv", f"checkpoints in {out}"]
    assert _files(out) == ["a.csv", "inner/a.csv", "inner/sub/b.csv", "keep.txt", "sub/b.csv"]
    assert (out / "a.csv").read_text() != "old" and (out / "keep.txt").read_text() == "mine"


@pytest.mark.parametrize("fault", [InputError("bad input"), KeyboardInterrupt(), RuntimeError("bug")])
def test_failure_or_interrupt_leaves_the_folder_as_it_was(tmp_path, fault):
    out = tmp_path / "o"
    out.mkdir()
    (out / "a.csv").write_text("old")
    with pytest.raises(type(fault)):
        _study(str(out), fail=fault, nested=True)
    assert _files(out) == ["a.csv"] and (out / "a.csv").read_text() == "old"
    with pytest.raises(type(fault)):
        _study(str(tmp_path / "new"), fail=fault)
    assert not (tmp_path / "new").exists()  # created by the call, removed again


def test_error_messages_name_the_real_folder(tmp_path):
    @all_or_nothing
    def study(out):
        raise InputError(f"cannot write {out}/x.csv")

    with pytest.raises(InputError) as info:
        study(str(tmp_path))
    assert str(info.value) == f"cannot write {tmp_path}/x.csv"


def test_stage_of_a_killed_process_is_removed_by_the_next_run(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    stale = tmp_path / f"{STAGE_PREFIX}{int(dead.stdout)}-abc"
    stale.mkdir()
    (stale / "power.csv").write_text("partial")
    live = tmp_path / f"{STAGE_PREFIX}{os.getpid()}-xyz"  # a concurrent run of a live process: left alone
    live.mkdir()
    _study(str(tmp_path))
    assert not stale.exists() and live.exists()


def test_interrupted_run_writes_nothing(tmp_path, monkeypatch):
    """Ctrl-C while uci run writes its plots (after the CSV and HDF5 files): exit 130, one line, and
    no CSV or HDF5 file without its PNGs."""
    import orchestrator.results
    from orchestrator.cli import main

    def interrupt(fig, path):
        raise KeyboardInterrupt

    monkeypatch.setattr(orchestrator.results, "save_figure", interrupt)
    out = tmp_path / "o"
    assert main(["run", os.path.join(FIXTURES, "two_tyres.toml"), "--out", str(out), "--no-progress"]) == 130
    assert not out.exists()


def test_warnings_name_the_real_folder(tmp_path):
    import warnings

    from components.errors import UCIWarning

    @all_or_nothing
    def study(out):
        warnings.warn(f"{out}/x.fmu is suspicious", UCIWarning)
        return []

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        study(str(tmp_path))
    assert [str(w.message) for w in caught] == [f"{tmp_path}/x.fmu is suspicious"]

