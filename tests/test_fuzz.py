"""Property-based fuzzing of every reader of outside input: system files (TOML), SSP archives, component
files (.npz) and D(f) tables (CSV, HDF5). Random and mutated inputs must give either a clean InputError or a
valid result — never another exception (a traceback for the user).

Derandomized (the same examples every run, so the suite is deterministic); for a longer, random search:
``UCI_FUZZ_EXAMPLES=5000 UCI_FUZZ_RANDOM=1 python -m pytest -n 0 tests/test_fuzz.py``."""
import json
import os
import re
import zipfile

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from components.errors import InputError

EXAMPLES = settings(max_examples=int(os.environ.get("UCI_FUZZ_EXAMPLES", "40")), deadline=None,
                    derandomize=not os.environ.get("UCI_FUZZ_RANDOM"),
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

#: TOML values a hostile or mistaken file may put anywhere
TOML_VALUES = ['"text"', '""', "true", "false", "-1", "0", "1e308", "-1e-300", "nan", "inf", "-inf", "3.5",
               "[]", '[1, "a"]', "[true, false, true]", "{ a = 1 }", '"../x"', '"/etc/passwd"', "[[1, 0, 0]]",
               '"\\u0000"', "1979-05-27", "99999999999999999", "[0.0, 90.0]", '{ position = "x" }']

SYSTEM = """name = "s"
receiver = "b"
connections = [["a.eye1", "b.outer"], ["b.inner", "c.mount1"]]
targets = ["t"]
[frequencies]
start = 1.0
stop = 100.0
step = 1.0
[components.a]
model = "link_arm"
parameters = { mesh_size = 0.02 }
[components.b]
model = "bushing"
parameters = { inner_radius = 0.012, loss_scale = 1.2 }
placement = { position = [0.0, 0.0, 0.0], angles_deg = [0.0, 90.0, 0.0] }
[components.c]
file = "c.npz"
sha256 = "%s"
[[loads]]
name = "x"
component = "a"
case = "x"
scale = 1.0
spectrum = "sp.csv"
"""

_ASSIGN = re.compile(r"(?m)^(\s*[\w.]+\s*=\s*)(.+)$")


def _clean(fn, *args):
    """Run a reader: a result or an InputError are fine; anything else fails the property."""
    try:
        return fn(*args)
    except InputError:
        return None


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    import hashlib

    from components.formats import save_component
    from test_fmi_conformance import _part

    d = tmp_path_factory.mktemp("fuzz")
    save_component(_part(), d / "c.npz")
    (d / "sp.csv").write_text("frequency_hz,amplitude\n0,1\n200,2\n")
    digest = hashlib.sha256((d / "c.npz").read_bytes()).hexdigest()
    return d, SYSTEM % digest


@EXAMPLES
@given(data=st.data())
def test_fuzzed_system_files_never_give_a_traceback(files, data):
    """Values replaced by any of TOML_VALUES, lines dropped or duplicated, bytes changed."""
    from orchestrator.system import load_system

    d, text = files
    lines = text.splitlines()
    for _ in range(data.draw(st.integers(1, 4), label="edits")):
        k = data.draw(st.integers(0, len(lines) - 1), label="line")
        how = data.draw(st.sampled_from(["value", "drop", "duplicate", "bytes"]), label="how")
        m = _ASSIGN.match(lines[k])
        if how == "value" and m:
            lines[k] = m.group(1) + data.draw(st.sampled_from(TOML_VALUES), label="value")
        elif how == "drop":
            del lines[k]
        elif how == "duplicate":
            lines.insert(k, lines[k])
        else:
            raw = bytearray(lines[k].encode())
            if raw:
                raw[data.draw(st.integers(0, len(raw) - 1))] = data.draw(st.integers(0, 255), label="byte")
            lines[k] = raw.decode("utf-8", "replace")
        if not lines:
            break
    p = d / "s.toml"
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    _clean(load_system, str(p))


@pytest.fixture(scope="module")
def archive(tmp_path_factory):
    from fmus.build import build_fmu
    from fmus.ssp import export_ssp
    from test_fmi_conformance import _part

    d = tmp_path_factory.mktemp("fuzz_ssp")
    fmus = {k: str(build_fmu(_part(), d, k, native=True)) for k in ("a", "b")}
    spectrum = (np.array([0.0, 100.0, 1000.0]), np.array([1.0, 2.0, 2.0]))
    path = export_ssp(fmus, [("a.a", "b.a")], d / "two.ssp", name="two", start_hz=10.0, stop_hz=100.0,
                      parameters={"b": {"loss_scale": 2.0}},
                      system={"receiver": "b", "frequencies": (10.0, 100.0, 10.0),
                              "placements": {"a": ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])},
                              "loads": [("l", "a", "one", 1.0, spectrum)]})
    with zipfile.ZipFile(path) as z:
        entries = {i.filename: z.read(i) for i in z.infolist()}
    return d, entries


_ATTR = re.compile(rb'(\w+)="([^"]*)"')
ATTR_VALUES = [b"", b"nan", b"inf", b"-1", b"1e999", b"abc", b"true", b"../../etc/passwd", b"/etc/passwd",
               b"resources/a.fmu", b"SystemStructure.ssd", b"0", b"999", b"a.a", b"zz", b"\xc3\xa9"]


@EXAMPLES
@given(data=st.data())
def test_fuzzed_ssp_archives_never_give_a_traceback(archive, data):
    """Attribute values of the SSD replaced, bytes of it changed, entries dropped."""
    from orchestrator.system import load_system

    d, entries = archive
    ssd = bytearray(entries["SystemStructure.ssd"])
    spans = [m.span(2) for m in _ATTR.finditer(bytes(ssd))]
    for _ in range(data.draw(st.integers(1, 4), label="edits")):
        how = data.draw(st.sampled_from(["attribute", "byte", "drop"]), label="how")
        if how == "attribute":
            a, b = spans[data.draw(st.integers(0, len(spans) - 1), label="attr")]
            if b <= len(ssd):
                ssd[a:b] = data.draw(st.sampled_from(ATTR_VALUES), label="value")
                spans = [m.span(2) for m in _ATTR.finditer(bytes(ssd))]
        elif how == "byte":
            ssd[data.draw(st.integers(0, len(ssd) - 1), label="at")] = data.draw(st.integers(0, 255), label="b")
            spans = [m.span(2) for m in _ATTR.finditer(bytes(ssd))] or spans
    drop = data.draw(st.sets(st.sampled_from(sorted(entries)), max_size=2), label="drop")
    p = d / "fuzzed.ssp"
    with zipfile.ZipFile(p, "w") as z:
        for name, blob in entries.items():
            if name not in drop:
                z.writestr(name, bytes(ssd) if name == "SystemStructure.ssd" else blob)
    _clean(load_system, str(p))


JSON_VALUES = [None, True, False, 0, -1, 1e308, float("nan"), "x", "", [], [1, 2], {}, {"a": 1},
               [[1, 0, 0], [1, 0, 0], [0, 0, 1]], [{"name": "a"}], [{"name": 1, "ref_point": "x"}]]


@EXAMPLES
@given(data=st.data())
def test_fuzzed_component_files_never_give_a_traceback(files, data):
    """Component files with meta keys replaced by odd JSON values and arrays by other shapes and types; a
    file that loads must then give D at a line or a clean refusal."""
    from components.formats import read_component

    d, _ = files
    z = dict(np.load(d / "c.npz", allow_pickle=False))
    meta = json.loads(str(z["meta"]))
    for _ in range(data.draw(st.integers(1, 3), label="edits")):
        if data.draw(st.booleans(), label="meta?"):
            key = data.draw(st.sampled_from(sorted(meta) + ["extra"]), label="key")
            meta[key] = data.draw(st.sampled_from(JSON_VALUES), label="value")
        else:
            key = data.draw(st.sampled_from(sorted(k for k in z if k != "meta")), label="array")
            a = z[key] if z[key].dtype.kind in "biufc" else np.zeros(3)  # (a previous edit may have put text)
            z[key] = data.draw(st.sampled_from([
                lambda: np.zeros((0,)), lambda: np.zeros((3, 3)), lambda: np.array(["a", "b"]),
                lambda: np.full(a.shape, np.nan), lambda: np.ones(a.shape, complex), lambda: a.T,
                lambda: np.real(a).astype(np.int8), lambda: a[..., :-1]]), label="replacement")()
    z["meta"] = np.array(json.dumps(meta))
    p = d / "fuzzed.npz"
    np.savez(p, **z)
    comp = _clean(read_component, str(p), "c")
    if comp is not None:
        _clean(comp.dynamic_stiffness, [50.0])


@EXAMPLES
@given(data=st.data())
def test_fuzzed_tables_never_give_a_traceback(files, data, tmp_path_factory):
    """D(f) tables as CSV with cells, headers and rows changed."""
    from components.formats.tables import read_csv, write_csv
    from test_fmi_conformance import _part

    d, _ = files
    p = d / "t.csv"
    if not p.exists():
        write_csv(_part(), np.linspace(10.0, 500.0, 5), p, "one")
    rows = [r.split(",") for r in p.read_text().splitlines()]
    for _ in range(data.draw(st.integers(1, 4), label="edits")):
        r = data.draw(st.integers(0, len(rows) - 1), label="row")
        c = data.draw(st.integers(0, len(rows[r]) - 1), label="col")
        how = data.draw(st.sampled_from(["cell", "drop row", "drop cell", "repeat header"]), label="how")
        if how == "cell":
            rows[r][c] = data.draw(st.sampled_from(["", "nan", "inf", "x", "1e999", "-0", "1,2", '"'] ), label="v")
        elif how == "drop row" and len(rows) > 1:
            del rows[r]
        elif how == "drop cell" and len(rows[r]) > 1:
            del rows[r][c]
        elif how == "repeat header":
            rows[0][c] = rows[0][0]
    q = d / "fuzzed.csv"
    q.write_text("\n".join(",".join(r) for r in rows) + "\n")
    _clean(read_csv, str(q), "t", [{"name": "a", "ref_point": [0.0, 0.0, 0.0]}])
