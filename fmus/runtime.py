"""What a pythonfmu component FMU runs: its resource file, the component's state and the slave.

This file travels inside every pythonfmu FMU (as ``uci_fmu_runtime_<version>.py``, beside a copy of
:mod:`components.evaluation` and of pythonfmu's Python side), so a host with Python, numpy and an FMI
importer runs the FMU — no install of this project, no scipy. It imports nothing of the project but the
evaluation kernels (the line marked ``bundled`` is rewritten when the FMU is built).

The resource file (``component.res``, little-endian; the native C code reads the same file)::

    b"UCIRES01", uint64 count, then per record (each starting at a multiple of 8 bytes):
    char name[32] (NUL-padded), uint32 type (1 float64, 2 int64, 3 UTF-8 text), uint32 ndim,
    uint64 shape[4] (unused dimensions 1), uint64 nbytes, data, zero padding to a multiple of 8 bytes
"""
import json
import os
import struct

import numpy as np
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from components import evaluation  # bundled: replaced by the FMU's own copy of the kernels

MAGIC = b"UCIRES01"
RESOURCE = "component.res"
F64, I64, TEXT = 1, 2, 3
_HEAD = struct.Struct("<32sII4QQ")
REDUCED_ARRAYS = ("S_bb", "Se_bb", "W_bb", "Se_bi", "W_bi", "omega2", "Se_ii")
SPECTRA_KEPT = 4096  # a bushing's per-line spectra in rubber_variants mode (~5.5 kB each), then kept anew
BUSHING_MATRICES = ("qq_dev", "qq_mass", "qq_vol", "qu_dev", "qu_mass", "qu_vol", "uu_dev", "uu_mass", "uu_vol")


# -- the resource file ---------------------------------------------------------------------------------------

def write_resource(path, records: dict) -> None:
    """``records``: {name: str (text) | int array | float array}, names ≤ 31 ASCII characters."""
    out = [MAGIC, struct.pack("<Q", len(records))]
    for name, value in records.items():
        if isinstance(value, str):
            kind, data, shape = TEXT, value.encode("utf-8"), (len(value.encode("utf-8")),)
        else:
            a = np.asarray(value)
            kind = I64 if np.issubdtype(a.dtype, np.integer) else F64
            a = np.ascontiguousarray(a, "<i8" if kind == I64 else "<f8")
            data, shape = a.tobytes(), a.shape
        if len(shape) > 4 or len(name.encode()) > 31:
            raise ValueError(f"resource record {name!r}: at most 4 dimensions and 31 characters")
        dims = list(shape) + [1] * (4 - len(shape))
        out.append(_HEAD.pack(name.encode(), kind, len(shape), *dims, len(data)))
        out.append(data + b"\0" * (-len(data) % 8))
    with open(path, "wb") as fh:
        fh.write(b"".join(out))


def read_resource(path) -> dict:
    """The records of a resource file (text as str, arrays as numpy arrays); a malformed file is an error
    naming what is wrong."""
    with open(path, "rb") as fh:
        buf = fh.read()
    if buf[:8] != MAGIC:
        raise ValueError(f"{path}: not a UCI component resource (bad magic)")
    (count,), pos, out = struct.unpack_from("<Q", buf, 8), 16, {}
    for _ in range(count):
        if pos + _HEAD.size > len(buf):
            raise ValueError(f"{path}: truncated")
        name, kind, ndim, d0, d1, d2, d3, nbytes = _HEAD.unpack_from(buf, pos)
        pos += _HEAD.size
        data = buf[pos:pos + nbytes]
        if len(data) != nbytes:
            raise ValueError(f"{path}: truncated")
        pos += nbytes + (-nbytes % 8)
        key = name.rstrip(b"\0").decode()
        if kind == TEXT:
            out[key] = data.decode("utf-8")
        else:
            out[key] = np.frombuffer(data, "<i8" if kind == I64 else "<f8").reshape((d0, d1, d2, d3)[:ndim]).copy()
    return out


# -- the component's state: one class per kind ----------------------------------------------------------------

class Kind:
    """What every kind shares: size, declared range, load cases and tunable parameters from the resource
    records, and one frequency line at a time (:meth:`line`) — the same operations as in process
    (:mod:`components.evaluation`) and in the native C modules (``uci_<kind>.c``)."""

    def __init__(self, res: dict):
        self.kind = res["kind"]
        self.n = int(res["n_dofs"][0])
        self.f_range = tuple(float(x) for x in res["f_range"])
        self.load_names = [x for x in res["load_names"].split("\n") if x]
        self.load = self.load_names[0] if self.load_names else None
        names = [x for x in res["tunable_names"].split("\n") if x]
        self.tunables = dict(zip(names, (float(x) for x in res["tunable_values"])))

    def set(self, name: str, value: float):
        """Apply a tunable parameter; returns why it is refused (None: taken, nothing changes otherwise)."""
        if name not in self.tunables:
            return f"{name} is not a tunable parameter"
        why = self.problem(dict(self.tunables, **{name: value}))
        if why is not None:
            return why
        self.tunables[name] = value
        self.applied()
        return None

    def problem(self, trial: dict):
        """Why the tunables ``trial`` are inadmissible (None: admissible)."""
        return None

    def applied(self):
        """The kind's state after a tunable changed."""

    def set_load(self, k: int):
        if not 1 <= k <= len(self.load_names):
            return f"load_case = {k} refused: the component has {len(self.load_names)} load case(s)"
        self.load = self.load_names[k - 1]
        return None

    def line(self, f: float):
        """D (n, n) and T (n,) at frequency ``f`` [Hz]; raises ValueError where it cannot be computed."""
        if not (np.isfinite(f) and f >= 0):
            raise ValueError(f"frequency {f} Hz must be ≥ 0")
        return self.kind_line(float(f))


class Reduced(Kind):
    """A reduced model (Craig–Bampton, CB-UCI, partner matrices): :func:`components.evaluation.reduced_line`,
    or :func:`~components.evaluation.modal_line` for a large full S^η_ΛΛ (its complex modes at loss_scale 1
    travel in the resource; at another loss_scale they are computed once per value, as in process);
    ``loss_scale`` multiplies the structural damping blocks."""

    def __init__(self, res: dict):
        super().__init__(res)
        self.base = {k: res[k] for k in REDUCED_ARRAYS}
        self.arrays = dict(self.base)
        L = res["loads"] + 1j * res["loads_im"] if "loads_im" in res else res["loads"]
        self.loads = {k: L[i] for i, k in enumerate(self.load_names)}
        m = len(self.base["omega2"])
        self.modal = self.base["Se_ii"].ndim == 2 and m >= evaluation.COMPLEX_MODES_MIN
        self.modes = {}  # {loss_scale: (μ, S^η_ΣΛ V, W_ΣΛ V, {load: Vᵀ G_Λ}) or None}
        if self.modal and "cm_mu_re" in res:
            c = {k: res[k + "_re"] + 1j * res[k + "_im"] for k in ("cm_mu", "cm_SeV", "cm_WV", "cm_loads")}
            Gm = c["cm_loads"].reshape(len(self.load_names), m)
            self.modes[1.0] = (c["cm_mu"], c["cm_SeV"], c["cm_WV"], {k: Gm[i] for i, k in enumerate(self.load_names)})
        self.applied()

    def problem(self, trial):
        value = trial["loss_scale"]
        return None if np.isfinite(value) and value >= 0 else f"loss_scale={value} must be ≥ 0 (a negative one is active)"

    def applied(self):
        value = self.tunables["loss_scale"]
        for k in ("Se_bb", "Se_bi", "Se_ii"):
            self.arrays[k] = value * self.base[k] if value != 1.0 else self.base[k]

    def _modes(self):
        value = self.tunables["loss_scale"]
        if value not in self.modes:
            a, nb = self.arrays, self.n
            found = evaluation.complex_modes(a["omega2"], a["Se_ii"])
            kept = {1.0: self.modes[1.0]} if 1.0 in self.modes else {}  # the resource's, and the latest: no more
            self.modes = {**kept, value: None if found is None else (
                found[0], a["Se_bi"] @ found[1], a["W_bi"] @ found[1], {k: found[1].T @ g[nb:] for k, g in self.loads.items()})}
        return self.modes[value]

    def kind_line(self, f):
        a = self.arrays
        g = self.loads[self.load] if self.load is not None else np.zeros(self.n + len(a["omega2"]))
        modes = self._modes() if self.modal else None
        if modes is not None:
            mu, SeV, WV, gm = modes
            g_m = gm[self.load] if self.load is not None else np.zeros(len(mu), complex)
            return evaluation.modal_line(f, a["S_bb"], a["Se_bb"], a["W_bb"], mu, SeV, WV, g[:self.n], g_m)
        return evaluation.reduced_line(f, a["S_bb"], a["Se_bb"], a["W_bb"], a["Se_bi"], a["W_bi"], a["omega2"],
                                       a["Se_ii"], g)


class Table(Kind):
    """D(f) (and T(f)) tables: :func:`components.evaluation.table_lines`, refused outside the table; no
    tunable parameters."""

    def __init__(self, res: dict):
        super().__init__(res)
        self.f_table = res["f_table"]
        self.D_table = res["D_re"] + 1j * res["D_im"]
        self.T_table = res["T_re"] + 1j * res["T_im"] if "T_re" in res else None

    def kind_line(self, f):
        lo, hi = self.f_table[0], self.f_table[-1]
        if f < lo * (1 - 1e-12) or f > hi * (1 + 1e-12):
            raise ValueError(f"{f:g} Hz is outside the table {lo:g}–{hi:g} Hz")
        D, T = evaluation.table_lines(np.array([f]), self.f_table, self.D_table,
                                      None if self.load is None else self.T_table)
        return D[0], T[0]


class Bushing(Kind):
    """The reduced rubber bushing: :func:`components.evaluation.bushing_line` for the rubber of the moment,
    refused outside its validated (μ₁, μ₂) domain; with ``rubber_variants`` on, per-line spectra
    (:func:`components.evaluation.bushing_spectrum`) under the one rule of
    :data:`components.evaluation.SPECTRAL_TOLERANCE`."""

    def __init__(self, res: dict):
        super().__init__(res)
        self.model = res["rubber_model"]
        self.table = tuple(res["rubber_table"]) if "rubber_table" in res else None
        self.domain = tuple(float(x) for x in res["domain"])
        self.harmonics = {h: {k: res[f"h{h}_{k}"] for k in BUSHING_MATRICES} for h in (0, 1)}
        self.variants, self._spectra, self._variants_key = False, {}, None

    def rubber(self, tunables=None):
        t = self.tunables if tunables is None else tunables
        return {k: t[f"rubber.{k}"] for k in evaluation.RUBBER_PARAMETERS[self.model]}

    def problem(self, trial):
        return evaluation.bushing_parameter_problem(self.model, self.rubber(trial), trial["loss_scale"])

    def set_variants(self, on: bool):
        """``rubber_variants``: per-line spectra for the bulk modulus and density of this moment (another K
        or ρ: the direct solve, as in process) instead of a solve per line; off frees them."""
        values = self.rubber()
        key = (float(values["bulk"]), float(values["rho"])) if on else None
        if key != self._variants_key:
            self._spectra = {}
        self.variants, self._variants_key = bool(on), key

    def _spectrum(self, f, G, bulk, rho):
        """The line's spectra of both harmonics, or None: its direct solve (another K or ρ than the
        spectra's, or the line failed the check of :data:`components.evaluation.SPECTRAL_TOLERANCE`)."""
        if (float(bulk), float(rho)) != self._variants_key:
            return None
        mu = abs(G) / bulk
        hit = self._spectra.get(float(f))
        if hit is None:
            if len(self._spectra) >= SPECTRA_KEPT:
                self._spectra = {}
            hit = [tuple(evaluation.bushing_spectrum(self.harmonics[h], bulk, rho, [f]) for h in (0, 1)), np.inf]
            self._spectra[float(f)] = hit
        if hit[0] is not None and evaluation.spectral_needs_check(mu, hit[1]):
            fast = evaluation.bushing_spectral_stiffness(hit[0], [G], bulk)
            ref = evaluation.bushing_line(G, bulk, rho, f, self.harmonics)
            hit[0] = hit[0] if evaluation.spectral_agrees(fast, ref[None])[0] else None
            hit[1] = mu
        return hit[0]

    def kind_line(self, f):
        values = self.rubber()
        if self.model == "tabulated" and not self.table[0][0] * (1 - 1e-12) <= f <= self.table[0][-1] * (1 + 1e-12):
            raise ValueError(f"{f:g} Hz is outside the rubber's DMA table")
        G = evaluation.scaled_loss(evaluation.shear_modulus(self.model, values, np.array([f]), self.table),
                                   self.tunables["loss_scale"])[0]
        why = evaluation.outside_domain(*evaluation.bushing_parameters(G, values["bulk"], values["rho"], f),
                                        self.domain)
        if why is not None:
            raise ValueError(f"at {f:g} Hz the rubber is outside the reduced bushing's validated range ({why})")
        spec = self._spectrum(f, G, values["bulk"], values["rho"]) if self.variants else None
        if spec is not None:
            return evaluation.bushing_spectral_stiffness(spec, [G], values["bulk"])[0], np.zeros(12, complex)
        return evaluation.bushing_line(G, values["bulk"], values["rho"], f, self.harmonics), np.zeros(12, complex)


#: the kinds an FMU can carry, by the resource's ``kind`` record (native C: uci_reduced.c, uci_bushing.c,
#: uci_table.c; in process: components.reduction, components.parts.bushing_reduced, components.formats.tables)
KINDS = {"reduced": Reduced, "bushing": Bushing, "table": Table}


def model_of(res: dict) -> Kind:
    """The component of the resource records ``res``, of its kind."""
    kind = res.get("kind")
    if kind not in KINDS:
        raise ValueError(f"unknown component kind {kind!r}")
    return KINDS[kind](res)


# -- the slave ------------------------------------------------------------------------------------------------

class Refused(Exception):
    """A set the FMU refuses: pythonfmu's export library (patched, ``fmi2_error``) returns fmi2Error for it,
    not fmi2Fatal."""

    fmi2_error = True


_CAUSALITY = {"input": Fmi2Causality.input, "output": Fmi2Causality.output, "parameter": Fmi2Causality.parameter,
              "local": Fmi2Causality.local}
_VARIABILITY = {"continuous": Fmi2Variability.continuous, "discrete": Fmi2Variability.discrete,
                "fixed": Fmi2Variability.fixed, "tunable": Fmi2Variability.tunable,
                "constant": Fmi2Variability.constant}
_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}


class ComponentSlave(Fmi2Slave):
    """The component FMU: its variables (registered in the order of the resource's variable table, so the
    value references match the model description) over the :class:`Kind` of its resource.

    Outputs are computed lazily in the getters and cached on the frequency (and parameters), so
    setReal(frequency) → getReal(D) is right without a doStep; with ``time_is_frequency`` the communication
    time after each doStep is the frequency. A refused parameter value or a line that cannot be computed
    is logged, reported in ``status_message``, and the outputs keep their last values (NaN for a line that
    failed): an exception here would make pythonfmu return fmi2Fatal.
    """

    author = "uci-nvh"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        res = read_resource(os.path.join(self.resources or ".", RESOURCE))
        self.model = model_of(res)
        table = json.loads(res["variables"])
        n = self.model.n
        self._kind = [v["type"] for v in table]
        self._vals = np.zeros(len(table))
        self._text = {}
        self._int = {}
        self._bool = {}
        self.status_message = ""
        for vr, v in enumerate(table):
            if v["type"] == "Real":
                self._vals[vr] = np.nan if v["start"] is None else v["start"]
            elif v["type"] == "String":
                self._text[vr] = v["start"] or ""
            elif v["type"] == "Integer":
                self._int[vr] = int(v["start"])
            else:
                self._bool[vr] = bool(v["start"])
            kw = dict(causality=_CAUSALITY[v["causality"]], variability=_VARIABILITY[v["variability"]],
                      getter=lambda vr=vr: self._get(vr),
                      setter=lambda value, vr=vr: self._set(vr, value))  # _set refuses what is not settable
            if v["initial"] == "calculated":
                kw["initial"] = Fmi2Initial.calculated
            self.register_variable(_TYPES[v["type"]](v["name"], **kw))
        index = {v["name"]: vr for vr, v in enumerate(table)}
        self.vr_frequency, self.vr_echo = index["frequency"], index["frequency_echo"]
        self.vr_status, self.vr_load = index["status_message"], index["load_case"]
        self.vr_time = index["time_is_frequency"]
        self.vr_variants = index.get("rubber_variants")  # a bushing's
        self._tunable = {index[k]: k for k in self.model.tunables}
        self._sD = slice(index["D_re[1,1]"], index["D_re[1,1]"] + 2 * n * n)
        self._sT = slice(index["T_re[1]"], index["T_re[1]"] + 2 * n)
        self._su = slice(index["u_re[1]"], index["u_re[1]"] + 2 * n)
        self._sF = slice(index["F_re[1]"], index["F_re[1]"] + 2 * n)
        self._is_real = np.array([k == "Real" for k in self._kind])
        self._names = [v["name"] for v in table]
        self._settable = np.array([v["causality"] in ("input", "parameter") for v in table])
        self._outputs = {vr for vr, v in enumerate(table) if v["causality"] == "output"}
        self._line_outputs = np.array([v["causality"] == "output" and v["type"] == "Real" for v in table])
        self._key = None
        self._warned = False
        self._D, self._T = np.zeros((n, n), complex), np.zeros(n, complex)

    def _report(self, message):
        self.status_message = message
        self._text[self.vr_status] = message
        if message:
            self.log(message, status=Fmi2Status.error)

    def _get(self, vr):
        kind = self._kind[vr]
        if kind == "Real":
            self._update()
            return float(self._vals[vr])
        if kind == "String":
            return self._text[vr]
        return self._int[vr] if kind == "Integer" else self._bool[vr]

    def _refuse(self, vr):
        what = "an output" if vr in self._outputs else "a constant of this FMU (what it was built with)"
        message = f"{self._names[vr]} is {what}: it cannot be set"
        self._text[self.vr_status] = self.status_message = message
        raise Refused(message)  # the export library returns fmi2Error for it (FMI 2.0: not settable)

    def _set(self, vr, value):
        kind = self._kind[vr]
        if not self._settable[vr]:
            self._refuse(vr)
            return
        if vr in self._tunable:
            why = self.model.set(self._tunable[vr], float(value))
            if why is not None:
                self._report(f"{self._tunable[vr]} = {value!r} refused: {why}")
                return
            self._vals[vr] = float(value)
            self._report("")
            self._key = None
        elif vr == self.vr_variants and vr is not None:
            self.model.set_variants(bool(value))
            self._bool[vr] = bool(value)
            self._key = None
        elif vr == self.vr_load:
            why = self.model.set_load(int(value))
            if why is not None:
                self._report(why)
                return
            self._int[vr] = int(value)
            self._report("")
            self._key = None
        elif kind == "Real":
            self._vals[vr] = float(value)
        elif kind == "Integer":
            self._int[vr] = int(value)
        elif kind == "Boolean":
            self._bool[vr] = bool(value)
        else:
            self._text[vr] = str(value)

    def _update(self):
        vals = self._vals
        f = vals[self.vr_frequency]
        if f != self._key:
            try:
                self._D, self._T = self.model.line(float(f))
                if self._text[self.vr_status].startswith("line"):
                    self._report("")
            except (ValueError, np.linalg.LinAlgError) as exc:
                n = self.model.n
                self._D, self._T = np.full((n, n), np.nan + 0j), np.full(n, np.nan + 0j)
                self._report(f"line at {f:g} Hz: {exc}")
            lo, hi = self.model.f_range
            if not self._warned and not lo * (1 - 1e-12) <= f <= hi * (1 + 1e-12):
                self.log(f"{f:g} Hz is outside the declared validity {lo:g} … {hi:g} Hz (said once per instance)",
                         status=Fmi2Status.warning)
                self._warned = True
            vals[self._sD] = np.concatenate([self._D.real.ravel(), self._D.imag.ravel()])
            vals[self._sT] = np.concatenate([self._T.real, self._T.imag])
            vals[self.vr_echo] = f
            self._key = f
        n = self.model.n
        u = vals[self._su]
        F = self._D @ (u[:n] + 1j * u[n:]) + self._T
        vals[self._sF.start:self._sF.start + n] = F.real
        vals[self._sF.start + n:self._sF.stop] = F.imag

    def get_real(self, vrs):
        """Vectorised getter: one update when a line's output (D, T, F, the echo) is read, then a plain list
        (the fast path of the loader); parameters and constants are read without computing a line."""
        if self._line_outputs[vrs].any():
            self._update()
        return self._vals[vrs].tolist()

    def set_real(self, vrs, values):
        if not self._is_real[vrs].all():
            bad = [vr for vr in vrs if not self._is_real[vr]]
            raise TypeError(f"Variable with valueReference={bad[0]} is not of type Real!")
        for vr, v in zip(vrs, values):
            if vr in self._tunable or not self._settable[vr]:
                self._set(vr, v)
            else:
                self._vals[vr] = v

    def setup_experiment(self, start_time, stop_time, tolerance):
        self._start_time = float(start_time)

    def exit_initialization_mode(self):
        if self._bool[self.vr_time]:  # parameters are set during initialisation: apply the mode here
            self._vals[self.vr_frequency] = getattr(self, "_start_time", 0.0)

    def do_step(self, current_time, step_size):
        if self._bool[self.vr_time]:
            self._vals[self.vr_frequency] = float(current_time + step_size)
        return True
