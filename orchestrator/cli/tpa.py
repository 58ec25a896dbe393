"""``uci tpa SYSTEM --source COMPONENT --indicators ... --out DIR``: blocked forces identified in situ."""
import argparse

from ..studies.blocked import run_study
from . import options


def _names(text: str) -> list[str]:
    return [x.strip() for x in str(text).split(",") if x.strip()]


def _reg(text: str):
    """A number, or ``gcv`` (λ chosen per line by generalised cross-validation)."""

    if str(text).lower() == "gcv":
        return "gcv"
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number or gcv") from None


def add_parser(sub) -> None:
    t = sub.add_parser("tpa", help="component-based TPA: identify a source's blocked forces in situ (virtual test), "
                                   "validate them, transfer them to another assembly")
    t.add_argument("system", help="system file or shipped name; its load makes the operational responses")
    options.pin(t)
    t.add_argument("--source", required=True, help="the active component whose blocked forces are identified")
    t.add_argument("--indicators", required=True, type=_names, metavar="COMP.IFACE[.DOF],...",
                   help="indicator DOFs on the passive side (six per interface, or one: ux uy uz rx ry rz)")
    t.add_argument("--validate", type=_names, default=[], metavar="COMP.IFACE[.DOF],...",
                   help="held-out indicator DOFs for the on-board validation")
    t.add_argument("--noise", type=float, default=0.0, help="relative noise added per channel (0.01 = 1 %% of its RMS)")
    t.add_argument("--seed", type=options.seed, default=0, help="seed of the noise (default 0)")
    t.add_argument("--method", choices=("none", "tsvd", "tikhonov"), default="tikhonov",
                   help="inversion: plain least squares, truncated SVD or Tikhonov (default)")
    t.add_argument("--reg", type=_reg, default=0.1,
                   help="TSVD cut-off or Tikhonov λ as a fraction of the largest singular value (default 0.1), "
                        "or gcv: Tikhonov's λ per line by generalised cross-validation")
    t.add_argument("--transfer", default=None, metavar="SYSTEM",
                   help="another system with the same source (other bushings, another body) to predict")
    t.add_argument("--responses", default=None, metavar="FILE.h5",
                   help="measured operational responses (frequency_hz, response_m, attributes dofs, loads; docs/tpa.md) "
                        "instead of ones synthesised from the system's load")
    t.add_argument("--frfs", default=None, metavar="FILE.h5",
                   help="measured indicator FRFs (frequency_hz, frf_m_per_n, attributes dofs, inputs; docs/tpa.md) "
                        "instead of the model's")
    t.add_argument("--out", required=True, help="output folder")
    options.progress(t)
    t.set_defaults(func=lambda a: run_study(a.system, a.source, a.indicators, a.out, a.validate, a.noise, a.seed,
                                            a.method, a.reg, a.transfer, not a.no_progress,
                                            a.responses, a.frfs))
