"""Disk cache of reduced built-in parts, keyed on their parameters and on the source they depend on.

A part whose module says ``CACHED = True`` is deterministic in its parameters: its reduced form is kept in
``UCI_CACHE`` (default ``~/.cache/uci-nvh``; ``UCI_CACHE=off`` disables). The key hashes the kind, the
parameters and the source text of every project module the part imports, directly or not (its FE, mesh,
reduction and solver code), and of the component-file form it is stored in, so a change to any of them
never serves a stale reduction.
"""
from __future__ import annotations

import ast
import functools
import hashlib
import importlib.util
import json
import os
import tempfile

from components.errors import InputError
from components.formats import load_component, save_component

PACKAGES = ("components",)
FILE_FORM = "components.formats.component_file"  # how a cached part is written and read back


def cache_dir() -> str | None:
    d = os.environ.get("UCI_CACHE", os.path.join(os.path.expanduser("~"), ".cache", "uci-nvh"))
    return None if d.lower() == "off" else d


def import_statements(path: str, module: str, is_package: bool) -> list[tuple[str, list[str]]]:
    """Every import in the source file ``path`` of ``module`` (lazy ones too), as (absolute name, [names
    it imports from there]): ``import a.b`` → ("a.b", []), ``from ..x import y`` → ("pkg.x", ["pkg.x.y"]).
    Parsed once per file version (path, size, modification time) in a process."""
    st = os.stat(path)
    return _import_statements(path, st.st_size, st.st_mtime_ns, module, is_package)


@functools.lru_cache(maxsize=1024)
def _import_statements(path: str, size: int, mtime_ns: int, module: str, is_package: bool):
    with open(path, "rb") as fh:
        tree = ast.parse(fh.read(), path)
    package = module if is_package else module.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, []) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1] + ([base] if base else []))
            out.append((base, [f"{base}.{a.name}" for a in node.names]))
    return out


def source_files(module: str) -> list[str]:
    """The source files of ``module`` and of every project module it imports, transitively (sorted)."""
    seen, todo, files = set(), [module], {}
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):  # ``from module import name``: a name, not a module
            continue
        if spec is None or not spec.origin or not spec.origin.endswith(".py"):
            continue
        files[name] = spec.origin
        for base, names in import_statements(spec.origin, name, spec.submodule_search_locations is not None):
            todo.extend(m for m in [base, *names] if m.split(".")[0] in PACKAGES)
        parent = name.rpartition(".")[0]
        if parent:
            todo.append(parent)  # a package's __init__ runs on import
    return sorted(files.values())


def key(kind: str, module: str, params: dict) -> str:
    h = hashlib.sha256(json.dumps([kind, params], sort_keys=True, default=str).encode())
    for path in sorted(set(source_files(module)) | set(source_files(FILE_FORM))):
        with open(path, "rb") as fh:
            h.update(fh.read())
    return h.hexdigest()[:16]


def entry(kind: str, module, params: dict) -> str | None:
    """The cache file of a part of ``kind`` with these (complete) build parameters; None: no cache."""
    d = cache_dir()
    return None if d is None else os.path.join(d, f"{kind}-{key(kind, module.__name__, params)}.npz")


def cached(kind: str, module, params: dict, build):
    """``build()`` or its earlier result for the same kind, parameters and sources."""
    path = entry(kind, module, params)
    if path is None:
        return build()
    d = os.path.dirname(path)
    if os.path.exists(path):
        try:
            return load_component(path)
        except InputError:
            pass
    comp = build()
    try:
        os.makedirs(d, exist_ok=True)
        return publish(comp, path)
    except OSError:
        return comp


def publish(comp, path: str):
    """Write ``comp`` to the cache entry ``path`` unless another process got there first, and return the
    entry's content: the first writer of a key wins and every process then uses its copy. (Two processes that
    reduce the same part at once can differ in the last digits — a worker's BLAS runs on one thread — and a
    run must not mix one process's copy with the other's.)"""
    fd, tmp = tempfile.mkstemp(prefix=os.path.basename(path) + ".", suffix=".new", dir=os.path.dirname(path))
    os.close(fd)  # unique per process and thread
    save_component(comp, tmp)
    try:
        os.link(tmp, path)  # atomic, and fails where the entry exists
    except FileExistsError:
        try:
            return load_component(path)
        except InputError:  # a damaged entry: replace it by ours
            os.replace(tmp, path)
            return comp
    except OSError:  # a file system without hard links: last writer wins
        os.replace(tmp, path)
        return comp
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return comp
