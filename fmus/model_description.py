"""The modelDescription.xml of a component FMU (FMI 2.0 co-simulation), for both kinds, from the variable
table (:mod:`fmus.variables`): unit definitions, a description on every variable, the conventions, the
declared frequency range, and capability flags that say what the binary really does."""
from __future__ import annotations

import datetime
import json
import os
import xml.etree.ElementTree as ET
import zipfile

from . import variables as V


def _num(x) -> str:
    return repr(float(x))


TOOL = "uci-nvh"  # the VendorAnnotations tool name of the build record
#: the GUID written before the content is known: :func:`fmus.build.build_fmu` replaces it by a hash of the
#: whole FMU, so the same part and parameters give the same GUID (and a byte-identical FMU)
GUID_PLACEHOLDER = "{00000000-0000-0000-0000-000000000000}"


def generation_time() -> str | None:
    """``generationDateAndTime`` from ``SOURCE_DATE_EPOCH`` (the reproducible-builds convention), else None:
    the attribute is optional in FMI 2.0 and a build timestamp would make every build of a part differ."""

    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    if epoch is None or not epoch.strip().isdigit():
        return None
    return datetime.datetime.fromtimestamp(int(epoch), datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def model_description(name: str, identifier: str, variables: list, f_range, native: bool, once_per_process: bool,
                      sources: list[str] | None = None, version: str = "", build: dict | None = None,
                      provenance: dict | None = None) -> bytes:
    """The XML bytes. ``native``: no external tool is needed and ``sources`` are listed (FMI 2.0
    SourceFiles); ``once_per_process``: the binary cannot host a second instance in one process;
    ``build``: what a built-in component was made from (JSON-able; :func:`build_record`), kept as FMI 2.0
    VendorAnnotations (tool ``uci-nvh``) so that a system can tell whether the FMU matches its file."""
    attrs = {"fmiVersion": "2.0", "modelName": name, "guid": GUID_PLACEHOLDER,
             "description": V.CONVENTIONS, "author": "uci-nvh", "version": version,
             "generationTool": f"uci-nvh {version} ({'native C' if native else 'pythonfmu'})"}
    when = generation_time()
    if when is not None:
        attrs["generationDateAndTime"] = when
    attrs.update({"variableNamingConvention": "structured", "numberOfEventIndicators": "0"})
    root = ET.Element("fmiModelDescription", attrs)
    cs = ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": identifier, "needsExecutionTool": "false" if native else "true",
        "canHandleVariableCommunicationStepSize": "true", "canInterpolateInputs": "false",
        "maxOutputDerivativeOrder": "0", "canRunAsynchronuously": "false",
        "canBeInstantiatedOnlyOncePerProcess": "true" if once_per_process else "false",
        "canNotUseMemoryManagementFunctions": "true", "canGetAndSetFMUstate": "false",
        "canSerializeFMUstate": "false", "providesDirectionalDerivative": "false"})
    if sources:
        files = ET.SubElement(cs, "SourceFiles")
        for s in sources:
            ET.SubElement(files, "File", {"name": s})
    units = ET.SubElement(root, "UnitDefinitions")
    used = sorted({v.unit for v in variables if v.unit})
    for u in used:
        el = ET.SubElement(units, "Unit", {"name": u})
        if V.UNITS[u]:
            ET.SubElement(el, "BaseUnit", {k: str(e) for k, e in V.UNITS[u].items()})
    cats = ET.SubElement(root, "LogCategories")
    for c, d in (("logStatusError", "refused parameter values and lines that cannot be computed"),
                 ("logStatusWarning", "frequencies outside the declared validity range")):
        ET.SubElement(cats, "Category", {"name": c, "description": d})
    lo, hi = f_range  # the default run (time = frequency): 1 Hz steps over the declared range, at most 1000 of them
    start = max(float(lo), 1.0) if hi >= 1.0 else float(lo)
    stop = max(min(float(hi), start + 999.0), start)
    ET.SubElement(root, "DefaultExperiment", {"startTime": _num(start), "stopTime": _num(stop),
                                              "stepSize": _num(1.0 if stop - start >= 1.0 else max(stop - start, 1e-3))})
    if build is not None or provenance is not None:  # FMI 2.0: VendorAnnotations after DefaultExperiment
        tool = ET.SubElement(ET.SubElement(root, "VendorAnnotations"), "Tool", {"name": TOOL})
        if build is not None:
            ET.SubElement(tool, "Build", {"record": json.dumps(build, sort_keys=True)})
        if provenance is not None:  # a wrapped supplier model: its agreement and input (uci wrap)
            ET.SubElement(tool, "Provenance", {"record": json.dumps(provenance, sort_keys=True)})
    mv = ET.SubElement(root, "ModelVariables")
    for vr, v in enumerate(variables):
        attrs = {"name": v.name, "valueReference": str(vr), "causality": v.causality, "variability": v.variability}
        if v.description:
            attrs["description"] = v.description
        if v.initial:
            attrs["initial"] = v.initial
        sv = ET.SubElement(mv, "ScalarVariable", attrs)
        t = {}
        if v.start is not None:
            t["start"] = ("true" if v.start else "false") if v.type == "Boolean" else (
                _num(v.start) if v.type == "Real" else str(v.start))
        if v.unit:
            t["unit"] = v.unit
        if v.min is not None:
            t["min"] = _num(v.min)
        if v.max is not None:
            t["max"] = _num(v.max)
        ET.SubElement(sv, v.type, t)
    ms = ET.SubElement(root, "ModelStructure")
    out = [k + 1 for k, v in enumerate(variables) if v.causality == "output"]
    outputs = ET.SubElement(ms, "Outputs")
    for i in out:  # the inputs each output depends on: D, T and the rest the frequency, F = D u + T also u
        ET.SubElement(outputs, "Unknown", {"index": str(i), "dependencies": " ".join(map(str, _inputs_of(variables, i)))})
    init = ET.SubElement(ms, "InitialUnknowns")
    for i in out:
        ET.SubElement(init, "Unknown", {"index": str(i)})
    ET.indent(root)
    return ET.tostring(root, xml_declaration=True, encoding="UTF-8")


def _inputs_of(variables, index: int) -> list[int]:
    """1-based indices of the inputs output ``index`` (1-based) depends on (FMI 2.0 ModelStructure): the
    frequency for every output, and the interface motion u for F = D u + T."""
    inputs = [k + 1 for k, v in enumerate(variables) if v.causality == "input"]
    freq = [k for k in inputs if variables[k - 1].name == V.FREQUENCY]
    if variables[index - 1].name.startswith(("F_re[", "F_im[")):
        return inputs
    return freq


def build_record(fmu_path) -> dict | None:
    """The build record :func:`model_description` wrote into an FMU's VendorAnnotations (None: the FMU has
    none — a partner's, or one not built from a built-in kind); a damaged one is a ValueError."""
    return _record(fmu_path, "Build")


def provenance_record(fmu_path) -> dict | None:
    """What ``uci wrap`` stamped into an FMU: the agreement's id and SHA-256, the input file's name and SHA-256
    (None: not a wrapped FMU); a damaged one is a ValueError."""
    return _record(fmu_path, "Provenance")


def _record(fmu_path, element: str) -> dict | None:
    with zipfile.ZipFile(fmu_path) as z:
        info = z.getinfo("modelDescription.xml")
        if info.file_size > 64 * 2**20:
            raise ValueError("modelDescription.xml is larger than 64 MiB")
        try:
            root = ET.fromstring(z.read(info))
        except LookupError as exc:  # an XML declaration naming an unknown encoding
            raise ValueError(f"modelDescription.xml: {exc}") from None
    for tool in root.iterfind("VendorAnnotations/Tool"):
        if tool.get("name") == TOOL:
            el = tool.find(element)
            if el is not None:
                rec = json.loads(el.get("record", ""))
                if not isinstance(rec, dict):
                    raise ValueError(f"the {element.lower()} record is not a JSON object")
                return rec
    return None
