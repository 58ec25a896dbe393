"""``uci agreement SYSTEM COMPONENT --out FILE.toml``: the interface agreement a supplier receives."""
from ..supplier import export_agreement
from . import options


def add_parser(sub) -> None:
    a = sub.add_parser("agreement", help="write the interface agreement for one component of a system (what a "
                                         "supplier must deliver: interfaces, units, lines, load cases, accuracy)")
    a.add_argument("system", help="system file (TOML), SSP archive or shipped system name")
    options.pin(a)
    a.add_argument("component", help="the component the supplier delivers")
    a.add_argument("--out", required=True, metavar="FILE.toml", help="the agreement file to write")
    a.add_argument("--reference", action="store_true",
                   help="also write the OEM's own D(f) of the part on the agreed lines (FILE_reference.h5)")
    a.add_argument("--level-db", type=options.positive_float, default=None, metavar="DB",
                   help="with --reference: the largest per-DOF level difference from it uci check accepts")
    a.add_argument("--description", default="", help="a line of text for the supplier")
    a.set_defaults(func=lambda x: export_agreement(x.system, x.component, x.out, x.reference, x.description,
                                                   x.level_db))
