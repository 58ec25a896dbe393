"""The suspension system's physics: the parts against unreduced FE and their documented properties, the energy
balance, orientation invariances and patterns, condensed and rubber-variant re-evaluation equal to the full
solve, mounted modes, target contributions, a brake source, damping. Its FMU routes, TPA, sweeps and bad
input are in test_suspension_*.py."""
import csv
import re
import subprocess
import sys

import numpy as np
import pytest

from components import checks
from components.errors import InputError, ModelError
from components.parts import car_body, link_arm
from components.reduction import exact_dynamic_stiffness, reduce_uci

from suspension_rig import (  # noqa: F401  (fixtures: model needs base_model needs system_file)
    COARSE,
    _rel,
    base_model,
    model,
    nominal,
    system_file,
)


@pytest.mark.slow  # ~50 s: two unreduced FE condensations; CI runs the slow tests too (.ci/run)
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
    model.set_parameter("bushing1", "angle_z", 37.0)  # bushing 1's axis is global z
    assert _rel(model.evaluate().power_total, nominal.power_total) < 1e-9
    model.placements = dict(base)
    model.set_parameter("bushing1", "angle_x", 180.0)  # mid-plane-symmetric bushing: a 180° tilt is 0°
    assert _rel(model.evaluate().power_total, nominal.power_total) < 1e-9
    model.placements = dict(base)
    model.set_parameter("bushing1", "angle_x", 45.0)  # but a 45° tilt matters
    assert _rel(model.evaluate().power_total, nominal.power_total) > 0.05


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

    angles = np.array([20.0, 95.0, 160.0])
    pts, labels = orientation.points(model, angles)
    ref = evaluate_points(model, pts)
    p2 = model.placements["bushing2"]
    for comp, ang in (("bushing1", [0.0, 0.0, 90.0]), ("bushing2", angles_of(p2.R @ rotation([0.0, 0.0, 37.0])))):
        model.set_parameters(comp, dict(zip(("angle_x", "angle_y", "angle_z"), map(float, ang))))
    assert not np.allclose(model.placements["bushing2"].angles_deg, p2.angles_deg)
    pts2, labels2 = orientation.points(model, angles)
    assert labels2 == labels
    got = evaluate_points(model, pts2)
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
    for k, pt in enumerate(pts):
        model.placements = dict(base)
        for b in p0:
            model.set_parameters(b, dict(p0[b], **{p: v for (c, p), v in pt.items() if c == b and p in p0[b]}))
            for (c, p), v in pt.items():
                if c == b and p not in p0[b]:
                    model.set_parameter(b, p, v)
        assert _rel(fast[k], model.evaluate(check=False).power_total) < 1e-10, k
    model.placements = base  # set back by hand: the parameters' round trip must leave no trace
    for b in p0:
        model.set_parameters(b, p0[b])
    assert np.array_equal(model.evaluate().power_total, before)
    for b, D in D_before.items():
        assert np.array_equal(model.components[b].dynamic_stiffness(model.f_hz)[0], D)
    with pytest.raises(InputError, match="unknown component 'bushing3'"):
        evaluate_points(model, [{("bushing3", "loss_scale"): 1.0}], condense=False)


def test_monte_carlo_batches_equal_the_full_solve(model):
    """Points evaluated as stacked batches (both bushings' rubber and angles; then, after a point solved on
    its own that re-rubbers bushing 1 and damps the body, a batch that only turns bushing 1, which must be
    back on its base rubber)
    give the full solve's power and pressures to 1e-10; ``keep`` returns only what was asked for."""
    from components.tpa import NoiseTransferFunctions
    from orchestrator import sweep

    f = model.f_hz
    rng = np.random.default_rng(21)
    model.ntf = NoiseTransferFunctions(f, ["ear"], ["mount1", "mount2"],
                                       1e-2 * (rng.normal(size=(len(f), 1, 12)) + 1j * rng.normal(size=(len(f), 1, 12))))
    g0 = model.components["bushing1"].tunable_parameters()["rubber.G0"]
    pts = [{("bushing1", "rubber.G0"): g0 * rng.uniform(0.85, 1.15), ("bushing1", "angle_x"): rng.uniform(-3, 3),
            ("bushing2", "loss_scale"): rng.uniform(0.8, 1.2), ("bushing2", "angle_z"): rng.uniform(-3, 3)}
           for _ in range(sweep.BATCH + 3)]  # more than one batch
    pts += [{("bushing1", "rubber.G0"): 0.9 * g0, ("car", "loss_scale"): 0.8},  # solved one at a time …
            {("bushing1", "angle_x"): 4.0, ("bushing2", "loss_scale"): 1.1}]  # … then a batch: bushing 1 on its base rubber
    assert sweep._batch_run(model, pts, 0, ("bushing1", "bushing2")) == sweep.BATCH + 3
    assert sweep._batch_run(model, pts, sweep.BATCH + 3, ("bushing1", "car")) == 0
    assert sweep._batch_run(model, pts, sweep.BATCH + 4, ("bushing1", "bushing2")) == 1
    assert sweep._batch_run(model, [{("bushing1", "angle_x"): 1.0}], 0, ("bushing1",)) == 0  # placements alone
    fast = sweep.evaluate_points(model, pts, keep=("power_total", "target_pressure"))
    full = sweep.evaluate_points(model, pts, condense=False)
    assert set(fast) == {"power_total", "target_pressure"}
    for k in fast:
        assert _rel(fast[k], full[k]) < 1e-10, k
    with pytest.raises(ValueError, match="unknown result"):
        sweep.evaluate_points(model, pts[:1], keep=("power",))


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
    car.set_parameters({"loss_scale": 0.5})
    D_half = car.dynamic_stiffness(f)[0]
    car.set_parameters({"loss_scale": 1.0})  # the points below set η / η_built from the built body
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


def test_target_contributions_add_up_as_phasors(model, nominal):
    """Two paths × six DOFs into the body, two targets: the contributions sum to the target pressure to
    round-off, equal NTF × the body's interface forces, interfere (Σ|c| > |p|), and leave the power alone."""
    from components.tpa import NoiseTransferFunctions

    f = model.f_hz
    rng = np.random.default_rng(5)
    H = 1e-2 * (rng.normal(size=(len(f), 2, 12)) + 1j * rng.normal(size=(len(f), 2, 12)))
    model.ntf = NoiseTransferFunctions(f, ["driver_ear", "rear"], ["mount2", "mount1"], H)
    res = model.evaluate()
    p, c = res.target_pressure()
    assert np.abs(c.sum(axis=2) - p).max() <= 1e-13 * np.abs(p).max()
    F = res.interface_forces()["car"]  # the body sits at the origin unturned: its axes are the global ones
    Hm = np.concatenate([H[:, :, 6:], H[:, :, :6]], axis=2)  # the body's interface order: mount1, mount2
    assert np.abs(np.einsum("ftj,fjl->ftl", Hm, F) - p).max() <= 1e-12 * np.abs(p).max()
    assert np.all(np.abs(c).sum(axis=2) > np.abs(p))
    assert np.array_equal(res.power_total, nominal.power_total)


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


def test_undamped_system_and_single_line_reports(model, tmp_path):
    """A system without any damping is flagged (its power is zero, its resonances singular); a one-line run
    reports P at that line, not a zero integral with nan shares."""
    import warnings
    from dataclasses import replace

    from components.contract import interface_metadata
    from components.errors import UCIWarning
    from components.formats.tables import TabulatedComponent
    from orchestrator.model import System
    from orchestrator.results import run_system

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
    assert not any(re.search(r"\bnan\b", ln) for ln in lines), lines  # (a word: "provenance" holds it)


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
