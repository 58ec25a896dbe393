"""The native FMU's C sources: generated from the variable table where they share its layout, warning-free
under strict flags with every compiler here, free of memory errors and undefined behaviour under
AddressSanitizer + UndefinedBehaviorSanitizer and valgrind (each skipped with a message where the tool is
missing), and following the one rubber-variants rule of every runtime."""
import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fmus.build import NATIVE_SOURCES, SWEEP_SOURCE

EXERCISER = Path(__file__).parent / "data" / "native_exerciser.c"
STRICT = ["-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-Wshadow", "-Wstrict-prototypes",
          "-Wmissing-prototypes", "-Wformat=2"]


def test_the_c_layout_header_is_generated_from_the_variable_table():
    """uci_variables.h is exactly what fmus.variables.c_header() writes, and the block layout it encodes is
    where fmus.variables.table() puts every variable — for a bushing, a part with loads and a table."""
    from fmus import variables as V

    assert (NATIVE_SOURCES / "uci_variables.h").read_text(encoding="utf-8") == V.c_header()
    eye = np.eye(3).tolist()
    for n_if, loads, tunables, variants in ((2, [], {"loss_scale": 1.0, "rubber.G": 1e6, "rubber.eta": 0.1,
                                                      "rubber.bulk": 2e9, "rubber.rho": 1100.0}, True),
                                            (3, ["a", "b"], {"loss_scale": 1.0}, False), (1, [], {}, False)):
        n = 6 * n_if
        ifaces = [(f"i{k}", [0.0, 0.0, k], eye) for k in range(n_if)]
        table = [v.name for v in V.table(n, ifaces, loads, tunables, (0.0, 100.0), variants)]
        L = V.layout(n, len(tunables), n_if, len(loads), int(variants))
        assert table[:V.HEAD] == list(V.HEAD_NAMES)
        assert table[L["D"]] == "D_re[1,1]" and table[L["T"]] == "T_re[1]"
        assert table[L["u"]] == "u_re[1]" and table[L["F"]] == "F_re[1]"
        assert table[L["tunables"]:L["D"]] == list(tunables)
        for k in range(n_if):
            at = L["interfaces"] + k * len(V.interface_metadata_names(0))
            assert table[at:at + 13] == V.interface_metadata_names(k)
        assert table[L["loads"]:L["variants"]] == [V.load_name(k) for k in range(len(loads))]
        assert table[L["variants"]:] == ([V.RUBBER_VARIANTS] if variants else []) and len(table) == L["count"]


def _compilers():
    out = [(name, path) for name in ("gcc", "clang") if (path := shutil.which(name))]
    if (path := shutil.which("x86_64-w64-mingw32-gcc")):
        out.append(("mingw-w64", path))
    return out


def test_the_sources_compile_warning_free_under_strict_flags(tmp_path):
    """-std=c99 -Wall -Wextra -pedantic -Werror (and shadowing, prototypes, format checks) with gcc, clang
    and mingw-w64 where installed, with and without FMI2_FUNCTION_PREFIX and the glibc baseline — the
    component FMU's sources and the SSP archives' frequency sweep."""
    compilers = _compilers()
    if not compilers:
        pytest.skip("no C compiler here")
    for name, cc in compilers:
        for extra in ([], ["-DFMI2_FUNCTION_PREFIX=P_", "-DUCI_GLIBC_BASELINE"]):
            for src in sorted(NATIVE_SOURCES.glob("*.c")) + [SWEEP_SOURCE]:
                proc = subprocess.run([cc, *STRICT, "-O2", *extra, f"-I{NATIVE_SOURCES}", "-c", str(src), "-o",
                                       str(tmp_path / "x.o")], capture_output=True, text=True)
                assert proc.returncode == 0, (name, src.name, extra, proc.stderr[-3000:])


@pytest.fixture(scope="module")
def three_kinds(tmp_path_factory):
    """A native FMU of each kind — a reduced part with real and complex loads, a reduced bushing, a D(f)
    table — unpacked: [(resources URI, number of tunables, has rubber_variants)] and the sources folder."""
    from components.formats.tables import TabulatedComponent
    from components.parts.bushing import Bushing
    from components.fe.rubber import default_rubber
    from fmus.build import build_fmu
    from test_fmi_conformance import _part

    d = tmp_path_factory.mktemp("native_kinds")
    f = np.linspace(10.0, 500.0, 7)
    D = np.array([np.diag(np.full(6, 1e6 + 1e3j * x)) for x in f])
    parts = {"reduced": _part(), "bushing": Bushing(0.012, 0.03, 0.06, default_rubber(), n_radial=4).reduced(),
             "table": TabulatedComponent("tab", [{"name": "a", "ref_point": [0.0, 0.0, 0.0]}], f, D,
                                         T_table=np.outer(f, np.arange(1.0, 7.0)))}
    out = []
    for name, comp in parts.items():
        fmu = build_fmu(comp, d / name, name, native=True)
        with zipfile.ZipFile(fmu) as z:
            z.extractall(d / f"{name}_x")
        out.append(((d / f"{name}_x" / "resources").as_uri(), len(comp.tunable_parameters()), int(name == "bushing")))
    return out, d / "reduced_x" / "sources"


def _exerciser(tmp_path, sources, flags):
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler here")
    exe = tmp_path / "exerciser"
    proc = subprocess.run([cc, "-std=c99", "-g", *flags, f"-I{sources}", str(EXERCISER),
                           *map(str, sorted(sources.glob("*.c"))), "-o", str(exe), "-lm"], capture_output=True, text=True)
    if proc.returncode != 0 and "sanitize" in " ".join(flags) and "asan" in proc.stderr.lower():
        pytest.skip(f"this compiler cannot link the sanitizers: {proc.stderr[-300:]}")
    assert proc.returncode == 0, proc.stderr[-3000:]
    return exe


def _args(kinds):
    return [str(x) for k in kinds for x in k]


def test_no_memory_error_or_undefined_behaviour_under_the_sanitizers(three_kinds, tmp_path):
    """Every kind driven through everything a host may do (tests/data/native_exerciser.c) under ASan +
    UBSan with no recovery: no invalid access, no leak, no undefined behaviour, and the same checksums as
    an optimised build."""
    kinds, sources = three_kinds
    exe = _exerciser(tmp_path, sources, ["-O1", "-fno-omit-frame-pointer", "-fsanitize=address,undefined",
                                         "-fno-sanitize-recover=all"])
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:exitcode=86",
               UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:exitcode=87")
    run = subprocess.run([str(exe), *_args(kinds)], capture_output=True, text=True, timeout=600, env=env)
    if "LeakSanitizer has encountered a fatal error" in run.stderr:
        env["ASAN_OPTIONS"] = "detect_leaks=0:exitcode=86"  # LSan cannot run under ptrace (some containers)
        run = subprocess.run([str(exe), *_args(kinds)], capture_output=True, text=True, timeout=600, env=env)
    assert run.returncode == 0, run.stderr[-4000:]
    plain = _exerciser(tmp_path / "..", sources, ["-O2"])
    ref = subprocess.run([str(plain), *_args(kinds)], capture_output=True, text=True, timeout=600)
    assert ref.returncode == 0 and len(ref.stdout.splitlines()) == 3
    assert run.stdout == ref.stdout


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind not installed")
def test_no_memory_error_or_leak_under_valgrind(three_kinds, tmp_path):
    """The same run under valgrind's memcheck: no invalid access, no use of uninitialised values, no
    definite or indirect leak."""
    kinds, sources = three_kinds
    exe = _exerciser(tmp_path, sources, ["-O1"])
    run = subprocess.run(["valgrind", "--error-exitcode=99", "--leak-check=full",
                          "--errors-for-leak-kinds=definite,indirect", "--track-origins=yes", str(exe),
                          *_args(kinds)], capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-4000:]
    assert len(run.stdout.splitlines()) == 3
