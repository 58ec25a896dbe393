"""What every part module shares: reading its parameters against its documented defaults.

A part module (one per component kind, registered in :data:`components.parts.BUILTIN`) exports

* ``PARAMETERS`` — {name: default}; :data:`REQUIRED` marks a parameter without a default;
* ``CACHED`` — whether its reduction is deterministic in the parameters and worth a disk cache;
* ``make(parameters, name) -> Component``.
"""
from __future__ import annotations

from .. import values
from ..errors import InputError


class _Required:
    def __repr__(self) -> str:
        return "required"


REQUIRED = _Required()


def take(given: dict, defaults: dict, where: str, hint: str | None = None) -> dict:
    """``defaults`` updated by ``given``; unknown names and missing required ones are refused."""
    unknown = set(given) - set(defaults)
    if unknown:
        raise InputError(f"{where}: unknown parameter(s) {sorted(unknown)}; known: {hint or ', '.join(sorted(defaults))}")
    out = {k: given.get(k, v) for k, v in defaults.items()}
    missing = sorted(k for k, v in out.items() if v is REQUIRED)
    if missing:
        raise InputError(f"{where}: needs parameter(s) {missing}")
    for k, v in given.items():  # a parameter whose default is a number takes a number of the same kind
        d = defaults[k]
        if isinstance(d, bool) or not isinstance(d, (int, float)) or d is REQUIRED:
            continue
        number(v, k, where, positive=False)
        if isinstance(d, int) and float(v) != int(v):
            raise InputError(f"{where}: parameter {k} = {v!r} must be a whole number (default {d!r})")
    return out


def number(value, name: str, where: str | None = None, positive: bool = True) -> float:
    """A part's parameter ``name`` as a finite (positive) float — :func:`components.values.number`, the one
    rule for every route, with the message naming ``where`` and the parameter."""
    return values.number(value, f"{where}: parameter {name}" if where else f"parameter {name}", positive=positive)
