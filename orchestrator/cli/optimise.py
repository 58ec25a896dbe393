"""``uci optimise SYSTEM --vary COMPONENT.PARAM=LO:HI [...] --objective SPEC --out DIR``."""
from ..studies.optimise import run_study
from . import options


def add_parser(sub) -> None:
    w = sub.add_parser("optimise", help="joint (and robust) optimum of placements / parameters for a band objective")
    w.add_argument("system", help="system file, or a shipped system name")
    options.pin(w)
    w.add_argument("--vary", action="append", required=True, metavar="COMPONENT.PARAM=LO:HI",
                   help="a placement (x, y, z, angle_x, angle_y, angle_z) or tunable parameter and its range; repeat")
    w.add_argument("--objective", required=True, metavar="SPEC",
                   help="power:LO:HI (band power into the receiver), spl:TARGET:LO:HI or spla:TARGET:LO:HI (band "
                        "SPL, A-weighted); summed over the load cases")
    w.add_argument("--robust", type=float, default=None, metavar="DEG",
                   help="optimise the mean over mounting offsets of up to ±DEG on every varied angle")
    w.add_argument("--robust-samples", type=options.positive_int, default=16, metavar="M",
                   help="Latin-hypercube offsets per candidate with --robust (default 16)")
    w.add_argument("--quantile", type=float, default=None, metavar="Q",
                   help="with --robust: the Q-quantile of the offsets' levels instead of their mean power")
    w.add_argument("--seed", type=options.seed, default=0, help="seed of the search (default 0): same seed, same result")
    w.add_argument("--maxiter", type=options.positive_int, default=60, help="generations at most (default 60)")
    w.add_argument("--popsize", type=options.positive_int, default=12,
                   help="population per varied parameter (default 12)")
    w.add_argument("--out", required=True, help="output folder")
    options.fmus(w)
    options.progress(w)
    options.strict(w)
    w.set_defaults(func=lambda a: run_study(a.system, a.vary, a.objective, a.out, a.robust, a.robust_samples,
                                            a.quantile, a.seed, a.maxiter, a.popsize, a.fmus, not a.no_progress,
                                            a.strict))
