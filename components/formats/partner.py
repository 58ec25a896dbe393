"""Partner models as reduced matrices: NumPy ``.npz``, MatrixMarket, Nastran OP4 and DMIG.

Every route ends in :func:`components.reduction.from_matrices`: the interface DOFs are named by a
map from matrix rows to the 6n interface DOFs (``interface_rows``; default: the first 6n rows),
the rest are the partner's internal (modal or physical) DOFs, condensed exactly.
"""
from __future__ import annotations

import os

import numpy as np
from scipy.io import mmread

from ..errors import InputError
from ..reduction.dense import from_matrices


def _dense(X):
    """A dense array of the reader's matrix, real or complex as stored (the dense reduction decides what a
    complex K, M or K_η means)."""
    return X.toarray() if hasattr(X, "toarray") else np.asarray(X)


def from_npz(path, name: str, interfaces, interface_rows=None):
    """``.npz`` with arrays ``K``, ``M`` and optionally ``K_eta`` (or scalar ``eta``, not both; or a complex
    ``K`` = K + iK_η), ``interface_rows`` and load vectors ``load_<name>`` (real or complex)."""
    path = os.fspath(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: cannot read reduced matrices: {exc}") from None
    for k in ("K", "M"):
        if k not in arrays:
            raise InputError(f"{path}: no array {k!r} (has {sorted(arrays)})")
    rows = interface_rows if interface_rows is not None else arrays.get("interface_rows")
    loads = {k[5:]: v for k, v in arrays.items() if k.startswith("load_")}
    eta = arrays["eta"][()] if "eta" in arrays else None
    return from_matrices(name, arrays["K"], arrays["M"], interfaces, K_eta=arrays.get("K_eta"), eta=eta,
                         loads=loads, interface_rows=rows)


def from_matrix_market(K_path, M_path, name: str, interfaces, K_eta_path=None, eta=None, interface_rows=None):
    """MatrixMarket files (``scipy.io.mmread``) for K, M and optionally K_η."""

    mats = []
    for p in (K_path, M_path, K_eta_path):
        if p is None:
            mats.append(None)
            continue
        try:
            mats.append(_dense(mmread(os.fspath(p))))
        except (OSError, ValueError) as exc:
            raise InputError(f"{p}: cannot read MatrixMarket matrix: {exc}") from None
    return from_matrices(name, mats[0], mats[1], interfaces, K_eta=mats[2], eta=eta, interface_rows=interface_rows)


def from_op4(path, name: str, interfaces, K="KAA", M="MAA", K_eta=None, eta=None, interface_rows=None):
    """Nastran OP4, ASCII or binary (read with pyyeti), with matrices named ``K``, ``M`` (and
    ``K_eta``, e.g. K4AA); names are matched without regard to case."""
    try:
        from pyyeti.nastran import op4
    except ImportError:
        raise InputError("reading OP4 needs pyyeti: pip install 'uci-nvh[nastran]'") from None
    path = os.fspath(path)
    if not os.path.exists(path):
        raise InputError(f"{path}: OP4 file not found")
    try:
        mats = {k.upper(): v for k, v in op4.read(path, sparse=False).items()}
    except Exception as exc:  # noqa: BLE001  (the reader raises many types on a damaged file)
        raise InputError(f"{path}: cannot read OP4: {exc}") from None
    get = {}
    for label, key in (("K", K), ("M", M), ("K_eta", K_eta)):
        if key is None:
            continue
        if key.upper() not in mats:
            raise InputError(f"{path}: no matrix {key!r} (has {sorted(mats)})")
        get[label] = _dense(mats[key.upper()])
    return from_matrices(name, get["K"], get["M"], interfaces, K_eta=get.get("K_eta"), eta=eta,
                         interface_rows=interface_rows)


def from_dmig(path, name: str, interfaces, interface_dofs, K="KAAX", M="MAAX", K_eta=None, eta=None):
    """Nastran DMIG matrices in a bulk/punch file (read with pyyeti). ``interface_dofs`` lists the (grid, component) of each of the 6n
    interface DOFs in [ux, uy, uz, rx, ry, rz] order per interface; the other DOFs are internal."""
    try:
        from pyyeti.nastran import bulk
    except ImportError:
        raise InputError("reading DMIG needs pyyeti: pip install 'uci-nvh[nastran]'") from None
    path = os.fspath(path)
    if not os.path.exists(path):
        raise InputError(f"{path}: DMIG file not found")
    try:
        mats = {k.upper(): v for k, v in bulk.rddmig(path).items()}
    except Exception as exc:  # noqa: BLE001
        raise InputError(f"{path}: cannot read DMIG: {exc}") from None
    names = {"K": K, "M": M, "K_eta": K_eta}
    frames = {}
    for label, key in names.items():
        if key is None:
            continue
        if key.upper() not in mats:
            raise InputError(f"{path}: no DMIG matrix {key!r} (has {sorted(mats)})")
        frames[label] = mats[key.upper()]
    dofs = list(dict.fromkeys([tuple(map(int, d)) for df in frames.values() for d in df.index]))
    pos = {d: k for k, d in enumerate(dofs)}
    mats_dense = {}
    for label, df in frames.items():
        values = df.to_numpy()  # real or complex as the DMIG's TIN says
        if values.dtype.kind not in "biufc":
            raise InputError(f"{path}: DMIG matrix {names[label]!r} holds {values.dtype} data, not numbers")
        X = np.zeros((len(dofs), len(dofs)), values.dtype if values.dtype.kind == "c" else float)
        r = [pos[tuple(map(int, d))] for d in df.index]
        c = [pos[tuple(map(int, d))] for d in df.columns]
        X[np.ix_(r, c)] = values
        mats_dense[label] = X
    try:
        rows = [pos[(int(g), int(c))] for g, c in interface_dofs]
    except KeyError as exc:
        raise InputError(f"{path}: interface DOF (grid, component) {exc.args[0]} is not in the DMIG matrices") from None
    return from_matrices(name, mats_dense["K"], mats_dense["M"], interfaces, K_eta=mats_dense.get("K_eta"),
                         eta=eta, interface_rows=rows)
