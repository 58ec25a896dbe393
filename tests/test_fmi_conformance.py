"""FMI 2.0 rules our component FMUs rely on, tested on both kinds: reproducible archives and fmi2Reset."""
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
a.setReal([var["loss_scale"].valueReference], [2.5])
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
print("RESULT " + json.dumps({"after": after, "fresh": fresh, "changed": changed}), flush=True)
"""


@pytest.mark.parametrize("kind", KINDS)
def test_reset_returns_to_the_instantiated_state(tmp_path, kind):
    """fmi2Reset: every variable as in a fresh instance — tunables, load case, time_is_frequency, inputs and
    outputs (FMI 2.0 §2.1.6: the state after fmi2Instantiate); the native kind kept them as set."""
    from fmus.build import build_fmu

    path = build_fmu(_part(), tmp_path, "part", native=kind == "native")
    r = run_script(RESET_SCRIPT, path)
    assert r["changed"]["loss_scale"] == 2.5 and r["changed"]["load_case"] == 2
    assert r["changed"]["D_im[1,1]"] != r["fresh"]["D_im[1,1]"]
    diff = {k: (r["after"][k], v) for k, v in r["fresh"].items() if r["after"][k] != v}
    assert not diff, diff
