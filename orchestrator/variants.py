"""Many variants of a few components against the rest of a system condensed once: a sweep of one bushing's
angle, a Monte Carlo over placements, an optimiser's population.

:class:`Variants` owns the condensation (:class:`components.coupling.Condensed`), the state of the fixed
components it was made from, and the receiver's map through it; :meth:`Variants.evaluate` gives the power
into the receiver (and the target pressures) of each placement of the changing components.
"""
from __future__ import annotations

import numpy as np

from components import checks
from components.contract import HasBatchedVariants
from components.coupling import Condensed
from components.errors import ModelError


def _where(placement) -> tuple:
    return (*np.asarray(placement.position, float).tolist(), *np.asarray(placement.angles_deg, float).tolist())


def _rotated(D, T, transforms) -> tuple[np.ndarray, np.ndarray]:
    """(D′, T′) (n_s, n_f, …) of D (n_f, n, n) or (n_s, n_f, n, n) and T turned by each variant's T_c (None:
    the identity): D′ = T_cᵀ D T_c as two products of all lines at once (D T_c, then (D T_c)ᵀ T_c — which
    is T_cᵀ D T_c as D is symmetric)."""
    n_s, n = len(transforms), D.shape[-1]
    Tc = np.array([np.eye(n) if t is None else t for t in transforms]).astype(complex)  # (n_s, n, n)
    D = np.broadcast_to(D, (n_s,) + D.shape[-3:])
    shape = D.shape
    Y = (D.reshape(n_s, -1, n) @ Tc).reshape(shape)
    Dp = (np.ascontiguousarray(np.swapaxes(Y, -1, -2)).reshape(n_s, -1, n) @ Tc).reshape(shape)
    return Dp, np.swapaxes(Tc, -1, -2)[:, None] @ T


class Variants:
    """The rest of ``system`` condensed onto the global DOFs of ``changing``, at its present placements and
    parameters."""

    def __init__(self, system, changing):
        self.system = system
        self.changing = list(changing)
        coupling = system.coupling_now()
        parts = system.parts(coupling)
        fixed = {n: p for n, p in parts.items() if n not in self.changing}
        self.condensed = Condensed(coupling, fixed, self.changing)
        self._fixed_state = {n: (*system.local(n), _where(system.placements[n])) for n in fixed}
        self._receiver_map = None  # [G; D′_r G], [g; D′_r g + T′_r] with the receiver fixed, made once

    def stale(self) -> list[str]:
        """The fixed components whose data (D, T arrays) or placement changed since the condensation."""
        s = self.system
        return sorted(n for n, (D, T, a) in self._fixed_state.items()
                      if not (s.local(n)[0] is D and s.local(n)[1] is T and _where(s.placements[n]) == a))

    def is_current(self) -> bool:
        return not self.stale()

    def _current(self):
        """The system, once the condensation is known to be of its present fixed components."""
        stale = self.stale()
        if stale:
            raise ModelError(f"{self.system.spec.path}: the condensation is stale: fixed component(s) {stale} "
                             "changed since it was made")
        return self.system

    def _receiver_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """([G; D′_r G], [g; D′_r g + T′_r]): the fixed receiver's motion and force from U_c, made once."""
        if self._receiver_map is None:
            cpl = self.condensed.coupling
            G, g = self.condensed.rows(cpl.maps[self.system.spec.receiver])
            D_r, T_r = self.system.parts(cpl)[self.system.spec.receiver]
            self._receiver_map = (np.concatenate([G, D_r @ G], axis=1), np.concatenate([g, D_r @ g + T_r], axis=1))
        return self._receiver_map

    def evaluate(self, moves: list[dict]) -> tuple[np.ndarray, np.ndarray | None]:
        """The results of :meth:`orchestrator.model.System.evaluate` for many placements of the changing
        components, the rest as it is now: ``moves`` [{component: Placement}] → the power into the receiver
        per path and DOF (P, n_f, n_paths, 6, n_loads) [W] and, with NTFs, the target pressures
        (P, n_f, n_targets, n_loads) [Pa] (else None). The system's placements are left alone.

        A move costs the rotation of the changing components, the condensed solve and the receiver's force
        and motion alone: with the receiver fixed, U_r = G U_c + g (:meth:`Condensed.rows`) and
        F_r = D′_r U_r + T′_r = (D′_r G) U_c + (D′_r g + T′_r) (Eq 5.1), mapped once per condensation;
        power ½ Re(F_r · (iω U_r)*) = ½ ω Im(F_r · U_r*) (Eq 5.3)."""
        s = self._current()
        rec, cond = s.spec.receiver, self.condensed
        cpl = cond.coupling
        w = (2 * np.pi * s.f_hz)[:, None, None]
        fixed_rec = rec not in self.changing
        if fixed_rec:
            GH, gh = self._receiver_rows()  # [U_r; F_r] = [G; D′_r G] U_c + [g; D′_r g + T′_r]
            nr = GH.shape[1] // 2
        H_ntf = s.ntf_lines()
        power, pressure = [], []
        for mv in moves:
            c = cpl.moved({n: mv[n] for n in self.changing})
            parts = {n: c.to_global(n, *s.local(n)) for n in self.changing}
            if fixed_rec:
                UF = GH @ cond.solve_changing(parts) + gh
                U_r, F = UF[:, :nr], UF[:, nr:]
            else:
                D_r, T_r = parts[rec]
                U_r = cond.solve(parts)[:, cpl.maps[rec], :]
                F = D_r @ U_r + T_r
            P = 0.5 * w * (F.imag * U_r.real - F.real * U_r.imag)
            power.append(P.reshape(P.shape[0], -1, 6, P.shape[-1]))
            if H_ntf is not None:  # the receiver's forces in its own axes, those of its NTFs
                Tr = c.transform(rec)
                pressure.append(H_ntf @ (F if Tr is None else Tr @ F))
        return np.array(power), (np.array(pressure) if H_ntf is not None else None)

    def evaluate_batch(self, variants: list[dict]) -> tuple[np.ndarray, np.ndarray | None]:
        """:meth:`evaluate` of many variants at once, the changing components' parameters varied too:
        ``variants`` [{component: (Placement, parameters)}], the parameters (a dict, maybe empty) as
        :meth:`System.set_parameters` takes them, on top of the component's present ones. A component whose
        parameters vary must be :class:`components.contract.HasBatchedVariants` (its T does not depend on
        them); its own parameters are left alone. The receiver must be one of the fixed components.

        The same equations as :meth:`evaluate` on stacked arrays: the changing components' D of every variant
        from one call each, T_cᵀ D T_c for all variants and lines as one stacked product, and one stacked
        solve of the condensed system — no work per variant but its placement's connection check."""
        s = self._current()
        rec, cond = s.spec.receiver, self.condensed
        if rec in self.changing:
            raise ModelError(f"{s.spec.path}: batched variants need the receiver {rec!r} fixed")
        cpl = cond.coupling
        f = s.f_hz
        moved = [cpl.moved({n: v[n][0] for n in self.changing}) for v in variants]  # checks every connection
        parts = {}
        for n in self.changing:
            D, T = s.local(n)
            tuned = [v[n][1] for v in variants]
            if any(tuned):
                comp = s.components[n]
                if not isinstance(comp, HasBatchedVariants):
                    raise ModelError(f"{s.spec.path}: component {n!r} cannot give many parameter variants at once")
                D = comp.variant_stiffness(tuned, f)
                checks.check_finite(f"component {n!r} ({s.spec.components[n].source})", f, D, T)
            parts[n] = _rotated(D, T, [c.transform(n) for c in moved])
        GH, gh = self._receiver_rows()
        nr = GH.shape[1] // 2
        UF = GH @ cond.solve_changing(parts) + gh  # (n_s, n_f, 2 n_r, n_loads)
        U_r, F = UF[..., :nr, :], UF[..., nr:, :]
        w = (2 * np.pi * f)[:, None, None]
        P = 0.5 * w * (F.imag * U_r.real - F.real * U_r.imag)
        power = P.reshape(P.shape[:2] + (-1, 6, P.shape[-1]))
        H_ntf = s.ntf_lines()
        if H_ntf is None:
            return power, None
        Tr = cpl.transform(rec)  # the receiver's forces in its own axes, those of its NTFs
        return power, H_ntf @ (F if Tr is None else Tr @ F)
