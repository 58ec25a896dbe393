"""The cabin's acoustic model against independent references: a Helmholtz FE model of the box (scikit-fem),
closed forms (compliance of a closed box, the pressure gradient of an accelerated box, a piston on a spring
closing a tube), and the unreduced FE body."""
import numpy as np
import pytest
import scipy.sparse.linalg as spla
import skfem
from skfem.helpers import dot, grad

from components.acoustics import BoxCavity, with_cavity
from components.contract import Interface
from components.errors import InputError
from components.reduction.reduced_model import ReducedModel

CABIN = dict(origin=(0.0, 0.0, 0.0), lengths=(2.5, 1.4, 1.1))
EARS = np.array([(1.6, 0.35, 0.7), (0.65, 1.05, 0.7)])


def box_fe(lengths, h):
    """Hex2 Helmholtz matrices of the box [0, L]: K = ∫∇p·∇v, M = ∫pv, and its basis."""
    axes = [np.linspace(0, L, max(2, int(np.ceil(L / h))) + 1) for L in lengths]
    basis = skfem.Basis(skfem.MeshHex.init_tensor(*axes), skfem.ElementHex2())

    @skfem.BilinearForm
    def laplace(u, v, _):
        return dot(grad(u), grad(v))

    @skfem.BilinearForm
    def mass(u, v, _):
        return u * v

    return basis, laplace.assemble(basis).tocsc(), mass.assemble(basis).tocsc()


def test_box_modes_match_a_helmholtz_fe_model():
    cav = BoxCavity(**CABIN, f_max=400.0)
    basis, K, M = box_fe(CABIN["lengths"], 0.14)
    k2 = spla.eigsh(K, 16, M, sigma=-1.0, which="LM")[0]
    f_fe = np.sort(343.2 * np.sqrt(np.abs(k2)) / (2 * np.pi))
    assert cav.f_hz[0] == 0.0 and f_fe[0] < 1e-3
    assert np.allclose(f_fe[1:], cav.f_hz[1:16], rtol=2e-3)
    assert cav.f_hz[1] == pytest.approx(343.2 / 5.0)  # first longitudinal mode c / 2L


def floor_patch(x, y):
    """An inward floor displacement [m]: a half-sine bump over part of the floor, zero elsewhere."""
    inside = (x > 0.4) & (x < 2.0) & (y > 0.3) & (y < 1.2)
    return np.where(inside, 1e-6 * np.sin(np.pi * (x - 0.4) / 1.6) * np.sin(np.pi * (y - 0.3) / 0.9), 0.0)


def test_wall_driven_pressure_matches_a_helmholtz_fe_model():
    """p at two ears for a prescribed floor motion: the modal solution against a direct FE solve of
    ∇²p + (ω/c̃)²p = 0 with ∂p/∂n = −ρa·n on the floor, below, between and above the first modes."""
    from components.fe.solvers import SymmetricPencil

    eta = 0.1
    cav = BoxCavity(**CABIN, f_max=2000.0, eta=eta)
    g, w = np.polynomial.legendre.leggauss(400)  # c_m = ∫ ψ_m u dS on the floor, Gauss–Legendre
    x, y = 1.2 + 0.8 * g, 0.75 + 0.45 * g  # the patch [0.4, 2.0] × [0.3, 1.2]
    X, Y = np.meshgrid(x, y, indexing="ij")
    W = np.outer(w * 0.8, w * 0.45)
    u = floor_patch(X, Y)
    kx, ky = (cav.n[:, :2] * np.pi / np.array(CABIN["lengths"][:2])).T
    c = np.einsum("ij,mi,mj->m", W * u, np.cos(np.outer(kx, x)), np.cos(np.outer(ky, y)))
    f_hz = np.array([40.0, 123.0, 251.0])
    p_modal = cav.pressure(f_hz, c, EARS)

    basis, K, M = box_fe(CABIN["lengths"], 0.125)
    fb = skfem.FacetBasis(basis.mesh, basis.elem, facets=basis.mesh.facets_satisfying(lambda p: p[2] < 1e-9),
                          intorder=8)

    @skfem.LinearForm
    def wall(v, wp):
        return -cav.rho * floor_patch(wp.x[0], wp.x[1]) * v  # ∂p/∂n_out = −ρω² u_in, per ω²

    b = wall.assemble(fb)
    probe = basis.probes(EARS.T)
    pencil = SymmetricPencil([K.tocsr(), M.tocsr()])
    for k, f in enumerate(f_hz):
        w2 = (2 * np.pi * f) ** 2
        p_ref = probe @ (w2 * pencil.solve([1.0, -w2 / (cav.c**2 * (1 + 1j * eta))], b.astype(complex)))
        assert np.allclose(p_modal[k], p_ref, rtol=0.02, atol=0.01 * np.abs(p_ref).max()), f
    pencil.close()


def test_closed_box_compliance_and_accelerated_box_gradient():
    cav = BoxCavity(**CABIN, f_max=3000.0, eta=0.0)
    dV = 1e-6
    c = np.zeros(cav.n_modes)
    c[0] = dV  # a volume pushed in uniformly: p = ρc²ΔV/V everywhere, at any frequency of mode 0 alone
    assert np.allclose(cav.pressure([3.0, 50.0], c, EARS), cav.rho * cav.c**2 * dV / cav.volume, rtol=1e-12)
    centre = cav.origin + cav.lengths / 2
    H = cav.rigid_coupling(centre)
    assert abs(H[0, :]).max() == 0.0  # a rigid motion changes no volume
    f = 4.0  # far below the first mode: incompressible, ∇p = −ρa, a = −ω²δ
    for axis in range(3):
        delta = 1e-4
        p = cav.pressure([f], H[:, axis] * delta, EARS)[0]
        expect = cav.rho * (2 * np.pi * f) ** 2 * delta * (EARS[:, axis] - centre[axis])
        assert np.allclose(p, expect, rtol=0.01, atol=1e-3 * np.abs(expect).max())


def piston(k, m, eta, coupling, n_modes_ac):
    """A rigid piston on springs (six DOFs, interface 'piston') whose z translation is the floor of a cavity."""
    iface = [Interface("piston", np.zeros(3), np.eye(3), "uci", 0, 6)]
    S = np.diag([k] * 6)
    red = ReducedModel("piston", "matrices", iface, S, eta * S, np.diag([m] * 6), np.zeros((6, 0)), np.zeros((6, 0)),
                       np.zeros(0), np.zeros(0), {})
    C = np.zeros((n_modes_ac, 6))
    C[:, 2] = coupling
    return red, C


def test_a_piston_on_a_spring_closing_a_tube_matches_the_closed_form():
    """Two-way coupling: a rigid piston (area S, mass m, spring k) closing a rigid tube of length L. The air
    adds S ρ ω² cot(k̃L)/k̃ to the piston's dynamic stiffness and p(z) = A cos k̃(L − z) (1-D, exact)."""
    Lx, Ly, L = 0.05, 0.05, 1.2
    eta_air, eta_s = 0.05, 0.02
    cav = BoxCavity((0, 0, 0), (Lx, Ly, L), f_max=12000.0, eta=eta_air)
    S_area = Lx * Ly
    floor = np.where((cav.n[:, 0] == 0) & (cav.n[:, 1] == 0), S_area, 0.0)  # ∫_floor ψ_m dS
    k, m = 4.0e4, 0.05
    red, C = piston(k, m, eta_s, floor, cav.n_modes)
    z_t = 0.9
    coupled = with_cavity(red, C, cav, [(0.02, 0.03, z_t)], "p")
    f = np.array([30.0, 97.0, 210.0, 400.0])
    omega = 2 * np.pi * f
    ct = cav.c * np.sqrt(1 + 1j * eta_air)
    kt = omega / ct
    air = S_area * cav.rho * omega**2 / (kt * np.tan(kt * L))
    D_zz = k * (1 + 1j * eta_s) - omega**2 * m + air
    D = coupled.dynamic_stiffness(f)[0]
    assert np.allclose(D[:, 2, 2], D_zz, rtol=5e-3)
    assert np.allclose(D[:, 0, 0], k * (1 + 1j * eta_s) - omega**2 * m, rtol=1e-12)  # no air on the others
    u = 1 / D_zz  # per unit force
    p_ref = cav.rho * omega**2 * u / (kt * np.sin(kt * L)) * np.cos(kt * (L - z_t))
    p = coupled.output_frf(f, "p")[:, 0, 2]
    assert np.allclose(p, p_ref, rtol=1e-2)


def test_cavity_input_is_checked():
    with pytest.raises(InputError, match="lengths"):
        BoxCavity((0, 0, 0), (1.0, 0.0, 1.0), f_max=100.0)
    with pytest.raises(InputError, match="active"):
        BoxCavity((0, 0, 0), (1.0, 1.0, 1.0), f_max=100.0, eta=-0.1)
    with pytest.raises(InputError, match="> 0 Hz"):
        BoxCavity((0, 0, 0), (1.0, 1.0, 1.0), f_max=100.0).modal_factor([0.0, 10.0])


COARSE_CABIN = {"design": "floor_panel", "mesh_size": [0.1, 0.06, 0.03], "freq_limit": 800.0}


@pytest.fixture(scope="module")
def cabin_body():
    """The floor-panel body on a coarse mesh, reduced in vacuo with its cabin observations kept."""
    from components.parts import car_body as cb
    from components.reduction import reduce_uci

    d = cb.design("floor_panel")
    sub = cb.build(h=tuple(COARSE_CABIN["mesh_size"]), d=d)
    cav, targets = cb.cabin(d, f_max=1000.0)
    wall = cb.cabin_coupling(sub.model, d, cav)
    sub.outputs = wall.observations()
    red = reduce_uci(sub, COARSE_CABIN["freq_limit"], "car")
    return sub, wall, cav, np.array(list(targets.values())), red


def test_the_cabin_sees_a_rigid_body_motion_as_the_whole_enclosure_moving(cabin_body):
    from components.fe.interfaces import rigid_modes

    sub, wall, cav, _, _ = cabin_body
    R = rigid_modes(sub.model.nodes, (0.3, -0.2, 0.1))  # any rigid motion, about any point
    r = np.array([1e-4, -2e-4, 3e-4, 1e-3, -2e-3, 5e-4])
    ref = cav.origin + cav.lengths / 2
    H = cav.rigid_coupling(ref)
    u = R @ r
    fit = wall.rigid_fit @ u  # the same motion about the cavity's centre
    assert np.allclose(rigid_modes(sub.model.nodes, ref) @ fit, u, atol=1e-12)
    assert np.allclose(wall.full(u), H @ fit, rtol=1e-9, atol=1e-9 * np.abs(H @ fit).max())
    assert wall.area == pytest.approx(1.70 * 0.94)


def test_the_reduced_cabin_coupling_matches_the_unreduced_body(cabin_body):
    """The panel's coupling to the cavity through the CB-UCI reduction against the full FE body (every mount
    rigid, as in CB-UCI), unit forces at every mount DOF, below the reduction's validity (533 Hz)."""
    import scipy.linalg as sla
    import scipy.sparse as sp

    from components.fe.interfaces import rigid_modes
    from components.fe.solvers import SymmetricPencil

    sub, wall, cav, ears, red = cabin_body
    model = sub.model
    C = wall.reduced(red.outputs)
    red.outputs["cabin"] = C
    f = np.array([40.0, 150.0, 333.0])
    reduced = cav.pressure(f, red.output_frf(f, "cabin"), ears)
    g = np.concatenate([model.dofs_of(i.nodes) for i in sub.interfaces])
    inner = np.setdiff1d(np.arange(model.ndof), g)
    Tb = np.zeros((model.ndof, 12))
    Tb[g] = sla.block_diag(*[rigid_modes(model.nodes[i.nodes], i.ref_point, i.axes) for i in sub.interfaces])
    T = sp.hstack([sp.csr_matrix(Tb), sp.csr_matrix((np.ones(inner.size), (inner, np.arange(inner.size))),
                                                    shape=(model.ndof, inner.size))]).tocsr()
    pencil = SymmetricPencil([(T.T @ X @ T).tocsr() for X in (model.K, model.K_eta, model.M)])
    rhs = np.zeros((T.shape[1], 12))
    rhs[:12] = np.eye(12)
    for k, fk in enumerate(f):
        u = T @ pencil.solve([1.0, 1j, -(2 * np.pi * fk) ** 2], rhs)
        full = cav.pressure([fk], wall.full(u), ears)[0]
        assert np.abs(reduced[k] - full).max() < 0.01 * np.abs(full).max(), fk
    pencil.close()


def test_the_body_and_its_air_coupled_both_ways_is_an_exact_reduced_model(cabin_body):
    """with_cavity's block form against the direct two-way solution in the reduced coordinates,
    (A(ω) + Cᵀ diag(P_m/c_m) C) x = F, p = Ψ diag(P_m/c_m) C x; and the air changes the body."""
    _, wall, cav, ears, red = cabin_body
    C = wall.reduced(red.outputs)
    coupled = with_cavity(red, C, cav, ears, "p")
    f = np.array([20.0, 77.0, 150.0, 333.0])
    D, H = coupled.dynamic_stiffness(f)[0], coupled.output_frf(f, "p")
    assert coupled._complex_modes() is not None  # the fast path ran
    fac = cav.modal_factor(f)
    psi = cav.shapes(ears)
    D_vac = red.dynamic_stiffness(f)[0]
    for k, fk in enumerate(f):
        Z = red.S + 1j * red.S_eta - (2 * np.pi * fk) ** 2 * red.W + C.T @ (fac[k][:, None] * C)
        rhs = np.zeros((Z.shape[0], 12))
        rhs[:12] = np.eye(12)
        x = np.linalg.solve(Z, rhs)
        assert np.abs(H[k] - psi @ (fac[k][:, None] * (C @ x))).max() < 1e-8 * np.abs(H[k]).max()
        assert np.abs(D[k] - np.linalg.inv(x[:12])).max() < 1e-8 * np.abs(D[k]).max()
    # the air's stiffness on the 1 mm panel shows in the mounts' dynamic stiffness at 20 Hz, not at 333 Hz
    rel = np.abs(np.diagonal(D - D_vac, axis1=1, axis2=2)) / np.abs(np.diagonal(D_vac, axis1=1, axis2=2))
    assert rel[0].max() > 0.01 and rel[-1].max() < 0.05


def cabin_system(tmp_path, **edits):
    """The coarse suspension on a coarse floor-panel body whose receiver NTFs are its cabin model."""
    from suspension_rig import COARSE

    text = COARSE.format(start=2.0).replace("stop = 500.0", "stop = 300.0").replace("step = 7.0", "step = 4.0")
    text = text.replace('parameters = { mesh_size = [0.05, 0.025, 0.025] }',
                        'parameters = { design = "floor_panel", mesh_size = [0.17, 0.1, 0.03], freq_limit = 500.0 }'
                        '\nntf = "model"')
    text = 'targets = ["driver_ear"]\n' + text
    for old, new in edits.items():
        text = text.replace(old, new)
    p = tmp_path / "cabin.toml"
    p.write_text(text)
    return p


def test_a_system_on_the_cabin_body_writes_its_targets(tmp_path):
    import h5py

    from components.parts import car_body as cb
    from orchestrator.cli import main
    from orchestrator.model import build_system

    p = cabin_system(tmp_path)
    out = tmp_path / "out"
    assert main(["run", str(p), "--out", str(out), "--no-progress"]) == 0
    with h5py.File(out / "tpa.h5") as h:
        ntf = h["ntf_pa_per_n"][()]
        f = h["frequency_hz"][()]
    assert ntf.shape == (len(f), 1, 12) and np.all(np.isfinite(ntf))
    # the table is the body's own two-way-coupled output at the system's lines
    model = build_system(str(p), progress=False)
    car = model.components["car"]
    direct = cb.noise_transfer_functions(car, {"design": "floor_panel"}, f)
    assert np.allclose(ntf[:, 0], direct.H[:, 0], rtol=1e-12, atol=0)
    # the body's loss factor is the air's too: tuning the receiver tabulates its NTFs again
    model.set_parameters("car", {"loss_scale": 2.0})
    tuned = cb.noise_transfer_functions(car, {"design": "floor_panel"}, f)
    assert np.array_equal(model.ntf.H, tuned.select(model.ntf.targets).H)
    assert np.abs(tuned.H - direct.H).max() > 1e-3 * np.abs(direct.H).max()
    model.close()
    header = (out / "spl.csv").read_text().splitlines()[0]
    assert "driver_ear.x.spl_dba" in header and (out / "tpa_driver_ear.png").is_file()


def test_the_shipped_suspension_reports_the_spl_at_its_ears():
    """The default system's body carries its cabin (``uci run suspension`` and ``uci main`` write spl.csv); its
    ladder-body variant has none, and says so."""
    from orchestrator.system import ModelNTF, load_system

    spec = load_system("suspension")
    car = spec.components[spec.receiver]
    assert car.kind == "car_body" and car.parameters == {"design": "floor_panel"}
    assert isinstance(car.ntf, ModelNTF) and car.ntf.available == ["driver_ear", "rear_ear"]
    ladder = load_system("suspension_ladder")
    assert ladder.components["car"].ntf is None and ladder.components["car"].parameters == {}


def test_regression_an_ssp_archives_model_ntfs_do_not_go_stale(tmp_path, capsys):
    """An SSP archive of a receiver with ``ntf = "model"`` carries its NTFs as a table tabulated at export:
    tuning the receiver through the archive is refused as on the --fmus route (regression: the sweep kept the
    frozen NTFs, target pressures 42 % / 14.7 dB off a run at that loss factor); an archive that binds a
    parameter of that receiver is refused when loaded."""
    import re
    import zipfile

    from orchestrator.cli import main

    ssp = tmp_path / "cabin.ssp"
    assert main(["export-ssp", str(cabin_system(tmp_path)), "--out", str(ssp), "--no-progress"]) == 0
    assert main(["sweep", str(ssp), "--vary", "car.loss_scale=0.5:2:1.5", "--out", str(tmp_path / "sw"),
                 "--no-progress", "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert "'car': its NTFs come from its acoustic model" in err and "stale" in err and "Traceback" not in err
    assert main(["sweep", str(ssp), "--vary", "bushing1.angle_x=0:10:10", "--out", str(tmp_path / "ok"),
                 "--no-progress", "--workers", "1"]) == 0  # the rest of the system may move
    bound = tmp_path / "bound.ssp"
    with zipfile.ZipFile(ssp) as zin, zipfile.ZipFile(bound, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if item.filename == "SystemStructure.ssd":
                text = data.decode()
                car = text.index('name="car"')
                head, tail = text[:car], text[car:]
                tail = re.sub(r"(<ssv:Parameters>)", r'\1<ssv:Parameter name="loss_scale"><ssv:Real value="2.0"/>'
                              r"</ssv:Parameter>", tail, count=1)
                data = (head + tail).encode()
            zout.writestr(item, data)
    assert main(["run", str(bound), "--out", str(tmp_path / "b"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "its NTF table was tabulated from its acoustic model" in err and "loss_scale" in err


@pytest.mark.parametrize("edit, message", [
    ({'design = "floor_panel", ': ""}, "has no cabin"),
    ({'targets = ["driver_ear"]': 'targets = ["passenger_ear"]'}, "not in the receiver's acoustic model"),
    ({"start = 2.0": "start = 0.0"}, "frequencies > 0 Hz"),
    ({'model = "link_arm"': 'model = "link_arm"\nntf = "model"'}, "needs a built-in model with an acoustic model"),
])
def test_bad_cabin_model_requests_are_refused_before_any_build(tmp_path, capsys, edit, message):
    from orchestrator.cli import main

    p = cabin_system(tmp_path, **edit)
    for cmd, out in (("run", tmp_path / "out"), ("export-ssp", tmp_path / "s.ssp")):
        assert main([cmd, str(p), "--out", str(out), "--no-progress"]) == 2
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err and not out.exists(), cmd


def test_blocked_forces_recover_the_cabin_spl_of_another_assembly(tmp_path, capsys):
    """Component TPA end to end with the body's own cabin NTFs: the arm's blocked forces identified in situ
    from 21 indicator DOFs — exactly without noise, with Tikhonov (λ by GCV) under 1 % noise — predict the
    driver's-ear SPL (2–298 Hz band level) of the original assembly and of the one with bushing 2 turned 30°
    within 1e-6 dB and 1.5 dB."""
    import csv

    from orchestrator.cli import main

    a = cabin_system(tmp_path)
    b = tmp_path / "turned.toml"
    b.write_text(a.read_text().replace("angles_deg = [0.0, 90.0, 0.0]", "angles_deg = [0.0, 90.0, 30.0]"))
    args = ["tpa", str(a), "--source", "arm", "--transfer", str(b),
            "--indicators", "car.mount1,car.mount2,arm.eye1,arm.eye2.ux,arm.eye2.uy,arm.eye2.uz",
            "--validate", "arm.eye2.rx,arm.eye2.ry,arm.eye2.rz", "--no-progress"]
    for out, extra, limit in (("exact", ["--method", "none"], 1e-6),
                              ("gcv", ["--noise", "0.01", "--method", "tikhonov", "--reg", "gcv"], 1.5)):
        assert main(args + ["--out", str(tmp_path / out), *extra]) == 0
        capsys.readouterr()
        with open(tmp_path / out / "tpa_transfer.csv") as fh:
            rows = [r for r in csv.DictReader(fh) if r["quantity"] == "driver_ear_spl_db"]
        assert len(rows) >= 4 and max(abs(float(r["difference_db"])) for r in rows) < limit, rows


def test_uci_run_targets_selects_the_receivers_targets(tmp_path, capsys):
    from orchestrator.cli import main

    p = cabin_system(tmp_path, **{'targets = ["driver_ear"]\n': ""})
    out = tmp_path / "out"
    assert main(["run", str(p), "--out", str(out), "--targets", "rear_ear", "--no-progress"]) == 0
    header = (out / "spl.csv").read_text().splitlines()[0]
    assert "rear_ear.x.spl_db" in header and "driver_ear" not in header and (out / "tpa_rear_ear.png").is_file()
    for bad, message in (("passenger", "not in the receiver's acoustic model"), ("rear_ear,rear_ear", "named twice"),
                         ("../x", "target")):
        assert main(["run", str(p), "--out", str(tmp_path / "bad"), "--targets", bad, "--no-progress"]) == 2
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err and not (tmp_path / "bad").exists(), err


def test_a_freq_limit_needing_too_many_cabin_modes_is_refused_before_any_fe_work(monkeypatch):
    """The cabin's air modes grow as f³ and the coupled body's matrices are dense in them: a freq_limit that
    would need more than CABIN_MODES_MAX (1500 Hz: 5103 modes) is refused before the body is meshed, naming it."""
    from components.parts import car_body

    monkeypatch.setattr(car_body, "build", lambda *a, **k: pytest.fail("meshed before refusing"))
    with pytest.raises(InputError, match=r"component 'car'.*freq_limit = 1500 Hz needs 5103 cabin air modes.*≤ 1400 Hz"):
        car_body.make({"design": "floor_panel", "freq_limit": 1500.0}, "car")
