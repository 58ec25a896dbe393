"""Components given as tables of D(ω): a partner's computed table (CSV, HDF5) or measured FRFs
(UFF58 through pyuff, receptance matrix inverted to D).

Between table lines the real and imaginary parts of every entry are interpolated linearly; a
frequency outside the table is an error naming the component and the frequency (never an
extrapolation). Same contract as every component (:class:`components.contract.Component`).

Column and dataset names: ``frequency_hz`` and the contract's names ``D_re[i,j]``, ``D_im[i,j]``,
``T_re[i]``, ``T_im[i]`` (1-based; :func:`components.contract.complex_names`), units N/m, N/rad,
N·m/m, N·m/rad by DOF pair (translations first, per interface) and N, N·m for T.
"""
from __future__ import annotations

import csv
import io
import json
import os
from dataclasses import dataclass, field

import numpy as np

from .. import evaluation
from ..contract import check_interface_metadata, check_load_case, complex_names, interface_metadata, uci_interfaces
from ..errors import InputError
from .atomic import atomic_path
from .uff import read_records


@dataclass
class TabulatedComponent:
    """D(ω) (and optionally T(ω)) on a frequency table."""

    name: str
    interfaces: list
    f_table: np.ndarray
    D_table: np.ndarray
    T_table: np.ndarray | None = None
    source: str = ""
    load_name: str | None = None  # the load case T belongs to (default "table"; an all-zero T is none)
    metadata: list = field(init=False, repr=False)

    def __post_init__(self):
        self.f_table = np.asarray(self.f_table, float)
        self.D_table = np.asarray(self.D_table, complex)
        self.metadata = list(self.interfaces)
        self.interfaces = uci_interfaces(self.metadata)
        n = self.n_dofs
        where = f"{self.source or self.name}"
        if self.D_table.shape != (len(self.f_table), n, n):
            raise InputError(f"{where}: D table has shape {self.D_table.shape}, expected "
                             f"({len(self.f_table)}, {n}, {n}) for {len(self.interfaces)} interface(s)")
        if len(self.f_table) < 2 or np.any(np.diff(self.f_table) <= 0):
            raise InputError(f"{where}: the frequency column must increase strictly (≥ 2 lines)")
        if not np.all(np.isfinite(self.D_table)):
            k = int(np.flatnonzero(~np.isfinite(self.D_table).all(axis=(1, 2)))[0])
            raise InputError(f"{where}: non-finite D at {self.f_table[k]:g} Hz")
        if self.T_table is not None:
            self.T_table = np.asarray(self.T_table, complex).reshape(len(self.f_table), n)
            if not np.any(self.T_table):
                self.T_table, self.load_name = None, None
            else:
                self.load_name = self.load_name or "table"

    @property
    def n_dofs(self) -> int:
        return 6 * len(self.interfaces)

    @property
    def load_cases(self) -> tuple[str, ...]:
        return (self.load_name,) if self.T_table is not None else ()

    def reference_stiffness(self) -> np.ndarray:
        return np.zeros(self.n_dofs)  # a table knows D only where it was measured or computed

    def tunable_parameters(self) -> dict[str, float]:
        return {}

    def set_parameters(self, values: dict) -> None:
        if values:
            raise InputError(f"component {self.name!r} ({self.source or 'table'}) is a D(f) table: it has no "
                             f"tunable parameters (asked for {sorted(values)})")

    def close(self) -> None:
        pass

    def dynamic_stiffness(self, f_hz, load=None):
        """D and T interpolated linearly (real and imaginary parts) between table lines; T of the load
        case ``"table"`` when the table has one (None: T = 0)."""
        check_load_case(self, load)
        f_hz = np.atleast_1d(np.asarray(f_hz, float))
        lo, hi = self.f_table[0], self.f_table[-1]
        out = f_hz[(f_hz < lo * (1 - 1e-12)) | (f_hz > hi * (1 + 1e-12))]
        if out.size:
            raise InputError(f"component {self.name!r} ({self.source or 'table'}): {out[0]:g} Hz is outside "
                             f"its table {lo:g}–{hi:g} Hz")
        return evaluation.table_lines(f_hz, self.f_table, self.D_table, None if load is None else self.T_table)


def _csv_names(n):
    """Column names after ``frequency_hz``: the real and imaginary part of each entry side by side."""
    names = []
    for symbol, matrix in (("D", True), ("T", False)):
        re, im = complex_names(symbol, n, matrix)
        names += [x for pair in zip(re, im) for x in pair]
    return names


def write_csv(component, f_hz, path, load=None) -> None:
    """Tabulate any component's D and T (of ``load``) to CSV (``frequency_hz, D_re[1,1], D_im[1,1], …``)."""
    D, T = component.dynamic_stiffness(f_hz, load)
    n = component.n_dofs
    cols = [np.asarray(f_hz, float)]
    for i in range(n):
        for j in range(n):
            cols += [D[:, i, j].real, D[:, i, j].imag]
    for i in range(n):
        cols += [T[:, i].real, T[:, i].imag]

    head = io.StringIO()
    csv.writer(head, lineterminator="").writerow(["frequency_hz"] + _csv_names(n))  # names hold commas: quoted
    with atomic_path(path) as tmp:
        np.savetxt(tmp, np.column_stack(cols), delimiter=",", header=head.getvalue(), comments="")


def read_csv(path, name: str, interfaces) -> TabulatedComponent:
    """Read a D(ω) table: column ``frequency_hz`` and ``D_re[i,j]``/``D_im[i,j]`` for every entry
    (1-based); ``T_re[i]``/``T_im[i]`` optional. Interfaces (name, ref_point, axes) are given by
    the caller: a CSV has no place for them."""
    path = os.fspath(path)
    try:
        import csv

        with open(path, newline="") as fh:
            header = [h.strip() for h in next(csv.reader(fh))]
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except (OSError, ValueError, StopIteration) as exc:
        raise InputError(f"{path}: cannot read the D(ω) table: {exc}") from None
    n = 6 * len(interfaces)
    col = {h: k for k, h in enumerate(header)}
    need = ["frequency_hz"] + [c for c in _csv_names(n) if c.startswith("D_")]
    missing = [c for c in need if c not in col]
    if missing:
        raise InputError(f"{path}: missing column(s) {missing[:3]}{' …' if len(missing) > 3 else ''} "
                         f"(expected D for {len(interfaces)} interface(s))")
    if data.shape[1] != len(header):
        raise InputError(f"{path}: {data.shape[1]} values per row but {len(header)} column names")
    def part(symbol, matrix):
        re, im = complex_names(symbol, n, matrix)
        if not all(c in col for c in re + im):
            return None
        return data[:, [col[c] for c in re]] + 1j * data[:, [col[c] for c in im]]

    D = part("D", True).reshape(len(data), n, n)
    T = part("T", False)
    return TabulatedComponent(name, list(interfaces), data[:, col["frequency_hz"]], D, T, source=path)


def write_hdf5(component, f_hz, path, load=None) -> None:
    """Tabulate a component to HDF5: ``frequency_hz``, complex ``D`` and ``T`` (of ``load``), interface metadata."""
    import h5py

    D, T = component.dynamic_stiffness(f_hz, load)
    meta = interface_metadata(component.interfaces)
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as h5:
        h5["frequency_hz"] = np.asarray(f_hz, float)
        h5["D"] = D
        h5["T"] = T
        h5.attrs["name"] = component.name
        if load is not None:
            h5.attrs["load_case"] = load
        h5.attrs["interfaces"] = json.dumps(meta)


def read_hdf5(path) -> TabulatedComponent:
    import h5py

    path = os.fspath(path)
    try:
        with h5py.File(path, "r") as h5:
            f, D = h5["frequency_hz"][()], h5["D"][()]
            T = h5["T"][()] if "T" in h5 else None
            load = h5.attrs.get("load_case")
            name = str(h5.attrs.get("name", os.path.basename(path)))
            interfaces = json.loads(h5.attrs["interfaces"])
    except (OSError, KeyError, ValueError, TypeError) as exc:
        raise InputError(f"{path}: not a D(ω) table (needs frequency_hz, D and an 'interfaces' attribute): "
                         f"{exc}") from None
    for key, a in (("frequency_hz", f), ("D", D), ("T", T)):
        if a is not None and (not isinstance(a, np.ndarray) or a.dtype.kind not in "iufc"):
            raise InputError(f"{path}: dataset {key!r} holds {getattr(a, 'dtype', type(a).__name__)} data, not numbers")
    interfaces = check_interface_metadata(interfaces, f"{path}: attribute 'interfaces'")
    if T is not None and T.shape != (len(f), D.shape[-1] if D.ndim == 3 else -1):
        raise InputError(f"{path}: dataset 'T' has shape {T.shape}; expected (lines, DOFs) = "
                         f"({len(f)}, {D.shape[-1] if D.ndim == 3 else '?'})")
    return TabulatedComponent(name, interfaces, f, D, T, source=path, load_name=None if load is None else str(load))


# UFF58 ordinate (response) types: 8 displacement, 11 velocity, 12 acceleration (numerator)
_TO_RECEPTANCE = {8: lambda w: 1.0, 11: lambda w: 1.0 / (1j * w), 12: lambda w: -1.0 / w**2}


def read_uff58(path, name: str, interfaces, node_of_interface) -> TabulatedComponent:
    """Measured FRFs (UFF58 via pyuff) → D = H⁻¹ per frequency.

    ``node_of_interface[k]`` is the UFF node number of interface k; directions 1–3 are the
    translations and 4–6 the rotations, signs from the UFF direction code. The full receptance
    matrix (every response/reference pair) must be present; accelerance and mobility are
    converted with e^{+iωt} (a = −ω²u, v = iωu).
    """
    path = os.fspath(path)
    sets = read_records(path)
    n = 6 * len(interfaces)
    dof = {}
    for k, node in enumerate(node_of_interface):
        for d in range(6):
            dof[(int(node), d + 1)] = 6 * k + d
    f_all = np.asarray(sets[0]["x"], float)
    keep = f_all > 0  # D = H⁻¹ is undefined at 0 Hz for accelerance/mobility: static lines are dropped
    f = f_all[keep]
    w = 2 * np.pi * f
    H = np.zeros((len(f), n, n), complex)
    seen = np.zeros((n, n), bool)
    for s in sets:
        key_r, key_q = (int(s["rsp_node"]), abs(int(s["rsp_dir"]))), (int(s["ref_node"]), abs(int(s["ref_dir"])))
        if key_r not in dof or key_q not in dof:
            raise InputError(f"{path}: record {s.get('id1', '')!r} names node/dir {key_r}/{key_q} outside the "
                             f"interface nodes {list(node_of_interface)}")
        if len(s["x"]) != len(f_all) or not np.allclose(s["x"], f_all):
            raise InputError(f"{path}: records have different frequency axes")
        kind = int(s.get("ordinate_spec_data_type", 8))
        if kind not in _TO_RECEPTANCE:
            raise InputError(f"{path}: ordinate type {kind} not supported (8 displacement, 11 velocity, "
                             "12 acceleration per force)")
        sign = np.sign(int(s["rsp_dir"])) * np.sign(int(s["ref_dir"]))
        H[:, dof[key_r], dof[key_q]] = sign * np.asarray(s["data"], complex)[keep] * _TO_RECEPTANCE[kind](w)
        seen[dof[key_r], dof[key_q]] = True
    missing = np.argwhere(~seen)
    if len(missing):
        i, j = missing[0]
        raise InputError(f"{path}: the receptance matrix is incomplete: no FRF for response DOF {i + 1} / "
                         f"reference DOF {j + 1} (the full {n}×{n} matrix is needed to invert to D)")
    try:
        D = np.linalg.inv(H)
    except np.linalg.LinAlgError:
        raise InputError(f"{path}: the measured receptance matrix is singular at some frequency") from None
    return TabulatedComponent(name, list(interfaces), f, D, None, source=path)
