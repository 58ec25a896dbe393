"""``uci modes SYSTEM COMPONENT --out DIR``: the fixed-interface modes of a system's part, on its surface."""
from ..scene import modes
from . import options


def add_parser(sub) -> None:
    r = sub.add_parser("modes", help="the fixed-interface modes of a part of a system: modes.csv, modes.png")
    r.add_argument("system", help="system file (TOML), an SSP archive, or a shipped system name")
    r.add_argument("component", help="the component (a built-in part with an FE mesh: link arm, ladder body, ...)")
    r.add_argument("--count", type=options.positive_int, default=6, help="how many modes (default 6, at most 48)")
    r.add_argument("--out", required=True, help="output folder")
    r.set_defaults(func=lambda a: modes(a.system, a.component, a.out, a.count))
