"""``uci show SYSTEM --out DIR``: the system as placed — surfaces, interfaces and their axes, connections, loads."""
from ..scene import show
from . import options


def add_parser(sub) -> None:
    r = sub.add_parser("show", help="a 3D view of a system as placed: PNG views, an interactive HTML page, scene.json")
    r.add_argument("system", help="system file (TOML), an SSP archive from uci export-ssp, or a shipped system name")
    r.add_argument("--out", required=True, help="output folder")
    r.add_argument("--frequency", type=float, default=None, metavar="HZ",
                   help="also the operating deflection shape at this frequency: ods.h5, ods_iso.png, ods.gif")
    r.add_argument("--load", default=None, help="the load of the deflection shape (default: the system's first)")
    options.fmus(r)
    options.progress(r)
    r.set_defaults(func=lambda a: show(a.system, a.out, not a.no_progress, a.frequency, a.load, a.fmus))
