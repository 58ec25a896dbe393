"""The system file's declared schema: every table and key, its type, range and meaning, in one place.

:mod:`orchestrator.system` reads a system file section by section against it (unknown keys are refused with
a "did you mean"), and :func:`json_schema` generates the JSON Schema shipped as
``orchestrator/systems/system.schema.json`` (editors validate and complete TOML with it: docs/system-file.md;
``tests/test_system_schema.py`` keeps the shipped copy current and validates every shipped system file).

Examples
--------
>>> check_keys({"start": 1.0, "stpo": 2.0}, FREQUENCIES, "s.toml: [frequencies]")
Traceback (most recent call last):
...
components.errors.InputError: s.toml: [frequencies]: unknown key 'stpo' (did you mean 'stop'?); known: start, stop, step
"""
from __future__ import annotations

import difflib
import json
from dataclasses import dataclass, field
from importlib import resources

from components.contract import NAME_RE
from components.errors import InputError
from components.parts import BUILTIN

#: where the generated JSON Schema is shipped
SCHEMA_FILE = resources.files("orchestrator.systems") / "system.schema.json"


@dataclass(frozen=True)
class Key:
    """One key: ``json`` its JSON Schema (type, range), ``doc`` what it means (units included)."""

    json: dict
    doc: str
    required: bool = False


@dataclass(frozen=True)
class Table:
    """A TOML table with declared keys (``keys``), or — with ``names`` — a table of named sub-tables each of
    ``keys`` (``[components.NAME]``)."""

    keys: dict
    doc: str
    required: bool = False
    names: bool = False
    array: bool = False  # an array of tables ([[loads]])
    extra: list = field(default_factory=list)  # JSON Schema "allOf"/"oneOf" constraints beyond the keys


_NUMBER = {"type": "number"}
_NAME = {"type": "string", "pattern": NAME_RE.pattern.join("^$")}
_VEC3 = {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
_PATH = {"type": "string", "minLength": 1}

FREQUENCIES = {
    "start": Key({"type": "number", "minimum": 0}, "first line [Hz]", True),
    "stop": Key({"type": "number", "minimum": 0}, "last line [Hz] (≥ start)", True),
    "step": Key({"type": "number", "exclusiveMinimum": 0}, "line spacing [Hz]", True),
}
PLACEMENT = {
    "position": Key(_VEC3, "where the component's origin is, global frame [m]"),
    "angles_deg": Key({**_VEC3, "items": {"type": "number", "minimum": -360, "maximum": 360}},
                      "its orientation R = Rz Ry Rx, Euler angles about global x, y, z [deg]"),
}
COMPONENT = {
    "model": Key({"enum": list(BUILTIN)}, "a built-in model: " + ", ".join(BUILTIN)),
    "fmu": Key(_PATH, "a component FMU, relative to the system file"),
    "file": Key(_PATH, "a component file (.npz) or D(f) table (.h5), relative to the system file"),
    "parameters": Key({"type": "object"}, "build parameters and tunables of the model, FMU or file"),
    "placement": Key({"type": "object", "additionalProperties": False,
                      "properties": {k: dict(v.json, description=v.doc) for k, v in PLACEMENT.items()}},
                     "position [m] and angles_deg [deg] of the component"),
    "sha256": Key({"type": "string", "pattern": "^[0-9a-fA-F]{64}$"},
                  "the FMU's or file's SHA-256 (on a built-in: the FMU --fmus brings for it)"),
    "ntf": Key(_PATH, "the receiver's noise transfer functions: a table (CSV, HDF5, UFF58) or \"model\""),
    "ntf_interface_nodes": Key({"type": "object", "additionalProperties": {"type": "integer"}},
                               "UFF58 NTF table: the node of each interface"),
    "ntf_target_nodes": Key({"type": "object", "additionalProperties": {"type": "integer"}},
                            "UFF58 NTF table: the node of each target"),
}
BRAKE = {k: Key(_NUMBER, d) for k, d in (
    ("pressure", "brake pressure (in the unit of pressure_ref)"), ("pressure_ref", "reference pressure"),
    ("gamma", "the pressure law's exponent (Eq 3.2)"), ("speed", "vehicle speed (unit of speed_ref)"),
    ("speed_ref", "reference speed"), ("n", "the speed law's exponent (Eq 2.2)"))}
LOAD = {
    "name": Key(_NAME, "the load's name (output files are named after it)", True),
    "component": Key({"type": "string"}, "the component whose internal load case it is", True),
    "case": Key({"type": "string"}, "the component's load case", True),
    "scale": Key({"type": "number", "not": {"const": 0}}, "a factor on the load (not 0)"),
    "brake": Key({"type": "object", "additionalProperties": False,
                  "properties": {k: dict(v.json, description=v.doc) for k, v in BRAKE.items()}},
                 "a brake source's operating point: the amplitude scale of Eqs 3.2 and 2.2"),
    "spectrum": Key(_PATH, "a CSV (frequency_hz, amplitude) shaping the load over frequency"),
}
TOP = {
    "name": Key({"type": "string"}, "the system's name (default: the file name)"),
    "description": Key({"type": "string"}, "a line of text"),
    "receiver": Key({"type": "string"}, "the component the power flows into (Eq 5.3)", True),
    "connections": Key({"type": "array", "minItems": 1, "items": {
        "type": "array", "minItems": 2, "maxItems": 2,
        "items": {"type": "string", "pattern": "^[^.]+\\.[^.]+$"}}},
        "pairs of COMPONENT.INTERFACE joined at their reference points", True),
    "strict": Key({"type": "boolean"}, "non-reciprocal or active component data is an error, not a warning"),
    "targets": Key({"type": "array", "minItems": 1, "items": {"type": "string"}},
                   "only these of the receiver's targets"),
}
SECTIONS = {
    "frequencies": Table(FREQUENCIES, "the lines the system is evaluated at"),
    "components": Table(COMPONENT, "the components by name: exactly one of model, fmu or file each", True, names=True,
                        extra=[{"oneOf": [{"required": [k]} for k in ("model", "fmu", "file")]}]),
    "loads": Table(LOAD, "the internal load cases that drive the system", True, array=True),
}


def check_keys(table: dict, keys: dict, where: str) -> None:
    """Refuse keys of ``table`` that ``keys`` does not declare, with the nearest declared one."""
    for k in table:
        if k not in keys:
            near = difflib.get_close_matches(str(k), list(keys), n=1, cutoff=0.6)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise InputError(f"{where}: unknown key {k!r}{hint}; known: {', '.join(keys)}")


def _object(keys: dict, doc: str, extra=()) -> dict:
    out = {"type": "object", "description": doc, "additionalProperties": False,
           "properties": {k: dict(v.json, description=v.doc) for k, v in keys.items()}}
    req = [k for k, v in keys.items() if v.required]
    if req:
        out["required"] = req
    if extra:
        out["allOf"] = list(extra)
    return out


def json_schema() -> dict:
    """The JSON Schema (draft 2020-12) of a system file as parsed from TOML."""
    props = {k: dict(v.json, description=v.doc) for k, v in TOP.items()}
    for name, t in SECTIONS.items():
        item = _object(t.keys, t.doc, t.extra)
        if t.names:
            props[name] = {"type": "object", "description": t.doc, "minProperties": 1,
                           "propertyNames": _NAME, "additionalProperties": item}
        elif t.array:
            props[name] = {"type": "array", "description": t.doc, "minItems": 1, "items": item}
        else:
            props[name] = item
    required = [k for k, v in TOP.items() if v.required] + [k for k, t in SECTIONS.items() if t.required]
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "$id": "https://uci-nvh.invalid/schemas/system-1.json",
            "title": "uci-nvh system file",
            "description": "A system of components joined at undeformed coupling interfaces (docs/system-file.md).",
            "type": "object", "additionalProperties": False, "required": required, "properties": props}


def schema_text() -> str:
    """:func:`json_schema` as the shipped file's text."""
    return json.dumps(json_schema(), indent=2, ensure_ascii=False) + "\n"
