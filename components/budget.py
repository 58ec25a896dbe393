"""Resources bounded before work starts: what a job may hold in memory, and the refusal when an estimate
exceeds it — so a mistyped mesh size, wall or sample count is one clear message, not a machine swapping for
an hour or a process killed by the kernel.

The limit is ``UCI_MAX_MEMORY_GB`` GiB if set, else half of this machine's memory; every estimate says what
it counts (see ``docs/reliability.md`` for the measured basis of each).
"""
from __future__ import annotations

import os

from .errors import InputError


def memory_limit_bytes() -> float:
    """What a job may hold in memory: ``UCI_MAX_MEMORY_GB`` GiB, or half this machine's memory."""
    text = os.environ.get("UCI_MAX_MEMORY_GB", "")
    if text:
        try:
            gb = float(text)
        except ValueError:
            gb = -1.0
        if not gb > 0 or gb != gb or gb == float("inf"):
            raise InputError(f"UCI_MAX_MEMORY_GB = {text!r}: expected a size in GiB > 0")
        return gb * 2**30
    try:
        return 0.5 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 8.0 * 2**30


def check_memory(need_bytes: float, what: str, advice: str) -> None:
    """Refuse ``what`` (e.g. "component 'arm': assembling 1.2e6 hexahedra") when ``need_bytes`` exceeds
    :func:`memory_limit_bytes`; ``advice`` says what to change."""
    limit = memory_limit_bytes()
    if need_bytes > limit:
        basis = "UCI_MAX_MEMORY_GB" if os.environ.get("UCI_MAX_MEMORY_GB") else \
            "half this machine's memory; UCI_MAX_MEMORY_GB raises it"
        raise InputError(f"{what} needs about {need_bytes / 2**30:.3g} GiB, more than the {limit / 2**30:.3g} GiB "
                         f"a job may use ({basis}): {advice}")
