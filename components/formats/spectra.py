"""Measured spectra and transfer functions by name: CSV (``frequency_hz`` plus ``<name>_re``/``<name>_im``
or a magnitude column ``<name>``) or UFF58 (records whose ``id1`` is the name).

Used for brake analyses (calliper accelerations, shaker transfer functions, interior pressure) and for
load spectra in system files.
"""
from __future__ import annotations

import os

import numpy as np

from ..errors import InputError
from ..values import read_csv_rows  # noqa: F401  (the CSV rule, re-exported here)
from .uff import read_records


def check_frequency_axis(f, where: str) -> np.ndarray:
    """``f`` [Hz] as a finite, ≥ 0, strictly increasing axis (what interpolation between its lines needs), or
    an :class:`InputError` naming ``where`` and the first row out of order."""
    f = np.asarray(f, float)
    if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f)) or np.any(f < 0):
        raise InputError(f"{where}: frequencies must be finite numbers ≥ 0 [Hz]")
    bad = np.flatnonzero(np.diff(f) <= 0)
    if bad.size:
        k = int(bad[0])
        raise InputError(f"{where}: frequencies must increase strictly from row to row: data row {k + 2} "
                         f"({f[k + 1]:g} Hz) follows {f[k]:g} Hz (sort the rows; no line twice)")
    return f


def read_spectra(path, names) -> tuple[np.ndarray, dict]:
    """Spectra by name from a CSV (``frequency_hz`` and per name ``<name>_re``/``<name>_im`` or a
    magnitude column ``<name>``) or a UFF58 file (records whose ``id1`` is the name; pyuff).
    Returns (f, {name: complex array}); a missing name, mismatched lengths or frequencies that do not
    increase strictly is an error naming the file."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise InputError(f"{path}: file not found")
    if path.lower().endswith((".uff", ".unv")):
        f, out = _read_uff(path, names)
        return check_frequency_axis(f, path), out
    rows = read_csv_rows(path)
    if not rows or "frequency_hz" not in rows[0]:
        raise InputError(f"{path}: expected a CSV with a frequency_hz column and data rows")
    cols = set(rows[0])
    try:
        f = np.array([float(r["frequency_hz"]) for r in rows])
        out = {}
        for n in names:
            if f"{n}_re" in cols and f"{n}_im" in cols:
                out[n] = np.array([float(r[f"{n}_re"]) + 1j * float(r[f"{n}_im"]) for r in rows])
            elif n in cols:
                out[n] = np.array([float(r[n]) for r in rows], complex)
            else:
                raise InputError(f"{path}: no column {n!r} (or {n}_re/{n}_im); columns are {sorted(cols)}")
    except (TypeError, ValueError) as exc:
        raise InputError(f"{path}: a value is not a number or a row is short ({exc})") from None
    for n, x in out.items():
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            raise InputError(f"{path}: column {n!r}: data row {bad[0] + 1} is {x[bad[0]]} (not a finite number)")
    return check_frequency_axis(f, path), out


def _read_uff(path, names):
    by_name = {str(s.get("id1", "")).strip(): s for s in read_records(path)}
    f, out = None, {}
    for n in names:
        if n not in by_name:
            raise InputError(f"{path}: no UFF58 record with id1 {n!r} (records: {sorted(by_name)})")
        s = by_name[n]
        x = np.asarray(s["x"], float)
        if f is None:
            f = x
        elif len(x) != len(f) or not np.allclose(x, f):
            raise InputError(f"{path}: records {names[0]!r} and {n!r} have different frequency axes")
        out[n] = np.asarray(s["data"], complex)
    return f, out
