"""``uci brake pressure|speed|gamma|estimate``: roughness-noise laws and analyses (thesis ch. 2–3)."""
from ..studies.brake import estimate_study, gamma_study, pressure_study, speed_study, system_estimate_study
from . import options


def add_parser(sub) -> None:
    b = sub.add_parser("brake", help="brake roughness-noise laws and analyses (thesis ch. 2-3)")
    bs = b.add_subparsers(dest="brake_command", required=True)
    p = bs.add_parser("pressure", help="level vs brake pressure: Eq 3.1 (α = 2/3, 1) and Eq 3.2 (Fig 3.3)")
    p.add_argument("--pressure", required=True, help="START:STOP:STEP, in --pressure-unit")
    p.add_argument("--pressure-ref", type=float, required=True,
                   help="reference pressure the levels are normalised to (in --pressure-unit)")
    p.add_argument("--pressure-unit", default="bar", choices=("bar", "MPa", "kPa", "Pa", "psi"),
                   help="unit of --pressure and --pressure-ref (default bar); they are converted to bar for "
                   "Eq 3.2, whose γ is in bar^(-1/3)")
    p.add_argument("--gamma", type=float, default=0.10,
                   help="γ of Eq 3.2 in bar^(-1/3), i.e. determined with pressures in bar (default 0.10, the thesis's)")
    p.add_argument("--measured", help="CSV pressure_<unit> (or pressure), level_db: normalised measured levels "
                   "to plot alongside")
    p.add_argument("--spectra", help="CSV frequency_hz + one SPL column [dB] per pressure (named by its value): "
                   "band totals normalised to --pressure-ref")
    p.add_argument("--fmin", type=float, default=100.0, help="band for --spectra totals (default 100 Hz)")
    p.add_argument("--fmax", type=float, default=1000.0, help="upper end of that band (default 1000 Hz)")
    p.add_argument("--out", required=True, help="output folder")
    p.set_defaults(func=lambda a: pressure_study(a.pressure, a.pressure_ref, a.out, a.gamma, a.measured, a.spectra,
                                                  a.fmin, a.fmax, a.pressure_unit))
    s = bs.add_parser("speed", help="level vs sliding speed: limits of Eq 2.2 and 2.3 (Fig 3.7)")
    s.add_argument("--speed", required=True, help="START:STOP:STEP, in --speed-unit")
    s.add_argument("--speed-ref", type=float, required=True,
                   help="reference sliding speed the levels are normalised to (in --speed-unit)")
    s.add_argument("--speed-unit", default="m/s", choices=("m/s", "km/h"),
                   help="unit of the speeds (the laws use V/V_ref only; default m/s)")
    s.add_argument("--measured", help="CSV speed_<unit> (or speed), level_db: normalised measured levels to plot "
                   "alongside")
    s.add_argument("--spectra", help="CSV frequency_hz + one SPL column [dB] per speed (named by its value)")
    s.add_argument("--fmin", type=float, default=100.0, help="band for --spectra totals (default 100 Hz)")
    s.add_argument("--fmax", type=float, default=1000.0, help="upper end of that band (default 1000 Hz)")
    s.add_argument("--out", required=True, help="output folder")
    s.set_defaults(func=lambda a: speed_study(a.speed, a.speed_ref, a.out, a.measured, a.spectra, a.fmin, a.fmax,
                                               a.speed_unit))
    g = bs.add_parser("gamma", help="γ of Eq 3.3 from measured transfer functions (CSV or UFF58)")
    g.add_argument("--frf", required=True, help="CSV (frequency_hz, <name>_re/_im) or .uff with records id1 = name")
    g.add_argument("--ht", default="Ht", help="name of the tangential transfer function (default Ht)")
    g.add_argument("--hn", default="Hn", help="name of the normal transfer function (default Hn)")
    g.add_argument("--fmin", type=float, default=100.0, help="band γ is averaged over (default 100 Hz)")
    g.add_argument("--fmax", type=float, default=1000.0, help="upper end of that band (default 1000 Hz)")
    g.add_argument("--out", default=None, help="output folder for the γ(f) table and plot (default: print only)")
    g.set_defaults(func=lambda a: gamma_study(a.frf, a.ht, a.hn, a.fmin, a.fmax, a.out))
    e = bs.add_parser("estimate", help="interior SPL from calliper accelerations and transfer functions (Eq 3.4)")
    e.add_argument("--accel", required=True, help="CSV/UFF with ax, ay, az [m/s²] (complex or magnitude)")
    e.add_argument("--tf", required=True, help="CSV/UFF with H_ax, H_ay, H_az [Pa/(m/s²)] without static load")
    e.add_argument("--tf-loaded", help="the same with the static load")
    e.add_argument("--measured", help="CSV/UFF with p [Pa]: the directly measured interior pressure")
    e.add_argument("--fmin", type=float, default=100.0, help="band of the level totals (default 100 Hz)")
    e.add_argument("--fmax", type=float, default=1000.0, help="upper end of that band (default 1000 Hz)")
    e.add_argument("--out", required=True, help="output folder")
    e.set_defaults(func=lambda a: estimate_study(a.accel, a.tf, a.out, a.tf_loaded, a.measured, a.fmin, a.fmax))
    y = bs.add_parser("system-estimate", help="Eq 3.4 inside a system: accelerations and p/a transfer functions "
                                              "from the system itself, against its exact target pressure")
    y.add_argument("system", help="system file whose receiver has noise transfer functions (ntf)")
    options.pin(y)
    y.add_argument("--point", required=True, metavar="COMPONENT.INTERFACE",
                   help="where the accelerations are taken (a calliper, a knuckle): its three translations")
    y.add_argument("--target", default=None, help="the receiver's target (default its first)")
    y.add_argument("--fmin", type=float, default=100.0, help="band of the level totals (default 100 Hz)")
    y.add_argument("--fmax", type=float, default=1000.0, help="upper end of that band (default 1000 Hz)")
    y.add_argument("--out", required=True, help="output folder")
    y.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    y.set_defaults(func=lambda a: system_estimate_study(a.system, a.point, a.out, a.target, a.fmin, a.fmax,
                                                         not a.no_progress))
