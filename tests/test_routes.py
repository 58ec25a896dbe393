"""One physical input, one answer, on every route.

A table of physical inputs (random reduced parts with real and complex loads, non-identity interface axes,
three placement angles, tables on and off the system's grid, NTF tables) is fed through every route the tool
offers — partner-matrix readers, component files, D(ω) tables, NTF tables, both FMU kinds, SSP archives,
``--fmus``, sweep points, turned placements — and checked against an exact dense reference computed here with
numpy alone: each part condensed from its own K, M, K_η (Eq 5.1), turned into global axes by its placement
R = Rz Ry Rx and its interface axes, assembled, solved, the power into the receiver ½ω Im(F·U*) (Eq 5.3) and
the target pressures p = H F. Nothing of the project computes the reference.

:data:`ROUTES` names every route the table covers; tests/test_architecture.py fails when a reader, FMU kind
or system command is added without joining it. The regression cases of routes that once gave silently
wrong numbers are named ``test_regression_*``.
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from components.errors import InputError

#: every input route this file checks against the dense reference (tests/test_architecture.py holds the
#: product's routes against it)
ROUTES = {
    # partner matrices (components.formats.partner) and the dense reduction they end in
    "from_matrices", "from_npz", "from_matrix_market", "from_op4", "from_dmig",
    # component files and D(ω) tables (components.formats)
    "component_file", "read_hdf5", "read_csv", "read_uff58",
    # NTF tables (components.formats.ntf)
    "ntf_csv", "ntf_hdf5", "ntf_uff58",
    # system routes
    "run", "export-ssp", "ssp:pythonfmu", "ssp:native", "fmus", "sweep", "orientation-study", "optimise",
    "uncertainty", "bushing-rotate", "build",
    # the supplier's side: an agreement, a wrapped supplier model, its acceptance test
    "agreement", "wrap", "check",
}

F_SYS = np.array([3.0, 17.0, 55.0, 120.0, 233.0])  # the system's lines [Hz]: odd, not on a round grid
RTOL = 1e-9


# -- the independent reference ------------------------------------------------------------------------------

def rot(angles_deg):
    """Rz(az) Ry(ay) Rx(ax), the documented placement convention (docs/system-file.md)."""
    ax, ay, az = np.radians(angles_deg)
    Rx = np.array([[1, 0, 0], [0, np.cos(ax), -np.sin(ax)], [0, np.sin(ax), np.cos(ax)]])
    Ry = np.array([[np.cos(ay), 0, np.sin(ay)], [0, 1, 0], [-np.sin(ay), 0, np.cos(ay)]])
    Rz = np.array([[np.cos(az), -np.sin(az), 0], [np.sin(az), np.cos(az), 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def random_rotation(rng):
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q * np.sign(np.diag(R))
    return Q if np.linalg.det(Q) > 0 else -Q


class Part:
    """K, M, K_η (interface DOFs first, 6 per interface in that interface's axes), load vectors, interfaces."""

    def __init__(self, rng, name, ifaces, n_int, loads=(), complex_loads=(), eta=(0.01, 0.06)):
        self.name, self.ifaces = name, ifaces
        n = 6 * len(ifaces) + n_int
        A = rng.normal(size=(n, n))
        self.K = 1e6 * (A @ A.T / n + 0.5 * np.eye(n))
        B = rng.normal(size=(n, n))
        self.M = 0.05 * (B @ B.T / n + 0.5 * np.eye(n))
        C = rng.normal(size=(n, n))
        self.Ke = rng.uniform(*eta) * 1e6 * (C @ C.T / n + 0.1 * np.eye(n))  # non-proportional: full S^η_ΛΛ
        self.loads = {k: rng.normal(size=n) for k in loads}
        self.loads.update({k: rng.normal(size=n) + 1j * rng.normal(size=n) for k in complex_loads})
        self.nb = 6 * len(ifaces)

    def DT(self, f, load=None, loss_scale=1.0):
        """Exact condensation at f [Hz]: D = A_bb − A_bi A_ii⁻¹ A_ib, T = −(g_b − A_bi A_ii⁻¹ g_i)."""
        w = 2 * np.pi * f
        A = self.K + 1j * loss_scale * self.Ke - w**2 * self.M
        g = self.loads[load] if load is not None else np.zeros(len(A))
        b, i = slice(0, self.nb), slice(self.nb, None)
        X = np.linalg.solve(A[i, i], np.column_stack([A[i, b], g[i]]))
        return A[b, b] - A[b, i] @ X[:, :self.nb], -(g[b] - A[b, i] @ X[:, self.nb])

    def meta(self):
        return [{"name": n, "ref_point": list(map(float, p)), "axes": np.asarray(a).tolist()} for n, p, a in self.ifaces]

    def component(self):
        from components.reduction import from_matrices

        return from_matrices(self.name, self.K, self.M, self.meta(), K_eta=self.Ke, loads=self.loads)


def system_reference(parts, placements, connections, receiver, loads, f_hz, tables=None, scales=None, ntf=None):
    """Power into ``receiver`` (n_f, n_loads) [W], its interface forces in its interface axes (n_f, 6 n_if,
    n_loads) and, with ``ntf`` (n_f, n_t, 6 n_if), the target pressures (n_f, n_t, n_loads): the exact dense
    solution. ``loads``: [(part, case or None)]; ``tables``: {part: f_table} — that part's D, T linearly
    interpolated between the exact lines of its table; ``scales``: {part: loss_scale}."""
    dof = {}
    for a, b in connections:  # each joint: 6 global DOFs at the common reference point, global axes
        k = len(dof) // 2
        dof[a], dof[b] = k, k
    n = 6 * (len(dof) // 2)
    tables, scales = tables or {}, scales or {}

    def local(p, f, case):
        if p.name not in tables:
            return p.DT(f, case, scales.get(p.name, 1.0))
        ft = tables[p.name]
        k = min(max(np.searchsorted(ft, f, side="right") - 1, 0), len(ft) - 2)
        t = (f - ft[k]) / (ft[k + 1] - ft[k])
        (D0, T0), (D1, T1) = p.DT(ft[k], case), p.DT(ft[k + 1], case)
        return (1 - t) * D0 + t * D1, (1 - t) * T0 + t * T1

    def transform(p):  # u_interface = Tc L u_global
        R = rot(placements[p.name][1])
        Tc = np.zeros((p.nb, n))
        for k, (iname, _, axes) in enumerate(p.ifaces):
            g = 6 * dof[f"{p.name}.{iname}"]
            Q = (R @ np.asarray(axes)).T
            Tc[6 * k:6 * k + 3, g:g + 3] = Q
            Tc[6 * k + 3:6 * k + 6, g + 3:g + 6] = Q
        return Tc

    P = np.zeros((len(f_hz), len(loads)))
    Fr = np.zeros((len(f_hz), parts[receiver].nb, len(loads)), complex)
    for fi, f in enumerate(f_hz):
        Dg = np.zeros((n, n), complex)
        rhs = np.zeros((n, len(loads)), complex)
        for p in parts.values():
            L = transform(p)
            D, _ = local(p, f, None)
            Dg += L.T @ D @ L
            for li, (lp, case) in enumerate(loads):
                if lp == p.name:
                    rhs[:, li] -= L.T @ local(p, f, case)[1]
        U = np.linalg.solve(Dg, rhs)
        r = parts[receiver]
        Ur = transform(r) @ U
        D, _ = local(r, f, None)
        F = D @ Ur + np.column_stack([local(r, f, case)[1] if lp == receiver else np.zeros(r.nb, complex)
                                      for lp, case in loads])
        Fr[fi] = F
        P[fi] = 0.5 * 2 * np.pi * f * np.imag(np.sum(F * np.conj(Ur), axis=0))
    p_t = None if ntf is None else np.einsum("ftj,fjl->ftl", ntf, Fr)
    return P, Fr, p_t


def close(a, b, rtol=RTOL):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, (a.shape, b.shape)
    err = np.abs(a - b).max() / max(np.abs(b).max(), 1e-300)
    assert err <= rtol, f"relative error {err:.3g} > {rtol:g}"


# -- the physical input: a source, a connector and a receiver, placed and turned -----------------------------

def three_parts(seed=3):
    """src (one interface at its origin, so it can be turned in place; a real and a complex load case) → mid
    (two interfaces) → rec (two interfaces, the receiver; its second to a grounded stiff part), every interface
    with its own axes and every part turned by three angles; the joints' reference points coincide in global
    space."""
    rng = np.random.default_rng(seed)
    ang = {"src": [12.0, -35.0, 71.0], "mid": [20.0, 30.0, 40.0], "rec": [-50.0, 65.0, -10.0], "gnd": [5.0, 0.0, -8.0]}
    pos = {"mid": np.array([0.1, -0.2, 0.3])}
    mid_ifaces = [("a", rng.normal(size=3) * 0.1, random_rotation(rng)), ("b", rng.normal(size=3) * 0.1, random_rotation(rng))]
    mid = Part(rng, "mid", mid_ifaces, 5)
    joint = {k: pos["mid"] + rot(ang["mid"]) @ p for k, p, _ in mid_ifaces}
    src_ref, rec_ref = np.zeros(3), [rng.normal(size=3) * 0.1, rng.normal(size=3) * 0.1]  # src turns about it
    src = Part(rng, "src", [("p", src_ref, random_rotation(rng))], 4, loads=["fr"], complex_loads=["fc"])
    rec = Part(rng, "rec", [("q", rec_ref[0], random_rotation(rng)), ("g", rec_ref[1], random_rotation(rng))], 6)
    pos["src"] = joint["a"] - rot(ang["src"]) @ src_ref
    pos["rec"] = joint["b"] - rot(ang["rec"]) @ rec_ref[0]
    g_point = pos["rec"] + rot(ang["rec"]) @ rec_ref[1]
    gnd = Part(rng, "gnd", [("s", np.zeros(3), random_rotation(rng))], 0)
    gnd.K *= 50.0
    pos["gnd"] = g_point - rot(ang["gnd"]) @ np.zeros(3)
    parts = {p.name: p for p in (src, mid, rec, gnd)}
    placements = {k: (pos[k], ang[k]) for k in parts}
    connections = [("src.p", "mid.a"), ("mid.b", "rec.q"), ("rec.g", "gnd.s")]
    return parts, placements, connections


def write_system(tmp_path, parts, placements, connections, files, receiver="rec", loads=(("fr", "src", "fr"),
                 ("fc", "src", "fc")), extra="", params=None, name="routes"):
    """A system file over component ``files`` {part: (key, path)} (key ``file`` or ``fmu``)."""
    params = params or {}
    lines = [f'name = "{name}"', f'receiver = "{receiver}"',
             "connections = [" + ", ".join(f'["{a}", "{b}"]' for a, b in connections) + "]",
             "[frequencies]"]
    body = []
    for p in parts:
        key, path = files[p]
        pos, ang = placements[p]
        body += [f"[components.{p}]", f'{key} = "{path}"',
                 f"placement = {{ position = {list(map(float, pos))}, angles_deg = {list(map(float, ang))} }}"]
        if p in params:
            body.append("parameters = { " + ", ".join(f'"{k}" = {v!r}' for k, v in params[p].items()) + " }")
        if p == receiver and extra:
            body.append(extra)
    for n, c, case in loads:
        body += ["[[loads]]", f'name = "{n}"', f'component = "{c}"', f'case = "{case}"']
    return lines, body


def system_file(tmp_path, lines, body, grid=F_SYS, fname="routes.toml"):
    """The system file; its frequency grid ``grid`` must be regular: F_SYS is not, so the runs below set the
    model's lines explicitly through :func:`run_at`."""
    p = tmp_path / fname
    p.write_text("\n".join(lines + [f"start = {float(grid[0])!r}", f"stop = {float(grid[-1])!r}",
                                        f"step = {float(grid[1] - grid[0])!r}"] + body) + "\n")
    return p


GRID = np.arange(5.0, 241.0, 47.0)  # the system files' regular grid: 5, 52, …, 240 Hz (off round numbers)


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    """The three-part system as component files, and its reference on GRID."""
    from components.formats import save_component

    tmp = tmp_path_factory.mktemp("routes")
    parts, placements, connections = three_parts()
    files = {}
    for p in parts.values():
        save_component(p.component(), tmp / f"{p.name}.npz")
        files[p.name] = ("file", f"{p.name}.npz")
    lines, body = write_system(tmp, parts, placements, connections, files)
    path = system_file(tmp, lines, body, GRID)
    loads = [("src", "fr"), ("src", "fc")]
    ref = system_reference(parts, placements, connections, "rec", loads, GRID)
    return dict(tmp=tmp, parts=parts, placements=placements, connections=connections, files=files, path=path,
                loads=loads, ref=ref)


def power(system_path, **kw):
    from orchestrator.model import build_system

    with build_system(str(system_path), progress=False, **kw) as model:
        res = model.evaluate()
        return res.power_total, res


# -- component routes: partner matrices, component files, tables ---------------------------------------------

def _part_D(comp, f, load=None):
    D, T = comp.dynamic_stiffness(f, load)
    return D, T


@pytest.mark.parametrize("form", ["real", "complex K", "complex load"])
def test_partner_matrix_routes_equal_the_exact_condensation(tmp_path, form):
    """from_matrices, .npz, MatrixMarket, OP4 (ASCII, binary), DMIG: a 10-DOF part with two interfaces whose
    K_η is given apart, or as K + iK_η; loads real or complex (the npz route); rows in the partner's order."""
    from components.formats.partner import from_dmig, from_matrix_market, from_npz, from_op4
    from components.reduction import from_matrices

    rng = np.random.default_rng(11)
    p = Part(rng, "partner", [("a", [0.0, 0.0, 0.0], np.eye(3)), ("b", [0.3, 0.0, 0.1], random_rotation(rng))], 4,
             loads=["r"], complex_loads=["c"] if form == "complex load" else [])
    n = len(p.K)
    perm = rng.permutation(n)
    inv = np.argsort(perm)
    S = lambda X: X[np.ix_(perm, perm)]  # noqa: E731  (the partner's row order)
    rows = inv[:p.nb]
    Kc = p.K + 1j * p.Ke
    f = F_SYS
    D0 = np.array([p.DT(x)[0] for x in f])
    cases = {}
    if form == "complex K":
        cases["from_matrices"] = from_matrices("x", S(Kc), S(p.M), p.meta(), interface_rows=rows,
                                               loads={k: v[perm] for k, v in p.loads.items()})
        np.savez(tmp_path / "p.npz", K=S(Kc), M=S(p.M), interface_rows=rows,
                 **{f"load_{k}": v[perm] for k, v in p.loads.items()})
    else:
        cases["from_matrices"] = from_matrices("x", S(p.K), S(p.M), p.meta(), K_eta=S(p.Ke), interface_rows=rows,
                                               loads={k: v[perm] for k, v in p.loads.items()})
        np.savez(tmp_path / "p.npz", K=S(p.K), M=S(p.M), K_eta=S(p.Ke), interface_rows=rows,
                 **{f"load_{k}": v[perm] for k, v in p.loads.items()})
    cases["from_npz"] = from_npz(tmp_path / "p.npz", "x", p.meta())
    from scipy.io import mmwrite

    mats = {"K": S(Kc)} if form == "complex K" else {"K": S(p.K), "Ke": S(p.Ke)}
    mats["M"] = S(p.M)
    for k, X in mats.items():
        mmwrite(str(tmp_path / f"{k}.mtx"), X, precision=17)
    cases["from_matrix_market"] = from_matrix_market(
        tmp_path / "K.mtx", tmp_path / "M.mtx", "x", p.meta(),
        K_eta_path=None if form == "complex K" else tmp_path / "Ke.mtx", interface_rows=rows)
    if form != "complex K":  # the Nastran routes: K4 as its own matrix
        op4 = pytest.importorskip("pyyeti.nastran.op4")
        import pandas as pd
        from pyyeti.nastran import bulk

        for binary in (False, True):
            op4.write(str(tmp_path / f"p{int(binary)}.op4"), {"KAA": S(p.K), "MAA": S(p.M), "K4AA": S(p.Ke)},
                      binary=binary)
            cases[f"from_op4[{binary}]"] = from_op4(tmp_path / f"p{int(binary)}.op4", "x", p.meta(), K_eta="K4AA",
                                                    interface_rows=rows)
        labels = [(1001 + k, 0) for k in range(n)]
        iface_dofs = [(11 + i // 6, i % 6 + 1) for i in range(p.nb)]
        for i, r in enumerate(rows):
            labels[r] = iface_dofs[i]
        idx = pd.MultiIndex.from_tuples(labels, names=["ID", "DOF"])
        with open(tmp_path / "p.pch", "w") as fh:
            bulk.wtdmig(fh, {k: pd.DataFrame(X, index=idx, columns=idx)
                             for k, X in (("kaax", S(p.K)), ("maax", S(p.M)), ("k4aax", S(p.Ke)))})
        cases["from_dmig"] = from_dmig(tmp_path / "p.pch", "x", p.meta(), iface_dofs, K_eta="K4AAX")
    for label, comp in cases.items():
        D, _ = comp.dynamic_stiffness(f)
        close(D, D0)
        assert comp.valid_range_hz[1] >= 1e5, f"{label}: an exact condensation declares a truncation"
        for case in p.loads if label in ("from_matrices", "from_npz") else ():
            close(comp.dynamic_stiffness(f, case)[1], np.array([p.DT(x, case)[1] for x in f]))


# derandomized: the same examples on every run (a test that fails once in ten runs is a failing test)
EXAMPLES = settings(max_examples=40, deadline=None, derandomize=True)


@EXAMPLES
@given(seed=st.integers(0, 2**32 - 1), n_if=st.integers(1, 3), n_int=st.integers(0, 9),
       complex_loads=st.booleans(), complex_K=st.booleans(), permuted=st.booleans())
def test_dense_condensation_of_any_partner_part(seed, n_if, n_int, complex_loads, complex_K, permuted):
    """from_matrices — where every partner route ends — on generated parts: any number of interfaces and
    internal DOFs, loads real or complex, K_η apart or as K + iK_η, rows in any order: D and T to 1e-9 of
    the exact condensation, and no truncation declared."""
    from components.reduction import from_matrices

    rng = np.random.default_rng(seed)
    ifaces = [(f"i{k}", rng.normal(size=3), random_rotation(rng)) for k in range(n_if)]
    p = Part(rng, "x", ifaces, n_int, loads=["r"], complex_loads=["c"] if complex_loads else [])
    n = len(p.K)
    perm = rng.permutation(n) if permuted else np.arange(n)
    rows = np.argsort(perm)[:p.nb]
    S = lambda X: X[np.ix_(perm, perm)]  # noqa: E731
    loads = {k: v[perm] for k, v in p.loads.items()}
    if complex_K:
        c = from_matrices("x", S(p.K + 1j * p.Ke), S(p.M), p.meta(), loads=loads, interface_rows=rows)
    else:
        c = from_matrices("x", S(p.K), S(p.M), p.meta(), K_eta=S(p.Ke), loads=loads, interface_rows=rows)
    f = rng.uniform(0.0, 500.0, size=3)
    for case in (None, *p.loads):
        D, T = c.dynamic_stiffness(f, case)
        ref = [p.DT(x, case) for x in f]
        close(D, np.array([r[0] for r in ref]))
        if case is not None:
            close(T, np.array([r[1] for r in ref]))
    assert c.valid_range_hz[1] >= 1e5


@EXAMPLES
@given(angles=st.lists(st.floats(-360.0, 360.0), min_size=3, max_size=3), axis=st.sampled_from("xyz"),
       theta=st.floats(-360.0, 360.0), lock=st.sampled_from([None, 90.0, -90.0]))
def test_turned_placement_is_the_composed_rotation(angles, axis, theta, lock):
    """Placement.turned(axis, θ).R = R_axis(θ) R₀ for any nominal angles, gimbal lock (ay = ±90°) included;
    angles_of recovers angles that reproduce any rotation."""
    from components.coupling import Placement, angles_of

    if lock is not None:
        angles[1] = lock
    p = Placement(np.zeros(3), np.array(angles))
    assert np.abs(rot(angles_of(p.R)) - p.R).max() < 1e-13
    assert np.abs(p.turned(axis, theta).R - rot(np.eye(3)["xyz".index(axis)] * theta) @ rot(angles)).max() < 1e-13


def test_complex_dmig_and_op4_keep_their_imaginary_part(tmp_path):
    """A Nastran K given complex (K + iK4, DMIG TIN 4 / OP4 complex) is the hysteretic stiffness."""
    op4 = pytest.importorskip("pyyeti.nastran.op4")
    from components.formats.partner import from_op4

    rng = np.random.default_rng(5)
    p = Part(rng, "x", [("a", [0.0, 0.0, 0.0], np.eye(3))], 3)
    op4.write(str(tmp_path / "c.op4"), {"KAA": p.K + 1j * p.Ke, "MAA": p.M})
    comp = from_op4(tmp_path / "c.op4", "x", p.meta())
    close(comp.dynamic_stiffness(F_SYS)[0], np.array([p.DT(x)[0] for x in F_SYS]))


def test_partner_matrices_refused_by_name(tmp_path):
    """K_η together with η (regression: η was silently ignored, D 64 % off), a complex M, a complex K beside
    K_η — each one message naming the component and what is wrong."""
    from components.formats.partner import from_npz
    from components.reduction import from_matrices

    rng = np.random.default_rng(2)
    p = Part(rng, "x", [("a", [0.0, 0.0, 0.0], np.eye(3))], 2)
    np.savez(tmp_path / "both.npz", K=p.K, M=p.M, K_eta=p.Ke, eta=0.05)
    with pytest.raises(InputError, match="'x': give K_eta or eta, not both"):
        from_npz(tmp_path / "both.npz", "x", p.meta())
    with pytest.raises(InputError, match="M is complex"):
        from_matrices("x", p.K, p.M * (1 + 0.01j), p.meta())
    with pytest.raises(InputError, match="K is complex .* and K_eta or eta is given too"):
        from_matrices("x", p.K + 1j * p.Ke, p.M, p.meta(), eta=0.02)
    with pytest.raises(InputError, match="K_eta is complex"):
        from_matrices("x", p.K, p.M, p.meta(), K_eta=p.Ke * (1 + 1j))
    with pytest.raises(InputError, match="eta = True"):
        from_matrices("x", p.K, p.M, p.meta(), eta=True)
    np.savez(tmp_path / "b.npz", K=p.K, M=p.M, eta=np.array(True))
    with pytest.raises(InputError, match="must be one finite real loss factor"):
        from_npz(tmp_path / "b.npz", "x", p.meta())


def test_tables_on_and_off_the_grid(tmp_path):
    """HDF5 and CSV D(ω) tables of a part, on the system's lines and on a coarser grid of their own (then
    linearly interpolated, real and imaginary parts: the reference interpolates the exact lines)."""
    from components.formats.tables import read_csv, read_hdf5, write_csv, write_hdf5

    parts, _, _ = three_parts()
    p = parts["mid"]
    comp = p.component()
    for f_table in (F_SYS, np.array([1.0, 40.0, 90.0, 160.0, 250.0])):
        write_hdf5(comp, f_table, tmp_path / "t.h5")
        write_csv(comp, f_table, tmp_path / "t.csv")
        for t in (read_hdf5(tmp_path / "t.h5"), read_csv(tmp_path / "t.csv", "mid", p.meta())):
            D = t.dynamic_stiffness(F_SYS)[0]
            ref = []
            for f in F_SYS:
                k = min(max(np.searchsorted(f_table, f, side="right") - 1, 0), len(f_table) - 2)
                w = (f - f_table[k]) / (f_table[k + 1] - f_table[k])
                ref.append((1 - w) * p.DT(f_table[k])[0] + w * p.DT(f_table[k + 1])[0])
            close(D, np.array(ref))


# -- system routes ----------------------------------------------------------------------------------------------

def test_system_file_route_equals_the_dense_reference(setup):
    """Component files (complex load included), three angles per part, non-identity interface axes, an
    off-round grid: power into the receiver and its interface forces."""
    P, res = power(setup["path"])
    Pref, Fref, _ = setup["ref"]
    close(P, Pref)
    close(res.receiver_forces(), Fref)
    assert np.abs(Pref[:, 1]).max() > 0 and not np.allclose(Pref[:, 0], Pref[:, 1])


def test_tables_and_ntf_tables_in_a_system(setup, tmp_path):
    """The receiver as an HDF5 table on a grid of its own and the connector as a CSV table on the system's
    lines; the receiver's NTFs as CSV, HDF5 and UFF58 tables: power and target pressures."""
    from components.formats.ntf import write_ntf
    from components.formats.tables import write_csv, write_hdf5
    from components.tpa import NoiseTransferFunctions

    parts, placements, connections = setup["parts"], setup["placements"], setup["connections"]
    f_rec = np.array([1.0, 30.0, 70.0, 150.0, 200.0, 260.0])
    write_hdf5(parts["rec"].component(), f_rec, tmp_path / "rec.h5")
    files = dict(setup["files"])
    files = {k: ("file", str(setup["tmp"] / v[1])) for k, v in files.items()}
    files["rec"] = ("file", str(tmp_path / "rec.h5"))
    rng = np.random.default_rng(8)
    H = rng.normal(size=(len(GRID), 2, 12)) + 1j * rng.normal(size=(len(GRID), 2, 12))
    ntf = NoiseTransferFunctions(GRID, ["ear", "seat"], ["q", "g"], H)
    write_ntf(ntf, tmp_path / "ntf.h5")
    write_ntf(ntf, tmp_path / "ntf.csv")
    _write_ntf_uff(tmp_path / "ntf.uff", GRID, H)
    Pref, _, pref = system_reference(parts, placements, connections, "rec", setup["loads"], GRID,
                                     tables={"rec": f_rec}, ntf=H)
    for table, extra in (("ntf.h5", 'ntf = "ntf.h5"'), ("ntf.csv", 'ntf = "ntf.csv"'),
                         ("ntf.uff", 'ntf = "ntf.uff"\nntf_interface_nodes = { q = 101, g = 102 }\n'
                                     'ntf_target_nodes = { ear = 1, seat = 2 }')):
        lines, body = write_system(tmp_path, parts, placements, connections, files, extra=extra)
        P, res = power(system_file(tmp_path, lines, body, GRID))
        close(P, Pref)
        close(res.target_pressure()[0], pref)


def _write_ntf_uff(path, f, H):
    """H (n_f, 2 targets, 12) as UFF58 records: pressure (type 15) at nodes 1, 2 per force/moment (13) at
    the interface nodes 101, 102, directions 1–6."""
    import pyuff

    sets = []
    for t in range(2):
        for j in range(12):
            sets.append(pyuff.prepare_58(func_type=4, rsp_node=t + 1, rsp_dir=0, ref_node=101 + j // 6,
                                         ref_dir=j % 6 + 1, rsp_ent_name="p", ref_ent_name="i", id1=f"H{t}_{j}",
                                         ordinate_spec_data_type=15, orddenom_spec_data_type=13,
                                         abscissa_spec_data_type=18, data=H[:, t, j], x=f))
    pyuff.UFF(str(path)).write_sets(sets, mode="overwrite")


@pytest.mark.parametrize("kind", ["pythonfmu", "native"])
def test_ssp_archive_of_both_fmu_kinds_equals_the_reference(setup, tmp_path, kind):
    """uci export-ssp turns the component files into FMUs of either kind (the complex load case included:
    regression, it became real in the FMUs, T 57 % off) and uci run of the archive gives the reference."""
    from orchestrator.cli import main

    out = tmp_path / "s.ssp"
    assert main(["export-ssp", str(setup["path"]), "--out", str(out), "--no-progress"]
                + (["--native"] if kind == "native" else [])) == 0
    P, res = power(out)
    close(P, setup["ref"][0])
    close(res.receiver_forces(), setup["ref"][1])



@pytest.mark.parametrize("kind", ["pythonfmu", "native"])
def test_a_wrapped_supplier_part_equals_the_reference(setup, tmp_path, kind):
    """uci agreement for the connector (two interfaces, non-identity axes, turned), the supplier's own K, M,
    K_η with the rows scrambled and a DOF map, uci wrap to either FMU kind, uci check accepting it, and the
    system with it: the dense reference."""
    import csv

    from components.contract import DOF_NAMES
    from orchestrator.cli import main

    mid = setup["parts"]["mid"]
    assert main(["agreement", str(setup["path"]), "mid", "--out", str(tmp_path / "mid.toml")]) == 0
    rng = np.random.default_rng(11)
    perm = rng.permutation(mid.K.shape[0])
    rows = np.argsort(perm)[:mid.nb]
    np.savez(tmp_path / "mid_km.npz", K=mid.K[np.ix_(perm, perm)], M=mid.M[np.ix_(perm, perm)],
             K_eta=mid.Ke[np.ix_(perm, perm)])
    with open(tmp_path / "map.csv", "w", newline="") as fh:
        csv.writer(fh).writerows([["interface", "dof", "row"]] + [[name, d, int(rows[6 * k + j])] for k, (name, _, _)
                                 in enumerate(mid.ifaces) for j, d in enumerate(DOF_NAMES)])
    out = tmp_path / "fmu" / "mid.fmu"
    out.parent.mkdir()
    assert main(["wrap", str(tmp_path / "mid_km.npz"), "--agreement", str(tmp_path / "mid.toml"), "--out", str(out),
                 "--map", str(tmp_path / "map.csv")] + (["--native"] if kind == "native" else [])) == 0
    assert main(["check", str(out), "--agreement", str(tmp_path / "mid.toml"), "--out", str(tmp_path / "c")]) == 0
    files = {k: ("file", str(setup["tmp"] / v[1])) for k, v in setup["files"].items()}
    files["mid"] = ("fmu", str(out))
    lines, body = write_system(tmp_path, setup["parts"], setup["placements"], setup["connections"], files)
    P, res = power(system_file(tmp_path, lines, body, GRID))
    close(P, setup["ref"][0])
    close(res.receiver_forces(), setup["ref"][1])

def test_sweep_points_equal_the_reference_of_each_point(setup):
    """Sweep points (a placement angle of the loaded source and the receiver's loss factor) against the dense
    reference of each point's own system — the source's other two angles left at their non-zero nominal."""
    from orchestrator.model import build_system
    from orchestrator.sweep import evaluate_points

    parts, placements, connections = setup["parts"], setup["placements"], setup["connections"]
    pts = [{("src", "angle_y"): a, ("rec", "loss_scale"): s} for a in (-70.0, 10.0, 85.0) for s in (0.5, 2.0)]
    with build_system(str(setup["path"]), progress=False) as model:
        for condense in (True, False):
            res = evaluate_points(model, pts, condense=condense)
            for k, pt in enumerate(pts):
                pl = dict(placements)
                ang = list(placements["src"][1])
                ang[1] = pt[("src", "angle_y")]
                pl["src"] = (placements["src"][0], ang)
                Pref = system_reference(parts, pl, connections, "rec", setup["loads"], GRID,
                                        scales={"rec": pt[("rec", "loss_scale")]})[0]
                close(res["power_total"][k], Pref)


def _csv_rows(path):
    import csv

    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _band_db(P, f, lo, hi):
    sel = (f >= lo) & (f <= hi)
    return 10 * np.log10(P[sel].sum(axis=0) / 1e-12)


def test_uncertainty_samples_equal_the_reference_of_each_sample(setup, tmp_path):
    """uci uncertainty: every Monte Carlo sample's band power (samples.csv) against the dense reference of the
    sample's own system — an Euler angle of the source and the receiver's loss factor drawn."""
    from orchestrator.studies.uncertainty import run_study

    parts, placements, connections = setup["parts"], setup["placements"], setup["connections"]
    run_study(str(setup["path"]), ["src.angle_x=uniform(-20,40)", "rec.loss_scale=uniform(0.5,2)"], 3,
              str(tmp_path / "u"), band_specs=["5:240"], workers=1, progress=False)
    rows = _csv_rows(tmp_path / "u" / "samples.csv")
    assert len(rows) == 3
    for r in rows:
        ang = list(placements["src"][1])
        ang[0] = float(r["src.angle_x_deg"])
        P = system_reference(parts, dict(placements, src=(placements["src"][0], ang)), connections, "rec",
                             setup["loads"], GRID, scales={"rec": float(r["rec.loss_scale_1"])})[0]
        L = _band_db(P, GRID, 5.0, 240.0)
        got = [float(r[f"{load}.band_5_240hz_power_db_re_1pw"]) for load in ("fr", "fc")]
        assert np.abs(np.array(got) - L).max() < 1e-8, (got, L)


def test_optimiser_optimum_equals_the_reference_at_it(setup, tmp_path):
    """uci optimise: the objective reported at the optimum (optimum.csv) is the reference band power, both
    load cases summed energetically, of the system at the reported angle."""
    from orchestrator.studies.optimise import run_study

    parts, placements, connections = setup["parts"], setup["placements"], setup["connections"]
    run_study(str(setup["path"]), ["src.angle_z=-60:60"], "power:5:240", str(tmp_path / "o"), maxiter=2,
              popsize=3, progress=False)
    for r in _csv_rows(tmp_path / "o" / "optimum.csv")[:2]:
        ang = list(placements["src"][1])
        ang[2] = float(r["src.angle_z_deg"])
        P = system_reference(parts, dict(placements, src=(placements["src"][0], ang)), connections, "rec",
                             setup["loads"], GRID)[0]
        L = 10 * np.log10(P[(GRID >= 5.0) & (GRID <= 240.0)].sum() / 1e-12)
        assert abs(float(r["objective_db_re_1pw"]) - L) < 1e-8, (r, L)


def test_turned_placements_compose_with_the_nominal_orientation(setup, monkeypatch):
    """A turn θ about a global axis is R_axis(θ) R₀ whatever the nominal angles (regression: θ was added to
    one Euler angle, right only for z, for y when az = 0, for x when ay = az = 0 — 52 % off for [20, 30, 40]):
    the orientation study's points for the loaded source, nominally at [12, −35, 71], against the reference of
    the composed rotation."""
    from orchestrator.model import build_system
    from orchestrator.studies import orientation
    from orchestrator.sweep import evaluate_points

    parts, placements, connections = setup["parts"], setup["placements"], setup["connections"]
    angles = np.array([25.0, 100.0])
    with build_system(str(setup["path"]), progress=False) as model:
        monkeypatch.setattr(orientation, "FAMILIES", (("tx", "src", "angle_x"), ("ty", "src", "angle_y"),
                                                      ("tz", "src", "angle_z")))
        pts, labels = orientation.points(model, angles)
        res = evaluate_points(model, pts)
    R0 = rot(placements["src"][1])
    for k, (label, theta) in enumerate(labels):
        axis = "xyz".index(label[-1])
        Rt = rot(np.eye(3)[axis] * theta) @ R0
        ref_angles = _angles_of(Rt)
        assert np.abs(rot(ref_angles) - Rt).max() < 1e-14
        pl = dict(placements, src=(placements["src"][0], ref_angles))
        close(res["power_total"][k], system_reference(parts, pl, connections, "rec", setup["loads"], GRID)[0])


def _angles_of(R):
    """Euler angles of R = Rz Ry Rx (not at gimbal lock), computed here independently."""
    return np.degrees([np.arctan2(R[2, 1], R[2, 2]), np.arcsin(-R[2, 0]), np.arctan2(R[1, 0], R[0, 0])])


def test_bushing_rotation_turns_about_the_global_axis():
    """uci bushing --rotate AX --placement …: Rx(θ)·R₀ on a random 12 × 12 D (regression: 62 % off for
    (0, 90, 0)/x, 34 % for (0, 0, 40)/y); about the bushing's own axis an axisymmetric D is unchanged."""
    from orchestrator.studies.bushing import rotated_stiffness

    rng = np.random.default_rng(4)
    A = rng.normal(size=(3, 12, 12)) + 1j * rng.normal(size=(3, 12, 12))
    D = A + np.swapaxes(A, 1, 2)
    theta = np.array([0.0, 17.0, 90.0, 133.0])
    for placement, axis in (((0.0, 90.0, 0.0), "x"), ((0.0, 0.0, 40.0), "y"), ((20.0, 30.0, 40.0), "z"),
                            ((20.0, 30.0, 40.0), "x")):
        got = rotated_stiffness(D, placement, axis, theta)
        for a, th in enumerate(theta):
            R = rot(np.eye(3)["xyz".index(axis)] * th) @ rot(placement)
            T = np.kron(np.eye(2), R.T)
            close(got[a], np.einsum("ji,fjk,kl->fil", T, D[:, :6, :6], T))
    # an axisymmetric bushing (axis local z) placed with its axis along global x, turned about global x
    k = np.diag([6.9e5, 6.9e5, 2.0e5, 40.0, 40.0, 15.0]).astype(complex)
    Dax = np.zeros((1, 12, 12), complex)
    Dax[0, :6, :6] = k
    got = rotated_stiffness(Dax, (0.0, 90.0, 0.0), "x", np.array([0.0, 35.0, 120.0]))
    close(got[1], got[0], 1e-12)
    close(got[2], got[0], 1e-12)


# -- built-in parts through their FMUs: the system file's parameters are the FMUs' -------------------------------

TYRES = """name = "two_tyres"
receiver = "t2"
connections = [["t1.rim", "t2.rim"]]
[frequencies]
start = 5.0
stop = 200.0
step = 15.0
[components.t1]
model = "tyre"
parameters = {{ k_radial = 3.0e5 }}
[components.t2]
model = "tyre"
placement = {{ position = [0.0, 0.0, 0.0], angles_deg = [10.0, 20.0, 30.0] }}
parameters = {{ {t2} }}
[[loads]]
name = "f"
component = "t1"
case = "fx"
"""


def test_regression_fmus_take_the_system_files_parameters(tmp_path):
    """--fmus: FMUs built from one system file run another's tunables (regression: the FMUs' build values were
    used, 54 % off); a build parameter the FMU cannot take is refused naming the component and parameter."""
    from orchestrator.cli import main
    from orchestrator.exports import build_system_fmus

    built = tmp_path / "built.toml"
    built.write_text(TYRES.format(t2="k_radial = 4.0e5, loss_scale = 3.0"))
    fmus = tmp_path / "fmus"
    build_system_fmus(str(built), out=str(fmus), progress=False)
    for t2 in ("k_radial = 4.0e5, loss_scale = 1.7", "k_radial = 4.0e5"):  # a new value; the default again
        s = tmp_path / "now.toml"
        s.write_text(TYRES.format(t2=t2))
        P_in, _ = power(s)
        P_fmu, _ = power(s, fmu_dir=str(fmus))
        close(P_fmu, P_in)
        assert not np.allclose(P_in, power(built)[0], rtol=1e-3)
    s.write_text(TYRES.format(t2="k_radial = 8.0e5"))
    with pytest.raises(InputError, match=r"component 't2': parameter k_radial = 800000.0 in the system file, but .*"
                                         r"built with k_radial = 400000.0"):
        power(s, fmu_dir=str(fmus))
    assert main(["run", str(s), "--fmus", str(fmus), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


BUSHING = """name = "tyre_bushing"
receiver = "t2"
connections = [["t1.rim", "b.outer"], ["b.inner", "t2.rim"]]
[frequencies]
start = 5.0
stop = 400.0
step = 35.0
[components.t1]
model = "tyre"
[components.b]
model = "bushing"
placement = {{ position = [0.0, 0.0, 0.0], angles_deg = [25.0, 50.0, -15.0] }}
parameters = {{ inner_radius = 0.012, outer_radius = 0.022, length = 0.06, n_radial = 3{b} }}
[components.t2]
model = "tyre"
parameters = {{ k_radial = 6.0e5 }}
[[loads]]
name = "f"
component = "t1"
case = "fy"
"""


@pytest.mark.parametrize("native", [False, True], ids=["pythonfmu", "native"])
def test_regression_bushing_fmus_take_another_rubber(tmp_path, native):
    """A bushing FMU built with the default rubber runs a system file's other rubber and loss factor through
    --fmus (regression: 19 % off — the FMU's own values were used), both FMU kinds, against in process."""
    from orchestrator.exports import build_system_fmus

    (tmp_path / "a.toml").write_text(BUSHING.format(b=""))
    build_system_fmus(str(tmp_path / "a.toml"), out=str(tmp_path / "f"), progress=False, native=native)
    s = tmp_path / "b.toml"
    s.write_text(BUSHING.format(b=', "rubber.G0" = 6.5e5, loss_scale = 1.3'))
    P_in, _ = power(s)
    assert not np.allclose(P_in, power(tmp_path / "a.toml")[0], rtol=1e-2)
    close(power(s, fmu_dir=str(tmp_path / "f"))[0], P_in, 1e-9)


def test_regression_fmu_without_build_record_is_refused_for_a_builtin(tmp_path):
    """An FMU of a built-in component that does not say what it was built from cannot stand in for it."""
    from fmus.build import build_fmu
    from orchestrator.registry import make_builtin

    s = tmp_path / "s.toml"
    s.write_text(TYRES.format(t2="k_radial = 4.0e5"))
    fmus = tmp_path / "f"
    for n, params in (("t1", {"k_radial": 3.0e5}), ("t2", {"k_radial": 4.0e5})):
        build_fmu(make_builtin("tyre", params, n), fmus, n)
    with pytest.raises(InputError, match="does not say which parameters it was built from"):
        power(s, fmu_dir=str(fmus))


# -- the other named regressions ---------------------------------------------------------------------------------

def test_regression_load_spectrum_rows_out_of_order_are_refused(setup, tmp_path):
    """A load spectrum whose frequencies do not increase (regression: np.interp misread it, power factors
    1, 1, 1, 1, 5.64 instead of 2.25, 6.25, 6.25, 2.25, 1) is refused naming the file and the row."""
    from orchestrator.system import load_system

    lines, body = write_system(tmp_path, setup["parts"], setup["placements"], setup["connections"],
                               {k: ("file", str(setup["tmp"] / v[1])) for k, v in setup["files"].items()})
    (tmp_path / "sp.csv").write_text("frequency_hz,amplitude\n0,1\n400,1\n200,3\n1000,1\n")
    body = [ln if ln != 'case = "fr"' else 'case = "fr"\nspectrum = "sp.csv"' for ln in body]
    p = system_file(tmp_path, lines, body, GRID)
    with pytest.raises(InputError, match=r"sp.csv: frequencies must increase strictly .* data row 3 \(200 Hz\)"):
        load_system(str(p))
    (tmp_path / "sp.csv").write_text("frequency_hz,amplitude_re,amplitude_im\n0,1,0\n200,3,1\n400,1,-2\n1000,1,0\n")
    P, _ = power(p)
    w = np.interp(GRID, [0, 200, 400, 1000], [1, 3, 1, 1]) + 1j * np.interp(GRID, [0, 200, 400, 1000], [0, 1, -2, 0])
    close(P[:, 0], setup["ref"][0][:, 0] * np.abs(w) ** 2)


def test_regression_two_paths_to_one_partner_have_distinct_names(tmp_path):
    """A receiver with two interfaces on one component: paths named ``<receiver interface>.<partner>``
    (regression: two ``power_arm_w`` columns, two ``arm`` rows, results.h5 paths [arm, arm])."""
    import csv

    import h5py

    from components.formats import save_component
    from orchestrator.cli import main

    rng = np.random.default_rng(9)
    src = Part(rng, "arm", [("e1", [0.0, 0.0, 0.0], np.eye(3)), ("e2", [0.0, 0.4, 0.0], np.eye(3))], 3, loads=["x"])
    rec = Part(rng, "car", [("m1", [0.0, 0.0, 0.0], np.eye(3)), ("m2", [0.0, 0.4, 0.0], np.eye(3))], 4)
    for p in (src, rec):
        save_component(p.component(), tmp_path / f"{p.name}.npz")
    (tmp_path / "s.toml").write_text(
        'name = "two"\nreceiver = "car"\nconnections = [["arm.e1", "car.m1"], ["arm.e2", "car.m2"]]\n'
        "[frequencies]\nstart = 10.0\nstop = 100.0\nstep = 30.0\n"
        '[components.arm]\nfile = "arm.npz"\n[components.car]\nfile = "car.npz"\n'
        '[[loads]]\nname = "x"\ncomponent = "arm"\ncase = "x"\n')
    out = tmp_path / "o"
    assert main(["run", str(tmp_path / "s.toml"), "--out", str(out), "--no-progress"]) == 0
    with open(out / "power.csv") as fh:
        header = next(csv.reader(fh))
    assert header == ["frequency_hz", "power_total_w", "power_m1.arm_w", "power_m2.arm_w"]
    with h5py.File(out / "results.h5") as h:
        assert [p.decode() for p in h.attrs["paths"]] == ["m1.arm", "m2.arm"]
    with open(out / "path_share.csv") as fh:
        assert {r["path"] for r in csv.DictReader(fh)} == {"m1.arm", "m2.arm"}


def test_regression_brake_pressure_unit_gives_one_answer(tmp_path):
    """uci brake pressure: the same 2.5 → 5 bar in bar, kPa and Pa gives +2.14 dB each (regression: +2.14,
    +2.42, +2.89 dB — the unit was only a label while γ was fitted in bar)."""
    from orchestrator.studies.brake import pressure_study

    got = []
    for unit, c in (("bar", 1.0), ("kPa", 100.0), ("Pa", 1e5), ("MPa", 0.1)):
        lines = pressure_study(f"{2.5 * c!r}:{5.0 * c!r}:{2.5 * c!r}", 2.5 * c, str(tmp_path / unit), unit=unit)
        got.append(float(lines[-1].rsplit(":", 1)[1].split()[0]))
    assert got == [2.14] * 4


def test_regression_table_fmu_checked_inside_its_range(tmp_path):
    """FMUComponent's default checks look at lines inside the FMU's declared range (regression: a table FMU
    over 20–400 Hz was refused because 10 and 1000 Hz are outside its table)."""
    import subprocess
    import sys

    from components.formats.tables import write_hdf5, read_hdf5
    from fmus.build import build_fmu

    rng = np.random.default_rng(6)
    p = Part(rng, "tab", [("a", [0.0, 0.0, 0.0], np.eye(3))], 2)
    write_hdf5(p.component(), np.linspace(20.0, 400.0, 20), tmp_path / "t.h5")
    path = build_fmu(read_hdf5(tmp_path / "t.h5"), tmp_path, "tab")
    code = ("import sys; from fmus.loader import FMUComponent; "
            "c = FMUComponent(sys.argv[1], checks='error'); print(c.valid_range_hz); c.close()")
    proc = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-1500:]
    assert "(20.0, 400.0)" in proc.stdout
