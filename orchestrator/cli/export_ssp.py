"""``uci export-ssp SYSTEM --out FILE.ssp``: the FMUs of a system as an SSP 1.0 archive."""
from ..exports import export_ssp_file
from . import options


def add_parser(sub) -> None:
    e = sub.add_parser("export-ssp", help="SSP 1.0 archive of a system: its FMUs, parameter bindings, interface "
                       "pairing, placements, receiver and loads (uci run FILE.ssp runs it)")
    e.add_argument("system", help="system file, shipped system (suspension, rim_suspension) or test-structure")
    options.pin(e)
    e.add_argument("--out", required=True, help="the .ssp file to write")
    e.add_argument("--quick", action="store_true", help="coarse meshes (test-structure)")
    e.add_argument("--native", action="store_true", help="compiled C FMUs instead of pythonfmu ones")
    options.progress(e)
    e.set_defaults(func=lambda a: export_ssp_file(a.system, a.out, a.quick, not a.no_progress, a.native))
