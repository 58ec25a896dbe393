"""``uci orientation-study``: the bushing-orientation study of thesis Figs 5.3–5.6."""
from ..studies.orientation import run_study
from . import options


def add_parser(sub) -> None:
    o = sub.add_parser("orientation-study", help="bushing-orientation study of thesis Figs 5.3-5.6 (240 000 coupled solves)")
    o.add_argument("--system", default="suspension", help="system file or shipped name (default: suspension)")
    options.pin(o)
    o.add_argument("--out", required=True, help="output folder")
    o.add_argument("--loss-factors", type=options.float_list, default=None, metavar="ETA,ETA,...",
                   help="also run the study for each of these car-body loss factors (e.g. 0.02,0.03,0.04,0.05): "
                        "loss_sensitivity.csv/.png")
    options.fmus(o)
    options.sweep(o, chunk=20)
    options.strict(o)
    options.report(o)
    o.set_defaults(func=lambda a: run_study(a.system, a.out, a.fmus, a.scheduler, a.workers, a.chunk_size,
                                            not a.no_progress, a.loss_factors, a.strict, a.report))
