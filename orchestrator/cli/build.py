"""``uci build [NAME ...] | --system S --out DIR``: component FMUs (FMI 2.0 co-simulation)."""
from ..exports import build_fmus, build_system_fmus
from . import options


def _build(a):
    if a.system is not None:
        return build_system_fmus(a.system, a.names, a.out, not a.no_progress, a.native)
    return build_fmus(a.names, a.out, a.quick, not a.no_progress, a.native)


def add_parser(sub) -> None:
    b = sub.add_parser("build", help="build component FMUs (FMI 2.0 co-simulation) of the shipped components")
    b.add_argument("names", nargs="*", help="shipped parts to build (default: all): sub1 … sub7 (the test "
                   "structure), arm, bushing, car, rim, tyre; with --system: that system's components")
    b.add_argument("--system", default=None, help="build the built-in components of this system file / shipped "
                   "system (e.g. suspension: arm, bushing1, bushing2, car)")
    options.pin(b)
    b.add_argument("--out", required=True, help="output folder for the .fmu files")
    b.add_argument("--quick", action="store_true", help="coarse meshes")
    b.add_argument("--native", action="store_true", help="compiled C FMUs (no Python at run time; needs a C compiler "
                   "now) instead of the default pythonfmu kind")
    options.progress(b)
    b.set_defaults(func=_build)
