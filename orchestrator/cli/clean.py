"""``uci clean [DIR ...]``: remove what killed runs left (unpacked FMUs in the temporary folder, staging
folders in output folders)."""
from ..io import clean


def add_parser(sub) -> None:
    c = sub.add_parser("clean", help="remove what stopped runs left: unpacked FMUs in the temporary folder and "
                                     ".uci-partial-* staging folders in the given output folders")
    c.add_argument("folders", nargs="*", metavar="DIR", help="output folders (--out) to clean too")
    c.set_defaults(func=lambda a: clean(a.folders))
