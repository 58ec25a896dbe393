"""Wheel rim (components.parts.rim, uci rim-study, the rim in a system): thesis ch. 6 / paper D."""
import csv
import os
import subprocess
import sys

import numpy as np
import pytest

from components import checks
from components.parts import rim
from components.reduction import reduce_uci
from orchestrator.studies.rims import TABLE_6_1, trend_r2
from components.errors import InputError


@pytest.fixture(scope="module")
def coarse_rim2():
    d = rim.design("rim2")
    return d, rim.build(d, n_theta=16, h=0.04, h_patch=0.0075)


def test_table_6_1_masses():
    """All five generated wheels within ±10 % of Table 6.1's masses (exact volumes of the geometry, cores
    subtracted); the aluminium spokes are cored, the steel rim a pressed disc."""
    for name, d in rim.DESIGNS.items():
        _, m_tab, _ = TABLE_6_1[name]
        assert abs(rim.mass(d) / m_tab - 1) <= 0.10, (name, rim.mass(d))
    assert rim.DESIGNS["rim1"].material == "steel" and rim.DESIGNS["rim1"].n_spokes == 0
    assert [rim.DESIGNS[n].n_spokes for n in ("rim2", "rim3", "rim4", "rim5")] == [7, 7, 7, 10]
    assert rim.DESIGNS["rim4"].spoke_pairs
    solid = rim.design("rim2", spoke_wall=0.0)
    assert rim.mass(solid) > rim.mass(rim.DESIGNS["rim2"]) + 0.3  # the cores are real (0.39 kg)


def test_hollow_spoke_walls_are_cast_walls():
    """Every wall of every aluminium spoke lies in the cast-wall range 6–12 mm by construction; walls
    outside it, or a spoke too small for its core, are refused."""
    lo, hi = rim.WALL_RANGE
    assert (lo, hi) == (0.006, 0.012)
    for name in ("rim2", "rim3", "rim4", "rim5"):
        d = rim.DESIGNS[name]
        w_min, w_max = rim.spoke_walls(d)
        assert lo - 1e-12 <= w_min <= w_max <= hi + 1e-12, (name, w_min, w_max)
        cores = rim.spoke_cores(d)
        assert len(cores) >= d.n_spokes * (2 if d.spoke_pairs else 1)
        for (r0, _, z0), (r1, _, z1) in cores:  # depth and radial end walls
            assert np.isclose(z0 - (d.disc_z - d.spoke_thickness / 2), d.spoke_wall)
            assert np.isclose(d.disc_z + d.spoke_thickness / 2 - z1, d.spoke_wall)
            assert r0 >= d.hub_radius + d.spoke_wall - 1e-12
            assert r1 <= d.well_radius - d.barrel_thickness - d.spoke_wall + 1e-12
    for bad in (dict(spoke_wall=0.004), dict(spoke_wall=0.013), dict(spoke_thickness=0.011),
                dict(spoke_width_deg=8.0)):
        with pytest.raises(InputError):
            rim.design("rim2", **bad).validate()


def test_hub_held_on_its_contact_annulus(coarse_rim2):
    """The hub UCI is the mounting face's contact annulus r_bore … 65 mm, not the whole hub face."""
    d, s = coarse_rim2
    x, y, z = s.model.nodes[s.interfaces[0].nodes].T
    r = np.hypot(x, y)
    assert np.allclose(z, 0.0) and r.max() <= d.hub_contact_radius + 1e-9 and r.max() > 0.99 * d.hub_contact_radius
    assert r.min() >= d.bore_radius * np.cos(np.pi / 16) - 1e-9 and d.hub_contact_radius < d.hub_radius


@pytest.mark.slow  # ~20 s: a refinement series of rim meshes; CI runs the slow tests too (.ci/run)
def test_mass_and_stiffness_converge_under_refinement():
    """FE mass → the exact volume's mass as the polygon refines; the flange stiffness under the hammer
    patch decreases (a displacement FE bounds it from above) as the patch mesh refines, and is resolved
    there (< 1 % between 7.5 and 3.75 mm elements; the global-mesh level is in docs/rim.md)."""
    d = rim.design("rim2")
    m_exact = rim.mass(d)
    err = [abs(rim.build(d, n_theta=nt, h=h, patch=None).model.mass() / m_exact - 1)
           for nt, h in ((12, 0.05), (24, 0.035), (36, 0.025))]
    assert err[0] > err[1] > err[2] and err[2] < 0.01, err
    k = [rim.flange_stiffness(rim.build(d, n_theta=nt, h=h, h_patch=hp), d, [0.0], angles_deg=[0.0])[0, 0].real
         for nt, h, hp in ((16, 0.04, 0.0075), (16, 0.04, 0.00375))]
    assert k[0] > k[1] and abs(k[1] / k[0] - 1) < 0.01, k


def test_flange_stiffness_against_direct_solve(coarse_rim2):
    """Modal superposition + static residual = the direct complex solve at 0 Hz (exactly) and at 150 Hz."""
    from components.fe import FEModel
    from components.fe.solvers import factorize

    d, s = coarse_rim2
    f = [0.0, 150.0]
    k = rim.flange_stiffness(s, d, f, angles_deg=[0.0])[:, 0]
    m = s.model
    free = np.setdiff1d(np.arange(m.ndof), FEModel.dofs_of(s.interfaces[0].nodes))
    F = rim.flange_load(s, d, 0.0)[free]
    for fk, kk in zip(f, k):
        w = 2 * np.pi * fk
        A = (m.K + 1j * m.K_eta - w * w * m.M)[free][:, free]
        u = factorize(A, "complex_symmetric").solve(F.astype(complex))
        assert abs(kk / (1.0 / (F @ u)) - 1) < (1e-9 if fk == 0 else 1e-2), (fk, kk, 1 / (F @ u))


def test_rim_component_checks(coarse_rim2):
    d, s = coarse_rim2
    red = reduce_uci(s, 2000.0)
    D = red.dynamic_stiffness([0.0, 50.0, 150.0, 300.0])[0]
    checks.rigid_body(D[0], red.interfaces, tol=1e-6).require()
    checks.reciprocity(D).require()
    checks.passivity(D).require()
    k = rim.disc_stiffness(D[0])
    assert k["axial"].real > 0 and k["tilting"].real > 0
    assert [b.name for b in red.interfaces] == ["hub", "bead"]


def test_trend_r2_eq61():
    x = np.array([1.0, 2.0, 3.0, 4.0])
    t = trend_r2(x, 3 * x + 1)
    assert np.isclose(t["eq6_1"], 1.0) and np.isclose(t["r2"], 1.0) and np.isclose(t["slope"], 3.0)
    y = np.array([60.0, 58.0, 59.0, 55.0])
    t = trend_r2(x, y)
    r = np.corrcoef(x, y)[0, 1]
    assert np.isclose(t["eq6_1"], abs(r)) and np.isclose(t["r2"], r * r)
    for bad in ((x, y[:3]), (np.ones(4), y), (x[:2], y[:2])):
        with pytest.raises(InputError):
            trend_r2(*bad)
    with pytest.raises(InputError, match="unknown rim"):
        rim.design("rim9")
    with pytest.raises(InputError, match="do not fit"):
        rim.build(rim.design("rim5", spoke_width_deg=40.0))


def test_rim_study_cli_and_correlation(tmp_path):
    spl = tmp_path / "spl.csv"
    spl.write_text("rim,peak_105_120hz,peak_215_225hz\nrim1,62,55\nrim2,60,54\nrim5,58,52\n")
    out = tmp_path / "rims"
    cmd = [sys.executable, "-m", "orchestrator.cli", "rim-study", "--rims", "rim1", "rim2", "rim5", "--n-theta", "16",
           "--mesh-size", "0.04", "--patch-mesh", "0.0075", "--fmax", "100", "--df", "10", "--spl", str(spl),
           "--out", str(out), "--no-progress"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    with open(out / "rims.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0])[:5] == ["rim", "mass_kg", "static_stiffness_kn_per_m", "table_mass_kg",
                                 "table_static_stiffness_kn_per_m"]
    k = {r["rim"]: float(r["static_stiffness_kn_per_m"]) for r in rows}
    assert k["rim1"] < k["rim2"] < k["rim5"]  # Table 6.1's order of these three (steel softest)
    assert [int(r["stiffness_rank"]) for r in rows] == [int(r["table_stiffness_rank"]) for r in rows] == [1, 2, 3]
    for r in rows:
        assert abs(float(r["mass_kg"]) / float(r["table_mass_kg"]) - 1) < 0.10
    assert "stiffness ranking: rim1 < rim2 < rim5 (table: rim1 < rim2 < rim5)" in proc.stdout
    with open(out / "rim_correlation.csv") as fh:
        corr = list(csv.DictReader(fh))
    assert {c["versus"] for c in corr} == {"static_stiffness_kn_per_m", "mass_kg"} and len(corr) == 4
    for f in ("rim_dynamic_stiffness.png", "rim_correlation.png", "rim_dynamic_stiffness.csv"):
        assert (out / f).stat().st_size > 0
    spl.write_text("rim,peak\nrim1,62\nrim2,60\n")
    bad = subprocess.run(cmd[:-5] + ["--spl", str(spl), "--out", str(tmp_path / "b")], capture_output=True,
                         text=True, timeout=120)
    assert bad.returncode == 2 and "≥ 3 rims" in bad.stderr and not (tmp_path / "b" / "rims.csv").exists()


def test_rim_in_a_system_and_as_fmu(tmp_path):
    """spindle force → tyre → rim → knuckle → bushings → car: the rim changes the power into the car,
    and the rim FMU gives the in-process D."""
    from fmu_process import run_script
    from fmus.build import build_fmu
    from orchestrator.registry import make_builtin
    from orchestrator.model import build_system

    os.environ.setdefault("UCI_CACHE", str(tmp_path / "cache"))
    text = open(os.path.join(os.path.dirname(rim.__file__), "..", "..", "orchestrator", "systems",
                             "rim_suspension.toml")).read()
    text = (text.replace('parameters = { rim = "rim2" }', 'parameters = { rim = "rim2", n_theta = 16, mesh_size = 0.04 }')
            .replace("parameters = { knuckle = true }", "parameters = { knuckle = true, mesh_size = 0.02 }")
            .replace('model = "car_body"', 'model = "car_body"\nparameters = { mesh_size = [0.05, 0.025, 0.025] }')
            .replace("length = 0.060 }", "length = 0.060, n_radial = 3 }").replace("step = 1.0", "step = 10.0"))
    p = tmp_path / "rs.toml"
    p.write_text(text)
    m = build_system(str(p), progress=False)
    try:
        P2 = m.evaluate().power_total
        assert np.all(P2 > 0)
        m.components["rim"] = make_builtin("rim", {"rim": "rim1", "n_theta": 16, "mesh_size": 0.04}, "rim")
        m.refresh(["rim"])
        P1 = m.evaluate().power_total
        assert np.abs(np.log10(P1 / P2)).max() > 0.1  # the steel rim changes the power somewhere by > 25 %
        comp = m.components["rim"]
        path = build_fmu(comp, tmp_path / "fmu", "rim")
    finally:
        m.close()
    code = ("import json, os, sys\nimport numpy as np\nfrom fmus.loader import FMUComponent\n"
            "c = FMUComponent(sys.argv[1])\nD = c.dynamic_stiffness([5.0, 120.0])[0]\n"
            "print('RESULT ' + json.dumps([D.real.tolist(), D.imag.tolist()]), flush=True)\n")
    res = run_script(code, path)
    D = np.array(res[0]) + 1j * np.array(res[1])
    assert np.array_equal(D, comp.dynamic_stiffness([5.0, 120.0])[0])


def test_tyre_is_its_closed_form():
    """The point-contact tyre: D = diag(K)(1 + iη) − ω² diag(m) exactly, T = −(unit spindle force)."""
    from components.parts.tyre import tyre

    t = tyre(k_radial=2e5, k_lateral=1.2e5, k_rot=5e3, k_spin=1e3, eta=0.08, belt_mass=2.0)
    f = np.array([0.0, 30.0, 250.0])
    D, T = t.dynamic_stiffness(f, "fz")
    w2 = (2 * np.pi * f) ** 2
    k = np.array([2e5, 2e5, 1.2e5, 5e3, 5e3, 1e3])
    m = np.array([2.0, 2.0, 2.0, 1e-9, 1e-9, 1e-9])
    for i in range(3):
        assert np.allclose(D[i], np.diag(k * (1 + 0.08j) - w2[i] * m), rtol=1e-12, atol=1e-9)
    assert np.allclose(T, -np.eye(6)[2])
    with pytest.raises(InputError):
        tyre(k_radial=0.0)


def test_rim_study_validates_its_arguments_first(tmp_path):
    """A missing system or a bad mesh argument is refused before any rim is computed; nothing written."""
    import subprocess
    import sys

    for args, match in ((["--system", "nosuch"], "system 'nosuch': no such file"),
                        (["--n-theta", "0"], "--n-theta 0: give a whole number")):
        out = tmp_path / "r"
        proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "rim-study", "--out", str(out)] + args,
                              capture_output=True, text=True, timeout=60)
        assert proc.returncode == 2 and match in proc.stderr and not out.exists(), proc.stderr
