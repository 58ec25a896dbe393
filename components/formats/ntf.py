"""Noise transfer function tables (:class:`components.tpa.NoiseTransferFunctions`): CSV and HDF5.

UFF58 (measured, :func:`read_ntf_uff58`): one record per target and input DOF, the response a microphone at
the target's node per force or moment at an interface node and direction (1–3 forces, 4–6 moments; signs
from the direction codes); a record measured reciprocally — its reference at the target's node, its
response at the interface — is read as the same p/F.

CSV: ``frequency_hz`` and, per target, interface and input DOF, ``<target>.<interface>.<dof>_re`` and
``_im`` (DOF fx, fy, fz [Pa/N], mx, my, mz [Pa/(N·m)]), e.g. ``driver_ear.mount1.fz_re``. HDF5: datasets
``frequency_hz`` (n_f) and complex ``H`` (n_f, n_targets, 6 n_interfaces), attributes ``targets`` and
``interfaces`` (JSON lists of names).

Measured NTFs are usually taken reciprocally (a volume-velocity source at the target, the receiver's
accelerations at the interfaces; by vibro-acoustic reciprocity p/F = a/Q̇, Q̇ the source's volume
acceleration); the table holds p/F
whichever way it was measured, with F the force *on the receiver* at its interface.
"""
from __future__ import annotations

import csv
import json
import os

import numpy as np

from ..errors import InputError
from ..tpa import DOF_NAMES, NoiseTransferFunctions
from .atomic import atomic_path
from .spectra import read_csv_rows
from .uff import read_records


def columns(targets, interfaces) -> list[str]:
    """The CSV column names after ``frequency_hz``: real and imaginary part of each entry."""
    return [f"{t}.{i}.{d}_{part}" for t in targets for i in interfaces for d in DOF_NAMES for part in ("re", "im")]


def read_ntf(path, interface_nodes: dict | None = None, target_nodes: dict | None = None) -> NoiseTransferFunctions:
    """An NTF table from ``.csv``, ``.h5``/``.hdf5`` or ``.uff``/``.unv`` (UFF58, with the UFF node numbers
    of the receiver's interfaces and of the targets: :func:`read_ntf_uff58`)."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise InputError(f"{path}: NTF table not found")
    if path.lower().endswith((".uff", ".unv")):
        if not interface_nodes or not target_nodes:
            raise InputError(f"{path}: a UFF58 NTF table needs the UFF node numbers of the receiver's interfaces "
                             "(ntf_interface_nodes = {mount1 = 101, …}) and of the targets (ntf_target_nodes = "
                             "{driver_ear = 1, …})")
        return read_ntf_uff58(path, interface_nodes, target_nodes)
    if interface_nodes or target_nodes:
        raise InputError(f"{path}: node numbers are for UFF58 tables only")
    if path.lower().endswith((".h5", ".hdf5")):
        return _read_hdf5(path)
    if path.lower().endswith(".csv"):
        return _read_csv(path)
    raise InputError(f"{path}: unknown NTF table type (use .csv, .h5 or .uff)")


def _nodes(path, mapping: dict, what: str) -> dict[int, str]:
    out = {}
    for name, node in mapping.items():
        if isinstance(node, bool) or not isinstance(node, int):
            raise InputError(f"{path}: {what} node of {name!r} = {node!r}: expected a whole number")
        if node in out:
            raise InputError(f"{path}: {what}s {out[node]!r} and {name!r} share the UFF node {node}")
        out[int(node)] = str(name)
    return out


def read_ntf_uff58(path, interface_nodes: dict, target_nodes: dict) -> NoiseTransferFunctions:
    """Measured NTFs from UFF58 records (pyuff): pressure at a target's node per force or moment at an
    interface node and direction (1–3 forces, 4–6 moments, signs from the direction codes), or measured
    reciprocally (reference at the target, response at the interface: read as the same p/F). Every target
    needs all six DOFs of every interface; the records' lines are kept as measured."""

    path = os.fspath(path)
    records = read_records(path)
    ifaces, tgts = _nodes(path, interface_nodes, "interface"), _nodes(path, target_nodes, "target")
    shared = sorted(set(ifaces) & set(tgts))
    if shared:
        raise InputError(f"{path}: UFF node(s) {shared} are both an interface and a target")
    targets, interfaces = list(tgts.values()), list(ifaces.values())
    f = np.asarray(records[0]["x"], float)
    H = np.zeros((len(f), len(targets), 6 * len(interfaces)), complex)
    seen = np.zeros(H.shape[1:], bool)
    for s in records:
        rn, rd, qn, qd = (int(s[k]) for k in ("rsp_node", "rsp_dir", "ref_node", "ref_dir"))
        if rn in tgts and qn in ifaces:
            tgt, iface, code = tgts[rn], ifaces[qn], qd
        elif qn in tgts and rn in ifaces:  # reciprocal measurement: the source at the target
            tgt, iface, code = tgts[qn], ifaces[rn], rd
        else:
            raise InputError(f"{path}: record {s.get('id1', '')!r}: nodes {rn} (response) and {qn} (reference) are "
                             f"not a target and an interface (targets {sorted(tgts)}, interfaces {sorted(ifaces)})")
        if abs(code) not in range(1, 7):
            raise InputError(f"{path}: record {s.get('id1', '')!r}: interface direction {code} is not ±1 … ±6")
        if len(s["x"]) != len(f) or not np.allclose(s["x"], f):
            raise InputError(f"{path}: records have different frequency axes")
        t, j = targets.index(tgt), 6 * interfaces.index(iface) + abs(code) - 1
        if seen[t, j]:
            raise InputError(f"{path}: two records for target {tgt!r} from {iface}.{DOF_NAMES[j % 6]} "
                             f"(the second is {s.get('id1', '')!r})")
        H[:, t, j] = np.sign(code) * np.asarray(s["data"], complex)
        seen[t, j] = True
    missing = np.argwhere(~seen)
    if len(missing):
        t, j = missing[0]
        raise InputError(f"{path}: no record for target {targets[t]!r} from {interfaces[j // 6]}.{DOF_NAMES[j % 6]} "
                         "(every target needs all six DOFs of every interface)")
    return NoiseTransferFunctions(f, targets, interfaces, H, source=path)


def _read_csv(path) -> NoiseTransferFunctions:
    rows = read_csv_rows(path)  # (a repeated column is refused there, for every CSV)
    if not rows or "frequency_hz" not in rows[0]:
        raise InputError(f"{path}: expected a CSV with a frequency_hz column and data rows")
    for k, r in enumerate(rows):
        if None in r or None in r.values():
            raise InputError(f"{path}: data row {k + 1} has {'more' if None in r else 'fewer'} values than the header")
    header = [c for c in rows[0] if c != "frequency_hz"]
    targets, interfaces = [], []
    for c in header:
        parts = c.rsplit("_", 1)[0].split(".") if c.endswith(("_re", "_im")) else []
        if len(parts) != 3 or parts[2] not in DOF_NAMES:
            raise InputError(f"{path}: column {c!r} is not <target>.<interface>.<dof>_re/_im "
                             f"(dof one of {', '.join(DOF_NAMES)})")
        for names, name in ((targets, parts[0]), (interfaces, parts[1])):
            if name not in names:
                names.append(name)
    need = columns(targets, interfaces)
    missing = [c for c in need if c not in rows[0]]
    if missing:
        raise InputError(f"{path}: missing column(s) {missing[:3]}{' …' if len(missing) > 3 else ''} "
                         f"(every target needs all 6 DOFs of every interface)")
    try:
        f = np.array([float(r["frequency_hz"]) for r in rows])
        data = np.array([[float(r[c]) for c in need] for r in rows])
    except (TypeError, ValueError) as exc:
        raise InputError(f"{path}: a value is not a number or a row is short ({exc})") from None
    H = (data[:, 0::2] + 1j * data[:, 1::2]).reshape(len(f), len(targets), 6 * len(interfaces))
    return NoiseTransferFunctions(f, targets, interfaces, H, source=path)


def _read_hdf5(path) -> NoiseTransferFunctions:
    import h5py

    try:
        with h5py.File(path, "r") as h:
            f, H = np.atleast_1d(h["frequency_hz"][()]), h["H"][()]
            targets, interfaces = json.loads(h.attrs["targets"]), json.loads(h.attrs["interfaces"])
        if not (isinstance(targets, list) and isinstance(interfaces, list)):
            raise TypeError("the targets and interfaces attributes must be JSON lists")
    except (OSError, KeyError, ValueError, TypeError) as exc:
        raise InputError(f"{path}: not an NTF table (frequency_hz, H, attributes targets and interfaces): {exc}") \
            from None
    return NoiseTransferFunctions(f, targets, interfaces, H, source=path)


def write_ntf(ntf: NoiseTransferFunctions, path) -> None:
    """Write ``ntf`` as CSV or HDF5 (by the file's extension), atomically."""
    path = os.fspath(path)
    if path.lower().endswith((".h5", ".hdf5")):
        import h5py

        with atomic_path(path) as tmp:
            with h5py.File(tmp, "w") as h:
                h["frequency_hz"] = ntf.f_hz
                h["H"] = ntf.H
                h.attrs["targets"] = json.dumps(ntf.targets)
                h.attrs["interfaces"] = json.dumps(ntf.interfaces)
                h.attrs["units"] = "Pa/N (fx, fy, fz), Pa/(N m) (mx, my, mz); F on the receiver, its interface axes"
        return
    if not path.lower().endswith(".csv"):
        raise InputError(f"{path}: write an NTF table as .csv or .h5")

    flat = ntf.H.reshape(len(ntf.f_hz), -1)
    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["frequency_hz"] + columns(ntf.targets, ntf.interfaces))
            for f, row in zip(ntf.f_hz, flat):
                w.writerow([repr(float(f))] + [repr(float(x)) for v in row for x in (v.real, v.imag)])
