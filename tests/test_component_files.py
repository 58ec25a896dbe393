"""docs/component-files.md is complete: a minimal file of each partner form, written with numpy and h5py
alone from that page (not with this project's writers), is read back to the D(ω) it describes."""
import json

import numpy as np

IFACES = [{"name": "a", "ref_point": [0.0, 0.1, 0.0]},
          {"name": "b", "ref_point": [0.3, 0.1, 0.0], "axes": [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]}]
F = np.array([0.0, 40.0, 95.0])


def _blocks(m=3, seed=1):
    rng = np.random.default_rng(seed)
    nb = 12
    A = rng.normal(size=(nb, nb))
    S_bb = 1e6 * (A @ A.T / nb + np.eye(nb))
    Se_bb = 0.02 * S_bb
    W_bb = 0.1 * np.eye(nb)
    W_bi = 0.01 * rng.normal(size=(nb, m))
    Se_bi = np.zeros((nb, m))
    omega2 = (2 * np.pi * np.array([150.0, 260.0, 410.0])) ** 2
    Se_ii = 0.02 * omega2
    G = rng.normal(size=nb + m)
    return dict(S_bb=S_bb, Se_bb=Se_bb, W_bb=W_bb, Se_bi=Se_bi, W_bi=W_bi, omega2=omega2, Se_ii=Se_ii), G


def _by_the_page(b, G, f):
    """D and T from the formula on the page: A = S + iS^η − ω²W, D = A_ΣΣ − A_ΣΛ A_ΛΛ⁻¹ A_ΛΣ,
    T = −(G_Σ − A_ΣΛ A_ΛΛ⁻¹ G_Λ)."""
    out_D, out_T = [], []
    for fk in f:
        w2 = (2 * np.pi * fk) ** 2
        A_bb = b["S_bb"] + 1j * b["Se_bb"] - w2 * b["W_bb"]
        A_bi = 1j * b["Se_bi"] - w2 * b["W_bi"]
        A_ii = np.diag(b["omega2"] + 1j * b["Se_ii"] - w2)
        X = np.linalg.solve(A_ii, np.column_stack([A_bi.T, G[12:]]))
        out_D.append(A_bb - A_bi @ X[:, :12])
        out_T.append(-(G[:12] - A_bi @ X[:, 12]))
    return np.array(out_D), np.array(out_T)


def test_a_component_file_written_from_the_page_reads_back(tmp_path):
    from components.formats import read_component

    b, G = _blocks()
    meta = {"format": "uci-component/1", "name": "p", "method": "uci", "interfaces": IFACES, "loads": ["push"],
            "valid_hz": 250.0}
    np.savez(tmp_path / "p.npz", meta=np.array(json.dumps(meta)), G__push=G, **b)
    c = read_component(tmp_path / "p.npz")
    assert [i.name for i in c.interfaces] == ["a", "b"] and c.load_cases == ("push",)
    assert np.allclose(c.interfaces[1].axes[:, 0], [0.0, 1.0, 0.0]) and c.valid_range_hz == (0.0, 250.0)
    D, T = c.dynamic_stiffness(F, "push")
    D0, T0 = _by_the_page(b, G, F)
    assert np.abs(D - D0).max() <= 1e-9 * np.abs(D0).max() and np.abs(T - T0).max() <= 1e-9 * np.abs(T0).max()


def test_a_d_table_written_from_the_page_reads_back(tmp_path):
    import h5py

    from components.formats import read_component

    b, G = _blocks()
    D0, T0 = _by_the_page(b, G, F)
    with h5py.File(tmp_path / "t.h5", "w") as h5:
        h5["frequency_hz"] = F
        h5["D"] = D0
        h5["T"] = T0
        h5.attrs["interfaces"] = json.dumps(IFACES)
        h5.attrs["name"] = "t"
        h5.attrs["load_case"] = "push"
    c = read_component(tmp_path / "t.h5")
    assert c.load_cases == ("push",)
    D, T = c.dynamic_stiffness([67.5], "push")
    t = (67.5 - 40.0) / 55.0  # linear between the lines
    assert np.allclose(D[0], (1 - t) * D0[1] + t * D0[2], rtol=1e-12) and np.allclose(T[0], (1 - t) * T0[1] + t * T0[2])


def test_reduced_matrices_written_from_the_page_read_back(tmp_path):
    from components.formats.partner import from_npz

    b, _ = _blocks()
    K = np.block([[b["S_bb"], np.zeros((12, 3))], [np.zeros((3, 12)), np.diag(b["omega2"])]])
    M = np.block([[b["W_bb"], b["W_bi"]], [b["W_bi"].T, np.eye(3)]])
    Ke = np.block([[b["Se_bb"], b["Se_bi"]], [b["Se_bi"].T, np.diag(b["Se_ii"])]])
    rows = np.r_[3:15]  # the interface DOFs after the three internal ones
    perm = np.r_[12:15, 0:12]
    np.savez(tmp_path / "km.npz", K=K[np.ix_(perm, perm)], M=M[np.ix_(perm, perm)], K_eta=Ke[np.ix_(perm, perm)],
             interface_rows=rows)
    c = from_npz(tmp_path / "km.npz", "km", IFACES)
    D0, _ = _by_the_page(b, np.zeros(15), F)
    assert np.abs(c.dynamic_stiffness(F)[0] - D0).max() <= 1e-9 * np.abs(D0).max()
