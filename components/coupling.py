"""The coupling engine: placed components joined at their interfaces, the global solve, forces and power.

Every component returns D(ω), T(ω) in its own interface axes (:mod:`components.contract`). A placement
(position p, rotation R) puts interface i at x_g = p + R x₀ with axes Q_i = R A_i (columns = local
axes in global coordinates). With u_local = T_c u_global, T_c = blockdiag(Q_iᵀ, Q_iᵀ) per UCI
(Q = R per node of a nodal interface), the component in global axes is

    D′ = T_cᵀ D T_c,     T′ = T_cᵀ T.

Connections join two interfaces ``"compA.ifaceA"`` ↔ ``"compB.ifaceB"``:

* UCIs share six global DOFs. Only their global reference points must agree, so the meshes on the two
  sides may be non-conforming and the axes may differ (both are in global axes now) — thesis §4.2;
* nodal (classic CB) interfaces are matched node by node by coordinates; they must conform.

With Boolean localisation L_c (component interface DOFs → global DOFs), force balance
Σ_c L_cᵀ F_c = 0 and F_c = D′_c U_c + T′_c (Eq 5.1, 5.2) give

    (Σ_c L_cᵀ D′_c L_c) U = −Σ_c L_cᵀ T′_c,

solved for all frequencies and load cases at once (numpy's batched LU: microseconds per 24 × 24
system). F_c is the force the surroundings apply to component c, and the time-averaged power flowing
into it (Eq 5.3) is

    P_c = ½ Re(F_c · (iω U_c)*)   — per interface DOF, per interface (path) and in total.

Examples
--------
Two grounded springs in parallel, a unit force on one of them:

>>> import numpy as np
>>> from components.reduction import from_matrices
>>> iface = [{"name": "p", "ref_point": [0.0, 0.0, 0.0]}]
>>> a = from_matrices("a", 1e6 * np.eye(6), 1e-3 * np.eye(6), iface, loads={"f": np.eye(6)[0]})
>>> b = from_matrices("b", 3e6 * np.eye(6), 1e-3 * np.eye(6), iface)
>>> r = Coupling({"a": a, "b": b}, [("a.p", "b.p")]).response([0.0], load="f", keep_parts=True)
>>> float(r.U[0, 0, 0].real)    # u = f / (k_a + k_b)
2.5e-07
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy.spatial import cKDTree

from .errors import InputError, InterfaceError, ModelError

PLACEMENT_PARAMS = ("x", "y", "z", "angle_x", "angle_y", "angle_z")
CHUNK_BYTES = 256 * 2**20  # batched global matrices per chunk of frequency lines
SVD_LIMIT = 400  # global DOFs up to which the singularity check runs an SVD per line
SINGULAR_TOL = 3e-10  # scaled smallest singular value below which the coupled D is singular (see check_regular)
PROBES, PROBE_LEVEL = 2, 1e-4  # the singularity rule from the solve's factorisation (see Coupling._solve)
_PROBES: dict = {}


def _probes(n: int) -> np.ndarray:
    """(n, PROBES) fixed complex Gaussian vectors (E|z_i|² = 1): the same for every run and line."""
    if n not in _PROBES:
        rng = np.random.default_rng(20130611 + n)
        _PROBES[n] = (rng.normal(size=(n, PROBES)) + 1j * rng.normal(size=(n, PROBES))) / np.sqrt(2.0)
    return _PROBES[n]


# -- placements -----------------------------------------------------------------------------------------

def rotation(angles_deg) -> np.ndarray:
    """R = Rz(az) Ry(ay) Rx(ax): rotations about the global x, then y, then z axes [degrees]."""
    ax, ay, az = np.radians(np.asarray(angles_deg, float))
    cx, sx, cy, sy, cz, sz = np.cos(ax), np.sin(ax), np.cos(ay), np.sin(ay), np.cos(az), np.sin(az)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def angles_of(R) -> np.ndarray:
    """The angles [deg] (ax, ay, az) with :func:`rotation` (angles) = R, for a rotation matrix R:
    ay in [−90°, 90°], ax and az in (−180°, 180°]; at ay = ±90° (gimbal lock: only ax ∓ az is defined)
    ax = 0. R = Rz Ry Rx has R₂₀ = −sin ay, (R₂₁, R₂₂) = cos ay (sin ax, cos ax), (R₁₀, R₀₀) = cos ay (sin az,
    cos az)."""
    R = np.asarray(R, float)
    if R.shape != (3, 3) or not np.allclose(R @ R.T, np.eye(3), atol=1e-9) or not np.linalg.det(R) > 0:
        raise InputError("angles_of: not a rotation matrix (orthonormal, det +1)")
    cy = np.hypot(R[0, 0], R[1, 0])
    ay = np.arctan2(-R[2, 0], cy)
    if cy > 1e-9:
        ax, az = np.arctan2(R[2, 1], R[2, 2]), np.arctan2(R[1, 0], R[0, 0])
    else:  # cos ay = 0: R₀₁ = −sin az, R₁₁ = cos az with ax = 0
        ax, az = 0.0, np.arctan2(-R[0, 1], R[1, 1])
    return np.degrees([ax, ay, az])


def check_angles(ang, where: str) -> None:
    ang = np.asarray(ang, float)
    if ang.shape != (3,) or not np.all(np.isfinite(ang)) or np.any(np.abs(ang) > 360.0):
        raise InputError(f"{where}: angles_deg must be three finite angles in [-360, 360] degrees, got {ang.tolist()}")


@dataclass
class Placement:
    """Where a component sits: x_global = position + R x_component, R = :func:`rotation` (angles_deg)."""

    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angles_deg: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @cached_property
    def R(self) -> np.ndarray:  # a placement is changed by making a new one (with_), so R is computed once
        return rotation(self.angles_deg)

    def value(self, param: str) -> float:
        """One of :data:`PLACEMENT_PARAMS` (x, y, z [m]; angle_x|y|z [deg])."""
        if param in ("x", "y", "z"):
            return float(self.position["xyz".index(param)])
        return float(self.angles_deg["xyz".index(param[-1])])

    def turned(self, axis: str, angle_deg: float) -> "Placement":
        """This placement turned by ``angle_deg`` about the **global** ``axis`` (x, y or z) through its
        position: R′ = R_axis(θ) R, its angles recovered from R′ (:func:`angles_of`). Adding θ to one of the
        angles is such a turn only for z (the outermost of Rz Ry Rx), for y when az = 0 and for x when
        ay = az = 0."""
        if axis not in ("x", "y", "z"):
            raise InputError(f"turn about {axis!r}: give x, y or z (a global axis)")
        R = rotation(np.eye(3)["xyz".index(axis)] * float(angle_deg)) @ self.R
        return Placement(self.position.copy(), angles_of(R))

    def with_(self, param: str, value: float, where: str = "placement") -> "Placement":
        """A copy with one of :data:`PLACEMENT_PARAMS` changed (``where``: who is placed, for a refusal)."""
        pos, ang = self.position.copy(), self.angles_deg.copy()
        if param in ("x", "y", "z"):
            pos["xyz".index(param)] = value
        else:
            ang["xyz".index(param[-1])] = value
        check_angles(ang, f"{where} {param}")
        return Placement(pos, ang)


def interface_transform(interfaces, R: np.ndarray) -> np.ndarray:
    """T_c (n × n) with u_local = T_c u_global for a component rotated by R."""
    n = sum(i.size for i in interfaces)
    T = np.zeros((n, n))
    for i in interfaces:
        if i.kind == "uci":
            Qt = (R @ i.axes).T
            T[i.start:i.start + 3, i.start:i.start + 3] = Qt
            T[i.start + 3:i.start + 6, i.start + 3:i.start + 6] = Qt
        else:
            for k in range(i.start, i.start + i.size, 3):
                T[k:k + 3, k:k + 3] = R.T
    return T


def rotate(D: np.ndarray, T: np.ndarray, Tc: np.ndarray):
    """D′ = T_cᵀ D T_c, T′ = T_cᵀ T for all frequencies (T: (n_f, n, n_loads)); D T_c as one matrix product
    over all lines (2.5× faster than a product per line for a 12 × 12 bushing over 500 lines)."""
    Tt = np.ascontiguousarray(Tc.T)
    return Tt @ (D.reshape(-1, D.shape[-1]) @ Tc).reshape(D.shape), Tt @ T


#: bytes of global D per block of lines in :meth:`Coupling.solve` (24-DOF systems: ~1700 lines at once)
BLOCK_BYTES = 16e6

#: at most this many runs of consecutive global DOFs per component are added block by block in assembly
RUNS_BY_SLICE = 32


def _runs(m: np.ndarray) -> list[tuple[slice, slice]]:
    """(local, global) slices of the maximal runs of ``m`` that map consecutive local DOFs to consecutive
    global ones."""
    if m.size == 0:
        return []
    cut = np.flatnonzero(np.diff(m) != 1) + 1
    starts = np.r_[0, cut]
    ends = np.r_[cut, m.size]
    return [(slice(int(a), int(b)), slice(int(m[a]), int(m[a]) + int(b - a))) for a, b in zip(starts, ends)]


def path_names(paths) -> list[str]:
    """A name per path ((receiver interface, partner component, partner interface), :meth:`Coupling.paths`):
    the partner component where each is connected to the receiver once (``bushing1``), else
    ``<receiver interface>.<partner>`` for every path (``mount1.arm``), so that no two columns, rows or
    legend entries share a name."""
    partners = [p[1] for p in paths]
    if len(set(partners)) == len(partners):
        return partners
    return [f"{p[0]}.{p[1]}" for p in paths]


def _split(ref: str, where: str) -> tuple[str, str]:
    if not isinstance(ref, str) or "." not in ref:
        raise InputError(f"{where}connection end {ref!r}: expected 'component.interface'")
    comp, iface = ref.split(".", 1)
    return comp, iface


# -- the engine ------------------------------------------------------------------------------------------

class Coupling:
    """Placed components joined at their interfaces: global DOFs, assembly, solve, forces and power.

    Parameters
    ----------
    components : {name: Component}
    connections : list of ("comp.iface", "comp.iface") pairs; every interface exactly once
    placements : {name: Placement}, optional (default: every component at the origin, unrotated)
    tol : relative tolerance on coinciding reference points / nodes
    where : prefix of every error message (e.g. the system file)

    Raises
    ------
    InputError, InterfaceError
        Unknown components or interfaces, an interface connected twice or never, reference points
        (or nodes) that do not coincide, a UCI joined to a nodal interface.
    """

    def __init__(self, components: dict, connections, placements: dict | None = None, tol: float = 1e-6,
                 where: str = ""):
        self.components = components
        self.connections, self.tol = list(connections), tol
        self.placements = {n: (placements or {}).get(n, Placement()) for n in components}
        self.where = f"{where}: " if where else ""
        self.maps = {name: -np.ones(c.n_dofs, int) for name, c in components.items()}
        self.partner: dict[tuple[str, str], tuple[str, str]] = {}
        used: dict[tuple[str, str], str] = {}
        n = 0
        for a, b in connections:
            label = f"connection {a} ↔ {b}"
            ends = []
            for end in (a, b):
                comp, name = _split(end, self.where)
                if comp not in components:
                    raise InputError(f"{self.where}{label}: unknown component {comp!r} (known: {sorted(components)})")
                names = [i.name for i in components[comp].interfaces]
                if name not in names:
                    raise InputError(f"{self.where}{label}: component {comp!r} has no interface {name!r} "
                                     f"(it has {', '.join(names)})")
                if (comp, name) in used:
                    raise InputError(f"{self.where}interface {comp}.{name} is connected twice "
                                     f"({used[(comp, name)]} and {a} ↔ {b})")
                used[(comp, name)] = f"{a} ↔ {b}"
                ends.append((comp, components[comp].interfaces[names.index(name)]))
            (ca, A), (cb, B) = ends
            if A.kind != B.kind:
                raise InterfaceError(f"{self.where}{label}: cannot join a {A.kind} interface to a {B.kind} one")
            pa, pb = self.placements[ca], self.placements[cb]
            if A.kind == "uci":
                self._check_points(label, pa, A, pb, B)
                g = np.arange(n, n + 6)
                self.maps[ca][A.slice] = g
                self.maps[cb][B.slice] = g
                n += 6
            else:
                xa = pa.position + A.coords @ pa.R.T
                xb = pb.position + B.coords @ pb.R.T
                if len(xa) != len(xb):
                    raise InterfaceError(f"{self.where}{label}: {len(xa)} vs {len(xb)} nodes; classic CB needs "
                                         "conforming meshes (use CB-UCI for non-conforming ones)")
                dist, idx = cKDTree(xb).query(xa)
                if np.any(dist > tol * np.ptp(xa, axis=0).max()) or len(np.unique(idx)) != len(idx):
                    raise InterfaceError(f"{self.where}{label}: interface nodes do not coincide; classic CB needs "
                                         "conforming meshes (use CB-UCI for non-conforming ones)")
                g = n + np.arange(A.size)
                self.maps[ca][A.slice] = g
                self.maps[cb][B.start + (3 * idx[:, None] + np.arange(3)).ravel()] = g
                n += A.size
            self.partner[(ca, A.name)] = (cb, B.name)
            self.partner[(cb, B.name)] = (ca, A.name)
        for name, c in components.items():
            for i in c.interfaces:
                if (name, i.name) not in used:
                    raise InputError(f"{self.where}interface {name}.{i.name} is not connected to anything")
        self.n = n
        self._T = {}
        for name in components:
            self._T[name] = self._transform_of(name)

    def _check_points(self, label: str, pa: Placement, A, pb: Placement, B) -> None:
        """Two joined UCIs must have the same global reference point."""
        ga, gb = pa.position + pa.R @ A.ref_point, pb.position + pb.R @ B.ref_point
        gap = float(np.linalg.norm(ga - gb))
        if gap > self.tol and gap > self.tol * max(1.0, np.linalg.norm(ga), np.linalg.norm(gb)):  # (norms if needed)
            raise InterfaceError(f"{self.where}{label}: reference points differ: they are {gap:.3g} m apart "
                                 f"({ga.round(6).tolist()} vs {gb.round(6).tolist()}); check the placements")

    def _transform_of(self, name: str) -> np.ndarray | None:
        Tc = interface_transform(self.components[name].interfaces, self.placements[name].R)
        return None if np.array_equal(Tc, np.eye(len(Tc))) else Tc

    def moved(self, placements: dict) -> "Coupling":
        """This coupling with the components in ``placements`` placed anew: their connections are checked
        again (the global DOFs do not change), the rest is shared."""

        if any(i.kind != "uci" for n in placements for i in self.components[n].interfaces):
            return Coupling(self.components, self.connections, {**self.placements, **placements}, self.tol,
                            self.where[:-2])
        new = copy.copy(self)
        new.placements = {**self.placements, **placements}
        new._T = dict(self._T)
        for name in placements:
            for A in self.components[name].interfaces:
                other, oname = self.partner[(name, A.name)]
                B = next(i for i in self.components[other].interfaces if i.name == oname)
                new._check_points(f"connection {name}.{A.name} ↔ {other}.{oname}", new.placements[name], A,
                                  new.placements[other], B)
            new._T[name] = new._transform_of(name)
        return new

    # -- global axes ----------------------------------------------------------------------------------
    def transform(self, name: str) -> np.ndarray | None:
        """T_c of component ``name`` (u_local = T_c u_global), None where it is the identity."""
        return self._T[name]

    def to_global(self, name: str, D: np.ndarray, T: np.ndarray):
        """(D′, T′) in global axes of a component's D (n_f, n, n) and T (n_f, n, n_loads)."""
        Tc = self._T[name]
        return (D, T) if Tc is None else rotate(D, T, Tc)

    def paths(self, receiver: str) -> list[tuple[str, str, str]]:
        """(receiver interface, partner component, partner interface) of each interface of ``receiver``."""
        if receiver not in self.components:
            raise InputError(f"{self.where}receiver {receiver!r} must name a component")
        return [(i.name, *self.partner[(receiver, i.name)]) for i in self.components[receiver].interfaces]

    # -- assembly and solve ---------------------------------------------------------------------------
    def assemble(self, parts: dict) -> tuple[np.ndarray, np.ndarray]:
        """Global D (n_f, n, n) and right-hand sides −Σ L_cᵀT′_c (n_f, n, n_loads).

        ``parts``: {component: (D′ (n_f, nb, nb), T′ (n_f, nb, n_loads))} in global axes."""
        Dg = Tg = None
        for name, (D, T) in parts.items():
            m = self.maps[name]
            if Dg is None:
                Dg = np.zeros((D.shape[0], self.n, self.n), complex)
                Tg = np.zeros((D.shape[0], self.n, T.shape[-1]), complex)
            runs = _runs(m)
            if len(runs) <= RUNS_BY_SLICE:  # blocks of consecutive DOFs (interfaces): added by slices, the
                for li, gi in runs:         # same sums as the scatter below, many times faster on big D
                    Tg[:, gi, :] += T[:, li, :]
                    for lj, gj in runs:
                        Dg[:, gi, gj] += D[:, li, lj]
            else:
                Dg[:, m[:, None], m[None, :]] += D
                Tg[:, m, :] += T
        return Dg, -Tg

    def reference_scale(self) -> np.ndarray:
        """(n,) Σ_c of the components' reference stiffness in global DOFs (rotated: Σ_k T_ki² s_k)."""
        out = np.zeros(self.n)
        for name, c in self.components.items():
            s = np.asarray(c.reference_stiffness(), float)
            Tc = self._T[name]
            np.add.at(out, self.maps[name], s if Tc is None else (Tc**2).T @ s)
        return out

    def check_regular(self, Dg: np.ndarray, f_hz: np.ndarray) -> None:
        """Refuse a singular coupled D, naming the first frequency.

        The one rule: every global DOF is scaled by d_i = max(|D_ii(ω)|, s_i), s the components'
        reference stiffness (a free body's D(0) vanishes, its inner stiffness does not); the coupled D
        is singular where the smallest singular value of the scaled matrix is below
        :data:`SINGULAR_TOL`. Measured: free structures at 0 Hz give 2e-13 (two free steel bars) and
        5e-11 (the free suspension: reduced steel parts reproduce rigid-body motion to static-mode
        round-off), which inertia lifts to ~1e-6 already at 0.05 Hz; the lowest regular value seen is
        4e-9 (the test structure's cross on blocks of E_rel = 1e-6, at its 7.2 Hz mounted resonance).
        Above :data:`SVD_LIMIT` DOFs (classic CB) only the factorisation itself checks.

        This applies the rule with an SVD at every line; :meth:`solve` applies the same rule from the
        factorisation it computes anyway and runs the SVD only where that cannot decide.
        """
        f_hz = np.atleast_1d(f_hz)
        d = self._scale(Dg, f_hz)
        if self.n <= SVD_LIMIT:
            self._refuse_singular(Dg, d, f_hz, np.arange(len(f_hz)))

    def _scale(self, Dg: np.ndarray, f_hz: np.ndarray) -> np.ndarray:
        """d (n_f, n) of :meth:`check_regular`, after refusing non-finite entries and zero diagonals."""
        if not np.all(np.isfinite(Dg)):
            k = int(np.flatnonzero(~np.isfinite(Dg).all(axis=(1, 2)))[0])
            raise ModelError(f"{self.where}non-finite global dynamic stiffness at {f_hz[k]:g} Hz")
        d = np.maximum(np.abs(np.diagonal(Dg, axis1=1, axis2=2)), self.reference_scale())
        if np.any(d == 0):
            k = int(np.flatnonzero((d == 0).any(axis=1))[0])
            raise ModelError(f"{self.where}the global dynamic stiffness has a zero diagonal at {f_hz[k]:g} Hz "
                             "(a DOF with no stiffness or mass)")
        return d

    def _refuse_singular(self, Dg: np.ndarray, d: np.ndarray, f_hz: np.ndarray, lines: np.ndarray) -> None:
        """The rule of :meth:`check_regular` by SVD, at ``lines`` (indices into ``f_hz``) only."""
        if not len(lines):
            return
        s = 1.0 / np.sqrt(d[lines])
        smin = np.linalg.svd(s[:, :, None] * Dg[lines] * s[:, None, :], compute_uv=False)[:, -1]
        bad = np.flatnonzero(~(smin >= SINGULAR_TOL))
        if bad.size:
            k = lines[bad[0]]
            f = f_hz[k]
            why = ("the structure is free or has a mechanism there" if f == 0 else
                   "an undamped resonance of the coupled structure (give a component damping) or a massless mechanism")
            raise ModelError(f"{self.where}the global dynamic stiffness is singular at {f:g} Hz (scaled smallest "
                             f"singular value {smin[bad[0]]:.2g}): {why}")

    def solve(self, parts: dict, f_hz, check: bool = True) -> np.ndarray:
        """U (n_f, n, n_loads) of the assembled ``parts`` (see :meth:`assemble`), in blocks of lines whose
        global D stays within :data:`BLOCK_BYTES` (a mesh-sized interface: 100 lines × 1 500 DOFs would be a
        3.6 GB array first touched, page by page); the lines are independent, so the result is the same."""
        f_hz = np.atleast_1d(np.asarray(f_hz, float))
        step = max(1, int(BLOCK_BYTES // (16 * self.n**2)))
        if step >= len(f_hz):
            return self._solve(*self.assemble(parts), f_hz, check)
        out = []
        for k in range(0, len(f_hz), step):
            lines = slice(k, k + step)
            out.append(self._solve(*self.assemble({c: (D[lines], T[lines]) for c, (D, T) in parts.items()}),
                                   f_hz[lines], check))
        return np.concatenate(out)

    def unit_response(self, parts: dict, dofs, f_hz, check: bool = True) -> np.ndarray:
        """U (n_f, n, k) of the assembled ``parts`` (their D′ only) under a unit force or moment at each of
        the global DOFs ``dofs``: the receptance columns of those DOFs."""
        Dg, _ = self.assemble(parts)
        dofs = np.asarray(dofs, int)
        B = np.zeros((Dg.shape[0], Dg.shape[1], len(dofs)), complex)
        B[:, dofs, np.arange(len(dofs))] = 1.0
        return self._solve(Dg, B, f_hz, check)

    def _solve(self, Dg, B, f_hz, check: bool) -> np.ndarray:
        """Dg⁻¹ B, line by line, with the one singularity rule (:meth:`check_regular`) and message.

        The rule costs no second factorisation: the solve's own LU also solves for X Z, X = A⁻¹ the inverse
        of the scaled matrix A = S D S (S = diag(1/√d); X Z = S⁻¹ D⁻¹ S⁻¹ Z), at :data:`PROBES` fixed
        complex Gaussian vectors Z. For a singular line (‖X‖₂ = 1/σ_min(A) > 1/:data:`SINGULAR_TOL`),
        ‖X Z‖_F² ≥ ‖X‖₂² Σ_j |z_jᴴ v₁|², v₁ the top singular vector, and Σ_j |z_jᴴ v₁|² is Gamma(2, 1)
        distributed: it falls below :data:`PROBE_LEVEL` (= 1e-4) for a fraction (1e-4)²/2 = 5e-9 of all
        directions v₁. So a line with ‖X Z‖_F² < PROBE_LEVEL / SINGULAR_TOL² is regular; only the others
        get the SVD that decides, and with it the same message. As E‖X Z‖_F² = 2‖X‖_F² ≤ 2n/σ_min², those
        are the lines with σ_min ≲ √(2n/1e-4)·SINGULAR_TOL, 7e-8 for n = 24: none in a sound system (the
        suspension's lowest σ_min is 1.4e-4, the rim suspension's 1.5e-5)."""
        f_hz = np.atleast_1d(np.asarray(f_hz, float))
        n_rhs = B.shape[-1]
        probe = check and self.n <= SVD_LIMIT
        if check:
            d = self._scale(Dg, f_hz)
        if probe:
            r = np.sqrt(d)  # S⁻¹
            B = np.concatenate([B, r[:, :, None] * _probes(self.n)], axis=2)
        try:
            U = np.linalg.solve(Dg, B)
        except np.linalg.LinAlgError:
            if probe:  # the SVD names the line (not above SVD_LIMIT DOFs: there the factorisation alone checks)
                self._refuse_singular(Dg, d, f_hz, np.arange(len(f_hz)))
            raise ModelError(f"{self.where}the global dynamic stiffness is singular at some frequency in "
                             f"{f_hz.min():g}–{f_hz.max():g} Hz: an undamped resonance of the coupled structure "
                             "(give a component damping), or a free structure or mechanism at 0 Hz") from None
        if probe:
            XZ = U[..., n_rhs:] * r[:, :, None]
            U = U[..., :n_rhs]
            level = np.einsum("fij,fij->f", XZ.real, XZ.real) + np.einsum("fij,fij->f", XZ.imag, XZ.imag)
            self._refuse_singular(Dg, d, f_hz, np.flatnonzero(~(level < PROBE_LEVEL / SINGULAR_TOL**2)))
        if not np.all(np.isfinite(U)):
            k = int(np.flatnonzero(~np.isfinite(U).all(axis=(1, 2)))[0])
            raise ModelError(f"{self.where}the global solution is not finite at {f_hz[k]:g} Hz (singular system)")
        return U

    def response(self, f_hz, load: str | None = None, progress=None, keep_parts: bool = False) -> "Response":
        """Evaluate every component at ``f_hz`` and solve for the internal load case ``load`` (the
        components that have it carry its T; the others T = 0).

        Frequencies are processed in chunks that keep the batched global matrices under
        :data:`CHUNK_BYTES` (classic CB couples hundreds of DOFs per interface); ``keep_parts`` keeps
        every component's D′, T′ for :meth:`Response.interface_forces` and :meth:`Response.power_into`.
        """
        f_hz = np.atleast_1d(np.asarray(f_hz, float))
        chunk = max(1, int(CHUNK_BYTES // (16 * max(self.n, 1) ** 2)))
        U = np.empty((len(f_hz), self.n, 1), complex)
        kept = {n: [] for n in self.components} if keep_parts else None
        for a in range(0, len(f_hz), chunk):
            fc = f_hz[a:a + chunk]
            parts = {}
            for name, c in self.components.items():
                D, T = c.dynamic_stiffness(fc, load if load in c.load_cases else None)
                parts[name] = self.to_global(name, D, T[..., None])
                if kept is not None:
                    kept[name].append(parts[name])
            U[a:a + chunk] = self.solve(parts, fc)
            if progress is not None:
                progress(len(fc))
        if kept is not None:
            kept = {n: tuple(np.concatenate(x) for x in zip(*v)) for n, v in kept.items()}
        return Response(self, f_hz, [load], U, kept)


class Condensed:
    """The fixed rest of a coupled system condensed, line by line, onto the global DOFs of the components
    that change between variants (a Schur complement of Eq 5.2): each variant then costs a solve of
    their size, with identical results.

    With the global DOFs split into c (touched by a changing component) and o (the rest), and the fixed
    components' assembly D_f, r_f (:meth:`Coupling.assemble`),

        S = D_f,cc − D_f,co D_f,oo⁻¹ D_f,oc,     s = r_f,c − D_f,co D_f,oo⁻¹ r_f,o,

    computed once; a variant whose changing components add D_v, r_v (on c only) is

        (S + D_v) U_c = s + r_v,     U_o = D_f,oo⁻¹ r_f,o − (D_f,oo⁻¹ D_f,oc) U_c.

    Examples
    --------
    Two springs in parallel, the second one varied:

    >>> import numpy as np
    >>> from components.reduction import from_matrices
    >>> iface = [{"name": "p", "ref_point": [0.0, 0.0, 0.0]}]
    >>> a = from_matrices("a", 1e6 * np.eye(6), 1e-3 * np.eye(6), iface, loads={"f": np.eye(6)[0]})
    >>> b = from_matrices("b", 3e6 * np.eye(6), 1e-3 * np.eye(6), iface)
    >>> cp = Coupling({"a": a, "b": b}, [("a.p", "b.p")])
    >>> part = lambda c, load=None: cp.to_global(c, *(lambda D, T: (D, T[..., None]))(*cp.components[c].dynamic_stiffness([0.0], load)))
    >>> cond = Condensed(cp, {"a": part("a", "f")}, ["b"])
    >>> float(cond.solve({"b": part("b")})[0, 0, 0].real)  # f / (k_a + k_b), as the full solve
    2.5e-07
    """

    def __init__(self, coupling: Coupling, fixed_parts: dict, changing):
        self.coupling = coupling
        self.changing = list(changing)
        unknown = [n for n in self.changing if n not in coupling.components]
        if unknown or not self.changing:
            raise InputError(f"{coupling.where}condensation: changing components {unknown or '(none)'} unknown")
        missing = set(coupling.components) - set(fixed_parts) - set(self.changing)
        if missing:
            raise InputError(f"{coupling.where}condensation: no D′, T′ for the fixed component(s) {sorted(missing)}")
        cat = np.concatenate([coupling.maps[n] for n in self.changing])
        c = cat[np.sort(np.unique(cat, return_index=True)[1])]  # in the changing components' own order
        o = np.setdiff1d(np.arange(coupling.n), c)
        self.c, self.o = c, o
        pos = -np.ones(coupling.n, int)
        pos[c] = np.arange(c.size)
        self.local = {n: pos[coupling.maps[n]] for n in self.changing}
        # a changing component on consecutive condensed DOFs is added by slicing (the usual case)
        self._slices = {n: slice(int(m[0]), int(m[0]) + m.size) if np.array_equal(m, np.arange(m[0], m[0] + m.size))
                        else None for n, m in self.local.items()}
        self._whole = len(self.changing) == 1 and np.array_equal(self.local[self.changing[0]], np.arange(c.size))
        Dg, rg = coupling.assemble(fixed_parts)
        self.n_f, self.n_loads = Dg.shape[0], rg.shape[-1]
        Dcc, rc = Dg[:, c][:, :, c], rg[:, c]
        if o.size:
            Dco = Dg[:, c][:, :, o]
            try:
                Y = np.linalg.solve(Dg[:, o][:, :, o], np.concatenate([Dg[:, o][:, :, c], rg[:, o]], axis=2))
            except np.linalg.LinAlgError:
                raise ModelError(f"{coupling.where}condensation: the fixed components' D on the DOFs the changing "
                                 "ones do not touch is singular at some line (a free fixed part): solve in full") from None
            self.Y, self.X = Y[..., :c.size], Y[..., c.size:]
            self.S, self.s = Dcc - Dco @ self.Y, rc - Dco @ self.X
        else:
            self.Y = self.X = None
            self.S, self.s = Dcc, rc

    def solve(self, changing_parts: dict) -> np.ndarray:
        """U (n_f, n, n_loads) for the changing components' D′, T′ {name: (D′, T′)} in global axes."""
        Uc = self.solve_changing(changing_parts)
        U = np.empty((self.n_f, self.coupling.n, self.n_loads), complex)
        U[:, self.c] = Uc
        if self.o.size:
            U[:, self.o] = self.X - self.Y @ Uc
        return U

    def solve_changing(self, changing_parts: dict) -> np.ndarray:
        """U_c (n_f, n_c, n_loads): the motion of the condensed DOFs :attr:`c` alone (see :meth:`rows`).

        Many variants in one call: D′ (n_s, n_f, n, n) and T′ (n_s, n_f, n, n_loads) (or without the leading
        axis, shared) give U_c (n_s, n_f, n_c, n_loads) — one stacked solve."""
        lead = np.broadcast_shapes(*(np.shape(x)[:-3] for p in changing_parts.values() for x in p))
        if self._whole:  # one component that owns every condensed DOF, in its own order
            D, T = changing_parts[self.changing[0]]
            A, b = self.S + D, self.s - T
            b = np.broadcast_to(b, lead + b.shape[-3:])
        else:
            A = np.broadcast_to(self.S, lead + self.S.shape).copy()
            b = np.broadcast_to(self.s, lead + self.s.shape).copy()
            for name in self.changing:
                D, T = changing_parts[name]
                m = self._slices[name]
                if m is None:
                    m = self.local[name]
                    A[..., m[:, None], m[None, :]] += D
                else:
                    A[..., m, m] += D
                b[..., m, :] -= T
        try:
            return np.linalg.solve(A, b)
        except np.linalg.LinAlgError:
            raise ModelError(f"{self.coupling.where}the global dynamic stiffness is singular at some line") from None

    def rows(self, dofs) -> tuple[np.ndarray, np.ndarray]:
        """(G, g): U[:, dofs] = G U_c + g for the global ``dofs``, G (n_f, k, n_c), g (n_f, k, n_loads) — the
        affine map from the condensed motion to a few DOFs, so that a variant needs U there only."""
        dofs = np.asarray(dofs, int)
        pos_c = -np.ones(self.coupling.n, int)
        pos_c[self.c] = np.arange(self.c.size)
        pos_o = -np.ones(self.coupling.n, int)
        pos_o[self.o] = np.arange(self.o.size)
        G = np.zeros((self.n_f, dofs.size, self.c.size), complex)
        g = np.zeros((self.n_f, dofs.size, self.n_loads), complex)
        for k, d in enumerate(dofs):
            if pos_c[d] >= 0:
                G[:, k, pos_c[d]] = 1.0
            else:
                G[:, k], g[:, k] = -self.Y[:, pos_o[d]], self.X[:, pos_o[d]]
        return G, g


@dataclass
class Response:
    """The coupled response: global interface motion U (n_f, n, n_loads) for the load cases ``loads``,
    and (when kept) every component's D′, T′ in global axes."""

    coupling: Coupling
    f_hz: np.ndarray
    loads: list
    U: np.ndarray
    parts: dict | None = None

    def motion(self, name: str) -> np.ndarray:
        """U_c (n_f, nb, n_loads): component ``name``'s interface motion, global axes."""
        return self.U[:, self.coupling.maps[name], :]

    def _parts(self, name):
        if self.parts is None:
            raise ModelError("forces and power need the components' D′, T′: solve with keep_parts=True")
        return self.parts[name]

    def interface_forces(self, name: str) -> np.ndarray:
        """F = D′U + T′ (n_f, nb, n_loads): the force/moment the surroundings apply to component
        ``name`` at its interfaces, global axes (Eq 5.1)."""
        D, T = self._parts(name)
        return D @ self.motion(name) + T

    def power_into(self, name: str) -> np.ndarray:
        """Per-DOF power (n_f, nb, n_loads) into component ``name``: ½ Re(F · (iωU)*) (Eq 5.3)."""
        V = 1j * (2 * np.pi * self.f_hz)[:, None, None] * self.motion(name)
        return 0.5 * np.real(self.interface_forces(name) * np.conj(V))

    def component_coordinates(self, name: str, column: int = 0) -> list[np.ndarray]:
        """Full generalised coordinates q(ω) of a reduced component (Eq 4.9), load case ``column``."""
        comp = self.coupling.components[name]
        Ub = self.motion(name)[:, :, column]
        Tc = self.coupling.transform(name)
        if Tc is not None:
            Ub = Ub @ Tc.T
        return [comp.recover(f, Ub[k], self.loads[column]) for k, f in enumerate(self.f_hz)]
