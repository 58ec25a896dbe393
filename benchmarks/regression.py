"""Results of the shipped commands now against an earlier revision's (or earlier files), line by line.

Runs ``uci run suspension``, ``uci orientation-study``, ``uci cms-study --quick``, ``uci rim-study`` and
``uci bushing`` into WORK/after with the code of this checkout, and (with ``--before-rev``) the same
commands of an earlier git revision into WORK/before, each with its own empty component cache; then
compares every numeric column of power.csv, power_y.csv, orientation.csv, orientation_summary.csv,
cms_study_end.csv (cms_study.csv before the layouts), rims.csv and bushing_stiffness.csv: the largest difference relative to the column's
largest magnitude must be ≤ 1e-12. Prints one line per file; exit status 1 if any file differs.

Both sides run with MKL's reproducible mode (``MKL_CBWR=AUTO,STRICT``) and one fixed ARPACK starting
vector (a ``sitecustomize`` that gives ``eigsh`` the package's :func:`components.fe.solvers.start_vector`
where a caller gives none): older revisions drew a random one per call and let PARDISO's threads reorder
sums, so two runs of the same old code already differed by ~1e-10 — the comparison must not measure that.

    python benchmarks/regression.py --before-rev <commit> --work /tmp/regression
    python benchmarks/regression.py --before /tmp/old-outputs --work /tmp/regression   # files made earlier

About 5 minutes per side on a 2-core machine (the rim study is 2 of them).
"""
from __future__ import annotations

import argparse
import csv
import os
import subprocess
import sys

import numpy as np

COMMANDS = {
    "run": ["run", "suspension"],
    "orient": ["orientation-study"],
    "cms": ["cms-study", "--quick"],
    "bushing": ["bushing", "--inner-radius", "0.012", "--outer-radius", "0.03", "--length", "0.06"],
    "rim": ["rim-study"],
}
FILES = {"run": ["power.csv", "power_y.csv", "path_share.csv"], "orient": ["orientation.csv", "orientation_summary.csv"],
         "cms": ["cms_study_end.csv"], "bushing": ["bushing_stiffness.csv"], "rim": ["rims.csv", "rim_dynamic_stiffness.csv"]}
#: files renamed since: the name an earlier revision wrote
EARLIER_NAMES = {"cms_study_end.csv": "cms_study.csv"}
TOL = 1e-12
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


HARNESS = """
import numpy as np
import scipy.sparse.linalg as spla

_eigsh = spla.eigsh


def eigsh(A, k=6, M=None, sigma=None, which="LM", v0=None, *args, **kw):
    if v0 is None:
        v0 = np.random.default_rng(20130101).uniform(-1.0, 1.0, A.shape[0])
    return _eigsh(A, k, M, sigma, which, v0, *args, **kw)


spla.eigsh = eigsh
"""


def produce(code_dir: str, out: str) -> None:
    harness = os.path.join(out, "harness")
    os.makedirs(harness, exist_ok=True)
    with open(os.path.join(harness, "sitecustomize.py"), "w") as fh:
        fh.write(HARNESS)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([harness, code_dir]), UCI_CACHE=os.path.join(out, "cache"),
               MKL_CBWR="AUTO,STRICT")
    for folder, cmd in COMMANDS.items():
        args = [sys.executable, "-c", "import sys; from orchestrator.cli import main; sys.exit(main())",
                *cmd, "--out", os.path.join(out, folder), "--no-progress"]
        print(f"[{code_dir}] uci {' '.join(cmd)}", flush=True)
        subprocess.run(args, check=True, env=env, cwd=out, stdout=subprocess.DEVNULL)


def columns(path: str) -> dict[str, list]:
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return {k: [r[k] for r in rows] for k in rows[0]}


def compare(a: str, b: str) -> tuple[float, str]:
    """Largest column-relative difference of numeric columns; text columns must be equal."""
    ca, cb = columns(a), columns(b)
    if list(ca) != list(cb) or any(len(ca[k]) != len(cb[k]) for k in ca):
        return float("inf"), "different columns or row counts"
    worst, where = 0.0, ""
    for k in ca:
        try:
            x, y = np.array(ca[k], float), np.array(cb[k], float)
        except ValueError:
            if ca[k] != cb[k]:
                return float("inf"), f"text column {k!r} differs"
            continue
        both_nan = np.isnan(x) & np.isnan(y)
        scale = np.nanmax(np.abs(y)) if np.any(~np.isnan(y)) else 0.0
        d = np.where(both_nan, 0.0, np.abs(x - y))
        rel = float(np.nanmax(d) / scale) if scale > 0 else float(np.nanmax(d))
        if np.any(np.isnan(x) != np.isnan(y)):
            rel = float("inf")
        if rel > worst:
            worst, where = rel, k
    return worst, where


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--before-rev", help="git revision whose outputs are the reference")
    g.add_argument("--before", help="folder with the reference outputs (run/, orient/, cms/, bushing/, rim/)")
    p.add_argument("--work", required=True, help="working folder (before/, after/)")
    a = p.parse_args(argv)
    os.makedirs(a.work, exist_ok=True)
    before = a.before
    if a.before_rev:
        tree = os.path.join(a.work, "before-tree")
        if not os.path.isdir(tree):
            subprocess.run(["git", "-C", ROOT, "worktree", "add", "--detach", tree, a.before_rev], check=True)
        before = os.path.join(a.work, "before")
        os.makedirs(before, exist_ok=True)
        produce(tree, before)
    after = os.path.join(a.work, "after")
    os.makedirs(after, exist_ok=True)
    produce(ROOT, after)
    failed = False
    for folder, names in FILES.items():
        for name in names:
            ref, new = os.path.join(before, folder, name), os.path.join(after, folder, name)
            if not os.path.exists(ref) and name in EARLIER_NAMES:
                ref = os.path.join(before, folder, EARLIER_NAMES[name])
            rel, col = compare(new, ref)
            ok = rel <= TOL
            failed |= not ok
            print(f"{'ok  ' if ok else 'FAIL'} {folder}/{name}: max relative difference {rel:.3g}"
                  + (f" (column {col})" if col and not ok else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
