"""``uci uncertainty SYSTEM --sample COMPONENT.PARAM=DIST [...] --samples N --out DIR``."""
from ..studies.uncertainty import DISTRIBUTIONS, METHODS, run_study
from . import options


def add_parser(sub) -> None:
    w = sub.add_parser("uncertainty", help="Monte Carlo / Latin hypercube over placements and tunable parameters")
    w.add_argument("system", help="system file, or a shipped system name")
    options.pin(w)
    w.add_argument("--sample", action="append", required=True, metavar="COMPONENT.PARAM=DIST",
                   help="a parameter's distribution (absolute values): " + ", ".join(
                       f"{d}({', '.join('abc'[:k])})" for d, k in DISTRIBUTIONS.items())
                   + "; e.g. bushing2.angle_y=uniform(87,93); repeat for several")
    w.add_argument("--samples", type=options.positive_int, required=True, metavar="N", help="number of samples ≥ 1")
    w.add_argument("--method", choices=METHODS, default="mc", help="mc: plain Monte Carlo (default); lhs: Latin hypercube")
    w.add_argument("--seed", type=options.seed, default=0, help="seed of the sample generator (default 0): same seed, same samples")
    w.add_argument("--band", action="append", default=None, metavar="LO:HI",
                   help="band [Hz] for the band levels, histograms and rank correlations; repeat (default: the whole "
                        "range and 400–500 Hz when covered)")
    w.add_argument("--out", required=True, help="output folder")
    options.fmus(w)
    options.sweep(w, chunk=50)
    options.strict(w)
    w.set_defaults(func=lambda a: run_study(a.system, a.sample, a.samples, a.out, a.method, a.seed, a.band, a.fmus,
                                            a.scheduler, a.workers, a.chunk_size, not a.no_progress, a.strict))
