"""Each component FMU in its own worker process (like ecos' proxyfmu).

pythonfmu 0.7 FMUs can be instantiated once per process and may crash the interpreter at teardown
(docs/component-contract.md), so the orchestrator never loads one in its own process: a
:class:`RemoteFMU` starts a spawned worker that opens the FMU with :class:`~fmus.loader.FMUComponent`,
answers requests over a pipe and leaves with ``os._exit``. It is a :class:`components.contract.Component`
like any other, and :func:`fetch_all` asks several workers at once so their frequency sweeps run in
parallel.
"""
from __future__ import annotations

import multiprocessing as mp
import os
import signal
import sys
import threading
import time

import numpy as np

from components.contract import Interface, check_load_case
from components.errors import InputError
from fmus.loader import _cleanup


def one_blas_thread() -> None:
    """Limit this worker process's BLAS/OpenMP to one thread: its pool already puts one process on each
    core, and each process's BLAS threads spinning for the same cores made a 2-core Monte Carlo 1.7× slower.
    The environment variables it sets also reach the processes it spawns (an FMU's worker)."""
    from threadpoolctl import threadpool_limits

    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):  # libraries loaded later
        os.environ[var] = "1"
    threadpool_limits(1)  # and those loaded already


def die_with_parent(parent_pid: int) -> None:
    """Make this worker process end when ``parent_pid`` does, however the parent ends (``kill -9``
    included): Linux's parent-death signal where there is one, and everywhere a watchdog thread that
    polls the parent's pid once a second. Ctrl-C is ignored here: the parent stops its workers (one
    message, no traceback per worker)."""

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:  # the parent died before we got here
        os._exit(1)

    def watch():
        while True:
            time.sleep(1.0)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="die-with-parent", daemon=True).start()


def _serve(path: str, parameters: dict, conn, parent_pid: int | None = None) -> None:  # pragma: no cover
    if parent_pid is not None:
        die_with_parent(parent_pid)
    try:
        from components.errors import complex_discard_is_an_error
        from fmus.loader import FMUComponent

        complex_discard_is_an_error()

        comp = FMUComponent(path, checks="off")  # the system checks every line of its D (model.System._check)
        if parameters:
            comp.set_parameters(parameters)
        conn.send(("ok", (comp.name, [(i.name, i.ref_point, i.axes) for i in comp.interfaces], comp.load_cases,
                          comp.tunable_parameters(), comp.valid_range_hz)))
    except Exception as exc:  # noqa: BLE001
        conn.send(("error", str(exc)))
        conn.close()
        _exit()
    while True:
        try:
            op, arg = conn.recv()
        except EOFError:
            break
        try:
            if op == "D":
                f, load = arg
                conn.send(("ok", comp.dynamic_stiffness(f, load)))
            elif op == "set":
                comp.set_parameters(arg)
                conn.send(("ok", comp.tunable_parameters()))
            elif op == "variants":
                if arg:
                    comp.prepare_variants()
                else:
                    comp.end_variants()
                conn.send(("ok", None))
            elif op == "close":
                conn.send(("ok", None))
                break
        except Exception as exc:  # noqa: BLE001
            conn.send(("error", str(exc)))
    conn.close()
    _exit()


def _exit() -> None:  # pragma: no cover  (runs in the worker)
    """Leave the worker without interpreter teardown (a loaded pythonfmu FMU crashes it), but first remove
    the FMU's extraction folder, which atexit would otherwise have removed."""

    _cleanup()
    os._exit(0)


class RemoteFMU:
    """A component FMU hosted in a worker process."""

    def __init__(self, path, parameters: dict | None = None, name: str | None = None):
        self.path = os.fspath(path)
        if not os.path.isfile(self.path):
            raise InputError(f"{self.path}: FMU not found")
        self._start(dict(parameters or {}))
        fmu_name, interfaces, self.load_cases, self._tunable, self.valid_range_hz = self._reply()
        self.name = name or fmu_name
        self.interfaces = [Interface(n, r, a, "uci", 6 * k, 6) for k, (n, r, a) in enumerate(interfaces)]

    @property
    def n_dofs(self) -> int:
        return 6 * len(self.interfaces)

    def reference_stiffness(self) -> np.ndarray:
        return np.zeros(self.n_dofs)  # an FMU tells D only

    def _start(self, parameters):
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(self.path, parameters, child, os.getpid()), daemon=True)
        self._proc.start()
        child.close()

    def _ensure(self):
        if self._proc is None:  # a copy made by pickling: start its worker on first use
            self._start(dict(self._tunable))
            self._reply()

    def __getstate__(self):  # another process gets the metadata; its worker starts only if needed
        state = {k: v for k, v in self.__dict__.items() if k not in ("_conn", "_proc")}
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._conn = self._proc = None

    def _reply(self):
        try:
            status, payload = self._conn.recv()
        except EOFError:
            self._proc.join(timeout=5)
            raise InputError(f"FMU {self.path}: its worker process died (exit code {self._proc.exitcode})") from None
        if status == "error":
            raise InputError(payload if self.path in payload else f"FMU {self.path}: {payload}")
        return payload

    def request(self, f_hz, load=None) -> None:
        check_load_case(self, load)
        self._ensure()
        self._conn.send(("D", (np.atleast_1d(np.asarray(f_hz, float)), load)))

    def result(self):
        return self._reply()

    def dynamic_stiffness(self, f_hz, load=None):
        self.request(f_hz, load)
        return self.result()

    def tunable_parameters(self) -> dict:
        return dict(self._tunable)

    def set_parameters(self, values: dict) -> None:
        self._ensure()
        self._conn.send(("set", dict(values)))
        self._tunable = self._reply()

    def prepare_variants(self, f_hz=None) -> None:
        """:meth:`fmus.loader.FMUComponent.prepare_variants` in the worker."""
        self._ensure()
        self._conn.send(("variants", True))
        self._reply()

    def end_variants(self) -> None:
        if self._proc is not None:
            self._conn.send(("variants", False))
            self._reply()

    def close(self) -> None:
        if self._proc is None:
            return
        if self._proc.is_alive():
            try:
                self._conn.send(("close", None))
                self._reply()
            except (OSError, InputError, EOFError):
                pass
            self._proc.join(timeout=10)
        if self._proc.is_alive():
            self._proc.kill()

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001
            pass


def fetch_all(requests: dict) -> dict:
    """{key: (component, f_hz, load)} → {key: (D, T)}, RemoteFMU sweeps running concurrently."""
    out = {}
    remote = [(k, c, f, ld) for k, (c, f, ld) in requests.items() if isinstance(c, RemoteFMU)]
    for _, c, f, ld in remote:
        c.request(f, ld)
    for k, (c, f, ld) in requests.items():
        if not isinstance(c, RemoteFMU):
            out[k] = c.dynamic_stiffness(f, ld)
    for k, c, _, _ in remote:
        out[k] = c.result()
    return out
