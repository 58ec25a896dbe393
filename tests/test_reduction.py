"""Craig–Bampton and CB-UCI against exact condensations and closed forms."""
import numpy as np
import pytest

from components import checks
from components.errors import InputError, ModelError
from components.fe import FEModel
from components.fe.interfaces import make_interface, rigid_modes
from components.fe.materials import Material
from components.fe.mesh import box_union_mesh
from components.reduction import Substructure, craig_bampton, frequency_response

STEEL = Material("steel", E=210e9, nu=0.3, rho=7800.0, eta=0.02)


def _bar_sub(fixed=False, nu_split=False):
    """Steel bar with UCIs at both ends (optionally its x=0 end fixed instead)."""
    boxes = [("a", (0, 0, 0), (0.1, 0.04, 0.02)), ("b", (0.1, 0, 0), (0.2, 0.04, 0.02))]
    mats = {"a": STEEL, "b": STEEL.with_(eta=0.1) if nu_split else STEEL}
    model = FEModel(box_union_mesh(boxes, 0.02), mats, order=2)
    right = make_interface(model, "right", where=lambda x, y, z: np.isclose(x, 0.2), ref_point=[0.2, 0.02, 0.01])
    if fixed:
        return Substructure("bar", model, [right], fixed=model.nodes_where(lambda x, y, z: np.isclose(x, 0)))
    left = make_interface(model, "left", where=lambda x, y, z: np.isclose(x, 0.0), ref_point=[0.0, 0.02, 0.01])
    load = model.traction_load(lambda x, y, z: np.isclose(z, 0.02) & (x > 0.05) & (x < 0.15), [0, 0, 100.0])
    return Substructure("bar", model, [left, right], loads={"top": load})


def _exact_schur(sub, f_hz, load="top"):
    """Dense condensation of the unreduced A(ω) onto all interface DOFs (reference)."""
    m = sub.model
    free = sub.free_dofs()
    pos = -np.ones(m.ndof, int)
    pos[free] = np.arange(free.size)
    s = np.concatenate([pos[FEModel.dofs_of(i.nodes)] for i in sub.interfaces])
    i = np.setdiff1d(np.arange(free.size), s)
    w2 = (2 * np.pi * f_hz) ** 2
    A = (m.K + 1j * m.K_eta - w2 * m.M)[free][:, free].toarray()
    f = sub.loads[load][free] if load in sub.loads else np.zeros(free.size)
    X = np.linalg.solve(A[np.ix_(i, i)], np.column_stack([A[np.ix_(i, s)], f[i]]))
    D = A[np.ix_(s, s)] - A[np.ix_(s, i)] @ X[:, :-1]
    T = -(f[s] - A[np.ix_(s, i)] @ X[:, -1])
    return D, T


def test_constraint_modes_satisfy_eq_4_5():
    sub = _bar_sub()
    red = craig_bampton(sub, "uci", modes=5)
    psi = red.basis[:, : red.n_dofs]
    K = sub.model.K[red.free_dofs][:, red.free_dofs]
    r = K @ psi  # static modes: reactions only on Σ, zero on Λ (Eq 4.4)
    on_sigma = np.zeros(len(red.free_dofs), bool)
    pos = -np.ones(sub.model.ndof, int)
    pos[red.free_dofs] = np.arange(len(red.free_dofs))
    for i in sub.interfaces:
        on_sigma[pos[FEModel.dofs_of(i.nodes)]] = True
    assert np.abs(r[~on_sigma]).max() < 1e-9 * np.abs(r[on_sigma]).max()
    # Ψ_Σ is the rigid motion of each interface
    left = sub.interfaces[0]
    assert np.allclose(psi[pos[FEModel.dofs_of(left.nodes)], :6], rigid_modes(sub.model.nodes[left.nodes], left.ref_point))


@pytest.mark.parametrize("f_hz", [0.0, 700.0, 4000.0])
def test_classic_cb_all_modes_equals_exact_condensation(f_hz):
    sub = _bar_sub()
    red = craig_bampton(sub, "nodal", modes="all")
    D, T = red.dynamic_stiffness([f_hz], "top")
    D_ref, T_ref = _exact_schur(sub, f_hz)
    assert np.linalg.norm(D[0] - D_ref) < 1e-9 * np.linalg.norm(D_ref)
    assert np.linalg.norm(T[0] - T_ref) < 1e-9 * np.linalg.norm(T_ref)


@pytest.mark.parametrize("nonuniform", [False, True])
def test_uci_all_modes_is_rigid_projection_of_exact_condensation(nonuniform):
    sub = _bar_sub(nu_split=nonuniform)
    red = craig_bampton(sub, "uci", modes="all")
    assert red.diagonal is (not nonuniform)
    f = 2500.0
    D, T = red.dynamic_stiffness([f], "top")
    D_ref, T_ref = _exact_schur(sub, f)
    P = np.zeros((D_ref.shape[0], 12))
    n0 = 0
    for k, i in enumerate(sub.interfaces):
        psi = rigid_modes(sub.model.nodes[i.nodes], i.ref_point, i.axes)
        P[n0:n0 + len(psi), 6 * k:6 * k + 6] = psi
        n0 += len(psi)
    assert np.linalg.norm(D[0] - P.T @ D_ref @ P) < 1e-9 * np.linalg.norm(D[0])
    assert np.linalg.norm(T[0] - P.T @ T_ref) < 1e-9 * np.linalg.norm(T[0])


def test_model_checks_pass_on_a_free_component():
    sub = _bar_sub()
    red = craig_bampton(sub, "uci", modes=10)
    D0, _ = red.dynamic_stiffness([0.0])
    checks.rigid_body(D0[0].real, red.interfaces).require()
    D, _ = red.dynamic_stiffness(np.linspace(10, 3000, 7))
    checks.reciprocity(D).require()
    checks.passivity(D).require()


def test_model_checks_fail_on_broken_models():
    grounded = craig_bampton(_bar_sub(fixed=True), "uci", modes=10)
    D0, _ = grounded.dynamic_stiffness([0.0])
    assert not checks.rigid_body(D0[0].real, grounded.interfaces).passed  # grounded: not free
    red = craig_bampton(_bar_sub(), "uci", modes=10)
    red.Se_bb = -red.Se_bb  # an active (negative loss) component
    red.Se_ii = -red.Se_ii
    D, _ = red.dynamic_stiffness([500.0])
    with pytest.raises(ModelError, match="passivity"):
        checks.passivity(D).require()
    D[0, 0, 1] += 0.01 * np.abs(D[0]).max()
    assert not checks.reciprocity(D).passed


def test_cheap_passivity_proof_agrees_with_the_eigenvalues():
    """checks.passive_within (one Cholesky) never passes a line whose activity (eigenvalues) is above the
    tolerance, and passes the passive ones: random symmetric D with Im D shifted to a chosen activity."""
    rng = np.random.default_rng(3)
    n, tol = 12, 1e-6
    for target in (-1e-3, -1e-5, 0.0, 2e-7, 9e-7, 1.1e-6, 1e-5, 1e-2):
        A = rng.normal(size=(40, n, n))
        B = rng.normal(size=(40, n, n))
        R, H = A + np.swapaxes(A, 1, 2), B @ np.swapaxes(B, 1, 2)
        lo = np.linalg.eigvalsh(H)[:, 0]
        scale = np.maximum(np.abs(np.linalg.eigvalsh(R)).max(axis=1), np.linalg.eigvalsh(H)[:, -1])
        H = H - (lo + target * scale)[:, None, None] * np.eye(n)  # λ_min(Im D) = −target·scale
        D = R + 1j * H
        act = checks.activity_per_line(D)
        assert checks.passive_within(D, tol) <= bool(act.max() < tol)  # never a false pass
        if act.max() <= -1e-5:
            assert checks.passive_within(D, tol)  # clearly passive lines are proven so


def test_cantilever_bending_frequencies_match_euler_bernoulli():
    L, b, h = 1.0, 0.04, 0.02
    model = FEModel(box_union_mesh([("beam", (0, 0, 0), (L, b, h))], (0.04, 0.02, 0.02)), STEEL, order=2)
    sub = Substructure("beam", model, [], fixed=model.nodes_where(lambda x, y, z: np.isclose(x, 0)))
    red = craig_bampton(sub, "uci", modes=8)
    f_fe = np.sqrt(red.omega2) / (2 * np.pi)
    E, rho = STEEL.E, STEEL.rho
    beta = np.array([1.875104, 4.694091])
    f_weak = beta**2 / (2 * np.pi * L**2) * np.sqrt(E * b * h**3 / 12 / (rho * b * h))
    f_strong = beta**2 / (2 * np.pi * L**2) * np.sqrt(E * h * b**3 / 12 / (rho * b * h))
    for f_eb in (f_weak[0], f_strong[0], f_weak[1]):
        nearest = f_fe[np.argmin(np.abs(f_fe - f_eb))]
        assert abs(nearest / f_eb - 1) < 0.02, (nearest, f_eb)


def test_direct_response_equals_classic_cb_assembly(structure):
    from components.coupling import Coupling

    f = np.array([3.0, 40.0, 250.0, 900.0])
    u = frequency_response(structure.full, structure.full_fixed, f, structure.full_load)
    Mc, m = structure.full.region_mass(["sub3"]), structure.cross_mass
    r_dir = np.sqrt(np.real(np.einsum("fi,fi->f", np.conj(u), (Mc @ u.T).T)) / m)
    red = {k: craig_bampton(s, "nodal", modes="all") for k, s in structure.substructures.items()}
    res = Coupling(red, structure.connections).response(f, "F")
    r_cb = np.array([red["sub3"].mass_matrix_rms(q, m) for q in res.component_coordinates("sub3")])
    assert np.allclose(r_cb, r_dir, rtol=1e-8, atol=0)
    # the recovered physical field equals the direct one at the cross's nodes too
    u_cb = red["sub3"].displacement(res.component_coordinates("sub3")[2])
    cross = structure.substructures["sub3"].model
    idx = structure.full.nodes_at(cross.nodes)
    u_dir = u[2][FEModel.dofs_of(idx)]
    assert np.linalg.norm(u_cb - u_dir) < 1e-7 * np.linalg.norm(u_dir)


def test_unconstrained_inner_problem_is_explained():
    boxes = [("a", (0, 0, 0), (0.1, 0.04, 0.02)), ("b", (0.2, 0, 0), (0.3, 0.04, 0.02))]  # two separate parts
    model = FEModel(box_union_mesh(boxes, 0.02), STEEL, order=1)
    iface = make_interface(model, "end", where=lambda x, y, z: np.isclose(x, 0.0))
    with pytest.raises(ModelError, match="rigid motion"):
        craig_bampton(Substructure("two", model, [iface]), "uci", modes=5)
    with pytest.raises(ModelError, match="neither interfaces nor fixed"):
        craig_bampton(Substructure("free", model, []), "uci", modes=5)


def test_unknown_region_and_material_names():
    md = box_union_mesh([("a", (0, 0, 0), (0.1, 0.04, 0.02))], 0.02)
    with pytest.raises(InputError, match="unknown region"):
        FEModel(md, {"a": STEEL, "rubber": STEEL})
    with pytest.raises(InputError, match="no material"):
        FEModel(box_union_mesh([("a", (0, 0, 0), (0.1, 0.04, 0.02)), ("b", (0.1, 0, 0), (0.2, 0.04, 0.02))], 0.02),
                {"a": STEEL})
    model = FEModel(md, STEEL)
    with pytest.raises(InputError, match="unknown region"):
        model.set_material("b", STEEL)
    with pytest.raises(InputError, match="Poisson"):
        Material("bad", E=1e9, nu=0.5, rho=1000)


def test_set_material_scales_stiffness_without_reassembly():
    md = box_union_mesh([("a", (0, 0, 0), (0.1, 0.04, 0.02))], 0.02)
    model = FEModel(md, STEEL)
    K1 = model.K
    model.set_material("a", STEEL.with_(E=2 * STEEL.E))
    assert abs(model.K - 2 * K1).max() < 1e-12 * abs(K1).max()
    assert np.isclose(model.mass(), STEEL.rho * 0.1 * 0.04 * 0.02)


@pytest.mark.parametrize("modes", [0, 3])
def test_static_condensation_is_exact_at_zero_frequency_for_any_truncation(modes):
    """Eq 4.5: the constraint modes alone give the exact static stiffness (Guyan), so D(0) and
    T(0) do not depend on how many inner modes are kept."""
    sub = _bar_sub()
    red = craig_bampton(sub, "nodal", modes=modes, load_modes=False)
    assert red.n_modes == modes
    D, T = red.dynamic_stiffness([0.0], "top")
    D_ref, T_ref = _exact_schur(sub, 0.0)
    assert np.linalg.norm(D[0] - D_ref) < 1e-9 * np.linalg.norm(D_ref)
    assert np.linalg.norm(T[0] - T_ref) < 1e-9 * np.linalg.norm(T_ref)


def test_load_correction_mode_restores_the_static_response():
    """With a truncated set, the static load-correction mode makes the recovered static field
    under an internal load exact (interfaces clamped): u = K_ΛΛ⁻¹ f_Λ. Without it, the
    discarded modes' static flexibility is missing."""
    sub = _bar_sub()
    free = sub.free_dofs()
    iface = np.concatenate([FEModel.dofs_of(i.nodes) for i in sub.interfaces])
    inner = np.setdiff1d(free, iface)
    K = sub.model.K
    exact = np.zeros(sub.model.ndof)
    exact[inner] = np.linalg.solve(K[inner][:, inner].toarray(), sub.loads["top"][inner])
    exact = exact / (1 + 1j * STEEL.eta)  # hysteretic: the static stiffness is (1 + iη)K
    errs = {}
    for load_modes in (True, False):
        red = craig_bampton(sub, "uci", modes=2, load_modes=load_modes)
        q = red.recover(0.0, np.zeros(red.n_dofs), "top")
        u = red.displacement(q)
        errs[load_modes] = np.linalg.norm(u - exact) / np.linalg.norm(exact)
    assert errs[True] < 1e-9
    assert errs[False] > 1e-3
