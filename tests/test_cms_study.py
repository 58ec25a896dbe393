"""`uci cms-study --quick` end to end: files, columns and the expected ordering of errors."""
import csv
import subprocess
import sys

import numpy as np
import pytest


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("cms")
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "cms-study", "--quick", "--no-progress",
                           "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    with open(out / "cms_study.csv") as fh:
        rows = list(csv.DictReader(fh))
    return out, rows


def _err(rows, method, modes, e_rel=None, band=None):
    return np.array([float(r["rel_diff"]) for r in rows if r["method"] == method and r["modes"] == modes
                     and (e_rel is None or np.isclose(float(r["e_rel"]), e_rel))
                     and (band is None or r["band"] == band)])


def test_outputs_written(study):
    out, rows = study
    for name in ("cms_study.csv", "cms_study.png", "response.png", "cms_study.h5"):
        assert (out / name).stat().st_size > 0
    assert list(rows[0]) == ["method", "modes", "e_rel", "band", "rel_diff"]
    assert {r["method"] for r in rows} == {"cb", "uci"}
    assert {r["modes"] for r in rows} == {"all", "truncated"}
    assert {r["band"] for r in rows} == {"low", "mid", "high"}
    e = sorted({float(r["e_rel"]) for r in rows})
    assert np.allclose(np.log10(e), np.arange(-6, 1))  # one value per decade


def test_expected_ordering_of_errors(study):
    _, rows = study
    # classic CB with all inner modes is a change of basis: equal to the direct solution
    assert _err(rows, "cb", "all").max() < 1e-6
    # CB-UCI below 1 % while the blocks are soft, growing with E_rel
    for e in (1e-6, 1e-5, 1e-4, 1e-3):
        assert _err(rows, "uci", "all", e).max() < 0.01
    worst = [_err(rows, "uci", "all", e).max() for e in 10.0 ** np.arange(-6, 1)]
    assert worst[-1] > 10 * worst[2] and worst[-1] > 0.1
    assert np.all(np.diff(worst[2:]) > 0)
    # UCI error dominates CB's at every E_rel
    for e in 10.0 ** np.arange(-6, 1):
        assert _err(rows, "uci", "all", e).max() > 100 * _err(rows, "cb", "all", e).max()


def test_cli_user_error_has_no_traceback(tmp_path):
    target = tmp_path / "file"
    target.write_text("not a folder")
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "cms-study", "--quick", "--out",
                           str(target / "sub")], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "uci: error:" in proc.stderr
