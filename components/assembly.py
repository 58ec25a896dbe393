"""Assembly of reduced substructures by interface compatibility, and the coupled solve.

Each connection joins two interfaces ``"compA.ifaceA"`` ↔ ``"compB.ifaceB"``:

* UCI interfaces share six global DOFs. Only the reference points and axes must agree (to a
  tolerance), so the meshes on the two sides may be non-conforming (thesis §4.2).
* Nodal (classic CB) interfaces are matched node by node by coordinates; they must conform.

With Boolean localisation L_c (component boundary DOFs → global interface DOFs), the force
balance Σ_c L_cᵀ F_c = 0 and F_c = D_c U_c + T_c (Eq 5.1) give

    (Σ_c L_cᵀ D_c L_c) U = −Σ_c L_cᵀ T_c.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .errors import InputError, InterfaceError, ModelError
from .reduction import ReducedModel

CHUNK_BYTES = 256 * 2**20


def _split(ref: str) -> tuple[str, str]:
    if ref.count(".") < 1:
        raise InputError(f"connection end {ref!r}: expected 'component.interface'")
    comp, iface = ref.split(".", 1)
    return comp, iface


@dataclass
class AssemblyResult:
    f_hz: np.ndarray
    U: np.ndarray  # (n_f, n_global) interface DOFs
    assembly: "Assembly"

    def component_boundary(self, name: str) -> np.ndarray:
        return self.U[:, self.assembly.maps[name]]

    def component_coordinates(self, name: str, load: str | None) -> list[np.ndarray]:
        """Full generalised coordinates q(ω) of a component (Eq 4.9)."""
        comp = self.assembly.components[name]
        Ub = self.component_boundary(name)
        return [comp.recover(f, Ub[k], load) for k, f in enumerate(self.f_hz)]


class Assembly:
    """Global interface problem of several reduced components."""

    def __init__(self, components: dict[str, ReducedModel], connections: list[tuple[str, str]],
                 tol: float = 1e-6):
        self.components = components
        self.maps = {name: -np.ones(c.nb, int) for name, c in components.items()}
        used: dict[tuple[str, str], str] = {}
        n = 0
        for a, b in connections:
            ends = [_split(a), _split(b)]
            for comp, iface in ends:
                if comp not in components:
                    raise InputError(f"connection {a} ↔ {b}: unknown component {comp!r} "
                                     f"(known: {sorted(components)})")
                components[comp].block(iface)  # raises for an unknown interface
                if (comp, iface) in used:
                    raise InputError(f"interface {comp}.{iface} is connected twice "
                                     f"({used[(comp, iface)]} and {a} ↔ {b})")
                used[(comp, iface)] = f"{a} ↔ {b}"
            (ca, ia), (cb, ib) = ends
            A, B = components[ca].block(ia), components[cb].block(ib)
            if A.kind != B.kind:
                raise InterfaceError(f"connection {a} ↔ {b}: cannot join a {A.kind} interface to a {B.kind} one")
            size = max(np.linalg.norm(A.ref_point), np.linalg.norm(B.ref_point), 1.0)
            if A.kind == "uci":
                if np.linalg.norm(A.ref_point - B.ref_point) > tol * size:
                    raise InterfaceError(f"connection {a} ↔ {b}: reference points differ "
                                         f"({A.ref_point} vs {B.ref_point})")
                if not np.allclose(A.axes, B.axes, atol=1e-9):
                    raise InterfaceError(f"connection {a} ↔ {b}: interface axes differ")
                g = np.arange(n, n + 6)
                self.maps[ca][A.slice] = g
                self.maps[cb][B.slice] = g
                n += 6
            else:
                if len(A.coords) != len(B.coords):
                    raise InterfaceError(f"connection {a} ↔ {b}: {len(A.coords)} vs {len(B.coords)} nodes; "
                                         "classic CB needs conforming meshes (use CB-UCI for non-conforming ones)")
                dist, idx = cKDTree(B.coords).query(A.coords)
                scale = np.ptp(A.coords, axis=0).max()
                if np.any(dist > tol * scale) or len(np.unique(idx)) != len(idx):
                    raise InterfaceError(f"connection {a} ↔ {b}: interface nodes do not coincide; classic CB "
                                         "needs conforming meshes (use CB-UCI for non-conforming ones)")
                g = n + np.arange(A.size)
                self.maps[ca][A.slice] = g
                bdofs = (3 * idx[:, None] + np.arange(3)).ravel()
                self.maps[cb][B.start + bdofs] = g
                n += A.size
        for name, c in components.items():
            for blk in c.blocks:
                if (name, blk.name) not in used:
                    raise InputError(f"interface {name}.{blk.name} is not connected to anything")
        self.n = n

    def solve(self, f_hz, load: str | None = None, progress=None) -> AssemblyResult:
        """Coupled interface response U(ω) to the components' internal load case ``load``.

        Frequencies are processed in chunks that keep the batched global matrices under
        ~256 MiB (classic CB couples hundreds of DOFs per interface).
        """
        f_hz = np.atleast_1d(np.asarray(f_hz, float))
        chunk = max(1, int(CHUNK_BYTES // (16 * max(self.n, 1) ** 2)))
        U = np.empty((len(f_hz), self.n), complex)
        for a in range(0, len(f_hz), chunk):
            U[a:a + chunk] = self._solve_chunk(f_hz[a:a + chunk], load)
            if progress is not None:
                progress(min(chunk, len(f_hz) - a))
        return AssemblyResult(f_hz, U, self)

    def _solve_chunk(self, f_hz, load):
        Dg = np.zeros((len(f_hz), self.n, self.n), complex)
        Tg = np.zeros((len(f_hz), self.n), complex)
        for name, c in self.components.items():
            D, T = c.dynamic_stiffness(f_hz, load)
            m = self.maps[name]
            Dg[:, m[:, None], m[None, :]] += D
            Tg[:, m] += T
        bad = ~np.isfinite(Dg).all(axis=(1, 2)) | ~np.isfinite(Tg).all(axis=1)
        if bad.any():
            raise ModelError(f"non-finite dynamic stiffness at {f_hz[bad][0]:g} Hz")
        # singular (ungrounded / mechanism): smallest singular value of D scaled by each DOF's own
        # stiffness-and-inertia scale diag(S_ΣΣ) + max(ω², ω₁²) diag(W_ΣΣ) (ω₁: the component's first
        # inner mode). A free body's D(0) is ~0 in every direction, so cond(D) alone misses it.
        w2 = (2 * np.pi * f_hz) ** 2
        diag = np.zeros((len(f_hz), self.n))
        for name, c in self.components.items():
            if not hasattr(c, "S_bb"):  # an FMU or other opaque component: no inner scale known
                diag[:] = 0.0
                break
            w_ref = np.maximum(w2, c.omega2[0] if c.n_modes else 0.0)
            diag[:, self.maps[name]] += np.abs(np.diag(c.S_bb)) + w_ref[:, None] * np.abs(np.diag(c.W_bb))
        if self.n <= 400 and np.all(diag > 0):
            d = 1.0 / np.sqrt(diag)
            smin = np.linalg.svd(d[:, :, None] * Dg * d[:, None, :], compute_uv=False)[:, -1]
            k = np.flatnonzero(smin < 1e-10)
            if k.size:
                raise ModelError(f"the assembled dynamic stiffness is singular at {f_hz[k[0]]:g} Hz "
                                 f"(scaled smallest singular value {smin[k[0]]:.2g}): "
                                 "the coupled structure is not grounded or has a free mechanism")
        try:
            return np.linalg.solve(Dg, -Tg[..., None])[..., 0]
        except np.linalg.LinAlgError:
            raise ModelError("the assembled dynamic stiffness is singular at some frequency in "
                             f"{f_hz.min():g}–{f_hz.max():g} Hz: the coupled structure is not grounded") from None
