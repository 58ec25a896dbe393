"""CMS study on the test structure of thesis Fig 4.2: Fig 4.3 (response) and Fig 4.4 (accuracy).

For each relative Young's modulus E_rel = E_soft/E_steel of the blocks, the response of the
cross (substructure 3) — the spatial RMS of its displacement magnitude,

    r(ω) = sqrt( ∫_Ω₃ ρ|u|² dV / m₃ ) = sqrt( uᴴ M₃ u / m₃ ),

(mass-weighted, so independent of the mesh; in reduced coordinates qᴴ W q / m₃) — is computed by
the direct FE solution and by classic CB and CB-UCI, each with all inner modes and with the
modes below 2 × f_max. The relative difference over a band B is

    ε_B = sqrt( Σ_{f∈B} (r_method − r_direct)² / Σ_{f∈B} r_direct² ),

bands low (0, 100], mid (100, 600], high (600, 1000] Hz (thesis §4.3.2), sampled on a uniform grid of
``df`` (1 Hz; ``--quick`` 4 Hz) from df to 1000 Hz. A log/linear grid (40 log-spaced lines
over 1–100 Hz, 160 linear over 100–1000 Hz; quick 15 and 40) is evaluated too and its band errors are
written alongside (``rel_diff_log_grid``), to show how much the ordering depends on where the lines fall.

``layout`` selects the test structure's blocks on the arms' end faces or on their upper faces
(:mod:`components.parts.cross_structure`); every output file name carries it. The rigid-interface
residual of the direct solution on the cross's interfaces (:func:`rigid_interface_residual`) measures
how far the exact interface motion is from the six rigid motions CB-UCI assumes (Ψ_Σ of Eq 4.5).
"""
from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass

import numpy as np

from components.coupling import Coupling
from components.errors import InputError
from components.fe.interfaces import rigid_modes
from components.parts import cross_structure as ts
from components.reduction import craig_bampton, frequency_response

from ..io import all_or_nothing, atomic_path, prepare_output_folder, save_figure, write_csv
from ..plotting import pyplot
from ..report import write_report

LAYOUTS = ts.LAYOUTS  # where the blocks bond onto the arms: "end" faces or "side" (upper) faces

BANDS = {"low": (0.0, 100.0), "mid": (100.0, 600.0), "high": (600.0, 1000.0)}
F_MAX = 1000.0
STEEL_PARTS = ("sub1", "sub3", "sub5", "sub7")


@dataclass(frozen=True)
class StudySettings:
    """Mesh, E_rel sweep, frequency grid, mode set and layout of one study.

    Attributes
    ----------
    df : float
        Step of the uniform frequency grid df, 2·df, …, 1000 Hz the band errors are taken on.
    n_low, n_high : int
        A log/linear grid, the sensitivity check: log-spaced lines over 1–100 Hz, linear over 100–1000 Hz.
    mode_factor : float
        Truncated set: inner modes below mode_factor × f_max.
    layout : ``"end"`` or ``"side"``
        Where the blocks sit (:func:`components.parts.cross_structure.boxes`).
    """

    h: tuple | float
    order: int
    e_rels: tuple
    df: float
    n_low: int
    n_high: int
    mode_factor: float = 2.0
    layout: str = "end"

    @property
    def grid(self) -> np.ndarray:
        """The uniform grid the band errors are taken on."""
        return self.df * np.arange(1, int(round(F_MAX / self.df)) + 1)

    @property
    def log_grid(self) -> np.ndarray:
        """The log/linear grid of the sensitivity check."""
        return np.unique(np.r_[np.geomspace(1.0, 100.0, self.n_low), np.linspace(100.0, F_MAX, self.n_high)])

    @property
    def frequencies(self) -> np.ndarray:
        """Every line computed: the union of both grids."""
        return np.unique(np.r_[self.grid, self.log_grid])


QUICK = StudySettings(h=0.02, order=2, e_rels=tuple(10.0 ** np.arange(-6, 1)), df=4.0, n_low=15, n_high=40)
DEFAULT = StudySettings(h=0.015, order=2, e_rels=tuple(10.0 ** np.arange(-6, 1)), df=1.0, n_low=40, n_high=160)


def band_rel_diff(f, r, r_ref) -> dict[str, float]:
    """ε_B = sqrt(Σ_B (r − r_ref)² / Σ_B r_ref²) per band of :data:`BANDS` (NaN for a band without lines)."""
    out = {}
    for name, sel in _band_lines(f).items():
        if not sel.any():  # no line in this band
            out[name] = float("nan")
            continue
        out[name] = float(np.sqrt(np.sum((r[sel] - r_ref[sel]) ** 2) / np.sum(r_ref[sel] ** 2)))
    return out


def _band_lines(f) -> dict[str, np.ndarray]:
    return {name: ((f > lo) & (f <= hi) if lo > 0 else (f <= hi)) for name, (lo, hi) in BANDS.items()}


def rigid_interface_residual(structure, f, u) -> dict[str, float]:
    """How far the cross's interfaces deform in the direct solution, per band.

    For each interface Σ of the cross, the nodal motion u_Σ(ω) is split into its least-squares rigid
    part R R⁺ u_Σ (R: the six rigid motions about the reference point, CB-UCI's Ψ_Σ in Eq 4.5) and the
    rest; the residual over a band B is

        ρ_B = sqrt( Σ_{f∈B} Σ_Σ |u_Σ − R R⁺ u_Σ|² / Σ_{f∈B} Σ_Σ |u_Σ|² ),

    0 for an interface that moves rigidly (CB-UCI exact on that side), of order 1 for one that
    deforms as much as it moves.

    Parameters
    ----------
    structure : CrossStructure
        Its direct model must share the substructures' interface nodes (conforming meshes).
    f : (n_f,) array
        Frequencies [Hz].
    u : (n_f, ndof) array
        Direct solution on ``structure.full``.
    """

    full = structure.full
    num, den = np.zeros(len(f)), np.zeros(len(f))
    for iface in structure.substructures["sub3"].interfaces:
        nodes = full.nodes_at(structure.substructures["sub3"].model.nodes[iface.nodes])
        R = rigid_modes(full.nodes[nodes], iface.ref_point, iface.axes)
        ui = u[:, full.dofs_of(nodes)]
        rest = ui - (ui @ np.linalg.pinv(R).T) @ R.T
        num += np.sum(np.abs(rest) ** 2, axis=1)
        den += np.sum(np.abs(ui) ** 2, axis=1)
    return {name: float(np.sqrt(num[sel].sum() / den[sel].sum())) if sel.any() else float("nan")
            for name, sel in _band_lines(f).items()}


def run(settings: StudySettings, progress: bool = True):
    """Compute responses, band errors and interface residuals.

    Returns
    -------
    f : array
        Every line computed (:attr:`StudySettings.frequencies`).
    responses : dict
        responses[(method, modes, e_rel)] = r(f); method ``"direct"`` with modes ``"-"``.
    rows : list
        cms_study.csv rows: layout, method, modes, e_rel, band, ε_B on the uniform grid, ε_B on the log grid.
    residual_rows : list
        interface_residual.csv rows: layout, e_rel, band, ρ_B on the uniform grid.
    """
    from tqdm import tqdm

    f = settings.frequencies
    on_grid = np.isin(f, settings.grid)
    on_log = np.isin(f, settings.log_grid)
    structure = ts.build(h=settings.h, order=settings.order, e_rel=settings.e_rels[0], layout=settings.layout)
    mass = structure.cross_mass
    Mc = structure.full.region_mass(["sub3"])
    variants = [(m, k) for m in ("cb", "uci") for k in ("all", "truncated")]
    total = len(settings.e_rels) * (len(f) + len(variants))
    bar = tqdm(total=total, desc=f"cms-study {settings.layout}", unit="step", disable=not progress)
    cache, inner = {}, {}

    def reduce(name, method, modes):
        sub = structure.substructures[name]
        iface = "nodal" if method == "cb" else "uci"
        kw = dict(keep_basis=False, inner_cache=inner)
        if modes == "all":
            return craig_bampton(sub, iface, modes="all", **kw)
        return craig_bampton(sub, iface, modes=None, freq_limit=settings.mode_factor * F_MAX, **kw)

    responses, rows, residual_rows = {}, [], []
    for e_rel in settings.e_rels:
        structure.set_e_rel(e_rel)
        bar.set_postfix_str(f"E_rel={e_rel:.0e} direct")
        u = frequency_response(structure.full, structure.full_fixed, f, structure.full_load,
                               progress=bar.update)
        r_dir = np.sqrt(np.maximum(np.real(np.einsum("fi,fi->f", np.conj(u), (Mc @ u.T).T)), 0) / mass)
        responses[("direct", "-", e_rel)] = r_dir
        for band, rho in rigid_interface_residual(structure, f[on_grid], u[on_grid]).items():
            residual_rows.append((settings.layout, f"{e_rel:.6g}", band, f"{rho:.6e}"))
        del u
        for method, modes in variants:
            bar.set_postfix_str(f"E_rel={e_rel:.0e} {method}/{modes}")
            red = {}
            for name in structure.substructures:
                key = (name, method, modes)
                if name in STEEL_PARTS:  # steel parts do not depend on E_rel: reduce once
                    if key not in cache:
                        cache[key] = reduce(name, method, modes)
                    red[name] = cache[key]
                else:
                    red[name] = reduce(name, method, modes)
            res = Coupling(red, structure.connections).response(f, "F")
            qs = res.component_coordinates("sub3")
            r = np.array([red["sub3"].mass_matrix_rms(q, mass) for q in qs])
            responses[(method, modes, e_rel)] = r
            uniform = band_rel_diff(f[on_grid], r[on_grid], r_dir[on_grid])
            logarithmic = band_rel_diff(f[on_log], r[on_log], r_dir[on_log])
            for band in BANDS:
                rows.append((settings.layout, method, modes, f"{e_rel:.6g}", band,
                             f"{uniform[band]:.6e}", f"{logarithmic[band]:.6e}"))
            bar.update(1)
    bar.close()
    return f, responses, rows, residual_rows


HEADER = ["layout", "method", "modes", "e_rel", "band", "rel_diff", "rel_diff_log_grid"]
RESIDUAL_HEADER = ["layout", "e_rel", "band", "residual"]


def output_names(layout: str) -> dict[str, str]:
    """The output files of one layout: every name carries the layout, so two layouts never mix."""
    return {"csv": f"cms_study_{layout}.csv", "png": f"cms_study_{layout}.png", "h5": f"cms_study_{layout}.h5",
            "response": f"response_{layout}.png", "residual": f"interface_residual_{layout}.csv"}


def write_outputs(out: str, f, responses, rows, settings: StudySettings, residual_rows=()) -> None:
    import h5py

    plt = pyplot()
    names = output_names(settings.layout)
    os.makedirs(out, exist_ok=True)
    write_csv(os.path.join(out, names["csv"]), HEADER, rows)
    write_csv(os.path.join(out, names["residual"]), RESIDUAL_HEADER, residual_rows)
    with atomic_path(os.path.join(out, names["h5"])) as tmp:
        with h5py.File(tmp, "w") as h5:
            h5["frequency_hz"] = f
            h5["grid_hz"] = settings.grid
            h5["log_grid_hz"] = settings.log_grid
            h5.attrs["response"] = "spatial RMS displacement magnitude of substructure 3 [m]"
            h5.attrs["layout"] = settings.layout
            h5.attrs["df_hz"] = settings.df
            h5.attrs["h"] = np.atleast_1d(settings.h)
            h5.attrs["order"] = settings.order
            for (method, modes, e_rel), r in responses.items():
                h5[f"response/{method}/{modes}/e_rel_{e_rel:.0e}"] = r

    # Fig 4.3: direct response for several E_rel, on the uniform grid
    grid = np.isin(f, settings.grid)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for e_rel in settings.e_rels:
        if np.isclose(np.log10(e_rel) % 2, 0) or e_rel == settings.e_rels[-1]:
            r = responses[("direct", "-", e_rel)]
            ax.semilogx(f[grid], 20 * np.log10(r[grid] / 1e-12), label=f"$E_{{rel}}$ = {e_rel:.0e}")
    ax.set_xlabel("Frequency [Hz]")
    ax.set_ylabel("Displacement [dB re. 1 pm]")
    ax.set_title(f"Response of substructure 3 (direct FE, {settings.layout} layout), cf. thesis Fig 4.3")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    save_figure(fig, os.path.join(out, names["response"]))
    plt.close(fig)

    # Fig 4.4: relative difference vs E_rel, per band, CB dashed / UCI solid
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=True)
    e = np.array(settings.e_rels)
    colors = {"low": "C0", "mid": "C1", "high": "C2"}
    for ax, modes in zip(axes, ("all", "truncated")):
        for method, ls in (("cb", "--"), ("uci", "-")):
            for band in BANDS:
                y = [float(rw[5]) for rw in rows if rw[1] == method and rw[2] == modes and rw[4] == band]
                ax.loglog(e, np.maximum(y, 1e-16), ls, marker="o", ms=3, color=colors[band],
                          label=f"{'C&B' if method == 'cb' else 'UCI'} {band}")
        ax.axhline(0.01, color="k", lw=0.6, alpha=0.5)
        ax.set_xlabel("Relative Young's modulus $E_{rel}$ [-]")
        ax.set_title(f"{'all inner modes' if modes == 'all' else f'inner modes < {settings.mode_factor:g}·f_max'}")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("Relative difference to direct FE [-]")
    axes[1].legend(fontsize=8, ncol=2)
    fig.suptitle(f"CB and CB-UCI vs direct FE, {settings.layout} layout, {settings.df:g} Hz grid, cf. thesis Fig 4.4")
    fig.tight_layout()
    save_figure(fig, os.path.join(out, names["png"]))
    plt.close(fig)


@all_or_nothing
def run_study(out: str, quick: bool = False, mode_factor: float | None = None, progress: bool = True,
              layout: str = "end", df: float | None = None, e_rels=None, report: bool = False) -> list[str]:
    """``uci cms-study``: compute and write the study of one layout (with ``report`` also ``report.html``:
    :func:`orchestrator.report.write_report`); returns the report lines.

    Parameters
    ----------
    out : str
        Output folder.
    quick : bool
        :data:`QUICK` settings (20 mm mesh, 4 Hz grid) instead of :data:`DEFAULT` (15 mm, 1 Hz).
    mode_factor : float, optional
        Truncated set: inner modes below mode_factor × 1000 Hz.
    progress : bool
        Show a progress bar.
    layout : ``"end"`` or ``"side"``
        Where the blocks sit on the arms.
    df : float, optional
        Step of the uniform grid [Hz], overriding the settings' (1000 / df must be an integer).
    e_rels : sequence of float, optional
        The E_rel values, overriding the sweep 1e-6 … 1.

    Returns
    -------
    list of str
        Report lines: the worst band relative difference per method and mode set (over E_rel ≤ 1e-3 and
        overall) on the uniform grid, and the cross's rigid-interface residual at the softest E_rel.
        Written: cms_study_LAYOUT.csv/.png/.h5, response_LAYOUT.png, interface_residual_LAYOUT.csv.
    """
    prepare_output_folder(out)
    settings = QUICK if quick else DEFAULT
    if layout not in ts.LAYOUTS:
        raise InputError(f"--layout {layout}: choose one of {', '.join(ts.LAYOUTS)}")
    settings = dataclasses.replace(settings, layout=layout)
    if df is not None:
        n = F_MAX / df if df > 0 else 0.0
        if not (n >= 1 and abs(n - round(n)) < 1e-9):
            raise InputError(f"--df {df}: must divide {F_MAX:g} Hz into a whole number of steps")
        settings = dataclasses.replace(settings, df=float(df))
    if e_rels is not None:
        e_rels = tuple(sorted(float(e) for e in e_rels))
        if not e_rels or e_rels[0] <= 0:
            raise InputError(f"--e-rel {' '.join(map(str, e_rels))}: give values > 0")
        settings = dataclasses.replace(settings, e_rels=e_rels)
    if mode_factor is not None:
        if not mode_factor > 0:
            raise InputError(f"--mode-factor {mode_factor}: must be > 0")
        settings = dataclasses.replace(settings, mode_factor=mode_factor)
    f, responses, rows, residual_rows = run(settings, progress=progress)
    write_outputs(out, f, responses, rows, settings, residual_rows)
    if report:
        write_report(out)
    soft, overall = {}, {}
    for _layout, method, modes, e, _band, err, _err_log in rows:
        key = (method, modes)
        overall[key] = max(overall.get(key, 0.0), float(err))
        if float(e) <= 1e-3:
            soft[key] = max(soft.get(key, 0.0), float(err))
    names = output_names(layout)
    lines = [f"wrote {out}/{', '.join(list(names.values()) + (['report.html'] if report else []))}",
             f"{layout} layout, band errors on a {settings.df:g} Hz grid ({len(settings.grid)} lines)",
             "worst band relative difference to direct FE:   E_rel <= 1e-3   all E_rel"]
    for key, err in overall.items():
        lines.append(f"  {key[0]:>3} {key[1]:>9} inner modes {soft.get(key, float('nan')):16.2e} {err:11.2e}")
    e0 = settings.e_rels[0]
    rho = {band: float(r) for _l, e, band, r in residual_rows if np.isclose(float(e), e0)}
    lines.append(f"rigid-interface residual of the cross at E_rel = {e0:.0e}: "
                 + ", ".join(f"{b} {v:.2e}" for b, v in rho.items()))
    return lines
