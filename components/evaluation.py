"""One frequency line of every component form, in numpy alone.

These kernels are what an in-process component computes per line and what a component FMU carries and
runs: a pythonfmu FMU bundles this very file (under a versioned module name), so the FMU and the
in-process component do the same floating-point operations; the native FMU's C code follows them line for
line. Nothing here imports the project, scipy or anything but numpy.

* :func:`reduced_line` — the block form of thesis Eq 4.10 condensed to the interface (Eq 5.1):
  D = A_ΣΣ − A_ΣΛ A_ΛΛ⁻¹ A_ΛΣ, T = −(G_Σ − A_ΣΛ A_ΛΛ⁻¹ G_Λ), A(ω) = S + iS_η − ω²W;
* :func:`complex_modes`, :func:`modal_line` — the same line for a full S^η_ΛΛ through the complex modes of
  the inner block, computed once: O(n_Σ² m) per line instead of an (m, m) solve;
* :func:`table_lines` — D, T interpolated linearly between table lines;
* :func:`shear_modulus` — the rubber models' G*(f) (constant loss, fractional Zener, DMA table);
* :func:`bushing_line` — the reduced rubber bushing: per harmonic D_h = G·[Ã_qq − Ã_qu Ã_uu⁻¹ Ã_uq],
  Ã = A_dev − μ₂ M + V/μ₁ with μ₁ = G/K and μ₂ = ω²ρ/G (docs/bushing.md), assembled to 12 × 12.
"""
import numpy as np

#: harmonic coordinates → 12 × 12 bushing DOFs (inner sleeve 0–5, outer 6–11): (indices, signs)
BUSHING_MAPS = {
    "n0": ((2, 5, 8, 11), (1, 1, 1, 1)),  # (t_z, φ_z) inner, outer
    "n1x": ((0, 4, 6, 10), (1, 1, 1, 1)),  # (t_x, φ_y)
    "n1y": ((1, 3, 7, 9), (1, -1, 1, -1)),  # (t_y, −φ_x): the x problem turned by +90° about z
}
_BUSHING_BLOCKS = [(np.array(idx)[:, None], np.array(idx)[None, :], np.outer(sign, sign).astype(float))
                   for idx, sign in (BUSHING_MAPS[k] for k in ("n0", "n1x", "n1y"))]
RUBBER_PARAMETERS = {"constant_loss": ("G", "eta", "bulk", "rho"),
                     "fractional_zener": ("G0", "Ginf", "tau", "alpha", "bulk", "rho"),
                     "tabulated": ("bulk", "rho")}


# -- reduced models (Craig–Bampton / CB-UCI / partner matrices) --------------------------------------------

COMPLEX_MODES_MIN = 200  # a full S^η_ΛΛ with this many inner modes is diagonalised once (complex modes)


def reduced_line(f_hz, S_bb, Se_bb, W_bb, Se_bi, W_bi, omega2, Se_ii, g):
    """D (n, n) and T (n,) at one frequency [Hz] for the generalised load vector ``g`` (n + m,)."""
    w2 = (2 * np.pi * f_hz) ** 2
    nb = S_bb.shape[0]
    A_bb = S_bb + 1j * Se_bb - w2 * W_bb
    A_bi = 1j * Se_bi - w2 * W_bi
    if len(omega2) == 0:
        Y = np.zeros_like(A_bi)
    elif Se_ii.ndim == 1:  # uniform loss factor: A_ΛΛ diagonal, A_ΣΛ A_ΛΛ⁻¹ by scaling columns
        Y = A_bi / (omega2 + 1j * Se_ii - w2)
    else:  # A_ΛΛ symmetric
        Y = np.linalg.solve(np.diag(omega2 - w2) + 1j * Se_ii, A_bi.T).T
    return A_bb - Y @ A_bi.T, -(g[:nb] - Y @ g[nb:])


def complex_modes(omega2, Se_ii, tol: float = 1e-7):
    """μ, V with diag(ω_n²) + iS^η_ΛΛ = V diag(μ) Vᵀ and VᵀV = I, for a full real symmetric S^η_ΛΛ
    (the complex modes of the inner block; W_ΛΛ = I). None where the decomposition does not reproduce the
    block to ``tol`` (modes too close to separate accurately): the caller then solves each line directly."""
    A = np.diag(omega2) + 1j * Se_ii
    mu, V = np.linalg.eig(A)
    V = V / np.sqrt(np.einsum("ij,ij->j", V, V))  # complex-symmetric normalisation VᵀV = I
    scale = np.abs(A).max()
    ok = (np.all(np.isfinite(V)) and np.abs(V.T @ V - np.eye(len(mu))).max() < tol
          and np.abs((V * mu) @ V.T - A).max() < tol * scale)
    return (mu, V) if ok else None


def modal_line(f_hz, S_bb, Se_bb, W_bb, mu, SeV, WV, g_b, g_m):
    """:func:`reduced_line` through the complex modes (:func:`complex_modes`) of the inner block: with
    A_ΛΛ = V diag(μ − ω²) Vᵀ, A_ΣΛ A_ΛΛ⁻¹ = (A_ΣΛ V) diag(1/(μ − ω²)) Vᵀ, so a line needs only
    S^η_ΣΛ V, W_ΣΛ V (n, m), μ (m,) and the modal load Vᵀ G_Λ (``g_m``)."""
    w2 = (2 * np.pi * f_hz) ** 2
    AV = 1j * SeV - w2 * WV
    Y = AV / (mu - w2)
    A_bb = S_bb + 1j * Se_bb - w2 * W_bb
    return A_bb - Y @ AV.T, -(g_b - Y @ g_m)


# -- tables ------------------------------------------------------------------------------------------------

def table_lines(f_hz, f_table, D_table, T_table=None):
    """D (n_f, n, n) and T (n_f, n) linearly interpolated (real and imaginary parts) between table lines;
    the caller has checked that ``f_hz`` lies inside the table."""
    f = np.clip(np.asarray(f_hz, float), f_table[0], f_table[-1])
    k = np.clip(np.searchsorted(f_table, f, side="right") - 1, 0, len(f_table) - 2)
    w = (f - f_table[k]) / (f_table[k + 1] - f_table[k])
    D = (1 - w)[:, None, None] * D_table[k] + w[:, None, None] * D_table[k + 1]
    if T_table is None:
        T = np.zeros(D.shape[:2], complex)
    else:
        T = (1 - w)[:, None] * T_table[k] + w[:, None] * T_table[k + 1]
    return D, T


# -- rubber ------------------------------------------------------------------------------------------------

def rubber_problem(model, values):
    """Why a rubber model's parameters are not admissible (None: they are). ``values``: {name: number}
    of :data:`RUBBER_PARAMETERS` (``bulk`` the bulk modulus K [Pa], ``rho`` [kg/m³]); the limits are
    those of passivity (Im G* ≥ 0) and of a positive-definite elastic energy."""
    for k in RUBBER_PARAMETERS.get(model, ()):
        v = values.get(k)
        if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) or not np.isfinite(v):
            return f"{k} = {v!r} must be a finite number"
    if model == "constant_loss":
        if not values["G"] > 0:
            return f"shear modulus G={values['G']} must be > 0"
        if not values["eta"] >= 0:
            return f"loss factor η={values['eta']} must be ≥ 0 (a negative one is active)"
    elif model == "fractional_zener":
        if not values["G0"] > 0:
            return f"static shear modulus G0={values['G0']} must be > 0"
        if not values["Ginf"] >= values["G0"]:
            return (f"G∞={values['Ginf']} < G0={values['G0']}; the fractional Zener model is passive only "
                    "for G∞ ≥ G0")
        if not values["tau"] > 0:
            return f"relaxation time τ={values['tau']} must be > 0"
        if not 0.0 < values["alpha"] < 1.0:
            return f"fractional order α={values['alpha']} must be in (0, 1)"
    elif model != "tabulated":
        return f"unknown rubber model {model!r}"
    if not values["bulk"] > 0:
        return f"bulk modulus K={values['bulk']} must be > 0"
    if not values["rho"] > 0:
        return f"density ρ={values['rho']} must be > 0"
    return None


def shear_modulus(model, values, f_hz, table=None):
    """Complex shear modulus G*(f) [Pa]: ``constant_loss`` G(1 + iη); ``fractional_zener``
    (G₀ + G∞ (iωτ)^α) / (1 + (iωτ)^α); ``tabulated`` G′, G″ interpolated in log f (``table`` = (f,
    storage, loss); the caller has checked the range)."""
    f = np.asarray(f_hz, float)
    if model == "constant_loss":
        return np.full(f.shape, values["G"] * (1.0 + 1j * values["eta"]))
    if model == "fractional_zener":
        s = (2j * np.pi * f * values["tau"]) ** values["alpha"]
        return (values["G0"] + values["Ginf"] * s) / (1.0 + s)
    ft, g1, g2 = table
    x = np.log(np.clip(f, ft[0], ft[-1]))
    lf = np.log(np.asarray(ft))
    return np.interp(x, lf, g1) + 1j * np.interp(x, lf, g2)


def scaled_loss(G, loss_scale):
    """G′ + i·s·G″: ``loss_scale`` s multiplies the rubber's loss modulus."""
    G = np.asarray(G, complex)
    return G.real + 1j * loss_scale * G.imag


# -- the reduced rubber bushing ------------------------------------------------------------------------------

def bushing_parameters(G, bulk, rho, f_hz):
    """(μ₁, μ₂) = (G/K, ω²ρ/G) of one line."""
    return G / bulk, (2 * np.pi * f_hz) ** 2 * rho / G


def _domain_faults(mu1, mu2, domain):
    """Where (μ₁, μ₂) (scalars or arrays) leaves the validated domain (|μ₁| lo, hi; arg μ₁ lo, hi; |μ₂| hi;
    |μ₂| below which the loss angle may fall to 0): the masks (modulus, loss angle, frequency)."""
    a1, p1, a2 = np.abs(mu1), np.angle(mu1), np.abs(mu2)
    lo, hi, plo, phi, m2, m2q = domain
    return (~((a1 >= lo * (1 - 1e-12)) & (a1 <= hi * (1 + 1e-12))),
            (p1 > phi + 1e-12) | (p1 < -1e-12) | ((p1 < plo - 1e-12) & (a2 > m2q * (1 + 1e-12))),
            a2 > m2 * (1 + 1e-12))


def inside_domain(mu1, mu2, domain):
    """Whether each (μ₁, μ₂) lies in the validated domain (the mask of all lines at once)."""
    modulus, angle, frequency = _domain_faults(mu1, mu2, domain)
    return ~(modulus | angle | frequency)


def outside_domain(mu1, mu2, domain):
    """Why one line's (μ₁, μ₂) lies outside the validated domain, or None."""
    lo, hi, plo, phi, m2, m2q = domain
    modulus, angle, frequency = _domain_faults(mu1, mu2, domain)
    if modulus:
        return f"|G*|/K = {abs(mu1):.4g} outside {lo:.4g} … {hi:.4g}"
    if angle:
        return (f"loss angle {np.degrees(float(np.angle(mu1))):.4g}° outside {np.degrees(plo):.4g}° … "
                f"{np.degrees(phi):.4g}° (down to 0° only where ω²ρ/|G*| ≤ {m2q:.4g} 1/m²)")
    if frequency:
        return f"ω²ρ/|G*| = {abs(mu2):.4g} 1/m² above {m2:.4g} (frequency or density too high, or modulus too low)"
    return None


def bushing_parameter_problem(model, values, loss_scale):
    """Why a bushing's rubber (``values``, ``loss_scale``) is refused: inadmissible (None: accepted). Whether
    it lies inside the reduced form's validated domain is checked per line, where it is used — so that
    several parameters can be changed one after the other."""
    problem = rubber_problem(model, values)
    if problem is not None:
        return problem
    if isinstance(loss_scale, bool) or not isinstance(loss_scale, (int, float, np.floating)) or not (
            np.isfinite(loss_scale) and loss_scale >= 0):
        return f"loss_scale={loss_scale!r} must be ≥ 0 (a negative one is active)"
    return None


def bushing_harmonic(mu1, mu2, G, m):
    """D_h (4 × 4) of one harmonic from its reduced matrices ``m`` (dict: qq_*, qu_*, uu_* for
    dev, mass, vol)."""
    Aqq = m["qq_dev"] - mu2 * m["qq_mass"] + m["qq_vol"] / mu1
    Aqu = m["qu_dev"] - mu2 * m["qu_mass"] + m["qu_vol"] / mu1
    Auu = m["uu_dev"] - mu2 * m["uu_mass"] + m["uu_vol"] / mu1
    D = G * (Aqq - Aqu @ np.linalg.solve(Auu, Aqu.T))
    return 0.5 * (D + D.T)


def bushing_spectrum(m, bulk, rho, f_hz):
    """One harmonic diagonalised per line for fixed K and ρ, for many shear moduli on the same lines:
    with c = ω²ρ/K, B = V − c M and Φ the eigenvectors of the pencil (B_uu, A_uu) of each line (A = A_dev,
    Φᵀ A_uu Φ = I, Φᵀ B_uu Φ = Λ): (A_qq (4, 4), B_qq (n_f, 4, 4), P = A_qu Φ, Q = B_qu Φ (n_f, 4, r), Λ (n_f, r))
    for :func:`bushing_spectral_harmonic`."""
    c = (2 * np.pi * np.atleast_1d(np.asarray(f_hz, float))) ** 2 * rho / bulk  # μ₁μ₂ per line
    L = np.linalg.cholesky(m["uu_dev"])
    Li = np.linalg.inv(L)  # A_uu = L Lᵀ: the pencil becomes a standard one, L⁻¹ B L⁻ᵀ
    Vt, Mt = Li @ m["uu_vol"] @ Li.T, Li @ m["uu_mass"] @ Li.T
    ck = c[:, None, None]
    lam, Y = np.linalg.eigh(Vt[None] - ck * Mt[None])
    Phi = Li.T[None] @ Y
    return (m["qq_dev"], m["qq_vol"][None] - ck * m["qq_mass"][None], m["qu_dev"][None] @ Phi,
            (m["qu_vol"][None] - ck * m["qu_mass"][None]) @ Phi, lam)


def bushing_spectral_harmonic(spectrum, G, bulk):
    """D_h (n_f, 4, 4) of one harmonic at the shear moduli G (n_f,) from its :func:`bushing_spectrum`:
    D_h = G A_qq + K B_qq − K X (μ₁ I + Λ)⁻¹ Xᵀ, X = μ₁ P + Q, μ₁ = G/K — what :func:`bushing_harmonic` gives,
    as a sum instead of an r × r solve."""
    A_qq, B_qq, P, Q, lam = spectrum
    G = np.asarray(G, complex)  # (n_f,), or (n_samples, n_f): many rubbers at once
    mu1 = G / bulk
    X = mu1[..., None, None] * P + Q
    Dh = G[..., None, None] * A_qq + bulk * (B_qq - (X / (mu1[..., None] + lam)[..., None, :]) @ np.swapaxes(X, -1, -2))
    return 0.5 * (Dh + np.swapaxes(Dh, -1, -2))


_TRI = np.triu_indices(4)  # the 10 distinct entries of a symmetric 4 × 4 D_h


def bushing_spectral_products(spectrum) -> np.ndarray:
    """E (n_f, r, 30), real: per line and eigenvector j the distinct entries of p_j p_jᵀ, p_j q_jᵀ + q_j p_jᵀ
    and q_j q_jᵀ (p_j, q_j: column j of P, Q of :func:`bushing_spectrum`), for :func:`bushing_spectral_many`."""
    _, _, P, Q, _ = spectrum
    i, k = _TRI
    Pi, Pk, Qi, Qk = P[:, i, :], P[:, k, :], Q[:, i, :], Q[:, k, :]  # (n_f, 10, r)
    E = np.concatenate([Pi * Pk, Pi * Qk + Qi * Pk, Qi * Qk], axis=1)  # (n_f, 30, r)
    return np.ascontiguousarray(E.transpose(0, 2, 1))


def bushing_spectral_many(spectrum, products, G, bulk) -> np.ndarray:
    """:func:`bushing_spectral_harmonic` of many shear moduli G (n_s, n_f) at once: D_h (n_s, n_f, 4, 4).
    The same sum rearranged so that no (4 × r) array is made per variant: with w_j = 1/(μ₁ + λ_j),

        X W Xᵀ = μ₁² Σ_j w_j p_j p_jᵀ + μ₁ Σ_j w_j (p_j q_jᵀ + q_j p_jᵀ) + Σ_j w_j q_j q_jᵀ,

    the three sums one real matrix product per line over all variants (``products``:
    :func:`bushing_spectral_products`); equal to the X form to round-off (tests/test_bushing.py)."""
    A_qq, B_qq, _, _, lam = spectrum
    G = np.asarray(G, complex)
    mu1 = G / bulk  # (n_s, n_f)
    w = 1.0 / (mu1[..., None] + lam)  # (n_s, n_f, r)
    n_s = w.shape[0]
    Wr = np.concatenate([w.real, w.imag]).transpose(1, 0, 2)  # (n_f, 2 n_s, r): real and imaginary parts
    S = Wr @ products  # (n_f, 2 n_s, 30)
    S = (S[:, :n_s] + 1j * S[:, n_s:]).transpose(1, 0, 2)  # (n_s, n_f, 30)
    XWX = mu1[..., None] ** 2 * S[..., :10] + mu1[..., None] * S[..., 10:20] + S[..., 20:]
    tri = G[..., None] * A_qq[_TRI] + bulk * (B_qq[:, _TRI[0], _TRI[1]] - XWX)  # (n_s, n_f, 10)
    Dh = np.empty(tri.shape[:-1] + (4, 4), complex)
    Dh[..., _TRI[0], _TRI[1]] = tri
    Dh[..., _TRI[1], _TRI[0]] = tri
    return Dh


#: The rubber-variants shortcut, one rule for every runtime (in process, pythonfmu, native C): a line's
#: spectral D (:func:`bushing_spectral_stiffness`) is used only where it lies within SPECTRAL_TOLERANCE of
#: the line's direct solve (:func:`bushing_line`, relative to its largest entry). Its terms of order K cancel
#: to order G, so its rounding grows as K/|G|: each line is checked at the first shear modulus it is used
#: with and again at any |G|/K below SPECTRAL_RECHECK times the smallest checked so far; a line that fails
#: keeps the direct solve.
SPECTRAL_TOLERANCE = 1e-9
SPECTRAL_RECHECK = 0.25


def spectral_needs_check(mu, checked):
    """Whether lines at |G|/K = ``mu`` need a check against the direct solve, ``checked`` the smallest
    |G|/K each was checked at (inf: never)."""
    return np.asarray(mu) < SPECTRAL_RECHECK * np.asarray(checked)


def spectral_agrees(fast, ref):
    """Per line (leading axes): whether the spectral D ``fast`` may stand for the direct ``ref``."""
    fast, ref = np.asarray(fast), np.asarray(ref)
    return np.abs(fast - ref).max(axis=(-2, -1)) <= SPECTRAL_TOLERANCE * np.abs(ref).max(axis=(-2, -1))


def bushing_spectral_stiffness(spectra, G, bulk):
    """The 12 × 12 D (n_f, 12, 12) at the shear moduli G (n_f,) — or (n_samples, n_f, 12, 12) at G
    (n_samples, n_f) — from both harmonics' :func:`bushing_spectrum` (``spectra`` = (n = 0, n = 1))."""
    return bushing_assemble(*(bushing_spectral_harmonic(s, G, bulk) for s in spectra))


def bushing_assemble(D0, D1):
    """The 12 × 12 D (..., 12, 12) from the harmonics' D_h (..., 4, 4): the n = 0 block carries (t_z, φ_z),
    the n = 1 block enters twice, (t_x, φ_y) and, turned by 90° about z, (t_y, −φ_x)."""
    D = np.zeros(D0.shape[:-2] + (12, 12), complex)
    for (rows, cols, sign), Dh in zip(_BUSHING_BLOCKS, (D0, D1, D1)):
        D[..., rows, cols] = sign * Dh
    return D


def bushing_line(G, bulk, rho, f_hz, harmonics):
    """The 12 × 12 D of the reduced bushing at one line; ``harmonics`` = {0: m0, 1: m1}: the n = 0 block
    carries (t_z, φ_z), the n = 1 block enters twice, (t_x, φ_y) and, turned by 90° about z, (t_y, −φ_x)."""
    mu1, mu2 = bushing_parameters(G, bulk, rho, f_hz)
    return bushing_assemble(*(bushing_harmonic(mu1, mu2, G, harmonics[h])[None] for h in (0, 1)))[0]
