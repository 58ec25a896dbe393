"""Components shipped with the package, by name, reduced and ready to wrap as FMUs.

For now the seven substructures of the Fig 4.2 test structure (``sub1`` … ``sub7``, CB-UCI,
E_rel = 1e-4); the suspension components (link arm, bushings, car body) join in later issues.
"""
from __future__ import annotations

from components.errors import InputError

SOFT = ("sub2", "sub4", "sub6")


def names() -> list[str]:
    return [f"sub{k}" for k in range(1, 8)]


def build_components(selected=None, quick: bool = False, progress=None) -> dict:
    """Reduced (CB-UCI) components by name. Steel parts keep inner modes to 16 kHz, the soft
    blocks to 2 kHz (docs/cms-study.md, item 4)."""
    from components import test_structure as ts
    from components.reduction import craig_bampton

    selected = list(selected or names())
    unknown = [n for n in selected if n not in names()]
    if unknown:
        raise InputError(f"unknown component(s) {unknown}; the package ships {names()}")
    structure = ts.build(h=0.02 if quick else 0.015, e_rel=1e-4)
    out = {}
    for name in selected:
        limit = 2000.0 if name in SOFT else 16000.0
        out[name] = craig_bampton(structure.substructures[name], "uci", modes=None, freq_limit=limit,
                                  keep_basis=False)
        if progress is not None:
            progress(1)
    return out
