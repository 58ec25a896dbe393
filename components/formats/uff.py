"""The one UFF58 (universal file, function records) reader, through pyuff; every record it returns holds SI data.

Measured FRFs (:func:`components.formats.tables.read_uff58`), noise transfer functions
(:func:`components.formats.ntf.read_ntf_uff58`) and measured spectra
(:func:`components.formats.spectra.read_spectra`) all read their records here.

Units (dataset 164)
-------------------
A file without a dataset 164 record is taken as SI (m, N, K; seconds always, in every UFF unit system).
A dataset 164 record gives the factors ``Lf`` (length), ``Ff`` (force), ``Tf`` (temperature) and a
temperature offset; UFF's rule is value_SI = value_file / factor^exponent, so a quantity of dimension
L^a F^b Θ^c is converted as value_SI = value_file / (Lf^a · Ff^b · Tf^c) (e.g. ``Lf = 1000`` for mm).
Several 164 records must agree; a factor that is not finite and > 0 is refused. With all factors 1
and no offset nothing is converted (any exponents or data types are then accepted as they are).

Otherwise the dimension of each type-58 record's ordinate (``data``) is numerator / denominator:

* declared: a = ordinate_len_unit_exp − orddenom_len_unit_exp, b and c likewise with the force and
  temperature exponents, used whenever any of these six exponents is non-zero;
* inferred, when all six are zero, from the specific data types and the directions (UFF's table):
  8 displacement, 11 velocity, 12 acceleration: L for a translational direction (|dir| 1–3), L⁰ (radian)
  for a rotational one (4–6); 9 reaction force, 13 excitation force: F for a translation, F·L (a moment)
  for a rotation; 15 pressure: F·L⁻² (scalar or translational direction); 5 temperature: Θ. The
  numerator uses ``ordinate_spec_data_type`` with ``rsp_dir``, the denominator ``orddenom_spec_data_type``
  with ``ref_dir``; a denominator type 0 means "no denominator" except in an FRF (function type 4) or a
  transmissibility (5). Inference is done for the linear function types only (0 general, 1 time response,
  4 FRF, 5 transmissibility, 12 spectrum): an auto/cross spectrum, PSD, ESD or correlation is a product of
  two quantities and needs declared exponents.

A record is refused (:class:`~components.errors.InputError` naming the file, the record's ``id1`` and why)
when its units cannot be converted: zero exponents and a data type, direction or function type outside the
rules above (0 unknown, 1 general, a scalar direction 0 for a motion or a force, a pressure at a rotational
direction, …); declared exponents that contradict the data types in a dimension whose factor is not 1; a
temperature exponent ≠ 0 with a temperature offset ≠ 0 (an affine conversion, not a factor).

The abscissa (``x``) is not converted when it is a time, frequency, rpm or order (abscissa specific data
type 17, 18, 19, 20) or when its exponents are zero and its type is 0 unknown, 1 general or 3 strain (read
as the frequency axis the callers take it for); with non-zero abscissa exponents it is converted like the
ordinate (with ``abscissa_min``/``abscissa_inc``); any other abscissa type with zero exponents is refused.
The z-axis value is not used and not converted.
"""
from __future__ import annotations

import math
import os

import numpy as np

from ..errors import InputError

_DIMS = ("length", "force", "temperature")
_LINEAR_FUNCTIONS = {0: "general", 1: "time response", 4: "frequency response function", 5: "transmissibility",
                     12: "spectrum"}
_RATIO_FUNCTIONS = (4, 5)  # these name their denominator
_TYPE_NAMES = {0: "unknown", 1: "general", 2: "stress", 3: "strain", 5: "temperature", 6: "heat flux",
               8: "displacement", 9: "reaction force", 11: "velocity", 12: "acceleration", 13: "excitation force",
               15: "pressure", 16: "mass", 17: "time", 18: "frequency", 19: "rpm", 20: "order"}
_ABSCISSA_NO_UNITS = (17, 18, 19, 20)  # time, frequency, rpm, order: never converted
_ABSCISSA_PLAIN = (0, 1, 3)  # with zero exponents: no length/force/temperature dimension


def read_records(path) -> list[dict]:
    """The type-58 records of a ``.uff``/``.unv`` file (pyuff dicts: ``x``, ``data``, ``id1``, nodes and
    directions, ``ordinate_spec_data_type`` …), ``data`` and ``x`` in SI units (dataset 164 factors applied,
    see the module docstring); a missing, unreadable or record-less file, or one whose units cannot be
    converted, is an error."""
    import pyuff

    path = os.fspath(path)
    if not os.path.exists(path):
        raise InputError(f"{path}: UFF file not found")
    try:
        sets = pyuff.UFF(path).read_sets()
    except Exception as exc:  # noqa: BLE001  (pyuff raises many types)
        raise InputError(f"{path}: cannot read UFF file: {exc}") from None
    sets = [sets] if isinstance(sets, dict) else list(sets)
    records = [s for s in sets if int(s.get("type", 0)) == 58]
    if not records:
        raise InputError(f"{path}: no UFF58 (function) records")
    units = _units(path, [s for s in sets if int(s.get("type", 0)) == 164])
    if units is not None:
        for rec in records:
            _to_si(path, rec, *units)
    return records


def _units(path, unit_sets) -> tuple[tuple[float, float, float], float] | None:
    """((Lf, Ff, Tf), temperature offset) of the dataset 164 record(s); None when there is none or it is SI."""
    if not unit_sets:
        return None
    found = []
    for s in unit_sets:
        try:
            vals = tuple(float(s[k]) for k in ("length", "force", "temp", "temp_offset"))
        except (KeyError, TypeError, ValueError):
            raise InputError(f"{path}: a dataset 164 (units) record lacks its length, force, temperature "
                             "factors or temperature offset") from None
        desc = f"{str(s.get('units_description', '')).strip()!r} (units code {s.get('units_code')})"
        bad = [f"{n} factor {v!r}" for n, v in zip(_DIMS, vals[:3]) if not (math.isfinite(v) and v > 0)]
        if not math.isfinite(vals[3]):
            bad.append(f"temperature offset {vals[3]!r}")
        if bad:
            raise InputError(f"{path}: dataset 164 (units) {desc}: {', '.join(bad)} (factors must be finite "
                             "and > 0, the offset finite)")
        found.append((vals, desc))
    first = found[0][0]
    for vals, desc in found[1:]:
        if not np.allclose(vals, first, rtol=1e-12, atol=0.0):
            raise InputError(f"{path}: {len(found)} dataset 164 (units) records with different factors "
                             f"(length, force, temperature, offset {first} and {vals}): which units hold is "
                             "ambiguous")
    if first == (1.0, 1.0, 1.0, 0.0):
        return None
    return first[:3], first[3]


def _exponents(rec, prefix) -> tuple[int, int, int]:
    return tuple(int(rec.get(f"{prefix}_{d}_unit_exp", 0) or 0) for d in ("len", "force", "temp"))


def _type_dims(kind: int, direction: int, role: str) -> tuple[int, int, int] | str:
    """(a, b, c) of UFF specific data type ``kind`` at ``direction``, or why it cannot be inferred."""
    d = abs(int(direction))
    name = f"{role} type {kind} ({_TYPE_NAMES.get(kind, 'not a UFF type')})"
    if kind == 15:
        if d <= 3:
            return (-2, 1, 0)
        return f"{name} at the rotational direction {direction} has no unambiguous dimension"
    if kind == 5:
        return (0, 0, 1)
    if kind in (8, 11, 12, 9, 13):
        if 1 <= d <= 3:
            return (1, 0, 0) if kind in (8, 11, 12) else (0, 1, 0)
        if 4 <= d <= 6:
            return (0, 0, 0) if kind in (8, 11, 12) else (1, 1, 0)
        return f"{name} at the direction {direction} (not ±1 … ±6) has no fixed dimension"
    return f"{name} has no fixed dimension"


def _inferred(rec) -> tuple[int, int, int] | str:
    """The ordinate's (a, b, c) from the data types and directions, or why it cannot be inferred."""
    ft = int(rec.get("func_type", 0) or 0)
    if ft not in _LINEAR_FUNCTIONS:
        return (f"function type {ft} is not one of the linear ones "
                f"({', '.join(f'{k} {v}' for k, v in _LINEAR_FUNCTIONS.items())}): its dimension needs the exponents")
    num = _type_dims(int(rec.get("ordinate_spec_data_type", 0) or 0), rec.get("rsp_dir", 0), "ordinate")
    den_kind = int(rec.get("orddenom_spec_data_type", 0) or 0)
    if den_kind == 0 and ft not in _RATIO_FUNCTIONS:
        den = (0, 0, 0)  # record 10 unused: no denominator
    else:
        den = _type_dims(den_kind, rec.get("ref_dir", 0), "ordinate denominator")
    for part in (num, den):
        if isinstance(part, str):
            return part
    return tuple(n - m for n, m in zip(num, den))


def _scale(path, rec, what, dims, factors, offset) -> float:
    if dims[2] and offset:
        raise InputError(f"{path}: record {str(rec.get('id1', '')).strip()!r}: units cannot be converted: the "
                         f"{what} has temperature exponent {dims[2]} and the file a temperature offset {offset:g} "
                         "(an affine conversion, not a factor)")
    return math.prod(f**e for f, e in zip(factors, dims))


def _to_si(path, rec, factors, offset) -> None:
    """Divide the record's ordinate (and a dimensioned abscissa) by its factor, in place."""
    rid = str(rec.get("id1", "")).strip()
    where = f"{path}: record {rid!r}"
    relevant = [k for k in range(3) if factors[k] != 1.0 or (k == 2 and offset)]
    num, den = _exponents(rec, "ordinate"), _exponents(rec, "orddenom")
    inferred = _inferred(rec)
    if any(num) or any(den):
        dims = tuple(n - m for n, m in zip(num, den))
        if not isinstance(inferred, str) and any(dims[k] != inferred[k] for k in relevant):
            raise InputError(f"{where}: units cannot be converted: its exponents give the ordinate "
                             f"{_show(dims)}, its data types and directions {_show(inferred)}")
    elif isinstance(inferred, str):
        if any(factors[k] != 1.0 for k in range(3)):
            raise InputError(f"{where}: units cannot be converted from the dataset 164 factors (length, force, "
                             f"temperature {tuple(factors)}): its unit exponents are all 0 and {inferred}")
        dims = (0, 0, 0)  # factors 1, only an offset: nothing to scale
    else:
        dims = inferred
    s = _scale(path, rec, "ordinate", dims, factors, offset)
    if s != 1.0:
        rec["data"] = np.asarray(rec["data"]) / s

    kind = int(rec.get("abscissa_spec_data_type", 0) or 0)
    if kind in _ABSCISSA_NO_UNITS:
        return
    dims = _exponents(rec, "abscissa")
    if not any(dims):
        if kind in _ABSCISSA_PLAIN or not any(factors[k] != 1.0 for k in range(3)):
            return
        raise InputError(f"{where}: units cannot be converted: its abscissa is of type {kind} "
                         f"({_TYPE_NAMES.get(kind, 'not a UFF type')}) with unit exponents all 0")
    s = _scale(path, rec, "abscissa", dims, factors, offset)
    if s != 1.0:
        rec["x"] = np.asarray(rec["x"], float) / s
        for k in ("abscissa_min", "abscissa_inc"):
            if rec.get(k) is not None:
                rec[k] = float(rec[k]) / s


def _show(dims) -> str:
    return " ".join(f"{s}^{e}" for s, e in zip("LFΘ", dims) if e) or "dimensionless"
