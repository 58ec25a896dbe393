"""``uci report OUTDIR``: one self-contained HTML page of an output folder (plots, tables, figures, provenance)."""
from ..report import report_folder


def add_parser(sub) -> None:
    r = sub.add_parser("report", help="one self-contained HTML page of an output folder: interactive plots, tables, "
                                      "figures and provenance (opens offline)")
    r.add_argument("folder", help="an output folder of uci run, show, orientation-study, sweep, rim-study, cms-study …")
    r.set_defaults(func=lambda a: report_folder(a.folder))
