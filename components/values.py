"""Values from outside — system files, archives, component files, tables, the command line — checked strictly
and named in every refusal: a number is an int or float, never a bool or a string ("100" is text, true is
not 1); finite unless said otherwise; in range; the shape asked for.

    >>> number(2, "x")
    2.0
    >>> number(True, "load 'x': scale")
    Traceback (most recent call last):
    ...
    components.errors.InputError: load 'x': scale = True: expected a number (not true/false)
"""
from __future__ import annotations

import csv
import io
import math
import os

import numpy as np

from .errors import InputError


def number(value, where: str, *, minimum: float | None = None, maximum: float | None = None,
           positive: bool = False, finite: bool = True) -> float:
    """``value`` as a float: an int or float (numpy scalars too), never a bool or a string; finite unless
    ``finite=False``; ≥ ``minimum``, ≤ ``maximum``, > 0 with ``positive``."""
    if isinstance(value, (bool, np.bool_)):
        raise InputError(f"{where} = {value!r}: expected a number (not true/false)")
    if not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{where} = {value!r}: expected a number" + (" (not text)" if isinstance(value, str) else ""))
    x = float(value)
    if finite and not math.isfinite(x):
        raise InputError(f"{where} = {value!r}: expected a finite number")
    if positive and not x > 0:
        raise InputError(f"{where} = {value!r}: must be > 0")
    if minimum is not None and not x >= minimum:
        raise InputError(f"{where} = {value!r}: must be ≥ {minimum:g}")
    if maximum is not None and not x <= maximum:
        raise InputError(f"{where} = {value!r}: must be ≤ {maximum:g}")
    return x


def numbers(value, n: int, where: str, **limits) -> np.ndarray:
    """A list (or array) of exactly ``n`` :func:`number` values."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise InputError(f"{where} = {value!r}: expected {n} numbers")
    return np.array([number(v, f"{where}[{k}]", **limits) for k, v in enumerate(value)], float)


def integer(value, where: str, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """An int (not a bool, not a float with a fraction, not text) within the bounds."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer, float, np.floating)):
        raise InputError(f"{where} = {value!r}: expected a whole number")
    if isinstance(value, (float, np.floating)) and not (math.isfinite(value) and float(value).is_integer()):
        raise InputError(f"{where} = {value!r}: expected a whole number")
    k = int(value)
    if minimum is not None and k < minimum:
        raise InputError(f"{where} = {value!r}: must be ≥ {minimum}")
    if maximum is not None and k > maximum:
        raise InputError(f"{where} = {value!r}: must be ≤ {maximum}")
    return k


def axes_matrix(value, where: str, tol: float = 1e-6) -> np.ndarray:
    """A 3 × 3 matrix whose columns are orthonormal axes (a rotation or a reflection is refused: det = +1),
    to ``tol``; degenerate axes (two equal, or zero) named."""
    A = np.array([numbers(row, 3, f"{where} row {k + 1}") for k, row in enumerate(_rows(value, where))])
    err = np.abs(A.T @ A - np.eye(3)).max()
    if err > tol:
        raise InputError(f"{where} = {A.tolist()}: the columns must be three orthonormal axes (|AᵀA − I| = {err:.3g})")
    if np.linalg.det(A) < 0:
        raise InputError(f"{where} = {A.tolist()}: the axes must be right-handed (det = −1 is a reflection)")
    return A


def _rows(value, where):
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise InputError(f"{where} = {value!r}: expected a 3 × 3 matrix [[..], [..], [..]]")
    return value


def read_csv_rows(path) -> list[dict]:
    """The rows of a CSV file with a header line, as dicts; a missing, unreadable or binary file (not
    UTF-8 text, or with NUL bytes) is an :class:`InputError` naming it."""
    path = os.fspath(path)
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            text = fh.read()
    except FileNotFoundError:
        raise InputError(f"{path}: file not found") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a CSV file (not UTF-8 text: a binary file?)") from None
    except OSError as exc:
        raise InputError(f"{path}: {exc.strerror}") from None
    if "\x00" in text:
        raise InputError(f"{path}: not a CSV file (it contains NUL bytes: a binary file?)")
    try:
        reader = csv.DictReader(io.StringIO(text, newline=""))
        header = reader.fieldnames or []
        repeated = sorted({h for h in header if header.count(h) > 1})
        if repeated:  # DictReader would keep the last of them and drop the others without a word
            raise InputError(f"{path}: column(s) {repeated} repeated in the header")
        return list(reader)
    except csv.Error as exc:
        raise InputError(f"{path}: not a valid CSV file ({exc})") from None
