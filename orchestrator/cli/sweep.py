"""``uci sweep SYSTEM --vary COMPONENT.PARAM=START:STOP:STEP [...] --out DIR``."""
from ..sweep import run_sweep
from . import options


def add_parser(sub) -> None:
    w = sub.add_parser("sweep", help="parameter study of a system: --vary COMPONENT.PARAM=START:STOP:STEP")
    w.add_argument("system", help="system file, or a shipped system name")
    options.pin(w)
    w.add_argument("--vary", action="append", required=True, metavar="COMPONENT.PARAM=START:STOP:STEP",
                   help="placement (x, y, z, angle_x, angle_y, angle_z) or tunable parameter; repeat for a grid")
    w.add_argument("--out", required=True, help="output folder")
    options.fmus(w)
    options.sweep(w, chunk=8)
    options.strict(w)
    options.report(w)
    w.set_defaults(func=lambda a: run_sweep(a.system, a.vary, a.out, a.fmus, a.scheduler, a.workers, a.chunk_size,
                                            not a.no_progress, a.strict, a.report))
