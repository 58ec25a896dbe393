"""Linear viscoelastic rubber: complex shear modulus G*(f), bulk modulus, density.

Nearly incompressible rubber is described by a frequency-dependent complex shear modulus G*(ω)
and a (real, frequency-independent) bulk modulus K, so the constitutive law splits as

    σ = 2 G*(ω) e + K tr(ε) I,        e = ε − ⅓ tr(ε) I,

which is what lets the bushing FE keep A(ω) = G*(ω) A_dev + K A_vol − ω² M on fixed matrices
(thesis ch. 5 and paper C: the bushings' non-proportional, frequency-dependent damping rules out a
modal shortcut). Time dependence e^{+iωt}: passivity is Im G* ≥ 0.

Models (all take frequencies in Hz):

* :class:`ConstantLoss` — G* = G (1 + iη), the hysteretic model;
* :class:`FractionalZener` — the four-parameter fractional-derivative standard linear solid
  G*(ω) = (G₀ + G∞ (iωτ)^α) / (1 + (iωτ)^α), 0 < α < 1, G∞ ≥ G₀ > 0 (then Im G* ≥ 0 and G*
  rises monotonically from G₀ to G∞);
* :class:`TabulatedShear` — G′(f), G″(f) from a DMA table (CSV), interpolated in log f;
  a frequency outside the table is an error.

The bulk modulus is given directly or through a Poisson's ratio ν referred to the low-frequency
shear modulus G_ref: K = 2 G_ref (1 + ν) / (3 (1 − 2ν)). State ν with every bushing result: the
radial and conical stiffness of a bonded bushing depend on it strongly (docs/solvers.md).
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from .. import evaluation
from ..errors import InputError
from ..values import read_csv_rows

DEFAULT_NU = 0.4995
DEFAULT_DENSITY = 1100.0  # kg/m³, a carbon-black filled NR compound


def bulk_from_nu(G_ref: float, nu: float) -> float:
    """K = 2 G (1 + ν) / (3 (1 − 2ν)) (isotropic elasticity)."""
    if not 0.0 < nu < 0.5:
        raise InputError(f"Poisson's ratio ν={nu} must be in (0, 0.5) for rubber")
    return 2.0 * G_ref * (1.0 + nu) / (3.0 * (1.0 - 2.0 * nu))


@dataclass(frozen=True)
class Rubber:
    """Base: bulk modulus, density, and the shear modulus model of a subclass."""

    name: str = "rubber"
    nu: float | None = None  # Poisson's ratio referred to G_ref (used when bulk is None)
    bulk: float | None = None  # bulk modulus K [Pa]
    rho: float = DEFAULT_DENSITY
    _K: float = field(default=0.0, init=False, repr=False, compare=False)
    model = "rubber"  # the model's name in components.evaluation

    def _finish(self, G_ref) -> None:
        """The bulk modulus (given, or from ν referred to ``G_ref``), then the model's admissibility check
        (:func:`components.evaluation.rubber_problem`, shared with the FMUs)."""
        if self.bulk is not None and self.nu is not None:
            raise InputError(f"rubber {self.name!r}: give the bulk modulus or Poisson's ratio, not both")
        K = self.bulk
        probe = evaluation.rubber_problem(self.model, dict(self.values(), bulk=1.0))  # the shear model first
        if probe is None and self.bulk is None:
            K = bulk_from_nu(G_ref, DEFAULT_NU if self.nu is None else self.nu)
        object.__setattr__(self, "_K", K)
        problem = probe or evaluation.rubber_problem(self.model, self.values())
        if problem:
            raise InputError(f"rubber {self.name!r}: {problem}")

    def values(self) -> dict:
        """The model's numeric parameters (:data:`components.evaluation.RUBBER_PARAMETERS`)."""
        return {k: (self._K if k == "bulk" else getattr(self, k)) for k in evaluation.RUBBER_PARAMETERS[self.model]}

    @property
    def bulk_modulus(self) -> float:
        return self._K

    @property
    def reference_shear(self) -> float:
        raise NotImplementedError

    @property
    def poisson_ratio(self) -> float:
        """ν referred to the reference (low-frequency) shear modulus."""
        G, K = self.reference_shear, self._K
        return (3 * K - 2 * G) / (2 * (3 * K + G))

    def shear_modulus(self, f_hz) -> np.ndarray:
        """Complex shear modulus G*(f) [Pa] for frequencies in Hz."""
        raise NotImplementedError

    def parameters(self) -> dict:
        """Plain parameters (JSON-able) that rebuild this material with :func:`from_parameters`."""
        raise NotImplementedError


@dataclass(frozen=True)
class ConstantLoss(Rubber):
    """G* = G (1 + iη): frequency-independent stiffness and loss factor."""

    G: float = 0.8e6
    eta: float = 0.1
    model = "constant_loss"

    def __post_init__(self):
        self._finish(self.G)

    @property
    def reference_shear(self) -> float:
        return self.G

    def shear_modulus(self, f_hz) -> np.ndarray:
        return evaluation.shear_modulus(self.model, self.values(), f_hz)

    def parameters(self) -> dict:
        return {"model": "constant_loss", "G": self.G, "eta": self.eta, "bulk": self._K, "rho": self.rho,
                "name": self.name}


@dataclass(frozen=True)
class FractionalZener(Rubber):
    """Fractional-derivative standard linear solid (four parameters G₀, G∞, τ, α)."""

    G0: float = 0.0
    Ginf: float = 0.0
    tau: float = 0.0
    alpha: float = 0.0
    model = "fractional_zener"

    def __post_init__(self):
        self._finish(self.G0)

    @property
    def reference_shear(self) -> float:
        return self.G0

    def shear_modulus(self, f_hz) -> np.ndarray:
        return evaluation.shear_modulus(self.model, self.values(), f_hz)

    def parameters(self) -> dict:
        return {"model": "fractional_zener", "G0": self.G0, "Ginf": self.Ginf, "tau": self.tau,
                "alpha": self.alpha, "bulk": self._K, "rho": self.rho, "name": self.name}


@dataclass(frozen=True)
class TabulatedShear(Rubber):
    """G′(f) and G″(f) tabulated (e.g. a DMA master curve); log-f linear interpolation."""

    frequency_hz: tuple = ()
    storage: tuple = ()
    loss: tuple = ()
    source: str = "table"
    model = "tabulated"

    def __post_init__(self):
        f, g1, g2 = (np.asarray(x, float) for x in (self.frequency_hz, self.storage, self.loss))
        where = f"DMA table {self.source!r}"
        if f.ndim != 1 or f.size < 2 or g1.shape != f.shape or g2.shape != f.shape:
            raise InputError(f"{where}: needs ≥ 2 rows of frequency, storage and loss modulus")
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(g1)) and np.all(np.isfinite(g2))):
            raise InputError(f"{where}: non-finite values")
        if np.any(f <= 0) or np.any(np.diff(f) <= 0):
            raise InputError(f"{where}: frequencies must be positive and strictly increasing")
        if np.any(g1 <= 0):
            raise InputError(f"{where}: storage modulus must be > 0 (row {int(np.argmin(g1)) + 1})")
        if np.any(g2 < 0):
            raise InputError(f"{where}: loss modulus must be ≥ 0 (row {int(np.argmin(g2)) + 1}; a negative one is active)")
        self._finish(float(g1[0]))

    @property
    def reference_shear(self) -> float:
        return float(self.storage[0])

    def shear_modulus(self, f_hz) -> np.ndarray:
        f = np.asarray(f_hz, float)
        lo, hi = self.frequency_hz[0], self.frequency_hz[-1]
        bad = (f < lo * (1 - 1e-12)) | (f > hi * (1 + 1e-12))
        if np.any(bad):
            raise InputError(f"DMA table {self.source!r} covers {lo:g}–{hi:g} Hz; "
                             f"{np.asarray(f)[bad].ravel()[0]:g} Hz is outside it")
        return evaluation.shear_modulus(self.model, self.values(), f, (self.frequency_hz, self.storage, self.loss))

    def parameters(self) -> dict:
        return {"model": "tabulated", "frequency_hz": list(self.frequency_hz), "storage": list(self.storage),
                "loss": list(self.loss), "bulk": self._K, "rho": self.rho, "name": self.name, "source": self.source}

    @classmethod
    def from_csv(cls, path, **kw) -> "TabulatedShear":
        """Read a DMA table: columns ``frequency_hz`` and either ``storage_modulus_pa`` +
        ``loss_modulus_pa`` or ``storage_modulus_pa`` + ``loss_factor``."""
        path = os.fspath(path)
        try:
            rows = read_csv_rows(path)  # a missing, binary or malformed file: one message naming it
        except InputError as exc:
            raise InputError(f"DMA table: {exc}") from None
        if not rows:
            raise InputError(f"DMA table {path!r}: no data rows")
        cols = set(rows[0])
        need = {"frequency_hz", "storage_modulus_pa"}
        if not need <= cols or not ({"loss_modulus_pa", "loss_factor"} & cols):
            raise InputError(f"DMA table {path!r}: columns {sorted(cols)}; expected frequency_hz, "
                             "storage_modulus_pa and loss_modulus_pa (or loss_factor)")
        try:
            f = [float(r["frequency_hz"]) for r in rows]
            g1 = [float(r["storage_modulus_pa"]) for r in rows]
            if "loss_modulus_pa" in cols:
                g2 = [float(r["loss_modulus_pa"]) for r in rows]
            else:
                g2 = [a * float(r["loss_factor"]) for a, r in zip(g1, rows)]
        except (TypeError, ValueError) as exc:
            raise InputError(f"DMA table {path!r}: a value is not a number ({exc})") from None
        return cls(frequency_hz=tuple(f), storage=tuple(g1), loss=tuple(g2), source=path,
                   name=kw.pop("name", os.path.basename(path)), **kw)


def from_parameters(p: dict) -> Rubber:
    """Inverse of ``Rubber.parameters()``."""
    p = dict(p)
    model = p.pop("model")
    common = {k: p.pop(k) for k in ("bulk", "rho", "name") if k in p}
    if model == "constant_loss":
        return ConstantLoss(G=p["G"], eta=p["eta"], **common)
    if model == "fractional_zener":
        return FractionalZener(G0=p["G0"], Ginf=p["Ginf"], tau=p["tau"], alpha=p["alpha"], **common)
    if model == "tabulated":
        return TabulatedShear(frequency_hz=tuple(p["frequency_hz"]), storage=tuple(p["storage"]),
                              loss=tuple(p["loss"]), source=p.get("source", "table"), **common)
    raise InputError(f"unknown rubber model {model!r}")


def default_rubber() -> FractionalZener:
    """Representative carbon-black filled natural rubber at small amplitude, room temperature
    (docs/bushing.md says what these numbers are and are not — not a fit to one compound):
    G₀ = 0.5 MPa, G∞ = 50 MPa, τ = 1e-12 s, α = 0.2, so G′ ≈ 0.77 MPa at 1 Hz and 1.42 MPa at
    500 Hz, loss factor 0.11 (1 Hz) … 0.21 (500 Hz); ν = 0.4995, ρ = 1100 kg/m³."""
    return FractionalZener(name="filled NR (default)", G0=0.5e6, Ginf=50e6, tau=1e-12, alpha=0.2)


def split_coefficients(G: complex, bulk: float, rho: float, f_hz: float, mixed: bool = True) -> list:
    """Coefficients of A(ω) on the split matrices: [dev, coupling, pressure, mass] (mixed u–p) or
    [dev, vol, mass]. The pressure unknowns are scaled by s = |G*| (p = s p̃), which leaves the condensed
    D unchanged but puts all blocks at one magnitude for the factorisation."""
    w2rho = (2 * np.pi * f_hz) ** 2 * rho
    if mixed:
        sc = abs(G)
        return [G, sc, sc * sc / bulk, -w2rho]
    return [G, bulk, -w2rho]
