"""Noise transfer functions, target pressure and path contributions: closed forms, phasor sums, the
A-weighting against IEC 61672-1, NTF files and bad input."""
import csv

import numpy as np
import pytest

from components.errors import InputError
from components.formats import save_component
from components.formats.ntf import read_ntf, write_ntf
from components.reduction import from_matrices
from components.tpa import NoiseTransferFunctions, a_weighting_db, contributions, projection, spl_db

# IEC 61672-1:2013 Table 3: A-weighting [dB] at the nominal one-third-octave frequencies 10 Hz … 20 kHz
# (the table rounds the closed form at the exact base-10 frequencies 1000 · 10^(k/10) to 0.1 dB)
IEC_A = [-70.4, -63.4, -56.7, -50.5, -44.7, -39.4, -34.6, -30.2, -26.2, -22.5, -19.1, -16.1, -13.4, -10.9, -8.6,
         -6.6, -4.8, -3.2, -1.9, -0.8, 0.0, 0.6, 1.0, 1.2, 1.3, 1.2, 1.0, 0.5, -0.1, -1.1, -2.5, -4.3, -6.6, -9.3]


def test_a_weighting_against_iec_61672_table():
    f = 1000.0 * 10.0 ** (np.arange(-20, 14) / 10.0)
    assert np.abs(a_weighting_db(f) - IEC_A).max() <= 0.05 + 1e-9
    assert abs(a_weighting_db(1000.0)) < 1e-3


def test_levels_and_phasor_sums():
    p = np.array([20e-6 * np.sqrt(2.0)])  # 20 µPa rms
    assert np.isclose(spl_db(p)[0], 0.0) and np.isclose(spl_db(10 * p)[0], 20.0)
    assert np.isclose(spl_db(p, a_weighted=True, f_hz=[100.0])[0], a_weighting_db(100.0))
    rng = np.random.default_rng(1)
    H = rng.normal(size=(5, 2, 12)) + 1j * rng.normal(size=(5, 2, 12))
    F = rng.normal(size=(5, 12, 3)) + 1j * rng.normal(size=(5, 12, 3))
    c = contributions(H, F)
    total = np.einsum("ftj,fjl->ftl", H, F)
    assert np.abs(c.sum(axis=2) - total).max() <= 1e-13 * np.abs(total).max()
    assert np.allclose(projection(c, total[:, :, None, :]).sum(axis=2), np.abs(total))  # projections add up
    assert np.all(np.abs(c).sum(axis=2) > np.abs(total))  # magnitudes do not: the phasors interfere
    with pytest.raises(InputError, match="do not match"):
        contributions(H, F[:, :6])


def _ntf(f, targets=("driver_ear",), interfaces=("a",), seed=0):
    rng = np.random.default_rng(seed)
    H = 1e-3 * (rng.normal(size=(len(f), len(targets), 6 * len(interfaces)))
                + 1j * rng.normal(size=(len(f), len(targets), 6 * len(interfaces))))
    return NoiseTransferFunctions(f, list(targets), list(interfaces), H, source="test")


def test_ntf_files_round_trip_and_interpolate(tmp_path):
    f = np.array([1.0, 50.0, 100.0, 300.0])
    ntf = _ntf(f, ("driver_ear", "rear"), ("mount1", "mount2"))
    for name in ("n.csv", "n.h5"):
        back = read_ntf(tmp_path / name) if write_ntf(ntf, tmp_path / name) is None else None
        assert back.targets == ntf.targets and back.interfaces == ntf.interfaces
        assert np.array_equal(back.H, ntf.H) and np.array_equal(back.f_hz, f)
    H = ntf.at([25.5, 300.0], interfaces=["mount2", "mount1"])
    w = (25.5 - 1.0) / 49.0
    assert np.allclose(H[0, :, :6], (1 - w) * ntf.H[0, :, 6:] + w * ntf.H[1, :, 6:])
    assert np.allclose(H[1, :, 6:], ntf.H[3, :, :6])
    with pytest.raises(InputError, match="test: 301 Hz is outside its table 1–300 Hz"):
        ntf.at([301.0])
    with pytest.raises(InputError, match=r"targets \['rear'\] named twice"):
        ntf.select(["rear", "rear"])
    with open(tmp_path / "n.csv") as fh:
        header = next(csv.reader(fh))
    assert header[1:3] == ["driver_ear.mount1.fx_re", "driver_ear.mount1.fx_im"]
    (tmp_path / "short.csv").write_text("frequency_hz,driver_ear.mount1.fx_re,driver_ear.mount1.fx_im\n1,0,0\n")
    with pytest.raises(InputError, match="missing column.*driver_ear.mount1.fy_re"):
        read_ntf(tmp_path / "short.csv")


def _write_uff(path, ntf, nodes, targets_nodes, reciprocal=(), skip=()):
    import pyuff

    recs = []
    for t, target in enumerate(ntf.targets):
        for j in range(ntf.H.shape[2]):
            if (t, j) in skip:
                continue
            node, d = nodes[ntf.interfaces[j // 6]], j % 6 + 1
            sign = -1 if j % 4 == 3 else 1  # some sensors mounted the other way round
            ends = dict(rsp_node=targets_nodes[target], rsp_dir=1, ref_node=node, ref_dir=sign * d)
            if (t, j) in reciprocal:
                ends = dict(rsp_node=node, rsp_dir=sign * d, ref_node=targets_nodes[target], ref_dir=1)
            recs.append(pyuff.prepare_58(binary=1, func_type=4, data=sign * ntf.H[:, t, j], x=ntf.f_hz,
                                         id1=f"{target}/{j}", ordinate_spec_data_type=15, abscissa_spec_data_type=18,
                                         orddenom_spec_data_type=13, **ends))
    pyuff.UFF(str(path)).write_sets(recs, mode="add")


def test_measured_ntfs_from_uff58(tmp_path):
    """UFF58 records, direct and reciprocal, signs from the direction codes: the same table; a missing
    record is named."""
    f = np.array([0.0, 100.0, 200.0, 400.0])
    ntf = _ntf(f, ("driver_ear", "rear"), ("mount1", "mount2"))
    nodes, tnodes = {"mount1": 101, "mount2": 102}, {"driver_ear": 1, "rear": 2}
    _write_uff(tmp_path / "n.uff", ntf, nodes, tnodes, reciprocal={(0, 3), (1, 8), (1, 11)})
    back = read_ntf(tmp_path / "n.uff", nodes, tnodes)
    assert back.targets == ntf.targets and back.interfaces == ntf.interfaces
    assert np.abs(back.H - ntf.H).max() <= 1e-12 * np.abs(ntf.H).max()
    _write_uff(tmp_path / "part.uff", ntf, nodes, tnodes, skip={(1, 7)})
    with pytest.raises(InputError, match="no record for target 'rear' from mount2.fy"):
        read_ntf(tmp_path / "part.uff", nodes, tnodes)
    with pytest.raises(InputError, match="needs the UFF node numbers"):
        read_ntf(tmp_path / "n.uff")
    with pytest.raises(InputError, match="not a target and an interface"):
        read_ntf(tmp_path / "n.uff", {"mount1": 101, "mount2": 103}, tnodes)


# two lumped spring-masses on one UCI: s1 pushed along x, s2 the receiver with an NTF to one target
K1, M1, K2, M2, ETA = 1.0e6, 2.0, 3.0e6, 0.5, 0.05
SYSTEM = """
name = "two-springs"
receiver = "s2"
connections = [["s1.a", "s2.a"]]
{targets}
[frequencies]
start = 10.0
stop = 400.0
step = 10.0
[components.s1]
file = "s1.npz"
[components.s2]
file = "s2.npz"
{ntf}
[[loads]]
name = "push"
component = "s1"
case = "push"
"""


@pytest.fixture
def springs(tmp_path):
    iface = [{"name": "a", "ref_point": [0.0, 0.0, 0.0]}]
    save_component(from_matrices("s1", K1 * np.eye(6), M1 * np.eye(6), iface, eta=ETA, loads={"push": np.eye(6)[0]}),
                   tmp_path / "s1.npz")
    save_component(from_matrices("s2", K2 * np.eye(6), M2 * np.eye(6), iface, eta=ETA), tmp_path / "s2.npz")
    f = np.linspace(0.0, 500.0, 26)
    ntf = _ntf(f, ("driver_ear", "rear"))
    write_ntf(ntf, tmp_path / "ntf.csv")
    (tmp_path / "sys.toml").write_text(SYSTEM.format(targets="", ntf='ntf = "ntf.csv"'))
    return tmp_path, ntf


def test_single_path_chain_against_its_closed_form(springs):
    """A unit push on s1 at the joint: the force into s2 is d2/(d1 + d2) along x, so p = H_x d2/(d1 + d2)
    at each target; uci run writes the SPL and the contributions."""
    from orchestrator.cli import main
    from orchestrator.model import build_system

    d, ntf = springs
    m = build_system(str(d / "sys.toml"), progress=False)
    res = m.evaluate()
    m.close()
    f = res.f_hz
    w2 = (2 * np.pi * f) ** 2
    d1, d2 = K1 * (1 + 1j * ETA) - w2 * M1, K2 * (1 + 1j * ETA) - w2 * M2
    p, c = res.target_pressure()
    expected = ntf.at(f)[:, :, 0] * (d2 / (d1 + d2))[:, None]
    assert np.abs(p[:, :, 0] - expected).max() <= 1e-10 * np.abs(expected).max()
    assert np.abs(c[:, :, 1:, 0]).max() <= 1e-12 * np.abs(c).max()  # only fx carries force
    out = d / "out"
    assert main(["run", str(d / "sys.toml"), "--out", str(out), "--no-progress"]) == 0
    with open(out / "spl.csv") as fh:
        rows = list(csv.DictReader(fh))
    L = np.array([float(r["driver_ear.push.spl_db"]) for r in rows])
    assert np.allclose(L, 20 * np.log10(np.abs(expected[:, 0]) / np.sqrt(2) / 20e-6))
    LA = np.array([float(r["driver_ear.push.spl_dba"]) for r in rows])
    assert np.allclose(LA - L, a_weighting_db(f))
    for name in ("tpa_ranking.csv", "tpa.h5", "tpa_driver_ear.png", "tpa_rear.png"):
        assert (out / name).stat().st_size > 0
    with open(out / "tpa_ranking.csv") as fh:
        share = sum(float(r["projected_share"]) for r in csv.DictReader(fh)
                    if r["target"] == "rear" and r["band_lo_hz"] == "10.0")
    assert np.isclose(share, 1.0)


def test_uff58_ntf_in_a_system_file(springs):
    from orchestrator.model import build_system

    d, ntf = springs
    _write_uff(d / "ntf.uff", ntf, {"a": 7}, {"driver_ear": 1, "rear": 2})
    text = (d / "sys.toml").read_text().replace(
        'ntf = "ntf.csv"', 'ntf = "ntf.uff"\nntf_interface_nodes = { a = 7 }\nntf_target_nodes = { driver_ear = 1, rear = 2 }')
    (d / "uff.toml").write_text(text)
    m = build_system(str(d / "uff.toml"), progress=False)
    m2 = build_system(str(d / "sys.toml"), progress=False)
    p1, p2 = m.evaluate().target_pressure()[0], m2.evaluate().target_pressure()[0]
    m.close(), m2.close()
    assert np.abs(p1 - p2).max() <= 1e-12 * np.abs(p2).max()


def test_eq34_inside_a_system_is_exact_for_one_direction(springs, capsys):
    """Thesis Eq 3.4 from the system's own accelerations and p/a at the joint: with the push along x only
    one direction moves, so the estimate equals the coupled answer; the target must exist."""
    from orchestrator.cli import main

    d, _ = springs
    out = d / "eq34"
    assert main(["brake", "system-estimate", str(d / "sys.toml"), "--point", "s2.a", "--target", "rear",
                 "--fmin", "10", "--fmax", "400", "--out", str(out), "--no-progress"]) == 0
    assert "(+0.00 dB" in capsys.readouterr().out
    with open(out / "brake_estimate_system.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert max(abs(float(r["spl_eq34_push_db"]) - float(r["spl_exact_push_db"])) for r in rows) < 1e-9
    assert main(["brake", "system-estimate", str(d / "sys.toml"), "--point", "s2.a", "--target", "cabin",
                 "--out", str(d / "x"), "--no-progress"]) == 2
    assert "--target 'cabin'" in capsys.readouterr().err and not (d / "x").exists()


def test_ntf_is_in_the_receivers_own_axes(springs):
    """The receiver turned 90° about z: the push along global x is a force along its local −y, so the
    target sees −H_fy d2/(d1 + d2)."""
    from orchestrator.model import build_system

    d, ntf = springs
    text = (d / "sys.toml").read_text().replace('ntf = "ntf.csv"', 'ntf = "ntf.csv"\nplacement = { angles_deg = [0.0, 0.0, 90.0] }')
    (d / "turned.toml").write_text(text)
    m = build_system(str(d / "turned.toml"), progress=False)
    res = m.evaluate()
    m.close()
    w2 = (2 * np.pi * res.f_hz) ** 2
    d1, d2 = K1 * (1 + 1j * ETA) - w2 * M1, K2 * (1 + 1j * ETA) - w2 * M2
    expected = -ntf.at(res.f_hz)[:, :, 1] * (d2 / (d1 + d2))[:, None]
    p, _ = res.target_pressure()
    assert np.abs(p[:, :, 0] - expected).max() <= 1e-10 * np.abs(expected).max()


def test_targets_option_selects_from_the_whole_ntf_table(springs):
    """A system file that keeps only driver_ear of its NTF table: ``--targets rear`` still picks from the
    whole table, as it does from a receiver's acoustic model."""
    from orchestrator.model import build_system

    d, ntf = springs
    (d / "one.toml").write_text(SYSTEM.format(targets='targets = ["driver_ear"]', ntf='ntf = "ntf.csv"'))
    m = build_system(str(d / "one.toml"), progress=False)
    assert m.ntf.targets == ["driver_ear"]
    m.close()
    m = build_system(str(d / "one.toml"), progress=False, targets=["rear"])
    assert m.ntf.targets == ["rear"]
    assert np.array_equal(m.ntf.H, ntf.select(["rear"]).H)
    m.close()


@pytest.mark.parametrize("edit, match", [
    (lambda s: s.replace("{targets}", 'targets = ["driver_ear", "driver_ear"]'), "targets ['driver_ear'] named twice"),
    (lambda s: s.replace("{targets}", 'targets = ["cabin"]'), "no target(s) ['cabin']"),
    (lambda s: s.replace("{targets}", 'targets = ["../x"]'), "target name '../x' is not allowed"),
    (lambda s: s.replace("stop = 400.0", "stop = 600.0"), "component 's2': ntf: "),
    (lambda s: s.replace('{ntf}', '{ntf}').replace('[components.s1]\nfile = "s1.npz"',
                                                    '[components.s1]\nfile = "s1.npz"\nntf = "ntf.csv"'),
     "component 's1': ntf belongs to the receiver ('s2')"),
    (lambda s: s.replace('ntf = "ntf.csv"', 'ntf = "other.csv"'), "of receiver 's2'"),
])
def test_bad_target_input(springs, edit, match, capsys):
    from orchestrator.cli import main

    d, ntf = springs
    write_ntf(NoiseTransferFunctions(ntf.f_hz, ntf.targets, ["b"], ntf.H, "x"), d / "other.csv")
    text = edit(SYSTEM.replace("{ntf}", 'ntf = "ntf.csv"')).replace("{targets}", "")
    (d / "bad.toml").write_text(text)
    assert main(["run", str(d / "bad.toml"), "--out", str(d / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("uci: error:") == 1, err
    assert not (d / "o").exists()


def test_identification_reports_rank_and_regularises():
    from components.tpa import identify_blocked_forces, relative_error

    rng = np.random.default_rng(2)
    Y = rng.normal(size=(4, 10, 3)) + 1j * rng.normal(size=(4, 10, 3))
    F = rng.normal(size=(4, 3, 1)) + 1j * rng.normal(size=(4, 3, 1))
    u = np.einsum("fmn,fnl->fml", Y, F)
    for method in ("none", "tsvd", "tikhonov"):
        r = identify_blocked_forces(Y, u, method, 1e-9)
        assert np.abs(r.F - F).max() < 1e-8 and np.all(r.rank == 3)
    assert np.all(relative_error(Y, F, u) < 1e-14)
    r = identify_blocked_forces(Y, u, "tikhonov", "gcv")  # consistent data: GCV takes the smallest λ
    assert np.abs(r.F - F).max() < 1e-6
    with pytest.raises(InputError, match="use it with method tikhonov"):
        identify_blocked_forces(Y, u, "tsvd", "gcv")
    Y[:, :, 2] = Y[:, :, 1]  # two unknowns no indicator can tell apart
    with pytest.raises(InputError, match=r"rank-deficient \(rank 2 of 3 unknowns, condition number"):
        identify_blocked_forces(Y, u, "none")
    r = identify_blocked_forces(Y, u, "tsvd", 1e-6)
    assert np.all(r.kept == 2)
    with pytest.raises(InputError, match="at least as many indicators"):
        identify_blocked_forces(Y[:, :2], u[:, :2], "none")


def test_damaged_ntf_tables_are_named(tmp_path):
    f = np.array([1.0, 100.0])
    H = np.zeros((2, 1, 6), complex)
    with pytest.raises(InputError, match="target name 'a/b' is not allowed"):
        NoiseTransferFunctions(f, ["a/b"], ["m"], H, "t")
    ntf = NoiseTransferFunctions(f, ["ear"], ["m"], H, "t")
    write_ntf(ntf, tmp_path / "n.csv")
    lines = (tmp_path / "n.csv").read_text().splitlines()
    (tmp_path / "dup.csv").write_text("\n".join([lines[0] + ",ear.m.fx_re"] + [ln + ",0" for ln in lines[1:]]) + "\n")
    with pytest.raises(InputError, match="repeated in the header"):  # the one CSV rule
        read_ntf(tmp_path / "dup.csv")
    (tmp_path / "long.csv").write_text("\n".join([lines[0], lines[1] + ",7", lines[2]]) + "\n")
    with pytest.raises(InputError, match="data row 1 has more values than the header"):
        read_ntf(tmp_path / "long.csv")
    _write_uff(tmp_path / "twice.uff", ntf, {"m": 3}, {"ear": 1}, reciprocal={(0, 2)})
    _write_uff(tmp_path / "twice.uff", NoiseTransferFunctions(f, ["ear"], ["m"], H[:, :, :], "t"), {"m": 3}, {"ear": 1})
    with pytest.raises(InputError, match="two records for target 'ear' from m.fx"):
        read_ntf(tmp_path / "twice.uff", {"m": 3}, {"ear": 1})
    from components.tpa import identify_blocked_forces

    Y = np.ones((2, 4, 2), complex) + np.eye(4, 2)[None]
    u = np.ones((2, 4, 1), complex)
    u[1, 2, 0] = np.nan
    with pytest.raises(InputError, match="non-finite responses at line 1 of 2, indicator row 2"):
        identify_blocked_forces(Y, u)



def test_the_inversion_does_not_depend_on_units():
    """Equilibration makes the identification unit-invariant: a diagonal FRF set spanning 1e-8 … 1e-5 m/N
    has condition 1 and Tikhonov damps every DOF alike (not the best-observed most); for a random dense
    over-determined set, any change of the responses' and forces' units D₁ Y D₂ gives the same condition
    numbers and the same forces (scaled back) for every method; the scaled matrix has unit row norms and
    column norms √(m/n)."""
    from components.tpa import equilibrate, identify_blocked_forces

    y = np.geomspace(1e-8, 1e-5, 6)
    Y = np.diag(y)[None].astype(complex)
    F0 = np.arange(1.0, 7.0)[None, :, None]
    u = Y @ F0
    ident = identify_blocked_forces(Y, u, "tikhonov", 0.1)
    assert abs(ident.condition[0] - 1.0) < 1e-9
    np.testing.assert_allclose(ident.F, F0 / (1 + 0.1**2), rtol=1e-9)  # every DOF shrunk by the same filter
    rng = np.random.default_rng(3)
    Y = rng.normal(size=(3, 9, 4)) + 1j * rng.normal(size=(3, 9, 4))
    u = Y @ (rng.normal(size=(3, 4, 2)) + 1j * rng.normal(size=(3, 4, 2))) + 0.05 * rng.normal(size=(3, 9, 2))
    R, C = equilibrate(Y)
    Ys = R[:, :, None] * Y * C[:, None, :]
    np.testing.assert_allclose(np.linalg.norm(Ys, axis=2), 1.0, rtol=1e-10)
    np.testing.assert_allclose(np.linalg.norm(Ys, axis=1), np.sqrt(9 / 4), rtol=1e-10)
    d1 = np.geomspace(1e-4, 1e3, 9) * rng.uniform(0.5, 2, 9)  # e.g. m → mm on some rows, rad → mrad …
    d2 = np.geomspace(1e2, 1e-3, 4)  # N → kN, N·m → N·mm …
    Y2, u2 = d1[None, :, None] * Y * d2[None, None, :], d1[None, :, None] * u
    for method, reg in (("none", 0.0), ("tsvd", 0.3), ("tikhonov", 0.1), ("tikhonov", "gcv")):
        a = identify_blocked_forces(Y, u, method, reg)
        b = identify_blocked_forces(Y2, u2, method, reg)
        np.testing.assert_allclose(b.condition, a.condition, rtol=1e-8)
        np.testing.assert_allclose(b.F * d2[None, :, None], a.F, rtol=1e-8, atol=1e-12 * np.abs(a.F).max())
