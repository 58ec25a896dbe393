"""``uci check PART --agreement FILE.toml --out DIR``: the acceptance test of a delivered part."""
from ..supplier import check



def add_parser(sub) -> None:
    c = sub.add_parser("check", help="acceptance test of a part (FMU, component file or D(f) table) against its "
                                     "interface agreement; exit status 0 only when it conforms")
    c.add_argument("part", help="the part: PART.fmu, a component file .npz, or a D(f) table .h5/.csv")
    c.add_argument("--agreement", default=None, metavar="FILE.toml",
                   help="the interface agreement (without one: the part's own interfaces and range)")
    c.add_argument("--against", default=None, metavar="OEM_PART",
                   help="the OEM's own model of the part to compare with (FMU, .npz or .h5; default: the "
                        "agreement's reference, if any)")
    c.add_argument("--out", required=True, help="folder for check.md, check_lines.csv and the plots")
    c.set_defaults(func=lambda a: check(a.part, a.agreement, a.against, a.out))
