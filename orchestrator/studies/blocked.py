"""``uci tpa``: component-based TPA with blocked forces — a virtual test of the in-situ workflow.

1. The system is run with its own load: the "operational" responses at the indicator DOFs (on the passive
   side of the source's interfaces: the receiver, the mounts), with relative noise added per channel — or
   they are read from a measurement (``--responses``, :func:`read_responses`).
2. The blocked forces of the source component are identified from them, F_bl = Y⁺ u
   (:func:`components.tpa.identify_blocked_forces`: least squares, TSVD or Tikhonov; condition number and
   rank reported per line) and checked on held-out indicators (on-board validation).
3. They drive the system (and, with ``transfer``, another system with the same source: other bushings,
   another body) in place of the source's load: U = Y F_bl. Power and target SPL are compared with the
   direct FE answer of each assembly; the model's own blocked forces, −T of the source, give it exactly.

Files: ``blocked_forces.h5`` (identified and model F_bl, Y, u, per-line condition, rank, validation
error), ``identification.csv``, ``tpa_transfer.csv`` (per assembly and load: band power and target band
SPL, direct vs predicted, the difference in dB), ``blocked_forces.png``.
"""
from __future__ import annotations

import json

import numpy as np

from components.contract import DOF_NAMES
from components.errors import InputError
from components.tpa import band_level_db, identify_blocked_forces, relative_error, spl_db

from .. import insitu
from ..io import all_or_nothing, atomic_path, prepare_output_folder, save_figure, write_csv
from ..model import build_system
from ..plotting import pyplot


def _band_db(f, P) -> float:
    """Band power [dB re 1 pW] of a power spectrum (W per line)."""
    return float(10 * np.log10(max(np.sum(np.abs(P)), 1e-300) / 1e-12))


def _assembly_rows(label, f, direct, predicted) -> list[list]:
    rows = []
    for li, load in enumerate(direct.loads):
        a, b = _band_db(f, direct.power_total[:, li]), _band_db(f, predicted.power_total[:, li])
        rows.append([label, load, "power_db_re_1pw", a, b, b - a])
        if direct.ntf is not None:
            pa, pb = direct.target_pressure()[0], predicted.target_pressure()[0]
            for t, target in enumerate(direct.targets):
                x, y = (float(band_level_db(spl_db(p[:, t, li]))) for p in (pa, pb))
                rows.append([label, load, f"{target}_spl_db", x, y, y - x])
    return rows


@all_or_nothing
def run_study(system: str, source: str, indicators, out: str, validate=(), noise: float = 0.0, seed: int = 0,
              method: str = "tikhonov", reg: float = 0.1, transfer: str | None = None,
              progress: bool = True, responses: str | None = None, frfs: str | None = None) -> list[str]:
    """The in-situ blocked-force chain on ``system`` (see the module docstring); ``responses``: measured
    operational responses (:func:`read_responses`) instead of the synthesised ones; ``frfs``: measured
    indicator FRFs (:func:`read_frfs`) instead of the model's. Returns report lines."""

    if not (np.isfinite(noise) and noise >= 0):
        raise InputError(f"--noise {noise!r}: a relative noise level ≥ 0 (0.01 = 1 % of each channel's RMS)")
    if not indicators:
        raise InputError("--indicators: give the indicator DOFs (COMPONENT.INTERFACE[.DOF], comma-separated)")
    model = build_system(system, progress=progress)
    other = None
    try:
        if source not in model.components:
            raise InputError(f"--source {source!r} is not a component of {model.spec.name!r} "
                             f"({', '.join(model.components)})")
        if source == model.spec.receiver:
            raise InputError(f"--source {source!r} is the receiver: the source is the active component")
        others = [ld.name for ld in model.spec.loads if ld.component != source]
        if others:
            raise InputError(f"load(s) {others} act on other components than the source {source!r}: the indicator "
                             "responses would carry them, and blocked forces describe one source")
        rows_i = np.concatenate([insitu.dofs(model, r) for r in indicators])
        rows_v = np.concatenate([insitu.dofs(model, r) for r in validate]) if validate else np.zeros(0, int)
        if np.intersect1d(rows_i, rows_v).size or len(np.unique(rows_i)) < len(rows_i):
            raise InputError("--indicators/--validate: a DOF is given twice (connected interfaces share their DOFs)")
        if transfer is not None:
            other = build_system(transfer, progress=progress)
            _same_source(model, other, source, transfer)
        measured = None if responses is None else read_responses(responses, model.f_hz,
                                                                 [ld.name for ld in model.spec.loads])
        if measured is not None:
            _rows(measured, responses, list(indicators) + list(validate), model)  # every DOF is there
        frf = None if frfs is None else read_frfs(frfs, model, source)
        if frf is not None:
            _rows(frf, frfs, list(indicators) + list(validate), model, "--frfs", "FRF row")
        prepare_output_folder(out)
        direct = model.evaluate()
        F_model = insitu.blocked_forces(model, source)
        Yi = (insitu.receptance(model, source, indicators) if frf is None
              else _rows(frf, frfs, indicators, model, "--frfs", "FRF row"))
        ui = direct.U[:, rows_i]
        rng = np.random.default_rng(seed)

        def noisy(u):
            rms = np.sqrt(np.mean(np.abs(u) ** 2, axis=0, keepdims=True))
            return u + noise * rms * (rng.normal(size=u.shape) + 1j * rng.normal(size=u.shape)) / np.sqrt(2)

        f = model.f_hz
        if measured is not None:  # measured: the model gives the FRFs and the comparison only
            ui_n = _rows(measured, responses, indicators, model)
        else:
            ui_n = noisy(ui)
        ident = identify_blocked_forces(Yi, ui_n, method, reg)
        val = val_plain = None
        if validate:
            Yv = (insitu.receptance(model, source, validate) if frf is None
                  else _rows(frf, frfs, validate, model, "--frfs", "FRF row"))
            uv = _rows(measured, responses, validate, model) if measured is not None else noisy(direct.U[:, rows_v])
            val = relative_error(Yv, ident.F, uv)
            try:  # the plain inverse for comparison; undefined where the set is rank-deficient
                plain = ident if method == "none" else identify_blocked_forces(Yi, ui_n, "none")
                val_plain = relative_error(Yv, plain.F, uv)
            except InputError:
                val_plain = np.full(len(f), np.nan)
        rows = _assembly_rows(model.spec.name, f, direct, insitu.evaluate_blocked(model, source, ident.F))
        if other is not None:
            rows += _assembly_rows(other.spec.name, other.f_hz, other.evaluate(),
                                   insitu.evaluate_blocked(other, source, ident.F))
        write_csv(f"{out}/tpa_transfer.csv", ["assembly", "load", "quantity", "direct", "from_blocked_forces",
                                              "difference_db"], rows)
        header = ["frequency_hz", "condition_number", "rank", "f_bl_error_rel"]
        err = np.linalg.norm(ident.F - F_model, axis=(1, 2)) / np.maximum(np.linalg.norm(F_model, axis=(1, 2)), 1e-300)
        cols = [f, ident.condition, ident.rank, err]
        if validate:
            header += ["validation_error_rel", "validation_error_rel_plain_inverse"]
            cols += [val, val_plain]
        write_csv(f"{out}/identification.csv", header, np.column_stack(cols).tolist())
        _write_h5(out, model, source, indicators, validate, ident, F_model, Yi, ui_n, val, noise, seed)
        _figure(out, f, ident, err, val, val_plain)
    finally:
        model.close()
        if other is not None:
            other.close()
    lines = [f"wrote {out}/: blocked_forces.h5, identification.csv, tpa_transfer.csv, blocked_forces.png",
             f"{len(rows_i)} indicator DOFs for {ident.F.shape[1]} unknowns; condition number "
             f"{ident.condition.min():.3g}–{ident.condition.max():.3g}; {method} (reg {reg}), noise {noise:g}"]
    if validate:
        plain_text = (f"{np.median(val_plain):.3g}" if np.all(np.isfinite(val_plain)) else
                      "undefined: rank-deficient lines")
        lines.append(f"validation on {len(rows_v)} held-out DOFs: median relative error {np.median(val):.3g} "
                     f"({method}) vs {plain_text} (plain inverse)")
    lines += [f"  {a} {ld} {q}: direct {x:.2f}, from blocked forces {y:.2f} ({d:+.2f} dB)" for a, ld, q, x, y, d in rows]
    return lines


def _dof_names(model, refs) -> list[str]:
    """Every DOF of the indicator references, as COMPONENT.INTERFACE.DOF."""

    out = []
    for r in refs:
        out += [r] if r.count(".") == 2 else [f"{r}.{d}" for d in DOF_NAMES]
    return out


def _read_dof_table(path, option: str, dataset: str, columns_attr: str, columns: list, label: str, f_hz,
                    what: str) -> dict:
    """{indicator DOF: (n_f, n_columns)} of an HDF5 table: ``frequency_hz`` (the system's lines), complex
    ``dataset`` (n_f, m, n_columns), attributes ``dofs`` (JSON list, the DOF of each row) and
    ``columns_attr`` (JSON list that must equal ``columns``); every mismatch is one message."""

    import h5py

    try:
        with h5py.File(path, "r") as h:
            f, X = np.atleast_1d(h["frequency_hz"][()]), h[dataset][()]
            dofs, cols = json.loads(h.attrs["dofs"]), json.loads(h.attrs[columns_attr])
    except (OSError, KeyError, ValueError, TypeError) as exc:
        raise InputError(f"{option} {path}: not a {what} file (frequency_hz, {dataset}, attributes dofs and "
                         f"{columns_attr}): {exc}") from None
    if len(f) != len(f_hz) or not np.allclose(f, f_hz):
        raise InputError(f"{option} {path}: its {len(f)} lines are not the system's {len(f_hz)} "
                         f"({f_hz[0]:g}–{f_hz[-1]:g} Hz)")
    if list(cols) != list(columns):
        raise InputError(f"{option} {path}: {columns_attr} {list(cols)[:3]}…; expected {label} {list(columns)[:3]}… "
                         "in that order")
    if X.shape != (len(f), len(dofs), len(columns)):
        raise InputError(f"{option} {path}: {dataset} has shape {X.shape}, expected ({len(f)}, {len(dofs)}, "
                         f"{len(columns)})")
    if not np.all(np.isfinite(X)):
        k, j = np.argwhere(~np.isfinite(X))[0][:2]
        raise InputError(f"{option} {path}: non-finite {what} of {dofs[j]} at {f[k]:g} Hz")
    return {d: X[:, k, :] for k, d in enumerate(dofs)}


def read_responses(path, f_hz, loads) -> dict:
    """Measured operational responses (HDF5): ``frequency_hz`` (the system's lines), complex
    ``response_m`` (n_f, m, n_loads) [m, rad; global axes], attributes ``dofs`` (JSON list of
    COMPONENT.INTERFACE.DOF, one per row) and ``loads`` (JSON list, the system's load names)."""
    return _read_dof_table(path, "--responses", "response_m", "loads", list(loads), "the system's loads", f_hz,
                           "response")


def read_frfs(path, model, source: str) -> dict:
    """Measured indicator FRFs (HDF5): ``frequency_hz`` (the system's lines), complex ``frf_m_per_n``
    (n_f, m, n) [m/N, m/(N·m), rad/N, rad/(N·m); global axes], attributes ``dofs`` (JSON list, the
    indicator DOF of each row) and ``inputs`` (JSON list, SOURCE.INTERFACE.DOF of each column: all six
    DOFs of every interface of the source, in its interface order)."""
    expected = _dof_names(model, [f"{source}.{i.name}" for i in model.components[source].interfaces])
    return _read_dof_table(path, "--frfs", "frf_m_per_n", "inputs", expected, "the source's DOFs", model.f_hz, "FRF")


def _rows(measured: dict, path, refs, model, option: str = "--responses", kind: str = "response") -> np.ndarray:
    names = _dof_names(model, refs)
    missing = [n for n in names if n not in measured]
    if missing:
        raise InputError(f"{option} {path}: no {kind} for {missing[:3]}{' …' if len(missing) > 3 else ''} (every "
                         "indicator and validation DOF is needed)")
    return np.stack([measured[n] for n in names], axis=1)


def _same_source(a, b, source, where) -> None:
    """Blocked forces move with their source: the other system must hold the same component, placed alike."""
    if source not in b.components:
        raise InputError(f"--transfer {where}: has no component {source!r} (the source)")
    ia = [(i.name, tuple(np.round(i.ref_point, 9))) for i in a.components[source].interfaces]
    ib = [(i.name, tuple(np.round(i.ref_point, 9))) for i in b.components[source].interfaces]
    pa, pb = a.placements[source], b.placements[source]
    if ia != ib or not (np.allclose(pa.position, pb.position) and np.allclose(pa.angles_deg, pb.angles_deg)):
        raise InputError(f"--transfer {where}: its {source!r} differs in interfaces or placement; blocked forces "
                         "are given at the source's interfaces in global axes")
    if not np.array_equal(a.f_hz, b.f_hz) or [ld.name for ld in a.spec.loads] != [ld.name for ld in b.spec.loads]:
        raise InputError(f"--transfer {where}: needs the same frequencies and loads as the identified system")


def _write_h5(out, model, source, indicators, validate, ident, F_model, Y, u, val, noise, seed) -> None:
    import h5py

    with atomic_path(f"{out}/blocked_forces.h5") as tmp:
        with h5py.File(tmp, "w") as h:
            h.attrs["system"] = model.spec.path
            h.attrs["source"] = source
            h.attrs["indicators"] = np.array(list(indicators), dtype="S")
            h.attrs["validate"] = np.array(list(validate), dtype="S")
            h.attrs["method"], h.attrs["reg"], h.attrs["noise"], h.attrs["seed"] = ident.method, ident.reg, noise, seed
            h.attrs["loads"] = np.array([ld.name for ld in model.spec.loads], dtype="S")
            h.attrs["axes"] = "global; forces N (ux, uy, uz rows), moments N m (rx, ry, rz rows) at each interface"
            h["frequency_hz"] = model.f_hz
            h["blocked_force_identified"] = ident.F
            h["blocked_force_model"] = F_model
            h["indicator_frf_m_per_n"] = Y
            h["indicator_response_m"] = u
            h["condition_number"] = ident.condition
            h["rank"] = ident.rank
            if val is not None:
                h["validation_error_rel"] = val


def _figure(out, f, ident, err, val, val_plain) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(7, 6.5), sharex=True)
    axes[0].semilogy(f, ident.condition, "k")
    axes[0].set_ylabel("condition number (scaled FRFs)")
    axes[0].set_title(f"blocked-force identification: {ident.method}, reg {ident.reg}")
    axes[0].grid(True, which="both", alpha=0.3)
    axes[1].semilogy(f, np.maximum(err, 1e-16), label="F_bl vs the model's −T")
    if val is not None:
        axes[1].semilogy(f, np.maximum(val, 1e-16), label="held-out indicators")
        axes[1].semilogy(f, np.maximum(val_plain, 1e-16), ":", label="held-out, plain inverse")
    axes[1].set_xlabel("frequency [Hz]")
    axes[1].set_ylabel("relative error")
    axes[1].grid(True, which="both", alpha=0.3)
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, f"{out}/blocked_forces.png")
    plt.close(fig)
