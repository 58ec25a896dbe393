"""The partner's side of a swap on the command line: the OEM exports an interface agreement, the supplier
wraps their own model of the part (OP4, DMIG, MatrixMarket, .npz, a CSV table; both FMU kinds) and checks it,
the OEM checks it on receipt and runs the system with it — which must equal the run with the OEM's own part.
Deliberately wrong parts are refused by `uci check` with the right reason each."""
import csv
import os

import numpy as np
import pytest

from components.contract import DOF_NAMES
from orchestrator.cli import main

FREQ = (20.0, 300.0, 2.0)  # the test system's lines: 141 of them (the shipped file runs 500)
#: the shipped suspension on its ladder body (suspension_ladder: the OEM's body without a cabin), its arm and
#: bushings coarser (as tests/suspension_rig.py): what is tested there is the route, not the mesh; the car body,
#: the part swapped here, stays the shipped ladder body (the DMIG bound is its own)
COARSE = {'model = "link_arm"\n': 'model = "link_arm"\nparameters = { mesh_size = 0.02 }\n',
          "length = 0.060 }": "length = 0.060, n_radial = 3 }"}


@pytest.fixture(scope="module")
def oem(tmp_path_factory):
    """The OEM's side: the suspension on a shorter grid, its own power, the car body's agreement with the
    OEM's D(f) beside it, and the car body's reduced matrices (what a supplier's model is made from)."""
    from importlib import resources

    from orchestrator.model import build_system
    from orchestrator.registry import make_builtin

    d = tmp_path_factory.mktemp("oem")
    text = (resources.files("orchestrator.systems") / "suspension_ladder.toml").read_text()
    text = text.replace("start = 1.0\nstop = 500.0\nstep = 1.0", "start = {}\nstop = {}\nstep = {}".format(*FREQ))
    assert "start = 20.0" in text
    for part, coarse in COARSE.items():  # the coarse parts the suspension tests build too (one cache entry each)
        text = text.replace(part, coarse)
        assert coarse in text
    system = d / "suspension.toml"
    system.write_text(text)
    with build_system(str(system), progress=False) as m:
        power = m.evaluate().power_total
    assert main(["agreement", str(system), "car", "--out", str(d / "car.toml"), "--reference", "--level-db", "0.5"]) == 0
    car = make_builtin("car_body", {}, "car")
    return dict(dir=d, system=system, text=text, power=power, agreement=d / "car.toml", car=car)


def _scrambled(car, seed=5, basis=True):
    """The car body's matrices as a supplier's solver might write them: rows in another order and (with
    ``basis``) the internal DOFs in another basis; ``rows``: where each interface DOF went."""
    rng = np.random.default_rng(seed)
    nb, m = car.n_dofs, car.n_modes
    Tm = np.eye(nb + m)
    if basis:
        Tm[nb:, nb:] = np.linalg.qr(rng.normal(size=(m, m)))[0]
        Tm[nb:, :nb] = 1e-3 * rng.normal(size=(m, nb))
    K, M, Ke = (Tm.T @ X @ Tm for X in (car.S, car.W, car.S_eta))
    perm = rng.permutation(nb + m)
    K, M, Ke = (0.5 * (X + X.T) for X in (X[np.ix_(perm, perm)] for X in (K, M, Ke)))
    return K, M, Ke, np.argsort(perm)[:nb]


def _write_map(path, interfaces, columns):
    """interface, dof, then ``columns(k)`` per interface DOF k."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        rows = [[i, d, *columns(6 * n + j)] for n, i in enumerate(interfaces) for j, d in enumerate(DOF_NAMES)]
        w.writerows([["interface", "dof", *(["row"] if len(rows[0]) == 3 else ["grid", "component"])]] + rows)


def _supplier_inputs(oem, d):
    """The car body in each form a supplier sends: {label: (input, extra uci wrap arguments)}."""
    from scipy.io import mmwrite

    from components.formats.tables import write_csv

    pytest.importorskip("pyyeti")
    import pandas as pd
    from pyyeti.nastran import bulk, op4

    car = oem["car"]
    K, M, Ke, rows = _scrambled(car)
    names = [i.name for i in car.interfaces]
    _write_map(d / "rows.csv", names, lambda k: [int(rows[k])])
    np.savez(d / "car_km.npz", K=K, M=M, K_eta=Ke, interface_rows=rows)
    for label, X in (("K", K), ("M", M), ("Ke", Ke)):
        mmwrite(str(d / f"car_{label}.mtx"), X)
    op4.write(str(d / "car.op4"), {"KAA": K, "MAA": M, "K4AA": Ke})
    labels = [(1001 + k, 0) for k in range(K.shape[0])]  # internal DOFs as scalar points
    grid_dofs = [(11 + k // 6, k % 6 + 1) for k in range(car.n_dofs)]  # the interfaces on grids 11, 12
    for k, r in enumerate(rows):
        labels[r] = grid_dofs[k]
    idx = pd.MultiIndex.from_tuples(labels, names=["ID", "DOF"])
    with open(d / "car.pch", "w") as fh:
        bulk.wtdmig(fh, {k: pd.DataFrame(X, index=idx, columns=idx) for k, X in
                         (("kaax", K), ("maax", M), ("k4aax", Ke))})
    _write_map(d / "grids.csv", names, lambda k: list(grid_dofs[k]))
    write_csv(car, np.arange(FREQ[0], FREQ[1] + 1e-9, FREQ[2]), d / "car_table.csv")
    return {
        "npz": (d / "car_km.npz", []),
        "MatrixMarket": (d / "car_K.mtx", ["--mass", str(d / "car_M.mtx"), "--damping", str(d / "car_Ke.mtx"),
                                           "--map", str(d / "rows.csv")]),
        "OP4": (d / "car.op4", ["--matrices", "KAA,MAA,K4AA", "--map", str(d / "rows.csv")]),
        "DMIG": (d / "car.pch", ["--matrices", "KAAX,MAAX,K4AAX", "--map", str(d / "grids.csv")]),
        "CSV table": (d / "car_table.csv", []),
    }


#: a DMIG file's large-field cards hold 10 significant digits (pyyeti writes 1.234567890D+07): the route is
#: exact to that rounding of its input, which the condensation of the basis-changed matrices carries to
#: 2e-7 of D (6.6e-9 for the plain Craig–Bampton form, measured); every other route is exact to round-off
ROUNDING = {"DMIG": 1e-6}


def _run_with(oem, fmu, tmp_path):
    from orchestrator.model import build_system

    text = oem["text"].replace('[components.car]\nmodel = "car_body"', f'[components.car]\nfmu = "{fmu}"')
    assert text != oem["text"]
    path = tmp_path / "swapped.toml"
    path.write_text(text)
    with build_system(str(path), progress=False) as m:
        return m.evaluate().power_total


def test_the_agreement_says_what_to_deliver_and_validates_against_its_schema(oem):
    """The exported agreement carries the car body's interfaces in its own frame, the system's lines, the
    conventions, free (from the OEM's D(0)), the reference D(f) with its digest; it validates against the
    shipped JSON Schema, and the reader refuses an edited or foreign one by key."""
    import json
    import tomllib

    import jsonschema

    from components.errors import InputError
    from components.formats.agreement import SCHEMA, read_agreement

    a = read_agreement(oem["agreement"])
    car = oem["car"]
    assert [i["name"] for i in a.interfaces] == [i.name for i in car.interfaces]
    assert np.allclose([i["ref_point"] for i in a.interfaces], [i.ref_point for i in car.interfaces])
    assert a.frequencies == FREQ and a.grounded is False and a.loads == []
    assert a.reference["file"] == "car_reference.h5" and a.accuracy["level_db"] == 0.5
    raw = tomllib.loads(oem["agreement"].read_text())
    schema = json.loads(SCHEMA.read_text())
    jsonschema.validate(raw, schema)
    text = oem["agreement"].read_text()
    for change, message in (
            (lambda s: s.replace("step = 2.0", "step = 3.0"), "does not match its content"),
            (lambda s: s.replace('format = "uci-agreement/1"', 'format = "uci-agreement/2"'), "format = 'uci-agreement/2'"),
            (lambda s: s.replace('"ux", "uy"', '"uy", "ux"'), "dof_order = "),
            (lambda s: s.replace('name = "mount2"', 'name = "../m"'), "name '../m' is not allowed"),
            (lambda s: s.replace("grounded = false", "grounded = 0"), "grounded = 0: expected true or false")):
        bad = oem["dir"] / "bad.toml"
        bad.write_text(change(text))
        with pytest.raises(InputError, match=message):
            read_agreement(bad)
        if "does not match" not in message:
            with pytest.raises(jsonschema.ValidationError):
                jsonschema.validate(tomllib.loads(bad.read_text()), schema)


def test_a_supplier_model_in_every_form_wraps_checks_and_equals_the_oems_part(oem, tmp_path, capsys):
    """OP4, DMIG, MatrixMarket, .npz and a CSV table, alternating FMU kinds: uci wrap makes a conforming FMU
    (the agreement's id and the input's SHA-256 in its model description), uci check accepts it (exit 0,
    check.md, CSV and PNGs), and the suspension run with it equals the run with the OEM's car body: ≤ 1e-9 for
    the matrices (DMIG: to the rounding of its 10-digit cards, ROUNDING); the table, given on the agreed lines,
    is exact there (linear interpolation between them)."""
    import hashlib

    from fmus.model_description import provenance_record

    inputs = _supplier_inputs(oem, tmp_path)
    for k, (label, (path, extra)) in enumerate(inputs.items()):
        out = tmp_path / label.replace(" ", "_") / "car.fmu"
        out.parent.mkdir()
        native = ["--native"] if k % 2 else []
        assert main(["wrap", str(path), "--agreement", str(oem["agreement"]), "--out", str(out)] + extra + native) == 0, \
            capsys.readouterr().err
        rec = provenance_record(out)
        assert rec["input"]["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest(), label
        assert rec["agreement"]["id"].startswith("suspension_ladder/car/")
        report = out.parent / "check"
        code = main(["check", str(out), "--agreement", str(oem["agreement"]), "--out", str(report)])
        text = capsys.readouterr()
        assert code == 0, (label, text.err)
        assert "CONFORMS" in text.out and "comparison: max per-DOF level difference" in text.out
        assert {"check.md", "check_lines.csv", "check_levels.png", "check_reciprocity_passivity.png"} <= set(
            os.listdir(report))
        P = _run_with(oem, out, tmp_path)
        err = np.abs(P - oem["power"]).max() / np.abs(oem["power"]).max()
        assert err <= ROUNDING.get(label, 1e-9), (label, err)


def _wrong_parts(oem, d):
    """Supplier parts that must be refused, with the reason uci check must give: {label: (file, reason)}."""
    from components.formats.tables import write_csv, write_hdf5
    from components.reduction import from_matrices
    from fmus.build import build_fmu

    car = oem["car"]
    meta = [{"name": i.name, "ref_point": i.ref_point.tolist(), "axes": i.axes.tolist()} for i in car.interfaces]
    f = np.arange(FREQ[0], FREQ[1] + 1e-9, FREQ[2])
    moved = [dict(m) for m in meta]
    moved[1]["ref_point"] = (np.asarray(moved[1]["ref_point"]) + [0.0, 0.01, 0.0]).tolist()
    write_hdf5(from_matrices("car", car.S, car.W, moved, K_eta=car.S_eta), f, d / "moved.h5")
    swap = np.arange(car.S.shape[0])
    swap[[0, 1]] = swap[[1, 0]]  # mount1's ux and uy swapped by a wrong DOF map
    K, M, Ke = (X[np.ix_(swap, swap)] for X in (car.S, car.W, car.S_eta))
    build_fmu(from_matrices("car", K, M, meta, K_eta=Ke), d / "swapped", "car", native=True)
    build_fmu(from_matrices("car", car.S, car.W, meta, K_eta=-car.S_eta), d / "active", "car")
    write_csv(car, np.arange(FREQ[0], FREQ[1] + 1e-9, 5.0), d / "coarse.csv")
    return {
        "moved reference point": (d / "moved.h5", "interfaces: interface 'mount2': reference point .* is 0.01 m from "
                                                  "the agreed"),
        "swapped DOFs": (d / "swapped" / "car.fmu", "rigid body: .*D\\(0\\) resists a rigid motion"),
        "an active loss factor": (d / "active" / "car.fmu", "passivity: .*Im D has a negative eigenvalue"),
        "a too-coarse table": (d / "coarse.csv", "frequency coverage: the table is too coarse: lines 20 and 25 Hz "
                                                 "are 5 Hz apart, more than the agreed step 2 Hz"),
    }


def test_wrong_supplier_parts_are_refused_with_the_reason(oem, tmp_path, capsys):
    """A moved reference point, swapped DOFs, an active loss factor and a too-coarse table: uci check exits 1
    naming the failed check, and still writes its report; uci wrap of such an input writes no FMU."""
    import re

    for label, (path, reason) in _wrong_parts(oem, tmp_path).items():
        report = tmp_path / f"report_{label.replace(' ', '_')}"
        assert main(["check", str(path), "--agreement", str(oem["agreement"]), "--out", str(report)]) == 1, label
        err = capsys.readouterr().err
        assert re.search(reason, err), (label, err)
        assert "Traceback" not in err and (report / "check.md").is_file()
        assert "does not conform" in (report / "check.md").read_text()
        if path.suffix in (".h5", ".csv"):
            out = tmp_path / f"wrapped_{label.replace(' ', '_')}" / "car.fmu"
            out.parent.mkdir()
            assert main(["wrap", str(path), "--agreement", str(oem["agreement"]), "--out", str(out)]) == 1, label
            assert re.search(reason, capsys.readouterr().err) and not out.exists(), label


def test_a_part_wrapped_against_another_agreement_is_refused(oem, tmp_path, capsys):
    """An agreement of another system version (the grid changed): the FMU stamped with the old one is refused
    by the new one by name."""
    from orchestrator.registry import make_builtin  # noqa: F401  (the car is cached by the fixture)

    np.savez(tmp_path / "car_km.npz", K=oem["car"].S, M=oem["car"].W, K_eta=oem["car"].S_eta)
    out = tmp_path / "car.fmu"
    assert main(["wrap", str(tmp_path / "car_km.npz"), "--agreement", str(oem["agreement"]), "--out", str(out)]) == 0
    newer = tmp_path / "suspension2.toml"
    newer.write_text(oem["text"].replace("step = 2.0", "step = 1.0"))
    assert main(["agreement", str(newer), "car", "--out", str(tmp_path / "car2.toml")]) == 0
    capsys.readouterr()
    assert main(["check", str(out), "--agreement", str(tmp_path / "car2.toml"), "--out", str(tmp_path / "r")]) == 1
    assert "provenance: wrapped against agreement 'suspension_ladder/car/" in capsys.readouterr().err


BAD_WRAPS = {
    "a DOF map short of an interface": (lambda d: (d / "short.csv").write_text("interface,dof,row\nmount1,ux,0\n"),
                                        ["--map", "{d}/short.csv"], "no row for mount1.uy"),
    "a map naming another interface": (lambda d: (d / "other.csv").write_text("interface,dof,row\nhub,ux,0\n"),
                                       ["--map", "{d}/other.csv"], "interface 'hub' is not in the agreement"),
    "matrices of another size": (lambda d: np.savez(d / "small.npz", K=np.eye(6), M=np.eye(6)), [], "small.npz"),
    "an unknown input type": (lambda d: (d / "car.xyz").write_text("x"), [], "unknown input type .xyz"),
    "a non-symmetric stiffness": (lambda d: np.savez(d / "asym.npz", K=np.triu(np.ones((12, 12))) + 12 * np.eye(12),
                                                     M=np.eye(12)), [], "symmetric"),
    "a corrupt OP4": (lambda d: (d / "bad.op4").write_bytes(b"\x00\x01garbage" * 10), [], "cannot read OP4"),
    "a corrupt npz": (lambda d: (d / "cut.npz").write_bytes(b"PK\x03\x04" + b"\x00" * 40), [],
                      "cut.npz: not a NumPy .npz archive"),
}


@pytest.mark.parametrize("case", sorted(BAD_WRAPS))
def test_bad_supplier_inputs_are_refused_by_name_and_no_fmu_is_written(oem, tmp_path, capsys, case):
    make, extra, message = BAD_WRAPS[case]
    make(tmp_path)
    src = {"a DOF map short of an interface": "car_km.npz", "a map naming another interface": "car_km.npz"}.get(case)
    if src:
        np.savez(tmp_path / src, K=oem["car"].S, M=oem["car"].W)
    path = tmp_path / (src or next(p for p in os.listdir(tmp_path) if p.split(".")[-1] in ("npz", "xyz", "op4")))
    out = tmp_path / "out" / "car.fmu"
    code = main(["wrap", str(path), "--agreement", str(oem["agreement"]), "--out", str(out)]
                + [e.format(d=tmp_path) for e in extra])
    err = capsys.readouterr().err
    assert code == 2 and message in err and "Traceback" not in err, err
    assert not out.exists()


def test_a_bushing_delivered_as_a_table_equals_the_oems_bushing(oem, tmp_path, capsys):
    """A bushing: its agreement (two interfaces, free), the supplier's D(f) as a CSV table on the agreed lines,
    wrapped as both FMU kinds, accepted, and the suspension with it equals the OEM's run to round-off (a table
    on the system's lines is exact there; between lines it is interpolated linearly, which the agreed step
    bounds). A rubber bushing's D(f) follows its viscoelastic G(ω): reduced K/M matrices with a constant loss
    factor are another model of it, not the same one, so the bushing is swapped as a table — and as measured
    FRFs (UFF58 receptances, one node per interface)."""
    from components.formats.agreement import read_agreement
    from components.formats.tables import write_csv
    from orchestrator.model import build_system
    from orchestrator.registry import make_builtin

    d = oem["dir"]
    assert main(["agreement", str(oem["system"]), "bushing1", "--out", str(tmp_path / "b1.toml")]) == 0
    a = read_agreement(tmp_path / "b1.toml")
    assert [i["name"] for i in a.interfaces] == ["inner", "outer"] and not a.grounded
    bushing = make_builtin("bushing", {"inner_radius": 0.012, "outer_radius": 0.022, "length": 0.060, "n_radial": 3},
                           "bushing1")
    write_csv(bushing, a.f_hz, tmp_path / "b1.csv")
    for native in ([], ["--native"]):
        out = tmp_path / ("native" if native else "pythonfmu") / "bushing1.fmu"
        out.parent.mkdir()
        assert main(["wrap", str(tmp_path / "b1.csv"), "--agreement", str(tmp_path / "b1.toml"), "--out", str(out)]
                    + native) == 0, capsys.readouterr().err
        assert main(["check", str(out), "--agreement", str(tmp_path / "b1.toml"), "--out", str(out.parent / "c")]) == 0
        text = oem["text"].replace('[components.bushing1]\nmodel = "bushing"\nparameters = { inner_radius = 0.012, '
                                   'outer_radius = 0.022, length = 0.060, n_radial = 3 }', f'[components.bushing1]\nfmu = "{out}"')
        assert text != oem["text"]
        (d / "b_swapped.toml").write_text(text)
        with build_system(str(d / "b_swapped.toml"), progress=False) as m:
            P = m.evaluate().power_total
        assert np.abs(P - oem["power"]).max() <= 1e-9 * np.abs(oem["power"]).max()
    # measured FRFs: the bushing's receptance H = D⁻¹ as UFF58 records, one node per interface
    import pyuff

    D = bushing.dynamic_stiffness(a.f_hz)[0]
    H = np.linalg.inv(D)
    sets = [pyuff.prepare_58(func_type=4, rsp_node=101 + i // 6, rsp_dir=i % 6 + 1, ref_node=101 + j // 6,
                             ref_dir=j % 6 + 1, id1=f"H{i}_{j}", ordinate_spec_data_type=8,
                             orddenom_spec_data_type=13, abscissa_spec_data_type=18, data=H[:, i, j], x=a.f_hz)
            for i in range(12) for j in range(12)]
    pyuff.UFF(str(tmp_path / "b1.uff")).write_sets(sets, mode="overwrite")
    (tmp_path / "nodes.csv").write_text("interface,node\ninner,101\nouter,102\n")
    out = tmp_path / "uff" / "bushing1.fmu"
    out.parent.mkdir()
    assert main(["wrap", str(tmp_path / "b1.uff"), "--agreement", str(tmp_path / "b1.toml"), "--out", str(out),
                 "--map", str(tmp_path / "nodes.csv")]) == 0, capsys.readouterr().err
    text = oem["text"].replace('[components.bushing1]\nmodel = "bushing"\nparameters = { inner_radius = 0.012, '
                               'outer_radius = 0.022, length = 0.060, n_radial = 3 }', f'[components.bushing1]\nfmu = "{out}"')
    assert text != oem["text"]
    (d / "b_swapped.toml").write_text(text)
    with build_system(str(d / "b_swapped.toml"), progress=False) as m:
        P = m.evaluate().power_total
    err = np.abs(P - oem["power"]).max() / np.abs(oem["power"]).max()
    # ASCII UFF58 holds the FRFs to its printed digits, and D = H⁻¹ of the stiff
    # bushing amplifies that rounding: 3e-9 of the power, measured
    assert err <= 1e-7, err
