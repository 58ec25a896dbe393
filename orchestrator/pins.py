"""Pins on everything that runs code or defines a result: a system file or SSP archive (``--sha256``), and the
FMUs of an ``--fmus`` folder (a ``SHA256SUMS`` manifest, the format of coreutils' ``sha256sum``, checked with
``sha256sum -c`` as well as here).

``uci build`` writes ``SHA256SUMS`` beside the FMUs it builds. A folder that carries one is checked as a whole
before any FMU in it is opened: every ``*.fmu`` there must be listed and match (a copy cut short, an FMU
swapped or added is refused). A manifest in the folder guards against accidents; against a party who can
write to the folder, keep a copy elsewhere and give it with ``--fmus-manifest FILE``, and pin the system file
or archive with ``--sha256``.
"""
from __future__ import annotations

import os
import re

from components.errors import InputError
from components.formats.atomic import file_sha256

#: the manifest's file name in an FMU folder
MANIFEST = "SHA256SUMS"
_MAX_MANIFEST_BYTES = 1 << 20
_LINE = re.compile(r"([0-9a-fA-F]{64}) [ *]([^/\\\0]+)")


def check_pin(expected, path, where) -> None:
    """``sha256 = "…"`` or ``--sha256 …``: the file at ``path`` must have exactly this SHA-256 (an FMU's code
    runs when it is loaded: pinning it refuses a swapped or tampered file)."""
    if path is None:
        raise InputError(f"{where}: sha256 pins an fmu or file; a built-in model has none")
    if not (isinstance(expected, str) and re.fullmatch(r"[0-9a-fA-F]{64}", expected)):
        raise InputError(f"{where}: sha256 = {expected!r}: expected 64 hexadecimal digits")
    got = file_sha256(path)
    if got != expected.lower():
        raise InputError(f"{where}: {path} has SHA-256 {got}, not the pinned {expected.lower()}: "
                         "refusing a file that is not the one pinned")


def read_manifest(path) -> dict[str, str]:
    """``{file name: sha256}`` of a ``sha256sum`` manifest; a damaged one is refused by line."""
    try:
        if os.path.getsize(path) > _MAX_MANIFEST_BYTES:
            raise InputError(f"{path}: more than {_MAX_MANIFEST_BYTES} bytes: not a manifest of FMUs")
        with open(path, "rb") as fh:
            text = fh.read().decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{path}: not UTF-8 text: not a SHA256SUMS manifest") from None
    except FileNotFoundError:
        raise InputError(f"{path}: no such manifest") from None
    entries: dict[str, str] = {}
    for k, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        m = _LINE.fullmatch(line.rstrip("\r"))
        if m is None or m.group(2) in (".", ".."):
            raise InputError(f"{path}: line {k}: expected '<64 hex digits>  <file name>' (sha256sum's format), "
                             f"got {line[:80]!r}")
        name = m.group(2)
        if name in entries and entries[name] != m.group(1).lower():
            raise InputError(f"{path}: line {k}: {name} listed twice with different digests")
        entries[name] = m.group(1).lower()
    return entries


def write_manifest(folder, keep_from=None) -> str:
    """Write ``folder/SHA256SUMS`` listing every ``*.fmu`` in ``folder``, after the entries of
    ``keep_from/SHA256SUMS`` for FMUs not in ``folder`` — a build into a folder that already holds FMUs adds to
    its manifest (a folder from before manifests has its FMUs recorded as found)."""
    entries = {}
    old = os.path.join(keep_from, MANIFEST) if keep_from else None
    if old and os.path.isfile(old):
        entries.update(read_manifest(old))
    elif keep_from and os.path.isdir(keep_from):  # FMUs from before manifests: recorded as found
        entries.update({n: file_sha256(os.path.join(keep_from, n)) for n in os.listdir(keep_from)
                        if n.endswith(".fmu") and os.path.isfile(os.path.join(keep_from, n))})
    for name in sorted(os.listdir(folder)):
        if name.endswith(".fmu"):
            entries[name] = file_sha256(os.path.join(folder, name))
    path = os.path.join(folder, MANIFEST)
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.writelines(f"{digest}  {name}\n" for name, digest in sorted(entries.items()))
    return path


def check_fmu_folder(folder, manifest=None) -> None:
    """Every ``*.fmu`` in ``folder`` listed in ``manifest`` (default ``folder/SHA256SUMS``; none there: no
    check) with its digest. Refuses by file name."""
    explicit = manifest is not None
    manifest = manifest if explicit else os.path.join(folder, MANIFEST)
    if not explicit and not os.path.isfile(manifest):
        return
    entries = read_manifest(manifest)
    where = f"--fmus {folder}" + (f" (--fmus-manifest {manifest})" if explicit else f" ({MANIFEST})")
    for name in sorted(os.listdir(folder)):
        if not name.endswith(".fmu"):
            continue
        if name not in entries:
            raise InputError(f"{where}: {name} is not in the manifest: refusing an FMU nobody listed")
        got = file_sha256(os.path.join(folder, name))
        if got != entries[name]:
            raise InputError(f"{where}: {name} has SHA-256 {got}, not the listed {entries[name]}: refusing a "
                             "changed FMU (rebuild the folder with uci build, or restore the file)")

