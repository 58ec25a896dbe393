"""Rubber bushing (components.parts.bushing): closed forms, 3D FE, convergence, model checks, materials."""
import csv
import subprocess
import sys

import numpy as np
import pytest

from components import checks
from components.parts.bushing import TERMS, Bushing, Profile
from components.parts.bushing3d import Bushing3D
from components.errors import InputError
from components.fe.rubber import ConstantLoss, FractionalZener, TabulatedShear, default_rubber

G = 1.0e6


def _terms(D):
    return {k: D[..., i, j] for k, (i, j) in TERMS.items()}


@pytest.mark.parametrize("aspect", [12, 20])
def test_long_bushing_closed_forms(aspect):
    """Axial 2πGL/ln(b/a) and torsion 4πGL a²b²/(b²−a²) within 2 % for long bushings, also with a
    complex modulus at a low frequency (the stiffness is G* times the static shape factor).
    (At L/(b−a) = 10 the free-end effect on the axial term is 2.2 %: see the next test.)"""
    a, b = 0.01, 0.02
    L = aspect * (b - a)
    axial = 2 * np.pi * L / np.log(b / a)
    torsion = 4 * np.pi * L * a * a * b * b / (b * b - a * a)
    for mat, f in ((ConstantLoss(G=G, eta=0.0), 0.0), (ConstantLoss(G=G, eta=0.2), 1.0), (default_rubber(), 1.0)):
        t = Bushing(a, b, L, mat, n_radial=4).terms([f])
        Gs = complex(mat.shear_modulus(f))
        assert abs(t["axial"][0] / (Gs * axial) - 1) < 0.02
        assert abs(t["torsion"][0] / (Gs * torsion) - 1) < 0.02


def test_axial_end_effect_vanishes_like_one_over_length():
    """The closed form ignores the free ends, where the shear traction must vanish; the FE
    deviation is an end effect: −c (b−a)/L with one c for all lengths (c ≈ 0.22 at ν = 0.4995,
    the 3D model gives the same within its discretisation error; docs/bushing.md)."""
    a, b = 0.01, 0.02
    mat = ConstantLoss(G=G, eta=0.0)
    c = []
    for aspect in (10, 20, 40):
        L = aspect * (b - a)
        k = Bushing(a, b, L, mat, n_radial=4).terms([0.0])["axial"][0].real
        c.append((1 - k / (2 * np.pi * G * L / np.log(b / a))) * aspect)
    assert np.ptp(c) < 0.1 * np.mean(c) and 0.15 < np.mean(c) < 0.3, c


def test_torsion_is_exact_for_any_length():
    """Free ends carry no torsional stress: the annulus formula holds for a short bushing too."""
    a, b, L = 0.012, 0.03, 0.02
    t = Bushing(a, b, L, ConstantLoss(G=G, eta=0.0), n_radial=8).terms([0.0])
    assert abs(t["torsion"][0].real / (4 * np.pi * G * L * a * a * b * b / (b * b - a * a)) - 1) < 1e-4


@pytest.fixture(scope="module")
def ref3d():
    """Axisymmetric (fine) vs a 3D Taylor–Hood tetrahedral model with rigid sleeves."""
    a, b, L = 0.01, 0.02, 0.04
    mat = default_rubber()
    f = [0.0, 300.0]
    D_ax = Bushing(a, b, L, mat, n_radial=8).dynamic_stiffness(f)[0]
    D_3d = Bushing3D(a, b, L, mat, n_radial=3, n_theta=24).dynamic_stiffness(f)[0]
    return D_ax, D_3d


def test_agrees_with_3d_fe(ref3d):
    D_ax, D_3d = ref3d
    for k, (i, j) in TERMS.items():
        rel = np.abs(D_3d[:, i, j] / D_ax[:, i, j] - 1)
        assert rel.max() < 0.03, (k, rel)
    # the whole 12 × 12 (inner–outer transfer terms, zero couplings) agrees too
    for m in range(2):
        assert np.abs(D_3d[m] - D_ax[m]).max() < 0.03 * np.abs(D_ax[m]).max()


def test_300hz_differs_from_static_through_rubber_and_inertia(ref3d):
    """At 300 Hz the terms are not the 0 Hz ones (so the 3D check at 300 Hz tests dynamics)."""
    D_ax, _ = ref3d
    for k, (i, j) in TERMS.items():
        assert abs(D_ax[1, i, j] / D_ax[0, i, j] - 1) > 0.2, k


def test_mesh_convergence_and_no_locking():
    """Mixed u–p converges monotonically-ish under refinement; pure-displacement P2 is stiffer
    (locking) on coarse meshes and approaches the mixed result."""
    a, b, L = 0.012, 0.03, 0.06
    mat = ConstantLoss(G=G, eta=0.1, nu=0.4995)
    res = {nr: _terms(Bushing(a, b, L, mat, n_radial=nr).dynamic_stiffness([100.0])[0][0]) for nr in (2, 4, 8, 16)}
    ref = res[16]
    for k in TERMS:
        errs = [abs(res[nr][k] / ref[k] - 1) for nr in (2, 4, 8)]
        assert errs[2] < errs[0], (k, errs)
        assert errs[2] < 2e-3, (k, errs)
        assert errs[1] < 1e-2, (k, errs)
    disp = _terms(Bushing(a, b, L, mat, n_radial=2, mixed=False).dynamic_stiffness([100.0])[0][0])
    assert abs(disp["radial"] / ref["radial"]) > 1.02  # locks (too stiff) …
    assert abs(res[2]["radial"] / ref["radial"] - 1) < abs(disp["radial"] / ref["radial"] - 1)  # … mixed does not


def test_rigid_body_reciprocity_passivity():
    bush = Bushing(0.012, 0.03, 0.06, default_rubber(), n_radial=4,
                   profile=Profile(top=((0.012, 0.0), (0.03, 0.008)), bottom=((0.012, 0.0), (0.03, 0.002))))
    D0 = bush.dynamic_stiffness([0.0])[0][0]
    checks.rigid_body(D0, bush.interfaces, tol=1e-9).require()
    D = bush.dynamic_stiffness(np.linspace(1, 500, 40))[0]
    checks.reciprocity(D, tol=1e-10).require()
    checks.passivity(D, tol=1e-12).require()
    # the asymmetric profile couples radial and conical motion; the 90°-turned pair follows
    assert abs(D0[0, 4]) > 1e-3 * np.sqrt(abs(D0[0, 0] * D0[4, 4]))
    assert np.allclose([D0[1, 1], D0[3, 3], D0[1, 3]], [D0[0, 0], D0[4, 4], -D0[0, 4]], rtol=1e-12)


def test_symmetric_bushing_has_no_radial_conical_coupling():
    D0 = Bushing(0.012, 0.03, 0.06, default_rubber(), n_radial=4,
                 profile=Profile(top=((0.012, 0.0), (0.03, 0.005)))).dynamic_stiffness([0.0])[0][0]
    assert abs(D0[0, 4]) < 1e-8 * np.sqrt(abs(D0[0, 0] * D0[4, 4]))


def test_light_bushing_is_a_massless_spring():
    """D₁₁ ≈ −D₁₂ ≈ D₂₂ when the rubber's inertia is negligible; not so at 300 Hz with real density."""
    light = Bushing(0.012, 0.03, 0.06, ConstantLoss(G=G, eta=0.1, rho=1e-3), n_radial=4)
    D = light.dynamic_stiffness([20.0])[0][0]
    D11, D12, D22 = D[:6, :6], D[:6, 6:], D[6:, 6:]
    scale = np.abs(D11).max()
    assert np.abs(D11 + D12).max() < 1e-6 * scale
    assert np.abs(D22 - D11).max() < 1e-6 * scale
    heavy = Bushing(0.012, 0.03, 0.06, ConstantLoss(G=G, eta=0.1), n_radial=4).dynamic_stiffness([300.0])[0][0]
    assert abs(heavy[2, 2] + heavy[2, 8]) > 0.05 * abs(heavy[2, 2])


def test_profile_softens_and_mass_follows_volume():
    a, b, L = 0.012, 0.03, 0.06
    plain = Bushing(a, b, L, default_rubber(), n_radial=4)
    chamfer = Bushing(a, b, L, default_rubber(), n_radial=4, profile=Profile(top=((a, 0.0), (b, 0.01))))
    assert np.isclose(plain.mass, 1100 * np.pi * (b * b - a * a) * L, rtol=1e-10)
    v_removed = 2 * np.pi * 0.01 / (b - a) * ((b**3 - a**3) / 3 - a * (b * b - a * a) / 2)  # ∫ 2πr·recess(r) dr, 2 ends
    assert np.isclose(chamfer.volume, plain.volume - 2 * v_removed, rtol=1e-8)
    tp, tc = plain.terms([10.0]), chamfer.terms([10.0])
    for k in TERMS:
        assert abs(tc[k][0]) < abs(tp[k][0]), k


def test_save_load_and_parameters(tmp_path):
    from components.formats import load_component, save_component

    bush = Bushing(0.012, 0.03, 0.06, default_rubber(), n_radial=3)
    save_component(bush, tmp_path / "b.npz")
    again = load_component(tmp_path / "b.npz")
    f = [0.0, 50.0, 400.0]
    assert np.array_equal(again.dynamic_stiffness(f)[0], bush.dynamic_stiffness(f)[0])
    p = bush.tunable_parameters()
    assert {"loss_scale", "rubber.G0", "rubber.Ginf", "rubber.tau", "rubber.alpha", "rubber.bulk", "rubber.rho"} <= set(p)
    D1 = bush.dynamic_stiffness([100.0])[0][0]
    bush.set_parameters({"rubber.G0": 2 * p["rubber.G0"], "rubber.Ginf": 2 * p["rubber.Ginf"], "rubber.bulk": 2 * p["rubber.bulk"],
                         "rubber.rho": 2 * p["rubber.rho"]})
    assert np.allclose(bush.dynamic_stiffness([100.0])[0][0], 2 * D1, rtol=1e-9)  # all moduli and ρ doubled
    bush.set_parameters({"loss_scale": 0.0})
    assert np.abs(bush.dynamic_stiffness([100.0])[0][0].imag).max() < 1e-12 * np.abs(D1).max()
    for bad in ({"rubber.alpha": 1.5}, {"loss_scale": -1.0}, {"rubber.nope": 1.0}):
        with pytest.raises(InputError):
            bush.set_parameters(bad)


def test_rubber_models(tmp_path):
    z = FractionalZener(G0=0.5e6, Ginf=50e6, tau=1e-6, alpha=0.3)
    g = z.shear_modulus(np.array([0.0, 1e-6, 1.0, 1e3, 1e12]))
    assert np.isclose(g[0], 0.5e6) and abs(g[-1] / 50e6 - 1) < 0.01
    assert np.all(np.diff(g.real) > 0) and np.all(g.imag[1:] > 0)
    assert np.isclose(default_rubber().poisson_ratio, 0.4995)
    path = tmp_path / "dma.csv"
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["frequency_hz", "storage_modulus_pa", "loss_factor"])
        for f in (1.0, 10.0, 100.0, 1000.0):
            gz = z.shear_modulus(f)
            w.writerow([f, gz.real, gz.imag / gz.real])
    tab = TabulatedShear.from_csv(path)
    assert np.allclose(tab.shear_modulus([1.0, 100.0]), z.shear_modulus([1.0, 100.0]), rtol=1e-12)
    assert abs(tab.shear_modulus(31.6) / z.shear_modulus(31.6) - 1) < 0.05  # log-f interpolation
    with pytest.raises(InputError, match="outside"):
        tab.shear_modulus([0.5])
    with pytest.raises(InputError, match="outside"):
        Bushing(0.01, 0.02, 0.05, tab, n_radial=2).dynamic_stiffness([10.0, 2000.0])


@pytest.mark.parametrize("kwargs, match", [
    (dict(inner_radius=0.02, outer_radius=0.02, length=0.05), "smaller than outer"),
    (dict(inner_radius=0.01, outer_radius=0.02, length=-0.05), "length"),
    (dict(inner_radius=0.0, outer_radius=0.02, length=0.05), "inner radius"),
    (dict(inner_radius=0.01, outer_radius=0.02, length=0.05, profile=Profile(top=((0.01, 0.0), (0.02, 0.03)))),
     "recess"),
    (dict(inner_radius=0.01, outer_radius=0.02, length=0.05, profile=Profile(top=((0.012, 0.0), (0.02, 0.01)))),
     "cover"),
])
def test_bad_geometry(kwargs, match):
    with pytest.raises(InputError, match=match):
        Bushing(material=default_rubber(), **kwargs)


@pytest.mark.parametrize("make, match", [
    (lambda: FractionalZener(G0=1e6, Ginf=2e6, tau=1e-6, alpha=1.0), "α"),
    (lambda: FractionalZener(G0=1e6, Ginf=2e6, tau=1e-6, alpha=0.0), "α"),
    (lambda: FractionalZener(G0=1e6, Ginf=0.5e6, tau=1e-6, alpha=0.5), "G∞"),
    (lambda: FractionalZener(G0=1e6, Ginf=2e6, tau=-1.0, alpha=0.5), "τ"),
    (lambda: ConstantLoss(G=1e6, eta=-0.1), "loss factor"),
    (lambda: ConstantLoss(G=1e6, eta=0.1, nu=0.5), "Poisson"),
    (lambda: TabulatedShear(frequency_hz=(1.0, 10.0), storage=(1e6, 1e6), loss=(1e5, -1e5)), "loss modulus"),
])
def test_bad_material(make, match):
    with pytest.raises(InputError, match=match):
        make()


def test_cli_writes_csv_and_plot(tmp_path):
    out = tmp_path / "b"
    cmd = [sys.executable, "-m", "orchestrator.cli", "bushing", "--inner-radius", "0.012", "--outer-radius", "0.03",
           "--length", "0.06", "--zener", "0.5e6,50e6,1e-12,0.2", "--fmin", "10", "--fmax", "300", "--df", "10",
           "--n-radial", "3", "--no-progress", "--out", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    with open(out / "bushing_stiffness.csv") as fh:
        rows = list(csv.DictReader(fh))
    units = {"axial": "N_per_m", "radial": "N_per_m", "torsion": "Nm_per_rad", "conical": "Nm_per_rad"}
    assert list(rows[0]) == ["frequency_hz"] + [f"{k}_{p}_{u}" for k, u in units.items() for p in ("re", "im")]
    assert len(rows) == 30 and float(rows[-1]["frequency_hz"]) == 300.0
    ref = Bushing(0.012, 0.03, 0.06, FractionalZener(G0=0.5e6, Ginf=50e6, tau=1e-12, alpha=0.2), n_radial=3)
    t = ref.terms([10.0])
    assert np.isclose(float(rows[0]["radial_re_N_per_m"]), t["radial"][0].real, rtol=1e-9)
    assert np.isclose(float(rows[0]["conical_im_Nm_per_rad"]), t["conical"][0].imag, rtol=1e-9)
    assert (out / "bushing_stiffness.png").stat().st_size > 10_000


def test_rotated_stiffness_is_the_tensor_rotation():
    """Turning a bushing (axis z) about global x mixes radial and axial stiffness as a second-order tensor:
    k_y = k_r cos²θ + k_a sin²θ, k_z = k_r sin²θ + k_a cos²θ, |k_yz| = |k_r − k_a| |sin θ cos θ|, k_x unchanged;
    and the placement the rotation adds to is the system file's (bushing 2: axis along x)."""
    from orchestrator.studies.bushing import rotated_stiffness

    bush = Bushing(0.012, 0.022, 0.06, n_radial=3)
    D = bush.dynamic_stiffness([100.0])[0]
    kr, ka, kc, kt = D[0, 0, 0], D[0, 2, 2], D[0, 4, 4], D[0, 5, 5]
    th = np.radians([0.0, 20.0, 45.0, 90.0])
    K = rotated_stiffness(D, (0, 0, 0), "x", np.degrees(th))[:, 0]
    c2, s2 = np.cos(th) ** 2, np.sin(th) ** 2
    assert np.allclose(K[:, 0, 0], kr, rtol=1e-12)
    assert np.allclose(K[:, 1, 1], kr * c2 + ka * s2, rtol=1e-12)
    assert np.allclose(K[:, 2, 2], kr * s2 + ka * c2, rtol=1e-12)
    assert np.allclose(np.abs(K[:, 1, 2]), np.abs(kr - ka) * np.abs(np.sin(th) * np.cos(th)), rtol=1e-9, atol=1e-6 * abs(kr))
    assert np.allclose(K[:, 4, 4], kc * c2 + kt * s2, rtol=1e-12)  # φ_y: conical ↔ torsion
    K2 = rotated_stiffness(D, (0, 90, 0), "z", [0.0])[0, 0]  # bushing 2 of the suspension: axis along x
    assert np.isclose(K2[0, 0], ka) and np.isclose(K2[2, 2], kr) and np.isclose(K2[3, 3], kt)


def test_cli_rotation_table(tmp_path):
    out = tmp_path / "rot"
    cmd = [sys.executable, "-m", "orchestrator.cli", "bushing", "--inner-radius", "0.012", "--outer-radius", "0.022",
           "--length", "0.06", "--n-radial", "3", "--rotate", "y", "--angles", "0:90:30", "--at-hz", "100,400",
           "--out", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    with open(out / "bushing_rotation.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4 * 2 and list(rows[0])[:4] == ["angle_deg", "frequency_hz", "k_x_re_N_per_m", "k_x_im_N_per_m"]
    t = Bushing(0.012, 0.022, 0.06, n_radial=3).terms([100.0, 400.0])
    r90 = [r for r in rows if float(r["angle_deg"]) == 90.0 and float(r["frequency_hz"]) == 400.0][0]
    assert np.isclose(float(r90["k_x_re_N_per_m"]), t["axial"][1].real, rtol=1e-9)  # turned 90° about y: x is axial
    assert np.isclose(float(r90["k_ry_re_Nm_per_rad"]), t["conical"][1].real, rtol=1e-9)
    assert (out / "bushing_rotation.png").stat().st_size > 10_000
    bad = subprocess.run(cmd[:-1] + [str(tmp_path / "bad")] + ["--angles", "0:90"], capture_output=True, text=True,
                         timeout=120)
    assert bad.returncode == 2 and "--angles" in bad.stderr and "Traceback" not in bad.stderr
    assert not (tmp_path / "bad").exists()


@pytest.mark.parametrize("extra, match", [
    (["--inner-radius", "0.03", "--outer-radius", "0.02", "--length", "0.06"], "smaller than outer"),
    (["--inner-radius", "0.01", "--outer-radius", "0.02", "--length", "0.06", "--zener", "1e6,2e6,1e-6,1.2"], "α"),
    (["--inner-radius", "0.01", "--outer-radius", "0.02", "--length", "0.06", "--shear-modulus", "1e6",
      "--loss-factor", "-0.1"], "loss factor"),
    (["--inner-radius", "0.01", "--outer-radius", "0.02", "--length", "0.06", "--fmax", "5000", "--dma", "TABLE"],
     "outside"),
])
def test_cli_bad_input(tmp_path, extra, match):
    table = tmp_path / "dma.csv"
    table.write_text("frequency_hz,storage_modulus_pa,loss_modulus_pa\n1,1e6,1e5\n1000,2e6,3e5\n")
    extra = [str(table) if x == "TABLE" else x for x in extra]
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "bushing", *extra, "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert match in proc.stderr and "Traceback" not in proc.stderr
    assert not (out / "bushing_stiffness.csv").exists()


BUSHING_FMU_SCRIPT = """
import json, os, sys
import numpy as np
from components.errors import InputError
from fmus.loader import FMUComponent
f = np.array(json.loads(sys.argv[2]))
c = FMUComponent(sys.argv[1], checks="error")
tun = c.tunable_parameters()
D1 = c.dynamic_stiffness(f)[0]
c.set_parameters({"rubber.G0": 2 * tun["rubber.G0"], "rubber.Ginf": 2 * tun["rubber.Ginf"],
                  "rubber.bulk": 2 * tun["rubber.bulk"], "rubber.rho": 2 * tun["rubber.rho"]})
D2 = c.dynamic_stiffness(f)[0]
# G0 above the old G∞ is refused on its own, accepted together with a higher G∞ in either order
c.set_parameters({"rubber.G0": 1.2 * tun["rubber.Ginf"], "rubber.Ginf": 2.4 * tun["rubber.Ginf"]})
order_free = c.tunable_parameters()["rubber.G0"] == 1.2 * tun["rubber.Ginf"]
c.set_parameters({"rubber.G0": tun["rubber.G0"], "rubber.Ginf": tun["rubber.Ginf"]})
errors = []
for bad in ({"rubber.alpha": 1.5}, {"loss_scale": -1.0}, {"rubber.nope": 1.0}, {"rubber.G0": 2 * tun["rubber.Ginf"]}):
    try:
        c.set_parameters(bad)
        errors.append("accepted")
    except InputError as exc:
        errors.append(str(exc))
out = dict(tunable=tun, errors=errors, order_free=order_free, blocks=[b.name for b in c.interfaces],
           D1=[D1.real.tolist(), D1.imag.tolist()], D2=[D2.real.tolist(), D2.imag.tolist()])
print("RESULT " + json.dumps(out), flush=True)
"""


@pytest.fixture(scope="module")
def fe_and_reduced():
    fe = Bushing(0.012, 0.03, 0.06, default_rubber(), n_radial=4)
    return fe, fe.reduced()


def test_reduced_bushing_is_the_fe_bushing_over_its_declared_range(fe_and_reduced, tmp_path):
    """The reduced form (what systems and FMUs use) against the FE bushing at random rubbers inside the
    declared range — G0, G∞ ±40 %, τ, α, K ±20 %, ρ ±8 %, loss_scale 0.6…1.4 — over 0…2 kHz: within the
    stated 1e-8; outside the range it refuses; the file form round-trips exactly."""
    from components.formats import load_component, save_component
    from components.parts.bushing_reduced import ReducedBushing

    fe, rb = fe_and_reduced
    assert isinstance(rb, ReducedBushing) and rb.validation_error <= 1e-8
    rng = np.random.default_rng(7)
    f = np.r_[0.0, np.geomspace(1.0, 2000.0, 12)]
    p0 = rb.tunable_parameters()
    worst = 0.0
    for _ in range(6):
        g = rng.uniform(0.6, 1.4)
        trial = {"rubber.G0": p0["rubber.G0"] * g, "rubber.Ginf": p0["rubber.Ginf"] * g * rng.uniform(0.8, 1.2),
                 "rubber.tau": p0["rubber.tau"] * rng.uniform(0.3, 3.0), "rubber.alpha": rng.uniform(0.17, 0.23),
                 "rubber.bulk": p0["rubber.bulk"] * rng.uniform(0.85, 1.2), "rubber.rho": p0["rubber.rho"] * rng.uniform(0.92, 1.08),
                 "loss_scale": rng.uniform(0.6, 1.4)}
        rb.set_parameters(trial)
        fe.set_parameters(trial)
        D, De = rb.dynamic_stiffness(f)[0], fe.dynamic_stiffness(f)[0]
        worst = max(worst, float((np.abs(D - De).max(axis=(1, 2)) / np.abs(De).max(axis=(1, 2))).max()))
    assert worst <= 1e-8, worst
    rb.set_parameters({"rubber.G0": 5 * p0["rubber.G0"], "rubber.Ginf": 5 * p0["rubber.Ginf"]})  # admissible …
    with pytest.raises(InputError, match="validated"):
        rb.dynamic_stiffness([100.0])  # … but outside the validated range
    rb.set_parameters(p0)
    with pytest.raises(InputError, match="validated"):
        rb.dynamic_stiffness([5000.0])
    with pytest.raises(InputError, match="α"):
        rb.set_parameters({"rubber.alpha": 1.5})
    save_component(rb, tmp_path / "rb.npz")
    again = load_component(tmp_path / "rb.npz")
    assert np.array_equal(again.dynamic_stiffness(f)[0], rb.dynamic_stiffness(f)[0])
    fe.set_parameters(p0)


def test_shear_modulus_variants_equal_the_direct_solve(fe_and_reduced):
    """After prepare_variants (one eigen-decomposition per line and harmonic) any shear modulus — G0, G∞, τ,
    α, loss_scale at random inside the declared range — gives the direct solve's D to 1e-10 of each line's
    largest entry; a change of K or ρ falls back to the direct solve (identical); the validated range is
    still enforced; end_variants gives the direct solve back, and pickling drops the tables."""
    import pickle

    _, rb = fe_and_reduced
    p0 = rb.tunable_parameters()
    f = np.r_[0.0, np.linspace(1.0, 2000.0, 80)]
    direct = rb.dynamic_stiffness(f)[0]
    rb.prepare_variants(f)
    assert rb._spectral is not None  # in use: it passed its own check against the direct solve
    rng = np.random.default_rng(11)
    worst = 0.0
    try:
        for _ in range(8):
            g = rng.uniform(0.6, 1.4)
            trial = {"rubber.G0": p0["rubber.G0"] * g, "rubber.Ginf": p0["rubber.Ginf"] * g * rng.uniform(0.8, 1.2),
                     "rubber.tau": p0["rubber.tau"] * rng.uniform(0.3, 3.0), "rubber.alpha": rng.uniform(0.17, 0.23),
                     "loss_scale": rng.uniform(0.6, 1.4)}
            rb.set_parameters(trial)
            fast = rb.dynamic_stiffness(f)[0]
            rb.end_variants()
            ref = rb.dynamic_stiffness(f)[0]
            rb.prepare_variants(f)
            worst = max(worst, float((np.abs(fast - ref).max(axis=(1, 2)) / np.abs(ref).max(axis=(1, 2))).max()))
            assert np.array_equal(fast, np.swapaxes(fast, 1, 2))
        assert worst <= 1e-10, worst
        rb.set_parameters({"rubber.G0": p0["rubber.G0"], "rubber.bulk": 1.1 * p0["rubber.bulk"]})
        fallback = rb.dynamic_stiffness(f)[0]
        rb.end_variants()
        assert np.array_equal(fallback, rb.dynamic_stiffness(f)[0])
        rb.set_parameters(p0)
        rb.prepare_variants(f)
        rb.set_parameters({"rubber.G0": 5 * p0["rubber.G0"], "rubber.Ginf": 5 * p0["rubber.Ginf"]})
        with pytest.raises(InputError, match="validated"):
            rb.dynamic_stiffness(f)
        assert pickle.loads(pickle.dumps(rb))._spectral is None  # a pickled copy carries no spectra
    finally:
        rb.end_variants()
        rb.set_parameters(p0)
    assert np.array_equal(rb.dynamic_stiffness(f)[0], direct)


def test_many_rubber_variants_at_once_equal_one_at_a_time(fe_and_reduced):
    """variant_stiffness (a Monte Carlo batch of rubbers in one call) gives, per variant, the direct solve of
    set_parameters + dynamic_stiffness to 1e-10 of each line's largest entry, exactly symmetric, with Im D
    positive semi-definite (passive, as its docstring proves); the bushing's own parameters and D stay as
    they were; a refused or out-of-range variant is an InputError naming the bushing, before any result."""
    from components import evaluation

    _, rb = fe_and_reduced
    p0 = rb.tunable_parameters()
    f = np.r_[0.0, np.linspace(1.0, 2000.0, 60)]
    direct0 = rb.dynamic_stiffness(f)[0]
    rng = np.random.default_rng(3)
    trials = [{"rubber.G0": p0["rubber.G0"] * rng.uniform(0.7, 1.3), "loss_scale": rng.uniform(0.7, 1.3)}
              for _ in range(5)] + [{}]
    many = rb.variant_stiffness([dict(p0, **t) for t in trials], f)
    assert many.shape == (6, len(f), 12, 12)
    assert np.array_equal(many, np.swapaxes(many, -1, -2))
    assert np.linalg.eigvalsh(many[:, 1:].imag).min() >= -1e-9 * np.abs(many).max()
    for k, t in enumerate(trials):
        rb.set_parameters(dict(p0, **t))
        ref = rb.dynamic_stiffness(f)[0]
        rb.set_parameters(p0)
        err = np.abs(many[k] - ref).max(axis=(1, 2)) / np.abs(ref).max(axis=(1, 2))
        assert err.max() <= 1e-10, (k, err.max())
    assert rb.tunable_parameters() == p0 and np.array_equal(rb.dynamic_stiffness(f)[0], direct0)
    spec = rb._spectral_kept.parts[1]  # the rearranged sum is the X form of one harmonic
    G = rb.shear_modulus(f)[None] * np.array([[1.0], [0.8 + 0.1j]])
    K = rb.material.bulk_modulus
    one = np.array([evaluation.bushing_spectral_harmonic(spec, g, K) for g in G])
    fast = evaluation.bushing_spectral_many(spec, rb._spectral_kept.products[1], G, K)
    assert np.abs(fast - one).max() <= 1e-12 * np.abs(one).max()
    with pytest.raises(InputError, match="bushing .*loss_scale"):
        rb.variant_stiffness([p0, dict(p0, loss_scale=-1.0)], f)
    with pytest.raises(InputError, match="bushing .* Hz: the rubber is outside the range"):
        rb.variant_stiffness([p0, dict(p0, **{"rubber.G0": 5 * p0["rubber.G0"], "rubber.Ginf": 5 * p0["rubber.Ginf"]})], f)


def test_bushing_fmu_with_tunable_rubber(tmp_path):
    """The bushing FMU carries the reduced form and gives its D bit for bit (and the FE bushing's within
    1e-8); its rubber parameters are tunable and a bad value is refused with the parameter named."""
    import json

    from fmpy.validation import validate_fmu

    from fmus.build import build_fmu
    from fmu_process import run_script

    bush = Bushing(0.012, 0.03, 0.06, default_rubber(), n_radial=3, name="bushing1")
    path = build_fmu(bush, tmp_path, "bushing1")
    assert validate_fmu(str(path)) == []
    f = [1.0, 100.0, 450.0]
    res = run_script(BUSHING_FMU_SCRIPT, path, json.dumps(f))
    assert res["blocks"] == ["inner", "outer"]
    assert {"loss_scale", "rubber.G0", "rubber.Ginf", "rubber.tau", "rubber.alpha"} <= set(res["tunable"])
    D1 = np.array(res["D1"][0]) + 1j * np.array(res["D1"][1])
    D2 = np.array(res["D2"][0]) + 1j * np.array(res["D2"][1])
    assert np.array_equal(D1, bush.reduced().dynamic_stiffness(f)[0])
    De = bush.dynamic_stiffness(f)[0]
    assert np.abs(D1 - De).max() <= 1e-8 * np.abs(De).max()
    assert np.allclose(D2, 2 * D1, rtol=1e-9)
    assert "rubber.alpha" in res["errors"][0] and "α" in res["errors"][0]
    assert "loss_scale" in res["errors"][1]
    assert "not a tunable parameter" in res["errors"][2]
    assert "rubber.G0" in res["errors"][3] and "G∞" in res["errors"][3]  # above G∞ on its own: refused
    assert res["order_free"]  # … but taken with a higher G∞, whichever comes first


VARIANTS_FMU_SCRIPT = """
import json, sys
import numpy as np
from fmus.loader import FMUComponent
paths, f, trials = json.loads(sys.argv[1]), np.array(json.loads(sys.argv[2])), json.loads(sys.argv[3])
out = {}
for kind, path in paths.items():
    c = FMUComponent(path, checks="error")
    p0 = c.tunable_parameters()
    direct = c.dynamic_stiffness(f)[0]
    c.prepare_variants(f)
    fast = []
    for t in trials:
        c.set_parameters(dict(p0, **t))
        fast.append(c.dynamic_stiffness(f)[0])
    c.end_variants()
    c.set_parameters(p0)
    again = c.dynamic_stiffness(f)[0]
    out[kind] = dict(fast=[[D.real.tolist(), D.imag.tolist()] for D in fast], same=bool(np.array_equal(again, direct)))
    c.close()
print("RESULT " + json.dumps(out), flush=True)
"""


def test_bushing_fmus_take_rubber_variants_from_per_line_spectra(fe_and_reduced, tmp_path):
    """Both FMU kinds with ``rubber_variants`` on (what a sweep over a bushing's rubber switches on) give the
    direct solve's D to 1e-10 of each line's largest entry for random G0, G∞ and loss_scale — from their
    per-line spectra (not bit-equal to the direct solve, so in use); another bulk modulus and density than
    those of the switching on is solved directly (the pythonfmu kind then bit for bit the in-process one);
    switched off, the direct solve bit for bit again."""
    import json

    from fmus.build import build_fmu
    from fmu_process import run_script

    _, rb = fe_and_reduced
    p0 = rb.tunable_parameters()
    f = [0.0, 1.0, 37.0, 250.0, 999.0, 2000.0]
    rng = np.random.default_rng(5)
    trials = []
    for _ in range(3):
        g = rng.uniform(0.7, 1.3)
        trials.append({"rubber.G0": p0["rubber.G0"] * g, "rubber.Ginf": p0["rubber.Ginf"] * g * rng.uniform(0.9, 1.1),
                       "loss_scale": rng.uniform(0.7, 1.3)})
    trials.append({"rubber.bulk": 1.1 * p0["rubber.bulk"], "rubber.rho": 0.95 * p0["rubber.rho"]})
    refs = []
    try:
        for t in trials:
            rb.set_parameters(dict(p0, **t))
            refs.append(rb.dynamic_stiffness(f)[0])
    finally:
        rb.set_parameters(p0)
    paths = {k: str(build_fmu(rb, tmp_path / k, "bushing_v", native=k == "native")) for k in ("python", "native")}
    res = run_script(VARIANTS_FMU_SCRIPT, json.dumps(paths), json.dumps(f), json.dumps(trials))
    for kind, r in res.items():
        assert r["same"], kind
        for k, (D, ref) in enumerate(zip(r["fast"], refs)):
            D = np.array(D[0]) + 1j * np.array(D[1])
            err = (np.abs(D - ref).max(axis=(1, 2)) / np.abs(ref).max(axis=(1, 2))).max()
            assert err <= 1e-10, (kind, err)
            if k < 3:
                assert not np.array_equal(D, ref), kind  # the spectra, not the direct solve
            elif kind == "python":
                assert np.array_equal(D, ref)  # another K and ρ: the direct solve


def test_degenerate_wall_is_refused_before_meshing(tmp_path):
    """A 0.1 µm rubber wall would need ~4e7 section elements (it once exhausted 24 GB): refused at once,
    naming the wall, the element count and the limit; nothing written."""
    import subprocess
    import sys

    from components.errors import InputError
    from components.parts.bushing import Bushing

    with pytest.raises(InputError, match=r"a 1e-07 m rubber wall .* needs 4.32e\+07 section elements"):
        Bushing(0.012, 0.0120001, 0.06)
    out = tmp_path / "b"
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "bushing", "--inner-radius", "0.012",
                           "--outer-radius", "0.0120001", "--length", "0.06", "--fmax", "20", "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "section elements" in proc.stderr and "Traceback" not in proc.stderr
    assert not out.exists() or not any(out.iterdir())
    with pytest.MonkeyPatch.context() as mp:  # the limit the user can raise
        mp.setenv("UCI_MAX_ELEMENTS", "1000")
        with pytest.raises(InputError, match="needs 2.16e\\+03 section elements .* more than the limit 1e\\+03"):
            Bushing(0.012, 0.014, 0.06, n_radial=6)
        mp.setenv("UCI_MAX_ELEMENTS", "lots")
        with pytest.raises(InputError, match="UCI_MAX_ELEMENTS='lots': expected a whole number"):
            Bushing(0.012, 0.022, 0.06)


def test_generated_meshes_are_refused_before_allocation(monkeypatch):
    """A mistyped element size (0.2 mm for a 0.4 m arm) is refused at once, naming the size, the cell
    count and the limit; UCI_MAX_ELEMENTS raises the limit."""
    from components.errors import InputError
    from components.fe.mesh import box_union_mesh

    with pytest.raises(InputError, match=r"h = 1e-06, 1e-06, 1e-06 m asks for 8e\+15 grid cells"):
        box_union_mesh([("a", (0, 0, 0), (0.2, 0.2, 0.2))], 1e-6)
    with pytest.raises(InputError, match="more than the limit 100"):
        box_union_mesh([("a", (0, 0, 0), (0.2, 0.2, 0.2))], 0.02, max_cells=100)
    monkeypatch.setenv("UCI_MAX_ELEMENTS", "2000")
    assert box_union_mesh([("a", (0, 0, 0), (0.2, 0.2, 0.2))], 0.02).mesh.nelements == 1000


def test_cli_negative_scientific_number_is_a_value(tmp_path):
    """``--shear-modulus -1e6`` reaches the model's own check (argparse alone took it for an option)."""
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "bushing", "--inner-radius", "0.012",
                           "--outer-radius", "0.022", "--length", "0.06", "--shear-modulus", "-1e6",
                           "--out", str(tmp_path / "b")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "shear modulus G=-1000000.0 must be > 0" in proc.stderr


def test_one_rubber_variants_rule_in_process_and_in_the_fmu_runtime(fe_and_reduced, monkeypatch):
    """In process and in the pythonfmu runtime (whose numbers the native C code reproduces, with the rule's
    constants from the header generated out of the same module) the shortcut follows one rule: every
    line is checked against its direct solve at its first shear modulus — a line that fails keeps the
    direct solve, bit for bit, while the others use their spectra — and checked again only where |G|/K
    falls below SPECTRAL_RECHECK times the smallest checked (an 8 % softer rubber: no check; 4.2× softer:
    the lines still on their spectra again)."""
    from components import evaluation
    from fmus import resource, runtime

    _, rb = fe_and_reduced
    p0 = rb.tunable_parameters()
    f = np.array([37.0, 250.0, 999.0, 1500.0])
    steps = [(1.9, [True, False, True, True]), (1.75, []), (0.45, [True, True, True])]  # line 1 fails its check
    trials = [dict(p0, **{"rubber.G0": p0["rubber.G0"] * g, "rubber.Ginf": p0["rubber.Ginf"] * g}) for g, _ in steps]
    refs = []
    for t in trials:
        rb.set_parameters(t)
        refs.append(rb.dynamic_stiffness(f)[0])
    rb.set_parameters(p0)
    agrees, queue = evaluation.spectral_agrees, []

    def verdicts(fast, ref):  # the true check, then the verdict this test prescribes, line by line in order
        assert agrees(fast, ref).all()
        assert len(queue) >= len(np.atleast_3d(ref)), "a check the rule does not call for"
        return np.array([queue.pop(0) for _ in range(len(ref))])

    monkeypatch.setattr(evaluation, "spectral_agrees", verdicts)
    fmu = runtime.model_of(resource.records(rb)[0])
    fmu.set_variants(True)
    rb.prepare_variants(f)
    try:
        for (g, want), t, ref in zip(steps, trials, refs):
            for path in ("in process", "runtime"):
                queue[:] = want
                if path == "in process":
                    rb.set_parameters(t)
                    D = rb.dynamic_stiffness(f)[0]
                else:
                    for k in ("rubber.G0", "rubber.Ginf"):
                        assert fmu.set(k, t[k]) is None
                    D = np.array([fmu.line(x)[0] for x in f])
                assert queue == [], (path, g, "a check the rule calls for was not made")
                assert np.array_equal(D[1], ref[1]), path  # the failing line: its direct solve
                assert not np.array_equal(D[[0, 2, 3]], ref[[0, 2, 3]]), path  # the others: their spectra
                assert (np.abs(D - ref).max(axis=(1, 2)) / np.abs(ref).max(axis=(1, 2))).max() <= 1e-10
    finally:
        rb.end_variants()
        rb.set_parameters(p0)
