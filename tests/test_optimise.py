"""uci optimise: the known optimum of an analytic system, the comparison outputs, robustness, bad specs."""
import csv

import numpy as np
import pytest

from spring_systems import driven_spring

K = np.array([3e6, 2e6, 1e6, 1e3, 1e3, 1e3])  # the receiver spring's stiffness along its own axes


def analytic_system(tmp_path):
    """The receiver b, stiffness K, turned by R = Rz(θz) Ry(θy) from (20°, 40°), sees the motion
    u_local = Rᵀ e_x U = (cz cy, −sz, cz sy) U, so the power into it is ½ ω η |U|² (k_x cz² cy² + k_y sz² +
    k_z cz² sy²): least, k_z, at θz = 0, θy = 90°."""
    return driven_spring(tmp_path, K, 0.05, angles_deg=(0.0, 20.0, 40.0), name="analytic")


def level(theta_y, theta_z):
    cy, sy, cz, sz = (np.cos(np.radians(theta_y)), np.sin(np.radians(theta_y)), np.cos(np.radians(theta_z)),
                      np.sin(np.radians(theta_z)))
    return K[0] * cz**2 * cy**2 + K[1] * sz**2 + K[2] * cz**2 * sy**2


def test_the_optimiser_finds_the_known_optimum_and_beats_every_single_angle(tmp_path, capsys):
    from orchestrator.cli import main

    sysfile = analytic_system(tmp_path)
    args = ["optimise", str(sysfile), "--vary", "b.angle_y=0:180", "--vary", "b.angle_z=-60:60",
            "--objective", "power:10:100", "--seed", "3", "--no-progress"]
    assert main(args + ["--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    with open(tmp_path / "o" / "optimum.csv") as fh:
        rows = {r["case"]: r for r in csv.DictReader(fh)}
    opt = rows["optimum"]
    assert float(opt["b.angle_y_deg"]) == pytest.approx(90.0, abs=0.05)
    assert float(opt["b.angle_z_deg"]) == pytest.approx(0.0, abs=0.05)
    # the levels are 10 log10 of the analytic expression, up to one constant
    nominal = float(rows["nominal"]["objective_db_re_1pw"]) - float(opt["objective_db_re_1pw"])
    at = level(float(opt["b.angle_y_deg"]), float(opt["b.angle_z_deg"]))
    assert nominal == pytest.approx(10 * np.log10(level(20.0, 40.0) / at), abs=1e-6)
    singles = [r for k, r in rows.items() if k.startswith("best_single")]
    assert len(singles) == 2 and all(float(r["difference_to_optimum_db"]) > 0.5 for r in singles)
    assert "optimum" in out and "best single parameter" in out
    for name in ("convergence.csv", "convergence.png", "landscape.csv", "landscape.png", "optimise.h5"):
        assert (tmp_path / "o" / name).stat().st_size > 0
    assert main(args + ["--out", str(tmp_path / "again")]) == 0  # a seed reproduces the search
    assert (tmp_path / "again" / "optimum.csv").read_bytes() == (tmp_path / "o" / "optimum.csv").read_bytes()
    capsys.readouterr()


def test_a_robust_optimum_is_less_sensitive_to_the_mounting_tolerance(tmp_path, capsys):
    """With a ±20° tolerance on θy only, the robust optimum's mean over the tolerance is no worse than the nominal
    optimum's, and its spread of levels over the tolerance set is smaller or equal."""
    import h5py

    from orchestrator.cli import main

    sysfile = analytic_system(tmp_path)
    base = ["optimise", str(sysfile), "--vary", "b.angle_y=0:180", "--objective", "power:10:100", "--seed", "1",
            "--no-progress"]
    assert main(base + ["--out", str(tmp_path / "nominal")]) == 0
    assert main(base + ["--robust", "20", "--out", str(tmp_path / "robust")]) == 0
    capsys.readouterr()
    with h5py.File(tmp_path / "nominal" / "optimise.h5") as h:
        x_nom = float(h["optimum"][0])
    with h5py.File(tmp_path / "robust" / "optimise.h5") as h:
        x_rob = float(h["optimum"][0])
    offsets = np.linspace(-20, 20, 41)

    def mean_and_spread(x):
        L = 10 * np.log10(level(x + offsets, 40.0))
        return 10 * np.log10(np.mean(10 ** (L / 10))), np.ptp(L)

    (m_nom, s_nom), (m_rob, s_rob) = mean_and_spread(x_nom), mean_and_spread(x_rob)
    assert m_rob <= m_nom + 0.05 and s_rob <= s_nom + 1e-6


@pytest.mark.parametrize("extra, message", [
    (["--vary", "b.angle_y=10:10"], "is empty"),
    (["--vary", "b.angle_y=0:90", "--vary", "b.angle_y=0:45"], "given twice"),
    (["--vary", "b.stiffness=0:1"], "unknown parameter"),
    (["--vary", "c.angle_y=0:1"], "unknown component"),
    (["--vary", "b.angle_y=0:90", "--objective", "power:200:300"], "no line"),
    (["--vary", "b.angle_y=0:90", "--objective", "spl:ear:10:100"], "no noise transfer functions"),
    (["--vary", "b.angle_y=0:90", "--objective", "loudness"], "expected power:LO:HI"),
    (["--vary", "b.loss_scale=0.5:2", "--robust", "3"], "no angle is varied"),
    (["--vary", "b.angle_y=0:90", "--quantile", "0.9"], "needs --robust"),
])
def test_bad_optimisations_are_refused_before_any_search(tmp_path, capsys, extra, message):
    from orchestrator.cli import main

    sysfile = analytic_system(tmp_path)
    args = ["optimise", str(sysfile), "--no-progress", "--out", str(tmp_path / "o")] + extra
    if "--objective" not in extra:
        args += ["--objective", "power:10:100"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and not (tmp_path / "o").exists(), err
