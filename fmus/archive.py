"""FMU and SSP archives as untrusted input: what may be extracted, and how much.

An archive from a partner runs code (an FMU's binary) and is unpacked to disk, so before a byte is
written every entry is checked: its name relative and inside the archive (no absolute path, drive letter or
``..``), no symbolic links, at most :data:`MAX_ENTRIES` entries, at most ``UCI_MAX_EXTRACT_MB`` (default
:data:`DEFAULT_MAX_MB`) MiB uncompressed in all, and no entry above 16 MiB compressed more than
:data:`MAX_RATIO` : 1 (a "zip bomb": a few MB expanding to GiB; real FMU data — float matrices, binaries —
compress 1–10 : 1). The declared sizes are what zipfile extracts at most (it stops at an entry's declared
size and checks its CRC), so the limits hold for what is written.
"""
from __future__ import annotations

import os
import shutil
import stat
import tempfile
import zipfile

from components.errors import InputError

MAX_ENTRIES = 10_000
DEFAULT_MAX_MB = 2048
MAX_RATIO = 100
_LARGE = 16 << 20


def max_bytes() -> int:
    """The uncompressed size an archive may have (``UCI_MAX_EXTRACT_MB`` MiB, default 2048)."""
    text = os.environ.get("UCI_MAX_EXTRACT_MB", "")
    if not text:
        return DEFAULT_MAX_MB << 20
    try:
        mb = float(text)
    except ValueError:
        mb = -1.0
    if not (mb > 0 and mb < 1 << 30):
        raise InputError(f"UCI_MAX_EXTRACT_MB = {text!r}: expected a size in MiB > 0")
    return int(mb * (1 << 20))


def member_name(name: str, where: str, what: str = "entry") -> str:
    """``name`` as a path inside an archive, or an InputError naming it: relative, '/'-separated, no
    empty, '.' or '..' component, no drive letter, no backslash."""
    bad = (not isinstance(name, str) or not name or name.startswith("/") or "\\" in name or "\0" in name
           or (len(name) > 1 and name[1] == ":") or any(p in ("", ".", "..") for p in name.rstrip("/").split("/")))
    if bad:
        raise InputError(f"{where}: {what} {name!r} is not a path inside the archive (relative, no '..', no "
                         "absolute or drive path): refused")
    return name


def check_archive(z: zipfile.ZipFile, where: str) -> list[zipfile.ZipInfo]:
    """The entries of an open archive after the checks of the module docstring (InputError otherwise)."""
    infos = z.infolist()
    if len(infos) > MAX_ENTRIES:
        raise InputError(f"{where}: {len(infos)} entries, more than the {MAX_ENTRIES} an archive may hold: refused")
    limit, total = max_bytes(), 0
    for info in infos:
        member_name(info.filename, where)
        if stat.S_ISLNK(info.external_attr >> 16):
            raise InputError(f"{where}: entry {info.filename!r} is a symbolic link: refused")
        total += info.file_size
        if info.file_size > _LARGE and info.file_size > MAX_RATIO * max(info.compress_size, 1):
            raise InputError(f"{where}: entry {info.filename!r} expands {info.compress_size} bytes to "
                             f"{info.file_size} (more than {MAX_RATIO}:1): refused as a decompression bomb")
    if total > limit:
        raise InputError(f"{where}: {total / (1 << 20):.0f} MiB uncompressed, more than the "
                         f"{limit / (1 << 20):.0f} MiB allowed (raise UCI_MAX_EXTRACT_MB to accept it): refused")
    return infos


def safe_extract(path, target) -> list[str]:
    """Extract the archive ``path`` into ``target`` after :func:`check_archive`; the member names."""
    root = os.path.realpath(target)
    try:
        with zipfile.ZipFile(path) as z:
            infos = check_archive(z, os.fspath(path))
            for info in infos:
                dest = os.path.realpath(os.path.join(root, info.filename))
                if not (dest == root or dest.startswith(root + os.sep)):
                    raise InputError(f"{path}: zip entry {info.filename!r} escapes the extraction folder")
            z.extractall(root)
    except (zipfile.BadZipFile, zipfile.LargeZipFile, NotImplementedError, EOFError) as exc:
        raise InputError(f"{path}: not a readable zip archive ({exc})") from None
    return [i.filename for i in infos]


SCRATCH_PREFIXES = ("uci_fmu_", "uci_ssp_")  # the kinds of scratch_folder


def remove_dead_folders(base, prefixes, sep: str) -> list[str]:
    """Remove the folders in ``base`` named ``<prefix><pid><sep>…`` (a prefix of ``prefixes``) whose process no
    longer runs (``kill -9``, a crash); returns their paths. Another naming, or another user's process, is
    left alone: not ours to judge."""

    try:
        names = os.listdir(base)
    except OSError:
        names = []
    removed = []
    for name in sorted(names):
        ours = next((p for p in prefixes if name.startswith(p)), None)
        if ours is None:
            continue
        try:
            pid = int(name[len(ours):].split(sep, 1)[0])
            os.kill(pid, 0)
        except ProcessLookupError:
            shutil.rmtree(os.path.join(base, name), ignore_errors=True)
            removed.append(os.path.join(base, name))
        except (ValueError, PermissionError, OverflowError):
            pass
    return removed


def remove_dead_scratch() -> list[str]:
    """Remove the temporary folders ``uci_fmu_<pid>_…``/``uci_ssp_<pid>_…`` whose process no longer runs."""

    return remove_dead_folders(tempfile.gettempdir(), SCRATCH_PREFIXES, "_")


def scratch_folder(kind: str) -> str:
    """A new temporary folder ``uci_<kind>_<pid>_…`` for an unpacked FMU or archive, after removing those a
    killed process left (``kill -9``, a crash: its pid in the name no longer runs) — so crashed runs do not
    fill TMPDIR (3 MB per FMU and run)."""

    remove_dead_scratch()
    return tempfile.mkdtemp(prefix=f"uci_{kind}_{os.getpid()}_")
