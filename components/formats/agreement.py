"""The interface agreement: what a supplier must deliver for one component of an OEM's system, as a small,
versioned, human-readable TOML file (``uci-agreement/1``; JSON Schema: :data:`SCHEMA`).

It fixes everything the coupling relies on and a supplier cannot guess: the component's interfaces (name,
reference point and axes in the OEM's part frame), the DOF order [ux, uy, uz, rx, ry, rz] and SI units, the
convention F = D U + T with e^{+iωt} (thesis Eq 5.1), the frequency range and step the system is run at, the
internal load cases the part must carry, whether the part is free or grounded, and the accuracy each
acceptance check is held to; optionally the OEM's own D(ω) of the part (an HDF5 table beside it) to compare
with. ``uci agreement`` writes it, ``uci wrap`` builds an FMU to it, ``uci check`` tests a part against it.

Its **identity** (``id``) is the system, the component and a digest of the technical content (interfaces,
frequencies, loads, conventions, accuracy): a part wrapped against one agreement carries that id, so one
checked against an agreement of another system version is refused by name.

Examples
--------
>>> a = Agreement("suspension", "car", [{"name": "mount1", "ref_point": [0.1, 0.2, 0.0]}], (1.0, 500.0, 1.0))
>>> a.id.startswith("suspension/car/")
True
>>> parse(tomllib.loads(a.to_toml()), "a.toml").id == a.id
True
"""
from __future__ import annotations

import hashlib
import json
import os
import re
import tomllib
from dataclasses import dataclass, field
from importlib import resources

import numpy as np

from ..contract import DOF_NAMES, NAME_RE, NAME_RULE, check_interface_metadata
from ..errors import InputError
from ..values import number

FORMAT = "uci-agreement/1"
#: the JSON Schema of the file (draft 2020-12), shipped in the package
SCHEMA = resources.files(__package__) / "agreement.schema.json"
UNITS = {"length": "m", "angle": "rad", "force": "N", "moment": "N.m", "frequency": "Hz", "time": "s"}
CONVENTION = "F = D U + T, e^{+i omega t}, D = D^T, Im D >= 0 for omega > 0"
#: the acceptance checks' default tolerances: the engine's own (components.checks, the coupling's
#: reference-point rule) so that a part that passes ``uci check`` is accepted by ``uci run``
ACCURACY = {"reciprocity": 1e-8, "passivity": 1e-9, "reference_point_m": 1e-6, "axes": 1e-9, "rigid_body": 1e-6}
_OPTIONAL_ACCURACY = ("level_db",)
_MAX_BYTES = 1 << 20


@dataclass
class Agreement:
    """One component's interface agreement (see the module docstring).

    ``frequencies`` = (start, stop, step) [Hz]; ``accuracy`` the tolerances by check (defaults
    :data:`ACCURACY`; ``level_db``, optional, bounds the per-DOF level difference from the reference);
    ``reference``: the OEM's D(ω) table file (relative to the agreement) and its SHA-256."""

    system: str
    component: str
    interfaces: list
    frequencies: tuple
    loads: list = field(default_factory=list)
    grounded: bool = False
    accuracy: dict = field(default_factory=dict)
    reference: dict | None = None
    system_sha256: str | None = None
    description: str = ""
    path: str | None = None  # where it was read from (not part of the identity)

    def __post_init__(self):
        where = self.path or "agreement"
        if not (isinstance(self.component, str) and NAME_RE.fullmatch(self.component)):
            raise InputError(f"{where}: component = {self.component!r}: use {NAME_RULE}")
        if not isinstance(self.system, str) or not self.system:
            raise InputError(f"{where}: system = {self.system!r}: expected the system's name")
        self.interfaces = check_interface_metadata(self.interfaces, f"{where}: interfaces")
        for i in self.interfaces:  # interface names become FMU variable and report names
            if not (isinstance(i["name"], str) and NAME_RE.fullmatch(i["name"])):
                raise InputError(f"{where}: interface name {i['name']!r} is not allowed: use {NAME_RULE}")
        self.interfaces = [{"name": i["name"], "ref_point": [float(x) for x in i["ref_point"]],
                            "axes": np.asarray(i.get("axes", np.eye(3)), float).tolist()} for i in self.interfaces]
        start, stop, step = self.frequencies
        start = number(start, f"{where}: [frequencies] start", minimum=0.0)
        stop = number(stop, f"{where}: [frequencies] stop")
        step = number(step, f"{where}: [frequencies] step", positive=True)
        if not stop > start:
            raise InputError(f"{where}: [frequencies] stop = {stop:g} must be above start = {start:g}")
        self.frequencies = (start, stop, step)
        for k, name in enumerate(self.loads):
            if not (isinstance(name, str) and NAME_RE.fullmatch(name)):
                raise InputError(f"{where}: loads[{k}] = {name!r}: use {NAME_RULE}")
        if len(set(self.loads)) != len(self.loads):
            raise InputError(f"{where}: loads: a load case listed twice")
        if not isinstance(self.grounded, bool):
            raise InputError(f"{where}: grounded = {self.grounded!r}: expected true or false")
        unknown = set(self.accuracy) - set(ACCURACY) - set(_OPTIONAL_ACCURACY)
        if unknown:
            raise InputError(f"{where}: [accuracy]: unknown key(s) {sorted(unknown)}; known: "
                             f"{', '.join(list(ACCURACY) + list(_OPTIONAL_ACCURACY))}")
        self.accuracy = {**ACCURACY, **{k: number(v, f"{where}: [accuracy] {k}", positive=True)
                                        for k, v in self.accuracy.items()}}
        if self.reference is not None:
            ref = self.reference
            if not isinstance(ref, dict) or set(ref) - {"file", "sha256"} or not isinstance(ref.get("file"), str):
                raise InputError(f"{where}: [reference] = {ref!r}: expected file = \"…\" and sha256 = \"…\"")
            if not _safe_relative(ref["file"]):
                raise InputError(f"{where}: [reference] file = {ref['file']!r}: a file name beside the agreement "
                                 "(relative, no '..')")
            if not (isinstance(ref.get("sha256"), str) and re.fullmatch(r"[0-9a-f]{64}", ref["sha256"])):
                raise InputError(f"{where}: [reference] sha256 = {ref.get('sha256')!r}: expected 64 hexadecimal "
                                 "digits (lower case)")
        if self.system_sha256 is not None and not (isinstance(self.system_sha256, str)
                                                   and re.fullmatch(r"[0-9a-f]{64}", self.system_sha256)):
            raise InputError(f"{where}: system_sha256 = {self.system_sha256!r}: expected 64 hexadecimal digits")
        if not isinstance(self.description, str):
            raise InputError(f"{where}: description = {self.description!r}: expected text")

    # -- identity ----------------------------------------------------------------------------------
    def content(self) -> dict:
        """What the identity covers: everything a conforming part depends on."""
        return {"format": FORMAT, "system": self.system, "system_sha256": self.system_sha256,
                "component": self.component, "interfaces": self.interfaces, "dof_order": list(DOF_NAMES),
                "units": UNITS, "convention": CONVENTION, "frequencies": list(self.frequencies),
                "loads": list(self.loads), "grounded": self.grounded, "accuracy": self.accuracy,
                "reference": self.reference}

    @property
    def id(self) -> str:
        digest = hashlib.sha256(json.dumps(self.content(), sort_keys=True).encode()).hexdigest()
        return f"{self.system}/{self.component}/{digest[:16]}"

    @property
    def f_hz(self) -> np.ndarray:
        """The agreed frequency lines [Hz]."""
        start, stop, step = self.frequencies
        n = int(np.floor((stop - start) / step + 1e-9)) + 1
        return start + step * np.arange(n)

    def reference_path(self) -> str | None:
        if self.reference is None:
            return None
        return os.path.join(os.path.dirname(os.path.abspath(self.path or ".")), self.reference["file"])

    # -- the file ----------------------------------------------------------------------------------
    def to_toml(self) -> str:
        """The agreement as commented TOML (the file a supplier receives)."""
        q = json.dumps  # a JSON string is a valid TOML basic string
        lines = [
            "# Interface agreement: what to deliver for one component of a system (uci-nvh).",
            "# Check a delivery with:  uci check PART.fmu --agreement THIS_FILE --out DIR",
            f"format = {q(FORMAT)}",
            f"id = {q(self.id)}  # identity: system / component / digest of the content below",
            f"system = {q(self.system)}",
        ]
        if self.system_sha256:
            lines.append(f"system_sha256 = {q(self.system_sha256)}  # of the system file this was exported from")
        lines += [
            f"component = {q(self.component)}",
            f"description = {q(self.description)}",
            f"dof_order = [{', '.join(q(d) for d in DOF_NAMES)}]  # per interface, in the interface's own axes",
            "units = { " + ", ".join(f"{k} = {q(v)}" for k, v in UNITS.items()) + " }",
            f"convention = {q(CONVENTION)}",
            f"grounded = {'true' if self.grounded else 'false'}  # false: a free part, D(0) has six rigid-body "
            "null motions",
            f"loads = [{', '.join(q(n) for n in self.loads)}]  # internal load cases T(f) the part must carry",
            "",
            "[frequencies]  # the lines the system is run at [Hz]; a table must resolve them (step at most this)",
            f"start = {_num(self.frequencies[0])}",
            f"stop = {_num(self.frequencies[1])}",
            f"step = {_num(self.frequencies[2])}",
            "",
            "[accuracy]  # what uci check holds the part to",
        ]
        notes = {"reciprocity": "max |D - D^T| / |D| per line", "passivity": "max activity -min eig(Im D)/|D| per line",
                 "reference_point_m": "interface reference points equal within [m]",
                 "axes": "interface axes equal within (max entry difference)",
                 "rigid_body": "|D(0) U_rigid| / (|D(0)| |U_rigid|) of a free part",
                 "level_db": "max per-DOF level difference from the reference D(f) [dB]"}
        for k, v in self.accuracy.items():
            lines.append(f"{k} = {_num(v)}  # {notes[k]}")
        if self.reference is not None:
            lines += ["", "[reference]  # the OEM's own D(f) of this part (HDF5 table), to compare with",
                      f"file = {q(self.reference['file'])}", f"sha256 = {q(self.reference['sha256'])}"]
        for i in self.interfaces:
            lines += ["", "[[interfaces]]  # reference point [m] and axes (columns: local x, y, z) in the part frame",
                      f"name = {q(i['name'])}", f"ref_point = [{', '.join(_num(x) for x in i['ref_point'])}]",
                      "axes = [" + ", ".join("[" + ", ".join(_num(x) for x in row) + "]" for row in i["axes"]) + "]"]
        return "\n".join(lines) + "\n"


def _num(x: float) -> str:
    """A float as TOML: shortest round-trip repr (always with a '.' or exponent)."""
    text = repr(float(x))
    return text if any(c in text for c in ".einf") else text + ".0"


def _safe_relative(name: str) -> bool:
    return bool(name) and not os.path.isabs(name) and ".." not in re.split(r"[\\/]", name) and ":" not in name


def parse(raw: dict, where: str) -> Agreement:
    """An :class:`Agreement` from the parsed TOML ``raw`` (``where`` names the file in messages)."""
    if not isinstance(raw, dict):
        raise InputError(f"{where}: not an agreement")
    if raw.get("format") != FORMAT:
        raise InputError(f"{where}: format = {raw.get('format')!r}: this tool reads {FORMAT!r} agreements (an "
                         "agreement of another version: ask the OEM to export it again with this version)")
    known = {"format", "id", "system", "system_sha256", "component", "description", "dof_order", "units",
             "convention", "grounded", "loads", "frequencies", "accuracy", "reference", "interfaces"}
    unknown = set(raw) - known
    if unknown:
        raise InputError(f"{where}: unknown key(s) {sorted(unknown)}")
    for key in ("system", "component", "frequencies", "interfaces"):
        if key not in raw:
            raise InputError(f"{where}: no {key!r}")
    if raw.get("dof_order", list(DOF_NAMES)) != list(DOF_NAMES):
        raise InputError(f"{where}: dof_order = {raw['dof_order']!r}: the contract's order is {list(DOF_NAMES)}")
    if raw.get("units", UNITS) != UNITS:
        raise InputError(f"{where}: units = {raw['units']!r}: the contract is in SI, {UNITS}")
    if raw.get("convention", CONVENTION) != CONVENTION:
        raise InputError(f"{where}: convention = {raw['convention']!r}: the contract's is {CONVENTION!r}")
    fr = raw["frequencies"]
    if not isinstance(fr, dict) or set(fr) != {"start", "stop", "step"}:
        raise InputError(f"{where}: [frequencies]: expected start, stop and step [Hz]")
    loads = raw.get("loads", [])
    if not isinstance(loads, list):
        raise InputError(f"{where}: loads = {loads!r}: expected a list of load-case names")
    accuracy = raw.get("accuracy", {})
    if not isinstance(accuracy, dict):
        raise InputError(f"{where}: [accuracy]: expected a table")
    a = Agreement(raw["system"], raw["component"], raw["interfaces"], (fr["start"], fr["stop"], fr["step"]),
                  loads, raw.get("grounded", False), accuracy, raw.get("reference"), raw.get("system_sha256"),
                  raw.get("description", ""), where)
    if "id" in raw and raw["id"] != a.id:
        raise InputError(f"{where}: id = {raw['id']!r} does not match its content ({a.id}): the file was edited "
                         "after export; ask the OEM for the agreement as exported")
    return a


def read_agreement(path) -> Agreement:
    """Read and check an agreement file (every refusal names the file and key)."""
    path = os.fspath(path)
    try:
        if os.path.getsize(path) > _MAX_BYTES:
            raise InputError(f"{path}: larger than {_MAX_BYTES} bytes: not an agreement")
        with open(path, "rb") as fh:
            raw = tomllib.load(fh)
    except FileNotFoundError:
        raise InputError(f"{path}: no such agreement file") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: not valid TOML: not UTF-8 text") from None
    a = parse(raw, path)
    a.path = path
    return a

