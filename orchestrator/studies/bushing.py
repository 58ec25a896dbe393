"""A rubber bushing's dynamic stiffness vs frequency: axial, radial, torsion and conical terms."""
from __future__ import annotations

import numpy as np

from components.checks import passivity, reciprocity
from components.coupling import Placement, check_angles, rotate
from components.errors import InputError
from components.fe import rubber
from components.parts.bushing import TERMS, Bushing

from ..io import all_or_nothing, frequency_grid, parse_range, prepare_output_folder, save_figure, write_csv
from ..plotting import pyplot

COLUMNS = ("axial", "radial", "torsion", "conical")
UNITS = {"axial": "N/m", "radial": "N/m", "torsion": "N·m/rad", "conical": "N·m/rad"}


def unit_tag(unit: str) -> str:
    """A unit as a column-name suffix: N/m → N_per_m, N·m/rad → Nm_per_rad."""
    return unit.replace("·", "").replace("/", "_per_")


def rubber_model(shear_modulus=None, loss_factor=None, zener=None, dma=None, poisson=None, density=None):
    """The rubber of ``uci bushing``: constant loss (G, η), fractional Zener ("G0,GINF,TAU,ALPHA"), a DMA
    table, or the default compound — with optional Poisson's ratio and density."""
    common = {}
    if density is not None:
        common["rho"] = density
    if poisson is not None:
        common["nu"] = poisson
    if loss_factor is not None and shear_modulus is None:
        raise InputError("--loss-factor goes with --shear-modulus")
    if shear_modulus is not None:
        eta = 0.1 if loss_factor is None else loss_factor
        return rubber.ConstantLoss(name="constant loss", G=shear_modulus, eta=eta, **common)
    if zener is not None:
        try:
            G0, Ginf, tau, alpha = (float(x) for x in zener.split(","))
        except ValueError:
            raise InputError(f"--zener {zener!r}: expected four numbers G0,GINF,TAU,ALPHA") from None
        return rubber.FractionalZener(name="fractional Zener", G0=G0, Ginf=Ginf, tau=tau, alpha=alpha, **common)
    if dma is not None:
        return rubber.TabulatedShear.from_csv(dma, **common)
    base = rubber.default_rubber()
    return base if not common else rubber.FractionalZener(
        name=base.name, G0=base.G0, Ginf=base.Ginf, tau=base.tau, alpha=base.alpha, **common)


@all_or_nothing
def stiffness_table(inner_radius: float, outer_radius: float, length: float, out: str, material=None,
                    fmin: float = 1.0, fmax: float = 500.0, df: float = 1.0, n_radial: int = 6,
                    progress: bool = True) -> list[str]:
    """``uci bushing``: the inner-sleeve driving-point terms vs frequency (bushing_stiffness.csv/.png);
    returns the report lines."""

    plt = pyplot()
    material = material or rubber.default_rubber()
    f = frequency_grid(fmin, fmax, df, "--fmin/--fmax/--df")
    material.shear_modulus(f)  # a table that does not cover the band fails before any FE work
    bush = Bushing(inner_radius, outer_radius, length, material, n_radial=n_radial)
    prepare_output_folder(out)
    D, _ = bush.dynamic_stiffness(f, progress=progress)
    reciprocity(D, tol=1e-8).require()
    passivity(D, tol=1e-8).require()
    terms = {k: D[:, i, j] for k, (i, j) in TERMS.items()}
    header = ["frequency_hz"] + [f"{k}_{p}_{unit_tag(UNITS[k])}" for k in COLUMNS for p in ("re", "im")]
    rows = np.column_stack([f] + [part(terms[k]) for k in COLUMNS for part in (np.real, np.imag)])
    write_csv(f"{out}/bushing_stiffness.csv", header, rows.tolist())

    fig, ax = plt.subplots(2, 4, figsize=(14, 6), sharex=True)
    for c, k in enumerate(COLUMNS):
        d = terms[k]
        ax[0, c].semilogy(f, np.abs(d))
        ax[0, c].set_title(f"{k} [{UNITS[k]}]")
        ax[1, c].plot(f, np.degrees(np.angle(d)))
        ax[1, c].set_xlabel("frequency [Hz]")
    ax[0, 0].set_ylabel("|D| (inner-sleeve driving point)")
    ax[1, 0].set_ylabel("loss angle [deg]")
    fig.suptitle(f"bushing a={inner_radius:g} m, b={outer_radius:g} m, L={length:g} m; "
                 f"{material.name}, ν={material.poisson_ratio:.4f}, ρ={material.rho:g} kg/m³")
    fig.tight_layout()
    save_figure(fig, f"{out}/bushing_stiffness.png")
    plt.close(fig)
    k0 = {k: abs(terms[k][0]) for k in COLUMNS}
    return [f"wrote {out}/bushing_stiffness.csv, bushing_stiffness.png ({len(f)} lines, {bush.ndof} DOFs, "
            f"rubber mass {bush.mass * 1e3:.1f} g)",
            "at %g Hz: " % f[0] + ", ".join(f"{k} {k0[k]:.4g} {UNITS[k]}" for k in COLUMNS)]


TERMS_6 = (("k_x", 0, 0), ("k_y", 1, 1), ("k_z", 2, 2), ("k_rx", 3, 3), ("k_ry", 4, 4), ("k_rz", 5, 5),
           ("k_xy", 0, 1), ("k_xz", 0, 2), ("k_yz", 1, 2), ("k_x_ry", 0, 4), ("k_y_rx", 1, 3), ("k_z_rx", 2, 3))
UNITS_6 = {"k_x": "N/m", "k_y": "N/m", "k_z": "N/m", "k_rx": "N·m/rad", "k_ry": "N·m/rad", "k_rz": "N·m/rad",
           "k_xy": "N/m", "k_xz": "N/m", "k_yz": "N/m", "k_x_ry": "N/rad", "k_y_rx": "N/rad", "k_z_rx": "N/rad"}


def rotated_stiffness(D, placement_deg, axis: str, angles_deg) -> np.ndarray:
    """Inner-sleeve driving-point stiffness (outer sleeve held) in **global** axes of a bushing placed at
    ``placement_deg`` and turned about global ``axis`` by each angle, as the orientation study does:
    R = R_axis(θ) R₀ (:meth:`components.coupling.Placement.turned`), D′ = Tᵀ D_ii T, T = blockdiag(Rᵀ, Rᵀ)
    (thesis Eq 5.1 per interface). ``D``: (n_f, 12, 12) in the bushing frame. Returns (n_angles, n_f, 6, 6)."""

    base = Placement(np.zeros(3), np.asarray(placement_deg, float))
    D_ii, none = np.ascontiguousarray(D[:, :6, :6]), np.zeros((D.shape[0], 6, 0), complex)
    out = np.empty((len(angles_deg), D.shape[0], 6, 6), complex)
    for a, ang in enumerate(angles_deg):
        R = base.turned(axis, ang).R
        T = np.zeros((6, 6))
        T[:3, :3] = T[3:, 3:] = R.T
        out[a] = rotate(D_ii, none, T)[0]
    return out


@all_or_nothing
def rotation_table(inner_radius: float, outer_radius: float, length: float, out: str, axis: str,
                   angles: str = "0:180:3", at_hz=(100.0,), placement_deg=(0.0, 0.0, 0.0), material=None,
                   n_radial: int = 6) -> list[str]:
    """``uci bushing --rotate AXIS``: the global-axes translational and rotational stiffness of the tilted
    bushing vs the angle at a few frequencies (bushing_rotation.csv/.png) — what turning a bushing in the
    orientation study does to each direction's stiffness; returns the report lines."""

    if axis not in ("x", "y", "z"):
        raise InputError(f"--rotate {axis!r}: give x, y or z (a global axis)")
    check_angles(placement_deg, "--placement")
    ang = parse_range(angles, "--angles", limit=3601)
    f = np.asarray(at_hz, float)
    if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f) & (f >= 0)):
        raise InputError(f"--at-hz {list(np.atleast_1d(at_hz))}: give one or more frequencies ≥ 0 [Hz]")
    material = material or rubber.default_rubber()
    material.shear_modulus(f)
    bush = Bushing(inner_radius, outer_radius, length, material, n_radial=n_radial)
    prepare_output_folder(out)
    K = rotated_stiffness(bush.dynamic_stiffness(f)[0], placement_deg, axis, ang)  # (n_a, n_f, 6, 6)
    header = ["angle_deg", "frequency_hz"] + [f"{n}_{p}_{unit_tag(UNITS_6[n])}"
                                              for n, _, _ in TERMS_6 for p in ("re", "im")]
    rows = []
    for a in range(len(ang)):
        for j in range(len(f)):
            rows.append([ang[a], f[j]] + [v for _, r, c in TERMS_6 for v in (K[a, j, r, c].real, K[a, j, r, c].imag)])
    write_csv(f"{out}/bushing_rotation.csv", header, rows)

    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.5), squeeze=False)
    styles = ("-", "--", ":", "-.")
    for j in range(len(f)):
        ls = styles[j % len(styles)]
        for col, names in enumerate((("k_x", "k_y", "k_z"), ("k_rx", "k_ry", "k_rz"), ("k_xy", "k_xz", "k_yz"))):
            for n, colour in zip(names, ("tab:red", "tab:green", "tab:blue")):
                r, c = next((r, c) for m, r, c in TERMS_6 if m == n)
                axes[0, col].semilogy(ang, np.abs(K[:, j, r, c]), ls, color=colour, label=f"{n} at {f[j]:g} Hz")
    top = max(float(np.abs(K[:, :, r, c]).max()) for m, r, c in TERMS_6[6:9])
    if top > 0:
        axes[0, 2].set_ylim(top * 1e-3, top * 2)  # the couplings vanish at 0° and 90°: no decades of round-off
    for col, what in enumerate(("translational [N/m]", "rotational [N·m/rad]", "translational coupling [N/m]")):
        axes[0, col].set_xlabel(f"rotation about global {axis} [deg]")
        axes[0, col].set_ylabel(f"|D| {what}")
        axes[0, col].grid(True, which="both", alpha=0.3)
        axes[0, col].legend(fontsize=7)
    fig.suptitle(f"bushing a={inner_radius:g} m, b={outer_radius:g} m, L={length:g} m, placed at "
                 f"{list(map(float, placement_deg))}° and turned about global {axis}: inner-sleeve stiffness in "
                 "global axes (outer sleeve held)")
    fig.tight_layout()
    save_figure(fig, f"{out}/bushing_rotation.png")
    plt.close(fig)
    i0 = 0
    return [f"wrote {out}/bushing_rotation.csv, bushing_rotation.png ({len(ang)} angles × {len(f)} frequencies)",
            f"at {ang[i0]:g}° and {f[0]:g} Hz: " + ", ".join(f"{n} {abs(K[i0, 0, r, r]):.4g} {UNITS_6[n]}"
                                                         for n, r, _ in TERMS_6[:6])]
