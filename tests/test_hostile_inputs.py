"""Hostile inputs, table-driven: each case is a file or value a partner (or an attacker) could hand us, and
the one clean refusal it must get — a message naming the file, element and value, no traceback, nothing
read, run or extracted from outside the input."""
import os
import subprocess
import sys
import zipfile

import pytest

from components.errors import InputError


@pytest.fixture(scope="module")
def archive(tmp_path_factory):
    """A small SSP archive (two native parts, a load with a spectrum) to mutate."""
    import numpy as np

    from fmus.build import build_fmu
    from fmus.ssp import export_ssp
    from test_fmi_conformance import _part

    d = tmp_path_factory.mktemp("hostile")
    fmus = {k: str(build_fmu(_part(), d, k, native=True)) for k in ("a", "b")}
    spectrum = (np.array([0.0, 100.0, 1000.0]), np.array([1.0, 2.0, 2.0]))
    return export_ssp(fmus, [("a.a", "b.a")], d / "two.ssp", name="two", start_hz=10.0, stop_hz=100.0,
                      parameters={"b": {"loss_scale": 2.0}},
                      system={"receiver": "b", "frequencies": (10.0, 100.0, 10.0), "placements":
                              {"a": ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])},
                              "loads": [("l", "a", "one", 1.0, spectrum)]})


def _rewrite(src, dst, ssd=None, extra=()):
    """A copy of archive ``src`` with its SSD text changed by ``ssd`` and entries ``extra`` added:
    [(ZipInfo or name, bytes)]."""
    with zipfile.ZipFile(src) as z, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as out:
        for info in z.infolist():
            data = z.read(info)
            if info.filename == "SystemStructure.ssd" and ssd is not None:
                data = ssd(data.decode()).encode()
            out.writestr(info, data)
        for info, data in extra:
            out.writestr(info, data)
    return dst


def _symlink_entry():
    info = zipfile.ZipInfo("resources/link")
    info.external_attr = (0o120777 << 16)
    return info, b"/etc/passwd"


BOMB = 64 << 20  # zeros: deflate makes ~64 kB of them

CASES = {
    "FMU from an absolute path": (lambda s: s.replace('source="resources/a.fmu"', 'source="{fmu}"'), (),
                                  "is not a path inside the archive"),
    "FMU from outside by ..": (lambda s: s.replace('source="resources/a.fmu"', 'source="../../../etc/passwd"'), (),
                               "is not a path inside the archive"),
    "FMU the archive lacks": (lambda s: s.replace('source="resources/a.fmu"', 'source="resources/zz.fmu"'), (),
                              "is not a .fmu entry of the archive"),
    "FMU that is not an .fmu": (lambda s: s.replace('source="resources/a.fmu"', 'source="SystemStructure.ssd"'), (),
                                "is not a .fmu entry"),
    "spectrum from outside": (lambda s: s.replace('spectrum="resources/spectra/load1.csv"',
                                                  'spectrum="../../../../../../etc/passwd"'), (),
                              "is not a path inside the archive"),
    "spectrum the archive lacks": (lambda s: s.replace('spectrum="resources/spectra/load1.csv"',
                                                       'spectrum="resources/spectra/none.csv"'), (),
                                   "is not an entry of the archive"),
    "NTF table from outside": (lambda s: s.replace('receiver="b"', 'receiver="b" ntf="/etc/passwd"'), (),
                               "is not a path inside the archive"),
    "placement x = nan": (lambda s: s.replace('component="a" x="0.0"', 'component="a" x="nan"'), (),
                          "component 'a' placement.position: expected three numbers"),
    "placement x = inf": (lambda s: s.replace('component="a" x="0.0"', 'component="a" x="inf"'), (),
                          "component 'a' placement.position: expected three numbers"),
    "placement angle_x = 999": (lambda s: s.replace('angle_x="0.0"', 'angle_x="999"'), (),
                                "component 'a' placement: angles_deg must be three finite angles"),
    "placement of no component": (lambda s: s.replace('component="a" x=', 'component="zz" x='), (),
                                  "a placement of 'zz', which is not a component"),
    "Real parameter 'abc'": (lambda s: s.replace('<ssv:Boolean value="true" />', '<ssv:Real value="abc" />', 1), (),
                             "component 'a': parameter 'time_is_frequency': Real value 'abc' is not a number"),
    "Real parameter nan": (lambda s: s.replace('<ssv:Parameter name="loss_scale"><ssv:Real value="2.0" />',
                                               '<ssv:Parameter name="loss_scale"><ssv:Real value="nan" />'), (),
                           "Real value 'nan' is not finite"),
    "Boolean parameter 'yes'": (lambda s: s.replace('<ssv:Boolean value="true" />', '<ssv:Boolean value="yes" />', 1),
                                (), "Boolean value 'yes' is not true or false"),
    "load scale nan": (lambda s: s.replace('scale="1.0"', 'scale="nan"'), (),
                       "load 'l': its scale and spectrum must be finite"),
    "a symbolic link inside": (None, (_symlink_entry(),), "is a symbolic link"),
    "an entry outside by ..": (None, (("../../evil.txt", b"x"),), "is not a path inside the archive"),
    "an absolute entry": (None, (("/tmp/evil.txt", b"x"),), "is not a path inside the archive"),
    "a decompression bomb": (None, (("resources/bomb.bin", bytes(BOMB)),), "refused as a decompression bomb"),
    "no SSD": ("drop", (), "no SystemStructure.ssd"),
    "not a zip": ("garbage", (), "not a readable"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_hostile_ssp_archive_is_refused_by_name(archive, tmp_path, case, monkeypatch):
    """Each hostile archive: one InputError naming the archive and what is wrong, before anything of it is
    extracted; nothing outside it read (the message never quotes /etc/passwd)."""
    import glob
    import tempfile

    from orchestrator.system import load_system

    ssd, extra, want = CASES[case]
    bad = tmp_path / "bad.ssp"
    outside = tmp_path / "outside.fmu"
    outside.write_bytes(open(archive, "rb").read())  # an FMU-sized file outside the archive
    if ssd == "garbage":
        bad.write_bytes(b"PK\x03\x04 not really a zip")
    elif ssd == "drop":
        with zipfile.ZipFile(archive) as z, zipfile.ZipFile(bad, "w") as out:
            for info in z.infolist():
                if info.filename != "SystemStructure.ssd":
                    out.writestr(info, z.read(info))
    else:
        fn = None if ssd is None else (lambda s: ssd(s).replace("{fmu}", str(outside)))
        _rewrite(archive, bad, fn, extra)
    monkeypatch.setenv("TMPDIR", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    tempfile.tempdir = None
    try:
        with pytest.raises(InputError) as exc:
            load_system(str(bad))
    finally:
        tempfile.tempdir = None
    assert want in str(exc.value) and str(bad) in str(exc.value), str(exc.value)
    assert "root:" not in str(exc.value)
    if case not in ("placement x = nan", "placement x = inf", "placement angle_x = 999", "placement of no component",
                    "load scale nan"):
        assert not glob.glob(str(tmp_path / "tmp" / "uci_ssp_*")), "extracted before refusing"


def test_archive_limits_are_stated_and_raisable(archive, tmp_path, monkeypatch):
    """UCI_MAX_EXTRACT_MB bounds the uncompressed size (refused naming the size and the variable); a
    value that is not a size is refused too."""
    from fmus.archive import safe_extract

    monkeypatch.setenv("UCI_MAX_EXTRACT_MB", "0.01")
    with pytest.raises(InputError, match=r"MiB uncompressed, more than the 0 MiB allowed \(raise UCI_MAX_EXTRACT_MB"):
        safe_extract(archive, tmp_path / "x")
    assert not (tmp_path / "x").exists() or not any((tmp_path / "x").iterdir())
    monkeypatch.setenv("UCI_MAX_EXTRACT_MB", "lots")
    with pytest.raises(InputError, match="UCI_MAX_EXTRACT_MB = 'lots'"):
        safe_extract(archive, tmp_path / "y")
    monkeypatch.setenv("UCI_MAX_EXTRACT_MB", "100")
    assert "SystemStructure.ssd" in safe_extract(archive, tmp_path / "z")


def test_the_command_line_refuses_a_hostile_archive_cleanly(archive, tmp_path):
    """Through `uci run`: exit 2, the message, no traceback, no output folder content."""
    bad = _rewrite(archive, tmp_path / "bad.ssp",
                   lambda s: s.replace('spectrum="resources/spectra/load1.csv"', 'spectrum="../../../../../../etc/passwd"'))
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(bad), "--out", str(out),
                           "--no-progress"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr
    assert "is not a path inside the archive" in proc.stderr and "Traceback" not in proc.stderr
    assert "root:" not in proc.stderr + proc.stdout
    assert not out.exists() or not [p for p in out.iterdir() if not p.name.startswith(".")]


def test_checkpoints_never_follow_a_link_out_of_the_output_folder(tmp_path):
    """A pre-existing ``--out/.sweep`` (or key folder) that is a symbolic link — to anywhere — is refused
    before a chunk is written; a real folder is used."""
    from orchestrator.sweep import _checkpoint_folder

    out, elsewhere = tmp_path / "out", tmp_path / "elsewhere"
    out.mkdir()
    elsewhere.mkdir()
    (out / ".sweep").symlink_to(elsewhere)
    with pytest.raises(InputError, match="is a link or a file"):
        _checkpoint_folder(str(out), "k")
    assert not any(elsewhere.iterdir())
    (out / ".sweep").unlink()
    (out / ".sweep").mkdir()
    (out / ".sweep" / "k").symlink_to(elsewhere)
    with pytest.raises(InputError, match="is a link or a file"):
        _checkpoint_folder(str(out), "k")
    (out / ".sweep" / "k").unlink()
    assert _checkpoint_folder(str(out), "k") == os.path.join(str(out), ".sweep", "k")


SYSTEM = """
name = "s"
receiver = "b"
connections = [["a.eye1", "b.outer"]]
[frequencies]
start = 1.0
stop = 100.0
step = 1.0
[components.a]
model = "link_arm"
[components.b]
model = "bushing"
placement = { position = [0.0, 0.0, 0.0], angles_deg = [0.0, 90.0, 0.0] }
[[loads]]
name = "x"
component = "a"
case = "x"
scale = 1.0
"""

SYSTEM_CASES = {  # (the edit, what the one message must say)
    "angles_deg of booleans": (("angles_deg = [0.0, 90.0, 0.0]", "angles_deg = [true, false, true]"),
                               "placement.angles_deg: expected three numbers"),
    "position as text": (("position = [0.0, 0.0, 0.0]", 'position = ["0", "0", "0"]'),
                         "placement.position: expected three numbers"),
    "a boolean load scale": (("scale = 1.0", "scale = true"), "load 'x': scale = True: expected a number (not true/false)"),
    "a load scale of 0": (("scale = 1.0", "scale = 0.0"), "scale = 0 makes the load vanish"),
    "a load scale as text": (("scale = 1.0", 'scale = "2"'), "load 'x': scale = '2': expected a number (not text)"),
    "stop as text": (("stop = 100.0", 'stop = "100"'), "[frequencies] stop = '100': expected a number (not text)"),
    "start as a boolean": (("start = 1.0", "start = true"), "[frequencies] start = True: expected a number"),
    "a step of nan": (("step = 1.0", "step = nan"), "[frequencies] step = nan: expected a finite number"),
    "no stop": (("stop = 100.0\n", ""), "missing ['stop']"),
}


@pytest.mark.parametrize("case", sorted(SYSTEM_CASES))
def test_a_mistyped_system_file_value_is_refused_by_name(tmp_path, case):
    """Values TOML can carry but a system cannot mean — a bool or text where a number belongs, a scale of
    zero, a NaN — refused with one message naming the file and key (regression: accepted silently, or
    accepted on one key and refused on its neighbour)."""
    from orchestrator.system import load_system

    (old, new), want = SYSTEM_CASES[case]
    assert old in SYSTEM
    (tmp_path / "s.toml").write_text(SYSTEM.replace(old, new, 1))
    with pytest.raises(InputError) as exc:
        load_system(str(tmp_path / "s.toml"))
    assert want in str(exc.value) and "s.toml" in str(exc.value), str(exc.value)


def test_degenerate_interface_axes_are_refused_naming_the_interface():
    """Axes [[1,0,0],[1,0,0],[0,0,1]] (two equal), a reflection, a NaN reference point: refused where an
    interface is made (every route: component files, tables, FMUs, partner matrices)."""
    from components.contract import uci_interfaces

    for axes, want in (([[1, 0, 0], [1, 0, 0], [0, 0, 1]], "three orthonormal axes"),
                       ([[1, 0, 0], [0, 1, 0], [0, 0, -1]], "right-handed"),
                       ([[1, 0, 0], [0, True, 0], [0, 0, 1]], "not true/false")):
        with pytest.raises(InputError, match=want) as exc:
            uci_interfaces([{"name": "eye", "ref_point": [0, 0, 0], "axes": axes}])
        assert "interface 'eye'" in str(exc.value)
    with pytest.raises(InputError, match="interface 'eye': ref_point"):
        uci_interfaces([{"name": "eye", "ref_point": [0, float("nan"), 0]}])


@pytest.mark.parametrize("value", ["big", True, None, [1.0], float("nan")])
@pytest.mark.parametrize("which", ["reduced", "bushing"])
def test_a_tunable_parameter_of_the_wrong_type_is_refused_by_name(which, value):
    """``parameters = { loss_scale = "big" }`` (or true, a list, NaN) on a component file, a built-in part
    or a bushing: one InputError naming the component and the parameter (regression: a traceback), and the
    component unchanged."""
    import numpy as np

    from test_fmi_conformance import _component

    comp = _component(which)
    before = comp.tunable_parameters()
    D0 = comp.dynamic_stiffness([50.0])[0]
    for name in ("loss_scale",) + (("rubber.G0",) if which == "bushing" else ()):
        with pytest.raises(InputError) as exc:
            comp.set_parameters({name: value})
        assert f"parameter {name}" in str(exc.value) and repr(comp.name) in str(exc.value), str(exc.value)
    assert comp.tunable_parameters() == before
    assert np.array_equal(comp.dynamic_stiffness([50.0])[0], D0)


def _component_file_cases(d):
    """Damaged component files and D(f) tables: {case: (file, what the message must say)}."""
    import json
    import shutil

    import h5py
    import numpy as np

    from components.formats import save_component
    from components.formats.tables import write_hdf5
    from test_fmi_conformance import _part

    good = d / "good.npz"
    save_component(_part(), good)
    z = dict(np.load(good, allow_pickle=False))
    meta = json.loads(str(z["meta"]))
    out = {}

    def npz(name, **arrays):
        np.savez(d / name, **arrays)
        return d / name

    out["an empty .npz"] = (npz("empty.npz"), "not a component file (no 'meta' entry; it has nothing)")
    for key, value, want in (("valid_hz", "high", "valid_hz = 'high': expected a number (not text)"),
                             ("valid_hz", -5, "valid_hz = -5: must be ≥ 0"),
                             ("interfaces", "[1, 2]", "meta 'interfaces' = '[1, 2]': expected a list of interfaces")):
        out[f"meta {key} = {value!r}"] = (npz(f"{key}{value}.npz", **dict(z, meta=json.dumps(dict(meta, **{key: value})))),
                                         want)
    out["meta not JSON"] = (npz("badmeta.npz", **dict(z, meta="{not json")), "cannot read component file")
    (d / "random.npz").write_bytes(os.urandom(4096))
    out["random bytes as .npz"] = (d / "random.npz", "cannot read component file")
    h = d / "t.h5"
    write_hdf5(_part(), np.linspace(10, 500, 7), h, "one")
    for name, edit, want in (
            ("T of the wrong shape", lambda f: (f.__delitem__("T"), f.create_dataset("T", data=np.zeros((3, 2)))),
             "dataset 'T' has shape (3, 2); expected (lines, DOFs) = (7, 6)"),
            ("D as strings", lambda f: (f.__delitem__("D"), f.create_dataset("D", data=np.array([b"a"] * 7))),
             "dataset 'D' holds |S1 data, not numbers"),
            ("interfaces '[1, 2]'", lambda f: f.attrs.__setitem__("interfaces", "[1, 2]"),
             "attribute 'interfaces': interface 1 = 1: expected {name (text), ref_point, axes (optional)}"),
            ("interfaces not JSON", lambda f: f.attrs.__setitem__("interfaces", "{"), "not a D(ω) table"),
            ("no D", lambda f: f.__delitem__("D"), "not a D(ω) table")):
        p = d / (name.replace(" ", "_").replace("'", "") + ".h5")
        shutil.copy(h, p)
        with h5py.File(p, "a") as f:
            edit(f)
        out[f"HDF5 table: {name}"] = (p, want)
    (d / "random.h5").write_bytes(os.urandom(4096))
    out["random bytes as .h5"] = (d / "random.h5", "not a D(ω) table")
    return out


def test_a_damaged_component_file_is_refused_by_name(tmp_path):
    """Every damaged component file or table: one InputError naming the file and the entry (regression: a
    traceback for an empty .npz meta, T of the wrong shape, D as strings, interfaces '[1, 2]'; valid_hz
    'high' or -5 accepted and run as 'valid over 0–-6.7 Hz')."""
    from components.formats import read_component

    for case, (path, want) in _component_file_cases(tmp_path).items():
        with pytest.raises(InputError) as exc:
            read_component(str(path), "c")
        assert want in str(exc.value) and str(path) in str(exc.value), (case, str(exc.value))


BUDGET_CASES = {
    "--samples 1e11": (["uncertainty", "suspension", "--sample", "bushing1.loss_scale=uniform(0.8,1.2)",
                        "--samples", "100000000000"], "--samples 100000000000: 1e+11 points need about"),
    "--popsize 1e11": (["optimise", "suspension", "--vary", "bushing1.angle_z=-10:10", "--objective",
                        "power:1:500", "--popsize", "100000000000"], "--popsize 100000000000 × 1 parameters"),
    "a 1001 × 1001 grid": (["sweep", "suspension", "--vary", "bushing1.angle_z=-50:50:0.1",
                            "--vary", "bushing2.angle_z=-50:50:0.1"], "(1001 values) × --vary bushing2.angle_z"),
}


@pytest.mark.parametrize("case", sorted(BUDGET_CASES))
def test_a_study_too_large_for_memory_is_refused_before_work(tmp_path, capsys, case):
    """Sample counts, populations and grid products whose values and results would not fit in memory:
    refused at once (before any sample, point or reduction) with the estimate and the limit, exit 2, nothing
    written (regression: --samples 1e11 tried to allocate 745 GiB; a 1001 × 1001 grid started 125 251
    chunks)."""
    import time

    from orchestrator.cli import main

    args, want = BUDGET_CASES[case]
    t = time.perf_counter()
    assert main(args + ["--out", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert want in err and "GiB a study may use" in err and "Traceback" not in err, err
    assert time.perf_counter() - t < 30 and not (tmp_path / "out").exists()


def test_command_line_usage_errors_and_odd_files_are_one_line(tmp_path, capsys):
    """`--samples -5`: one line naming the option and pointing at --help (not argparse's usage block); a
    DMA table of random bytes; `uci build --system` of a system with nothing built in: one line each, exit 2,
    no traceback (regressions)."""
    from orchestrator.cli import main

    for args, want in (
            (["uncertainty", "suspension", "--samples", "-5", "--sample", "a.b=uniform(0,1)", "--out", "o"],
             "uci uncertainty: error: argument --samples: '-5': expected a whole number ≥ 1 (see uci uncertainty --help)"),
            (["sweep", "suspension", "--vary", "bushing1.angle_z=0:1:1", "--scheduler", "not a url", "--out", "o"],
             "uci sweep: error: argument --scheduler: 'not a url': expected a scheduler address such as "
             "tcp://host:8786 (see uci sweep --help)")):
        with pytest.raises(SystemExit) as exc:
            main(args)
        err = capsys.readouterr().err
        assert exc.value.code == 2 and err.strip() == want, err
    (tmp_path / "dma.csv").write_bytes(bytes(range(256)) * 8)
    assert main(["bushing", "--inner-radius", "0.012", "--outer-radius", "0.03", "--length", "0.06", "--dma",
                 str(tmp_path / "dma.csv"), "--out", str(tmp_path / "b"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "DMA table: " in err and "not UTF-8 text" in err and "Traceback" not in err
    (tmp_path / "c.npz").write_bytes(b"")
    from components.formats import save_component
    from test_fmi_conformance import _part

    save_component(_part(), tmp_path / "c.npz")
    (tmp_path / "s.toml").write_text('name = "files"\nreceiver = "c"\nconnections = [["c.a", "d.a"]]\n'
                                     '[components.c]\nfile = "c.npz"\n[components.d]\nfile = "c.npz"\n'
                                     '[[loads]]\nname = "x"\ncomponent = "c"\ncase = "one"\n')
    assert main(["build", "--system", str(tmp_path / "s.toml"), "--out", str(tmp_path / "f"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "no built-in component to build an FMU of (c (file), d (file)" in err, err
    assert not (tmp_path / "f").exists()


def test_what_a_killed_run_left_in_the_temp_folder_is_removed_by_the_next(archive, tmp_path, monkeypatch):
    """An unpacked FMU or archive folder of a process that no longer runs (kill -9, a crash) is removed when
    the next run unpacks one; a live process's folder, and anything not named by us, stays."""
    import subprocess
    import tempfile

    from orchestrator.system import load_system

    monkeypatch.setenv("TMPDIR", str(tmp_path))
    tempfile.tempdir = None
    try:
        dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                              text=True).stdout.strip()
        left = [tmp_path / f"uci_fmu_{dead}_abc", tmp_path / f"uci_ssp_{dead}_def"]
        kept = [tmp_path / f"uci_fmu_{os.getpid()}_live", tmp_path / "uci_fmu_other", tmp_path / "mine"]
        for d in left + kept:
            d.mkdir()
            (d / "x").write_text("x")
        load_system(str(archive))  # unpacks the archive (and later its FMUs)
        assert not any(d.exists() for d in left) and all(d.exists() for d in kept)

        from orchestrator.cli import main
        from orchestrator.io import STAGE_PREFIX

        out = tmp_path / "out"  # and `uci clean`, without a next run: scratch and an output folder's stages
        stages = [out / f"{STAGE_PREFIX}{dead}-x", out / f"{STAGE_PREFIX}{os.getpid()}-live"]
        for d in left + stages:
            d.mkdir(parents=True)
        assert main(["clean", str(out)]) == 0
        assert not any(d.exists() for d in left + stages[:1]) and all(d.exists() for d in kept + stages[1:])
        assert main(["clean", str(tmp_path / "nowhere")]) == 2
    finally:
        tempfile.tempdir = None


def test_a_pin_on_a_built_in_component_pins_the_fmu_that_runs_it(tmp_path):
    """`sha256` on a built-in component pins the FMU `--fmus DIR` brings for it (code that runs): the FMU
    built from the file runs; a swapped one is refused before it is opened (regression: pins covered only
    `fmu =` and `file =` components, never an `--fmus` folder)."""
    import hashlib
    import shutil

    from orchestrator.exports import build_system_fmus
    from orchestrator.model import build_system
    from test_routes import TYRES

    s = tmp_path / "s.toml"
    s.write_text(TYRES.format(t2="k_radial = 4.0e5"))
    fmus = tmp_path / "fmus"
    build_system_fmus(str(s), out=str(fmus), progress=False)
    digest = hashlib.sha256((fmus / "t2.fmu").read_bytes()).hexdigest()
    text = s.read_text()
    pinned = text.replace("[components.t2]\n", f'[components.t2]\nsha256 = "{digest}"\n', 1)
    assert pinned != text
    s.write_text(pinned)
    with build_system(str(s), progress=False, fmu_dir=str(fmus)) as m:
        m.evaluate()
    shutil.copy(fmus / "t1.fmu", fmus / "t2.fmu")  # swapped, with the folder's manifest
    (fmus / "SHA256SUMS").unlink()
    with pytest.raises(InputError, match=r"component 't2' \(--fmus .*\): .*t2.fmu has SHA-256 .*, not the pinned"):
        build_system(str(s), progress=False, fmu_dir=str(fmus))
    s.write_text(pinned.replace(digest, "abc"))
    with pytest.raises(InputError, match="sha256 = 'abc': expected 64 hexadecimal digits"):
        build_system(str(s), progress=False)



def test_an_fmu_folder_and_a_system_archive_can_be_pinned(tmp_path, capsys):
    """`uci build` writes SHA256SUMS (coreutils' format) beside its FMUs; a folder with one is checked as a
    whole before any FMU in it is opened (a changed or an added FMU is refused by name), a manifest kept apart
    is given with --fmus-manifest, and --sha256 pins the system file or SSP archive itself (regression: pins
    covered neither an --fmus folder nor an archive)."""
    import hashlib
    import shutil

    from orchestrator.cli import main
    from orchestrator.exports import build_system_fmus
    from orchestrator.pins import read_manifest, write_manifest
    from test_routes import TYRES

    s = tmp_path / "s.toml"
    s.write_text(TYRES.format(t2="k_radial = 4.0e5"))
    fmus = tmp_path / "fmus"
    build_system_fmus(str(s), names=["t1"], out=str(fmus), progress=False)
    build_system_fmus(str(s), names=["t2"], out=str(fmus), progress=False)  # adds to the folder's manifest
    listed = read_manifest(fmus / "SHA256SUMS")
    assert listed == {n: hashlib.sha256((fmus / n).read_bytes()).hexdigest() for n in ("t1.fmu", "t2.fmu")}
    if shutil.which("sha256sum"):
        import subprocess

        subprocess.run(["sha256sum", "--check", "--quiet", "SHA256SUMS"], cwd=fmus, check=True)
    apart = tmp_path / "kept-elsewhere.sha256"
    shutil.copy(fmus / "SHA256SUMS", apart)
    digest = hashlib.sha256(s.read_bytes()).hexdigest()

    def run(*extra):
        out = tmp_path / f"out{len(list(tmp_path.iterdir()))}"
        code = main(["run", str(s), "--out", str(out), "--no-progress", "--fmus", str(fmus), *extra])
        return code, capsys.readouterr().err, out

    assert run("--sha256", digest, "--fmus-manifest", str(apart))[0] == 0
    code, err, out = run("--sha256", "0" * 64)
    assert code == 2 and f"--sha256 on {s}: {s} has SHA-256 {digest}, not the pinned 0000" in err, err
    assert "Traceback" not in err and not out.exists()
    with pytest.raises(SystemExit) as usage:
        run("--sha256", "abc")
    code, err = usage.value.code, capsys.readouterr().err
    assert code == 2 and "argument --sha256: 'abc': expected a SHA-256, 64 hexadecimal digits" in err, err

    with open(fmus / "t2.fmu", "ab") as fh:  # changed after the build
        fh.write(b"\0")
    code, err, out = run()
    assert code == 2 and f"--fmus {fmus} (SHA256SUMS): t2.fmu has SHA-256 " in err and "not the listed" in err, err
    assert not out.exists()
    build_system_fmus(str(s), names=["t2"], out=str(fmus), progress=False)  # rebuilt: listed again
    assert run()[0] == 0
    shutil.copy(fmus / "t1.fmu", fmus / "t3.fmu")  # added by hand
    code, err, _ = run()
    assert code == 2 and "t3.fmu is not in the manifest" in err, err
    (fmus / "t3.fmu").unlink()
    with open(fmus / "t2.fmu", "ab") as fh:  # changed, and the folder's own manifest rewritten to match
        fh.write(b"\0")
    write_manifest(fmus)
    assert run()[0] == 0
    code, err, _ = run("--fmus-manifest", str(apart))
    assert code == 2 and f"(--fmus-manifest {apart}): t2.fmu has SHA-256" in err, err  # the copy kept apart holds
    apart.write_text("not a manifest\n")
    code, err, _ = run("--fmus-manifest", str(apart))
    assert code == 2 and f"{apart}: line 1: expected '<64 hex digits>  <file name>'" in err, err

    ssp = tmp_path / "s.ssp"
    assert main(["export-ssp", str(s), "--out", str(ssp), "--no-progress"]) == 0
    pinned = hashlib.sha256(ssp.read_bytes()).hexdigest()
    assert main(["run", str(ssp), "--out", str(tmp_path / "ssp_out"), "--no-progress", "--sha256", pinned]) == 0
    with open(ssp, "ab") as fh:
        fh.write(b"\0")
    capsys.readouterr()
    assert main(["run", str(ssp), "--out", str(tmp_path / "ssp_out2"), "--no-progress", "--sha256", pinned]) == 2
    assert "not the pinned" in capsys.readouterr().err

def test_a_full_disk_is_one_line_and_leaves_nothing_partial(tmp_path, capsys, monkeypatch):
    """The disk filling up while `uci run` writes (ENOSPC from the CSV writer, simulated): one line naming
    the file and the cause, exit 2, no traceback, no partial result in --out (regression: a traceback)."""
    import errno

    from orchestrator import results
    from orchestrator.cli import main
    from test_routes import TYRES

    s = tmp_path / "s.toml"
    s.write_text(TYRES.format(t2="k_radial = 4.0e5"))
    calls = []

    def full(path, *a, **k):
        calls.append(path)
        raise OSError(errno.ENOSPC, "No space left on device", path)

    monkeypatch.setattr(results, "write_csv", full)
    out = tmp_path / "out"
    assert main(["run", str(s), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert calls and "No space left on device" in err and "Traceback" not in err and err.count("\n") == 1, err
    assert ".uci-partial" not in err  # the final name, not the staging folder's
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.parametrize("text, want", [
    ("frequency_hz,pressure_bar,pressure_bar\n100,1,2\n200,1,2\n", "column(s) ['pressure_bar'] repeated in the header"),
    ("frequency_hz,amplitude\n100,1\n200,nan\n", "column 'amplitude': data row 2 is (nan+0j) (not a finite number)"),
    ("frequency_hz,amplitude_re,amplitude_im\n100,1,inf\n200,1,0\n", "column 'amplitude': data row 1 is"),
])
def test_spectra_with_repeated_columns_or_non_finite_values_are_refused(tmp_path, text, want):
    """A repeated column (DictReader kept the last and dropped the rest) or a NaN/inf value in a spectrum
    (`uci brake --spectra`, a load's spectrum): refused naming the file, column and row (regression: merged
    silently; written as nan levels)."""
    from components.formats.spectra import read_spectra

    (tmp_path / "s.csv").write_text(text)
    with pytest.raises(InputError) as exc:
        read_spectra(str(tmp_path / "s.csv"), ["amplitude"])
    assert want in str(exc.value) and "s.csv" in str(exc.value), str(exc.value)


def test_a_thin_bushing_wall_is_refused_before_meshing():
    """A 0.1 mm rubber wall (43 200 section elements, seconds and 2 GB per line) is refused at once with the
    count and the limit; the shipped 10 mm walls (1728 elements even at n_radial = 12) are far below it."""
    import time

    import numpy as np

    from components.parts.bushing import MAX_ELEMENTS, Bushing

    t = time.perf_counter()
    with pytest.raises(InputError, match=r"a 0.0001 m rubber wall .* needs 4.32e\+04 section elements .* more than "
                                         r"the limit 2e\+04"):
        Bushing(0.012, 0.0121, 0.06)
    assert time.perf_counter() - t < 1.0
    n_ax = max(8, int(np.ceil(12 * 0.06 / 0.010 / 2.0)) * 2)  # a shipped 10 mm wall at twice the default n_radial
    assert 2 * 12 * n_ax < MAX_ELEMENTS / 10


MESH_CASES = {
    "an arm meshed at 6 mm": ("link_arm", {"mesh_size": 0.006}, r"assembling K and M on 6127 hex elements of order 2 "
                                                               r"needs about 2.25 GiB"),
    "a body meshed at 12 mm": ("car_body", {"mesh_size": [0.012, 0.012, 0.012]}, r"assembling K and M on \d+ hex "),
    "a rim of 360 sectors": ("rim", {"n_theta": 360, "mesh_size": 0.01}, r"assembling K and M on \d+ hex "),
}


@pytest.mark.parametrize("case", sorted(MESH_CASES))
def test_a_mesh_too_fine_for_memory_is_refused_before_assembly(case, monkeypatch):
    """A mesh size inside the grid-cell limit can still ask for more memory than the machine has (0.39 MB of
    assembly per quadratic hexahedron): refused from the element count, before any matrix is allocated, naming
    the component, the estimate and the limit."""
    import time

    from orchestrator.registry import make_builtin

    kind, params, want = MESH_CASES[case]
    monkeypatch.setenv("UCI_MAX_MEMORY_GB", "1")
    t = time.perf_counter()
    with pytest.raises(InputError, match=rf"component 'x'(?: \({kind}\))?: {want}.* more than the 1 GiB a job may use "
                                         r"\(UCI_MAX_MEMORY_GB\): check the element size"):
        make_builtin(kind, params, "x")
    assert time.perf_counter() - t < 15


def test_a_factorisation_too_large_for_memory_is_refused_from_pardisos_estimate(monkeypatch):
    """The sparse direct solver's own estimate after ordering (PARDISO iparm 15–17) is checked before the
    numerical factorisation allocates it."""
    import numpy as np
    import scipy.sparse as sp

    from components.fe.solvers import available_backends, factorize

    if "pardiso" not in available_backends():
        pytest.skip("MKL PARDISO is not installed here")
    n = 20_000
    A = sp.diags([np.full(n - 1, -1.0), np.full(n, 4.0), np.full(n - 1, -1.0)], [-1, 0, 1]).tocsr()
    x = factorize(A, "spd", backend="pardiso").solve(np.ones(n))
    assert np.allclose(A @ x, 1.0)
    monkeypatch.setenv("UCI_MAX_MEMORY_GB", "0.001")
    with pytest.raises(InputError, match=r"a sparse factorisation of 20000 unknowns \(PARDISO's estimate after "
                                         r"ordering\) needs about 0.0\d+ GiB, more than the 0.001 GiB"):
        factorize(A, "spd", backend="pardiso")
