"""What a system looks like as placed: each component's surface, its interfaces' reference points and axes,
the connections (with the gap between the two reference points each joins) and the loads — the scene that
``uci show`` draws, and checks an engineer makes by eye (a bushing placed or turned wrongly, a reference point
off its part, a load on the wrong face).

Geometry comes from the built-in kinds' ``surface(parameters)`` (a coarse outer surface in the component's
frame, and where its load cases act); a component without one (a matrix, table or FMU component, a kind
without a surface) is drawn as a labelled glyph at its interfaces. Every point is placed as the coupling
places it, x_global = position + R x_component (:class:`components.coupling.Placement`), and the interface
axes as R × axes, so the scene's reference points are the coupling's.
"""
from __future__ import annotations

import json
import os

import numpy as np

from components.coupling import interface_transform
from components.errors import InputError
from components.fe.mesh import outer_surface
from components.formats.atomic import atomic_path
from components.parts import BUILTIN
from components.reduction import reduce_uci
from fmus.resource import view_surface

from . import provenance
from .io import all_or_nothing, save_figure, write_csv
from .model import System, make_components, use_fmus
from .plotting import pyplot
from .system import load_system

#: reference points further apart than this [m] are a gap (the coupling refuses them: components.coupling)
GAP_TOL = 1e-9


def system_scene(system: str, progress: bool = True) -> dict:
    """The scene of a system file, SSP archive or shipped system's name, as plain data (SI units, global axes).

    Keys: ``system``; ``components`` {name: {kind, points (n, 3), triangles (k, 3), glyph (bool)}};
    ``interfaces`` {"comp.iface": {point (3,), axes (3, 3) columns = local x, y, z}}; ``connections``
    [{a, b, point_a, point_b, gap_m}]; ``loads`` [{name, component, case, point, direction}] (direction None
    where the component does not say where its load acts); ``bounds`` [[min], [max]].
    """

    return scene_of(load_system(system), progress)


def scene_of(spec, progress: bool = True) -> dict:
    """:func:`system_scene` of a loaded system file."""
    comps = make_components(spec, progress)
    try:
        return _scene(spec, comps)
    finally:
        for c in comps.values():
            c.close()


def _scene(spec, comps) -> dict:
    components, interfaces, local_loads = {}, {}, {}
    for name, c in spec.components.items():
        pl = c.placement
        for i in comps[name].interfaces:
            interfaces[f"{name}.{i.name}"] = {"point": pl.position + pl.R @ i.ref_point, "axes": pl.R @ i.axes}
        module = BUILTIN.get(c.kind) if c.kind is not None else None
        if module is not None and hasattr(module, "surface"):
            s = module.surface(_build_parameters(module, c.parameters), name)
            components[name] = {"kind": c.kind, "points": pl.position + s.points @ pl.R.T,
                                "triangles": s.triangles, "glyph": False}
            local_loads[name] = {k: (pl.position + pl.R @ p, pl.R @ d) for k, (p, d) in s.loads.items()}
        elif (view := view_surface(c.fmu) if c.fmu is not None else None) is not None:  # an FMU with its surface
            components[name] = {"kind": "fmu", "points": pl.position + view[0] @ pl.R.T, "triangles": view[1],
                                "glyph": False}
        else:
            pts = np.array([interfaces[f"{name}.{i.name}"]["point"] for i in comps[name].interfaces])
            components[name] = {"kind": c.kind or ("fmu" if c.fmu else "file"), "points": pts,
                                "triangles": np.zeros((0, 3), int), "glyph": True}
    connections = []
    for a, b in spec.connections:
        pa, pb = interfaces[a]["point"], interfaces[b]["point"]
        connections.append({"a": a, "b": b, "point_a": pa, "point_b": pb, "gap_m": float(np.linalg.norm(pa - pb))})
    loads = []
    for ld in spec.loads:
        where = local_loads.get(ld.component, {}).get(ld.case)
        if where is None:  # no geometry for it: the component's centre, no direction
            point, direction = components[ld.component]["points"].mean(axis=0), None
        else:
            point, direction = where
        loads.append({"name": ld.name, "component": ld.component, "case": ld.case, "point": point,
                      "direction": direction})
    every = np.vstack([c["points"] for c in components.values()])
    return {"system": spec.name, "components": components, "interfaces": interfaces, "connections": connections,
            "loads": loads, "bounds": np.array([every.min(axis=0), every.max(axis=0)])}


def _build_parameters(module, parameters: dict) -> dict:
    """The build parameters of a built-in kind's component (its tunables — loss_scale, a rubber's moduli —
    are not the geometry's)."""
    return {k: v for k, v in parameters.items() if k in module.PARAMETERS}


def gaps(scene: dict, tol: float = GAP_TOL) -> list[str]:
    """One line per connection whose two reference points do not meet (what ``uci run`` would refuse)."""
    return [f"connection {c['a']} ↔ {c['b']}: the reference points are {c['gap_m']:.4g} m apart"
            for c in scene["connections"] if c["gap_m"] > tol]


def _plain(x):
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    return x


def write_scene(scene: dict, path: str) -> None:
    """The scene as JSON (metres, global axes)."""

    with atomic_path(path) as tmp, open(tmp, "w") as fh:
        json.dump({"units": "m", **_plain(scene)}, fh)


PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#7f7f7f", "#bcbd22", "#17becf")  # no red
VIEWS = {"iso": (25.0, -60.0), "top": (90.0, -90.0), "side": (0.0, -90.0)}  # (elevation, azimuth) [deg]


def _frame(ax, lo, hi, margin: float, view) -> None:
    """A 3D axes around the box lo … hi in true proportions (a thin direction kept at ≥ 10 % of the largest),
    labelled in m, seen from ``view`` = (elevation, azimuth) [deg]."""
    size = float(np.max(hi - lo)) or 1.0
    centre, half = 0.5 * (lo + hi), np.maximum(0.5 * (hi - lo), 0.1 * size) * margin
    for setter, k in ((ax.set_xlim, 0), (ax.set_ylim, 1), (ax.set_zlim, 2)):
        setter(centre[k] - half[k], centre[k] + half[k])
    ax.set_box_aspect(tuple(half / half.max()))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.view_init(*view)


def draw_views(scene: dict, out: str) -> list[str]:
    """PNG views ``view_iso.png``, ``view_top.png``, ``view_side.png``: the surfaces, the interface points with
    their axes (x red, y green, z blue), the connections (a gap in red, labelled) and the loads (arrows)."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    plt = pyplot()
    lo, hi = np.asarray(scene["bounds"][0]), np.asarray(scene["bounds"][1])
    size = float(np.max(hi - lo)) or 1.0
    tab = plt.get_cmap("tab10")
    colours = lambda k: tab([0, 1, 2, 4, 5, 7, 8, 9][k % 8])  # noqa: E731  (red is kept for gaps)
    names = []
    for view, (elev, azim) in VIEWS.items():
        fig = plt.figure(figsize=(10, 7))
        ax = fig.add_subplot(projection="3d")
        for k, (name, c) in enumerate(scene["components"].items()):
            pts, tri = np.asarray(c["points"]), np.asarray(c["triangles"], int)
            if c["glyph"] or len(tri) == 0:
                ax.scatter(*pts.T, s=80, marker="s", color=colours(k), label=f"{name} ({c['kind']}, no mesh)")
            else:
                ax.add_collection3d(Poly3DCollection(pts[tri], facecolor=colours(k), edgecolor="none",
                                                     alpha=0.35, label=name))
        arrow = 0.06 * size
        for key, i in scene["interfaces"].items():
            p, axes = np.asarray(i["point"]), np.asarray(i["axes"])
            ax.scatter(*p, color="black", s=12)
            for j, col in enumerate("rgb"):
                ax.quiver(*p, *(arrow * axes[:, j]), color=col, linewidth=1.0)
        for c in scene["connections"]:
            if c["gap_m"] > GAP_TOL:
                a, b = np.asarray(c["point_a"]), np.asarray(c["point_b"])
                ax.plot(*np.array([a, b]).T, color="red", linewidth=2.5)
                ax.text(*(0.5 * (a + b)), f"gap {c['gap_m'] * 1e3:.1f} mm\n{c['a']} ↔ {c['b']}", color="red",
                        fontsize=8)
        for ld in scene["loads"]:
            if ld["direction"] is not None:
                p = np.asarray(ld["point"])
                ax.quiver(*p, *(2 * arrow * np.asarray(ld["direction"])), color="magenta", linewidth=2.0)
                ax.text(*(p + 2.2 * arrow * np.asarray(ld["direction"])), f"load {ld['name']}", color="magenta",
                        fontsize=8)
        _frame(ax, lo, hi, 1.1, (elev, azim))
        ax.set_title(f"{scene['system']}: {view} view (interface axes x red, y green, z blue; loads magenta)",
                     fontsize=9)
        ax.legend(loc="lower left", fontsize=7)
        path = os.path.join(out, f"view_{view}.png")
        save_figure(fig, path)
        plt.close(fig)
        names.append(os.path.basename(path))
    return names


def scene_figure(scene: dict):
    """The scene as a plotly figure (a scene from :func:`system_scene` or read back from scene.json): hover
    shows each interface's name and global reference point [m]."""
    import plotly.graph_objects as go

    traces = []
    lo, hi = np.asarray(scene["bounds"][0]), np.asarray(scene["bounds"][1])
    arrow = 0.06 * float(np.max(hi - lo) or 1.0)
    for name, c in scene["components"].items():
        pts, tri = np.asarray(c["points"]), np.asarray(c["triangles"], int)
        if c["glyph"] or len(tri) == 0:
            traces.append(go.Scatter3d(x=pts[:, 0], y=pts[:, 1], z=pts[:, 2], mode="markers+text",
                                       text=[name] * len(pts), marker={"size": 8, "symbol": "square"},
                                       name=f"{name} (no mesh)"))
        else:
            traces.append(go.Mesh3d(x=pts[:, 0], y=pts[:, 1], z=pts[:, 2], i=tri[:, 0], j=tri[:, 1], k=tri[:, 2],
                                    opacity=0.4, name=name, showlegend=True, hoverinfo="name",
                                    color=PALETTE[len(traces) % len(PALETTE)]))
    keys = list(scene["interfaces"])
    P = np.array([scene["interfaces"][k]["point"] for k in keys])
    traces.append(go.Scatter3d(x=P[:, 0], y=P[:, 1], z=P[:, 2], mode="markers", marker={"size": 3, "color": "black"},
                               name="interfaces", text=keys,
                               hovertemplate="%{text}<br>x %{x:.4f} m<br>y %{y:.4f} m<br>z %{z:.4f} m<extra></extra>"))
    for j, col in enumerate(("red", "green", "blue")):
        seg = []
        for k in keys:
            p, ax = np.asarray(scene["interfaces"][k]["point"]), np.asarray(scene["interfaces"][k]["axes"])
            seg += [p, p + arrow * ax[:, j], [np.nan] * 3]
        seg = np.array(seg, float)
        traces.append(go.Scatter3d(x=seg[:, 0], y=seg[:, 1], z=seg[:, 2], mode="lines", line={"color": col, "width": 4},
                                   name=f"interface {'xyz'[j]} axes", hoverinfo="skip"))
    for c in scene["connections"]:
        if c["gap_m"] > GAP_TOL:
            s = np.array([c["point_a"], c["point_b"]])
            traces.append(go.Scatter3d(x=s[:, 0], y=s[:, 1], z=s[:, 2], mode="lines", line={"color": "red", "width": 8},
                                       name=f"gap {c['gap_m'] * 1e3:.1f} mm: {c['a']} ↔ {c['b']}"))
    for ld in scene["loads"]:
        if ld["direction"] is not None:
            p, d = np.asarray(ld["point"]), np.asarray(ld["direction"])
            s = np.array([p, p + 2 * arrow * d])
            traces.append(go.Scatter3d(x=s[:, 0], y=s[:, 1], z=s[:, 2], mode="lines+text",
                                       text=["", f"load {ld['name']}"], line={"color": "magenta", "width": 6},
                                       name=f"load {ld['name']}"))
    fig = go.Figure(traces)
    fig.update_layout(title=f"{scene['system']} as placed", scene={"aspectmode": "data", "xaxis_title": "x [m]",
                                                                   "yaxis_title": "y [m]", "zaxis_title": "z [m]"},
                      height=700)
    return fig


def write_html(scene: dict, path: str) -> None:
    """The scene as one self-contained interactive HTML page (plotly, its JavaScript inlined: it opens
    offline)."""
    with atomic_path(path) as tmp:
        scene_figure(scene).write_html(tmp, include_plotlyjs=True, full_html=True)


def deflection(spec, f_hz: float, load: str | None = None, progress: bool = True) -> dict:
    """The operating deflection shape of a loaded system at one frequency [Hz] under one of its loads: per
    component its surface points (global, m) and their complex displacement (global axes, m, e^{+iωt}).

    A built-in kind with ``substructure(parameters)`` (the link arm, the ladder body, the test structure's
    parts) is reduced again keeping its basis Θ, the system is solved at ``f_hz`` with it, and the
    displacement of its mesh is recovered from its reduced coordinates, u = Θ q with the inner coordinates
    from Eq 4.9 (thesis Eq 4.8): exact on the reduction's own space, so its interface nodes move as the rigid
    bodies the coupled interface DOFs say. Any other component (a bushing, the floor-panel body with its
    cabin, a file, an FMU) shows the translation of its interfaces' reference points (``rigid``: True).
    """
    f, load = _shape_request(spec, f_hz, load)
    names = [ld.name for ld in spec.loads]
    ld = spec.loads[names.index(load)]
    spec.components[spec.receiver].ntf = None  # (the shape needs no targets)
    comps = make_components(spec, progress)
    meshes = {}
    try:
        for name, c in spec.components.items():
            module = BUILTIN.get(c.kind) if c.kind is not None else None
            got = (module.substructure(_build_parameters(module, c.parameters), name)
                   if hasattr(module, "substructure") else None)
            if got is not None:  # the same reduction, keeping its basis, with the file's tunables set as on it
                tunables = {k: v for k, v in c.parameters.items() if k not in module.PARAMETERS}
                comps[name].close()
                comps[name] = reduce_uci(got[0], got[1], name, keep_basis=True)
                if tunables:
                    comps[name].set_parameters(tunables)
                meshes[name] = got[0].model.mesh
        res = System(spec, comps, f_hz=np.array([f])).evaluate()
        out = {}
        for name, comp in comps.items():
            pl = spec.components[name].placement
            U = res.response.motion(name)[0, :, names.index(load)]  # global axes
            q_b = interface_transform(comp.interfaces, pl.R) @ U  # the component's own axes
            if name in meshes:
                q = comp.recover(f, q_b, None)
                if ld.component == name:  # its internal load, scaled as the system scales it
                    q = q + ld.factor(np.array([f]))[0] * comp.recover(f, np.zeros_like(q_b), ld.case)
                u = comp.displacement(q).reshape(-1, 3)
                surf = outer_surface(meshes[name])
                out[name] = {"points": pl.position + surf.points @ pl.R.T, "triangles": surf.triangles,
                             "displacement": u[surf.vertices] @ pl.R.T, "rigid": False,
                             "q_b": q_b, "nodes": surf.vertices}
            else:
                pts = np.array([pl.position + pl.R @ i.ref_point for i in comp.interfaces])
                disp = np.array([U[i.start:i.start + 3] for i in comp.interfaces])
                out[name] = {"points": pts, "triangles": np.zeros((0, 3), int), "displacement": disp, "rigid": True}
        return {"system": spec.name, "frequency_hz": f, "load": load, "components": out}
    finally:
        for c in comps.values():
            c.close()


def _shape_request(spec, f_hz, load: str | None) -> tuple[float, str]:
    """(frequency, load) of a deflection shape, checked: a frequency within the system's lines, one of its
    loads (None: the first)."""
    f_all = np.asarray(spec.frequencies, float)
    f = float(f_hz)
    if not (np.isfinite(f) and f_all[0] * (1 - 1e-12) <= f <= f_all[-1] * (1 + 1e-12)):
        raise InputError(f"--frequency {f:g} Hz: outside the system's lines {f_all[0]:g}–{f_all[-1]:g} Hz")
    names = [ld.name for ld in spec.loads]
    load = names[0] if load is None else load
    if load not in names:
        raise InputError(f"--load {load!r}: the system's loads are {', '.join(names)}")
    return f, load


def draw_deflection(shape: dict, out: str, frames: int = 16) -> list[str]:
    """``ods_iso.png`` (the shape at its largest, coloured by |u| [m], with a colour bar) and ``ods.gif`` (one
    period, ``frames`` frames), the deflection scaled so its largest is 8 % of the model's size."""
    from matplotlib import animation
    from matplotlib.colors import Normalize
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    plt = pyplot()
    comps = shape["components"]
    every = np.vstack([c["points"] for c in comps.values()])
    lo, hi = every.min(axis=0), every.max(axis=0)
    size = float(np.max(hi - lo)) or 1.0
    umax = max(float(np.abs(c["displacement"]).max(initial=0.0)) for c in comps.values()) or 1.0
    scale = 0.08 * size / umax
    mags = {n: np.linalg.norm(np.abs(c["displacement"]), axis=1) for n, c in comps.items()}
    norm = Normalize(0.0, max(float(m.max(initial=0.0)) for m in mags.values()) or 1.0)
    cmap = plt.get_cmap("viridis")
    fig = plt.figure(figsize=(10, 7))
    ax = fig.add_subplot(projection="3d")

    def draw(phase):
        ax.cla()
        for n, c in comps.items():
            moved = c["points"] + scale * np.real(c["displacement"] * np.exp(1j * phase))
            if c["rigid"]:
                ax.scatter(*moved.T, c=cmap(norm(mags[n])), s=40, marker="s")
                ax.text(*moved[0], f" {n} (interfaces)", fontsize=7)
                continue
            tri = np.asarray(c["triangles"])
            colour = cmap(norm(mags[n][tri].mean(axis=1)))
            ax.add_collection3d(Poly3DCollection(moved[tri], facecolors=colour, edgecolor="none"))
        _frame(ax, lo, hi, 1.15, VIEWS["iso"])
        ax.set_title(f"{shape['system']}: operating deflection at {shape['frequency_hz']:g} Hz, load "
                     f"{shape['load']} (×{scale:.3g})", fontsize=9)

    # the phase of the largest displacement, for the still picture
    big = max(comps.values(), key=lambda c: np.abs(c["displacement"]).max(initial=0.0))["displacement"]
    k = np.unravel_index(np.argmax(np.abs(big)), big.shape)
    draw(-float(np.angle(big[k])))
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, shrink=0.6, pad=0.12,
                 label="|u| [m] (amplitude)")
    save_figure(fig, os.path.join(out, "ods_iso.png"))
    writer = animation.PillowWriter(fps=8)
    with writer.saving(fig, os.path.join(out, "ods.gif"), dpi=80):  # (out: the command's staging folder)
        for j in range(frames):
            draw(2 * np.pi * j / frames)
            writer.grab_frame()
    plt.close(fig)
    return ["ods_iso.png", "ods.gif"]


def write_deflection(shape: dict, path: str) -> None:
    """The shape as HDF5: per component ``points`` [m], ``displacement`` (complex, m), ``triangles``."""
    import h5py

    with atomic_path(path) as tmp, h5py.File(tmp, "w") as h:
        h.attrs.update({"system": shape["system"], "frequency_hz": shape["frequency_hz"], "load": shape["load"],
                        "units": "m; displacement complex amplitude, e^{+i omega t}, global axes"})
        for n, c in shape["components"].items():
            g = h.create_group(n)
            g.attrs["rigid_interface_motion_only"] = bool(c["rigid"])
            g["points_m"], g["displacement_m"], g["triangles"] = c["points"], c["displacement"], c["triangles"]


def fixed_interface_modes(spec, component: str, count: int = 6) -> dict:
    """The first ``count`` inner modes of a system's component as its reduction keeps them (interfaces held,
    thesis Eq 4.2; with a static load-correction mode where the part has internal loads): per mode its
    frequency [Hz] and its shape on the part's surface (mass-normalised, component frame placed as in the
    system). Only a built-in part with ``substructure()`` has a mesh to show them on."""
    if component not in spec.components:
        raise InputError(f"component {component!r}: the system has {', '.join(spec.components)}")
    c = spec.components[component]
    module = BUILTIN.get(c.kind) if c.kind is not None else None
    got = (module.substructure(_build_parameters(module, c.parameters), component)
           if hasattr(module, "substructure") else None)
    if got is None:
        raise InputError(f"component {component!r} ({c.kind or 'a file or FMU'}): no FE mesh to show its modes on "
                         "(the link arm, the ladder body and the test structure's parts have one)")
    sub, limit = got
    red = reduce_uci(sub, limit, component, keep_basis=True)
    if red.n_modes == 0:
        raise InputError(f"component {component!r}: its reduction keeps no inner modes")
    count = min(int(count), red.n_modes)
    surf = outer_surface(sub.model.mesh)
    pl = c.placement
    shapes = []
    for k in range(count):
        q = np.zeros(red.n_dofs + red.n_modes)
        q[red.n_dofs + k] = 1.0
        shapes.append(red.displacement(q).real.reshape(-1, 3)[surf.vertices] @ pl.R.T)  # (real modes)
    return {"system": spec.name, "component": component,
            "frequency_hz": np.sqrt(np.maximum(red.omega2[:count], 0.0)) / (2 * np.pi),
            "points": pl.position + surf.points @ pl.R.T, "triangles": surf.triangles, "shapes": shapes,
            "vertices": surf.vertices, "interface_nodes": [i.nodes for i in sub.interfaces]}


@all_or_nothing
def modes(system: str, component: str, out: str, count: int = 6) -> list[str]:
    """``uci modes SYSTEM COMPONENT --out DIR``: ``modes.csv`` (mode, frequency [Hz]) and ``modes.png`` (each
    shape on the part's surface, coloured by its displacement magnitude)."""
    from matplotlib.colors import Normalize
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    if isinstance(count, bool) or not 1 <= int(count) <= 48:
        raise InputError(f"--count {count!r}: give 1 … 48 modes")
    m = fixed_interface_modes(load_system(system), component, count)
    write_csv(os.path.join(out, "modes.csv"), ["mode", "frequency_hz"],
              [[k + 1, f"{f:.6g}"] for k, f in enumerate(m["frequency_hz"])])
    plt = pyplot()
    n = len(m["shapes"])
    cols = min(n, 3)
    rows = -(-n // cols)
    fig = plt.figure(figsize=(4.2 * cols, 3.6 * rows))
    lo, hi = m["points"].min(axis=0), m["points"].max(axis=0)
    size = float(np.max(hi - lo)) or 1.0
    cmap = plt.get_cmap("viridis")
    for k, shape in enumerate(m["shapes"]):
        ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
        mag = np.linalg.norm(shape, axis=1)
        moved = m["points"] + 0.1 * size / (mag.max() or 1.0) * shape
        norm = Normalize(0.0, mag.max() or 1.0)
        tri = m["triangles"]
        ax.add_collection3d(Poly3DCollection(moved[tri], facecolors=cmap(norm(mag[tri].mean(axis=1))),
                                             edgecolor="none"))
        _frame(ax, lo, hi, 1.15, VIEWS["iso"])
        ax.set_title(f"mode {k + 1}: {m['frequency_hz'][k]:.1f} Hz", fontsize=9)
    fig.colorbar(plt.cm.ScalarMappable(norm=Normalize(0, 1), cmap=cmap), ax=fig.axes, shrink=0.5,
                 label="|u| / max |u| (mass-normalised shape)")
    fig.suptitle(f"{m['system']}: fixed-interface modes of {component} (interfaces held)", fontsize=10)
    save_figure(fig, os.path.join(out, "modes.png"))
    plt.close(fig)
    return [f"wrote {out}/: modes.csv, modes.png",
            f"{component}: " + ", ".join(f"{f:.1f}" for f in m["frequency_hz"]) + " Hz"]


@all_or_nothing
def show(system: str, out: str, progress: bool = True, frequency: float | None = None,
         load: str | None = None, fmu_dir: str | None = None) -> list[str]:
    """``uci show SYSTEM --out DIR [--frequency F [--load NAME]]``: ``scene.json``, the PNG views and
    ``system_view.html``; with ``frequency`` also the operating deflection shape (``ods.h5``, ``ods_iso.png``,
    ``ods.gif``); ``fmu_dir``: the built-in parts as their FMUs (drawn from the surface each carries); all or
    nothing."""
    spec = load_system(system)
    if fmu_dir is not None:
        use_fmus(spec, fmu_dir, system)
    if frequency is not None:  # checked before anything is built
        _shape_request(spec, frequency, load)
    scene = scene_of(spec, progress)
    write_scene(scene, os.path.join(out, "scene.json"))
    names = ["scene.json", *draw_views(scene, out)]
    write_html(scene, os.path.join(out, "system_view.html"))
    names.append("system_view.html")
    if frequency is not None:
        shape_spec = load_system(system)  # (deflection takes its own copy: it drops the receiver's targets)
        if fmu_dir is not None:
            use_fmus(shape_spec, fmu_dir, system)
        shape = deflection(shape_spec, frequency, load, progress)
        write_deflection(shape, os.path.join(out, "ods.h5"))
        names += ["ods.h5", *draw_deflection(shape, out)]
    names.append(provenance.write(out, provenance.system_inputs(spec)))
    lines = [f"wrote {out}/: {', '.join(names)}"]
    apart = gaps(scene)
    lines += [f"warning: {g} (uci run refuses this placement)" for g in apart]
    if not apart:
        lines.append(f"every connection's reference points meet (within {GAP_TOL:g} m)")
    return lines

