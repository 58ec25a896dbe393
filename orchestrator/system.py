"""System files (TOML): components, their placement, connections between interfaces, loads, outputs.

Schema (docs/system-file.md)::

    name = "suspension"
    connections = [["arm.eye1", "bushing1.outer"], ...]     # each interface exactly once
    receiver = "car"                                       # power into this component (Eq 5.3)

    [frequencies]                  # Hz: start, stop, step
    [components.NAME]
    model = "link_arm" | "bushing" | "car_body" | ...      # a built-in kind (components.parts.BUILTIN), or
    fmu = "path/to/x.fmu"                                   # a component FMU, or
    file = "path/to/x.npz" | "x.csv" | "x.h5"              # reduced matrices / tabulated D
    parameters = {...}                                      # model parameters / tunable FMU parameters
    placement = {position = [x, y, z], angles_deg = [ax, ay, az]}   # R = Rz(az) Ry(ay) Rx(ax)
    [[loads]]                      # name, component, case (an internal load case of it)

Relative paths are relative to the system file. Every problem is an :class:`InputError` naming the
file and the item.
"""
from __future__ import annotations

import difflib
import os
import re
import tomllib
from dataclasses import dataclass, field
from importlib import resources

import numpy as np

from components.coupling import Placement, check_angles
from components.errors import InputError
from components.parts import BUILTIN, HasAcousticModel
from components.tpa import unique_targets
from components.values import number, numbers
from fmus.ssp import read_system

from .io import frequency_grid


@dataclass
class ModelNTF:
    """``ntf = "model"``: the receiver's own acoustic model (a built-in kind with ``noise_transfer_functions``),
    tabulated on the system's lines once the receiver is built (:func:`orchestrator.registry.model_ntf`)."""

    available: list  # the model's target names
    kind: str = ""  # the receiver's built-in model and its parameters (kept when --fmus swaps it for an FMU)
    parameters: dict = field(default_factory=dict)
    targets: list | None = None  # the ones the system file asks for (None: all)

    def select(self, targets) -> "ModelNTF":
        unknown = [t for t in targets if t not in self.available]
        if unknown:
            raise InputError(f"target(s) {unknown} are not in the receiver's acoustic model (it has "
                             f"{', '.join(self.available)})")
        return ModelNTF(self.available, self.kind, self.parameters, list(targets))


@dataclass
class ComponentSpec:
    """One ``[components.NAME]`` entry: a built-in ``kind`` (the file's ``model`` key), an FMU or a file."""

    name: str
    kind: str | None = None
    fmu: str | None = None
    file: str | None = None
    parameters: dict = field(default_factory=dict)
    placement: Placement = field(default_factory=Placement)
    ntf: object | None = None  # the receiver's noise transfer functions (components.tpa.NoiseTransferFunctions)
    sha256: str | None = None  # a built-in's pin of the FMU that runs it under --fmus (checked there)

    @property
    def source(self) -> str:
        return self.kind and f"built-in {self.kind!r}" or self.fmu and f"FMU {self.fmu}" or f"file {self.file}"


@dataclass
class LoadSpec:
    """An internal load case of a component, optionally scaled: ``scale`` (a number), ``brake`` (a
    brake source's operating point, Eq 3.2 and Eq 2.2: pressure, pressure_ref, gamma, speed, speed_ref,
    n) and ``spectrum`` (CSV frequency_hz, amplitude: a load spectrum shape)."""

    name: str
    component: str
    case: str
    scale: float = 1.0
    spectrum: tuple | None = None  # (f, amplitude)

    def __post_init__(self):
        if self.spectrum is not None:  # every route (a file, an SSP archive) interpolates on a sorted axis
            from components.formats.spectra import check_frequency_axis

            check_frequency_axis(self.spectrum[0], f"load {self.name!r}: its spectrum")

    def factor(self, f_hz) -> np.ndarray:
        out = np.full(len(f_hz), self.scale, complex)
        if self.spectrum is not None:
            fs, amp = self.spectrum
            if f_hz[0] < fs[0] * (1 - 1e-12) or f_hz[-1] > fs[-1] * (1 + 1e-12):
                raise InputError(f"load {self.name!r}: its spectrum covers {fs[0]:g}–{fs[-1]:g} Hz, "
                                 f"not {f_hz[0]:g}–{f_hz[-1]:g} Hz")
            out *= np.interp(f_hz, fs, amp.real) + 1j * np.interp(f_hz, fs, amp.imag)
        return out


@dataclass
class SystemSpec:
    name: str
    path: str
    frequencies: np.ndarray
    components: dict[str, ComponentSpec]
    connections: list[tuple[str, str]]
    loads: list[LoadSpec]
    receiver: str
    strict: bool = False  # non-reciprocal / active component data: an error instead of a warning
    #: an NTF table tabulated from the receiver's acoustic model elsewhere (an SSP archive's): it holds for
    #: the receiver's parameters as exported only, so tuning the receiver is refused
    ntf_source: "ModelNTF | None" = None


from components.contract import NAME_RE, NAME_RULE  # noqa: E402  (the one rule, shared with the NTF targets)


def check_name(name, what: str, where: str) -> str:
    """Names of components and loads become file names (``COMPONENT.fmu``, ``power_LOAD.csv``): they must be
    :data:`NAME_RULE`, so no output can leave ``--out`` and every name is a valid file name on every OS."""
    if not isinstance(name, str) or not NAME_RE.fullmatch(name):
        raise InputError(f"{where}: {what} name {name!r} is not allowed: use {NAME_RULE}")
    return name


from . import schema  # noqa: E402
from .pins import check_fmu_folder as _check_fmu_folder  # noqa: E402
from .pins import check_pin as _check_pin  # noqa: E402  (one pin rule for files, FMUs and archives)
from .schema import check_keys  # noqa: E402


def _vec3(value, where) -> np.ndarray:
    """Three finite numbers (not true/false, not text): :func:`components.values.numbers`."""
    try:
        return numbers(value, 3, where)
    except InputError:
        raise InputError(f"{where}: expected three numbers (finite; not text, not true/false), got {value!r}") from None


def shipped_systems() -> list[str]:
    return sorted(p.name[:-5] for p in resources.files("orchestrator.systems").iterdir() if p.name.endswith(".toml"))


def resolve(system: str) -> str:
    """A path, or the name of a system shipped with the package (``suspension``)."""
    if os.path.isfile(system):
        return system
    if system in shipped_systems():
        return str(resources.files("orchestrator.systems") / f"{system}.toml")
    raise InputError(f"system {system!r}: no such file, and not a shipped system ({', '.join(shipped_systems())})")


def load_system(system: str) -> SystemSpec:
    """A system file (TOML), an SSP archive written by ``uci export-ssp`` (``.ssp``), or a shipped system's name.

    The file is read section by section against its declared schema (:mod:`orchestrator.schema`): every
    refusal names the file, the table and the key."""
    if str(system).lower().endswith(".ssp"):
        return _from_ssp(system)
    path = resolve(system)
    where = path
    try:
        with open(path, "rb") as fh:
            raw = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{where}: not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise InputError(f"{where}: not valid TOML: not UTF-8 text (a binary file?)") from None
    except OSError as exc:
        raise InputError(f"{where}: {exc.strerror}") from None
    base = os.path.dirname(os.path.abspath(path))
    check_keys(raw, {**schema.TOP, **schema.SECTIONS}, f"{where}: top level")
    for key, kind in (("name", str), ("description", str), ("receiver", str), ("connections", list), ("loads", list)):
        if key in raw and not isinstance(raw[key], kind):
            raise InputError(f"{where}: {key} = {raw[key]!r}: expected "
                             + {str: "a string", list: "an array"}[kind])
    freqs = _frequencies(raw.get("frequencies", {"start": 1.0, "stop": 500.0, "step": 1.0}), where)
    table = raw.get("components")
    if not isinstance(table, dict) or not table:
        raise InputError(f"{where}: no [components.NAME] tables")
    comps = {name: _component(name, c, base, freqs, where) for name, c in table.items()}
    conns = _connections(raw.get("connections", []), comps, where)
    loads = [_load(k, ld, comps, base, where) for k, ld in enumerate(raw.get("loads", []))]
    if not loads:
        raise InputError(f"{where}: no [[loads]]")
    if len({ld.name for ld in loads}) != len(loads):
        raise InputError(f"{where}: load names must be unique")
    receiver = raw.get("receiver")
    if receiver not in comps:
        raise InputError(f"{where}: receiver {receiver!r} must name a component (the one the power flows into)")
    strict = raw.get("strict", False)
    if not isinstance(strict, bool):
        raise InputError(f"{where}: strict = {strict!r}: expected true or false")
    for name, c in comps.items():
        if c.ntf is not None and name != receiver:
            raise InputError(f"{where}: component {name!r}: ntf belongs to the receiver ({receiver!r}): noise transfer "
                             "functions run from the receiver's interfaces to its targets")
    targets = raw.get("targets")
    if targets is not None:
        if not (isinstance(targets, list) and targets):
            raise InputError(f"{where}: targets = {targets!r}: expected a non-empty array of target names")
        select_targets(comps, receiver, targets, where)
    return SystemSpec(str(raw.get("name", os.path.basename(path)[:-5])), path, freqs, comps, conns, loads, receiver,
                      strict)


def _frequencies(fr, where: str) -> np.ndarray:
    """``[frequencies]``: start, stop, step [Hz] → the lines."""
    if not isinstance(fr, dict):
        raise InputError(f"{where}: [frequencies]: expected a table with start, stop, step [Hz]")
    check_keys(fr, schema.FREQUENCIES, f"{where}: [frequencies]")
    missing = [k for k in ("start", "stop", "step") if k not in fr]
    if missing:
        raise InputError(f"{where}: [frequencies] needs numbers start, stop, step (Hz); missing {missing}")
    f0, f1, df = (number(fr[k], f"{where}: [frequencies] {k}") for k in ("start", "stop", "step"))

    return frequency_grid(f0, f1, df, f"{where}: [frequencies]")


def _component(name, c, base: str, freqs, where: str) -> ComponentSpec:
    """``[components.NAME]``: exactly one of model, fmu, file; parameters; placement; a pin; the receiver's NTFs."""
    check_name(name, "component", where)
    w = f"{where}: component {name!r}"
    if not isinstance(c, dict):
        raise InputError(f"{w}: must be a table")
    check_keys(c, schema.COMPONENT, w)
    given = [k for k in ("model", "fmu", "file") if k in c]
    if len(given) != 1:
        raise InputError(f"{w}: give exactly one of model (built-in), fmu or file")
    if not isinstance(c[given[0]], str):
        raise InputError(f"{w}: {given[0]} = {c[given[0]]!r}: expected a "
                         + ("model name" if given[0] == "model" else "path (a string)"))
    if not isinstance(c.get("parameters", {}), dict):
        raise InputError(f"{w}: parameters = {c['parameters']!r}: expected a table {{name = value, …}}")
    if "model" in c and c["model"] not in BUILTIN:
        near = difflib.get_close_matches(c["model"], list(BUILTIN), n=1)
        raise InputError(f"{w}: unknown model {c['model']!r}" + (f" (did you mean {near[0]!r}?)" if near else "")
                         + f"; built-in models are {', '.join(BUILTIN)}")
    spec = ComponentSpec(name, kind=c.get("model"),
                         fmu=os.path.join(base, c["fmu"]) if "fmu" in c else None,
                         file=os.path.join(base, c["file"]) if "file" in c else None,
                         parameters=dict(c.get("parameters", {})))
    for p in (spec.fmu, spec.file):
        if p is not None and not os.path.isfile(p):
            raise InputError(f"{w}: {p} not found")
    if "sha256" in c and spec.kind is not None:  # pins the FMU --fmus brings for it (code that runs)
        if not (isinstance(c["sha256"], str) and re.fullmatch(r"[0-9a-fA-F]{64}", c["sha256"])):
            raise InputError(f"{w}: sha256 = {c['sha256']!r}: expected 64 hexadecimal digits")
        spec.sha256 = c["sha256"]
    elif "sha256" in c:
        _check_pin(c["sha256"], spec.fmu or spec.file, w)
    spec.ntf = _ntf(name, c, base, freqs, w)
    pl = c.get("placement", {})
    if not isinstance(pl, dict):
        raise InputError(f"{w}: placement must be {{position = [x, y, z], angles_deg = [ax, ay, az]}}")
    check_keys(pl, schema.PLACEMENT, f"{w}: placement")
    pos = _vec3(pl.get("position", [0, 0, 0]), f"{w} placement.position")
    ang = _vec3(pl.get("angles_deg", [0, 0, 0]), f"{w} placement.angles_deg")
    check_angles(ang, f"{w} placement")
    spec.placement = Placement(pos, ang)
    return spec


def _ntf(name, c: dict, base: str, freqs, w: str):
    """A component's ``ntf``: ``"model"`` (its acoustic model) or a table file, with the UFF58 node maps."""
    if c.get("ntf") == "model":
        kind = c.get("model")
        if kind not in BUILTIN or not isinstance(BUILTIN[kind], HasAcousticModel):
            models = [k for k, m in BUILTIN.items() if isinstance(m, HasAcousticModel)]
            raise InputError(f"{w}: ntf = \"model\" needs a built-in model with an acoustic model "
                             f"({', '.join(models)}); {kind or 'this component'!r} has none: give an NTF table "
                             "(ntf = \"FILE\")")
        if "ntf_interface_nodes" in c or "ntf_target_nodes" in c:
            raise InputError(f"{w}: ntf_interface_nodes/ntf_target_nodes belong to a UFF58 ntf table")
        if freqs.min() <= 0:  # every route (run, sweeps, export-ssp) loads the file first: before any build
            raise InputError(f"{w}: ntf = \"model\" needs frequencies > 0 Hz (a free body's NTF has no static "
                             "limit); start the [frequencies] above 0")
        try:
            params = dict(c.get("parameters", {}))
            return ModelNTF(BUILTIN[kind].ntf_targets(params, name), kind, params)
        except InputError as exc:
            raise InputError(f"{w}: ntf = \"model\": {exc}") from None
    if "ntf" in c:
        from components.formats.ntf import read_ntf

        if not isinstance(c["ntf"], str):
            raise InputError(f"{w}: ntf = {c['ntf']!r}: expected a path (a string) to an NTF table or \"model\"")
        maps = [c.get(k) for k in ("ntf_interface_nodes", "ntf_target_nodes")]
        for k, v in zip(("ntf_interface_nodes", "ntf_target_nodes"), maps):
            if v is not None and not isinstance(v, dict):
                raise InputError(f"{w}: {k} = {v!r}: expected a table {{name = UFF node, …}}")
        try:
            return read_ntf(os.path.join(base, c["ntf"]), *maps)
        except InputError as exc:
            raise InputError(f"{w}: ntf: {exc}") from None
    if "ntf_interface_nodes" in c or "ntf_target_nodes" in c:
        raise InputError(f"{w}: ntf_interface_nodes/ntf_target_nodes belong to a UFF58 ntf table")
    return None


def _connections(pairs, comps: dict, where: str) -> list[tuple[str, str]]:
    """``connections``: [["comp.interface", "comp.interface"], …]."""
    conns = []
    for k, pair in enumerate(pairs):
        if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(e, str) for e in pair)):
            raise InputError(f"{where}: connection {k + 1} must be [\"comp.interface\", \"comp.interface\"], got {pair!r}")
        for end in pair:
            comp = end.split(".", 1)[0]
            if "." not in end or comp not in comps:
                raise InputError(f"{where}: connection {pair[0]} ↔ {pair[1]}: unknown component in {end!r} "
                                 f"(components: {', '.join(comps)})")
        conns.append((pair[0], pair[1]))
    if not conns:
        raise InputError(f"{where}: no connections")
    return conns


def _load(k: int, ld, comps: dict, base: str, where: str) -> LoadSpec:
    """One ``[[loads]]`` entry: name, component, case; scale, brake operating point, spectrum."""
    if not (isinstance(ld, dict) and {"name", "component", "case"} <= set(ld)):
        raise InputError(f"{where}: load {k + 1} needs name, component and case")
    check_name(ld["name"], "load", where)
    w = f"{where}: load {ld['name']!r}"
    for key in ("component", "case", "spectrum"):
        if key in ld and not isinstance(ld[key], str):
            raise InputError(f"{w}: {key} = {ld[key]!r}: expected a string")
    check_keys(ld, schema.LOAD, w)
    if ld["component"] not in comps:
        raise InputError(f"{w}: unknown component {ld['component']!r}")
    scale = number(ld.get("scale", 1.0), f"{w}: scale")
    if scale == 0:
        raise InputError(f"{w}: scale = 0 makes the load vanish (no response, no power to share): remove the load or "
                         "give it a scale")
    if "brake" in ld:
        from components.brake import source_amplitude_scale

        b = ld["brake"]
        if not isinstance(b, dict):
            raise InputError(f"{w}: brake = {{{', '.join(schema.BRAKE)}}}")
        check_keys(b, schema.BRAKE, f"{w}: brake")
        for key, value in b.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise InputError(f"{w}: brake.{key} = {value!r}: expected a number")
        try:
            scale *= source_amplitude_scale(**b)
        except InputError as exc:
            raise InputError(f"{w}: {exc}") from None
    spectrum = None
    if "spectrum" in ld:
        from components.formats.spectra import read_spectra

        try:
            fs, amp = read_spectra(os.path.join(base, ld["spectrum"]), ["amplitude"])
        except InputError as exc:
            raise InputError(f"{w}: {exc}") from None
        spectrum = (fs, amp["amplitude"])
    return LoadSpec(str(ld["name"]), ld["component"], str(ld["case"]), float(scale), spectrum)


def select_targets(comps: dict, receiver: str, targets: list, where: str) -> None:
    """Restrict the receiver's NTFs to ``targets`` (the system file's ``targets``, ``uci run --targets``):
    valid names, none twice, each one the receiver's — from all of its NTFs (a table's or its model's), so
    ``--targets`` may name one the system file's ``targets`` left out."""

    for t in targets:
        check_name(t, "target", where)
    try:
        unique_targets(targets)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None
    if comps[receiver].ntf is None:
        raise InputError(f"{where}: targets need the receiver's noise transfer functions (ntf = \"FILE\" or "
                         f"\"model\" in [components.{receiver}])")
    try:
        comps[receiver].ntf = comps[receiver].ntf.select(targets)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None


def _from_ssp(path) -> SystemSpec:
    """The system stored in an SSP archive (its FMUs, their bound parameters, placements, pairs, loads)."""

    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file")
    s = read_system(path)

    freqs = frequency_grid(*s["frequencies"], f"{path}: frequencies")
    comps = {}
    for name, (fmu, params) in s["components"].items():
        check_name(name, "component", path)
        pos, ang = s["placements"].get(name, ([0.0] * 3, [0.0] * 3))
        where = f"{path}: component {name!r} placement"  # the checks of the TOML route
        pos, ang = _vec3(pos, f"{where}.position"), _vec3(ang, f"{where}.angles_deg")
        check_angles(ang, where)
        comps[name] = ComponentSpec(name, fmu=fmu, parameters=params, placement=Placement(pos, ang))
    for name in s["placements"]:
        if name not in comps:
            raise InputError(f"{path}: a placement of {name!r}, which is not a component of the archive")
    for n, _, _, scale, spectrum in s["loads"]:
        if not np.isfinite(scale) or (spectrum is not None and not np.all(np.isfinite(spectrum[1]))):
            raise InputError(f"{path}: load {n!r}: its scale and spectrum must be finite numbers")
    loads = [LoadSpec(check_name(n, "load", path), c, case, scale, spectrum)
             for n, c, case, scale, spectrum in s["loads"]]
    for ld in loads:
        if ld.component not in comps:
            raise InputError(f"{path}: load {ld.name!r}: unknown component {ld.component!r}")
    if s["receiver"] not in comps:
        raise InputError(f"{path}: receiver {s['receiver']!r} is not a component of the archive")
    source = None
    if s.get("ntf"):
        from components.formats.ntf import read_ntf

        rec = comps[s["receiver"]]
        rec.ntf = read_ntf(s["ntf"])
        if s.get("ntf_from_model"):
            if rec.parameters:
                raise InputError(f"{path}: receiver {rec.name!r}: its NTF table was tabulated from its acoustic model "
                                 f"at export, but the archive binds parameter(s) {sorted(rec.parameters)} of it: the "
                                 "table would not follow them; export the archive again from the system file")
            source = ModelNTF(list(rec.ntf.targets))
    return SystemSpec(s["name"] or os.path.basename(path)[:-4], path, freqs, comps, s["connections"], loads,
                      s["receiver"], ntf_source=source)


def check_inputs(system=None, sha256=None, fmus=None, fmus_manifest=None) -> None:
    """The command line's pins, checked before a command starts: ``--sha256`` on its system file or archive,
    ``--fmus-manifest`` on its FMU folder."""
    if sha256 is not None:
        if system is None:
            raise InputError("--sha256: pins the system file or archive; give the system too")
        path = system if str(system).lower().endswith(".ssp") and os.path.isfile(system) else resolve(system)
        _check_pin(sha256, path, f"--sha256 on {system}")
    if fmus_manifest is not None:
        if fmus is None:
            raise InputError("--fmus-manifest: pins the FMUs of an --fmus folder; give --fmus DIR too")
        if not os.path.isdir(fmus):
            raise InputError(f"--fmus {fmus}: no such folder")
        _check_fmu_folder(fmus, fmus_manifest)
