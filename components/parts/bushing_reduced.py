"""The reduced rubber bushing: the FE bushing's exact D(ω) over a declared range of rubber moduli and
frequencies from small dense matrices, accuracy-controlled.

Per harmonic the FE bushing condenses (:mod:`components.parts.bushing`)

    A(ω) = G*(ω) A_dev + B + C/K − ω²ρ M        (u–p mixed; pure displacement: G* A_dev + K A_vol − ω²ρ M).

Scaling the pressure unknowns by G* (which leaves the condensed D unchanged) and eliminating them exactly
(P = C is the invertible pressure mass) turns this into a displacement-only family with two complex
parameters,

    D_h = G · [Ã_qq − Ã_qu Ã_uu⁻¹ Ã_uq],   Ã = A_dev − μ₂ M + V/μ₁,   μ₁ = G/K,  μ₂ = ω²ρ/G,

V = −Bᵀ C⁻¹ B (≥ 0) the volumetric stiffness (A_vol in the pure-displacement form). The interior
displacements are then sought in a basis Φ (n_u × r) of proper orthogonal modes of exact FE solutions
sampled over the declared domain of (μ₁, μ₂) — a reduced-basis (Galerkin) model: symmetric, and for the
saddle-point-free form above stable. The basis grows until the D of random validation points inside the
domain agrees with the FE bushing within ``tol`` (default 1e-8 relative to max |D|); the achieved error
is stored (``validation_error``). A frequency, modulus, loss angle or density outside the domain is
refused, never extrapolated. Each line costs one dense r × r complex solve per harmonic (r ≈ 50–100 for
the shipped bushings: 500 lines in 0.2 s against 2.4 s for the FE model).

This is what systems use for the ``bushing`` kind and what a bushing FMU carries (no mesh, no sparse
solver): rubber parameters can change per variant without any FE work.

**Many variants of the shear modulus** (Monte Carlo or optimisation over G′ and η; :meth:`ReducedBushing.
prepare_variants`). With K and ρ fixed, μ₁μ₂ = ω²ρ/K =: c is fixed per line and the family above is linear
in μ₁ after a scaling,

    D_h = G A_qq + K B_qq − K X (μ₁ I + Λ)⁻¹ Xᵀ,   X = μ₁ P + Q,   B = V − c M,

with Φ the eigenvectors of the line's pencil (B_uu, A_uu) (A = A_dev, Φᵀ A_uu Φ = I, Φᵀ B_uu Φ = Λ),
P = A_qu Φ and Q = B_qu Φ. One eigen-decomposition per line and harmonic, done once, makes every further
shear modulus an O(n_q² r) sum instead of an r × r solve: the same reduced model, exact to round-off
(checked against the direct solve, tests/test_bushing.py).
"""
from __future__ import annotations

import json

import numpy as np

from .. import evaluation
from ..contract import check_load_case, uci_interfaces
from ..errors import InputError, ModelError
from ..values import number
from ..fe.rubber import Rubber, from_parameters, split_coefficients
from ..fe.solvers import SymmetricPencil, factorize

FORMAT = "uci-bushing-rb/1"
MATRICES = ("qq_dev", "qq_mass", "qq_vol", "qu_dev", "qu_mass", "qu_vol", "uu_dev", "uu_mass", "uu_vol")
#: declared domain around the nominal rubber: factors on |G*| and on K, on ρ, on the loss angle
DEFAULT_RANGE = {"modulus": (0.5, 2.0), "bulk": (0.8, 1.25), "density": (0.9, 1.1), "loss_angle": (0.5, 1.5)}
QUASI_STATIC_HZ = 20.0  # below this (at the lowest modulus) the rubber may be nearly elastic: loss angle from 0
TERMS = {"axial": (2, 2), "radial": (0, 0), "torsion": (5, 5), "conical": (4, 4)}


class ReducedBushing:
    """A bushing by its reduced harmonic matrices; implements :class:`components.contract.Component`.

    Made by :func:`reduce_bushing` (or :meth:`components.parts.bushing.Bushing.reduced`); attributes
    ``harmonics`` {0, 1: {matrix name: array}}, ``domain`` (:func:`declared_domain`),
    ``f_max`` [Hz] (the declared validity range is 0 … f_max), ``validation_error``.
    """

    def __init__(self, name, material: Rubber, harmonics: dict, domain, f_max: float, geometry: dict,
                 validation_error: float, loss_scale: float = 1.0):
        self.name = name
        self.interfaces = uci_interfaces([{"name": k, "ref_point": [0.0, 0.0, 0.0]} for k in ("inner", "outer")])
        self.harmonics = harmonics
        self.domain = tuple(float(x) for x in domain)
        self.f_max = float(f_max)
        self.geometry = dict(geometry)
        self.validation_error = float(validation_error)
        self.loss_scale = float(loss_scale)
        self.material = material
        self._memo = None  # (key, the last D(ω) grid)
        self._spectral = self._spectral_kept = None  # the lines' spectra while variants run, and kept after

    # -- the contract ---------------------------------------------------------------------------
    n_dofs = 12
    load_cases: tuple[str, ...] = ()

    @property
    def valid_range_hz(self) -> tuple[float, float]:
        return 0.0, self.f_max

    def shear_modulus(self, f_hz) -> np.ndarray:
        return evaluation.scaled_loss(self.material.shear_modulus(f_hz), self.loss_scale)

    def dynamic_stiffness(self, f_hz, load: str | None = None):
        """D (n_f, 12, 12) and T = 0; every line must lie inside the validated domain."""
        check_load_case(self, load)
        f_hz = np.atleast_1d(np.asarray(f_hz, float))
        key = (f_hz.tobytes(), json.dumps(self.material.parameters()), self.loss_scale)
        memo = self._memo
        if memo is not None and memo[0] == key:
            return memo[1]
        G = self.shear_modulus(f_hz)
        K, rho = self.material.bulk_modulus, self.material.rho
        spectral = self._spectral
        if spectral is not None and spectral.matches(f_hz, K, rho):
            self._check_lines(G, K, rho, f_hz)
            D = spectral.stiffness(G, lambda k: evaluation.bushing_line(G[k], K, rho, f_hz[k], self.harmonics))
        else:
            D = self._direct(G, self.material, f_hz)
        out = (D, np.zeros((len(f_hz), 12), complex))
        self._memo = (key, out)
        return out

    def _check_line(self, G, K, rho, f):
        if not (np.isfinite(f) and f >= 0):
            raise InputError(f"bushing {self.name!r}: frequency {f} Hz must be ≥ 0")
        why = evaluation.outside_domain(*evaluation.bushing_parameters(G, K, rho, f), self.domain)
        if why is not None:
            raise InputError(f"bushing {self.name!r} at {f:g} Hz: the rubber is outside the range its reduced form "
                             f"was validated for ({why}); reduce it again for a wider range (parameter "
                             "'rubber_range' or 'f_max')")

    def _check_lines(self, G, K, rho, f_hz):
        """:meth:`_check_line` for all lines at once (the message is the first failing line's)."""
        ok = (evaluation.inside_domain(*evaluation.bushing_parameters(G, K, rho, f_hz), self.domain)
              & np.isfinite(f_hz) & (f_hz >= 0))
        if not ok.all():
            k = int(np.flatnonzero(~ok)[0])
            self._check_line(G[k], K, rho, f_hz[k])
            raise ModelError(f"bushing {self.name!r} at {f_hz[k]:g} Hz: outside the validated range")  # not reached

    def prepare_variants(self, f_hz) -> None:
        """Make D(ω) on these lines fast for any further shear modulus (rubber G-parameters, ``loss_scale``):
        one eigen-decomposition per line and harmonic now (:class:`SpectralLines`), then every D(ω) at the
        same K and ρ is a sum instead of a solve — equal to the direct solve to round-off (~3e-12 of a line's
        largest entry), each line checked against it by the rule every runtime follows
        (:data:`components.evaluation.SPECTRAL_TOLERANCE`). A change of K or ρ, or other lines, falls back
        to the direct solve. :meth:`end_variants` undoes it (the spectra are kept for the next call on the
        same lines, K and ρ)."""
        f_hz = np.atleast_1d(np.asarray(f_hz, float))
        self._memo = None
        K, rho = self.material.bulk_modulus, self.material.rho
        kept = self._spectral_kept  # the same lines, K and ρ again (an optimiser's next
        if kept is None or not kept.matches(f_hz, K, rho):  # generation): its spectra and checks stand
            kept = SpectralLines(self.harmonics, K, rho, f_hz)
        self._spectral = self._spectral_kept = kept

    def end_variants(self) -> None:
        """Back to the direct solve per line (what FMUs of this bushing do)."""
        self._spectral = None
        self._memo = None

    def reference_stiffness(self) -> np.ndarray:
        return np.zeros(12)  # D itself never vanishes: the sleeves are bonded through the rubber

    def tunable_parameters(self) -> dict[str, float]:
        p = {"loss_scale": self.loss_scale}
        for k, v in self.material.values().items():
            p[f"rubber.{k}"] = float(v)
        return p

    def set_parameters(self, values: dict) -> None:
        """``loss_scale`` and ``rubber.<name>``: a value that makes the rubber inadmissible (active, …) is
        refused and nothing changes (:func:`components.evaluation.bushing_parameter_problem`, the FMUs' check
        too); a rubber outside the validated domain is refused where a line needs it."""
        self.material, self.loss_scale = self._admissible(values)
        self._memo = None

    def _admissible(self, values: dict) -> tuple[Rubber, float]:
        """The rubber and loss scale of these parameters on top of the present ones, or an InputError."""
        params = self.material.parameters()
        scale = self.loss_scale
        for k, v in values.items():
            if k == "loss_scale" or (k.startswith("rubber.") and k[7:] in self.material.values()):
                v = number(v, f"bushing {self.name!r}: parameter {k}")
            if k == "loss_scale":
                scale = v
            elif k.startswith("rubber.") and k[7:] in self.material.values():
                params[k[7:]] = v
            else:
                raise InputError(f"bushing {self.name!r}: unknown parameter {k!r} "
                                 f"(tunable: {', '.join(self.tunable_parameters())})")
        material = from_parameters(params)
        why = evaluation.bushing_parameter_problem(material.model, material.values(), scale)
        if why is not None:
            raise InputError(f"bushing {self.name!r}: {values} refused: {why}")
        return material, float(scale)

    def variant_stiffness(self, variants: list[dict], f_hz) -> np.ndarray:
        """D (n_variants, n_f, 12, 12) of many parameter sets at once (each as :meth:`set_parameters` takes it,
        on top of the present parameters, which stay as they are) — what :meth:`dynamic_stiffness` gives after
        :meth:`set_parameters` for each, from the lines' spectra (:meth:`prepare_variants`, made here if
        missing) with the same checks. The data need no reciprocity or passivity check: D is symmetric by
        construction, and an admissible rubber (Im G* ≥ 0, K real) gives Im A ⪰ 0 for the condensed harmonic
        matrix A = G* A_dev + K V − ω²ρ M, whose Schur complement D then has Im D ⪰ 0
        (xᴴ Im(D) x = zᴴ Im(A) z with z the interior solution of x)."""
        f_hz = np.atleast_1d(np.asarray(f_hz, float))
        chosen = [self._admissible(v) for v in variants]
        K, rho = self.material.bulk_modulus, self.material.rho
        if any(m.bulk_modulus != K or m.rho != rho for m, _ in chosen):  # the spectra are of one K and ρ
            out = np.empty((len(chosen), len(f_hz), 12, 12), complex)
            for k, (m, scale) in enumerate(chosen):
                out[k] = self._direct(evaluation.scaled_loss(m.shear_modulus(f_hz), scale), m, f_hz)
            return out
        spectral = self._spectral
        if spectral is None or not spectral.matches(f_hz, K, rho):
            kept = self._spectral_kept
            spectral = kept if kept is not None and kept.matches(f_hz, K, rho) else SpectralLines(self.harmonics, K, rho, f_hz)
            self._spectral_kept = spectral
        G = np.array([evaluation.scaled_loss(m.shear_modulus(f_hz), scale) for m, scale in chosen])
        for Gs in G:
            self._check_lines(Gs, K, rho, f_hz)
        return spectral.stiffness_batch(G, lambda s, k: evaluation.bushing_line(G[s, k], K, rho, f_hz[k],
                                                                                  self.harmonics))

    def _direct(self, G, material, f_hz) -> np.ndarray:
        K, rho = material.bulk_modulus, material.rho
        D = np.empty((len(f_hz), 12, 12), complex)
        for k, f in enumerate(f_hz):
            self._check_line(G[k], K, rho, f)
            D[k] = evaluation.bushing_line(G[k], K, rho, f, self.harmonics)
        return D

    def close(self) -> None:
        pass

    # -- properties of the part -------------------------------------------------------------------
    @property
    def mass(self) -> float:
        """Rubber mass ρV [kg] (the sleeves are rigid and massless here)."""
        return self.material.rho * self.geometry["volume"]

    def terms(self, f_hz) -> dict[str, np.ndarray]:
        """Inner-sleeve driving-point terms [N/m, N·m/rad]: axial, radial, torsion, conical."""
        D, _ = self.dynamic_stiffness(f_hz)
        return {k: D[:, i, j] for k, (i, j) in TERMS.items()}

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_memo"] = None
        state["_spectral"] = None
        state["_spectral_kept"] = None
        return state

    # -- file form ----------------------------------------------------------------------------------
    def to_arrays(self) -> tuple[dict, dict]:
        meta = {"format": FORMAT, "name": self.name, "material": self.material.parameters(),
                "domain": list(self.domain), "f_max": self.f_max, "geometry": self.geometry,
                "validation_error": self.validation_error, "loss_scale": self.loss_scale}
        arrays = {f"h{n}_{k}": m[k] for n, m in self.harmonics.items() for k in MATRICES}
        return meta, arrays

    @classmethod
    def from_arrays(cls, meta: dict, arrays: dict) -> "ReducedBushing":
        """The inverse of :meth:`to_arrays`; a block of the wrong shape is a ValueError naming it."""
        harmonics = {n: {k: arrays[f"h{n}_{k}"] for k in MATRICES} for n in (0, 1)}
        for n, h in harmonics.items():
            nq, nu = h["qu_dev"].shape if h["qu_dev"].ndim == 2 else (-1, -1)
            want = {"qq": (nq, nq), "qu": (nq, nu), "uu": (nu, nu)}
            for k, A in h.items():
                if A.shape != want[k[:2]] or nq < 0:
                    raise ValueError(f"array h{n}_{k} has shape {A.shape}, expected {want[k[:2]]}")
        return cls(meta["name"], from_parameters(meta["material"]), harmonics, meta["domain"], meta["f_max"],
                   meta["geometry"], meta["validation_error"], meta.get("loss_scale", 1.0))


class SpectralLines:
    """The reduced bushing's harmonics diagonalised per line for fixed K and ρ (module docstring;
    :func:`components.evaluation.bushing_spectrum`): :meth:`stiffness` gives the 12 × 12 D(ω) of every line
    for any shear modulus G(ω)."""

    def __init__(self, harmonics: dict, bulk: float, rho: float, f_hz):
        self.f_hz = np.array(f_hz, float)
        self.bulk, self.rho = float(bulk), float(rho)
        self.parts = {}
        for n, m in harmonics.items():  # in blocks of lines: the (lines, r, r) eigenvectors stay small
            blocks = [evaluation.bushing_spectrum(m, bulk, rho, self.f_hz[k:k + 256])
                      for k in range(0, len(self.f_hz), 256)]
            self.parts[n] = (m["qq_dev"], *(np.concatenate([b[i] for b in blocks]) for i in range(1, 5)))
        self.products = {n: evaluation.bushing_spectral_products(p) for n, p in self.parts.items()}
        self.ok = np.ones(len(self.f_hz), bool)  # lines whose spectral D passed its checks
        self.checked = np.full(len(self.f_hz), np.inf)  # the smallest |G|/K each line was checked at

    def matches(self, f_hz, bulk, rho) -> bool:
        return (bulk == self.bulk and rho == self.rho and f_hz.shape == self.f_hz.shape
                and np.array_equal(f_hz, self.f_hz))

    def stiffness(self, G, direct) -> np.ndarray:
        """The 12 × 12 D (n_f, 12, 12) of every line; ``direct(k)``: line k's direct solve, for the check
        of :data:`components.evaluation.SPECTRAL_TOLERANCE` (at a line's first G and again at any G four
        times softer than those checked) and for the lines that failed it."""
        D = evaluation.bushing_spectral_stiffness((self.parts[0], self.parts[1]), G, self.bulk)
        mu = np.abs(np.asarray(G)) / self.bulk
        check = np.flatnonzero(self.ok & evaluation.spectral_needs_check(mu, self.checked))
        ref = {int(k): direct(int(k)) for k in check}
        if check.size:
            self.ok[check] = evaluation.spectral_agrees(D[check], np.array([ref[int(k)] for k in check]))
            self.checked[check] = mu[check]
        for k in np.flatnonzero(~self.ok):
            D[k] = ref[int(k)] if int(k) in ref else direct(int(k))
        return D

    def stiffness_batch(self, G, direct) -> np.ndarray:
        """:meth:`stiffness` of many shear moduli at once: D (n_s, n_f, 12, 12) at G (n_s, n_f);
        ``direct(s, k)``: line k's direct solve at variant s. A line is checked (the same rule) at the softest
        of the variants where the rule asks for one — the one its rounding is largest at."""
        G = np.asarray(G, complex)
        D = evaluation.bushing_assemble(*(evaluation.bushing_spectral_many(self.parts[n], self.products[n], G, self.bulk)
                                          for n in (0, 1)))
        mu = np.abs(G) / self.bulk
        soft = mu.argmin(axis=0)  # per line, the variant of the smallest |G|/K
        lines = np.arange(G.shape[1])
        mu_min = mu[soft, lines]
        check = np.flatnonzero(self.ok & evaluation.spectral_needs_check(mu_min, self.checked))
        if check.size:
            ref = np.array([direct(int(soft[k]), int(k)) for k in check])
            self.ok[check] = evaluation.spectral_agrees(D[soft[check], check], ref)
            self.checked[check] = mu_min[check]
        for k in np.flatnonzero(~self.ok):
            for s in range(G.shape[0]):
                D[s, k] = direct(s, int(k))
        return D


def declared_domain(material: Rubber, f_max: float, rubber_range: dict | None = None) -> tuple:
    """The validated domain of (μ₁, μ₂) = (G/K, ω²ρ/G) around the nominal rubber over 0 … f_max:
    (|μ₁| lo, hi, arg μ₁ lo, hi, |μ₂| hi, |μ₂| below which the loss angle may fall to 0).

    |G*| and K within the ``modulus`` and ``bulk`` factors, the loss angle within the ``loss_angle`` factors
    (≤ 60°), ρ within the ``density`` factors (:data:`DEFAULT_RANGE`); |μ₂| up to the largest ω²ρ/|G*(ω)| of
    the lowest modulus and highest density. Small loss angles are admitted only in the quasi-static range
    (below :data:`QUASI_STATIC_HZ` at the lowest modulus): a nearly undamped rubber at its internal
    resonances has no accuracy-controlled reduced form."""
    r = dict(DEFAULT_RANGE, **(rubber_range or {}))
    for k, v in r.items():
        if k not in DEFAULT_RANGE or len(v) != 2 or not 0 < v[0] <= 1 <= v[1]:
            raise InputError(f"rubber_range {k} = {v!r}: expected two factors lo ≤ 1 ≤ hi (known: {sorted(DEFAULT_RANGE)})")
    f = np.linspace(0.0, f_max, 401)
    G = np.asarray(material.shear_modulus(f), complex)
    K, rho = material.bulk_modulus, material.rho
    a = np.abs(G) * r["modulus"][0]
    ang = np.angle(G[1:])
    w2 = (2 * np.pi * f) ** 2 * rho * r["density"][1]
    return (a.min() / (K * r["bulk"][1]), np.abs(G).max() * r["modulus"][1] / (K * r["bulk"][0]),
            float(ang.min() * r["loss_angle"][0]), float(min(ang.max() * r["loss_angle"][1], np.radians(60.0))),
            float((w2 / a).max()), float((2 * np.pi * QUASI_STATIC_HZ) ** 2 * rho * r["density"][1] / a.min()))


def _split(cp):
    """One harmonic's matrices by name, its interior displacement DOFs u and its pressure DOFs p."""
    mats = {k: (cp.ii[i].tocsr(), cp.iq[i], cp.qq[i]) for i, k in enumerate(cp.names)}
    if "pressure" in mats:
        pmask = (mats["dev"][0].diagonal() == 0) & (mats["mass"][0].diagonal() == 0)
    else:
        pmask = np.zeros(cp.n_inner, bool)
    return mats, np.flatnonzero(~pmask), np.flatnonzero(pmask)


def _reduced_matrices(mats, u, p, V) -> dict:
    """Dev, mass and volumetric blocks on (q, Φ): the volumetric part −Bᵀ C⁻¹ B by exact elimination of p."""
    out = {}
    for k in ("dev", "mass"):
        ii, iq, qq = mats[k]
        out[f"qq_{k}"], out[f"qu_{k}"], out[f"uu_{k}"] = qq, iq[u].T @ V, V.T @ (ii[u][:, u] @ V)
    if "vol" in mats:
        ii, iq, qq = mats["vol"]
        out["qq_vol"], out["qu_vol"], out["uu_vol"] = qq, iq[u].T @ V, V.T @ (ii[u][:, u] @ V)
        return out
    B, Biq, _ = mats["coupling"]
    for label, X in (("coupling u-u", B[u][:, u]), ("pressure", mats["pressure"][1])):
        if np.abs(X if isinstance(X, np.ndarray) else X.toarray()).max(initial=0) != 0:
            raise ModelError(f"reduced bushing: unexpected {label} entries outside the u–p blocks")
    W = np.hstack([Biq[p], B[p][:, u] @ V])
    fac = factorize(-mats["pressure"][0][p][:, p], "spd")
    Vol = W.T @ fac.solve(W)  # −Bᵀ C⁻¹ B with C = −(pressure form)
    fac.close()
    nq = W.shape[1] - V.shape[1]
    out["qq_vol"], out["qu_vol"], out["uu_vol"] = Vol[:nq, :nq], Vol[:nq, nq:], Vol[nq:, nq:]
    return out


def _samples(domain, grid=True, n=0, seed=0):
    """(μ₁, μ₂) points: a grid over the domain (log |μ₁|, arg, √|μ₂|) and the quasi-static corner, or ``n``
    random ones."""
    lo, hi, plo, phi, m2, m2q = domain
    if grid:
        pts = [(a, ph, m2 * t**2) for a in np.geomspace(lo, hi, 5) for ph in np.linspace(plo, phi, 4)
               for t in np.linspace(0.0, 1.0, 14)]
        pts += [(a, ph, m2q * t) for a in np.geomspace(lo, hi, 3) for ph in np.linspace(0.0, plo, 3)
                for t in (0.0, 0.5, 1.0)]
    else:
        rng = np.random.default_rng(seed)
        pts = list(zip(np.exp(rng.uniform(np.log(lo), np.log(hi), n)), rng.uniform(plo, phi, n),
                       m2 * rng.uniform(0.0, 1.0, n) ** 2))
        pts += list(zip(np.exp(rng.uniform(np.log(lo), np.log(hi), n // 6)), rng.uniform(0.0, plo, n // 6),
                        m2q * rng.uniform(0.0, 1.0, n // 6)))
    return [(a * np.exp(1j * ph), b * np.exp(-1j * ph)) for a, ph, b in pts]


def reduce_bushing(fe, f_max: float = 2000.0, rubber_range: dict | None = None, tol: float = 1e-8,
                   name: str | None = None) -> ReducedBushing:
    """The reduced form of an FE :class:`~components.parts.bushing.Bushing` over 0 … ``f_max`` Hz and the
    declared rubber range (:func:`declared_domain`), validated to ``tol``.

    Raises
    ------
    ModelError
        If no basis of the sampled solutions reaches ``tol`` on the validation points.
    """
    if not (np.isfinite(f_max) and f_max > 0):
        raise InputError(f"bushing {fe.name!r}: f_max={f_max} Hz must be > 0")
    domain = declared_domain(fe.material, f_max, rubber_range)
    K = fe.material.bulk_modulus
    train, test = _samples(domain), _samples(domain, grid=False, n=60, seed=1)
    harmonics, worst = {}, 0.0
    for n, cp in fe.harmonics.items():
        mats, u, p = _split(cp)
        pencil = SymmetricPencil(cp.ii, well_scaled=True)

        def exact(mu1, mu2):
            G = mu1 * K
            f = np.sqrt(abs(mu2) * abs(G) / fe.material.rho) / (2 * np.pi)  # μ₂ G = ω²ρ is real
            c = split_coefficients(G, K, fe.material.rho, f, "pressure" in cp.names)
            R = sum(ci * X for ci, X in zip(c, cp.iq))
            X = pencil.solve(c, R)
            D = sum(ci * X for ci, X in zip(c, cp.qq)) - R.T @ X
            return X[u], 0.5 * (D + D.T)

        snaps = []
        for mu1, mu2 in train:
            Xu, _ = exact(mu1, mu2)
            snaps += [Xu.real, Xu.imag]
        U, s, _ = np.linalg.svd(np.hstack(snaps), full_matrices=False)
        refs = [(mu1, mu2, exact(mu1, mu2)[1]) for mu1, mu2 in test]
        pencil.close()
        for cut in (1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11):
            r = max(1, int(np.sum(s > cut * s[0])))
            m = _reduced_matrices(mats, u, p, U[:, :r])
            err = max(np.abs(evaluation.bushing_harmonic(mu1, mu2, mu1 * K, m) - D).max() / np.abs(D).max()
                      for mu1, mu2, D in refs)
            if err <= tol:
                break
        else:
            raise ModelError(f"bushing {fe.name!r}: the reduced form reaches only {err:.2g} (< {tol:g} asked) on "
                             f"harmonic {n}; narrow the rubber range or f_max")
        harmonics[n], worst = m, max(worst, err)
    geometry = {"inner_radius": fe.inner_radius, "outer_radius": fe.outer_radius, "length": fe.length,
                "volume": fe.volume}
    return ReducedBushing(name or fe.name, fe.material, harmonics, domain, f_max, geometry, worst, fe.loss_scale)

