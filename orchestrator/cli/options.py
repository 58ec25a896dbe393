"""Options shared by several commands."""
from __future__ import annotations

import argparse
import re


def progress(p) -> None:
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")


def report(p) -> None:
    p.add_argument("--report", action="store_true", help="also write report.html: one offline page of the outputs "
                                                         "(as uci report DIR)")


def fmus(p) -> None:
    p.add_argument("--fmus", default=None, help="folder of built FMUs (<component>.fmu) to use for built-in components "
                   "(its SHA256SUMS, written by uci build, is checked)")
    p.add_argument("--fmus-manifest", default=None, metavar="FILE",
                   help="a SHA256SUMS kept apart from the --fmus folder: every FMU there must be listed and match")


def pin(p) -> None:
    p.add_argument("--sha256", type=sha256_hex, default=None, metavar="HEX",
                   help="the system file or SSP archive must have this SHA-256 (refused otherwise)")


def sha256_hex(text: str) -> str:
    """An argparse type: 64 hexadecimal digits."""

    if not re.fullmatch(r"[0-9a-fA-F]{64}", text):
        raise argparse.ArgumentTypeError(f"{text!r}: expected a SHA-256, 64 hexadecimal digits")
    return text.lower()


def sweep(p, chunk: int) -> None:
    p.add_argument("--scheduler", type=scheduler_address, default=None, metavar="ADDRESS",
                   help="run the chunks on an existing dask.distributed scheduler (tcp://host:port)")
    p.add_argument("--workers", type=positive_int, default=None, help="local worker processes ≥ 1 (default: one per core)")
    p.add_argument("--chunk-size", type=positive_int, default=chunk, help=f"points per checkpointed chunk ≥ 1 (default {chunk})")
    progress(p)


def strict(p) -> None:
    p.add_argument("--strict", action="store_true",
                   help="non-reciprocal or active component data is an error, not a warning (as strict = true in the system file)")


def positive_int(text: str) -> int:
    """An argparse type: a whole number ≥ 1 (a bad one is a usage error naming the option)."""
    return _whole(text, 1)


def seed(text: str) -> int:
    """An argparse type: a random seed, a whole number ≥ 0."""
    return _whole(text, 0)


def _whole(text: str, least: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a whole number ≥ {least}") from None
    if value < least:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a whole number ≥ {least}")
    return value


def float_list(text: str) -> list[float]:
    """``1,2.5,3`` → [1.0, 2.5, 3.0] (an argparse type: a bad list is a usage error naming the option)."""

    try:
        values = [float(x) for x in str(text).split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected comma-separated numbers") from None
    if not values:
        raise argparse.ArgumentTypeError(f"{text!r}: expected comma-separated numbers")
    return values


def scheduler_address(text: str) -> str:
    """An argparse type: a dask.distributed scheduler address, ``PROTOCOL://HOST:PORT`` (tcp, tls, ucx, ws,
    wss, inproc) or ``HOST:PORT``."""

    if not re.fullmatch(r"(?:(?:tcp|tls|ucx|ws|wss)://)?(?:[A-Za-z0-9.\-]+|\[[0-9A-Fa-f:.]+\]):\d{1,5}/?"
                        r"|inproc://[\w.\-/]+", text):
        raise argparse.ArgumentTypeError(f"{text!r}: expected a scheduler address such as tcp://host:8786")
    return text


def positive_float(text: str) -> float:
    """An argparse type: a finite number > 0."""
    return _real(text, strict=True)


def nonnegative_float(text: str) -> float:
    """An argparse type: a finite number ≥ 0."""
    return _real(text, strict=False)


def _real(text: str, strict: bool) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not abs(value) < float("inf") or value < 0 or (strict and value == 0):  # NaN fails the first test
        raise argparse.ArgumentTypeError(f"{text!r}: expected a finite number {'>' if strict else '≥'} 0")
    return value
