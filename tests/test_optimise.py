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


def nominal_and_robust(sysfile, vary, objective, seed, tolerance, tmp_path, capsys):
    """``uci optimise`` of one parameter, nominal and with ``--robust tolerance``: (the nominal optimum's
    optimum.csv row, its parameter, the robust optimum's parameter)."""
    import h5py

    from orchestrator.cli import main

    base = ["optimise", str(sysfile), "--vary", vary, "--objective", objective, "--seed", str(seed), "--no-progress"]
    assert main(base + ["--out", str(tmp_path / "nominal")]) == 0
    assert main(base + ["--robust", str(tolerance), "--out", str(tmp_path / "robust")]) == 0
    capsys.readouterr()
    with open(tmp_path / "nominal" / "optimum.csv") as fh:
        opt = next(r for r in csv.DictReader(fh) if r["case"] == "optimum")
    with h5py.File(tmp_path / "robust" / "optimise.h5") as h:
        x_rob = float(h["optimum"][0])
        offsets = h["robust_offsets_deg"][()]  # the criterion is reproducible from the outputs …
        assert offsets.shape == (16, 1) and np.abs(offsets).max() <= tolerance
        err = float(h.attrs["robust_estimate_error_db"])  # … and reports its own error at the optimum
        assert err == pytest.approx(abs(float(h["optimum_objective"][()]) - float(h["robust_check_objective"][()])))
    return opt, float(opt[f"{vary.split('=')[0]}_deg"]), x_rob


def test_a_robust_optimum_is_less_sensitive_to_the_mounting_tolerance(tmp_path, capsys):
    """With a ±20° tolerance on θy only, the robust optimum's mean over the tolerance is no worse than the nominal
    optimum's, and its spread of levels over the tolerance set is smaller or equal."""
    _, x_nom, x_rob = nominal_and_robust(analytic_system(tmp_path), "b.angle_y=0:180", "power:10:100", 1, 20,
                                         tmp_path, capsys)
    offsets = np.linspace(-20, 20, 41)

    def mean_and_spread(x):
        L = 10 * np.log10(level(x + offsets, 40.0))
        return 10 * np.log10(np.mean(10 ** (L / 10))), np.ptp(L)

    (m_nom, s_nom), (m_rob, s_rob) = mean_and_spread(x_nom), mean_and_spread(x_rob)
    assert m_rob <= m_nom + 0.05 and s_rob <= s_nom + 1e-6


NOTCH = dict(ka=1e4, m=1.0, eta_a=0.01, k_soft=10.0, k_stiff=1e6, eta_b=0.05, f=(45.0, 50.0, 55.0))


def notch_system(tmp_path):
    """A deep narrow minimum next to a broad shallow one. A mass-spring a (x: 10 kN/m, 1 kg, resonance 16 Hz;
    rigid in every other DOF), loaded by a unit x force at 45–55 Hz (mass-like there), drives the receiver b:
    soft (10 N/m) along its x axis, stiff (1 MN/m) along z, turned by θ about y. The x stiffness
    k(θ) = k_soft cos²θ + k_stiff sin²θ passes a's mass line (a resonance) near θ = ±17°: at θ = 0 the power
    is 30 dB below the broad plateau around θ = 90°, but 15 dB higher one degree off."""
    from components.formats import save_component
    from components.reduction import from_matrices

    c = NOTCH
    iface = [{"name": "p", "ref_point": [0.0, 0.0, 0.0]}]
    a = from_matrices("a", np.diag([c["ka"]] + [1e15] * 5), np.diag([c["m"]] + [1e-6] * 5), iface, eta=c["eta_a"],
                      loads={"f": np.eye(6)[0]})
    b = from_matrices("b", np.diag([c["k_soft"], 1e6, c["k_stiff"], 1e3, 1e3, 1e3]), 1e-9 * np.eye(6), iface,
                      eta=c["eta_b"])
    save_component(a, tmp_path / "a.npz")
    save_component(b, tmp_path / "b.npz")
    p = tmp_path / "notch.toml"
    p.write_text('name = "notch"\nreceiver = "b"\nconnections = [["a.p", "b.p"]]\n'
                 "[frequencies]\nstart = 45.0\nstop = 55.0\nstep = 5.0\n"
                 '[components.a]\nfile = "a.npz"\n[components.b]\nfile = "b.npz"\n'
                 '[[loads]]\nname = "f"\ncomponent = "a"\ncase = "f"\n')
    return p


def notch_level(theta_deg):
    """The band power [dB re 1 pW] of the notch system in closed form: the x–z block of a + b′ solved per line
    (b′ = R diag(k) Rᵀ, R a turn by θ about y), P = ½ ω η_b Uᴴ K′_b U summed over the lines."""
    c = NOTCH
    w = 2 * np.pi * np.asarray(c["f"])
    th = np.radians(np.atleast_1d(np.asarray(theta_deg, float)))[:, None]
    co, si = np.cos(th), np.sin(th)
    kxx = c["k_soft"] * co**2 + c["k_stiff"] * si**2
    kzz = c["k_soft"] * si**2 + c["k_stiff"] * co**2
    kxz = (c["k_soft"] - c["k_stiff"]) * co * si  # its sign (the turn's sense) does not change P
    d = 1 + 1j * c["eta_b"]
    A11 = c["ka"] * (1 + 1j * c["eta_a"]) - w**2 * c["m"] + kxx * d
    A22 = 1e15 * (1 + 1j * c["eta_a"]) + kzz * d - w**2 * 1e-6
    A12 = kxz * d
    det = A11 * A22 - A12**2
    ux, uz = A22 / det, -A12 / det
    E = kxx * np.abs(ux) ** 2 + kzz * np.abs(uz) ** 2 + 2 * kxz * np.real(ux * np.conj(uz))
    return 10 * np.log10((0.5 * w * c["eta_b"] * E).sum(axis=1) / 1e-12)


def test_a_robust_optimum_gives_up_a_narrow_notch_for_a_broad_plateau(tmp_path, capsys):
    """On a landscape with a deep narrow minimum (θ = 0) and a broad shallow one (θ = 90°) the nominal optimum
    is the notch, where the closed form says it is (to 1e-6 dB); the robust optimum for a ±15° mounting
    tolerance is the plateau: over the tolerance its mean power is > 10 dB lower than the notch's, although
    its nominal level is > 25 dB higher."""
    opt, x_nom, x_rob = nominal_and_robust(notch_system(tmp_path), "b.angle_y=-45:135", "power:45:55", 2, 15,
                                           tmp_path, capsys)
    assert abs(x_nom) < 0.2 and float(opt["objective_db_re_1pw"]) == pytest.approx(notch_level(x_nom)[0], abs=1e-6)
    assert abs(x_rob - 90.0) < 3.0
    offsets = np.linspace(-15, 15, 301)

    def mean_over_tolerance(x):
        return 10 * np.log10(np.mean(10 ** (notch_level(x + offsets) / 10)))

    assert mean_over_tolerance(x_nom) - mean_over_tolerance(x_rob) > 10.0
    assert notch_level(x_rob)[0] - notch_level(x_nom)[0] > 25.0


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
    (["--vary", "b.angle_y=0:355", "--robust", "10"], "tolerance: 365 is refused"),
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
