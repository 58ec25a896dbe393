"""``uci rim-study``: the five rims of thesis Table 6.1 (mass, disc stiffness, Eq 6.1 correlation)."""
from ..studies.rims import run_study
from . import options


def add_parser(sub) -> None:
    p = sub.add_parser("rim-study", help="the five rims of thesis Table 6.1: mass, static/dynamic disc stiffness, "
                       "SPL correlation (Eq 6.1, Fig 6.3)")
    p.add_argument("--out", required=True)
    p.add_argument("--rims", nargs="*", help="subset of rim1 … rim5 (default: all)")
    p.add_argument("--spl", help="CSV: rim, then one SPL column [dB] per frequency range (e.g. peak SPL 105-120 Hz)")
    p.add_argument("--fmin", type=float, default=10.0)
    p.add_argument("--fmax", type=float, default=300.0)
    p.add_argument("--df", type=float, default=2.0)
    p.add_argument("--n-theta", type=int, default=36, help="elements around the wheel (default 36)")
    p.add_argument("--mesh-size", type=float, default=0.02, help="element size in r and z [m] (default 0.02)")
    p.add_argument("--patch", type=float, help="side of the square flange load patch [m] (default 0.015: an "
                   "impact-hammer tip)")
    p.add_argument("--patch-mesh", type=float, help="element size under the load patch [m] (default patch / 3)")
    p.add_argument("--system", help="also run this system (e.g. rim_suspension) once per rim: power into the car")
    options.pin(p)
    p.add_argument("--no-progress", action="store_true")
    options.report(p)
    p.set_defaults(func=lambda a: run_study(a.out, a.rims, a.spl, a.fmin, a.fmax, a.df, a.n_theta, a.mesh_size,
                                            a.system, not a.no_progress, a.patch, a.patch_mesh, a.report))
