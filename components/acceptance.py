"""The acceptance test of a delivered part against its interface agreement
(:mod:`components.formats.agreement`): the same rules the coupling engine applies, run on the agreed lines
before the part is sent or coupled, each with its verdict and the worst value where it was found.

Checks, in order (each a :class:`Finding`; ``passed = None`` marks information that does not decide):

1. **interfaces** — the agreed names, each reference point within ``reference_point_m`` and axes within
   ``axes`` (the coupling joins parts at the agreed reference points, in global axes; thesis §4.2);
2. **load cases** — every agreed internal load case T(ω) is carried;
3. **frequency coverage** — the part's declared validity, or a table's lines, cover the agreed range; a
   table's lines are at most the agreed step apart (between lines it is interpolated linearly);
4. **finite** D and T at every agreed line;
5. **reciprocity** ‖D − Dᵀ‖/‖D‖ and **passivity** −min eig(Im D)/scale at every line (Eq 5.1 conventions:
   D = Dᵀ, Im D ⪰ 0 for ω > 0);
6. **rigid body** — a free part's D(0) annihilates the six rigid motions of its interfaces (a swapped or
   mis-signed DOF, or a reference point off the part's own, breaks this); a grounded part says so;
7. **smoothness** — D between agreed lines against linear interpolation of its neighbours: how well the
   agreed step resolves the part's resonances (information);
8. **comparison** with the OEM's own D(ω) of the part, per DOF in dB (decides when the agreement sets
   ``level_db``).

See Also
--------
components.checks : the per-line rules shared with the coupling engine
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import checks
from .contract import DOF_NAMES, valid_range
from .errors import InputError, UCIError


@dataclass
class Finding:
    """One check's outcome: ``passed`` True/False, or None for information."""

    check: str
    passed: bool | None
    detail: str


@dataclass
class Acceptance:
    """The outcome of :func:`check_part`: the findings, the curves the report plots, and the verdict."""

    part: str
    agreement_id: str
    findings: list = field(default_factory=list)
    f_hz: np.ndarray | None = None
    asymmetry: np.ndarray | None = None
    activity: np.ndarray | None = None
    diagonal: np.ndarray | None = None  # (n_f, n) |D_ii| of the part
    reference_diagonal: np.ndarray | None = None  # (n_f, n) |D_ii| of the OEM's model
    dofs: list = field(default_factory=list)  # "interface.ux" … in the agreement's order

    @property
    def conforms(self) -> bool:
        return all(f.passed is not False for f in self.findings)

    def failures(self) -> list[Finding]:
        return [f for f in self.findings if f.passed is False]

    def add(self, check: str, passed, detail: str) -> None:
        self.findings.append(Finding(check, None if passed is None else bool(passed), detail))


def check_part(part, agreement, reference=None, table_lines=None) -> Acceptance:
    """Test ``part`` (any :class:`~components.contract.Component`) against ``agreement``.

    ``reference``: the OEM's own component of the part (e.g. its D(ω) table) to compare with;
    ``table_lines``: the frequency lines of a tabulated part (its resolution is checked). The part is
    evaluated only where the earlier checks allow (matching interfaces, covered range)."""
    a = agreement
    acc = Acceptance(part.name, a.id)
    tol = a.accuracy
    # 1. interfaces, by name
    agreed = {i["name"]: i for i in a.interfaces}
    have = {i.name: i for i in part.interfaces}
    missing = [n for n in agreed if n not in have]
    extra = [n for n in have if n not in agreed]
    problems = [f"lacks interface {n!r}" for n in missing] + [f"has interface {n!r} the agreement does not name"
                                                             for n in extra]
    for name in agreed.keys() & have.keys():
        want, got = agreed[name], have[name]
        dx = float(np.linalg.norm(np.asarray(want["ref_point"]) - got.ref_point))
        if dx > tol["reference_point_m"]:
            problems.append(f"interface {name!r}: reference point {np.round(got.ref_point, 9).tolist()} m is "
                            f"{dx:.3g} m from the agreed {want['ref_point']} (tolerance {tol['reference_point_m']:g} m)")
        da = float(np.abs(np.asarray(want["axes"]) - got.axes).max())
        if da > tol["axes"]:
            problems.append(f"interface {name!r}: axes differ from the agreed ones by {da:.3g} (tolerance "
                            f"{tol['axes']:g})")
    acc.add("interfaces", not problems, "; ".join(problems) or
            f"{len(agreed)} interface(s) {', '.join(agreed)}: names, reference points and axes as agreed")
    # 2. load cases
    lacking = [n for n in a.loads if n not in part.load_cases]
    acc.add("load cases", not lacking, f"lacks load case(s) {lacking} (it has {list(part.load_cases) or 'none'})"
            if lacking else f"carries {', '.join(a.loads) or 'no load cases (none agreed)'}"
            + (f"; also {sorted(set(part.load_cases) - set(a.loads))}" if set(part.load_cases) - set(a.loads) else ""))
    # 3. coverage
    f = a.f_hz
    lo, hi = f[0], f[-1]
    cover_ok, detail = True, ""
    if table_lines is not None:
        t = np.asarray(table_lines, float)
        if t[0] > lo * (1 + 1e-12) or t[-1] < hi * (1 - 1e-12):
            cover_ok, detail = False, f"the table's lines {t[0]:g}–{t[-1]:g} Hz do not cover the agreed {lo:g}–{hi:g} Hz"
        else:
            inside = t[(t >= lo - 1e-9) & (t <= hi + 1e-9)]
            span = np.concatenate([t[t < lo][-1:], inside, t[t > hi][:1]])
            worst = float(np.diff(span).max()) if span.size > 1 else 0.0
            if worst > a.frequencies[2] * (1 + 1e-9):
                k = int(np.argmax(np.diff(span)))
                cover_ok, detail = False, (f"the table is too coarse: lines {span[k]:g} and {span[k + 1]:g} Hz are "
                                           f"{worst:g} Hz apart, more than the agreed step {a.frequencies[2]:g} Hz "
                                           "(resonances between them would be lost to interpolation)")
            else:
                detail = f"table lines {t[0]:g}–{t[-1]:g} Hz, at most {worst:g} Hz apart (agreed step {a.frequencies[2]:g} Hz)"
    else:
        vlo, vhi = valid_range(part)
        if vlo > lo or vhi < hi:
            cover_ok, detail = False, (f"valid over {vlo:g}–{vhi:g} Hz, short of the agreed {lo:g}–{hi:g} Hz "
                                       "(a reduction truncated below the agreed range)")
        else:
            detail = f"valid over {vlo:g}–{vhi:g} Hz, covering the agreed {lo:g}–{hi:g} Hz"
    acc.add("frequency coverage", cover_ok, detail)
    if missing or extra or not cover_ok:
        acc.add("evaluation", False, "not evaluated: the interfaces or the frequency range do not match")
        return acc
    # 4–5. every agreed line
    try:
        D, T = part.dynamic_stiffness(f)
        Ts = {n: part.dynamic_stiffness(f, n)[1] for n in a.loads}
    except UCIError as exc:
        acc.add("evaluation", False, f"the part could not be evaluated on the agreed lines: {exc}")
        return acc
    order = [k for name in agreed for k in range(have[name].start, have[name].start + 6)]
    D = D[:, order][:, :, order]  # in the agreement's interface order
    bad = ~np.isfinite(D).all(axis=(1, 2))
    for n, Tn in Ts.items():
        bad |= ~np.isfinite(Tn).all(axis=1)
    if bad.any():
        acc.add("finite", False, f"non-finite D or T at {bad.sum()} line(s), first {f[bad][0]:g} Hz")
        return acc
    acc.add("finite", True, f"D and T finite at all {f.size} lines")
    acc.f_hz = f
    acc.dofs = [f"{name}.{d}" for name in agreed for d in DOF_NAMES]
    acc.asymmetry = checks.asymmetry_per_line(D)
    k = int(np.argmax(acc.asymmetry))
    acc.add("reciprocity", acc.asymmetry[k] <= tol["reciprocity"],
            f"max ‖D − Dᵀ‖/‖D‖ = {acc.asymmetry[k]:.3g} at {f[k]:g} Hz (tolerance {tol['reciprocity']:g})")
    pos = f > 0
    acc.activity = np.where(pos, checks.activity_per_line(D), 0.0)
    k = int(np.argmax(acc.activity))
    acc.add("passivity", acc.activity[k] <= tol["passivity"],
            f"max activity −min eig(Im D)/scale = {max(acc.activity[k], 0.0):.3g} at {f[k]:g} Hz (tolerance "
            f"{tol['passivity']:g})" + (": Im D has a negative eigenvalue, the part generates energy"
                                         if acc.activity[k] > tol["passivity"] else ""))
    # 6. rigid body
    if a.grounded:
        acc.add("rigid body", None, "a grounded part (agreement): D(0) is not expected to have rigid-body null motions")
    else:
        if table_lines is not None:
            zero_ok = float(np.asarray(table_lines)[0]) <= 0.0
        else:
            zero_ok = valid_range(part)[0] <= 0.0
        if not zero_ok:
            acc.add("rigid body", None, "not checked: the part is not defined at 0 Hz (the comparison with the "
                                        "OEM's model covers swapped DOFs then)")
        else:
            from .contract import uci_interfaces

            D0 = part.dynamic_stiffness([0.0])[0][0][np.ix_(order, order)]
            res = checks.rigid_body(D0, uci_interfaces(a.interfaces), tol=tol["rigid_body"])
            acc.add("rigid body", res.passed,
                    f"‖D(0) U_rigid‖/(‖D(0)‖‖U_rigid‖) = {res.value:.3g} (tolerance {tol['rigid_body']:g})"
                    + ("" if res.passed else ": D(0) resists a rigid motion — a swapped or mis-signed DOF, a "
                       "reference point off the part's own, or a grounded part (say grounded = true)"))
    # 7. smoothness (a model: evaluated between the lines; a table is interpolated there by definition)
    if table_lines is None and f.size >= 2:
        mid = 0.5 * (f[1:] + f[:-1])
        Dm = part.dynamic_stiffness(mid)[0][:, order][:, :, order]
        err = np.linalg.norm(Dm - 0.5 * (D[1:] + D[:-1]), axis=(1, 2)) / np.maximum(
            np.linalg.norm(Dm, axis=(1, 2)), 1e-300)
        k = int(np.argmax(err))
        acc.add("smoothness", None, f"between agreed lines D differs from linear interpolation by at most "
                                    f"{err[k]:.3g} (relative, at {mid[k]:g} Hz): "
                                    + ("the agreed step resolves the part's resonances" if err[k] < 0.1 else
                                       "a resonance narrower than the agreed step: a finer step would resolve it"))
    # 8. comparison with the OEM's model
    acc.diagonal = np.abs(np.diagonal(D, axis1=1, axis2=2))
    if reference is None:
        acc.add("comparison", None, "no reference D(f) of the OEM's to compare with")
    else:
        ref_have = {i.name: i for i in reference.interfaces}
        if set(ref_have) != set(agreed):
            raise InputError(f"the reference {reference.name!r} has interfaces "
                             f"{sorted(ref_have)}, the agreement {sorted(agreed)}")
        ro = [k for name in agreed for k in range(ref_have[name].start, ref_have[name].start + 6)]
        R = reference.dynamic_stiffness(f)[0][:, ro][:, :, ro]
        acc.reference_diagonal = np.abs(np.diagonal(R, axis1=1, axis2=2))
        with np.errstate(divide="ignore", invalid="ignore"):
            db = 20 * np.log10(np.maximum(acc.diagonal, 1e-300) / np.maximum(acc.reference_diagonal, 1e-300))
        i_f, i_d = np.unravel_index(int(np.argmax(np.abs(db))), db.shape)
        worst = float(abs(db[i_f, i_d]))
        limit = tol.get("level_db")
        label = f"{list(agreed)[i_d // 6]}.{DOF_NAMES[i_d % 6]}"
        text = f"max per-DOF level difference from the OEM's D(f): {worst:.3g} dB ({label} at {f[i_f]:g} Hz)"
        acc.add("comparison", None if limit is None else worst <= limit,
                text + ("" if limit is None else f" (limit {limit:g} dB)"))
    return acc
