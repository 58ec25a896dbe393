"""A reduced substructure in the block form of thesis Eq 4.10, and its condensation to D(ω), T(ω).

Generalised coordinates q = [q_Σ (interface), q_Λ (modal)]. With static constraint modes and
mass-normalised fixed-interface modes the projected matrices are

    S = [[S_ΣΣ, 0], [0, diag(ω_n²)]],   S_η = [[S^η_ΣΣ, S^η_ΣΛ], [S^η_ΛΣ, S^η_ΛΛ]],   W = [[W_ΣΣ, W_ΣΛ], [W_ΛΣ, I]],

and G = ΘᵀF per internal load case. Condensation to the interface (Eq 5.1), A(ω) = S + iS_η − ω²W:

    D(ω) = A_ΣΣ − A_ΣΛ A_ΛΛ⁻¹ A_ΛΣ,       T(ω) = −(G_Σ − A_ΣΛ A_ΛΛ⁻¹ G_Λ),

so that F = D U + T is the force the surroundings apply to the substructure at its interface.
When the loss factor is uniform over the substructure S^η_ΛΛ = η diag(ω_n²) is diagonal (stored as
a vector) and each frequency line costs O(n_Σ² m).

Made by :func:`components.reduction.craig_bampton` (from an FE model) or
:func:`components.reduction.from_matrices` (from a partner's reduced matrices).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import evaluation
from ..contract import Interface, check_load_case
from ..errors import InputError, ModelError
from ..values import number

UNLIMITED_HZ = 1e5  # the validity declared for an exact condensation (no inner modes dropped)
MEMO_BYTES = 512 * 2**20  # per component: memoised D(ω) of recent frequency grids …
MEMO_GRIDS = 8  # … at most this many (an FMU asks one line at a time)
COMPLEX_MODES_MIN = evaluation.COMPLEX_MODES_MIN  # a full S^η_ΛΛ this large is diagonalised once
ARRAYS = ("S_bb", "Se_bb", "W_bb", "Se_bi", "W_bi", "omega2", "Se_ii")  # the file form's blocks


@dataclass
class ReducedModel:
    """Reduced substructure, stored by blocks (Eq 4.10); implements :class:`components.contract.Component`.

    Attributes
    ----------
    S_bb, Se_bb, W_bb : interface blocks S_ΣΣ, S^η_ΣΣ, W_ΣΣ
    Se_bi, W_bi : coupling blocks S^η_ΣΛ, W_ΣΛ (S_ΣΛ = 0 for static constraint modes)
    omega2 : (m,) ω_n² of the inner modes (S_ΛΛ = diag(ω_n²), W_ΛΛ = I)
    Se_ii : S^η_ΛΛ, (m,) diagonal when the loss factor is uniform, else (m, m)
    loads : {load case: generalised load vector G = ΘᵀF (n_dofs + m,)}
    basis, free_dofs, ndof_fe : Θ on the FE model's free DOFs, kept on request to recover displacements
    valid_hz : the highest frequency the reduction is declared valid to (its kept inner modes reach 1.5 ×
        that, the usual rule); None: 1/1.5 of its highest inner mode (:data:`UNLIMITED_HZ` without any)
    outputs : {name: reduced observation matrix OΘ (n_out, n_dofs + m)}: linear functions y = OΘ q of the
        substructure's motion kept through the reduction (:meth:`output_frf`)
    """

    name: str
    method: str
    interfaces: list[Interface]
    S_bb: np.ndarray
    Se_bb: np.ndarray
    W_bb: np.ndarray
    Se_bi: np.ndarray
    W_bi: np.ndarray
    omega2: np.ndarray
    Se_ii: np.ndarray
    loads: dict[str, np.ndarray]
    basis: np.ndarray | None = None
    free_dofs: np.ndarray | None = None
    ndof_fe: int = 0
    timings: dict = field(default_factory=dict)
    valid_hz: float | None = None
    outputs: dict = field(default_factory=dict)
    #: the tunable damping factor s: the S^η blocks are s × their values at s = 1 (:meth:`base_damping`)
    loss_scale: float = field(default=1.0, init=False)
    _base_Se: tuple | None = field(default=None, init=False, repr=False, compare=False)
    _memo: dict = field(default_factory=dict, init=False, repr=False, compare=False)  # recent D(ω) grids
    _cmodes: tuple | None = field(default=None, init=False, repr=False, compare=False)  # complex modes, by key

    def __post_init__(self):
        self.diagonal = self.Se_ii.ndim == 1
        if self.valid_hz is not None:  # declared: a frequency ≥ 0 (a file's meta, a partner's statement)
            self.valid_hz = number(self.valid_hz, f"component {self.name!r}: valid_hz", minimum=0.0, finite=False)
        if self.valid_hz is None:
            top = float(np.sqrt(max(self.omega2.max(initial=0.0), 0.0)) / (2 * np.pi))
            self.valid_hz = min(top / 1.5, UNLIMITED_HZ) if top > 0 else UNLIMITED_HZ

    @property
    def valid_range_hz(self) -> tuple[float, float]:
        return 0.0, float(self.valid_hz)

    # -- the contract ---------------------------------------------------------------------------
    @property
    def n_dofs(self) -> int:
        return self.S_bb.shape[0]

    @property
    def load_cases(self) -> tuple[str, ...]:
        return tuple(self.loads)

    @property
    def n_modes(self) -> int:
        return len(self.omega2)

    def dynamic_stiffness(self, f_hz, load: str | None = None):
        """D(ω) (n_f, n_Σ, n_Σ) and T(ω) (n_f, n_Σ) for frequencies in Hz (Eq 5.1).

        The last result is memoised on (frequencies, load): a component reused unchanged in a
        parameter study (a steel part while the rubber varies) is condensed once.
        """
        f_hz = np.atleast_1d(np.asarray(f_hz, float))
        g = self.load_vector(load)
        key = (f_hz.tobytes(), load)
        memo = self._memo
        if key in memo:
            return memo[key]
        nb = self.n_dofs
        D = np.empty((len(f_hz), nb, nb), complex)
        T = np.empty((len(f_hz), nb), complex)
        modes = self._complex_modes()
        g_m = None if modes is None else modes[1].T @ g[nb:]  # the modal load, once for the grid
        for k, f in enumerate(f_hz):
            D[k], T[k] = self.condense(f, g, g_m)
        if D.nbytes <= MEMO_BYTES:
            while memo and (len(memo) >= MEMO_GRIDS or sum(d.nbytes for d, _ in memo.values()) + D.nbytes > MEMO_BYTES):
                memo.pop(next(iter(memo)))  # oldest first
            memo[key] = (D, T)
        return D, T

    def reference_stiffness(self) -> np.ndarray:
        """|diag S_ΣΣ| + ω₁² |diag W_ΣΣ| (ω₁: the first inner mode): a free body's D(0) vanishes, its
        inner stiffness does not."""
        w1 = self.omega2[0] if self.n_modes else 0.0
        return np.abs(np.diag(self.S_bb)) + w1 * np.abs(np.diag(self.W_bb))

    def tunable_parameters(self) -> dict[str, float]:
        return {"loss_scale": self.loss_scale}

    def base_damping(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(S^η_ΣΣ, S^η_ΣΛ, S^η_ΛΛ) at loss_scale 1: what an FMU of the component carries."""
        if self._base_Se is not None:
            return self._base_Se
        return self.Se_bb, self.Se_bi, self.Se_ii

    def set_parameters(self, values: dict) -> None:
        """``loss_scale`` s ≥ 0 multiplies the damping: S_η blocks = s × their values at s = 1."""
        for k, v in values.items():
            if k != "loss_scale":
                raise InputError(f"component {self.name!r}: unknown parameter {k!r} (tunable: loss_scale)")
            v = number(v, f"component {self.name!r}: parameter loss_scale")
            if not v >= 0:
                raise InputError(f"component {self.name!r}: loss_scale={v} must be ≥ 0 (a negative one is active)")
            if self._base_Se is None:
                self._base_Se = (self.Se_bb.copy(), self.Se_bi.copy(), self.Se_ii.copy())
            if v != self.loss_scale:
                self.Se_bb, self.Se_bi, self.Se_ii = (v * x for x in self._base_Se)
                self._memo, self._cmodes = {}, None
                self.loss_scale = v

    def close(self) -> None:
        pass

    # -- condensation ---------------------------------------------------------------------------
    def load_vector(self, load: str | None) -> np.ndarray:
        """The generalised load vector G of ``load`` (zeros for None)."""
        check_load_case(self, load)
        return np.zeros(self.n_dofs + self.n_modes) if load is None else self.loads[load]

    def _blocks_at(self, omega: float):
        w2 = omega**2
        A_bb = self.S_bb + 1j * self.Se_bb - w2 * self.W_bb
        A_bi = 1j * self.Se_bi - w2 * self.W_bi
        if self.diagonal:
            A_ii = self.omega2 + 1j * self.Se_ii - w2
        else:
            A_ii = np.diag(self.omega2 - w2) + 1j * self.Se_ii
        return A_bb, A_bi, A_ii

    def condense(self, f_hz: float, g: np.ndarray, g_m: np.ndarray | None = None):
        """One frequency line of Eq 5.1: D = A_ΣΣ − A_ΣΛ A_ΛΛ⁻¹ A_ΛΣ, T = −(G_Σ − A_ΣΛ A_ΛΛ⁻¹ G_Λ),
        for the generalised load vector ``g`` (:func:`components.evaluation.reduced_line`, or
        :func:`~components.evaluation.modal_line` for a large full S^η_ΛΛ: the kernels the FMUs run too).
        Not memoised; ``g_m``: Vᵀ G_Λ where the caller has it."""
        modes = self._complex_modes()
        if modes is None:
            return evaluation.reduced_line(f_hz, self.S_bb, self.Se_bb, self.W_bb, self.Se_bi, self.W_bi,
                                           self.omega2, self.Se_ii, g)
        mu, V, SeV, WV = modes
        nb = self.n_dofs
        g_m = V.T @ g[nb:] if g_m is None else g_m
        return evaluation.modal_line(f_hz, self.S_bb, self.Se_bb, self.W_bb, mu, SeV, WV, g[:nb], g_m)

    def _complex_modes(self):
        """For a large full S^η_ΛΛ: μ, V with diag(ω_n²) + iS^η_ΛΛ = V diag(μ) Vᵀ, VᵀV = I (complex modes,
        :func:`components.evaluation.complex_modes`, computed once per loss_scale and kept with the
        component, in its cache entry too), and S^η_ΣΛ V, W_ΣΛ V — each line then costs O(n_Σ² m) instead
        of an (m, m) solve. None where S^η_ΛΛ is diagonal, small, or its modes are too close to separate
        accurately."""
        if self.diagonal or self.n_modes < COMPLEX_MODES_MIN:
            return None
        key = self.loss_scale  # the damping blocks change only through set_parameters, which drops the modes
        hit = self._cmodes
        if hit is not None and hit[0] == key:
            return hit[1]
        found = evaluation.complex_modes(self.omega2, self.Se_ii)
        modes = None if found is None else (*found, self.Se_bi @ found[1], self.W_bi @ found[1])
        self._cmodes = (key, modes)
        return modes

    def known_complex_modes(self, mu: np.ndarray, V: np.ndarray) -> None:
        """Take complex modes computed before (a component file's, checked there) for the current damping."""
        self._cmodes = (self.loss_scale, (mu, V, self.Se_bi @ V, self.W_bi @ V))

    def modal_form(self):
        """(μ, S^η_ΣΛ V, W_ΣΛ V, {load: Vᵀ G_Λ}) of the complex modes at loss_scale 1 — what an FMU carries
        beside the blocks so that it need not decompose the inner block itself — or None where the lines
        are solved directly (:meth:`_complex_modes`)."""
        if self.diagonal or self.n_modes < COMPLEX_MODES_MIN:
            return None
        scale = self.loss_scale
        if scale != 1.0:
            self.set_parameters({"loss_scale": 1.0})
        try:
            modes = self._complex_modes()
            if modes is None:
                return None
            mu, V, SeV, WV = modes
            nb = self.n_dofs
            return mu, SeV, WV, {k: V.T @ g[nb:] for k, g in self.loads.items()}
        finally:
            if scale != 1.0:
                self.set_parameters({"loss_scale": scale})

    def recover(self, f_hz: float, q_b: np.ndarray, load: str | None = None) -> np.ndarray:
        """Full generalised coordinates q for boundary motion q_b at one frequency (Eq 4.9)."""
        _, A_bi, A_ii = self._blocks_at(2 * np.pi * f_hz)
        g = self.load_vector(load)
        rhs = g[self.n_dofs:] - A_bi.T @ q_b
        if self.n_modes == 0:
            q_i = np.zeros(0, complex)
        elif self.diagonal:
            q_i = rhs / A_ii
        else:
            q_i = np.linalg.solve(A_ii, rhs)
        return np.concatenate([q_b, q_i])

    def output_frf(self, f_hz, output: str) -> np.ndarray:
        """y per unit interface force on the free component: (n_f, n_out, n_dofs) for frequencies in Hz.

        For interface forces F (component axes) and no internal load the interface motion is
        q_Σ = D(ω)⁻¹ F (Eq 5.1), the modal coordinates q_Λ = −A_ΛΛ⁻¹ A_ΛΣ q_Σ (Eq 4.9) and y = OΘ q.
        Column j is the output for a unit force (moment) at interface DOF j: a transfer function of the
        component alone, independent of what it is coupled to — what a receiver's NTF is.
        """
        if output not in self.outputs:
            raise InputError(f"component {self.name!r}: no output {output!r} (it has {sorted(self.outputs) or 'none'})")
        O = self.outputs[output]
        f_hz = np.atleast_1d(np.asarray(f_hz, float))
        D, _ = self.dynamic_stiffness(f_hz)
        nb = self.n_dofs
        out = np.empty((len(f_hz), O.shape[0], nb), complex)
        modes = self._complex_modes()
        if modes is not None:  # A_ΛΛ = V diag(μ − ω²) Vᵀ: O_Λ q_Λ = −(O_Λ V) diag(1/(μ − ω²)) (A_ΣΛ V)ᵀ q_Σ
            mu, _, SeV, WV = modes
            OV = O[:, nb:] @ modes[1]
        for k, f in enumerate(f_hz):
            try:
                Xb = np.linalg.solve(D[k], np.eye(nb))
            except np.linalg.LinAlgError:
                raise ModelError(f"component {self.name!r}: D is singular at {f:g} Hz (a free component at 0 Hz "
                                 "has no response to a force)") from None
            w2 = (2 * np.pi * f) ** 2
            if modes is not None:
                z = -((1j * SeV - w2 * WV).T @ Xb) / (mu - w2)[:, None]
                out[k] = O[:, :nb] @ Xb + OV @ z
                continue
            _, A_bi, A_ii = self._blocks_at(2 * np.pi * f)
            rhs = -A_bi.T @ Xb
            Xi = rhs / A_ii[:, None] if self.diagonal else np.linalg.solve(A_ii, rhs)
            out[k] = O[:, :nb] @ Xb + O[:, nb:] @ Xi
        return out

    # -- the full projected matrices and physical recovery ----------------------------------------
    @property
    def S(self) -> np.ndarray:
        """Full projected stiffness ΘᵀKΘ (Eq 4.8), dense."""
        return np.block([[self.S_bb, np.zeros_like(self.W_bi)], [np.zeros_like(self.W_bi.T), np.diag(self.omega2)]])

    @property
    def S_eta(self) -> np.ndarray:
        Se_ii = np.diag(self.Se_ii) if self.diagonal else self.Se_ii
        return np.block([[self.Se_bb, self.Se_bi], [self.Se_bi.T, Se_ii]])

    @property
    def W(self) -> np.ndarray:
        """Full projected mass ΘᵀMΘ (Eq 4.8), dense."""
        return np.block([[self.W_bb, self.W_bi], [self.W_bi.T, np.eye(self.n_modes)]])

    def displacement(self, q: np.ndarray) -> np.ndarray:
        """Physical FE displacement vector (fixed DOFs zero) of generalised coordinates q."""
        if self.basis is None:
            raise ModelError(f"component {self.name!r} was reduced without keeping its basis Θ")
        u = np.zeros(self.ndof_fe, complex)
        u[self.free_dofs] = self.basis @ q
        return u

    def mass_matrix_rms(self, q: np.ndarray, mass: float) -> float:
        """Spatial RMS displacement magnitude sqrt(∫|u|²ρ dV / m) = sqrt(qᴴWq / m)."""
        qb, qi = q[: self.n_dofs], q[self.n_dofs:]
        e = np.conj(qb) @ (self.W_bb @ qb) + 2 * np.conj(qb) @ (self.W_bi @ qi) + np.vdot(qi, qi)
        return float(np.sqrt(max(np.real(e), 0.0) / mass))
