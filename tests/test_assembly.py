"""Assembly by interface compatibility, non-conforming meshes, assembly errors."""
import numpy as np
import pytest

from components.parts import cross_structure as ts
from components.coupling import Coupling
from components.errors import InputError, InterfaceError, ModelError
from components.reduction import craig_bampton, frequency_response

F = np.array([5.0, 60.0, 300.0, 800.0])


def _rms(red, res, mass):
    return np.array([red["sub3"].mass_matrix_rms(q, mass) for q in res.component_coordinates("sub3")])


def _direct_rms(structure, f):
    u = frequency_response(structure.full, structure.full_fixed, f, structure.full_load)
    Mc = structure.full.region_mass(["sub3"])
    return np.sqrt(np.real(np.einsum("fi,fi->f", np.conj(u), (Mc @ u.T).T)) / structure.cross_mass)


def test_uci_accuracy_for_soft_blocks(structure):
    red = {k: craig_bampton(s, "uci", modes="all") for k, s in structure.substructures.items()}
    r = _rms(red, Coupling(red, structure.connections).response(F, "F"), structure.cross_mass)
    assert np.allclose(r, _direct_rms(structure, F), rtol=5e-3)


def test_non_conforming_meshes_couple_through_uci():
    """Blocks meshed finer than the cross and connectors: CB-UCI still couples them (only the
    reference points and axes must match), and the response converges to the conforming one;
    classic CB refuses the non-conforming interfaces."""
    fine = {f"sub{k}": 0.01 for k in (2, 4, 6)}
    nc = ts.build(h=0.02, e_rel=1e-4, h_sub=fine)
    conf = ts.build(h=0.02, e_rel=1e-4)
    r = {}
    for name, s in (("nc", nc), ("conf", conf)):
        red = {k: craig_bampton(sub, "uci", modes=None, freq_limit=4000) for k, sub in s.substructures.items()}
        r[name] = _rms(red, Coupling(red, s.connections).response(F, "F"), s.cross_mass)
    assert nc.substructures["sub2"].model.ndof > 2 * conf.substructures["sub2"].model.ndof
    assert np.allclose(r["nc"], r["conf"], rtol=0.03)
    red = {k: craig_bampton(sub, "nodal", modes=5) for k, sub in nc.substructures.items()}
    with pytest.raises(InterfaceError, match="conforming"):
        Coupling(red, nc.connections)


def test_assembly_input_errors(structure):
    red = {k: craig_bampton(s, "uci", modes=3) for k, s in structure.substructures.items()}
    conns = list(structure.connections)
    with pytest.raises(InputError, match="unknown component"):
        Coupling(red, conns + [("nope.a", "sub3.arm_px")])
    with pytest.raises(InputError, match="no interface"):
        Coupling(red, conns[:-1] + [("sub6.connector", "sub7.nope")])
    with pytest.raises(InputError, match="connected twice"):
        Coupling(red, conns + [("sub3.arm_px", "sub2.cross")])
    with pytest.raises(InputError, match="not connected"):
        Coupling(red, conns[:-1])
    no_mx = [c for c in conns if "sub6" not in c[0] + c[1]]
    with pytest.raises(InterfaceError, match="reference points differ"):
        Coupling(red, no_mx + [("sub3.arm_mx", "sub7.block")])


def test_singular_assembly_is_reported():
    """Two free bars joined end to end float: the assembled D is singular at 0 Hz."""
    from components.fe import FEModel
    from components.fe.interfaces import make_interface
    from components.fe.mesh import box_union_mesh
    from components.reduction import Substructure

    red = {}
    for name, x0 in (("a", 0.0), ("b", 0.2)):
        m = FEModel(box_union_mesh([(name, (x0, 0, 0), (x0 + 0.2, 0.04, 0.02))], 0.02), ts.STEEL, order=1)
        i = make_interface(m, "joint", where=lambda x, y, z: np.isclose(x, 0.2), ref_point=[0.2, 0.02, 0.01])
        red[name] = craig_bampton(Substructure(name, m, [i]), "uci", modes=4)
    with pytest.raises(ModelError, match="singular at 0 Hz"):
        Coupling(red, [("a.joint", "b.joint")]).response([0.0, 100.0])


def test_the_solve_refuses_where_the_svd_rule_refuses():
    """The singularity rule applied from the solve's own factorisation (two probe vectors) refuses exactly
    the lines the SVD rule refuses, with the same message: 600 complex-symmetric lines whose scaled smallest
    singular value spans 1e-13 … 1e-6 around SINGULAR_TOL (3e-10), each solved alone."""
    from components.coupling import SINGULAR_TOL
    from components.reduction import from_matrices

    iface = [{"name": "p", "ref_point": [0.0, 0.0, 0.0]}]
    parts = {n: from_matrices(n, np.eye(6), 1e-6 * np.eye(6), iface, eta=0.01) for n in ("a", "b")}
    cp = Coupling(parts, [("a.p", "b.p")])
    rng = np.random.default_rng(11)
    smins = np.concatenate([np.logspace(-13, -6, 500), SINGULAR_TOL * rng.uniform(0.8, 1.25, 100)])
    B = np.ones((1, 6, 1), complex)
    refused = {"svd": [], "solve": []}
    for smin in smins:
        Q = np.linalg.qr(rng.normal(size=(6, 6)) + 1j * rng.normal(size=(6, 6)))[0]
        sv = np.concatenate([[smin], rng.uniform(0.05, 1.0, 5)])
        D = (Q * sv) @ Q.T * 2e6  # Takagi form: complex symmetric, singular values sv × 2e6
        d = np.maximum(np.abs(np.diag(D)), cp.reference_scale())
        D = np.sqrt(d)[:, None] * ((Q * sv) @ Q.T) * np.sqrt(d)[None, :]  # scaled by its own d: σ_min ≈ smin
        for way, run in (("svd", lambda: cp.check_regular(D[None], np.array([50.0]))),
                         ("solve", lambda: cp.solve({"a": (D[None], np.zeros((1, 6, 1))),
                                                     "b": (np.zeros((1, 6, 6)), -B)}, [50.0]))):
            try:
                run()
                refused[way].append(None)
            except ModelError as exc:
                refused[way].append(str(exc))
    assert refused["svd"] == refused["solve"]
    n = sum(r is not None for r in refused["svd"])
    assert 0.3 * len(smins) < n < 0.9 * len(smins)  # both sides of the threshold were tried


def test_truncated_inner_modes_converge_in_the_high_band():
    """The soft-mounted cross has only a few fixed-interface modes below 2 × f_max, and its
    lightly damped elastic resonance near 750 Hz is sensitive to them: the high-band error of
    CB-UCI falls steadily as the truncation limit rises, to the all-modes level."""
    from orchestrator.studies.cms import QUICK, band_rel_diff

    s = ts.build(h=0.02, e_rel=1e-4)
    f = QUICK.log_grid[QUICK.log_grid > 600]  # 18 lines: the grid this convergence was set on
    r_dir = _direct_rms(s, f)
    errs = []
    for factor in (2, 8, 32):
        red = {k: craig_bampton(sub, "uci", modes=None, freq_limit=factor * 1000.0, keep_basis=False)
               for k, sub in s.substructures.items()}
        r = _rms(red, Coupling(red, s.connections).response(f, "F"), s.cross_mass)
        errs.append(band_rel_diff(f, r, r_dir)["high"])
    assert errs[0] > 3 * errs[1] > 9 * errs[2]
    assert errs[2] < 2e-3


def test_blockwise_assembly_and_solve_equal_the_scatter_of_all_lines(structure, monkeypatch):
    """The classic-CB test structure (mesh-sized interfaces, node maps in several runs): the assembly by runs
    of consecutive DOFs equals the scatter, and the solve in blocks of lines the solve of all at once, exactly."""
    from components import coupling

    red = {k: craig_bampton(s, "nodal", modes=5) for k, s in structure.substructures.items()}
    cp = Coupling(red, structure.connections)
    parts = {n: cp.to_global(n, *(lambda D, T: (D, T[..., None]))(*c.dynamic_stiffness(F, "F" if "F" in c.load_cases
                                                                                         else None)))
             for n, c in red.items()}
    runs = [len(coupling._runs(m)) for m in cp.maps.values()]
    assert 1 < max(runs) <= coupling.RUNS_BY_SLICE  # by slices, some component in several runs
    ref_D, ref_r = cp.assemble(parts)
    U = cp.solve(parts, F)
    monkeypatch.setattr(coupling, "RUNS_BY_SLICE", 0)  # scatter only
    D, r = cp.assemble(parts)
    assert np.array_equal(D, ref_D) and np.array_equal(r, ref_r)
    monkeypatch.setattr(coupling, "BLOCK_BYTES", 1.0)  # one line per block
    assert np.array_equal(cp.solve(parts, F), U)
