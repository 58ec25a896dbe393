"""uci uncertainty: sampling, statistics against an analytic linear case, rank correlations, outputs, bad specs."""
import csv

import numpy as np
import pytest

from components.errors import InputError
from orchestrator.studies.uncertainty import draw, parse_sample
from spring_systems import K_A, driven_spring

K_B, ETA = 1e6, 0.05


def linear_system(tmp_path):
    """The receiver b isotropic (K_B), so P_b = ½ ω η s K_B |U|² is linear in b's loss_scale s and turning
    b changes nothing."""
    return driven_spring(tmp_path, [K_B] * 6, ETA, name="linear")


def test_monte_carlo_of_a_linear_case_matches_the_analytic_statistics(tmp_path, capsys):
    import h5py
    from scipy import stats

    from orchestrator.cli import main

    sysfile = linear_system(tmp_path)
    n = 400
    args = ["uncertainty", str(sysfile), "--sample", "b.loss_scale=lognormal(1,0.2)",
            "--sample", "b.angle_z=uniform(-30,30)", "--samples", str(n), "--workers", "1", "--no-progress"]
    for method in ("mc", "lhs"):
        assert main(args + ["--method", method, "--seed", "7", "--out", str(tmp_path / method)]) == 0
    out = capsys.readouterr().out
    assert "most influential b.loss_scale (ρ = +1.00)" in out
    s = stats.lognorm(0.2, scale=1.0)
    f = np.array([10.0, 40.0, 70.0, 100.0])
    U = 1.0 / (K_A * (1 + 0.01j) + K_B * (1 + 1j * ETA))
    per_s = 0.5 * 2 * np.pi * f * ETA * K_B * np.abs(U) ** 2  # P = per_s × s
    for method, tol_mean, tol_var in (("mc", 4 / np.sqrt(n), 0.25), ("lhs", 2e-3, 0.05)):
        with h5py.File(tmp_path / method / "uncertainty.h5") as h:
            P = h["power_w"][:, :, 0]
            q = h["power_quantiles_w"][:, :, 0]
            rho = h["spearman_rho"][()]
            values = h["parameter_values"][()]
        assert np.allclose(P, per_s * values[:, :1], rtol=1e-8)  # the model is linear in s, as built
        assert np.allclose(P.mean(axis=0), per_s * s.mean(), rtol=tol_mean * s.std() / s.mean() if method == "mc"
                           else tol_mean)
        assert np.allclose(P.var(axis=0, ddof=1), per_s**2 * s.var(), rtol=tol_var)
        assert np.allclose(q[1], per_s * s.median(), rtol=0.05 if method == "mc" else 5e-3)
        assert rho[0, 0, 0] == pytest.approx(1.0) and abs(rho[1, 0, 0]) < 0.2
    # a seed reproduces the samples; LHS puts one sample in each of the N strata of every parameter
    with open(tmp_path / "lhs" / "samples.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == n and "b.loss_scale_1" in rows[0] and "f.band_10_100hz_power_db_re_1pw" in rows[0]
    u = stats.uniform(-30, 60).cdf([float(r["b.angle_z_deg"]) for r in rows])
    assert sorted(np.floor(u * n).astype(int)) == list(range(n))
    assert np.array_equal(draw([s], 5, "lhs", 3), draw([s], 5, "lhs", 3))
    for name in ("uncertainty.csv", "rank_correlation.csv", "uncertainty.png"):
        assert (tmp_path / "lhs" / name).stat().st_size > 0
    with open(tmp_path / "lhs" / "band_histogram.csv") as fh:  # the figure's histograms, as data
        hist = list(csv.DictReader(fh))
    with open(tmp_path / "lhs" / "samples.csv") as fh:
        level = [float(r["f.band_10_100hz_power_db_re_1pw"]) for r in csv.DictReader(fh)]
    band = [r for r in hist if float(r["band_lo_hz"]) == 10.0 and r["load"] == "f"]
    assert sum(int(r["samples"]) for r in band) == n
    assert float(band[0]["bin_lo_db_re_1pw"]) == pytest.approx(min(level))
    assert float(band[-1]["bin_hi_db_re_1pw"]) == pytest.approx(max(level))


@pytest.mark.parametrize("spec, message", [
    ("b.loss_scale=normal(1,0)", "sd > 0"),
    ("b.loss_scale=uniform(2,1)", "lo < hi"),
    ("b.loss_scale=triangular(0,2,1)", "lo ≤ mode ≤ hi"),
    ("b.loss_scale=lognormal(-1,0.2)", "median > 0"),
    ("b.loss_scale=gamma(1,2)", "unknown distribution"),
    ("b.loss_scale=normal(1)", "normal takes 2 finite numbers"),
    ("b.loss_scale=normal(one,2)", "needs numbers"),
    ("b.loss_scale", "expected COMPONENT.PARAM=DIST(ARGS)"),
])
def test_bad_distributions_are_refused(spec, message):
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse_sample(spec)


def test_bad_studies_are_refused_before_any_work(tmp_path, capsys):
    from orchestrator.cli import main

    sysfile = linear_system(tmp_path)
    base = ["uncertainty", str(sysfile), "--samples", "5", "--no-progress"]
    for extra, message in ((["--sample", "b.stiffness=uniform(1,2)"], "unknown parameter 'stiffness'"),
                           (["--sample", "c.angle_z=uniform(1,2)"], "unknown component 'c'"),
                           (["--sample", "b.loss_scale=uniform(-1,2)"], "the sampled value -0.950417 is refused"),
                           (["--sample", "b.angle_z=uniform(0,1)", "--sample", "b.angle_z=normal(0,1)"], "given twice"),
                           (["--sample", "b.angle_z=uniform(0,1)", "--band", "200:300"], "no line")):
        out = tmp_path / "o"
        assert main(base + extra + ["--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err and not out.exists(), (extra, err)
    with pytest.raises(SystemExit) as exit_:  # a usage error
        main(base + ["--sample", "b.angle_z=uniform(0,1)", "--samples", "0", "--out", str(tmp_path / "o")])
    assert exit_.value.code == 2 and "whole number ≥ 1" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_:  # numpy's generators take no negative seed
        main(base + ["--sample", "b.angle_z=uniform(0,1)", "--seed", "-1", "--out", str(tmp_path / "o")])
    assert exit_.value.code == 2 and "whole number ≥ 0" in capsys.readouterr().err


def test_uncertainty_on_a_dask_cluster_equals_local_processes_and_resumes(tmp_path, capsys):
    from distributed import LocalCluster

    from orchestrator.cli import main

    sysfile = linear_system(tmp_path)
    args = ["uncertainty", str(sysfile), "--sample", "b.loss_scale=normal(1,0.1)", "--sample",
            "b.angle_x=uniform(-3,3)", "--samples", "60", "--chunk-size", "10", "--method", "lhs", "--no-progress"]
    assert main(args + ["--workers", "1", "--out", str(tmp_path / "local")]) == 0
    with LocalCluster(n_workers=1, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                      processes=True) as cluster:
        assert main(args + ["--scheduler", cluster.scheduler_address, "--out", str(tmp_path / "dask")]) == 0
    ref = (tmp_path / "local" / "uncertainty.csv").read_bytes()
    assert (tmp_path / "dask" / "uncertainty.csv").read_bytes() == ref
    chunks = sorted((tmp_path / "local" / ".sweep").rglob("chunk_*.npz"))
    assert len(chunks) == 6
    chunks[3].unlink()  # an interrupted study: rerun computes the missing chunk only
    assert main(args + ["--workers", "1", "--out", str(tmp_path / "local")]) == 0
    assert (tmp_path / "local" / "uncertainty.csv").read_bytes() == ref
    capsys.readouterr()
