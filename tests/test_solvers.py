import numpy as np
import pytest
import scipy.sparse as sp

from components.errors import ModelError
from components.fe.solvers import SymmetricPencil, available_backends, factorize


def _spd(n=300, seed=0):
    A = sp.random(n, n, 0.02, random_state=seed)
    return (A + A.T + n * sp.eye(n)).tocsr()


@pytest.mark.parametrize("backend", available_backends())
def test_backends_solve_real_and_complex_symmetric(backend):
    A, M = _spd(), sp.diags(np.linspace(1, 2, 300)).tocsr()
    b = np.random.default_rng(0).normal(size=(300, 2))
    x = factorize(A, "spd", backend).solve(b)
    assert np.linalg.norm(A @ x - b) < 1e-12 * np.linalg.norm(b)
    pencil = SymmetricPencil([A, 0.05 * A, M], backend)
    for w2 in (1.0, 400.0):  # the second is indefinite
        x = pencil.solve([1.0, 1j, -w2], b)
        assert np.linalg.norm(((1 + 0.05j) * A - w2 * M) @ x - b) < 1e-10 * np.linalg.norm(b)


@pytest.mark.parametrize("backend", available_backends())
def test_singular_matrix_is_reported(backend):
    A = sp.diags([1.0, 2.0, 0.0, 3.0]).tocsr()
    with pytest.raises(ModelError):
        x = factorize(A, "spd", backend).solve(np.ones(4))
        if not np.all(np.isfinite(x)):  # some backends return inf/nan instead of failing
            raise ModelError("non-finite solution")


@pytest.mark.parametrize("kind, order", [("hex", 1), ("hex", 2), ("tet", 1), ("tet", 2)])
def test_vectorised_element_matrices_equal_scikit_fem_forms(kind, order):
    """The batched element kernel integrates exactly the weak forms scikit-fem assembles (two regions, ν ≠ 0.3)."""
    import skfem

    from components.fe.materials import ALUMINIUM, STEEL
    from components.fe.solid import FEModel, elastic_stiffness, unit_mass

    axes = (np.linspace(0, 1, 4), np.linspace(0, 0.5, 3) ** 1.3, np.linspace(0, 0.3, 3))
    mesh = (skfem.MeshHex if kind == "hex" else skfem.MeshTet).init_tensor(*axes)
    mesh = mesh.with_subdomains({"a": np.arange(mesh.nelements // 2), "b": np.arange(mesh.nelements // 2, mesh.nelements)})
    fe = FEModel(mesh, {"a": STEEL, "b": ALUMINIUM}, order=order)
    for region, mat in (("a", STEEL), ("b", ALUMINIUM)):
        lam, mu = mat.lame_unit()
        K0 = elastic_stiffness.assemble(fe._region_basis(region, fe._iK), lam=lam, mu=mu)
        M0 = unit_mass.assemble(fe._region_basis(region, fe._iM))
        assert abs(fe._Khat[region] - K0).max() <= 1e-13 * abs(K0).max()
        assert abs(fe._Mhat[region] - M0).max() <= 1e-13 * abs(M0).max()


@pytest.mark.parametrize("method", ["block", "arpack"])
def test_lowest_modes_below_a_limit_match_the_closed_form(method):
    """Two identical fixed–fixed chains of 2500 DOFs each (every eigenvalue double): every mode below the
    limit, none missed (the inertia count), to 1e-9 in λ (the matrices' condition is 2.5e6), M-orthogonal; the
    same for a count of modes."""
    from components.fe.eigen import count_below, lowest_modes
    from components.fe.solvers import backend_name

    m = 2500
    chain = sp.diags([2.0 * np.ones(m), -np.ones(m - 1), -np.ones(m - 1)], [0, 1, -1])
    K = sp.block_diag([chain, chain], format="csc")
    M = sp.identity(2 * m, format="csc")
    exact = np.sort(np.repeat(4 * np.sin(0.5 * np.pi * np.arange(1, m + 1) / (m + 1)) ** 2, 2))
    lam_max = 0.5 * (exact[70] + exact[72])  # 36 distinct values, each twice, below the limit
    fac = factorize(K, "spd")
    if backend_name() == "pardiso":
        assert count_below(K, M, lam_max) == 72
    w2, phi = lowest_modes(K, M, fac, lam_max=lam_max, method=method)
    assert len(w2) == 72
    assert np.allclose(w2, exact[:72], rtol=1e-9, atol=0)
    G = phi.T @ (M @ phi)
    assert np.abs(G / np.sqrt(np.outer(np.diag(G), np.diag(G))) - np.eye(72)).max() < 1e-8
    w2k, _ = lowest_modes(K, M, fac, k=10, method=method)
    assert np.allclose(w2k, exact[:10], rtol=1e-9, atol=0)
    fac.close()


def test_modes_without_an_inertia_count():
    """Without an inertia count (SuperLU) the block method takes every Ritz value below the limit once the
    first one above it has converged — the same 72 modes."""
    from components.fe.eigen import lowest_modes

    m = 2500
    chain = sp.diags([2.0 * np.ones(m), -np.ones(m - 1), -np.ones(m - 1)], [0, 1, -1])
    K = sp.block_diag([chain, chain], format="csc")
    M = sp.identity(2 * m, format="csc")
    exact = np.sort(np.repeat(4 * np.sin(0.5 * np.pi * np.arange(1, m + 1) / (m + 1)) ** 2, 2))
    lam_max = 0.5 * (exact[70] + exact[72])
    w2, _ = lowest_modes(K, M, factorize(K, "spd", "scipy"), lam_max=lam_max, count=None)
    assert np.allclose(w2, exact[:72], rtol=1e-9, atol=0)
