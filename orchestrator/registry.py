"""Components by name: built-in kinds (:data:`components.parts.BUILTIN`), component FMUs and files.

:func:`make_component` turns a system file's component entry into a
:class:`components.contract.Component`; a built-in kind whose module says ``CACHED`` is kept in the disk
cache (:mod:`orchestrator.cache`). :func:`shipped_parts` names the parts ``uci build`` makes by default.
"""
from __future__ import annotations

import json
import os

from components.contract import outputs_of
from components.errors import InputError
from components.formats import read_component
from components.parts import BUILTIN
from components.parts.base import take
from components.parts.cross_structure import PARTS as TEST_STRUCTURE_PARTS
from fmus.model_description import build_record

from .cache import cached, entry
from .pool import run_jobs, workers_for
from .system import ModelNTF, load_system


def make_builtin(kind: str, parameters: dict, name: str):
    """A built-in component of ``kind`` named ``name`` (from the disk cache where its module allows).

    Parameters the kind's module lists (``PARAMETERS``) build it; any other is a tunable parameter of the
    component (``loss_scale``, a bushing's ``rubber.G0`` …), set afterwards."""
    return make_builtin_recorded(kind, parameters, name)[0]


def prebuild(parts, progress: bool = True) -> None:
    """Reduce the cached built-in parts among ``parts`` [(kind, parameters, name)] that the disk cache lacks
    side by side, one process per core, so that the builds that follow load them from the cache (a cold
    ``uci build --system suspension``: the arm on one core, the bushing and the body on the other, 36.8 s
    against 61.9 s one after the other; each worker's MKL on one thread). Parts with the same build
    parameters are reduced once. Fewer than two missing parts, or no cache: nothing (they are built where
    they are asked for). A part whose build fails here is left to that later build, which reports it."""
    todo = {}
    for kind, parameters, name in parts:
        module = BUILTIN.get(kind)
        if module is None or not module.CACHED:
            continue
        build = {k: v for k, v in parameters.items() if k in module.PARAMETERS}
        try:
            path = entry(kind, module, take(build, module.PARAMETERS, f"component {name!r}"))
        except InputError:
            continue
        if path is not None and not os.path.exists(path):
            todo.setdefault(path, (kind, build, name))
    if workers_for(len(todo)) >= 2:  # a failed part is built (and reported) again where it is asked for
        run_jobs(_prebuild_one, list(todo.values()), "reducing parts", progress, errors="keep")


def _prebuild_one(kind: str, build: dict, name: str) -> None:
    make_builtin_recorded(kind, build, name)


def make_builtin_recorded(kind: str, parameters: dict, name: str):
    """(:func:`make_builtin`'s component, its build record): ``{"model", "build"`` (every build parameter,
    defaults filled in), ``"tunables"`` (the tunables' values before ``parameters`` set any)``}`` — what an
    FMU of it must match (:func:`fmu_parameters`)."""
    if kind not in BUILTIN:
        raise InputError(f"component {name!r}: unknown model {kind!r}; built-in models are {', '.join(BUILTIN)}")
    module = BUILTIN[kind]
    build = {k: v for k, v in parameters.items() if k in module.PARAMETERS}
    tune = {k: v for k, v in parameters.items() if k not in module.PARAMETERS}
    try:
        full = take(build, module.PARAMETERS, f"component {name!r}")
        if module.CACHED:
            comp = cached(kind, module, full, lambda: module.make(full, name))
        else:
            comp = module.make(build, name)
    except InputError as exc:  # every message names the component it is about
        if repr(name) in str(exc):
            raise
        raise InputError(f"component {name!r} ({kind}): {exc}") from None
    comp.name = name
    record = {"model": kind, "build": _plain(full), "tunables": dict(comp.tunable_parameters())}
    if tune:
        unknown = sorted(set(tune) - set(comp.tunable_parameters()))
        if unknown:
            raise InputError(f"component {name!r}: unknown parameter(s) {unknown}; {kind} takes "
                             f"{', '.join(module.PARAMETERS)} and the tunables {', '.join(comp.tunable_parameters())}")
        comp.set_parameters(tune)
    return comp, record


def _plain(values: dict) -> dict:
    """Build parameters as JSON values (tuples as lists), so that a record read back compares equal."""

    return json.loads(json.dumps(values, default=repr))


def fmu_parameters(spec, fmu_path: str, where: str) -> dict:
    """The FMU parameters that make ``fmu_path`` — built by ``uci build --system`` from a built-in
    component — the component ``spec`` (a system file's entry) describes now: every tunable at the file's
    value, or its default where the file gives none. A build parameter the FMU cannot take (geometry, mesh,
    rubber model …) that differs from the one it was built with, another model, or an FMU without a build
    record is refused, naming the component and parameter."""

    name = spec.name
    try:
        rec = build_record(fmu_path)
    except (OSError, KeyError, ValueError, SyntaxError) as exc:
        raise InputError(f"{where}: {fmu_path}: cannot read its build record ({exc})") from None
    rebuild = "rebuild the FMUs from this system file (uci build --system SYSTEM --out DIR)"
    if rec is None:
        raise InputError(f"{where}: {fmu_path} does not say which parameters it was built from (not built by "
                         f"uci build --system, or by an earlier version): component {name!r} cannot be checked "
                         f"against the system file; {rebuild}")
    if rec.get("model") != spec.kind:
        raise InputError(f"{where}: component {name!r} is model {spec.kind!r} in the system file, but {fmu_path} was "
                         f"built from model {rec.get('model')!r}; {rebuild}")
    module = BUILTIN[spec.kind]
    full = _plain(take({k: v for k, v in spec.parameters.items() if k in module.PARAMETERS}, module.PARAMETERS,
                       f"component {name!r}"))
    built = rec.get("build", {})
    tunables = dict(rec.get("tunables", {}))
    for k in module.PARAMETERS:
        if full.get(k) != built.get(k):
            via = [t for t in tunables if t.startswith(f"{k}.")]
            raise InputError(f"{where}: component {name!r}: parameter {k} = {full.get(k)!r} in the system file, but "
                             f"{fmu_path} was built with {k} = {built.get(k)!r}, which an FMU cannot change; "
                             + (f"give its values as the tunables {', '.join(via)} instead, or " if via else "")
                             + rebuild)
    given = {k: v for k, v in spec.parameters.items() if k not in module.PARAMETERS}
    unknown = sorted(set(given) - set(tunables))
    if unknown:
        raise InputError(f"{where}: component {name!r}: unknown parameter(s) {unknown}; {spec.kind} takes "
                         f"{', '.join(module.PARAMETERS)} and the tunables {', '.join(tunables) or 'none'}")
    return {**tunables, **given}


def make_component(spec):
    """The component of a system file's entry (:class:`orchestrator.system.ComponentSpec`)."""
    if spec.kind is not None:
        return make_builtin(spec.kind, spec.parameters, spec.name)
    if spec.fmu is not None:
        from fmus.workers import RemoteFMU

        return RemoteFMU(spec.fmu, spec.parameters, name=spec.name)

    comp = read_component(spec.file, f"component {spec.name!r}")
    comp.name = spec.name
    if spec.parameters:
        comp.set_parameters(spec.parameters)
    return comp


def model_ntf(spec, components: dict) -> None:
    """Tabulate a receiver's ``ntf = "model"`` on the system's lines from its built-in acoustic model (the
    receiver itself, or — when it runs as an FMU — the same built-in part from the cache)."""

    c = spec.components[spec.receiver]
    if not isinstance(c.ntf, ModelNTF):
        return
    module = BUILTIN[c.ntf.kind]
    comp = components.get(spec.receiver)
    if not outputs_of(comp):
        comp = make_builtin(c.ntf.kind, c.ntf.parameters, spec.receiver)
    ntf = module.noise_transfer_functions(comp, c.ntf.parameters, spec.frequencies, spec.receiver)
    c.ntf = ntf.select(c.ntf.targets) if c.ntf.targets else ntf


def shipped_parts(quick: bool = False) -> dict[str, tuple[str, dict]]:
    """{name: (kind, parameters)} of the parts ``uci build`` makes without names: the seven substructures of
    the test structure, the suspension's link arm, bushing and car body, and the rim and tyre of
    ``rim_suspension`` (``quick``: coarse meshes)."""

    suspension, rims = load_system("suspension").components, load_system("rim_suspension").components
    parts = {p: ("cross_structure", {"part": p, **({"mesh_size": 0.02} if quick else {})}) for p in TEST_STRUCTURE_PARTS}
    coarse = {"arm": {"mesh_size": 0.02}, "bushing": {"n_radial": 3},
              "car": {"mesh_size": [0.17, 0.1, 0.03], "freq_limit": 500.0},  # the floor-panel body, its cabin
              "rim": {"n_theta": 16, "mesh_size": 0.04}, "tyre": {}}
    for name, spec in (("arm", suspension["arm"]), ("bushing", suspension["bushing1"]), ("car", suspension["car"]),
                       ("rim", rims["rim"]), ("tyre", rims["tyre"])):
        params = dict(spec.parameters)
        if spec.kind == "link_arm":
            params.pop("knuckle", None)
        parts[name] = (spec.kind, {**params, **(coarse[name] if quick else {})})
    return parts
