"""FMI 2.0 rules our component FMUs rely on, tested on both kinds: reproducible archives, fmi2Reset and start
values, every resource-URI form, a plain simulate giving the spectrum, the model structure and descriptions,
documentation and licences inside, two native FMUs' sources in one binary, the glibc baseline."""
import functools
import zipfile

import numpy as np
import pytest

from fmu_process import run_script

KINDS = ("pythonfmu", "native")


def _part(loss_scale=1.0):
    from components.reduction import from_matrices

    rng = np.random.default_rng(3)
    A = rng.normal(size=(9, 9))
    K = 1e6 * (A @ A.T / 9 + np.eye(9))
    c = from_matrices("part", K, 0.1 * np.eye(9), [{"name": "a", "ref_point": [0.0, 0.0, 0.0]}], eta=0.03,
                      loads={"one": rng.normal(size=9), "two": rng.normal(size=9) + 1j * rng.normal(size=9)})
    c.set_parameters({"loss_scale": loss_scale})
    return c


PARTS = ("reduced", "bushing", "table")  # every kind of component an FMU carries


@functools.lru_cache(maxsize=None)
def _component(which):
    """A component of each kind an FMU carries: a reduced part with real and complex loads, a reduced
    rubber bushing (with rubber_variants), a D(f) table with a load case."""
    if which == "reduced":
        return _part()
    if which == "bushing":
        from components.fe.rubber import default_rubber
        from components.parts.bushing import Bushing

        return Bushing(0.012, 0.03, 0.06, default_rubber(), n_radial=4).reduced()
    from components.formats.tables import TabulatedComponent

    f = np.linspace(10.0, 500.0, 7)
    D = np.array([np.diag(np.full(6, 1e6 + 1e3j * x)) for x in f])
    return TabulatedComponent("tab", [{"name": "a", "ref_point": [0.0, 0.0, 0.0]}], f, D,
                              T_table=np.outer(f, np.arange(1.0, 7.0)))


@pytest.mark.parametrize("kind", KINDS)
def test_the_same_part_builds_a_byte_identical_fmu(tmp_path, kind):
    """Reproducible builds: the same part and parameters → the same bytes (GUID a hash of the content, no
    build time, sorted entries, fixed time stamps, mode 0644), so a sha256 pin survives a rebuild; another
    parameter value → another GUID."""
    from fmpy import read_model_description

    from fmus.build import build_fmu

    a = build_fmu(_part(), tmp_path / "a", "part", native=kind == "native")
    b = build_fmu(_part(), tmp_path / "b", "part", native=kind == "native")
    assert a.read_bytes() == b.read_bytes()
    with zipfile.ZipFile(a) as z:
        infos = z.infolist()
    names = [i.filename for i in infos]
    assert names[0] == "modelDescription.xml" and names[1:] == sorted(names[1:])
    assert all(i.date_time == (1980, 1, 1, 0, 0, 0) and (i.external_attr >> 16) == 0o100644 for i in infos)
    c = build_fmu(_part(loss_scale=1.5), tmp_path / "c", "part", native=kind == "native")
    guids = {read_model_description(str(p)).guid for p in (a, c)}
    assert len(guids) == 2 and all(g.startswith("{") and len(g) == 38 for g in guids)


RESET_SCRIPT = """
import json, sys
import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
path = sys.argv[1]
md = read_model_description(path)
d = extract(path)
var = {v.name: v for v in md.modelVariables}

def snapshot(fmu):
    out = {}
    for v in md.modelVariables:
        get = {"Real": fmu.getReal, "Integer": fmu.getInteger, "Boolean": fmu.getBoolean, "String": fmu.getString}[v.type]
        x = get([v.valueReference])[0]
        out[v.name] = x.decode() if isinstance(x, bytes) else (None if isinstance(x, float) and np.isnan(x) else x)
    return out

def start(fmu, t0=3.0):
    fmu.setupExperiment(startTime=t0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()

a = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="a")
a.instantiate()
for v in md.modelVariables:  # every parameter to another admissible value
    if v.causality == "parameter" and v.type == "Real":
        a.setReal([v.valueReference], [1.1 * float(v.start)])
    elif v.causality == "parameter" and v.type == "Boolean" and v.name != "time_is_frequency":
        a.setBoolean([v.valueReference], [v.start not in ("true", "1")])
if int(var["n_loads"].start) >= 2:
    a.setInteger([var["load_case"].valueReference], [2])
a.setBoolean([var["time_is_frequency"].valueReference], [True])
a.setReal([var["u_re[1]"].valueReference, var["frequency"].valueReference], [0.3, 77.0])
start(a, 40.0)
a.doStep(40.0, 5.0)
changed = snapshot(a)
a.reset()
start(a)
after = snapshot(a)
b = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="b")
b.instantiate()
start(b)
fresh = snapshot(b)
for f in (a, b):
    f.terminate(); f.freeInstance()
conv = {"Real": float, "Integer": int, "Boolean": lambda x: x in ("true", "1", True), "String": str}
starts = {v.name: conv[v.type](v.start) for v in md.modelVariables if v.start is not None}
print("RESULT " + json.dumps({"after": after, "fresh": fresh, "changed": changed, "starts": starts}), flush=True)
"""


@pytest.mark.parametrize("part", PARTS)
@pytest.mark.parametrize("kind", KINDS)
def test_reset_returns_to_the_instantiated_state(tmp_path, kind, part):
    """fmi2Reset: every variable as in a fresh instance — tunables, load case, time_is_frequency, inputs and
    outputs (FMI 2.0 §2.1.6: the state after fmi2Instantiate); the native kind kept them as set."""
    from fmus.build import build_fmu

    comp = _component(part)
    path = build_fmu(comp, tmp_path, "part", native=kind == "native")
    r = run_script(RESET_SCRIPT, path)
    for name, value in comp.tunable_parameters().items():
        assert r["changed"][name] == pytest.approx(1.1 * value, rel=1e-15), name
    if part == "reduced":
        assert r["changed"]["load_case"] == 2
    if comp.tunable_parameters():
        assert r["changed"]["D_im[1,1]"] != r["fresh"]["D_im[1,1]"]
    diff = {k: (r["after"][k], v) for k, v in r["fresh"].items() if r["after"][k] != v}
    assert not diff, diff
    # and a fresh instance holds the model description's start values (initial = exact; the frequency input
    # is the start time once initialised with time_is_frequency true)
    starts = dict(r["starts"], frequency=3.0)
    wrong = {k: (r["fresh"][k], v) for k, v in starts.items() if r["fresh"][k] != v}
    assert not wrong, wrong


HOST_C = r"""
#include <stdio.h>
#include <stdlib.h>
#include "fmi2FunctionTypes.h"
#define DECLARE(P) \
    fmi2InstantiateTYPE P##fmi2Instantiate; fmi2SetupExperimentTYPE P##fmi2SetupExperiment; \
    fmi2EnterInitializationModeTYPE P##fmi2EnterInitializationMode; \
    fmi2ExitInitializationModeTYPE P##fmi2ExitInitializationMode; fmi2SetRealTYPE P##fmi2SetReal; \
    fmi2GetRealTYPE P##fmi2GetReal; fmi2FreeInstanceTYPE P##fmi2FreeInstance;
DECLARE(A_)
DECLARE(B_)
static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...) {
    (void)e, (void)s, (void)c;
    fprintf(stderr, "%s: %s\n", n, m);
}
#define RUN(P, uri, vr_d)                                                                                  \
    do {                                                                                                   \
        fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};                                     \
        fmi2Component c = P##fmi2Instantiate(#P, fmi2CoSimulation, "", uri, &cb, fmi2False, fmi2False);   \
        if (!c) return 1;                                                                                  \
        P##fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);                                    \
        P##fmi2EnterInitializationMode(c);                                                                 \
        P##fmi2ExitInitializationMode(c);                                                                  \
        fmi2ValueReference f = 0, d = (fmi2ValueReference)atoi(vr_d);                                      \
        fmi2Real hz = atof(argv[5]), out;                                                                  \
        P##fmi2SetReal(c, &f, 1, &hz);                                                                     \
        P##fmi2GetReal(c, &d, 1, &out);                                                                    \
        printf("%s %.17g\n", #P, out);                                                                     \
        P##fmi2FreeInstance(c);                                                                            \
    } while (0)
int main(int argc, char **argv) {
    if (argc != 6) return 2;
    RUN(A_, argv[1], argv[3]);
    RUN(B_, argv[2], argv[4]);
    return 0;
}
"""


def test_two_native_fmus_sources_link_into_one_binary(tmp_path):
    """Source-code FMUs: the sources/ of two of our native FMUs compiled into one program with two
    FMI2_FUNCTION_PREFIXes (FMI 2.0 §2.1.1) link — every helper is static or prefixed — and each instance
    gives its own part's D."""
    import shutil
    import subprocess
    from pathlib import Path

    from fmpy import read_model_description

    from fmus.build import build_fmu

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    parts = {"A_": _part(), "B_": _part(loss_scale=2.0)}
    objs, args, expected = [], [], []
    for prefix, comp in parts.items():
        fmu = build_fmu(comp, tmp_path / prefix, "part", native=True)
        d = tmp_path / f"{prefix}x"
        with zipfile.ZipFile(fmu) as z:
            z.extractall(d)
        for src in sorted((d / "sources").glob("*.c")):
            obj = tmp_path / f"{prefix}{src.stem}.o"
            subprocess.run([cc, "-std=c99", "-O1", "-c", f"-DFMI2_FUNCTION_PREFIX={prefix}", f"-I{d / 'sources'}",
                            str(src), "-o", str(obj)], check=True)
            objs.append(str(obj))
        vr = {v.name: v.valueReference for v in read_model_description(str(fmu)).modelVariables}
        args.append((d / "resources").as_uri())
        expected.append((vr["D_im[2,3]"], comp.dynamic_stiffness([123.0])[0][0, 1, 2].imag))
    if shutil.which("nm"):  # every global the objects define carries its prefix
        for obj in objs:
            prefix = Path(obj).name[:2]
            syms = subprocess.run(["nm", "-g", "--defined-only", obj], capture_output=True, text=True).stdout.split()
            bare = [x for x in syms[2::3] if not x.startswith(prefix)]
            assert not bare, (obj, bare)
    (tmp_path / "host.c").write_text(HOST_C)
    proc = subprocess.run([cc, "-std=c99", str(tmp_path / "host.c"), *objs, f"-I{tmp_path / 'A_x' / 'sources'}",
                           "-lm", "-o", str(tmp_path / "host")], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    run = subprocess.run([str(tmp_path / "host"), *args, str(expected[0][0]), str(expected[1][0]), "123"],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    got = dict(ln.split() for ln in run.stdout.splitlines())
    for (prefix, _), (_, want) in zip(parts.items(), expected):
        assert abs(float(got[prefix]) - want) <= 1e-12 * abs(want)
    assert expected[0][1] != expected[1][1]


URI_SCRIPT = r"""
import json, sys, urllib.parse, zipfile, os
from ctypes import byref
from fmpy import read_model_description
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE,
                       fmi2CallbackFreeMemoryTYPE, fmi2CoSimulation, calloc, free)
from fmpy.logging import addLoggerProxy
path, root = sys.argv[1], sys.argv[2]
md = read_model_description(path)
d = os.path.join(root, "d é x", "unzipped")
with zipfile.ZipFile(path) as z:
    z.extractall(d)
res = os.path.join(d, "resources")
quoted = urllib.parse.quote(res)
messages = []
def log(env, name, status, category, message):
    messages.append([status, category.decode() if category else None, message.decode()])
cb = fmi2CallbackFunctions()
cb.logger = fmi2CallbackLoggerTYPE(log)
cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
addLoggerProxy(byref(cb))
vr = {v.name: v.valueReference for v in md.modelVariables}
fmu = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier)
good = {"file:///": "file://" + quoted, "file://localhost/": "file://localhost" + quoted, "file:/": "file:" + quoted,
        "trailing slash": "file://" + quoted + "/", "upper-case escapes": "file://" + quoted.replace("%c3%a9", "%C3%A9")}
bad = {"http": "http://example.com/resources", "other host": "file://otherhost" + quoted,
       "bad escape": "file://" + quoted + "%ZZ", "missing folder": "file:///no/such/folder/resources"}
out = {"good": {}, "bad": {}}
for label, uri in list(good.items()) + list(bad.items()):
    messages.clear()
    c = fmu.fmi2Instantiate(label.encode(), fmi2CoSimulation, md.guid.encode(), uri.encode(), byref(cb), 0, 0)
    if not c:
        out["bad" if label in bad else "good"][label] = {"null": True, "messages": list(messages)}
        continue
    fmu.component = c
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.setReal([vr["frequency"]], [50.0])
    value = fmu.getReal([vr["D_re[1,1]"]])[0]
    fmu.terminate()
    fmu.fmi2FreeInstance(c)  # not freeInstance(): that unloads the library too
    out["bad" if label in bad else "good"][label] = {"null": False, "D": value}
print("RESULT " + json.dumps(out), flush=True)
"""


@pytest.mark.parametrize("kind", KINDS)
def test_every_legal_resource_uri_form_and_a_clear_refusal_of_the_rest(tmp_path, kind):
    """FMI 2.0 resource locations: file:///, file://localhost/ and file:/ forms, percent-escapes of a folder
    with a space and a non-ASCII name, a trailing slash — the same D; a URI that is no local file, a bad
    escape or a missing folder — a NULL instance with a logged message and a category, never a crash
    (regression: the pythonfmu kind handled file:// and %20 only and crashed the host with SIGSEGV)."""
    from fmus.build import build_fmu

    path = build_fmu(_part(), tmp_path / "fmu", "part", native=kind == "native")
    r = run_script(URI_SCRIPT, path, tmp_path)
    want = _part().dynamic_stiffness([50.0])[0][0, 0, 0].real
    for label, g in r["good"].items():
        assert not g["null"], (label, g)
        assert abs(g["D"] - want) <= 1e-12 * abs(want), label
    for label, b in r["bad"].items():
        assert b["null"], label
        assert b["messages"] and all(cat for _, cat, _ in b["messages"]), (label, b)
        assert any(st >= 3 for st, _, _ in b["messages"]), (label, b)
    assert "not a local file URI" in r["bad"]["http"]["messages"][0][2]


SIMULATE_SCRIPT = """
import json, sys
from fmpy import simulate_fmu
r = simulate_fmu(sys.argv[1], output=["D_re[1,1]", "D_im[2,3]", "frequency_echo"])
print("RESULT " + json.dumps({k: r[k].tolist() for k in ("time", "D_re[1,1]", "D_im[2,3]", "frequency_echo")}),
      flush=True)
"""


@pytest.mark.parametrize("kind", KINDS)
def test_a_plain_simulate_gives_the_spectrum(tmp_path, kind):
    """fmpy simulate with nothing set: the default experiment (time_is_frequency true by default) sweeps the
    frequency, so each output row is D at its time as frequency (regression: 1000 identical rows of D at
    0 Hz)."""
    from fmus.build import build_fmu

    part = _part()
    r = run_script(SIMULATE_SCRIPT, build_fmu(part, tmp_path, "part", native=kind == "native"))
    t = np.array(r["time"])
    assert t[0] == 1.0 and t[-1] == 1000.0 and len(t) == 1000
    assert np.array_equal(np.array(r["frequency_echo"]), t)
    D = part.dynamic_stiffness(t[::97])[0]
    assert np.abs(np.array(r["D_re[1,1]"])[::97] - D[:, 0, 0].real).max() <= 1e-12 * np.abs(D[:, 0, 0]).max()
    assert np.abs(np.array(r["D_im[2,3]"])[::97] - D[:, 1, 2].imag).max() <= 1e-12 * np.abs(D[:, 1, 2]).max()


def test_native_binary_loads_on_an_old_glibc(tmp_path):
    """The native linux64 binary needs no glibc symbol newer than GLIBC_2.17 (RHEL 7/8/9, Ubuntu 18.04+ and
    the CAE machines partners run): checked with objdump -T on the FMU's binary (regression: hypot@GLIBC_2.35,
    log and pow @GLIBC_2.29)."""
    import re
    import shutil
    import subprocess

    from fmus.build import build_fmu

    objdump = shutil.which("objdump")
    if objdump is None:
        pytest.skip("objdump (binutils) is not installed")
    fmu = build_fmu(_part(), tmp_path, "part", native=True)
    with zipfile.ZipFile(fmu) as z:
        lib = tmp_path / "lib.so"
        lib.write_bytes(z.read(next(n for n in z.namelist() if n.startswith("binaries/linux64/"))))
    table = subprocess.run([objdump, "-T", str(lib)], capture_output=True, text=True, check=True).stdout
    versions = {tuple(map(int, v.split("."))): sym for v, sym in re.findall(r"GLIBC_([\d.]+)\)?\s+(\S+)", table)}
    assert versions, table[:500]
    newest = max(versions)
    assert newest <= (2, 17), f"{versions[newest]} needs GLIBC_{'.'.join(map(str, newest))}"


def test_model_structure_and_descriptions_say_what_each_entry_is(tmp_path):
    """ModelStructure declares the true dependencies (D, T on the frequency only; F = D u + T on the frequency
    and every u), and each matrix entry's description names its interfaces and DOFs with the unit
    (D_re[7,1]: b.fx per a.ux [N/m])."""
    from fmpy import read_model_description

    from components.reduction import from_matrices
    from fmus.build import build_fmu

    rng = np.random.default_rng(1)
    A = rng.normal(size=(14, 14))
    c = from_matrices("two", 1e6 * (A @ A.T / 14 + np.eye(14)), 0.1 * np.eye(14),
                      [{"name": "a", "ref_point": [0.0, 0.0, 0.0]}, {"name": "b", "ref_point": [0.3, 0.0, 0.0]}],
                      eta=0.02)
    md = read_model_description(str(build_fmu(c, tmp_path, "two")))
    var = {v.name: v for v in md.modelVariables}
    deps = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs}
    assert deps["D_re[7,1]"] == {"frequency"} and deps["T_im[3]"] == {"frequency"}
    assert deps["F_re[2]"] == {"frequency"} | {f"u_{p}[{i}]" for p in ("re", "im") for i in range(1, 13)}
    assert "b.fx per a.ux [N/m]" in var["D_re[7,1]"].description
    assert "a.mz per b.ry [N.m/rad]" in var["D_im[6,11]"].description


@pytest.mark.parametrize("kind", KINDS)
def test_the_fmu_carries_its_documentation_and_licences(tmp_path, kind):
    """documentation/index.html (FMI 2.0: the FMU's documentation entry point) states the contract of this
    component — conventions, every interface with its reference point and axes, load cases, tunables, the
    declared range, how a host runs it — and the licence texts of what the FMU carries are inside."""
    from fmus.build import build_fmu

    with zipfile.ZipFile(build_fmu(_part(), tmp_path, "part", native=kind == "native")) as z:
        page = z.read("documentation/index.html").decode()
        names = set(z.namelist())
    for text in ("F = D U + T", "exp(+i omega t)", "<td>a</td>", "1: one, 2: two", "loss_scale", "time_is_frequency"):
        assert text in page, text
    assert "documentation/licenses/FMI-2.0-headers.txt" in names
    assert ("documentation/licenses/pythonfmu-MIT.txt" in names) == (kind == "pythonfmu")


SET_SCRIPT = r"""
import json, sys
from ctypes import byref
from fmpy import extract, read_model_description
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE,
                       fmi2CallbackFreeMemoryTYPE, calloc, free)
from fmpy.logging import addLoggerProxy
path = sys.argv[1]
md = read_model_description(path)
messages = []
def log(env, name, status, category, message):
    messages.append(message.decode())
cb = fmi2CallbackFunctions()
cb.logger = fmi2CallbackLoggerTYPE(log)
cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
addLoggerProxy(byref(cb))
fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier)
fmu.instantiate(callbacks=cb)
fmu.setupExperiment(startTime=0.0)
fmu.enterInitializationMode()
var = {v.name: v for v in md.modelVariables}
get = {"Real": fmu.getReal, "Integer": fmu.getInteger, "Boolean": fmu.getBoolean, "String": fmu.getString}
put = {"Real": fmu.setReal, "Integer": fmu.setInteger, "Boolean": fmu.setBoolean, "String": fmu.setString}
new = {"Real": lambda x: 0.4321 if x != 0.4321 else 0.5, "Integer": lambda x: 2, "Boolean": lambda x: not x,
       "String": lambda x: "renamed"}
out = {}
for v in md.modelVariables:
    before = get[v.type]([v.valueReference])[0]
    messages.clear()
    try:
        put[v.type]([v.valueReference], [new[v.type](before)])
        refused = False
    except Exception:
        refused = True
    after = get[v.type]([v.valueReference])[0]
    status = fmu.getString([var["status_message"].valueReference])[0].decode()
    out[v.name] = {"causality": v.causality, "variability": v.variability, "refused": refused,
                   "changed": after != before and not (after != after and before != before),  # NaN stays NaN
                   "said": " ".join(messages) + " " + status,
                   "after": after.decode() if isinstance(after, bytes) else after}
fmu.exitInitializationMode()
fmu.terminate(); fmu.freeInstance()
print("RESULT " + json.dumps(out), flush=True)
"""


@pytest.mark.parametrize("part", PARTS)
@pytest.mark.parametrize("kind", KINDS)
def test_every_variable_set_is_applied_or_refused_by_name(tmp_path, kind, part):
    """Each variable set before initialisation, as FMI 2.0 allows a host to: parameters and inputs take the
    value; what the FMU was built with (counts, declared range, interface names, reference points and axes,
    load names) is declared constant, and setting it — or an output — is refused (fmi2Error) with a message
    naming the variable, the value unchanged (regression: declared fixed parameters, refused silently or
    ignored)."""
    from fmus.build import build_fmu

    comp = _component(part)
    r = run_script(SET_SCRIPT, build_fmu(comp, tmp_path, "part", native=kind == "native"))
    constants = ["n_interfaces", "n_loads", "frequency_min", "frequency_max", "interface_name[1]",
                 "interface_ref[1,2]", "interface_axes[1,3,2]"] + (["load_name[2]"] if part == "reduced" else [])
    for name in constants:
        assert (r[name]["causality"], r[name]["variability"]) == ("local", "constant"), name
    for name, v in r.items():
        if name == "load_case" and len(comp.load_cases) < 2:  # load_case = 2 of fewer: refused by value
            assert not v["changed"] and "load_case = 2 refused" in v["said"], (name, v)
        elif v["causality"] in ("parameter", "input"):
            assert v["changed"], (name, v)
            assert not v["refused"], (name, v)
        else:  # fmi2Error, a message naming it (status_message itself then holds the refusal)
            assert v["refused"], (name, v)
            assert not v["changed"] or name == "status_message" and "cannot be set" in v["after"], (name, v)
            assert name in v["said"] and "cannot be set" in v["said"], (name, v)
    if part == "reduced":
        assert r["loss_scale"]["after"] == 0.4321 and r["load_case"]["after"] == 2


WIN_HOST_C = r"""
#include <windows.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi2FunctionTypes.h"
static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...) {
    va_list ap;
    (void)e, (void)s;
    va_start(ap, m);
    fprintf(stderr, "%s [%s]: ", n, c ? c : "-");
    vfprintf(stderr, m, ap);
    fprintf(stderr, "\n");
    va_end(ap);
}
#define GET(T, name) T *name = (T *)(void (*)(void))GetProcAddress(lib, #name); if (!name) return 4;
int main(int argc, char **argv) { /* DLL, resource URI, value reference, frequency [Hz] */
    if (argc != 5) return 2;
    HMODULE lib = LoadLibraryA(argv[1]);
    if (!lib) return 3;
    GET(fmi2InstantiateTYPE, fmi2Instantiate) GET(fmi2SetupExperimentTYPE, fmi2SetupExperiment)
    GET(fmi2EnterInitializationModeTYPE, fmi2EnterInitializationMode)
    GET(fmi2ExitInitializationModeTYPE, fmi2ExitInitializationMode) GET(fmi2SetRealTYPE, fmi2SetReal)
    GET(fmi2GetRealTYPE, fmi2GetReal) GET(fmi2FreeInstanceTYPE, fmi2FreeInstance)
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("win", fmi2CoSimulation, "", argv[2], &cb, fmi2False, fmi2False);
    if (!c) return 5;
    fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    fmi2EnterInitializationMode(c);
    fmi2ExitInitializationMode(c);
    fmi2ValueReference f = 0, d = (fmi2ValueReference)atoi(argv[3]);
    fmi2Real hz = atof(argv[4]), out;
    fmi2SetReal(c, &f, 1, &hz);
    fmi2GetReal(c, &d, 1, &out);
    printf("%.17g\n", out);
    fmi2FreeInstance(c);
    return 0;
}
"""


def test_the_win64_binary_runs_under_wine_and_equals_in_process(tmp_path):
    """The native FMU's binaries/win64 DLL — cross-compiled with mingw-w64 from the same sources — loaded by a
    Windows host under wine through a file:///Z:/… resource URI (a drive letter: wine's Z: is /), gives the
    in-process D; a URI to a missing folder is a NULL instance with a message."""
    import shutil
    import subprocess

    from fmpy import read_model_description

    from fmus.build import build_fmu

    cc, wine = shutil.which("x86_64-w64-mingw32-gcc"), shutil.which("wine")
    if cc is None or wine is None:
        pytest.skip("mingw-w64 (gcc-mingw-w64-x86-64) and wine are needed (.ci/run installs them)")
    part = _part()
    fmu = build_fmu(part, tmp_path, "part", native=True)
    d = tmp_path / "d é x"  # a non-ASCII folder name: the DLL opens its resource through UTF-16
    with zipfile.ZipFile(fmu) as z:
        z.extractall(d)
        dll = next(n for n in z.namelist() if n.startswith("binaries/win64/") and n.endswith(".dll"))
    (tmp_path / "host.c").write_text(WIN_HOST_C)
    subprocess.run([cc, "-std=c99", "-O1", f"-I{d / 'sources'}", str(tmp_path / "host.c"), "-o",
                    str(tmp_path / "host.exe")], check=True)
    win = lambda p: "Z:" + str(p).replace("/", "\\")  # noqa: E731  (wine's drive Z: is /)
    vr = {v.name: v.valueReference for v in read_model_description(str(fmu)).modelVariables}
    env = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path), "WINEPREFIX": str(tmp_path / "wine"), "WINEDEBUG": "-all",
           "LANG": "C.UTF-8"}  # wine maps Unix file names through the locale's code set
    import urllib.parse

    uri = "file:///Z:" + urllib.parse.quote(str(d / "resources"))
    for name, (i, j, part_) in {"D_im[2,3]": (1, 2, "imag"), "D_re[1,1]": (0, 0, "real")}.items():
        run = subprocess.run([wine, str(tmp_path / "host.exe"), win(d / dll), uri, str(vr[name]), "123"],
                             capture_output=True, text=True, timeout=300, env=env)
        assert run.returncode == 0, run.stdout + run.stderr[-1500:]
        want = getattr(part.dynamic_stiffness([123.0])[0][0, i, j], part_)
        assert abs(float(run.stdout.split()[-1]) - want) <= 1e-12 * abs(want), name
    bad = subprocess.run([wine, str(tmp_path / "host.exe"), win(d / dll), "file:///C:/no/such/resources", "1", "1"],
                         capture_output=True, text=True, timeout=300, env=env)
    assert bad.returncode == 5 and "component.res" in bad.stderr and "[logStatusError]" in bad.stderr
