"""Component FMUs opened with fmpy, presenting the same contract as an in-process component.

The fast path: value references and a ctypes buffer are prepared once; a frequency line is one
``fmi2SetReal`` and one ``fmi2GetReal`` of all D and T outputs (the slave's vectorised getter).

Our FMUs (either kind) can be instantiated any number of times in one process. A pythonfmu FMU built by
another tool carries pythonfmu's own export library, which cannot: for those the loader refuses a second
instance, or a second FMU with the same slave module name, with a message instead of letting the
process crash later; so does any FMU that declares ``canBeInstantiatedOnlyOncePerProcess``.
"""
from __future__ import annotations

import atexit
import ctypes
import os
import shutil
import warnings

import numpy as np

from components import checks as model_checks
from components.contract import Interface, check_load_case
from components.errors import InputError, UCIWarning
from components.values import integer, number

from . import variables as V
from .archive import safe_extract, scratch_folder

_EXTRACTED: dict = {}  # (path, mtime, size) -> [folder, open instances]
_ONCE: set = set()  # FMU files that may be instantiated once per process and were
_MODULES: dict = {}  # pythonfmu module name -> FMU file that brought it into this process (foreign FMUs)


def _extracted(path: str):
    """The extraction folder of an FMU file (shared by its open instances, removed with the last one)."""
    key = (os.path.realpath(path), os.path.getmtime(path), os.path.getsize(path))
    entry = _EXTRACTED.get(key)
    if entry is None or not os.path.isdir(entry[0]):
        target = scratch_folder("fmu")
        try:
            safe_extract(path, target)  # paths confined, sizes bounded (fmus.archive)
        except BaseException:
            shutil.rmtree(target, ignore_errors=True)
            raise
        entry = _EXTRACTED[key] = [target, 0]
    entry[1] += 1
    return key, entry[0]


def _release(key) -> None:
    entry = _EXTRACTED.get(key)
    if entry is not None:
        entry[1] -= 1
        if entry[1] <= 0:
            shutil.rmtree(entry[0], ignore_errors=True)
            del _EXTRACTED[key]


@atexit.register
def _cleanup():
    for folder, _ in list(_EXTRACTED.values()):
        shutil.rmtree(folder, ignore_errors=True)


class FMUComponent:
    """A component FMU (built by ``fmus.build``, or a partner's following the same variables)."""

    def __init__(self, path, instance_name: str | None = None, checks: str = "warn"):
        from fmpy import read_model_description

        self.path = os.fspath(path)
        if not os.path.isfile(self.path):
            raise InputError(f"{self.path}: FMU not found")
        try:
            md = read_model_description(self.path)
        except Exception as exc:  # noqa: BLE001  (fmpy raises several types)
            raise InputError(f"{self.path}: not a readable FMU: {exc}") from None
        if md.coSimulation is None:
            raise InputError(f"{self.path}: not a co-simulation FMU")
        self.vars = {v.name: v for v in md.modelVariables}
        self.name = md.modelName
        need = [V.FREQUENCY, V.FREQUENCY_ECHO, V.N_INTERFACES]
        missing = [v for v in need if v not in self.vars]
        if missing:
            raise InputError(f"{self.path}: missing contract variable(s) {missing}")
        self._key, self._dir = _extracted(self.path)
        try:
            self._instantiate(md, instance_name)
            self._open_rest(checks)
        except BaseException:
            self.close()
            raise

    def _instantiate(self, md, instance_name):
        from fmpy.fmi2 import FMU2Slave

        key = os.path.realpath(self.path)
        ours = (md.generationTool or "").startswith("uci-nvh")
        once = bool(md.coSimulation.canBeInstantiatedOnlyOncePerProcess)
        module_file = os.path.join(self._dir, "resources", "slavemodule.txt")
        if not ours and os.path.exists(module_file):  # pythonfmu's own export library: not reusable
            once = True
            with open(module_file) as fh:
                module = fh.read().strip()
            other = _MODULES.setdefault(module, key)
            if other != key:
                raise InputError(f"{self.path}: its Python module {module!r} is already loaded from {other}; two "
                                 "pythonfmu FMUs with one module name cannot load in one process with pythonfmu's "
                                 "own export library — rebuild one of them under another component name")
        if once and key in _ONCE:
            raise InputError(f"{self.path}: this FMU was already instantiated in this process and can be "
                             "instantiated once per process only (it says so, or it carries pythonfmu's own export "
                             "library); load it in another process, or rebuild it with uci build")
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self._dir,
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=instance_name or self.name)
        try:
            self.fmu.instantiate()
        except Exception as exc:  # noqa: BLE001  (fmpy raises a bare Exception)
            self.fmu = None
            raise InputError(f"{self.path}: the FMU failed to instantiate ({exc}); its log may say why") from None
        if once:
            _ONCE.add(key)

    def _open_rest(self, checks):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        tif = self.vars.get(V.TIME_IS_FREQUENCY)
        if tif is not None and tif.type == "Boolean":  # the loader sets the frequency of each line itself
            self.fmu.setBoolean([tif.valueReference], [False])
        self.fmu.exitInitializationMode()
        n_if = self.fmu.getInteger([self.vars[V.N_INTERFACES].valueReference])[0]
        meta = [name for k in range(n_if) for name in V.interface_metadata_names(k)]
        missing = [v for v in meta if v not in self.vars]
        if missing:
            raise InputError(f"{self.path}: missing contract variable(s) {missing[:3]}"
                             f"{' …' if len(missing) > 3 else ''} for n_interfaces = {n_if}")
        self.interfaces = []
        for k in range(n_if):
            name = self._get_string(V.interface_name(k))
            ref = self._get_reals([V.interface_ref(k, c) for c in range(3)])
            axes = self._get_reals([V.interface_axes(k, r, c) for r in range(3) for c in range(3)])
            self.interfaces.append(Interface(name, ref, axes.reshape(3, 3), "uci", 6 * k, 6))
        loads: list[str] = []
        if V.N_LOADS in self.vars and V.LOAD_CASE in self.vars:
            n_loads = self.fmu.getInteger([self.vars[V.N_LOADS].valueReference])[0]
            loads = [self._get_string(V.load_name(k)) for k in range(n_loads)]
        self.load_cases = tuple(loads)
        self._load = loads[0] if loads else None
        n = self.n_dofs
        names = V.outputs(n)
        missing = [v for v in names if v not in self.vars]
        if missing:
            raise InputError(f"{self.path}: {len(missing)} contract output(s) missing or of wrong dimension, "
                             f"first {missing[0]!r} (expected {n}×{n} D for {n_if} interface(s))")
        vr = np.array([self.vars[v].valueReference for v in names], dtype=np.uint32)
        self._vr = (ctypes.c_uint32 * len(vr))(*vr)
        self._vr_f = (ctypes.c_uint32 * 1)(self.vars[V.FREQUENCY].valueReference)
        self._f = (ctypes.c_double * 1)()
        # the per-line fast path calls the binary's fmi2SetReal / fmi2GetReal directly (fmpy's wrappers check
        # and log each call in Python: most of the time of a line), pointers passed as plain addresses, and
        # without releasing the GIL (once a pythonfmu FMU's interpreter thread exists, every release costs a
        # thread switch: 30 µs a line measured; a pythonfmu binary takes the GIL itself, re-entrantly)
        proto = ctypes.PYFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p)
        self._raw_set = proto(ctypes.cast(self.fmu.dll.fmi2SetReal, ctypes.c_void_p).value)
        self._raw_get = proto(ctypes.cast(self.fmu.dll.fmi2GetReal, ctypes.c_void_p).value)
        self.valid_hz = (self._get_reals([V.FREQUENCY_MIN, V.FREQUENCY_MAX]).tolist()
                         if V.FREQUENCY_MAX in self.vars else [0.0, float("inf")])
        if checks not in ("warn", "error", "off"):
            raise ValueError(f"checks={checks!r}: expected 'warn', 'error' or 'off'")
        if checks != "off":
            self._check(checks)

    @property
    def n_dofs(self) -> int:
        return 6 * len(self.interfaces)

    @property
    def valid_range_hz(self) -> tuple[float, float]:
        """The frequency range [Hz] the FMU declares its D valid in (frequency_min/max; else all)."""
        return float(self.valid_hz[0]), float(self.valid_hz[1])

    def reference_stiffness(self) -> np.ndarray:
        return np.zeros(self.n_dofs)  # an FMU tells D only

    def _check(self, mode):
        """Reciprocity and passivity of D at a few lines (10, 100, 1000 Hz, moved into the range the FMU
        declares, so a table FMU from 20 to 400 Hz is checked at 20, 100 and 400 Hz): a warning (default) or
        an error."""

        lo, hi = self.valid_range_hz
        lines = np.unique(np.clip([10.0, 100.0, 1000.0], lo, hi))
        D, _ = self.dynamic_stiffness(lines)
        for res in (model_checks.reciprocity(D, tol=1e-6), model_checks.passivity(D, tol=1e-6)):
            if not res.passed:
                msg = f"FMU {self.path}: {res.name} check failed: {res.detail} ({res.value:.3g})"
                if mode == "error":
                    raise InputError(msg)
                warnings.warn(msg, UCIWarning, stacklevel=3)

    def _get_reals(self, names) -> np.ndarray:
        return np.array(self.fmu.getReal([self.vars[n].valueReference for n in names]))

    def _get_string(self, name) -> str:
        v = self.fmu.getString([self.vars[name].valueReference])[0]
        return v.decode() if isinstance(v, bytes) else v

    def tunable_parameters(self) -> dict[str, float]:
        """The FMU's tunable Real parameters and their current values."""
        names = [v.name for v in self.vars.values() if v.causality == "parameter"
                 and v.variability == "tunable" and v.type == "Real"]
        return dict(zip(names, self._get_reals(names).tolist())) if names else {}

    def set_parameters(self, values: dict) -> None:
        """Set tunable parameters (e.g. ``loss_scale``, a bushing's ``rubber.G0``); a value the
        component refuses is an error naming the FMU and the parameter. The FMU takes them one at a time and
        checks each state, so a value refused only in combination with another's old value (G0 above the
        old G∞) is tried again after the others."""
        for name, value in values.items():
            v = self.vars.get(name)
            if v is None or v.causality != "parameter" or v.variability != "tunable":
                tun = sorted(self.tunable_parameters())
                raise InputError(f"FMU {self.path}: {name!r} is not a tunable parameter (tunable: {tun})")
            if v.type == "Real":
                number(value, f"FMU {self.path}: parameter {name}")
            elif v.type == "Integer":
                integer(value, f"FMU {self.path}: parameter {name}")
        pending = list(values.items())
        while pending:
            refused = [(name, value, why) for name, value in pending
                       if (why := self._set_one(name, value)) is not None]
            if len(refused) == len(pending):
                name, value, why = refused[0]
                raise InputError(f"FMU {self.path}: parameter {name} = {value!r} was refused{why}")
            pending = [(name, value) for name, value, _ in refused]

    def prepare_variants(self, f_hz=None) -> None:
        """Many rubbers on the same lines follow (a sweep of a bushing's rubber): a bushing FMU's
        ``rubber_variants`` on — per-line spectra instead of a solve per line, equal to it to ~1e-12. Other
        FMUs: nothing. :meth:`end_variants` switches it off."""
        self._variants(True)

    def end_variants(self) -> None:
        self._variants(False)

    def _variants(self, on: bool) -> None:
        v = self.vars.get(V.RUBBER_VARIANTS)
        if v is not None and v.type == "Boolean" and v.causality == "parameter":
            self.fmu.setBoolean([v.valueReference], [on])

    def _set_one(self, name: str, value) -> str | None:
        """Set one tunable parameter; None if the FMU took it, else why not (": reason" or " (it is …)")."""
        v = self.vars[name]
        try:
            self.fmu.setReal([v.valueReference], [float(value)])
            now = self.fmu.getReal([v.valueReference])[0]
        except Exception as exc:  # noqa: BLE001  (fmpy raises FMICallException)
            raise InputError(f"FMU {self.path}: setting {name} = {value!r} failed ({exc})") from None
        if now == float(value):
            return None
        why = self._get_string(V.STATUS) if V.STATUS in self.vars else ""  # our FMUs keep the last valid value
        return f": {why}" if why else f" (it is {now!r})"

    def dynamic_stiffness(self, f_hz, load=None):
        """D (n_f, 6n, 6n) and T (n_f, 6n) from the FMU, one setReal/getReal per line. T belongs to the
        internal load case ``load`` (selected through ``load_case``; None: T = 0)."""
        check_load_case(self, load)
        f_hz = np.atleast_1d(np.asarray(f_hz, float))
        if load is not None and load != self._load:
            self.fmu.setInteger([self.vars[V.LOAD_CASE].valueReference], [self.load_cases.index(load) + 1])
            self._load = load
        n = self.n_dofs
        nvr = len(self._vr)
        out = np.empty((len(f_hz), nvr))
        c, vr_f, vr, fbuf = self.fmu.component, ctypes.addressof(self._vr_f), ctypes.addressof(self._vr), self._f
        fptr, base, stride = ctypes.addressof(fbuf), out.ctypes.data, 8 * nvr
        set_real, get_real = self._raw_set, self._raw_get
        for k, f in enumerate(f_hz.tolist()):
            fbuf[0] = f
            if set_real(c, vr_f, 1, fptr) > 1 or get_real(c, vr, nvr, base + k * stride) > 1:
                why = self._get_string(V.STATUS) if V.STATUS in self.vars else ""
                raise InputError(f"FMU {self.path}: fmi2SetReal/fmi2GetReal failed at {f:g} Hz"
                                 + (f" ({why})" if why else ""))
        bad = ~np.isfinite(out).all(axis=1)
        if bad.any():
            f = f_hz[np.argmax(bad)]
            fbuf[0] = f
            set_real(c, vr_f, 1, fptr)
            get_real(c, vr, nvr, base)  # this line once more, for its status message
            why = self._get_string(V.STATUS) if V.STATUS in self.vars else ""
            raise InputError(f"FMU {self.path}: non-finite outputs at {f:g} Hz" + (f" ({why})" if why else ""))
        wrong = out[:, -1] != f_hz
        if wrong.any():
            k = int(np.argmax(wrong))
            raise InputError(f"FMU {self.path}: frequency_echo {out[k, -1]:g} ≠ frequency {f_hz[k]:g} Hz")
        D = out[:, : n * n].reshape(-1, n, n) + 1j * out[:, n * n: 2 * n * n].reshape(-1, n, n)
        T = out[:, 2 * n * n: 2 * n * n + n] + 1j * out[:, 2 * n * n + n: 2 * n * n + 2 * n]
        if load is None:
            T[:] = 0.0
        return D, T

    def close(self):
        if getattr(self, "fmu", None) is not None:
            try:
                try:
                    self.fmu.terminate()
                except Exception:  # noqa: BLE001  (not initialised: free it all the same)
                    pass
                self.fmu.freeInstance()
            finally:
                self.fmu = None
        if getattr(self, "_key", None) is not None:
            _release(self._key)
            self._key = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
