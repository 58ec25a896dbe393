"""What a component FMU carries: the component's resource records (:mod:`fmus.runtime` describes the file)
and its variable table, for the kinds an FMU can express.

* a :class:`~components.reduction.ReducedModel` (CB / CB-UCI, partner matrices) — kind ``reduced``;
* a :class:`~components.parts.bushing_reduced.ReducedBushing` — kind ``bushing`` (an FE
  :class:`~components.parts.bushing.Bushing` is reduced first, validated to 1e-8);
* a :class:`~components.formats.tables.TabulatedComponent` — kind ``table``.

Anything else (an FMU proxy, the 3D bushing reference) is refused with a message naming it.
"""
from __future__ import annotations

import json
import struct
import tempfile
import zipfile
from dataclasses import asdict

import numpy as np

from components.contract import interface_metadata
from components.errors import InputError
from components.formats.tables import TabulatedComponent
from components.parts import BUILTIN
from components.parts.bushing import Bushing
from components.parts.bushing_reduced import MATRICES, ReducedBushing
from components.reduction import ReducedModel

from . import variables as V
from .archive import check_archive
from .runtime import REDUCED_ARRAYS, read_resource


def expressible(component):
    """The component in the form an FMU carries (an FE bushing becomes its reduced form), or an error."""
    if isinstance(component, Bushing):
        component = component.reduced()
    if isinstance(component, (ReducedModel, ReducedBushing, TabulatedComponent)):
        if any(i.kind != "uci" for i in component.interfaces):
            raise InputError(f"component {component.name!r}: only UCI interfaces can be an FMU's (classic CB "
                             "interfaces are node sets)")
        return component
    raise InputError(f"component {component.name!r} ({type(component).__name__}) cannot be expressed as a "
                     "component FMU: the FMU kinds carry reduced models, reduced bushings and D(f) tables")


def valid_range(component) -> tuple[float, float]:
    """The declared frequency validity [Hz]: a reduction's modes to freq_limit (D is accurate to well below
    it, docs/component-contract.md), a bushing's validated range, a table's lines."""
    if isinstance(component, ReducedBushing):
        return 0.0, component.f_max
    if isinstance(component, TabulatedComponent):
        return float(component.f_table[0]), float(component.f_table[-1])
    return component.valid_range_hz


def records(component) -> tuple[dict, list]:
    """(resource records, variable table) of an expressible component."""
    c = expressible(component)
    n = c.n_dofs
    meta = interface_metadata(c.interfaces)
    f_range = valid_range(c)
    tunables = c.tunable_parameters()
    loads = list(c.load_cases)
    rec = {"format": "uci-fmu-resource/1", "name": c.name, "n_dofs": np.array([n]),
           "iface_names": "\n".join(m["name"] for m in meta),
           "iface_ref": np.array([m["ref_point"] for m in meta], float).reshape(-1, 3),
           "iface_axes": np.array([m["axes"] for m in meta], float).reshape(-1, 3, 3),
           "load_names": "\n".join(loads), "tunable_names": "\n".join(tunables),
           "tunable_values": np.array(list(tunables.values()), float), "f_range": np.array(f_range, float)}
    if isinstance(c, ReducedModel):
        rec["kind"] = "reduced"
        arrays = {k: getattr(c, k) for k in REDUCED_ARRAYS}
        arrays["Se_bb"], arrays["Se_bi"], arrays["Se_ii"] = c.base_damping()  # the FMU applies its loss_scale
        rec.update(arrays)
        L = np.array([c.loads[k] for k in loads], complex).reshape(len(loads), n + c.n_modes)
        rec["loads"] = L.real.copy()
        if np.any(L.imag):  # complex load vectors (a load with phase): the imaginary parts beside them
            rec["loads_im"] = L.imag.copy()
        modal = c.modal_form()
        if modal is not None:  # a full S^η_ΛΛ: its complex modes at loss_scale 1, so no host decomposes it
            mu, SeV, WV, gm = modal
            Gm = np.array([gm[k] for k in loads], complex).reshape(len(loads), c.n_modes)
            for key, a in (("cm_mu", mu), ("cm_SeV", SeV), ("cm_WV", WV), ("cm_loads", Gm)):
                rec[key + "_re"], rec[key + "_im"] = a.real.copy(), a.imag.copy()
    elif isinstance(c, ReducedBushing):
        rec["kind"] = "bushing"
        m = c.material
        rec["rubber_model"] = m.model
        if m.model == "tabulated":
            rec["rubber_table"] = np.array([m.frequency_hz, m.storage, m.loss], float)
        rec["domain"] = np.array(c.domain, float)
        for h, mats in c.harmonics.items():
            rec.update({f"h{h}_{k}": mats[k] for k in MATRICES})
    else:
        rec["kind"] = "table"
        rec["f_table"], rec["D_re"], rec["D_im"] = c.f_table, c.D_table.real, c.D_table.imag
        if c.T_table is not None:
            rec["T_re"], rec["T_im"] = c.T_table.real, c.T_table.imag
    variables = V.table(n, [(m["name"], m["ref_point"], m["axes"]) for m in meta], loads, tunables, f_range,
                        variants=rec["kind"] == "bushing")
    rec["variables"] = json.dumps([asdict(v) for v in variables])
    return rec, variables


#: a component FMU's view surface stays small: at most this many triangles (~0.5 MB), else it carries none
VIEW_TRIANGLES = 20_000


def view_records(build: dict | None) -> dict:
    """The records of a built-in part's light view surface (``view_points`` (n, 3) [m], ``view_triangles``
    (k, 3), the part's own frame; :func:`components.parts` ``surface``) for its FMU, so that a system of FMUs
    can be drawn too (``uci show``); none for another component or a surface over :data:`VIEW_TRIANGLES`."""
    module = BUILTIN.get((build or {}).get("model"))
    if module is None or not hasattr(module, "surface"):
        return {}
    s = module.surface(build["build"])
    if len(s.triangles) > VIEW_TRIANGLES:
        return {}
    return {"view_points": np.asarray(s.points, float), "view_triangles": np.asarray(s.triangles, np.int64)}


def view_surface(fmu_path: str):
    """(points (n, 3), triangles (k, 3)) of a component FMU's view surface, or None where it carries none
    (or is not one of ours); the resource is read within the archive limits (:mod:`fmus.archive`)."""
    try:
        with zipfile.ZipFile(fmu_path) as z:
            infos = {i.filename: i for i in check_archive(z, str(fmu_path))}
            if "resources/component.res" not in infos:
                return None
            with tempfile.TemporaryDirectory(prefix="uci_view_") as tmp:
                z.extract(infos["resources/component.res"], tmp)
                rec = read_resource(f"{tmp}/resources/component.res")
    except (OSError, zipfile.BadZipFile, ValueError, InputError, struct.error):
        return None
    pts, tri = rec.get("view_points"), rec.get("view_triangles")
    if not (isinstance(pts, np.ndarray) and isinstance(tri, np.ndarray)):
        return None
    if pts is None or tri is None or pts.ndim != 2 or pts.shape[1] != 3 or tri.ndim != 2 or tri.shape[1] != 3:
        return None
    if len(tri) > VIEW_TRIANGLES or (len(tri) and (tri.min() < 0 or tri.max() >= len(pts))) or not np.isfinite(pts).all():
        return None
    return pts, tri
