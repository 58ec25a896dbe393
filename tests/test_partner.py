"""Partner reduced matrices (.npz, MatrixMarket, Nastran OP4 and DMIG) with a row → interface-DOF map."""
import numpy as np
import pytest

from components.contract import interface_metadata
from components.errors import InputError
from components.formats.partner import from_matrix_market, from_npz, from_op4
from components.reduction import craig_bampton

F = np.array([5.0, 120.0, 480.0, 950.0])


@pytest.fixture(scope="module")
def partner_matrices(structure):
    """A block's CB-UCI matrices in a scrambled basis and row order, as a partner might send them."""
    block = craig_bampton(structure.substructures["sub2"], "uci", modes=8)
    rng = np.random.default_rng(7)
    nb, m = block.n_dofs, block.n_modes
    Tm = np.eye(nb + m)
    Tm[nb:, nb:] = np.linalg.qr(rng.normal(size=(m, m)))[0]
    Tm[nb:, :nb] = 1e-3 * rng.normal(size=(m, nb))  # internal coordinates carry some interface motion
    K, M, Ke = (Tm.T @ X @ Tm for X in (block.S, block.W, block.S_eta))
    perm = rng.permutation(nb + m)  # row order of the partner's file
    inv = np.argsort(perm)
    K, M, Ke = (X[np.ix_(perm, perm)] for X in (K, M, Ke))
    rows = inv[:nb]  # where each interface DOF ended up
    sym = lambda X: 0.5 * (X + X.T)  # noqa: E731
    return block, sym(K), sym(M), sym(Ke), rows


def _check(block, comp):
    D0, _ = block.dynamic_stiffness(F)
    D1, _ = comp.dynamic_stiffness(F)
    assert np.abs(D1 - D0).max() <= 1e-8 * np.abs(D0).max()


def test_npz_route(partner_matrices, tmp_path):
    block, K, M, Ke, rows = partner_matrices
    np.savez(tmp_path / "p.npz", K=K, M=M, K_eta=Ke, interface_rows=rows)
    _check(block, from_npz(tmp_path / "p.npz", "partner", interface_metadata(block.interfaces)))
    np.savez(tmp_path / "bad.npz", K=K)
    with pytest.raises(InputError, match="no array 'M'"):
        from_npz(tmp_path / "bad.npz", "partner", interface_metadata(block.interfaces))
    with pytest.raises(InputError, match="interface_rows"):
        from_npz(tmp_path / "p.npz", "partner", interface_metadata(block.interfaces), interface_rows=rows[:5])


def test_matrix_market_route(partner_matrices, tmp_path):
    from scipy.io import mmwrite

    block, K, M, Ke, rows = partner_matrices
    for name, X in (("K", K), ("M", M), ("Ke", Ke)):
        mmwrite(str(tmp_path / f"{name}.mtx"), X, precision=17)
    comp = from_matrix_market(tmp_path / "K.mtx", tmp_path / "M.mtx", "partner", interface_metadata(block.interfaces),
                              K_eta_path=tmp_path / "Ke.mtx", interface_rows=rows)
    _check(block, comp)


def test_op4_route_ascii_and_binary(partner_matrices, tmp_path):
    op4 = pytest.importorskip("pyyeti.nastran.op4")
    block, K, M, Ke, rows = partner_matrices
    for binary in (False, True):
        path = tmp_path / f"p{int(binary)}.op4"
        op4.write(str(path), {"KAA": K, "MAA": M, "K4AA": Ke}, binary=binary)
        comp = from_op4(path, "partner", interface_metadata(block.interfaces), K_eta="K4AA", interface_rows=rows)
        _check(block, comp)
    with pytest.raises(InputError, match="no matrix 'BAA'"):
        from_op4(path, "partner", interface_metadata(block.interfaces), K="BAA")
    (tmp_path / "bad.op4").write_bytes(b"\x00\x01 not an op4 file")
    with pytest.raises(InputError, match="bad.op4: cannot read OP4"):
        from_op4(tmp_path / "bad.op4", "partner", interface_metadata(block.interfaces))


def test_op4_written_by_an_independent_writer():
    """tests/fixtures/op4/partner_pynastran.op4 was written by pyNastran 1.4.1 (ASCII, double) from
    the matrices rebuilt here; read through our route it gives the same component as the arrays."""
    pytest.importorskip("pyyeti.nastran.op4")
    from pathlib import Path

    from components.contract import Interface
    from components.reduction.dense import from_matrices

    rng = np.random.default_rng(42)
    n = 10
    A = rng.normal(size=(n, n))
    K = A @ A.T + n * np.eye(n)
    B = rng.normal(size=(n, n))
    M = 1e-3 * (B @ B.T + n * np.eye(n))
    ifaces = interface_metadata([Interface("a", np.zeros(3))])
    ref = from_matrices("ref", K, M, ifaces, K_eta=0.05 * K)
    comp = from_op4(Path(__file__).parent / "fixtures" / "op4" / "partner_pynastran.op4", "partner", ifaces,
                    K_eta="K4AA")
    D0, _ = ref.dynamic_stiffness(F)
    D1, _ = comp.dynamic_stiffness(F)
    assert np.abs(D1 - D0).max() <= 1e-14 * np.abs(D0).max()


def test_the_walkthrough_runs_as_written(tmp_path, monkeypatch, capsys):
    """docs/partner-example.md, every command in order in an empty folder: the OEM's agreement, the
    supplier's wrap and check (two inputs, both FMU kinds), the OEM's check on receipt and the run with the
    swap — whose power into the body equals the OEM's own run."""
    import csv
    import re
    import shlex
    import subprocess
    import sys
    from pathlib import Path

    from orchestrator.cli import main

    pytest.importorskip("pyyeti")
    doc = (Path(__file__).parents[1] / "docs" / "partner-example.md").read_text()
    monkeypatch.chdir(tmp_path)
    files = re.findall(r"<!-- file: (\S+) -->\n```\w*\n(.*?)```", doc, re.S)
    assert {n for n, _ in files} == {"supplier_solver.py", "swapped.toml"}
    for name, body in files:
        (tmp_path / name).write_text(body)
    commands = [ln[2:] for block in re.findall(r"```console\n(.*?)```", doc, re.S)
                for ln in block.splitlines() if ln.startswith("$ ")]
    assert len(commands) == 8 and sum(c.startswith("uci check") for c in commands) == 2
    for cmd in commands:
        args = shlex.split(cmd)
        if args[0] == "python":
            proc = subprocess.run([sys.executable, *args[1:]], capture_output=True, text=True, timeout=600)
            assert proc.returncode == 0, proc.stderr[-2000:]
        else:
            assert args[0] == "uci" and main(args[1:]) == 0, (cmd, capsys.readouterr().err)

    def power(path):
        with open(path) as fh:
            rows = list(csv.reader(fh))
        return np.array([[float(x) for x in r[1:]] for r in rows[1:]])

    ours, swapped = power(tmp_path / "own/run/power.csv"), power(tmp_path / "received/run/power.csv")
    assert np.abs(swapped - ours).max() <= 1e-9 * np.abs(ours).max()
    assert "verdict: **conforms**" in (tmp_path / "received/check/check.md").read_text()


def test_dmig_route_written_with_pyyeti(partner_matrices, tmp_path):
    pytest.importorskip("pyyeti")
    import pandas as pd
    from pyyeti.nastran import bulk

    from components.formats.partner import from_dmig

    block, K, M, Ke, rows = partner_matrices
    n = K.shape[0]
    # the partner's DOFs: internal DOFs as scalar points 1001.., interface DOFs on grids 11 and 12
    labels = [(1001 + k, 0) for k in range(n)]
    iface_dofs = [(11 + i // 6, i % 6 + 1) for i in range(block.n_dofs)]
    for i, r in enumerate(rows):
        labels[r] = iface_dofs[i]
    idx = pd.MultiIndex.from_tuples(labels, names=["ID", "DOF"])
    frames = {k: pd.DataFrame(X, index=idx, columns=idx) for k, X in (("kaax", K), ("maax", M), ("k4aax", Ke))}
    with open(tmp_path / "p.pch", "w") as fh:
        bulk.wtdmig(fh, frames)
    comp = from_dmig(tmp_path / "p.pch", "partner", interface_metadata(block.interfaces), iface_dofs, K_eta="K4AAX")
    _check(block, comp)
    with pytest.raises(InputError, match="not in the DMIG"):
        from_dmig(tmp_path / "p.pch", "partner", interface_metadata(block.interfaces), [(99, 1)] * block.n_dofs)


def test_partner_km_archive_in_file_route_says_which_form_is_expected(tmp_path):
    """The partner archive of docs/partner-example.md (K, M, K_eta, interface_rows; no interface description)
    given as ``file =``: the message names the form and the two ways to a usable file."""
    import numpy as np
    import pytest

    from components.errors import InputError
    from components.formats.component_file import load_component

    np.savez(tmp_path / "p.npz", K=np.eye(6), M=np.eye(6), K_eta=np.zeros((6, 6)), interface_rows=np.arange(6))
    with pytest.raises(InputError, match=r"partner's K/M archive \(K, K_eta, M, interface_rows\).*partner.from_npz"):
        load_component(tmp_path / "p.npz")
    np.savez(tmp_path / "q.npz", X=np.eye(2))
    with pytest.raises(InputError, match="not a component file"):
        load_component(tmp_path / "q.npz")
