"""``uci cms-study``: direct FE vs classic CB vs CB-UCI on the test structure (thesis Figs 4.3, 4.4)."""
from ..studies.cms import LAYOUTS, run_study
from . import options


def add_parser(sub) -> None:
    c = sub.add_parser("cms-study", help="CB vs CB-UCI vs direct FE on the test structure (thesis Fig 4.3/4.4)")
    c.add_argument("--out", required=True, help="output folder")
    c.add_argument("--quick", action="store_true", help="coarse version: 20 mm mesh, 4 Hz grid")
    c.add_argument("--mode-factor", type=float, default=None,
                   help="truncated set: inner modes below FACTOR × 1000 Hz (default 2)")
    c.add_argument("--layout", choices=LAYOUTS, default="end",
                   help="blocks on the arms' end faces (default) or on their upper faces (interfaces in bending)")
    c.add_argument("--df", type=float, default=None,
                   help="step of the uniform frequency grid the band errors are taken on [Hz] (default 1, quick 4)")
    c.add_argument("--e-rel", type=float, nargs="+", default=None, metavar="E",
                   help="relative Young's moduli of the blocks (default 1e-6 1e-5 … 1)")
    options.progress(c)
    options.report(c)
    c.set_defaults(func=lambda a: run_study(a.out, a.quick, a.mode_factor, not a.no_progress, a.layout,
                                            a.df, a.e_rel, a.report))
