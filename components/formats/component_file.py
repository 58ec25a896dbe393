"""The component file (``.npz``): a component's matrices and interface metadata, never its mesh.

What an FMU carries as its resource and what the disk cache and partners exchange. Two forms, told
apart by ``meta["format"]``:

* ``uci-component/1`` — a :class:`~components.reduction.ReducedModel` by blocks (Eq 4.10):
  ``S_bb``, ``Se_bb``, ``W_bb``, ``Se_bi``, ``W_bi``, ``omega2``, ``Se_ii`` and ``G__<load>`` per load case;
  optionally ``cm_mu``, ``cm_V``: the complex modes of a full S^η_ΛΛ (diag(ω²) + iS^η_ΛΛ = V diag(μ) Vᵀ),
  so that a reader need not decompose it again (checked on reading);
* ``uci-bushing/1`` — a :class:`~components.parts.bushing.Bushing`: its split harmonic matrices and
  rubber model (:meth:`~components.parts.bushing.Bushing.to_arrays`);
* ``uci-bushing-rb/1`` — a :class:`~components.parts.bushing_reduced.ReducedBushing`: its reduced harmonic
  matrices, rubber model and validated domain.

:func:`read_component` also opens the tabulated D(ω) forms (``.h5``) of :mod:`components.formats.tables`.
"""
from __future__ import annotations

import json
import os

import numpy as np

from ..contract import check_interface_metadata, interface_metadata, uci_interfaces
from ..errors import InputError
from ..parts import bushing, bushing_reduced
from ..reduction.reduced_model import ARRAYS, ReducedModel
from .atomic import atomic_path
from .tables import read_hdf5

FORMAT = "uci-component/1"
#: the kinds with a file form of their own: (format, class)
OWN_FORMS = ((bushing.FORMAT, bushing.Bushing), (bushing_reduced.FORMAT, bushing_reduced.ReducedBushing))


def save_component(component, path) -> None:
    """Write a ReducedModel (UCI interfaces), a Bushing or a ReducedBushing to ``path`` (.npz), atomically."""
    own = [cls for _, cls in OWN_FORMS if isinstance(component, cls)]
    if own:
        meta, arrays = component.to_arrays()
        compress = True
    elif isinstance(component, ReducedModel):
        if any(i.kind != "uci" for i in component.interfaces):
            raise InputError(f"component {component.name!r}: only UCI components follow the contract")
        meta = {"format": FORMAT, "name": component.name, "method": component.method,
                "interfaces": interface_metadata(component.interfaces), "loads": sorted(component.loads),
                "valid_hz": component.valid_hz}
        arrays = {k: getattr(component, k) for k in ARRAYS}
        arrays.update({f"G__{k}": g for k, g in component.loads.items()})
        arrays.update({f"O__{k}": o for k, o in component.outputs.items()})
        modes = component._complex_modes()  # a full S^η_ΛΛ: its complex modes for the damping the file holds
        if modes is not None:
            arrays["cm_mu"], arrays["cm_V"] = modes[0], modes[1]
        compress = False
    else:
        raise InputError(f"component {component.name!r} ({type(component).__name__}) has no component-file form; "
                         "tabulate its D(f) (components.formats.tables.write_hdf5)")
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            (np.savez_compressed if compress else np.savez)(fh, meta=np.array(json.dumps(meta)), **arrays)


def load_component(path):
    """Read a component file written by :func:`save_component` (a ReducedModel or a Bushing)."""
    path = os.fspath(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            if "meta" not in z.files:
                if {"K", "M"} <= set(z.files):
                    raise InputError(
                        f"{path}: a partner's K/M archive ({', '.join(sorted(z.files))}) without the interface "
                        "description a component file carries: wrap it against its interface agreement (uci wrap "
                        "FILE --agreement AGREEMENT.toml --out COMPONENT.fmu), or read it with "
                        "components.formats.partner.from_npz(path, name, interfaces) and save that with "
                        "components.formats.save_component (docs/component-files.md)")
                raise InputError(f"{path}: not a component file (no 'meta' entry; it has {', '.join(z.files) or 'nothing'}"
                                 "); see docs/component-contract.md for the file form")
            meta = json.loads(str(z["meta"]))
            arrays = {k: z[k] for k in z.files if k != "meta"}
    except (OSError, ValueError, KeyError) as exc:
        raise InputError(f"{path}: cannot read component file: {exc}") from None
    if not isinstance(meta, dict):
        raise InputError(f"{path}: cannot read component file: 'meta' is not a JSON object")
    for k, a in arrays.items():
        if a.dtype.kind not in "biufc":
            raise InputError(f"{path}: array {k!r} holds {a.dtype} data, not numbers")
        if a.dtype.kind in "fc" and not np.isfinite(a).all():
            raise InputError(f"{path}: array {k!r} has non-finite entries (NaN or Inf)")
    for fmt, cls in OWN_FORMS:
        if meta.get("format") == fmt:
            try:
                return cls.from_arrays(meta, arrays)
            except (KeyError, IndexError, TypeError, ValueError) as exc:
                raise InputError(f"{path}: a damaged {fmt} file ({type(exc).__name__}: {exc})") from None
    if meta.get("format") != FORMAT:
        raise InputError(f"{path}: not a {FORMAT} file (format {meta.get('format')!r})")
    try:
        interfaces = uci_interfaces(check_interface_metadata(meta.get("interfaces"), f"{path}: meta 'interfaces'"))
        name, method = str(meta["name"]), str(meta["method"])
    except (KeyError, IndexError, TypeError, ValueError) as exc:
        raise InputError(f"{path}: a damaged {FORMAT} file: meta {type(exc).__name__}: {exc}") from None
    _check_blocks(path, arrays, 6 * len(interfaces))
    loads = {k[3:]: v for k, v in arrays.items() if k.startswith("G__")}
    outputs = {k[3:]: v for k, v in arrays.items() if k.startswith("O__")}
    try:
        comp = ReducedModel(name, method, interfaces, *(arrays[k].astype(float) for k in ARRAYS), loads,
                            valid_hz=meta.get("valid_hz"), outputs=outputs)
    except InputError as exc:
        raise InputError(f"{path}: meta: {exc}") from None
    if "cm_mu" in arrays or "cm_V" in arrays:
        comp.known_complex_modes(*_complex_modes(path, arrays, comp))
    return comp


PROBES = 8  # random vectors that check stored complex modes (a fixed seed: the same verdict every time)


def _complex_modes(path, arrays, comp):
    """The stored complex modes (μ, V), checked against the blocks: VᵀV = I and V diag(μ) Vᵀ =
    diag(ω²) + iS^η_ΛΛ on :data:`PROBES` fixed random vectors (O(m²) each, where the full products cost
    O(m³)), to the tolerance :func:`components.evaluation.complex_modes` accepts per entry (√m × it on a probe)."""
    m = comp.n_modes
    mu, V = arrays.get("cm_mu"), arrays.get("cm_V")
    if mu is None or V is None or comp.diagonal or mu.shape != (m,) or V.shape != (m, m):
        raise InputError(f"{path}: complex modes 'cm_mu' {None if mu is None else mu.shape} and 'cm_V' "
                         f"{None if V is None else V.shape} need a full Se_ii and shapes ({m},), ({m}, {m})")
    mu, V = mu.astype(complex), V.astype(complex)
    x = np.random.default_rng(0).standard_normal((m, PROBES))
    Ax = comp.omega2[:, None] * x + 1j * (comp.Se_ii @ x)
    scale = np.abs(comp.omega2).max() + np.abs(comp.Se_ii).max()
    err_i = np.abs(V.T @ (V @ x) - x).max() / np.abs(x).max()
    err_a = np.abs(V @ (mu[:, None] * (V.T @ x)) - Ax).max() / (scale * np.abs(x).max())
    tol = 1e-7 * np.sqrt(m)  # a probe sums m entries: √m × the entrywise tolerance the writer checked
    if not (err_i < tol and err_a < tol):
        raise InputError(f"{path}: the complex modes 'cm_mu', 'cm_V' do not decompose the inner block "
                         f"(errors {err_i:.1e}, {err_a:.1e}); remove them to have them computed")
    return mu, V


def _check_blocks(path, arrays, nb: int) -> None:
    """The shapes of the block form (Eq 4.10) for ``nb`` interface DOFs and m inner modes, or one
    message naming the array, its shape and the expected one."""
    missing = [k for k in ARRAYS if k not in arrays]
    if missing:
        raise InputError(f"{path}: component file without {missing} (has {sorted(arrays)})")
    if arrays["omega2"].ndim != 1:
        raise InputError(f"{path}: array 'omega2' has shape {arrays['omega2'].shape}; the inner modes' ω² are a "
                         "1-D array")
    m = arrays["omega2"].shape[0]
    expected = {"S_bb": (nb, nb), "Se_bb": (nb, nb), "W_bb": (nb, nb), "Se_bi": (nb, m), "W_bi": (nb, m),
                "omega2": (m,), "Se_ii": ((m,), (m, m))}
    for k, shape in expected.items():
        ok = arrays[k].shape in shape if isinstance(shape[0], tuple) else arrays[k].shape == shape
        if m < 0 or not ok or arrays[k].dtype.kind == "c":
            want = " or ".join(map(str, shape)) if isinstance(shape[0], tuple) else str(shape)
            raise InputError(f"{path}: array {k!r} has shape {arrays[k].shape} ({arrays[k].dtype}); "
                             f"{nb} interface DOFs and {max(m, 0)} inner modes need real {want}")
    for k, g in arrays.items():
        if k.startswith("G__") and g.shape != (nb + m,):
            raise InputError(f"{path}: load {k[3:]!r} has shape {g.shape}; expected ({nb + m},)")
        if k.startswith("O__") and (g.ndim != 2 or g.shape[1] != nb + m):
            raise InputError(f"{path}: output {k[3:]!r} has shape {g.shape}; expected (n, {nb + m})")


def read_component(path, where: str = ""):
    """A component from a file by its type: ``.npz`` (component file) or ``.h5``/``.hdf5`` (D(ω) table)."""

    path = os.fspath(path)
    where = f"{where}: " if where else ""
    if path.endswith(".npz"):
        return load_component(path)
    if path.endswith((".h5", ".hdf5")):
        return read_hdf5(path)
    if path.endswith(".csv"):
        raise InputError(f"{where}{path}: a CSV table carries no interface metadata (names, reference points, "
                         "axes); use the HDF5 form (components.formats.tables.write_hdf5) or .npz")
    raise InputError(f"{where}{path}: unknown file type (use .npz, .csv or .h5)")
