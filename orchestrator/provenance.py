"""What produced an output folder: the command, the package versions and the SHA-256 of every input file and
FMU — written as ``provenance.json`` by the commands that read a system, and shown by ``uci report``."""
from __future__ import annotations

import hashlib
import json
import os
import platform
import sys
import tomllib
from importlib import metadata

from components.formats.atomic import atomic_path

FILE = "provenance.json"
PACKAGES = ("uci-nvh", "numpy", "scipy", "scikit-fem", "fmpy", "pythonfmu", "matplotlib", "h5py", "plotly")
_COMMAND: list[str] | None = None  # set by the command line before a command runs


def set_command(argv: list[str]) -> None:
    """The command line of this process's command (``uci`` and its arguments), for the record."""
    global _COMMAND
    _COMMAND = list(argv)


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for p in PACKAGES:
        try:
            out[p] = metadata.version(p)
        except metadata.PackageNotFoundError:
            out[p] = "not installed"
    return out


def sha256(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def system_inputs(spec) -> list[str]:
    """The files a loaded system reads: the system file (or archive), every file a TOML system file names
    (component files, FMUs, NTF tables, spectra; relative to its folder) and the components' files and FMUs."""
    paths = [spec.path]
    if str(spec.path).endswith(".toml"):
        base = os.path.dirname(os.path.abspath(spec.path))

        def walk(x):
            if isinstance(x, dict):
                for v in x.values():
                    yield from walk(v)
            elif isinstance(x, list):
                for v in x:
                    yield from walk(v)
            elif isinstance(x, str) and x and len(x) < 4096:
                yield os.path.join(base, x)

        try:
            with open(spec.path, "rb") as fh:
                paths += list(walk(tomllib.load(fh)))
        except (OSError, ValueError):
            pass
    for c in spec.components.values():
        paths += [p for p in (c.file, c.fmu) if isinstance(p, str)]
    return [os.path.abspath(p) for p in dict.fromkeys(paths) if p and os.path.isfile(p)]


def write(out: str, inputs) -> str:
    """``out/provenance.json``: the command, the versions, and {path: SHA-256} of ``inputs``."""
    record = {"command": _COMMAND or [os.path.basename(sys.argv[0]), *sys.argv[1:]], "versions": versions(),
              "inputs": {os.path.abspath(p): sha256(p) for p in inputs}}
    with atomic_path(os.path.join(out, FILE)) as tmp, open(tmp, "w") as fh:
        json.dump(record, fh, indent=1)
    return FILE
