"""``uci run SYSTEM --out DIR``: the coupled response of a system and the power into its receiver."""
from ..results import run_system
from . import options


def add_parser(sub) -> None:
    r = sub.add_parser("run", help="coupled response and power into the receiver of a system (TOML, .ssp or shipped name)")
    r.add_argument("system", help="system file (TOML), an SSP archive from uci export-ssp, or a shipped system name")
    options.pin(r)
    r.add_argument("--out", required=True, help="output folder")
    r.add_argument("--targets", default=None, metavar="T1,T2",
                   help="only these of the receiver's targets (its NTFs' names; default: the system file's "
                        "targets, else all)")
    options.fmus(r)
    options.strict(r)
    options.report(r)
    options.progress(r)
    r.set_defaults(func=lambda a: run_system(a.system, a.out, a.fmus, not a.no_progress, a.strict,
                                             a.targets.split(",") if a.targets else None, a.report))
