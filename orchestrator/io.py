"""Result files and user ranges: output folders, CSV and PNG written atomically
(:func:`components.formats.atomic_path`: a temporary sibling renamed into place, so an interrupted or
failed run never leaves a partial file behind), a command's outputs published all together
(:func:`all_or_nothing`), and the one grid rule of every START:STOP:STEP input."""
from __future__ import annotations

import csv
import functools
import inspect
import math
import os
import shutil
import signal
import tempfile
import threading
import warnings

import numpy as np

from components.budget import memory_limit_bytes  # noqa: F401  (re-exported: the studies' budget)
from components.errors import InputError, UCIError
from components.formats.atomic import atomic_path, current_umask  # noqa: F401  (atomic_path: re-exported)
from fmus.archive import remove_dead_folders, remove_dead_scratch


def prepare_output_folder(path) -> str:
    """Create the output folder up front, so a bad ``--out`` fails before any computation."""

    path = os.fspath(path)
    if os.path.exists(path) and not os.path.isdir(path):
        raise InputError(f"output folder {path!r} is a file, not a folder")
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create output folder {path!r}: {exc.strerror}") from None
    if not os.access(path, os.W_OK):
        raise InputError(f"output folder {path!r} is not writable")
    return path


#: name prefix of the staging folder a command writes into inside its ``--out``
STAGE_PREFIX = ".uci-partial-"


def final_path(path) -> str:
    """Where ``path`` ends up once every staging folder around it is published: the path with its
    staging components removed. Checkpoints are written there directly, so an interrupt keeps them."""
    parts = os.path.normpath(os.fspath(path)).split(os.sep)
    return os.sep.join(p for p in parts if not p.startswith(STAGE_PREFIX)) or os.sep


def _publish(stage: str, out: str) -> None:
    """Move everything in ``stage`` into ``out`` (renames on one file system), replacing older results."""
    for name in sorted(os.listdir(stage)):
        src, dst = os.path.join(stage, name), os.path.join(out, name)
        if os.path.isdir(src) and not os.path.islink(src):
            if os.path.isdir(dst) and not os.path.islink(dst):
                _publish(src, dst)
                continue
            if os.path.lexists(dst):
                os.remove(dst)
        elif os.path.isdir(dst) and not os.path.islink(dst):
            shutil.rmtree(dst)
        os.replace(src, dst)


def _publish_uninterrupted(stage: str, out: str) -> None:
    """:func:`_publish` with Ctrl-C held back until every file is in place (main thread, POSIX): an
    interrupt arriving while the files move lands after the last one."""

    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "pthread_sigmask"):
        _publish(stage, out)
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        _publish(stage, out)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _remove_stale_stages(out: str) -> list[str]:
    """Staging folders left by a process that was killed (``kill -9``, power loss): the name carries
    the writer's pid; a folder whose process is gone is removed. Returns their paths."""

    return remove_dead_folders(out, (STAGE_PREFIX,), "-")


def clean(folders=()) -> list[str]:
    """``uci clean [DIR ...]``: remove what killed runs left — unpacked FMUs and archives in the temporary
    folder, and staging folders ``.uci-partial-*`` in each output folder ``DIR`` — when the process that
    made them no longer runs. Nothing of a running command is touched."""

    for d in folders:
        if not os.path.isdir(d):
            raise InputError(f"{d}: no such folder")
    removed = remove_dead_scratch()
    for d in folders:
        removed += _remove_stale_stages(d)
    return [f"removed {p}" for p in removed] + [f"{len(removed)} folder(s) left by stopped runs removed"]


def all_or_nothing(func):
    """Decorator for a command's engine function with an ``out`` folder argument: the function writes
    into a staging folder ``out/.uci-partial-*`` and everything is moved into ``out`` only when it
    returns. A failure or an interrupt (Ctrl-C) removes the staging folder, so ``out`` keeps exactly
    what it held before (and an ``out`` this call created is removed again when it is left empty);
    checkpoints written to :func:`final_path` survive. A staging folder left by a killed process is
    removed by the next command writing to the same ``out``. The returned report lines name ``out``,
    not the staging folder.

    Examples
    --------
    >>> @all_or_nothing
    ... def study(n, out):
    ...     write_csv(f"{out}/table.csv", ["k"], [[k] for k in range(n)])
    ...     return [f"wrote {out}/table.csv"]
    """
    sig = inspect.signature(func)

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        bound = sig.bind(*args, **kwargs)
        bound.apply_defaults()
        if not bound.arguments.get("out"):
            return func(*bound.args, **bound.kwargs)
        out = os.fspath(bound.arguments["out"])
        created = not os.path.isdir(out)
        prepare_output_folder(out)
        _remove_stale_stages(out)
        stage = tempfile.mkdtemp(prefix=f"{STAGE_PREFIX}{os.getpid()}-", dir=out)
        os.chmod(stage, 0o777 & ~current_umask())
        bound.arguments["out"] = stage
        done = False
        try:
            with warnings.catch_warnings(record=True) as caught:  # re-issued below, naming out, not the stage
                lines = list(func(*bound.args, **bound.kwargs))
            for w in caught:
                warnings.warn_explicit(str(w.message).replace(stage, out), w.category, w.filename, w.lineno)
            _publish_uninterrupted(stage, out)
            done = True
        except UCIError as exc:
            if stage in str(exc):
                exc.args = (str(exc).replace(stage, out),) + exc.args[1:]
            raise
        except OSError as exc:  # a full or read-only disk: named by the file's final place, not the stage's
            if isinstance(exc.filename, str) and stage in exc.filename:
                exc.filename = exc.filename.replace(stage, out)
            raise
        finally:
            shutil.rmtree(stage, ignore_errors=True)
            if created and not done:
                try:
                    os.rmdir(out)
                except OSError:
                    pass  # not empty: it holds checkpoints (or someone else's files)
        return [str(line).replace(stage, out) for line in lines]

    return wrapper


def write_csv(path, header: list[str], rows) -> None:
    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            w.writerows(rows)


def write_block(fh, prefix: str, block) -> None:
    """The rows of ``block`` (n, m) as CSV lines, each after the fixed text ``prefix`` (comma-terminated),
    every number as ``%.10g``: numpy.savetxt's text, formatted as one string per block (3× faster for the
    studies' long-form tables)."""
    block = np.asarray(block, float)
    if block.size:
        line = prefix.replace("%", "%%") + ",".join(["%.10g"] * block.shape[1]) + "\n"
        fh.write((line * block.shape[0]) % tuple(block.ravel()))


def save_figure(fig, path) -> None:
    """A study's PNG at 130 dpi, zlib level 1: PIL's default level 6 made an eight-panel figure of 480
    curves 7 % smaller (1.36 MB instead of 1.45 MB) for 0.2 s more per file."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=130, format="png", pil_kwargs={"compress_level": 1})


def linear_range(start: float, stop: float, step: float, what: str, limit: int = 200_000):
    """start, start + step, … up to ``stop`` inclusive: the one grid rule of every range the CLI and the
    system files accept (sweeps, frequencies, pressures, speeds)."""

    if not (all(math.isfinite(float(x)) for x in (start, stop, step)) and step != 0 and (stop - start) / step >= 0):
        raise InputError(f"{what}: start {start:g}, stop {stop:g}, step {step:g}: the step must be non-zero and lead "
                         "from start to stop")
    n = int(np.floor((stop - start) / step + 1e-9)) + 1
    if n > limit:
        raise InputError(f"{what}: {n} values requested; at most {limit}")
    return start + step * np.arange(n)


def parse_range(text: str, what: str, limit: int = 200_000):
    """``START:STOP:STEP`` → :func:`linear_range`."""

    try:
        start, stop, step = (float(x) for x in str(text).split(":"))
    except ValueError:
        raise InputError(f"{what} {text!r}: expected START:STOP:STEP") from None
    return linear_range(start, stop, step, f"{what} {text!r}", limit)


def frequency_grid(fmin: float, fmax: float, df: float, what: str = "frequencies"):
    """Frequencies [Hz] fmin … fmax in steps df > 0, fmin ≥ 0."""

    if not (fmin >= 0 and df > 0):
        raise InputError(f"{what}: need fmin ≥ 0 and a step > 0 (got fmin {fmin:g}, step {df:g})")
    return linear_range(fmin, fmax, df, what)


def check_point_budget(n_points: int, spec, n_params: int, what: str) -> None:
    """Refuse, before any sample or point is made, a study whose points and their results (power per path,
    line and load, targets' pressure) would not fit in :func:`memory_limit_bytes` — e.g. ``--samples
    100000000000`` (745 GiB of samples alone)."""

    n_f, n_loads = len(spec.frequencies), max(len(spec.loads), 1)
    n_targets = len(getattr(spec.components[spec.receiver].ntf, "targets", []) or []) if spec.receiver else 0
    per_point = (8 * n_params + 500 + 8 * n_f * n_loads * (3 + 2 * len(spec.components))
                 + 16 * n_f * n_loads * n_targets)
    need, limit = float(n_points) * per_point, memory_limit_bytes()
    if need > limit:
        raise InputError(f"{what}: {n_points:.4g} points need about {need / 2**30:.3g} GiB for their values and "
                         f"results, more than the {limit / 2**30:.3g} GiB a study may use (half this machine's "
                         "memory; UCI_MAX_MEMORY_GB sets it): give fewer points")
