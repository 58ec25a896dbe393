"""Artifacts for other tools: component FMUs of shipped parts or of a system's built-in components,
and an SSP archive of them."""
from __future__ import annotations

import os
import tempfile

from components.errors import InputError
from components.formats import read_component
from components.parts.cross_structure import connections
from fmus.ssp import export_ssp

from .io import all_or_nothing, final_path, prepare_output_folder
from .pins import write_manifest
from .registry import BUILTIN, make_builtin_recorded, model_ntf, prebuild, shipped_parts
from .results import run_system
from .studies.orientation import run_study
from .system import load_system


@all_or_nothing
def build_fmus(names=None, out: str = ".", quick: bool = False, progress: bool = True, native: bool = False) -> list[str]:
    """``uci build [NAME ...]``: FMUs of shipped parts (default: all of :func:`shipped_parts`); ``native``:
    the C kind."""
    parts = shipped_parts(quick)
    selected = list(names or parts)
    unknown = [n for n in selected if n not in parts]
    if unknown:
        raise InputError(f"unknown component(s) {unknown}; the package ships {list(parts)} "
                         "(or use --system suspension)")
    prepare_output_folder(out)
    return _build(out, [(*parts[n], n) for n in selected], native, progress, "build")


def _build(out: str, parts, native: bool, progress: bool, desc: str) -> list[str]:
    """An FMU per built-in part [(kind, parameters, name)] in ``out`` and its SHA256SUMS: the missing parts
    reduced side by side while a fresh machine's FMU binaries compile, then the FMUs one by one."""
    from tqdm import tqdm

    from fmus.build import build_fmu, compile_ahead

    lines = []
    with compile_ahead(native):
        prebuild(parts, progress)
        for kind, params, name in tqdm(parts, desc=desc, unit="FMU", disable=not progress):
            comp, record = make_builtin_recorded(kind, params, name)
            lines.append(f"wrote {build_fmu(comp, out, name, native=native, build=record)}")
    lines.append(f"wrote {write_manifest(out, keep_from=final_path(out))}")
    return lines


@all_or_nothing
def build_system_fmus(system: str, names=None, out: str = ".", progress: bool = True, native: bool = False) -> list[str]:
    """``uci build --system S``: one FMU per built-in component instance of a system (bushing1.fmu, …)."""
    spec = load_system(system)
    unknown = set(names or []) - set(spec.components)
    if unknown:
        raise InputError(f"system {spec.name!r} has no component(s) {sorted(unknown)} ({', '.join(spec.components)})")
    selected = [n for n, c in spec.components.items() if c.kind is not None and (not names or n in names)]
    if not selected:
        others = ", ".join(f"{n} ({'FMU' if c.fmu else 'file'})" for n, c in spec.components.items()
                           if not names or n in names)
        raise InputError(f"system {spec.name!r}: no built-in component to build an FMU of ({others} are FMUs or "
                         "files already; uci export-ssp turns component files into FMUs)")
    prepare_output_folder(out)
    return _build(out, [(spec.components[n].kind, spec.components[n].parameters, n) for n in selected], native,
                  progress, f"build {spec.name}")


def export_ssp_file(system: str, out: str, quick: bool = False, progress: bool = True, native: bool = False) -> list[str]:
    """``uci export-ssp SYSTEM --out FILE.ssp``: a system file (or shipped system) with its components as FMUs
    — built-in kinds built now, FMUs copied, component files turned into FMUs — and its pairing, placements,
    receiver and loads in the archive (:mod:`fmus.ssp`); ``test-structure``: the seven substructures."""

    from fmus.build import build_fmu

    if not str(out).endswith(".ssp"):
        raise InputError(f"--out {out}: an SSP archive's name ends in .ssp")
    if os.path.isdir(out):
        raise InputError(f"--out {out}: is a folder; give the archive's file name")
    prepare_output_folder(os.path.dirname(os.path.abspath(out)))  # a folder we cannot write fails before any work
    with tempfile.TemporaryDirectory(prefix="uci_ssp_") as tmp:
        if system == "test-structure":
            names = [n for n, (kind, _) in shipped_parts(quick).items() if kind == "cross_structure"]
            build_fmus(names, tmp, quick=quick, progress=progress, native=native)
            export_ssp({n: os.path.join(tmp, f"{n}.fmu") for n in names}, connections(), out, name=system,
                       step_hz=1.0)
            return [f"wrote {out}"]
        spec = load_system(system)
        fmus, params, built = {}, {}, {}
        from .system import ModelNTF

        ntf_from_model = isinstance(spec.components[spec.receiver].ntf, ModelNTF)
        from tqdm import tqdm

        for name, c in tqdm(spec.components.items(), desc=f"export {spec.name}", unit="FMU", disable=not progress):
            if c.fmu is not None:
                fmus[name], params[name] = c.fmu, dict(c.parameters)
                continue
            # the FMU keeps the part's defaults; the tunables the file sets travel in the archive's
            # parameter set (what a partner's tool changes), the build parameters in the FMU itself
            record = None
            if c.kind is not None:
                known = BUILTIN[c.kind].PARAMETERS if c.kind in BUILTIN else c.parameters  # (unknown: refused below)
                build = {k: v for k, v in c.parameters.items() if k in known}
                comp, record = make_builtin_recorded(c.kind, build, name)
                params[name] = {k: v for k, v in c.parameters.items() if k not in build}
            else:
                comp = read_component(c.file, name)
                params[name] = dict(c.parameters)
            comp.name = name
            unknown = sorted(set(params[name]) - set(comp.tunable_parameters()))
            if unknown:
                raise InputError(f"component {name!r}: unknown parameter(s) {unknown}; its tunables are "
                                 f"{', '.join(comp.tunable_parameters()) or 'none'}")
            fmus[name] = str(build_fmu(comp, tmp, name, native=native, build=record))
            if params[name]:
                comp.set_parameters(params[name])  # as the system has it (its model NTF, below)
            built[name] = comp
        model_ntf(spec, built)  # a receiver's own acoustic model travels as its table on the system's lines
        f = spec.frequencies
        frequencies = (f[0], f[-1], f[1] - f[0] if len(f) > 1 else 1.0)
        ntf = spec.components[spec.receiver].ntf
        if ntf is not None:  # the receiver's targets travel with the archive
            from components.formats.ntf import write_ntf

            write_ntf(ntf, os.path.join(tmp, "ntf.h5"))
        export_ssp(fmus, spec.connections, out, name=spec.name, parameters=params, start_hz=f[0], stop_hz=f[-1],
                   system={"receiver": spec.receiver, "frequencies": frequencies,
                           "placements": {n: (c.placement.position, c.placement.angles_deg)
                                          for n, c in spec.components.items()},
                           "loads": [(ld.name, ld.component, ld.case, ld.scale, ld.spectrum) for ld in spec.loads],
                           "ntf": os.path.join(tmp, "ntf.h5") if ntf is not None else None,
                           "ntf_from_model": ntf_from_model})
    return [f"wrote {out} ({len(fmus)} FMUs; uci run {out} runs it)"]


@all_or_nothing
def main_job(out: str, progress: bool = True) -> list[str]:
    """``uci main``: build the suspension's FMUs, run the system through them, then the orientation study."""

    fmus = os.path.join(out, "fmus")
    lines = build_system_fmus("suspension", None, fmus, progress)
    lines += run_system("suspension", os.path.join(out, "suspension"), fmus, progress)
    lines += run_study("suspension", os.path.join(out, "orientation"), fmus, None, None, 20, progress)
    return lines
