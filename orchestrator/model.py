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

import os
import warnings
from dataclasses import dataclass

import numpy as np

from components import checks
from components.contract import HasValidity, outputs_of, valid_range
from components.coupling import PLACEMENT_PARAMS, Coupling, Response, path_names
from components.errors import InputError, UCIWarning
from components.tpa import contributions

from .pins import check_fmu_folder, check_pin
from .registry import fmu_parameters, make_component, model_ntf, prebuild
from .system import ModelNTF, SystemSpec, load_system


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

        if self.ntf is None:
            raise InputError(f"receiver {self.receiver!r} has no noise transfer functions (ntf = \"FILE\")")
        c = contributions(self.ntf, self.receiver_forces())
        return c.sum(axis=2), c


class System:
    """The components of a :class:`SystemSpec` with cached frequency data: build it (:func:`build_system`),
    tune it (:meth:`set_parameter`, :meth:`set_parameters`), :meth:`evaluate` it, :meth:`close` it.

    Many variants of a few components: :class:`orchestrator.variants.Variants`; the system as a TPA test
    rig: :mod:`orchestrator.insitu`; the data checks every route gets: :mod:`components.checks`."""

    def __init__(self, spec: SystemSpec, components: dict, f_hz=None, ntf_model=None):
        self.spec = spec
        self.components = components
        self.f_hz = np.asarray(spec.frequencies if f_hz is None else f_hz, float)
        self.placements = {n: c.placement for n, c in spec.components.items()}
        #: where the receiver's NTFs come from when they follow its parameters (its acoustic model), or an
        #: archive's table frozen at export; None: a table of the system file, or no NTFs
        self.ntf_model = ntf_model
        self._local: dict[str, tuple[np.ndarray, np.ndarray]] = {}  # D, T per component, its own axes
        self._parts: dict = {}  # D′, T′ per component in global axes, with the angles and arrays they are of
        self._ntf_lines = None  # (table, lines, H) of the last interpolation
        for ld in spec.loads:
            comp = components[ld.component]
            if ld.case not in comp.load_cases:
                raise InputError(f"{spec.path}: load {ld.name!r}: component {ld.component!r} has no load case "
                                 f"{ld.case!r} (it has {sorted(comp.load_cases) or 'none'})")
        for name, comp in components.items():  # lines outside a component's declared validity
            if isinstance(comp, HasValidity):
                msg = checks.outside_validity(f"component {name!r} ({spec.components[name].source})",
                                              valid_range(comp), self.f_hz)
                if msg:
                    self._flag(msg, ": results outside that range are not trustworthy (re-reduce the component "
                                    "with a higher freq_limit)")
        self.ntf = spec.components[spec.receiver].ntf
        if self.ntf is not None:
            self.ntf.check_receiver(components[spec.receiver].interfaces, spec.receiver)
            self.ntf.at(self.f_hz)  # a table that does not cover the frequencies fails before any solve
        self.coupling = self.coupling_now()
        self.refresh()
        if checks.undamped([D for D, _ in self._local.values()], self.f_hz):
            import warnings

            from components.errors import UCIWarning

            warnings.warn(f"{spec.path}: no component has damping (Im D = 0 at every line): the power into "
                          f"{spec.receiver!r} is zero and a line on a resonance is singular; give a loss factor",
                          UCIWarning, stacklevel=2)

    def coupling_now(self) -> Coupling:
        """The coupling at the present placements."""
        return Coupling(self.components, self.spec.connections, self.placements, where=self.spec.path)

    @property
    def paths(self) -> list[tuple[str, str, str]]:
        return self.coupling.paths(self.spec.receiver)

    # -- cached component data ---------------------------------------------------------------------
    def refresh(self, names=None) -> None:
        """(Re)compute D(ω) and T(ω) (per load) of the given components (default: all), and check them: every
        route into a component (built-in, FMU, file, table) gets the same checks — finite (an error),
        reciprocal and passive to :data:`components.checks.DATA_TOL` (a warning, or an error when the system
        is ``strict``: ``strict = true`` in the system file, ``--strict``)."""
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
            where = f"component {n!r} ({self.spec.components[n].source})"
            checks.check_finite(where, f, D, T)
            for msg in checks.suspicious_data(where, f, D):
                self._flag(msg, "; results may be wrong (strict = true in the system file or --strict makes "
                                "this an error)")
            self._local[n] = (D, T)

    def local(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(D, T) of component ``name`` on the system's lines, in its own axes (T per load)."""
        return self._local[name]

    def _flag(self, msg: str, consequence: str) -> None:
        """A suspicious input: an :class:`InputError` when the system is ``strict``, else a UCIWarning."""
        if self.spec.strict:
            raise InputError(msg)

        warnings.warn(msg + consequence, UCIWarning, stacklevel=3)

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
            source = self.ntf_model if comp == self.spec.receiver else None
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
        out = {}
        for n in self.components:
            D, T = self._local[n]
            ang = tuple(self.placements[n].angles_deg)
            hit = self._parts.get(n)
            if hit is None or hit[0] != ang or hit[1] is not D or hit[2] is not T:
                hit = self._parts[n] = (ang, D, T, coupling.to_global(n, D, T))
            out[n] = hit[3]
        return out

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_parts"], state["_ntf_lines"] = {}, None
        return state

    def result(self, coupling: Coupling, response: Response) -> SystemResult:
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
        hit = self._ntf_lines
        if hit is None or hit[0] is not self.ntf or hit[1] != key:
            H = self.ntf.at(self.f_hz, self.components[self.spec.receiver].interfaces)
            hit = self._ntf_lines = (self.ntf, key, H)
        return hit[2]

    def evaluate(self, check: bool = True) -> SystemResult:
        """Solve the system as it is placed and tuned now (many variants of a few components:
        :class:`orchestrator.variants.Variants`)."""
        coupling = self.coupling = self.coupling_now()  # placements may have moved
        parts = self.parts(coupling)
        U = coupling.solve(parts, self.f_hz, check=check)
        return self.result(coupling, Response(coupling, self.f_hz, [ld.name for ld in self.spec.loads], U, parts))

    def close(self):
        for c in self.components.values():
            c.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def use_fmus(spec, fmu_dir: str, system: str) -> None:
    """Run a loaded system's built-in components through their FMUs in ``fmu_dir`` (``uci build --system``):
    each must be there, match its pin and take the file's tunables."""
    if not os.path.isdir(fmu_dir):
        raise InputError(f"--fmus {fmu_dir}: no such folder (make it with uci build --system {system} --out DIR)")
    builtin = [n for n, c in spec.components.items() if c.kind is not None]
    missing = [n for n in builtin if not os.path.isfile(os.path.join(fmu_dir, f"{n}.fmu"))]
    if missing:
        raise InputError(f"--fmus {fmu_dir}: no {', '.join(f'{n}.fmu' for n in missing)} "
                         f"(build them with uci build --system {system} --out {fmu_dir})")
    check_fmu_folder(fmu_dir)  # its SHA256SUMS, if it has one: every FMU there as built
    for name in builtin:  # the FMU takes the file's tunables; a build parameter it cannot take is refused
        c = spec.components[name]
        path = os.path.join(fmu_dir, f"{name}.fmu")
        if c.sha256 is not None:  # the system file pins the code that runs for this part
            check_pin(c.sha256, path, f"{spec.path}: component {name!r} (--fmus {fmu_dir})")
        c.kind, c.fmu, c.parameters = None, path, fmu_parameters(c, path, f"{spec.path}: --fmus {fmu_dir}")


def make_components(spec, progress: bool = True) -> dict:
    """The components of a loaded system file (built-in kinds reduced side by side where the cache lacks
    them, FMUs, files), not yet coupled; on an error the ones made are closed."""
    from tqdm import tqdm

    prebuild([(c.kind, c.parameters, n) for n, c in spec.components.items() if c.kind is not None], progress)
    comps = {}
    try:
        for name, c in tqdm(spec.components.items(), desc=f"components of {spec.name}", disable=not progress,
                            unit="component"):
            comps[name] = make_component(c)
    except BaseException:
        for c in comps.values():
            c.close()
        raise
    return comps


def build_system(system: str, progress: bool = True, fmu_dir: str | None = None, strict: bool = False,
                 targets=None) -> System:
    """Load a system file (or a shipped system's name) and make its components (built-in kinds, FMUs,
    files); ``fmu_dir``: run the built-in components through their FMUs (``uci build --system``);
    ``strict``: non-reciprocal or active component data is an error (as ``strict = true`` in the file);
    ``targets``: evaluate only these of the receiver's targets (as ``targets = [...]`` in the file)."""

    spec = load_system(system)
    spec.strict = bool(spec.strict or strict)
    if targets:
        from .system import select_targets

        select_targets(spec.components, spec.receiver, list(targets), f"{spec.path}: --targets")

    ntf = spec.components[spec.receiver].ntf
    if ntf is not None and not isinstance(ntf, ModelNTF):  # a table must cover the lines: refused before any build
        try:
            ntf.at(spec.frequencies)
        except InputError as exc:
            raise InputError(f"{spec.path}: component {spec.receiver!r}: ntf: {exc}") from None
    if fmu_dir is not None:
        use_fmus(spec, fmu_dir, system)
    comps = make_components(spec, progress)
    try:
        source = spec.components[spec.receiver].ntf
        model_ntf(spec, comps)
        # a model's NTFs are tabulated again whenever the receiver's parameters change; an archive's table
        # from a model it does not carry is frozen
        return System(spec, comps, ntf_model=source if isinstance(source, ModelNTF) else spec.ntf_source)
    except BaseException:
        for c in comps.values():
            c.close()
        raise
