"""A system ready to evaluate: components built or loaded once, their D(ω), T(ω) cached in their own
axes, so a placement change (a bushing rotation) costs only D′ = TᵀDT and a batched solve — no new FE.

Examples
--------
>>> from orchestrator.model import build_system
>>> s = build_system("suspension", progress=False)        # doctest: +SKIP
>>> P0 = s.evaluate().power_total                         # doctest: +SKIP  (n_f, n_loads) W into the car
>>> s.set_parameter("bushing1", "angle_x", 30.0)          # doctest: +SKIP  a rotation: no new FE
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from components.contract import HasValidity, outputs_of, valid_range
from components.coupling import PLACEMENT_PARAMS, Condensed, Coupling, Response, path_names
from components.errors import InputError, ModelError

from .system import SystemSpec, load_system


@dataclass
class SystemResult:
    """The coupled response of a system and the power into its receiver (Eq 5.3)."""

    response: Response
    receiver: str
    paths: list[tuple[str, str, str]]  # (receiver interface, partner component, partner interface)
    power_dof: np.ndarray  # (n_f, n_paths, 6, n_loads) into the receiver, global axes
    ntf: np.ndarray | None = None  # (n_f, n_targets, 6 n_paths) receiver NTFs at f_hz, its interface axes
    targets: list[str] | None = None

    @property
    def f_hz(self) -> np.ndarray:
        return self.response.f_hz

    @property
    def loads(self) -> list[str]:
        return self.response.loads

    @property
    def U(self) -> np.ndarray:  # (n_f, n_global, n_loads), global axes
        return self.response.U

    @property
    def power_path(self) -> np.ndarray:  # (n_f, n_paths, n_loads)
        return self.power_dof.sum(axis=2)

    @property
    def power_total(self) -> np.ndarray:  # (n_f, n_loads)
        return self.power_dof.sum(axis=(1, 2))

    @property
    def path_names(self) -> list[str]:
        return path_names(self.paths)

    def component_power(self) -> dict[str, np.ndarray]:
        """Net power into every component through its interfaces (n_f, n_loads); for a loaded
        component this is minus what it delivers, the rest of its input being the load's."""
        return {n: self.response.power_into(n).sum(axis=1) for n in self.response.coupling.components}

    def interface_forces(self) -> dict[str, np.ndarray]:
        """F = D′U + T′ (n_f, nb, n_loads) on every component at its interfaces, global axes."""
        return {n: self.response.interface_forces(n) for n in self.response.coupling.components}

    def receiver_forces(self) -> np.ndarray:
        """F (n_f, 6 n_paths, n_loads) on the receiver at its interfaces, in its own interface axes (the
        axes its NTFs are given in)."""
        F = self.response.interface_forces(self.receiver)
        Tc = self.response.coupling.transform(self.receiver)
        return F if Tc is None else np.einsum("ij,fjl->fil", Tc, F)

    def target_pressure(self) -> tuple[np.ndarray, np.ndarray]:
        """(p, c): the pressure phasors p (n_f, n_targets, n_loads) [Pa] at the receiver's NTF targets and
        the contribution of every receiver interface DOF c (n_f, n_targets, 6 n_paths, n_loads), p = Σ c
        (:func:`components.tpa.contributions`)."""
        from components.tpa import contributions

        if self.ntf is None:
            raise InputError(f"receiver {self.receiver!r} has no noise transfer functions (ntf = \"FILE\")")
        c = contributions(self.ntf, self.receiver_forces())
        return c.sum(axis=2), c


class System:
    """The components of a :class:`SystemSpec` with cached frequency data."""

    def __init__(self, spec: SystemSpec, components: dict, f_hz=None):
        self.spec = spec
        self.components = components
        self.f_hz = np.asarray(spec.frequencies if f_hz is None else f_hz, float)
        self.placements = {n: c.placement for n, c in spec.components.items()}
        for ld in spec.loads:
            comp = components[ld.component]
            if ld.case not in comp.load_cases:
                raise InputError(f"{spec.path}: load {ld.name!r}: component {ld.component!r} has no load case "
                                 f"{ld.case!r} (it has {sorted(comp.load_cases) or 'none'})")
        self._check_validity()
        self.ntf = spec.components[spec.receiver].ntf
        if self.ntf is not None:
            self.ntf.check_receiver(components[spec.receiver].interfaces, spec.receiver)
            self.ntf.at(self.f_hz)  # a table that does not cover the frequencies fails before any solve
        self.coupling = self._coupling()
        self._local: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.refresh()
        self._check_damping()

    def _check_damping(self) -> None:
        """A system in which no component dissipates takes no power into its receiver, and a line on one of
        its resonances is singular: a warning (the result is exact, but rarely what was meant)."""
        pos = self.f_hz > 0
        if pos.any() and all(not np.any(D[pos].imag) for D, _ in self._local.values()):
            import warnings

            from components.errors import UCIWarning

            warnings.warn(f"{self.spec.path}: no component has damping (Im D = 0 at every line): the power into "
                          f"{self.spec.receiver!r} is zero and a line on a resonance is singular; give a loss factor",
                          UCIWarning, stacklevel=2)

    def _coupling(self) -> Coupling:
        return Coupling(self.components, self.spec.connections, self.placements, where=self.spec.path)

    @property
    def paths(self) -> list[tuple[str, str, str]]:
        return self.coupling.paths(self.spec.receiver)

    # -- cached component data ---------------------------------------------------------------------
    def refresh(self, names=None) -> None:
        """(Re)compute D(ω) and T(ω) (per load) of the given components (default: all)."""
        from fmus.workers import fetch_all

        names = list(self.components) if names is None else list(names)
        f = self.f_hz
        req = {}
        for n in names:
            cases = [ld for ld in self.spec.loads if ld.component == n]
            req[(n, None)] = (self.components[n], f, cases[0].case if cases else None)
            for ld in cases[1:]:
                req[(n, ld.name)] = (self.components[n], f, ld.case)
        got = fetch_all(req)
        for n in names:
            D = got[(n, None)][0]
            T = np.zeros(D.shape[:2] + (len(self.spec.loads),), complex)
            for li, ld in enumerate(self.spec.loads):
                if ld.component == n:
                    key = (n, None) if (n, ld.name) not in got else (n, ld.name)
                    T[:, :, li] = got[key][1] * ld.factor(f)[:, None]
            self._check(n, D, T)
            self._local[n] = (D, T)

    def _check_validity(self) -> None:
        """Frequencies outside a component's declared validity (a reduction's kept modes reach 1.5 × its
        limit, a reduced bushing's validated range, an FMU's frequency_min/max): a warning naming the
        component and both ranges, or an error when the system is ``strict``."""
        f0, f1 = float(self.f_hz.min()), float(self.f_hz.max())
        for name, comp in self.components.items():
            if not isinstance(comp, HasValidity):
                continue
            lo, hi = valid_range(comp)
            if f1 > hi * (1 + 1e-9) or f0 < lo * (1 - 1e-9) - 1e-12:
                self._flag(f"component {name!r} ({self.spec.components[name].source}) is declared valid over "
                           f"{lo:g}–{hi:g} Hz; the system asks for {f0:g}–{f1:g} Hz",
                           ": results outside that range are not trustworthy (re-reduce the component with a "
                           "higher freq_limit)")

    def _flag(self, msg: str, consequence: str) -> None:
        """A suspicious input: an :class:`InputError` when the system is ``strict``, else a UCIWarning."""
        if self.spec.strict:
            raise InputError(msg)
        import warnings

        from components.errors import UCIWarning

        warnings.warn(msg + consequence, UCIWarning, stacklevel=3)

    def _check(self, name, D, T):
        """Every route into a component (built-in, FMU, file, table) gets the same checks of its data: finite
        (an error), reciprocal (D = Dᵀ) and passive (Im D ⪰ 0 for ω > 0) to 1e-6 — a warning, or an error
        when the system is ``strict`` (system file ``strict = true``, ``--strict``)."""
        self._check_finite(name, D, T)
        from components import checks

        src = self.spec.components[name].source
        pos = self.f_hz > 0
        active = (np.zeros(len(self.f_hz)) if checks.passive_within(D[pos], 1e-6)  # the cheap proof first
                  else np.where(pos, checks.activity_per_line(D), 0.0))
        for what, values in (("not reciprocal (D ≠ Dᵀ)", checks.asymmetry_per_line(D)),
                             ("active (Im D has a negative eigenvalue)", active)):
            bad = values > 1e-6
            if bad.any():
                k = int(np.argmax(values))
                self._flag(f"component {name!r} ({src}): D(ω) is {what} at {int(bad.sum())} of {len(values)} "
                           f"lines, worst {values[k]:.3g} at {self.f_hz[k]:g} Hz",
                           "; results may be wrong (strict = true in the system file or --strict makes this an error)")

    def _check_finite(self, name, D, T):
        for label, X in (("D", D), ("T", T)):
            if not np.all(np.isfinite(X)):
                k = int(np.flatnonzero(~np.isfinite(X.reshape(len(self.f_hz), -1)).all(axis=1))[0])
                raise InputError(f"component {name!r} ({self.spec.components[name].source}): non-finite {label} "
                                 f"at {self.f_hz[k]:g} Hz")

    def set_parameter(self, comp: str, param: str, value: float) -> None:
        """A placement (x, y, z, angle_x, angle_y, angle_z) or a component parameter."""
        self.set_parameters(comp, {param: value})

    def set_parameters(self, comp: str, values: dict) -> None:
        """Several parameters of one component at once (placements and tunables; the component's D(ω) is
        recomputed once, after all of them — a rubber whose G0 and G∞ change together never passes through
        the intermediate state)."""
        if comp not in self.components:
            raise InputError(f"unknown component {comp!r} (components: {', '.join(self.components)})")
        c = self.components[comp]
        tun = c.tunable_parameters()
        unknown = [p for p in values if p not in PLACEMENT_PARAMS and p not in tun]
        if unknown:
            raise InputError(f"component {comp!r}: unknown parameter {unknown[0]!r} (placement: "
                             f"{', '.join(PLACEMENT_PARAMS)}; tunable: {', '.join(tun) or 'none'})")
        for p, v in values.items():
            if p in PLACEMENT_PARAMS:
                self.placements[comp] = self.placements[comp].with_(p, v, f"component {comp!r}: placement")
        tunables = {p: v for p, v in values.items() if p not in PLACEMENT_PARAMS}
        if tunables:
            source = self.__dict__.get("_ntf_model") if comp == self.spec.receiver else None
            if source is not None and (not source.kind or not outputs_of(c)):
                raise InputError(f"component {comp!r}: its NTFs come from its acoustic model (ntf = \"model\"), "
                                 "which its FMU does not carry" + (" (the archive holds them as a table for the "
                                 "parameters it was exported with)" if not source.kind else "")
                                 + ": tuning it would leave them stale; run the system file in-process")
            c.set_parameters(tunables)
            self.refresh([comp])
            if source is not None:  # the body's damping is the air's too: its NTFs change with it
                from .registry import model_ntf

                self.spec.components[comp].ntf = source
                model_ntf(self.spec, self.components)
                self.ntf = self.spec.components[comp].ntf

    # -- evaluation --------------------------------------------------------------------------------
    def parts(self, coupling: Coupling) -> dict:
        """Every component's D′, T′ in global axes; a component whose placement and data did not
        change since the last call is not rotated again (a sweep turns one bushing at a time)."""
        cache = self.__dict__.setdefault("_parts", {})
        out = {}
        for n in self.components:
            D, T = self._local[n]
            ang = tuple(self.placements[n].angles_deg)
            hit = cache.get(n)
            if hit is None or hit[0] != ang or hit[1] is not D or hit[2] is not T:
                hit = cache[n] = (ang, D, T, coupling.to_global(n, D, T))
            out[n] = hit[3]
        return out

    def __getstate__(self):
        state = dict(self.__dict__)
        state.pop("_parts", None)
        state.pop("_ntf_lines", None)
        return state

    def _result(self, coupling: Coupling, response: Response) -> SystemResult:
        """The power into the receiver per path and DOF (Eq 5.3) and its NTFs at the lines, of a solved
        ``response``."""
        rec = self.spec.receiver
        P = response.power_into(rec)  # (n_f, nb, n_loads)
        P = P.reshape(len(self.f_hz), -1, 6, P.shape[-1])
        return SystemResult(response, rec, coupling.paths(rec), P, self.ntf_lines(),
                            None if self.ntf is None else self.ntf.targets)

    def ntf_lines(self) -> np.ndarray | None:
        """The receiver's NTFs at ``f_hz`` in its interface order, interpolated once per table and grid
        (a sweep evaluates the same lines at every point)."""
        if self.ntf is None:
            return None
        key = np.asarray(self.f_hz, float).tobytes()
        hit = self.__dict__.get("_ntf_lines")
        if hit is None or hit[0] is not self.ntf or hit[1] != key:
            H = self.ntf.at(self.f_hz, self.components[self.spec.receiver].interfaces)
            hit = self._ntf_lines = (self.ntf, key, H)
        return hit[2]

    def _unit_solve(self, coupling: Coupling, parts: dict, dofs) -> np.ndarray:
        """U (n_f, n, k) of the assembled ``parts`` under a unit force at each of the global ``dofs``."""
        Dg, _ = coupling.assemble(parts)
        B = np.zeros((Dg.shape[0], Dg.shape[1], len(dofs)), complex)
        B[:, dofs, np.arange(len(dofs))] = 1.0
        return _solve(coupling, Dg, B, self.f_hz)

    def evaluate(self, check: bool = True) -> SystemResult:
        """Solve the system as it is placed and tuned now (many variants of a few components:
        :meth:`condense` and :meth:`evaluate_moves`)."""
        coupling = self.coupling = self._coupling()  # placements may have moved
        parts = self.parts(coupling)
        U = coupling.solve(parts, self.f_hz, check=check)
        return self._result(coupling, Response(coupling, self.f_hz, [ld.name for ld in self.spec.loads], U, parts))

    def evaluate_moves(self, condensed: Condensed, moves: list[dict]) -> tuple[np.ndarray, np.ndarray | None]:
        """The results of :meth:`evaluate` for many placements of ``condensed``'s changing components, the
        rest of the system as it is now: ``moves`` [{component: Placement}] → the power into the receiver
        per path and DOF (P, n_f, n_paths, 6, n_loads) [W] and, with NTFs, the target pressures
        (P, n_f, n_targets, n_loads) [Pa] (else None). Every move's connections are checked as in
        :meth:`evaluate`; the model's placements are left alone.

        A move costs the rotation of the changing components, the condensed solve and the receiver's
        force and motion alone: with the receiver fixed, U_r = G U_c + g (:meth:`Condensed.rows`) and
        F_r = D′_r U_r + T′_r = (D′_r G) U_c + (D′_r g + T′_r) (Eq 5.1), mapped once per condensation;
        power ½ Re(F_r · (iω U_r)*) = ½ ω Im(F_r · U_r*) (Eq 5.3)."""
        stale = self._stale(condensed)
        if stale:
            raise ModelError(f"{self.spec.path}: the condensation is stale: fixed component(s) {stale} changed "
                             "since it was made")
        rec, cpl = self.spec.receiver, condensed.coupling
        w = (2 * np.pi * self.f_hz)[:, None, None]
        fixed_rec = rec not in condensed.changing
        if fixed_rec:
            hit = condensed.__dict__.get("_receiver_map")
            if hit is None:
                G, g = condensed.rows(cpl.maps[rec])
                D_r, T_r = self.parts(cpl)[rec]
                hit = condensed._receiver_map = (np.concatenate([G, D_r @ G], axis=1),
                                                 np.concatenate([g, D_r @ g + T_r], axis=1))
            GH, gh = hit  # [U_r; F_r] = [G; D′_r G] U_c + [g; D′_r g + T′_r]
            nr = GH.shape[1] // 2
        H_ntf = self.ntf_lines()
        power, pressure = [], []
        for mv in moves:
            c = cpl.moved({n: mv[n] for n in condensed.changing})
            parts = {n: c.to_global(n, *self._local[n]) for n in condensed.changing}
            if fixed_rec:
                UF = GH @ condensed.solve_changing(parts) + gh
                U_r, F = UF[:, :nr], UF[:, nr:]
            else:
                D_r, T_r = parts[rec]
                U_r = condensed.solve(parts)[:, cpl.maps[rec], :]
                F = D_r @ U_r + T_r
            P = 0.5 * w * (F.imag * U_r.real - F.real * U_r.imag)
            power.append(P.reshape(P.shape[0], -1, 6, P.shape[-1]))
            if H_ntf is not None:  # the receiver's forces in its own axes, those of its NTFs
                Tr = c.transform(rec)
                pressure.append(H_ntf @ (F if Tr is None else Tr @ F))
        return np.array(power), (np.array(pressure) if H_ntf is not None else None)

    def is_current(self, condensed: Condensed) -> bool:
        """Whether ``condensed`` was made from the fixed components' present data (the same D, T arrays)
        and placements."""
        return not self._stale(condensed)

    def _stale(self, condensed: Condensed) -> list[str]:
        return sorted(n for n, (D, T, a) in condensed.fixed_state.items()
                      if not (self._local[n][0] is D and self._local[n][1] is T and _where(self.placements[n]) == a))

    def condense(self, changing) -> Condensed:
        """The system without ``changing`` condensed onto their global DOFs, at the current placements and
        parameters of the others (:class:`components.coupling.Condensed`): for many variants of a few
        components (a sweep of one bushing's angle)."""
        coupling = self._coupling()
        parts = self.parts(coupling)
        fixed = {n: p for n, p in parts.items() if n not in changing}
        cond = Condensed(coupling, fixed, changing)
        cond.fixed_state = {n: (*self._local[n], _where(self.placements[n])) for n in fixed}
        return cond

    # -- blocked forces (component-based TPA) -------------------------------------------------------
    def _component(self, name: str, what: str):
        if name not in self.components:
            raise InputError(f"{what} {name!r} is not a component of {self.spec.name!r} ({', '.join(self.components)})")
        return self.components[name]

    def dofs(self, ref: str) -> np.ndarray:
        """Global DOF indices of ``COMPONENT.INTERFACE`` (its six DOFs) or ``COMPONENT.INTERFACE.DOF``
        (one of ux, uy, uz, rx, ry, rz), global axes."""
        from components.contract import DOF_NAMES

        comp_name, _, rest = str(ref).partition(".")
        iface, _, dof = rest.partition(".")
        comp = self._component(comp_name, "indicator component")
        match = [i for i in comp.interfaces if i.name == iface]
        if not match:
            raise InputError(f"indicator {ref!r}: {comp_name!r} has no interface {iface!r} "
                             f"({', '.join(i.name for i in comp.interfaces)})")
        if dof and dof not in DOF_NAMES:
            raise InputError(f"indicator {ref!r}: DOF {dof!r} is not one of {', '.join(DOF_NAMES)}")
        i = match[0]
        idx = self._coupling().maps[comp_name][i.start:i.start + i.size]
        return idx[[DOF_NAMES.index(dof)]] if dof else idx

    def blocked_forces(self, source: str) -> np.ndarray:
        """F_bl (n_f, nb, n_loads) of component ``source`` at its interfaces, global axes: the force its
        operation puts on rigidly held interfaces, −T′ (Eq 5.1 at U = 0) — a property of the source alone."""
        self._component(source, "source")
        return -self.parts(self._coupling())[source][1]

    def receptance(self, source: str, indicators) -> np.ndarray:
        """Y (n_f, m, nb): the assembled system's response at the indicator DOFs (``COMPONENT.INTERFACE``
        names, six DOFs each) to unit forces at ``source``'s interface DOFs, global axes."""
        self._component(source, "source")
        rows = np.concatenate([self.dofs(r) for r in indicators])
        coupling = self._coupling()
        return self._unit_solve(coupling, self.parts(coupling), coupling.maps[source])[:, rows, :]

    def unit_force_response(self, point: str) -> tuple[SystemResult, np.ndarray]:
        """The system under a unit force (or moment) at each DOF of ``point`` (``COMPONENT.INTERFACE`` or
        one DOF of it), one "load" per DOF, no other load: (result, the DOFs' global indices). Its
        target pressures are the system's own p/F, its ``U`` at those DOFs the driving-point receptance."""
        coupling = self.coupling = self._coupling()
        dofs = self.dofs(point)
        parts = {n: (D, np.zeros(D.shape[:2] + (len(dofs),), complex)) for n, (D, _) in self.parts(coupling).items()}
        U = self._unit_solve(coupling, parts, dofs)
        from components.contract import DOF_NAMES

        names = [f"{point}.{DOF_NAMES[k % 6]}" if point.count(".") == 1 else point for k in range(len(dofs))]
        return self._result(coupling, Response(coupling, self.f_hz, names, U, parts)), dofs

    def evaluate_blocked(self, source: str, F_bl) -> SystemResult:
        """The system driven by blocked forces ``F_bl`` (n_f, nb, n_loads; global axes) at ``source``'s
        interfaces in place of the source's own load: U = Y F_bl. With F_bl = :meth:`blocked_forces` this
        is :meth:`evaluate`; with a receiver side changed (another body, turned bushings) it is the
        source's response there — the reason blocked forces exist."""
        coupling = self.coupling = self._coupling()
        parts = dict(self.parts(coupling))
        D, T = parts[source]
        F_bl = np.asarray(F_bl, complex)
        if F_bl.shape != T.shape:
            raise InputError(f"blocked forces of {source!r}: shape {F_bl.shape}, expected {T.shape} (lines, "
                             "interface DOFs, loads)")
        parts[source] = (D, -F_bl)
        U = coupling.solve(parts, self.f_hz)
        return self._result(coupling, Response(coupling, self.f_hz, [ld.name for ld in self.spec.loads], U, parts))

    def close(self):
        for c in self.components.values():
            c.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _where(placement) -> tuple:
    return (*np.asarray(placement.position, float).tolist(), *np.asarray(placement.angles_deg, float).tolist())


def _solve(coupling: Coupling, Dg, B, f_hz) -> np.ndarray:
    """D⁻¹ B for unit loads, with the coupling's one singularity rule and message."""
    coupling.check_regular(Dg, f_hz)
    try:
        return np.linalg.solve(Dg, B)
    except np.linalg.LinAlgError:
        raise ModelError(f"{coupling.where}the global dynamic stiffness is singular at some frequency in "
                         f"{np.min(f_hz):g}–{np.max(f_hz):g} Hz") from None


def build_system(system: str, progress: bool = True, fmu_dir: str | None = None, strict: bool = False,
                 targets=None) -> System:
    """Load a system file (or a shipped system's name) and make its components (built-in kinds, FMUs,
    files); ``fmu_dir``: run the built-in components through their FMUs (``uci build --system``);
    ``strict``: non-reciprocal or active component data is an error (as ``strict = true`` in the file);
    ``targets``: evaluate only these of the receiver's targets (as ``targets = [...]`` in the file)."""
    import os

    from tqdm import tqdm

    from .registry import make_component

    spec = load_system(system)
    spec.strict = bool(spec.strict or strict)
    if targets:
        from .system import select_targets

        select_targets(spec.components, spec.receiver, list(targets), f"{spec.path}: --targets")
    from .registry import model_ntf
    from .system import ModelNTF

    ntf = spec.components[spec.receiver].ntf
    if ntf is not None and not isinstance(ntf, ModelNTF):  # a table must cover the lines: refused before any build
        try:
            ntf.at(spec.frequencies)
        except InputError as exc:
            raise InputError(f"{spec.path}: component {spec.receiver!r}: ntf: {exc}") from None
    if fmu_dir is not None:
        if not os.path.isdir(fmu_dir):
            raise InputError(f"--fmus {fmu_dir}: no such folder (make it with uci build --system {system} --out DIR)")
        builtin = [n for n, c in spec.components.items() if c.kind is not None]
        missing = [n for n in builtin if not os.path.isfile(os.path.join(fmu_dir, f"{n}.fmu"))]
        if missing:
            raise InputError(f"--fmus {fmu_dir}: no {', '.join(f'{n}.fmu' for n in missing)} "
                             f"(build them with uci build --system {system} --out {fmu_dir})")
        from .pins import check_fmu_folder
        from .registry import fmu_parameters

        check_fmu_folder(fmu_dir)  # its SHA256SUMS, if it has one: every FMU there as built
        for name in builtin:  # the FMU takes the file's tunables; a build parameter it cannot take is refused
            c = spec.components[name]
            path = os.path.join(fmu_dir, f"{name}.fmu")
            if c.sha256 is not None:  # the system file pins the code that runs for this part
                from .pins import check_pin

                check_pin(c.sha256, path, f"{spec.path}: component {name!r} (--fmus {fmu_dir})")
            c.kind, c.fmu, c.parameters = None, path, fmu_parameters(c, path, f"{spec.path}: --fmus {fmu_dir}")
    comps = {}
    try:
        for name, c in tqdm(spec.components.items(), desc=f"components of {spec.name}", disable=not progress,
                            unit="component"):
            comps[name] = make_component(c)
        source = spec.components[spec.receiver].ntf
        model_ntf(spec, comps)
        system = System(spec, comps)
        if isinstance(source, ModelNTF):
            system._ntf_model = source  # tabulated again whenever the receiver's parameters change
        elif spec.ntf_source is not None:
            system._ntf_model = spec.ntf_source  # an archive's table from a model it does not carry: frozen
        return system
    except BaseException:
        for c in comps.values():
            c.close()
        raise
