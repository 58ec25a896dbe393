"""`uci cms-study --quick` end to end, both layouts: files, columns, the frequency grid, the expected
ordering of errors, and that the side layout's interfaces deform where the end layout's do not."""
import csv
import subprocess
import sys

import h5py
import numpy as np
import pytest

from orchestrator.studies import cms

E_END = (1e-4, 1.0)  # soft and stiff blocks (1e-6 is below 1 % as well: the table in docs/cms-study.md)
E_SIDE = 1e-4  # shared by both runs: the comparison of the layouts is at equal E_rel, modes and grid


def _run(out, *args):
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "cms-study", "--quick", "--no-progress",
                           "--out", str(out), *args], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def _read(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """End layout on a 10 Hz grid (cheaper than quick's 4 Hz) at two E_rel (quick mesh)."""
    out = tmp_path_factory.mktemp("cms")
    _run(out, "--layout", "end", "--df", "10", "--e-rel", *map(str, E_END))
    return out, _read(out / "cms_study_end.csv")


@pytest.fixture(scope="module")
def side(tmp_path_factory):
    """Side layout on the same grid and mesh, one E_rel."""
    out = tmp_path_factory.mktemp("cms_side")
    stdout = _run(out, "--layout", "side", "--df", "10", "--e-rel", str(E_SIDE))
    return out, _read(out / "cms_study_side.csv"), stdout


def _err(rows, method, modes, e_rel=None, band=None, column="rel_diff"):
    return np.array([float(r[column]) for r in rows if r["method"] == method and r["modes"] == modes
                     and (e_rel is None or np.isclose(float(r["e_rel"]), e_rel))
                     and (band is None or r["band"] == band)])


def test_outputs_written(study):
    out, rows = study
    for name in cms.output_names("end").values():
        assert (out / name).stat().st_size > 0
    assert list(rows[0]) == cms.HEADER
    assert {r["layout"] for r in rows} == {"end"}
    assert {r["method"] for r in rows} == {"cb", "uci"}
    assert {r["modes"] for r in rows} == {"all", "truncated"}
    assert {r["band"] for r in rows} == {"low", "mid", "high"}
    assert np.allclose(sorted({float(r["e_rel"]) for r in rows}), E_END)


def test_grids():
    assert np.array_equal(cms.DEFAULT.grid, np.arange(1.0, 1001.0))  # the full study: 1 Hz lines
    assert cms.QUICK.df == 4.0 and np.allclose(np.diff(cms.QUICK.grid), 4.0) and cms.QUICK.grid[-1] == 1000.0
    assert np.all(np.isin(cms.DEFAULT.grid, cms.DEFAULT.frequencies))
    assert np.all(np.isin(cms.DEFAULT.log_grid, cms.DEFAULT.frequencies))


def test_band_errors_are_taken_on_the_uniform_grid(side):
    out, rows, stdout = side
    assert "10 Hz grid (100 lines)" in stdout
    with h5py.File(out / "cms_study_side.h5") as h5:
        assert h5.attrs["layout"] == "side" and h5.attrs["df_hz"] == 10.0
        f, grid, log_grid = h5["frequency_hz"][()], h5["grid_hz"][()], h5["log_grid_hz"][()]
        r_dir = h5["response/direct/-/e_rel_1e-04"][()]
        r_uci = h5["response/uci/all/e_rel_1e-04"][()]
    assert np.array_equal(grid, np.arange(10.0, 1001.0, 10.0))
    for column, lines in (("rel_diff", grid), ("rel_diff_log_grid", log_grid)):
        sel = np.isin(f, lines)
        expected = cms.band_rel_diff(f[sel], r_uci[sel], r_dir[sel])
        for band, value in expected.items():
            assert np.isclose(_err(rows, "uci", "all", E_SIDE, band, column)[0], value, rtol=1e-5)


def test_expected_ordering_of_errors(study):
    _, rows = study
    # classic CB with all inner modes is a change of basis: equal to the direct solution
    assert _err(rows, "cb", "all").max() < 1e-6
    # CB-UCI below 1 % while the blocks are soft, growing with E_rel
    assert _err(rows, "uci", "all", 1e-4).max() < 0.01
    worst = [_err(rows, "uci", "all", e).max() for e in E_END]
    assert worst[1] > 10 * worst[0] and worst[1] > 0.1
    # UCI error dominates CB's at every E_rel
    for e in E_END:
        assert _err(rows, "uci", "all", e).max() > 100 * _err(rows, "cb", "all", e).max()


def test_side_layout_interfaces_deform(study, side):
    """At equal E_rel, modes and grid: the cross's interfaces are further from rigid in the side layout
    in every band, and CB-UCI departs further from the direct solution where that matters — in the
    mid and high bands (the low-band error comes from the soft blocks' constrained faces and depends
    on how the block is loaded, docs/cms-study.md)."""
    out_end, rows_end = study
    out_side, rows_side, _ = side
    rho_end = {r["band"]: float(r["residual"]) for r in _read(out_end / "interface_residual_end.csv")
               if np.isclose(float(r["e_rel"]), E_SIDE)}
    rho_side = {r["band"]: float(r["residual"]) for r in _read(out_side / "interface_residual_side.csv")}
    for band in cms.BANDS:
        assert rho_side[band] > 3 * rho_end[band]
        assert _err(rows_side, "cb", "all", E_SIDE, band) < 1e-6  # conforming meshes: CB still exact
    uci = {layout: {band: _err(rows, "uci", "all", E_SIDE, band)[0] for band in cms.BANDS}
           for layout, rows in (("end", rows_end), ("side", rows_side))}
    assert uci["side"]["high"] > 3 * uci["end"]["high"]
    assert uci["side"]["mid"] > uci["end"]["mid"]


def test_cli_user_error_has_no_traceback(tmp_path):
    target = tmp_path / "file"
    target.write_text("not a folder")
    for args in (["--out", str(target / "sub")], ["--out", str(tmp_path), "--df", "3"]):
        proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "cms-study", "--quick", *args],
                              capture_output=True, text=True, timeout=600)
        assert proc.returncode == 2
        assert "Traceback" not in proc.stderr and "uci: error:" in proc.stderr
