"""The ``uci`` command line: one module per command, each parsing its arguments and calling one engine
function; user errors print one clear line and exit with status 2."""
from __future__ import annotations

import argparse
import sys
import warnings



class _Parser(argparse.ArgumentParser):
    """argparse, but ``-1e6`` is a negative number, not an option (argparse knows only ``-1`` and ``-1.5``)."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        import re

        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")

    def error(self, message):
        """A usage error is one line (naming the command and option) and a pointer to --help — not the
        usage block around it; exit 2."""
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    from . import (agreement, brake, build, bushing, check, clean, cms, export_ssp, main_job, optimise, orientation,
                   modes, report, rims, run, show, sweep, tpa, uncertainty,
                   wrap)

    p = _Parser(prog="uci", description="Substructuring with undeformed coupling interfaces")
    sub = p.add_subparsers(dest="command", required=True)
    for command in (cms, build, main_job, export_ssp, bushing, brake, rims, run, show, modes, report, orientation,
                    sweep, tpa, uncertainty, optimise, agreement, wrap, check, clean):
        command.add_parser(sub)
    return p


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """A UCIWarning (suspicious input or result) is one line for the user; others keep Python's format."""
    from components.errors import UCIWarning

    if issubclass(category, UCIWarning):
        print(f"uci: warning: {message}", file=sys.stderr if file is None else file)
    else:
        _default_show(message, category, filename, lineno, file, line)


_default_show = warnings.showwarning


def main(argv=None) -> int:
    try:  # the engine's imports take a second: Ctrl-C during them is an interrupt too, not a traceback
        parser = build_parser()
        from components.errors import UCIError
    except KeyboardInterrupt:
        print("uci: interrupted", file=sys.stderr)
        return 130
    args = parser.parse_args(argv)
    from ..provenance import set_command

    set_command(["uci", *(sys.argv[1:] if argv is None else argv)])
    from components.errors import ComplexDiscarded, complex_discard_is_an_error

    from ..supplier import NotConforming
    from ..system import check_inputs

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            complex_discard_is_an_error()
            warnings.showwarning = _show_warning
            check_inputs(getattr(args, "system", None), getattr(args, "sha256", None), getattr(args, "fmus", None),
                         getattr(args, "fmus_manifest", None))
            for line in args.func(args):
                print(line)
        return 0
    except NotConforming as exc:  # the report is written; the verdict is the exit status
        print(f"uci: {exc}", file=sys.stderr)
        return 1
    except UCIError as exc:
        print(f"uci: error: {exc}", file=sys.stderr)
        return 2
    except ComplexDiscarded as exc:  # a defect, not the user's: said instead of a wrong number
        print(f"uci: internal error: a complex value would have lost its imaginary part ({exc}); no result was "
              "written — please report this with the command and its input", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("uci: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:
        from components.errors import machine_error

        if not machine_error(exc):
            raise
        # the machine's, not the input's: the disk is full, read-only or not ours; outputs are all or nothing,
        # so nothing partial was left in --out
        print(f"uci: error: {exc.filename or 'writing the outputs'}: {exc.strerror}; nothing was written to the "
              "output folder (free space or choose another --out, then run again: finished chunks are kept)",
              file=sys.stderr)
        return 2
