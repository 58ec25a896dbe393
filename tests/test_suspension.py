"""The suspension system: components, assembly with placements, power, energy balance,
orientation invariances, FMUs = in-process, sweeps (local, Dask, resume) and bad input."""
import csv
import os
import subprocess
import sys

import numpy as np
import pytest

from components import checks
from components.errors import InputError, ModelError
from components.parts import car_body, link_arm
from components.reduction import exact_dynamic_stiffness, reduce_uci

COARSE = """
name = "coarse-suspension"
receiver = "car"
connections = [["arm.eye1", "bushing1.outer"], ["bushing1.inner", "car.mount1"],
               ["arm.eye2", "bushing2.outer"], ["bushing2.inner", "car.mount2"]]
[frequencies]
start = {start}
stop = 500.0
step = 7.0
[components.arm]
model = "link_arm"
parameters = {{ mesh_size = 0.02 }}
[components.bushing1]
model = "bushing"
parameters = {{ inner_radius = 0.012, outer_radius = 0.022, length = 0.06, n_radial = 3 }}
[components.bushing2]
model = "bushing"
parameters = {{ inner_radius = 0.012, outer_radius = 0.022, length = 0.06, n_radial = 3 }}
placement = {{ position = [0.0, 0.4, 0.0], angles_deg = [0.0, 90.0, 0.0] }}
[components.car]
model = "car_body"
parameters = {{ mesh_size = [0.05, 0.025, 0.025] }}
[[loads]]
name = "x"
component = "arm"
case = "x"
[[loads]]
name = "y"
component = "arm"
case = "y"
"""


@pytest.fixture(scope="module")
def system_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("system")  # parts come from the session's cache (conftest), subprocesses too
    p = d / "coarse.toml"
    p.write_text(COARSE.format(start=1.0))
    return p


@pytest.fixture(scope="module")
def base_model(system_file):
    from orchestrator.model import build_system

    m = build_system(str(system_file), progress=False)
    yield m
    m.close()


@pytest.fixture
def model(base_model):
    """A fresh copy of the coarse suspension for each test (1 ms): a test that tunes or turns it changes
    nothing another test sees."""
    import copy

    return copy.deepcopy(base_model)


@pytest.fixture(scope="module")
def nominal(base_model):
    return base_model.evaluate()


def _rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def test_steel_parts_against_unreduced_fe():
    """CB-UCI D(ω) of the arm and the car body vs the exact condensation of their unreduced FE
    models; and the car body looks like a car body (modes in 0–500 Hz, 1e6–1e8 N/m at the mounts)."""
    f = [20.0, 250.0, 500.0]
    for mod, h, limit, tol in ((link_arm, 0.02, 4000.0, 1e-3), (car_body, (0.05, 0.025, 0.025), 2000.0, 5e-3)):
        sub = mod.build(h=h)
        red = reduce_uci(sub, limit)
        De, Dr = exact_dynamic_stiffness(sub, f), red.dynamic_stiffness(f)[0]
        for k in range(len(f)):
            assert _rel(Dr[k], De[k]) < tol, (mod.__name__, f[k], _rel(Dr[k], De[k]))
        checks.reciprocity(Dr).require()
        checks.passivity(Dr).require()
        if mod is link_arm:  # the thin-walled mesh carries the exact mass of the design's boxes and holes
            assert abs(sub.model.mass() - link_arm.mass(link_arm.design())) < 1e-9 * sub.model.mass()
        if mod is car_body:
            fb = np.arange(100.0, 501.0, 10.0)
            D = red.dynamic_stiffness(fb)[0]
            for i in (0, 1, 2, 6, 7, 8):  # translational driving points of both mounts
                mean = np.exp(np.mean(np.log(np.abs(D[:, i, i]))))
                assert 1e6 <= mean <= 1e8, (i, mean)
            n500 = np.sum(np.sqrt(red.omega2) / (2 * np.pi) < 500.0)
            assert 15 <= n500 <= 30, n500  # the ladder body's clamped-mount modes below 500 Hz (docs: 23)


def test_default_parts_have_their_documented_properties():
    """docs/suspension.md, 'Default parts': each computed property inside the range stated for real parts."""
    from components.parts.bushing import Bushing
    from orchestrator.system import load_system

    spec = load_system("suspension").components
    arm = link_arm.design(spec["arm"].parameters.get("design", link_arm.PARAMETERS["design"]))
    assert 2.0 <= link_arm.mass(arm) <= 4.0  # pressed-steel / forged link arms of ~0.4 m
    assert 0.002 <= arm.member_wall <= 0.004 and 0.003 <= arm.eye_wall <= 0.005
    eye = link_arm.STEEL.rho * ((2 * (arm.bore + arm.eye_wall)) ** 2 - (2 * arm.bore) ** 2) * arm.eye_length
    assert 0.3 <= eye <= 0.45, eye  # a tube eye of 3–5 mm wall
    assert abs(link_arm.mass(link_arm.design("solid_bar")) - 11.31) < 0.01  # the first stand-in, kept by name
    for b in ("bushing1", "bushing2"):
        g = spec[b].parameters
        terms = Bushing(g["inner_radius"], g["outer_radius"], g["length"]).terms([100.0])
        radial, axial = abs(terms["radial"][0]), abs(terms["axial"][0])
        assert 5e6 <= radial <= 15e6, radial  # suspension link bushings at 100 Hz
        assert 5.0 <= radial / axial <= 15.0, radial / axial
        assert abs(g["outer_radius"] - arm.bore) < 1e-12  # the bushing fills the arm's eye
    eta = spec["car"].parameters.get("loss_factor", car_body.PARAMETERS["loss_factor"])
    assert 0.03 <= eta <= 0.05  # a trimmed body


def test_energy_balance(model, nominal):
    """Power injected by the traction = power dissipated in arm, bushings and car body."""
    from components.coupling import interface_transform

    res, arm = nominal, model.components["arm"]
    f, w = res.f_hz, 2 * np.pi * res.f_hz
    cp = res.component_power()
    Tc = interface_transform(arm.interfaces, model.placements["arm"].R)
    Se = np.block([[arm.Se_bb, arm.Se_bi], [arm.Se_bi.T, np.diag(arm.Se_ii) if arm.diagonal else arm.Se_ii]])
    for li, ld in enumerate(model.spec.loads):
        Ul = res.response.motion("arm")[:, :, li] @ Tc.T
        g = arm.load_vector(ld.case)
        inj, diss = np.zeros(len(f)), np.zeros(len(f))
        for k in range(len(f)):
            q = arm.recover(f[k], Ul[k], ld.case)
            inj[k] = 0.5 * np.real(g @ np.conj(1j * w[k] * q))
            diss[k] = 0.5 * w[k] * np.real(np.conj(q) @ Se @ q)
        others = sum(cp[n][:, li] for n in ("bushing1", "bushing2", "car"))
        assert np.all(inj > 0)
        assert np.abs(inj - diss - others).max() < 1e-9 * inj.max()
        for n in ("bushing1", "bushing2", "car"):
            assert np.all(cp[n][:, li] > 0), n  # passive components only absorb
        assert np.allclose(cp["car"][:, li], res.power_total[:, li], rtol=1e-12)


def test_per_dof_power_can_be_negative_while_total_is_positive(nominal):
    P = nominal.power_dof
    assert np.all(nominal.power_total > 0)
    assert np.any(P < 0) and np.any(P.sum(axis=2) < 0)  # some DOFs (and even some paths) feed power back


def test_rotation_about_own_axis_and_180_degree_tilt(model, nominal):
    base = dict(model.placements)
    try:
        model.set_parameter("bushing1", "angle_z", 37.0)  # bushing 1's axis is global z
        assert _rel(model.evaluate().power_total, nominal.power_total) < 1e-9
        model.placements = dict(base)
        model.set_parameter("bushing1", "angle_x", 180.0)  # mid-plane-symmetric bushing: a 180° tilt is 0°
        assert _rel(model.evaluate().power_total, nominal.power_total) < 1e-9
        model.placements = dict(base)
        model.set_parameter("bushing1", "angle_x", 45.0)  # but a 45° tilt matters
        assert _rel(model.evaluate().power_total, nominal.power_total) > 0.05
    finally:
        model.placements = base


def test_orientation_changes_power_by_large_factors(model):
    """The thesis's finding that the orientation alters the power by large factors (orders of
    magnitude at some lines); where in frequency it matters most is discussed in docs/suspension.md."""
    from orchestrator.studies import orientation
    from orchestrator.sweep import evaluate_points

    pts, labels = orientation.points(model, angles=np.arange(1.0, 181.0, 15.0))
    res = evaluate_points(model, pts)
    rows = orientation.summary(model.f_hz, labels, res, ["x", "y"])
    assert max(r["max_ratio"] for r in rows) > 30
    assert all(r["median_ratio_above_200hz"] > 1.2 for r in rows)


def test_orientation_study_does_not_depend_on_how_the_nominal_orientation_is_written(model):
    """The bushings are axisymmetric about their local z: written with another nominal orientation that
    differs by a turn about that axis (bushing 1 [0, 0, 90] instead of [0, 0, 0]; bushing 2 R₀ Rz(37°)),
    the system is the same, and so is every point of the orientation study — each family a true turn about
    its global axis, R = R_axis(θ) R₀ (regression: θ added to one Euler angle; bushing 1's Ω1x rows changed by
    up to 9.1× and equalled the old Ω1y rows)."""
    from components.coupling import angles_of, rotation
    from orchestrator.studies import orientation
    from orchestrator.sweep import evaluate_points

    base = dict(model.placements)
    angles = np.array([20.0, 95.0, 160.0])
    try:
        pts, labels = orientation.points(model, angles)
        ref = evaluate_points(model, pts)
        p2 = model.placements["bushing2"]
        for comp, ang in (("bushing1", [0.0, 0.0, 90.0]), ("bushing2", angles_of(p2.R @ rotation([0.0, 0.0, 37.0])))):
            model.set_parameters(comp, dict(zip(("angle_x", "angle_y", "angle_z"), map(float, ang))))
        assert not np.allclose(model.placements["bushing2"].angles_deg, p2.angles_deg)
        pts2, labels2 = orientation.points(model, angles)
        assert labels2 == labels
        got = evaluate_points(model, pts2)
    finally:
        model.placements = base
    for key in ("power_total", "power_path"):
        assert _rel(got[key], ref[key]) < 1e-9, key


def test_condensed_re_evaluation_equals_the_full_solve(model):
    """Points that turn one bushing, both bushings, or change the body's loss factor — mixed in one list —
    give the full solve's power and target pressure to 1e-10 when the untouched components are condensed
    onto the changed ones' DOFs; a condensation whose fixed components changed is refused as stale."""
    from components.errors import ModelError
    from components.tpa import NoiseTransferFunctions
    from orchestrator.sweep import evaluate_points

    f = model.f_hz
    rng = np.random.default_rng(8)
    H = 1e-2 * (rng.normal(size=(len(f), 1, 12)) + 1j * rng.normal(size=(len(f), 1, 12)))
    pts = [{("bushing2", "angle_z"): 40.0}, {("car", "loss_scale"): 0.5}, {("bushing2", "angle_z"): 70.0},
           {("bushing1", "angle_x"): 25.0, ("bushing2", "angle_y"): 100.0}, {("bushing2", "angle_z"): 40.0},
           {("bushing1", "angle_x"): 10.0, ("car", "loss_scale"): 2.0}]
    try:
        model.ntf = NoiseTransferFunctions(f, ["driver_ear"], ["mount1", "mount2"], H)
        fast, full = evaluate_points(model, pts), evaluate_points(model, pts, condense=False)
        for k in full:
            assert _rel(fast[k], full[k]) < 1e-10, k
        assert _rel(fast["power_total"][0], fast["power_total"][4]) == 0  # the body's loss reset between
        from orchestrator.variants import Variants

        cond = Variants(model, ["bushing2"])
        model.set_parameters("car", {"loss_scale": 0.7})
        with pytest.raises(ModelError, match="stale: fixed component.*car"):
            cond.evaluate([{"bushing2": model.placements["bushing2"]}])
    finally:
        model.ntf = None
        model.set_parameters("car", {"loss_scale": 1.0})
    assert model.components["car"].tunable_parameters() == {"loss_scale": 1.0}


def test_rubber_variants_equal_direct_evaluation(model):
    """Points that change both bushings' rubber (G0, loss_scale) and angles — the reduced bushings then
    diagonalised once per line — give the power of setting each point's parameters and solving directly to
    1e-10; afterwards the bushings' D(ω) and the model's power are bit for bit what they were."""
    from orchestrator.sweep import evaluate_points

    before = model.evaluate().power_total
    D_before = {b: model.components[b].dynamic_stiffness(model.f_hz)[0] for b in ("bushing1", "bushing2")}
    for b in D_before:  # the parametric path is the one in use here (it passed its own check)
        model.components[b].prepare_variants(model.f_hz)
        assert model.components[b]._spectral is not None
        model.components[b].end_variants()
    p0 = {b: model.components[b].tunable_parameters() for b in ("bushing1", "bushing2")}
    rng = np.random.default_rng(5)
    pts = [{("bushing1", "rubber.G0"): p0["bushing1"]["rubber.G0"] * rng.uniform(0.85, 1.15),
            ("bushing1", "loss_scale"): rng.uniform(0.8, 1.2), ("bushing1", "angle_x"): rng.uniform(-3, 3),
            ("bushing2", "rubber.G0"): p0["bushing2"]["rubber.G0"] * rng.uniform(0.85, 1.15),
            ("bushing2", "angle_z"): rng.uniform(-3, 3)} for _ in range(4)]
    pts.append({("bushing2", "loss_scale"): 0.9})  # bushing 1 back to its own rubber in between
    fast = evaluate_points(model, pts)["power_total"]
    base = dict(model.placements)
    try:
        for k, pt in enumerate(pts):
            model.placements = dict(base)
            for b in p0:
                model.set_parameters(b, dict(p0[b], **{p: v for (c, p), v in pt.items() if c == b and p in p0[b]}))
                for (c, p), v in pt.items():
                    if c == b and p not in p0[b]:
                        model.set_parameter(b, p, v)
            assert _rel(fast[k], model.evaluate(check=False).power_total) < 1e-10, k
    finally:
        model.placements = base
        for b in p0:
            model.set_parameters(b, p0[b])
    assert np.array_equal(model.evaluate().power_total, before)
    for b, D in D_before.items():
        assert np.array_equal(model.components[b].dynamic_stiffness(model.f_hz)[0], D)
    with pytest.raises(InputError, match="unknown component 'bushing3'"):
        evaluate_points(model, [{("bushing3", "loss_scale"): 1.0}], condense=False)


def test_orientation_pattern_of_the_default_parts(model):
    """With parts of realistic mass and stiffness the arm's in-plane mounted resonances sit at ~70, ~240 and
    ~445 Hz, and for the x force the orientation of bushing 1 matters most above 200 Hz — the thesis's finding
    (max/min up to ~40 for x and Ω1x) — while for the y force the ~70 Hz yaw of the arm on bushing 2's axial
    stiffness dominates, which turning bushing 2 detunes (docs/suspension.md explains the layout dependence)."""
    from orchestrator.studies import orientation
    from orchestrator.sweep import evaluate_points

    pts, labels = orientation.points(model, angles=np.arange(1.0, 181.0, 15.0))
    rows = {(r["excitation"], r["angle_name"]): r
            for r in orientation.summary(model.f_hz, labels, evaluate_points(model, pts), ["x", "y"])}
    for a in ("omega1x", "omega1y"):
        r = rows[("x", a)]
        assert r["median_ratio_above_200hz"] > 2 * r["median_ratio_below_200hz"], r
        assert r["f_at_max_ratio_hz"] > 200.0, r
    assert 10.0 <= rows[("x", "omega1x")]["max_ratio_above_200hz"] <= 100.0
    assert rows[("y", "omega1x")]["median_ratio_above_200hz"] > rows[("y", "omega1x")]["median_ratio_below_200hz"]
    for a in ("omega2y", "omega2z"):
        r = rows[("y", a)]
        assert r["median_ratio_below_200hz"] > r["median_ratio_above_200hz"], r


def test_mounted_modes_of_the_default_parts(model):
    """The rigid arm on its bushings (body held): its rigid-body mass from D′ is the arm's exact mass, and the
    in-plane modes that shape the orientation result sit where docs/suspension.md says (yaw ~70 Hz, x ~240 Hz,
    y ~445 Hz: the x-translation mode above 200 Hz is what makes bushing 1's orientation matter there)."""
    from orchestrator.studies import orientation

    rows, M = orientation.mounted_modes(model)
    assert M[0, 0] == pytest.approx(link_arm.mass(link_arm.design()), rel=1e-3)
    assert np.allclose(np.diag(M)[:3], M[0, 0], rtol=1e-3)
    f = {r["dominant"]: r["frequency_hz"] for r in rows}
    assert sorted(f) == sorted(["ux", "uy", "uz", "rx", "ry", "rz"])
    assert 50 < f["rz"] < 100 and 200 < f["ux"] < 300 and 380 < f["uy"] < 500
    assert all(a["frequency_hz"] <= b["frequency_hz"] for a, b in zip(rows, rows[1:]))


def test_loss_sensitivity_points_scale_the_receiver_damping(model, tmp_path):
    """``--loss-factors``: each point sets the body's loss_scale to η / η_built, which gives the D(ω) of a body
    built with loss_factor = η (checked against one built so), and the sensitivity table is written per η."""
    from orchestrator.studies import orientation
    from orchestrator.sweep import evaluate_points

    assert orientation.receiver_loss_factor(model) == pytest.approx(car_body.PARAMETERS["loss_factor"])
    pts, labels = orientation.loss_points(model, [0.02, 0.05], angles=np.array([1.0, 91.0]))
    assert len(pts) == 2 * 8 and {lb[2] for lb in labels} == {0.02, 0.05}
    assert pts[0][("car", "loss_scale")] == pytest.approx(0.5)
    car, f = model.components["car"], np.array([60.0, 150.0, 420.0])
    try:
        car.set_parameters({"loss_scale": 0.5})
        D_half = car.dynamic_stiffness(f)[0]
    finally:
        car.set_parameters({"loss_scale": 1.0})
    built = car_body.make({"mesh_size": [0.05, 0.025, 0.025], "loss_factor": 0.02}, "car")
    assert _rel(D_half, built.dynamic_stiffness(f)[0]) < 1e-8
    res = evaluate_points(model, pts)
    files = orientation.write_loss_sensitivity(str(tmp_path), model, labels, res)
    with open(tmp_path / "loss_sensitivity.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 * 4 * 2 and {float(r["receiver_loss_factor"]) for r in rows} == {0.02, 0.05}
    assert all(float(r["max_ratio"]) >= 1.0 for r in rows)
    assert (tmp_path / files[1]).stat().st_size > 10_000
    with pytest.raises(InputError, match="loss factor"):
        orientation.run_study("suspension", str(tmp_path / "bad"), loss_factors=[-0.01])
    assert not (tmp_path / "bad").exists()


@pytest.mark.parametrize("kind", ["pythonfmu", "native"])
def test_fmus_equal_in_process(system_file, model, nominal, tmp_path, kind, monkeypatch):
    """Build the four FMUs, run the same system through them (each FMU in its own worker process): the
    pythonfmu kind runs the in-process kernels (bit for bit), the native C within round-off (the bushings'
    condensation cancels a penalty term ~1e3 larger than its result, so 1e-12 on D becomes ~1e-10 here)."""
    from orchestrator.model import build_system

    fmus = tmp_path / "fmus"
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "build", "--system", str(system_file),
                           "--out", str(fmus), "--no-progress"] + (["--native"] if kind == "native" else []),
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert sorted(os.listdir(fmus)) == ["SHA256SUMS", "arm.fmu", "bushing1.fmu", "bushing2.fmu", "car.fmu"]
    tol = 0.0 if kind == "pythonfmu" else 1e-9
    import glob

    # the FMU worker processes (and the study's) unpack into a folder of this test alone: other tests may run
    # at the same time in another process
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    monkeypatch.setenv("TMPDIR", str(scratch))
    unpacked = set(glob.glob(os.path.join(scratch, "uci_fmu_*")))
    m2 = build_system(str(system_file), progress=False, fmu_dir=str(fmus))
    try:
        assert all(type(c).__name__ == "RemoteFMU" for c in m2.components.values())
        r2 = m2.evaluate()
        assert _rel(r2.power_dof, nominal.power_dof) <= tol
        assert set(glob.glob(os.path.join(scratch, "uci_fmu_*"))) - unpacked  # the workers' unpacked FMUs
        m2.set_parameter("bushing1", "rubber.G0", 0.8e6)  # tunable through the FMU
        model.set_parameter("bushing1", "rubber.G0", 0.8e6)
        assert _rel(m2.evaluate().power_total, model.evaluate().power_total) <= tol
    finally:
        model.set_parameter("bushing1", "rubber.G0", 0.5e6)
        m2.close()
    # the workers remove the FMUs they unpacked
    assert set(glob.glob(os.path.join(scratch, "uci_fmu_*"))) <= unpacked
    if kind == "pythonfmu" and sys.platform.startswith("linux"):
        # Ctrl-C of a study running on these FMUs: one line, exit 130, only checkpoints kept, no process left
        import signal
        import time

        out = tmp_path / "orientation"
        proc = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "orientation-study", "--system",
                                 str(system_file), "--fmus", str(fmus), "--out", str(out), "--chunk-size", "2",
                                 "--no-progress"], env=_slow_chunks(tmp_path, 0.25), stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        _wait_for_chunks(out, 2, proc)
        children = _children(proc.pid)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 130 and err.strip() == "uci: interrupted", err
        assert sorted(p.name for p in out.iterdir()) == [".sweep"]
        time.sleep(0.5)
        assert children and not any(_alive(c) for c in children)
        assert set(glob.glob(os.path.join(scratch, "uci_fmu_*"))) <= unpacked


def test_target_contributions_add_up_as_phasors(model, nominal):
    """Two paths × six DOFs into the body, two targets: the contributions sum to the target pressure to
    round-off, equal NTF × the body's interface forces, interfere (Σ|c| > |p|), and leave the power alone."""
    from components.tpa import NoiseTransferFunctions

    f = model.f_hz
    rng = np.random.default_rng(5)
    H = 1e-2 * (rng.normal(size=(len(f), 2, 12)) + 1j * rng.normal(size=(len(f), 2, 12)))
    try:
        model.ntf = NoiseTransferFunctions(f, ["driver_ear", "rear"], ["mount2", "mount1"], H)
        res = model.evaluate()
    finally:
        model.ntf = None
    p, c = res.target_pressure()
    assert np.abs(c.sum(axis=2) - p).max() <= 1e-13 * np.abs(p).max()
    F = res.interface_forces()["car"]  # the body sits at the origin unturned: its axes are the global ones
    Hm = np.concatenate([H[:, :, 6:], H[:, :, :6]], axis=2)  # the body's interface order: mount1, mount2
    assert np.abs(np.einsum("ftj,fjl->ftl", Hm, F) - p).max() <= 1e-12 * np.abs(p).max()
    assert np.all(np.abs(c).sum(axis=2) > np.abs(p))
    assert np.array_equal(res.power_total, nominal.power_total)


@pytest.fixture(scope="module")
def tpa_rig(system_file, tmp_path_factory):
    """uci tpa on the coarse suspension: the arm the source, the body with a (synthetic) NTF, assembly b with
    bushing 2 turned 30°; ``run(out, *options)`` → (tpa_transfer.csv rows, identification.csv rows)."""
    from components.formats.ntf import write_ntf
    from components.tpa import NoiseTransferFunctions
    from orchestrator.cli import main
    from orchestrator.system import load_system

    d = tmp_path_factory.mktemp("tpa")
    f = load_system(str(system_file)).frequencies
    rng = np.random.default_rng(11)
    H = 1e-2 * (rng.normal(size=(len(f), 1, 12)) + 1j * rng.normal(size=(len(f), 1, 12)))
    write_ntf(NoiseTransferFunctions(f, ["driver_ear"], ["mount1", "mount2"], H), d / "ntf.csv")
    text = system_file.read_text().replace('model = "car_body"', 'model = "car_body"\nntf = "ntf.csv"')
    (d / "a.toml").write_text(text)
    (d / "b.toml").write_text(text.replace("angles_deg = [0.0, 90.0, 0.0]", "angles_deg = [0.0, 90.0, 30.0]"))
    args = ["tpa", str(d / "a.toml"), "--source", "arm", "--transfer", str(d / "b.toml"),
            "--indicators", "car.mount1,car.mount2,arm.eye1,arm.eye2.ux,arm.eye2.uy,arm.eye2.uz",
            "--validate", "arm.eye2.rx,arm.eye2.ry,arm.eye2.rz", "--no-progress"]

    def run(out, *extra, code=0):
        assert main(args + ["--out", str(d / out), *extra]) == code
        if code:
            return None
        with open(d / out / "tpa_transfer.csv") as fh:
            rows = list(csv.DictReader(fh))
        with open(d / out / "identification.csv") as fh:
            ident = list(csv.DictReader(fh))
        return rows, ident

    return dict(dir=d, f=f, args=args, run=run)


def _worst_db(rows):
    return max(abs(float(r["difference_db"])) for r in rows)


def test_blocked_forces_without_noise_are_the_models_and_predict_another_assembly(tpa_rig, capsys):
    """The model's blocked forces (−T of the arm) drive any assembly exactly; identified from 21 indicator
    DOFs without noise they are the model's and predict the power and target SPL of the assembly with
    bushing 2 turned 30° to round-off."""
    rows, ident = tpa_rig["run"]("exact", "--method", "none")
    assert {r["assembly"] for r in rows} == {"coarse-suspension"} and len(rows) == 8  # both systems share a name
    assert _worst_db(rows) < 1e-6
    assert max(float(r["f_bl_error_rel"]) for r in ident) < 1e-8


def test_regularised_blocked_forces_survive_noise(tpa_rig):
    """With 1 % noise the plain inverse misses by dB; Tikhonov (λ = 0.1 σ_max) predicts the turned assembly's
    band levels within 1.5 dB, GCV (λ per line) within 1 dB, and both beat the plain inverse on the held-out
    DOFs by 10×."""
    run, d = tpa_rig["run"], tpa_rig["dir"]
    rows, ident = run("noisy", "--noise", "0.01", "--method", "none")
    assert _worst_db(rows) > 2.0
    plain = np.median([float(r["validation_error_rel"]) for r in ident])
    rows, ident = run("tikhonov", "--noise", "0.01", "--method", "tikhonov", "--reg", "0.1")
    turned = rows[len(rows) // 2:]
    assert _worst_db(turned) < 1.5, turned
    assert np.median([float(r["validation_error_rel"]) for r in ident]) < 0.1 * plain
    for name in ("blocked_forces.h5", "blocked_forces.png"):
        assert (d / "tikhonov" / name).stat().st_size > 0
    rows, ident = run("gcv", "--noise", "0.01", "--method", "tikhonov", "--reg", "gcv")
    assert _worst_db(rows) < 1.0, rows
    assert np.median([float(r["validation_error_rel"]) for r in ident]) < 0.1 * plain


def _measured(tpa_rig):
    """The direct run's responses at the indicator DOFs (u.h5) and the model's FRFs from the source's DOFs
    (y.h5; y_bad.h5 with its inputs listed in reverse), as a test rig would deliver them."""
    import json

    import h5py

    from components.contract import DOF_NAMES
    from orchestrator import insitu
    from orchestrator.model import build_system

    d, f = tpa_rig["dir"], tpa_rig["f"]
    dofs = [f"{c}.{i}.{x}" for c, i in (("car", "mount1"), ("car", "mount2"), ("arm", "eye1"), ("arm", "eye2"))
            for x in DOF_NAMES]
    with build_system(str(d / "a.toml"), progress=False) as m:
        U = m.evaluate().U
        rows = np.concatenate([insitu.dofs(m, x) for x in dofs])
        Y = insitu.receptance(m, "arm", ["car.mount1", "car.mount2", "arm.eye1", "arm.eye2"])
    with h5py.File(d / "u.h5", "w") as h:
        h["frequency_hz"], h["response_m"] = f, U[:, rows]
        h.attrs["dofs"], h.attrs["loads"] = json.dumps(dofs), json.dumps(["x", "y"])
    inputs = [f"arm.{i}.{x}" for i in ("eye1", "eye2") for x in DOF_NAMES]
    for name, cols in (("y.h5", inputs), ("y_bad.h5", inputs[::-1])):
        with h5py.File(d / name, "w") as h:
            h["frequency_hz"], h["frf_m_per_n"] = f, Y
            h.attrs["dofs"], h.attrs["inputs"] = json.dumps(dofs), json.dumps(cols)
    with h5py.File(d / "short.h5", "w") as h:
        h["frequency_hz"], h["response_m"] = f, U[:, rows][:, :3]
        h.attrs["dofs"], h.attrs["loads"] = json.dumps(dofs[:3]), json.dumps(["x", "y"])


def test_blocked_forces_from_measured_responses_and_frfs(tpa_rig):
    """Responses (and FRFs) from files — here the direct run's and the model's — identify exactly again."""
    _measured(tpa_rig)
    d, run = tpa_rig["dir"], tpa_rig["run"]
    rows, _ = run("measured", "--method", "none", "--responses", str(d / "u.h5"))
    assert _worst_db(rows) < 1e-6
    rows, _ = run("measured_frfs", "--method", "none", "--responses", str(d / "u.h5"), "--frfs", str(d / "y.h5"))
    assert _worst_db(rows) < 1e-6


BAD_TPA = {
    "too few indicators": (lambda d: ["--indicators", "car.mount1"], "6 indicator DOFs for 12 unknowns"),
    "FRFs from other DOFs": (lambda d: ["--frfs", str(d / "y_bad.h5")], "expected the source's DOFs ['arm.eye1.ux'"),
    "responses missing DOFs": (lambda d: ["--responses", str(d / "short.h5")],
                               "no response for ['car.mount1.rx', 'car.mount1.ry'"),
}


@pytest.mark.parametrize("case", sorted(BAD_TPA))
def test_bad_tpa_inputs_are_refused_with_nothing_written(tpa_rig, capsys, case):
    from orchestrator.cli import main

    _measured(tpa_rig)
    d = tpa_rig["dir"]
    extra, message = BAD_TPA[case]
    out = d / f"bad_{case.replace(' ', '_')}"
    args = list(tpa_rig["args"])
    if extra(d)[0] == "--indicators":
        args = args[:args.index("--indicators")] + args[args.index("--indicators") + 2:]
    assert main(args + extra(d) + ["--out", str(out)]) == 2
    assert message in capsys.readouterr().err and not out.exists()


def test_targets_in_sweeps_and_the_orientation_study(model, tmp_path):
    """With NTFs on the body, sweep points carry the target pressure (equal to a direct run's), sweep.csv
    its SPL column, the orientation study a band-SPL table; a changed NTF never reuses old chunks."""
    from components.tpa import NoiseTransferFunctions, spl_db
    from orchestrator import sweep
    from orchestrator.studies import orientation

    f = model.f_hz
    rng = np.random.default_rng(3)
    H = 1e-2 * (rng.normal(size=(len(f), 1, 12)) + 1j * rng.normal(size=(len(f), 1, 12)))
    pts = [{("bushing2", "angle_z"): a} for a in (0.0, 40.0)]
    try:
        model.ntf = NoiseTransferFunctions(f, ["driver_ear"], ["mount1", "mount2"], H)
        res = sweep.run_points(model, pts, str(tmp_path / "s"), chunk_size=1, workers=1, progress=False)
        model.set_parameter("bushing2", "angle_z", 40.0)
        direct = model.evaluate().target_pressure()[0]
        model.set_parameter("bushing2", "angle_z", 0.0)
        assert np.abs(res["target_pressure"][1] - direct).max() <= 1e-12 * np.abs(direct).max()
        model.ntf = NoiseTransferFunctions(f, ["driver_ear"], ["mount1", "mount2"], 2 * H)
        again = sweep.run_points(model, pts, str(tmp_path / "s"), chunk_size=1, workers=1, progress=False)
        assert np.allclose(again["target_pressure"], 2 * res["target_pressure"])
        files = sweep.write_outputs(str(tmp_path), model, [("bushing2", "angle_z", None)], pts, again)
        assert "sweep.csv" in files
        with open(tmp_path / "sweep.csv") as fh:
            rows = list(csv.DictReader(fh))
        assert np.isclose(float(rows[1]["spl_driver_ear_db"]), spl_db(again["target_pressure"][0, 1, 0, 0]))
        opts, labels = orientation.points(model, angles=[0.0, 45.0])
        ores = sweep.run_points(model, opts, str(tmp_path / "o"), chunk_size=4, workers=1, progress=False)
        files = orientation.write_outputs(str(tmp_path / "o"), model, labels, ores, model.evaluate())
        assert "orientation_targets.csv" in files
        with open(tmp_path / "o" / "orientation_targets.csv") as fh:
            assert len(list(csv.DictReader(fh))) == len(opts) * 2  # points × loads, one target
    finally:
        model.ntf = None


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
    try:
        model.set_parameters("car", {"loss_scale": 2.0})
        changed = run_points(model, pts, out, chunk_size=1, workers=1, progress=False)
        fresh = run_points(model, pts, str(tmp_path / "fresh"), chunk_size=1, workers=1, progress=False)
    finally:
        model.set_parameters("car", {"loss_scale": 1.0})
    assert np.array_equal(changed["power_total"], fresh["power_total"])
    assert _rel(changed["power_total"], first["power_total"]) > 1e-2
    assert len(list((tmp_path / "s" / ".sweep").iterdir())) == 3


def _children(pid: int) -> list[int]:
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as fh:
                    fields = fh.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z":
                out.append(int(d))
    return out


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _slow_chunks(tmp_path, seconds: float) -> dict:
    """Environment for a ``uci sweep`` subprocess whose every chunk takes at least ``seconds`` (a
    ``sitecustomize`` on PYTHONPATH wraps the chunk evaluation in the parent and in every spawned
    worker), so a fault can be injected at a chosen point whatever the machine's speed."""
    site = tmp_path / "slow_site"
    site.mkdir(exist_ok=True)
    (site / "sitecustomize.py").write_text(
        "import time\n"
        "import orchestrator.sweep as s\n"
        "_evaluate = s.evaluate_points\n"
        f"def _slow(model, points):\n    time.sleep({seconds!r})\n    return _evaluate(model, points)\n"
        "s.evaluate_points = _slow\n")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(site)] + [p for p in [env.get("PYTHONPATH")] if p])
    return env


def _sweep_cmd(system_file, out, vary="bushing2.angle_z=0:95:5"):
    return [sys.executable, "-m", "orchestrator.cli", "sweep", str(system_file), "--vary", vary, "--workers", "2",
            "--chunk-size", "1", "--no-progress", "--out", str(out)]


def _wait_for_chunks(out, n: int, proc, timeout: float = 120.0) -> None:
    import time

    deadline = time.time() + timeout
    while len(list(out.rglob("chunk_*.npz"))) < n or (n == 0 and not _children(proc.pid)):
        assert time.time() < deadline and proc.poll() is None, "the sweep did not reach the fault point"
        time.sleep(0.05)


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
    assert sorted(p.name for p in out.iterdir()) == [".sweep", "sweep.csv", "sweep.h5", "sweep.png"]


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


@pytest.mark.parametrize("edit, match", [
    (lambda s: s.replace('["arm.eye2", "bushing2.outer"]', '["arm.eye3", "bushing2.outer"]'), "no interface 'eye3'"),
    (lambda s: s.replace('["arm.eye2", "bushing2.outer"]', '["arm.eye1", "bushing2.outer"]'), "connected twice"),
    (lambda s: s.replace(', ["bushing2.inner", "car.mount2"]', ''), "not connected"),
    (lambda s: s.replace('model = "car_body"', 'model = "car_bdy"'), "unknown model"),
    (lambda s: s.replace('angles_deg = [0.0, 90.0, 0.0]', 'angles_deg = [0.0, 900.0, 0.0]'), "angles"),
    (lambda s: s.replace('angles_deg = [0.0, 90.0, 0.0]', 'angles_deg = [0.0, "ninety", 0.0]'), "three numbers"),
    (lambda s: s.replace('position = [0.0, 0.4, 0.0]', 'position = [0.0, 0.5, 0.0]'), "apart"),
    (lambda s: s.replace("start = 1.0", "start = 0.0"), "singular at 0 Hz"),
    (lambda s: s.replace("[[loads]]", "[[loadz]]", 1), "top level: unknown key 'loadz' (did you mean 'loads'?)"),
    (lambda s: s.replace('case = "y"', 'case = "z"'), "no load case 'z'"),
    (lambda s: s.replace("step = 7.0", "step = 7.0\n[frequencies.extra"), "not valid TOML"),
    (lambda s: s.replace("[components.car]", '[components."../car"]'), "component name '../car' is not allowed"),
    (lambda s: s.replace("step = 7.0", "step = 7.0\nsteps = 3"), "[frequencies]: unknown key 'steps' (did you mean 'step'?)"),
    (lambda s: s.replace("n_radial = 3 }", 'n_radial = "six" }', 1), "parameter n_radial = 'six': expected a number (not text)"),
    (lambda s: s.replace("inner_radius = 0.012", 'inner_radius = "twelve"', 1), "inner_radius = 'twelve': expected a number"),
    (lambda s: s.replace("mesh_size = 0.02 }", 'mesh_size = "fine" }'), "mesh_size = 'fine': expected a number (not text)"),
    (lambda s: s.replace("mesh_size = [0.05, 0.025, 0.025]", "mesh_size = 0.05"), "must be three element sizes"),
    (lambda s: s.replace('name = "y"', 'name = "q/../../x"'), "load name 'q/../../x' is not allowed"),
    (lambda s: s.replace('model = "car_body"', "model = 5"), "model = 5: expected a model name"),
    (lambda s: s.replace("mesh_size = 0.02 }", "mesh_size = 0.0002 }"),
     "component 'arm' (link_arm): element size h = 0.0002, 0.0002, 0.0002 m asks for 1.56e+09 grid cells, more "
     "than the limit 2.5e+05"),
    (lambda s: s.replace("parameters = { mesh_size = 0.02 }", "parameters = 0.02"), "parameters = 0.02: expected a"),
    (lambda s: s.replace('receiver = "car"', 'receiver = ["car"]'), "receiver = ['car']: expected a string"),
    (lambda s: s.replace('case = "y"', "case = 2"), "load 'y': case = 2: expected a string"),
    (lambda s: s.replace('case = "y"', 'case = "y"\nspectrum = 5'), "load 'y': spectrum = 5: expected a string"),
    (lambda s: s.replace('case = "y"', 'case = "y"\nbrake = { pressure = "5 bar", pressure_ref = 2.5 }'),
     "load 'y': brake.pressure = '5 bar': expected a number"),
    (lambda s: s.replace('case = "y"', 'case = "y"\nspectrum = "load.csv"'), "load.csv: not a CSV file"),
    (lambda s: s.replace('[components.car]\nmodel = "car_body"', '[components.car]\nfile = "car.npz"'),
     "car.npz: array 'S_bb' has shape (11, 12)"),
])
def test_bad_system_files(tmp_path, edit, match, capsys):
    """One line naming the file, table and key, exit 2, nothing in --out (in-process: the CLI's main)."""
    from orchestrator.cli import main

    (tmp_path / "load.csv").write_bytes(b"PK\x03\x04\x00\x00 a zip, not a CSV")
    n = 12 + 4  # a damaged component file: one S_bb row missing
    np.savez(tmp_path / "car.npz", meta=np.array('{"format": "uci-component/1", "name": "car", "method": "cb-uci", '
                                                 '"interfaces": [{"name": "mount1", "ref_point": [0, 0, 0]}, '
                                                 '{"name": "mount2", "ref_point": [0, 0.4, 0]}]}'),
             S_bb=np.eye(12)[:-1], Se_bb=np.eye(12), W_bb=np.eye(12), Se_bi=np.zeros((12, n - 12)),
             W_bi=np.zeros((12, n - 12)), omega2=np.ones(n - 12), Se_ii=np.ones(n - 12))
    p = tmp_path / "bad.toml"
    p.write_text(edit(COARSE.format(start=1.0)))
    out = tmp_path / "out"
    assert main(["run", str(p), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("uci: error:") == 1 and err.strip().startswith("uci: error:"), err
    assert not out.exists()


@pytest.mark.parametrize("args, match", [
    (["--chunk-size", "0"], "--chunk-size: '0': expected a whole number ≥ 1"),
    (["--workers", "-3"], "--workers: '-3': expected a whole number ≥ 1"),
])
def test_bad_sweep_options(tmp_path, args, match):
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "sweep", "suspension", "--vary",
                           "bushing2.angle_z=0:10:10", "--out", str(tmp_path / "o")] + args,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and match in proc.stderr and not (tmp_path / "o").exists()


def test_binary_system_file_is_refused(tmp_path):
    p = tmp_path / "bin.toml"
    p.write_bytes(b"\x00\x01\xff\xfe")
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(p), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "not valid TOML: not UTF-8" in proc.stderr and "Traceback" not in proc.stderr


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


def test_singular_structure_is_refused(model):
    parts = model.parts(model.coupling)
    Dg, _ = model.coupling.assemble(parts)
    Dg[3] = 0.0
    with pytest.raises(ModelError, match=f"{model.f_hz[3]:g} Hz"):
        model.coupling.check_regular(Dg, model.f_hz)


def test_partner_routes_for_the_car_body(system_file, model, nominal, tmp_path):
    """A partner's car body as reduced matrices (.npz) or a tabulated D(ω) (HDF5) in the system file
    gives the built-in result."""
    from components.formats import save_component
    from components.formats.tables import write_hdf5
    from orchestrator.model import build_system

    car = model.components["car"]
    save_component(car, tmp_path / "car.npz")
    write_hdf5(car, model.f_hz, tmp_path / "car.h5")
    for fname in ("car.npz", "car.h5"):
        text = system_file.read_text().replace('model = "car_body"\nparameters = { mesh_size = [0.05, 0.025, 0.025] }',
                                               f'file = "{fname}"')
        assert f'file = "{fname}"' in text
        p = tmp_path / f"sys_{fname}.toml"
        p.write_text(text)
        m = build_system(str(p), progress=False)
        try:
            assert _rel(m.evaluate().power_dof, nominal.power_dof) < 1e-9, fname
        finally:
            m.close()
    res = nominal
    F = res.interface_forces()
    # force balance at every connection: the two sides' forces on a shared DOF sum to zero (no external load there)
    maps = res.response.coupling.maps
    tot = np.zeros_like(res.U)
    for n, Fc in F.items():
        tot[:, maps[n], :] += Fc
    assert np.abs(tot).max() < 1e-9 * np.abs(F["car"]).max()


@pytest.mark.parametrize("flaw", ["active", "non-reciprocal"])
def test_flawed_partner_data_is_flagged_on_every_route(system_file, model, tmp_path, flaw):
    """A partner file whose D is active (Im D ≺ 0) or not symmetric gets the same check as an FMU's: a warning
    naming the component, the line count and the worst frequency (and, where the total power into the body
    turns negative, a warning in the report and in results.h5); an error with --strict, nothing written."""
    import h5py

    from components.formats.tables import write_hdf5

    car = model.components["car"]
    write_hdf5(car, model.f_hz, tmp_path / "car.h5")
    with h5py.File(tmp_path / "car.h5", "r+") as h:
        D = h["D"][()]
        if flaw == "active":
            D = D.real - 1j * D.imag
        else:
            A = np.zeros_like(D)
            A[:, 0, 1], A[:, 1, 0] = 0.2 * D[:, 0, 0], -0.2 * D[:, 0, 0]
            D = D + A
        h["D"][...] = D
    text = system_file.read_text().replace('model = "car_body"\nparameters = { mesh_size = [0.05, 0.025, 0.025] }',
                                           'file = "car.h5"')
    p = tmp_path / "sys.toml"
    p.write_text(text)
    run = [sys.executable, "-m", "orchestrator.cli", "run", str(p), "--no-progress", "--out"]
    proc = subprocess.run(run + [str(tmp_path / "warn")], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    word = "active" if flaw == "active" else "not reciprocal"
    assert proc.stderr.startswith("uci: warning: component 'car' (file ") and "Traceback" not in proc.stderr
    assert f"car.h5): D(ω) is {word}" in proc.stderr and " lines, worst " in proc.stderr and " Hz; " in proc.stderr
    if flaw == "active":
        assert "total power into car is negative" in proc.stdout
        with h5py.File(tmp_path / "warn" / "results.h5") as h:
            assert any(b"negative" in w for w in h.attrs["warnings"])
    proc = subprocess.run(run + [str(tmp_path / "strict"), "--strict"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 2 and word in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "strict" / "power.csv").exists()


def test_frequencies_beyond_a_reduction_are_flagged(tmp_path):
    """The coarse body keeps its fixed-interface modes below 2 kHz, so it is declared valid to 2000/1.5 Hz: a
    system asking for 1.5 kHz is warned (naming the component and both ranges), and refused when strict."""
    from components.errors import UCIWarning
    from orchestrator.model import build_system

    p = tmp_path / "wide.toml"
    p.write_text(COARSE.format(start=1.0).replace("stop = 500.0\nstep = 7.0", "stop = 1501.0\nstep = 500.0"))
    with pytest.warns(UCIWarning, match=r"component 'car' \(built-in 'car_body'\) is declared valid over 0–1333.33 Hz; "
                                        r"the system asks for 1–1501 Hz"):
        build_system(str(p), progress=False).close()
    with pytest.raises(InputError, match="declared valid over"):
        build_system(str(p), progress=False, strict=True)


def test_undamped_system_and_single_line_reports(model, tmp_path):
    """A system without any damping is flagged (its power is zero, its resonances singular); a one-line run
    reports P at that line, not a zero integral with nan shares."""
    from components.errors import UCIWarning
    from orchestrator.results import run_system

    import warnings
    from dataclasses import replace

    from components.contract import interface_metadata
    from components.formats.tables import TabulatedComponent
    from orchestrator.model import System

    def tables(real):  # the model's parts as tables on its lines (the shared fixture is not touched)
        return {n: TabulatedComponent(n, interface_metadata(c.interfaces), model.f_hz,
                                      model.local(n)[0].real.astype(complex) if real else model.local(n)[0])
                for n, c in model.components.items()}

    spec = replace(model.spec, loads=[])
    with warnings.catch_warnings():
        warnings.simplefilter("error", UCIWarning)
        System(spec, tables(real=False))  # damped: silent
    with pytest.warns(UCIWarning, match="no component has damping"):
        System(spec, tables(real=True))
    q = tmp_path / "one.toml"
    q.write_text(COARSE.format(start=120.0).replace("stop = 500.0", "stop = 120.0"))
    lines = run_system(str(q), str(tmp_path / "one"), progress=False)
    assert any(ln.startswith("load x: P = ") and " W at 120 Hz; share bushing1 " in ln for ln in lines), lines
    assert not any("nan" in ln for ln in lines)


def test_sha256_pins_a_partner_file(system_file, model, tmp_path):
    """``sha256 = "…"`` on an fmu/file component: the right digest loads, another is refused by name."""
    import hashlib

    from components.formats.tables import write_hdf5
    from orchestrator.system import load_system

    write_hdf5(model.components["car"], model.f_hz, tmp_path / "car.h5")
    digest = hashlib.sha256((tmp_path / "car.h5").read_bytes()).hexdigest()
    base = system_file.read_text().replace('model = "car_body"\nparameters = { mesh_size = [0.05, 0.025, 0.025] }',
                                           'file = "car.h5"\nsha256 = "{}"')
    p = tmp_path / "pinned.toml"
    p.write_text(base.replace("{}", digest))
    assert load_system(str(p)).components["car"].file.endswith("car.h5")
    p.write_text(base.replace("{}", "0" * 64))
    with pytest.raises(InputError, match=f"component 'car': .*car.h5 has SHA-256 {digest}, not the pinned 0000"):
        load_system(str(p))
    p.write_text(base.replace("{}", "abc"))
    with pytest.raises(InputError, match="64 hexadecimal digits"):
        load_system(str(p))


def test_brake_source_drives_the_suspension(system_file, nominal, tmp_path):
    """A load scaled by a brake operating point (Eq 3.2 pressure, Eq 2.2 speed) and shaped by a load
    spectrum: powers scale with the amplitude factor squared, line by line."""
    from components.brake import combined_level_change, speed_level_change
    from orchestrator.model import build_system

    f = nominal.f_hz
    (tmp_path / "spec.csv").write_text("frequency_hz,amplitude\n0,1\n250,3\n1000,3\n")
    text = system_file.read_text().replace(
        'name = "x"\ncomponent = "arm"\ncase = "x"',
        'name = "x"\ncomponent = "arm"\ncase = "x"\nspectrum = "spec.csv"\n'
        'brake = { pressure = 5.0, pressure_ref = 2.5, gamma = 0.1, speed = 2.9, speed_ref = 1.3, n = 0.8 }')
    p = tmp_path / "brake.toml"
    p.write_text(text)
    with build_system(str(p), progress=False) as m:
        res = m.evaluate()
    dL = combined_level_change(5.0, 2.5, 0.1) + speed_level_change(2.9, 1.3, 0.8)
    shape = np.interp(f, [0, 250, 1000], [1, 3, 3])
    assert np.allclose(res.power_total[:, 0], nominal.power_total[:, 0] * 10 ** (dL / 10) * shape**2, rtol=1e-9)
    assert np.allclose(res.power_total[:, 1], nominal.power_total[:, 1], rtol=1e-12)  # load y untouched
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("pressure = 5.0", "pressure = -5.0"))
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(bad), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2 and "brake pressure must be positive" in proc.stderr
