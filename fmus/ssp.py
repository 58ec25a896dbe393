"""SSP 1.0 archives of UCI systems: the component FMUs, a SystemStructure.ssd with their parameter bindings,
and the UCI system — which interfaces are joined, where each component sits, the receiver, the loads and
the frequencies — in an ``ssd:Annotation`` of type ``org.uci-nvh.system``. No FMI/SSP signal connection can
express the coupling (a frequency-domain force balance at shared interface DOFs), so third-party tools get it
as data, and the orchestrator runs a system from the archive (:func:`read_system`) with the same result as
from its system file.

The annotation (namespace ``urn:uci-nvh:system:1``)::

    <uci:System receiver="car" frequencyStart="1.0" frequencyStop="500.0" frequencyStep="1.0"
                placementConvention="x_global = position + R x_component, R = Rz(az) Ry(ay) Rx(ax), degrees">
      <uci:Placement component="bushing2" x="0.0" y="0.4" z="0.0" angle_x="0.0" angle_y="90.0" angle_z="0.0"/>
      <uci:Pair a="arm.eye1" b="bushing1.outer"/>
      <uci:Load name="x" component="arm" case="x" scale="1.0" spectrum="resources/spectra/x.csv"/>
    </uci:System>

``uci:Pair`` elements: F = D U + T per component, the interface forces of a pair sum to zero.

What SSP 1.0 itself carries, for any SSP host (libcosim, ecos, fmpy's ``simulate_ssp``):

* every component's connectors: its ``frequency`` input [Hz] and its outputs (``frequency_echo``, D, T);
* the element ``frequency_sweep`` (a small native FMU, :func:`fmus.build.build_frequency_sweep`): its output
  ``frequency`` [Hz] is the communication time, wired to every component's ``frequency`` input — the
  system's frequency as a signal (the components, with ``time_is_frequency`` true, compute the same line
  from the time);
* one parameter set, named ``system`` (:data:`PARAMETER_SET`) on every component: ``time_is_frequency``
  and every tunable the system file sets (the FMUs keep their defaults), so ``--parameterSet system``
  (ecos) or libcosim's default set configures the whole system at once;
* the ``DefaultExperiment`` (start and stop: the first and last line) with the step as the Open Simulation
  Platform annotation a host reads (``osp:FixedStepAlgorithm baseStepSize``; the step is also the
  annotation's ``frequencyStep``).

What SSP 1.0 cannot express is the coupling itself: UCI substructuring joins impedances — at each line
the interface forces of a pair sum to zero and their motions are equal, solved for all components at
once — while SSP connections are causal signal flow, one output feeding inputs one step later. The
pairing, placements, receiver, loads and targets therefore live in the annotation, which this package
reads back (:func:`read_system`: ``uci run ARCHIVE.ssp``).
"""
from __future__ import annotations

import atexit
import os
import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np

from components.errors import InputError
from components.formats.atomic import atomic_path

from . import variables as V
from .archive import check_archive, member_name, safe_extract, scratch_folder

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "uci": "urn:uci-nvh:system:1",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
for _p, _u in NS.items():
    ET.register_namespace(_p, _u)
ANNOTATION = "org.uci-nvh.system"
CONVENTION = "x_global = position + R x_component, R = Rz(az) Ry(ay) Rx(ax), degrees"
PLACEMENT = ("x", "y", "z", "angle_x", "angle_y", "angle_z")
PARAMETER_SET = "system"  # the one parameter set of an archive, on every component
SWEEP = "frequency_sweep"  # the element whose output is the system's frequency


def _q(prefix, tag):
    return f"{{{NS[prefix]}}}{tag}"


def _value(parent, value):
    if isinstance(value, bool):
        ET.SubElement(parent, _q("ssv", "Boolean"), value=str(value).lower())
    elif isinstance(value, int):
        ET.SubElement(parent, _q("ssv", "Integer"), value=str(value))
    elif isinstance(value, float):
        ET.SubElement(parent, _q("ssv", "Real"), value=repr(value))
    else:
        ET.SubElement(parent, _q("ssv", "String"), value=str(value))


def export_ssp(fmus: dict, connections, out, name: str = "system", parameters: dict | None = None,
               start_hz: float = 1.0, stop_hz: float = 1000.0, system: dict | None = None,
               step_hz: float | None = None) -> str:
    """Write ``out`` (.ssp).

    Parameters
    ----------
    fmus : {component name: FMU path}
    connections : ("compA.ifaceA", "compB.ifaceB") pairs
    parameters : {component: {variable: value}}: the tunables the system sets, in the archive's one
        parameter set (:data:`PARAMETER_SET`), which also sets ``time_is_frequency = true`` on every
        component, so a plain master's time sweep from ``start_hz`` to ``stop_hz`` is the frequency sweep
    step_hz : the step of that sweep (default: the system's frequency step, else (stop − start) / 100)
    system : optional {"receiver", "frequencies" (start, stop, step), "placements" {component: (position,
        angles_deg)}, "loads" [(name, component, case, scale, spectrum (f, amplitude) or None)], "ntf" (path
        of the receiver's NTF table, HDF5, or None), "ntf_from_model" (the table was tabulated from the
        receiver's acoustic model at its parameters now: it does not follow a change of them)}: the rest of
        a UCI system, written to the annotation (the NTF table as ``resources/ntf.h5``)
    """
    from fmpy import read_model_description

    from .build import build_frequency_sweep

    parameters = parameters or {}
    if SWEEP in fmus:
        raise InputError(f"component {SWEEP!r}: the name is the archive's frequency signal; rename the component")
    if step_hz is None:
        step_hz = system["frequencies"][2] if system is not None else (float(stop_hz) - float(start_hz)) / 100
    if not (np.isfinite(step_hz) and step_hz > 0):
        raise InputError(f"SSP export: the frequency step {step_hz!r} Hz must be > 0")
    root = ET.Element(_q("ssd", "SystemStructureDescription"), version="1.0", name=name)
    ssd_system = ET.SubElement(root, _q("ssd", "System"), name=name)
    elements = ET.SubElement(ssd_system, _q("ssd", "Elements"))
    sweep = ET.SubElement(elements, _q("ssd", "Component"), name=SWEEP, source=f"resources/{SWEEP}.fmu",
                          type="application/x-fmu-sharedlibrary")
    c = ET.SubElement(ET.SubElement(sweep, _q("ssd", "Connectors")), _q("ssd", "Connector"), name=V.FREQUENCY,
                      kind="output")
    ET.SubElement(c, _q("ssc", "Real"), unit="Hz")
    units = {"Hz"}
    for comp, path in fmus.items():
        if not os.path.isfile(path):
            raise InputError(f"component {comp!r}: FMU {path} not found")
        md = read_model_description(path)
        el = ET.SubElement(elements, _q("ssd", "Component"), name=comp, source=f"resources/{comp}.fmu",
                           type="application/x-fmu-sharedlibrary")
        conns = ET.SubElement(el, _q("ssd", "Connectors"))
        for v in md.modelVariables:
            if v.causality in ("input", "output") and v.type == "Real" and V.is_signal(v.name):
                c = ET.SubElement(conns, _q("ssd", "Connector"), name=v.name, kind=v.causality)
                ET.SubElement(c, _q("ssc", "Real"), **({"unit": v.unit} if v.unit else {}))
                if v.unit:
                    units.add(v.unit)
        known = {v.name: v for v in md.modelVariables}
        settable = {k for k, v in known.items() if v.causality == "parameter"}
        values = {V.TIME_IS_FREQUENCY: True, **parameters.get(comp, {})}
        for var in values:
            if var not in settable:
                raise InputError(f"component {comp!r}: no parameter {var!r} in {path}"
                                 + (" (it is not settable)" if var in known else ""))
        binding = ET.SubElement(ET.SubElement(el, _q("ssd", "ParameterBindings")), _q("ssd", "ParameterBinding"))
        pset = ET.SubElement(ET.SubElement(binding, _q("ssd", "ParameterValues")), _q("ssv", "ParameterSet"),
                             version="1.0", name=PARAMETER_SET)
        params = ET.SubElement(pset, _q("ssv", "Parameters"))
        for var, val in values.items():
            _value(ET.SubElement(params, _q("ssv", "Parameter"), name=var), val)
    for a, b in connections:
        for end in (a, b):
            if end.split(".", 1)[0] not in fmus:
                raise InputError(f"connection {a} ↔ {b}: unknown component {end.split('.', 1)[0]!r}")
    wires = ET.SubElement(ssd_system, _q("ssd", "Connections"))
    for comp in fmus:  # the frequency as a signal (the coupling itself is the annotation's)
        ET.SubElement(wires, _q("ssd", "Connection"), startElement=SWEEP, startConnector=V.FREQUENCY,
                      endElement=comp, endConnector=V.FREQUENCY)
    ann = ET.SubElement(ET.SubElement(ssd_system, _q("ssd", "Annotations")), _q("ssc", "Annotation"), type=ANNOTATION)
    attrs = {"placementConvention": CONVENTION,
             "convention": "F = D U + T per component; the interface forces of a pair sum to zero"}
    spectra = []
    if system is not None:
        f0, f1, df = system["frequencies"]
        attrs.update(receiver=system["receiver"], frequencyStart=repr(float(f0)), frequencyStop=repr(float(f1)),
                     frequencyStep=repr(float(df)))
        if system.get("ntf"):
            attrs["ntf"] = "resources/ntf.h5"
            if system.get("ntf_from_model"):
                attrs["ntfSource"] = "model"
    node = ET.SubElement(ann, _q("uci", "System"), attrs)
    for comp, (pos, ang) in (system or {}).get("placements", {}).items():
        ET.SubElement(node, _q("uci", "Placement"), component=comp,
                      **{k: repr(float(v)) for k, v in zip(PLACEMENT, list(pos) + list(ang))})
    for a, b in connections:
        ET.SubElement(node, _q("uci", "Pair"), a=a, b=b)
    for k, (load_name, comp, case, scale, spectrum) in enumerate((system or {}).get("loads", [])):
        el = {"name": load_name, "component": comp, "case": case, "scale": repr(float(scale))}
        if spectrum is not None:
            el["spectrum"] = f"resources/spectra/load{k + 1}.csv"
            spectra.append((el["spectrum"], spectrum))
        ET.SubElement(node, _q("uci", "Load"), el)
    defs = ET.SubElement(root, _q("ssd", "Units"))  # what the connectors' unit attributes refer to
    for unit in sorted(units):
        ET.SubElement(ET.SubElement(defs, _q("ssc", "Unit"), name=unit), _q("ssc", "BaseUnit"),
                      **{k: str(e) for k, e in V.UNITS.get(unit, {}).items()})
    experiment = ET.SubElement(root, _q("ssd", "DefaultExperiment"), startTime=repr(float(start_hz)),
                               stopTime=repr(float(stop_hz)))
    osp = ET.SubElement(ET.SubElement(experiment, _q("ssd", "Annotations")), _q("ssc", "Annotation"),
                        type="com.opensimulationplatform")
    ET.SubElement(ET.SubElement(osp, _q("osp", "Algorithm")), _q("osp", "FixedStepAlgorithm"),
                  baseStepSize=repr(float(step_hz)))
    xml = ET.tostring(root, xml_declaration=True, encoding="UTF-8")
    try:
        with tempfile.TemporaryDirectory(prefix="uci_sweep_") as tmp, atomic_path(out) as target:
            sweep_fmu = build_frequency_sweep(tmp, start_hz, stop_hz, step_hz)
            entries = [("SystemStructure.ssd", xml), (f"resources/{SWEEP}.fmu", Path(sweep_fmu).read_bytes())]
            entries += [(f"resources/{comp}.fmu", Path(path).read_bytes()) for comp, path in fmus.items()]
            if system is not None and system.get("ntf"):
                entries.append(("resources/ntf.h5", Path(system["ntf"]).read_bytes()))
            for arc, (fs, amp) in spectra:
                rows = "\n".join(f"{float(f)!r},{float(a.real)!r},{float(a.imag)!r}"
                                 for f, a in zip(fs, np.asarray(amp, complex)))
                entries.append((arc, ("frequency_hz,amplitude_re,amplitude_im\n" + rows + "\n").encode()))
            with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as z:
                for arc, data in entries:  # reproducibly, as the FMUs: fixed time stamps, mode 0644
                    info = zipfile.ZipInfo(arc, date_time=(1980, 1, 1, 0, 0, 0))
                    info.compress_type = zipfile.ZIP_DEFLATED
                    info.external_attr = 0o100644 << 16
                    z.writestr(info, data)
    except OSError as exc:
        raise InputError(f"cannot write {out}: {exc.strerror or exc}") from None
    return os.fspath(out)


def _system_node(root):
    for ann in root.iter(_q("ssc", "Annotation")):
        if ann.get("type") in (ANNOTATION, "org.uci-nvh.interfaces"):
            for node in ann:
                return node
    return None


def read_pairs(ssp_path) -> list[tuple[str, str]]:
    """The interface pairing stored in an exported SSP."""
    with zipfile.ZipFile(ssp_path) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    return [(p.get("a"), p.get("b")) for p in root.iter() if p.tag.endswith("}Pair")]


_EXTRACTED: list = []


@atexit.register
def _cleanup():
    for d in _EXTRACTED:
        shutil.rmtree(d, ignore_errors=True)


def _parameter_value(tag: str, text, where: str):
    """An ``ssv:`` parameter value, strictly: Real a finite number, Integer an integer, Boolean true/false
    (or 1/0), String as written; anything else an InputError naming it."""
    if text is None:
        raise InputError(f"{where}: no value attribute")
    if tag == "Boolean":
        if text not in ("true", "false", "1", "0"):
            raise InputError(f"{where}: Boolean value {text!r} is not true or false")
        return text in ("true", "1")
    if tag == "Integer":
        try:
            return int(text)
        except ValueError:
            raise InputError(f"{where}: Integer value {text!r} is not an integer") from None
    if tag == "Real":
        try:
            value = float(text)
        except ValueError:
            raise InputError(f"{where}: Real value {text!r} is not a number") from None
        if not np.isfinite(value):
            raise InputError(f"{where}: Real value {text!r} is not finite")
        return value
    if tag == "String":
        return text
    raise InputError(f"{where}: parameter type ssv:{tag} is not one an FMU of this system takes")


def read_system(ssp_path) -> dict:
    """A UCI system from an archive written by :func:`export_ssp`: {"name", "receiver", "frequencies",
    "components" {name: (FMU path, {parameter: value})}, "placements", "connections", "loads"} with the FMUs
    extracted into a temporary folder (removed at exit).

    The archive is untrusted input (:mod:`fmus.archive`): its size and entries are checked before anything
    is extracted, and every file it names — FMUs, spectra, the NTF table — must be an entry of the archive
    itself (no absolute path, no ``..``, nothing outside it). A malformed archive or value is an error naming
    the archive, the element and the value."""

    path = os.fspath(ssp_path)
    try:
        with zipfile.ZipFile(path) as z:
            names = {i.filename for i in check_archive(z, path)}
            if "SystemStructure.ssd" not in names:
                raise InputError(f"{path}: not an SSP archive (no SystemStructure.ssd)")
            root = ET.fromstring(z.read("SystemStructure.ssd"))
    except (OSError, zipfile.BadZipFile, ET.ParseError, EOFError, LookupError, ValueError) as exc:  # LookupError:
        raise InputError(f"{path}: not a readable SSP archive ({exc})") from None  # an unknown XML encoding
    node = _system_node(root)
    if node is None or node.get("receiver") is None:
        raise InputError(f"{path}: no UCI system annotation ({ANNOTATION}); export it with uci export-ssp SYSTEM")

    def inside(name, what, suffix=""):
        """An entry the archive must hold (checked before anything is extracted)."""
        member_name(name, path, what)
        if name not in names or (suffix and not name.endswith(suffix)):
            raise InputError(f"{path}: {what} {name!r} is not {'a ' + suffix + ' ' if suffix else 'an '}entry of "
                             "the archive: an archive runs and reads only what it carries")
        return name

    comps = {}
    for el in root.iter(_q("ssd", "Component")):
        name = el.get("name")
        if name == SWEEP and el.get("source") == f"resources/{SWEEP}.fmu":
            continue  # the frequency signal, not a component of the system
        where = f"{path}: component {name!r}"
        if name in comps:
            raise InputError(f"{where}: defined twice")
        params = {}
        for p in el.iter(_q("ssv", "Parameter")):
            for v in p:
                value = _parameter_value(v.tag.split("}")[-1], v.get("value"), f"{where}: parameter {p.get('name')!r}")
                if p.get("name") != V.TIME_IS_FREQUENCY:  # the archive's hosts' switch, not the system's
                    params[p.get("name")] = value
        comps[name] = (inside(el.get("source"), f"component {name!r}: source", ".fmu"), params)

    def num(el, key):
        try:
            return float(el.get(key))
        except (TypeError, ValueError):
            raise InputError(f"{path}: {el.tag.split('}')[1]} {dict(el.attrib)}: {key} is not a number") from None

    placements = {el.get("component"): ([num(el, k) for k in PLACEMENT[:3]], [num(el, k) for k in PLACEMENT[3:]])
                  for el in node if el.tag == _q("uci", "Placement")}
    load_nodes = [el for el in node if el.tag == _q("uci", "Load")]
    for el in load_nodes:
        if el.get("spectrum"):
            inside(el.get("spectrum"), f"load {el.get('name')!r}: spectrum")
    ntf = node.get("ntf")
    if ntf is not None:
        inside(ntf, "NTF table")
    folder = scratch_folder("ssp")
    _EXTRACTED.append(folder)
    safe_extract(path, folder)
    loads = []
    for el in load_nodes:
        spectrum = None
        if el.get("spectrum"):
            where = f"{path}: load {el.get('name')!r}: spectrum {el.get('spectrum')}"
            try:
                data = np.loadtxt(os.path.join(folder, el.get("spectrum")), delimiter=",", skiprows=1, ndmin=2)
            except (OSError, ValueError) as exc:
                raise InputError(f"{where}: not a table of frequency_hz, amplitude_re, amplitude_im ({exc})") from None
            if data.shape[1] != 3 or len(data) < 1:
                raise InputError(f"{where}: expected the columns frequency_hz, amplitude_re, amplitude_im")
            spectrum = (data[:, 0], data[:, 1] + 1j * data[:, 2])
        loads.append((el.get("name"), el.get("component"), el.get("case"), num(el, "scale"), spectrum))
    return {"name": root.get("name"), "receiver": node.get("receiver"),
            "ntf": None if ntf is None else os.path.join(folder, ntf), "ntf_from_model": node.get("ntfSource") == "model",
            "frequencies": tuple(num(node, k) for k in ("frequencyStart", "frequencyStop", "frequencyStep")),
            "components": {n: (os.path.join(folder, src), params) for n, (src, params) in comps.items()},
            "placements": placements, "loads": loads,
            "connections": [(p.get("a"), p.get("b")) for p in node if p.tag == _q("uci", "Pair")]}
