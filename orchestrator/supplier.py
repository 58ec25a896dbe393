"""The partner's side of a component swap, as three commands (docs/partner-example.md):

* :func:`export_agreement` — ``uci agreement SYSTEM COMPONENT --out FILE.toml``: the OEM's interface
  agreement for one component (:mod:`components.formats.agreement`), optionally with its own D(ω) of it;
* :func:`wrap` — ``uci wrap INPUT --agreement FILE.toml --out PART.fmu``: a supplier's model (reduced
  matrices as ``.npz``, MatrixMarket, Nastran OP4 or DMIG; a D(ω) table as CSV or HDF5; measured FRFs as
  UFF58) → a contract-conforming FMU of either kind, refused unless it passes the acceptance test, stamped
  with the agreement's identity and the input's SHA-256;
* :func:`check` — ``uci check PART.fmu|FILE --agreement FILE.toml --out DIR``: the acceptance test
  (:mod:`components.acceptance`, plus FMI validity for an FMU) with a report both companies can read.
"""
from __future__ import annotations

import os
import re
import tempfile

import numpy as np

from components import checks
from components.acceptance import Finding, check_part
from components.contract import DOF_NAMES, Tabulated, interface_metadata, valid_range
from components.errors import InputError, UCIError
from components.formats import load_component, partner, read_component
from components.formats.agreement import Agreement, read_agreement
from components.formats.atomic import atomic_path, file_sha256
from components.formats.tables import read_csv, read_hdf5, read_uff58, write_hdf5
from components.values import integer, read_csv_rows
from fmus.model_description import provenance_record
from fmus.variables import FREQUENCY, stiffness_unit

from .io import all_or_nothing, prepare_output_folder, save_figure, write_csv
from .plotting import pyplot
from .registry import make_component
from .system import load_system, resolve

#: input file types :func:`wrap` reads, by extension
MATRIX_TYPES = {".npz": "npz", ".mtx": "matrix-market", ".op4": "op4", ".pch": "dmig", ".bdf": "dmig",
                ".dat": "dmig", ".dmig": "dmig"}
TABLE_TYPES = {".csv": "csv", ".h5": "hdf5", ".hdf5": "hdf5", ".uff": "uff58", ".unv": "uff58"}


class NotConforming(UCIError):
    """A part that fails its acceptance test (``uci check`` exits with status 1)."""


# -- the OEM: an agreement ---------------------------------------------------------------------------------
def export_agreement(system: str, component: str, out: str, reference: bool = False, description: str = "",
                     level_db: float | None = None) -> list[str]:
    """``uci agreement SYSTEM COMPONENT --out FILE.toml [--reference] [--level-db X]``: the agreement for
    ``component`` of ``system`` — its interfaces in its own frame, the system's lines, the load cases the
    system applies to it, free or grounded (from the OEM's own D(0)); with ``reference`` the OEM's D(ω) of
    the part on the agreed lines beside it (``FILE_reference.h5``)."""

    if not str(out).endswith(".toml"):
        raise InputError(f"--out {out}: an agreement's file name ends in .toml")
    if os.path.isdir(out):
        raise InputError(f"--out {out}: is a folder; give the agreement's file name")
    spec = load_system(system)
    if component not in spec.components:
        raise InputError(f"system {spec.name!r} has no component {component!r} ({', '.join(spec.components)})")
    folder = prepare_output_folder(os.path.dirname(os.path.abspath(out)))
    f = np.asarray(spec.frequencies, float)
    step = float(np.diff(f).min()) if f.size > 1 else 1.0
    comp = make_component(spec.components[component])
    try:
        try:  # free or grounded, from the OEM's own D(0) (a part not defined at 0 Hz: taken as free)
            D0 = comp.dynamic_stiffness([0.0])[0][0] if valid_range(comp)[0] <= 0 else None
        except InputError:
            D0 = None
        grounded = D0 is not None and not checks.rigid_body(D0, comp.interfaces).passed
        loads = list(dict.fromkeys(ld.case for ld in spec.loads if ld.component == component))
        system_path = spec.path if os.path.isfile(spec.path) else resolve(system)
        ref_info, ref_name = None, None
        with tempfile.TemporaryDirectory(prefix="uci_agreement_", dir=folder) as tmp:
            if reference:
                ref_name = os.path.basename(out)[:-5] + "_reference.h5"
                write_hdf5(comp, f, os.path.join(tmp, ref_name))
                ref_info = {"file": ref_name, "sha256": file_sha256(os.path.join(tmp, ref_name))}
            accuracy = {} if level_db is None else {"level_db": level_db}
            a = Agreement(spec.name, component, interface_metadata(comp.interfaces), (float(f[0]), float(f[-1]), step),
                          loads, bool(grounded), accuracy, ref_info, file_sha256(system_path), description)
            with open(os.path.join(tmp, "agreement.toml"), "w", encoding="utf-8", newline="\n") as fh:
                fh.write(a.to_toml())
            lines = []
            if ref_name:
                os.replace(os.path.join(tmp, ref_name), os.path.join(folder, ref_name))
                lines.append(f"wrote {os.path.join(os.path.dirname(out), ref_name)} (the OEM's D(f) of {component!r})")
            os.replace(os.path.join(tmp, "agreement.toml"), out)
    finally:
        comp.close()
    return [f"wrote {out}: agreement {a.id} for component {component!r} ({len(a.interfaces)} interface(s), "
            f"{f[0]:g}–{f[-1]:g} Hz every {step:g} Hz, {'grounded' if grounded else 'free'})"] + lines


# -- the supplier: their model as a conforming FMU ------------------------------------------------------------
def _input_type(path: str) -> str:
    ext = os.path.splitext(path)[1].lower()
    kind = MATRIX_TYPES.get(ext) or TABLE_TYPES.get(ext)
    if kind is None:
        raise InputError(f"{path}: unknown input type {ext or '(no extension)'}; uci wrap reads "
                         f"{', '.join(sorted(set(MATRIX_TYPES) | set(TABLE_TYPES)))} (docs/partner-example.md)")
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file")
    return kind


def read_map(path, agreement, columns) -> list:
    """A DOF map (CSV): one row per interface DOF, columns ``interface``, ``dof`` (ux … rz) and ``columns``
    (``row``: the 0-based matrix row; ``grid`` and ``component``: a Nastran DOF, component 1–6) — the 6n
    agreed DOFs each exactly once. Returns the values of ``columns`` in the agreement's DOF order."""

    rows = read_csv_rows(path)
    need = {"interface", "dof", *columns}
    if not rows or need - set(rows[0]):
        raise InputError(f"{path}: a DOF map needs the columns {sorted(need)}")
    names = [i["name"] for i in agreement.interfaces]
    found = {}
    for k, r in enumerate(rows, 2):
        where = f"{path}: line {k}"
        if r["interface"] not in names:
            raise InputError(f"{where}: interface {r['interface']!r} is not in the agreement ({', '.join(names)})")
        if r["dof"] not in DOF_NAMES:
            raise InputError(f"{where}: dof {r['dof']!r}: expected one of {', '.join(DOF_NAMES)}")
        key = (r["interface"], r["dof"])
        if key in found:
            raise InputError(f"{where}: {r['interface']}.{r['dof']} mapped twice")
        try:
            values = tuple(integer(int(r[c]), f"{where}: {c}", minimum=0 if c == "row" else 1) for c in columns)
        except ValueError:
            raise InputError(f"{where}: {', '.join(columns)} = {[r[c] for c in columns]}: expected whole numbers") from None
        found[key] = values
    absent = [f"{n}.{d}" for n in names for d in DOF_NAMES if (n, d) not in found]
    if absent:
        raise InputError(f"{path}: no row for {', '.join(absent[:6])}{' …' if len(absent) > 6 else ''}: the map "
                         "must name every agreed interface DOF")
    out = [found[(n, d)] for n in names for d in DOF_NAMES]
    return [v[0] for v in out] if len(columns) == 1 else out


def read_supplier_model(path: str, agreement, mass=None, damping=None, eta=None, matrices=None, dof_map=None):
    """The supplier's model in ``path`` as a component with the agreement's interfaces (see :func:`wrap`);
    returns (component, input type, table lines or None)."""

    kind = _input_type(path)
    name, interfaces = agreement.component, agreement.interfaces
    names = [m.strip() for m in matrices.split(",")] if matrices else None
    if names is not None and not 2 <= len(names) <= 3:
        raise InputError(f"--matrices {matrices}: give K,M or K,M,K_eta matrix names")
    if kind not in ("matrix-market", "op4", "dmig") and names is not None:
        raise InputError(f"--matrices: names matrices in an OP4 or DMIG file, not in a {kind} input")
    if kind != "matrix-market" and (mass or damping):
        raise InputError("--mass/--damping: the mass and damping files of a MatrixMarket stiffness; "
                         f"{path} carries its own")
    rows = read_map(dof_map, agreement, ["row"]) if dof_map and kind in ("npz", "matrix-market", "op4") else None
    if kind == "npz":
        import zipfile

        try:
            with zipfile.ZipFile(path) as z:
                own = "meta.npy" in z.namelist()
        except (zipfile.BadZipFile, OSError) as exc:
            raise InputError(f"{path}: not a NumPy .npz archive ({exc})") from None
        if own:
            if eta is not None:
                raise InputError(f"--eta: {path} is a component file with its own damping")
            return load_component(path), kind, None
        return partner.from_npz(path, name, interfaces, interface_rows=rows), kind, None
    if kind == "matrix-market":
        if mass is None:
            raise InputError(f"{path}: a MatrixMarket file holds one matrix; give the mass with --mass M.mtx "
                             "(and the structural damping with --damping K_eta.mtx or --eta)")
        return partner.from_matrix_market(path, mass, name, interfaces, damping, eta, rows), kind, None
    if kind == "op4":
        k, m, ke = (names + [None])[:3] if names else ("KAA", "MAA", None)
        return partner.from_op4(path, name, interfaces, k, m, ke, eta, rows), kind, None
    if kind == "dmig":
        if dof_map is None:
            raise InputError(f"{path}: DMIG matrices are indexed by (grid, component): give --map MAP.csv with "
                             "columns interface, dof, grid, component")
        dofs = read_map(dof_map, agreement, ["grid", "component"])
        k, m, ke = (names + [None])[:3] if names else ("KAAX", "MAAX", None)
        return partner.from_dmig(path, name, interfaces, dofs, k, m, ke, eta), kind, None
    if eta is not None:
        raise InputError(f"--eta: a damping of reduced matrices; {path} is a D(f) table")
    if kind == "csv":
        t = read_csv(path, name, interfaces)
    elif kind == "hdf5":
        t = read_hdf5(path)
    else:
        if dof_map is None:
            raise InputError(f"{path}: measured FRFs are indexed by node: give --map MAP.csv with columns "
                             "interface, node (the node measuring each interface's reference point)")
        from components.values import integer, read_csv_rows

        nodes = {}
        for k, r in enumerate(read_csv_rows(dof_map), 2):
            try:
                nodes[r["interface"]] = integer(int(r["node"]), f"{dof_map}: line {k}: node", minimum=0)
            except (KeyError, ValueError):
                raise InputError(f"{dof_map}: line {k}: expected columns interface, node (a whole number)") from None
        names = [i["name"] for i in interfaces]
        if set(nodes) != set(names):
            raise InputError(f"{dof_map}: the node map names {sorted(nodes)}; the agreement's interfaces are "
                             f"{names}: give one node per interface")
        t = read_uff58(path, name, interfaces, [nodes[n] for n in names])
    t.name = name
    return t, kind, t.f_table


@all_or_nothing
def _wrap_into(path, agreement, out, native, mass, damping, eta, matrices, dof_map) -> list[str]:
    from fmus.build import build_fmu, package_version

    a = read_agreement(agreement)
    try:
        comp, kind, lines = read_supplier_model(os.fspath(path), a, mass, damping, eta, matrices, dof_map)
    except InputError as exc:  # every refusal names the input
        if os.fspath(path) in str(exc) or (dof_map and os.fspath(dof_map) in str(exc)):
            raise
        raise InputError(f"{path}: {exc}") from None
    reference = read_hdf5(_reference_file(a)) if a.reference else None
    result = check_part(comp, a, reference, lines)
    if not result.conforms:
        raise NotConforming(f"{path} does not conform to {agreement} ({a.id}), no FMU written: "
                            + "; ".join(f"{x.check}: {x.detail}" for x in result.failures()))
    inputs = {"file": os.path.basename(path), "sha256": file_sha256(path), "type": kind}
    extra = {"mass": mass, "damping": damping, "map": dof_map}
    for key, p in extra.items():
        if p:
            inputs[key] = {"file": os.path.basename(p), "sha256": file_sha256(p)}
    if eta is not None:
        inputs["eta"] = float(eta)
    provenance = {"agreement": {"id": a.id, "sha256": file_sha256(agreement), "file": os.path.basename(agreement)},
                  "input": inputs, "tool": f"uci-nvh {package_version()}"}
    fmu = build_fmu(comp, out, a.component, native=native, provenance=provenance)
    return [f"wrote {fmu}: {a.component!r} from {os.path.basename(path)} ({kind}, SHA-256 {inputs['sha256'][:12]}…), "
            f"{'native' if native else 'pythonfmu'} kind, conforming to {a.id}"]


def wrap(path: str, agreement: str, out: str, native: bool = False, mass=None, damping=None, eta=None,
         matrices=None, dof_map=None) -> list[str]:
    """``uci wrap INPUT --agreement FILE.toml --out PART.fmu [--native]``: the supplier's model → an FMU.

    INPUT by extension: ``.npz`` (arrays K, M, optional K_eta or eta, interface_rows, load_<case>; or a
    component file), ``.mtx`` (MatrixMarket K, with ``mass`` and ``damping`` files), ``.op4`` (``matrices``
    names, default KAA,MAA), ``.pch``/``.bdf``/``.dat``/``.dmig`` (DMIG, default KAAX,MAAX, with a ``dof_map``
    of grid/component per interface DOF), ``.csv``/``.h5`` (D(ω) tables), ``.uff``/``.unv`` (UFF58 FRFs, a
    ``dof_map`` of node per interface). Matrices with more DOFs than the interfaces are condensed exactly to
    them (their internal DOFs kept as modes: no mesh). The part must pass the acceptance test first."""
    if not str(out).endswith(".fmu"):
        raise InputError(f"--out {out}: an FMU's file name ends in .fmu")
    if os.path.isdir(out):
        raise InputError(f"--out {out}: is a folder; give the FMU's file name")

    name = read_agreement(agreement).component
    if os.path.basename(out) != f"{name}.fmu":
        raise InputError(f"--out {out}: the FMU of component {name!r} is named {name}.fmu (its model identifier)")
    folder = prepare_output_folder(os.path.dirname(os.path.abspath(out)))
    return _wrap_into(path, agreement, folder, native, mass, damping, eta, matrices, dof_map)


def _reference_file(a) -> str:
    path = a.reference_path()
    if not os.path.isfile(path):
        raise InputError(f"{a.path}: [reference] file {a.reference['file']!r}: not found beside the agreement")
    if file_sha256(path) != a.reference["sha256"]:
        raise InputError(f"{a.path}: [reference] {path} has another SHA-256 than the agreement names: refusing it")
    return path


# -- both: the acceptance test ------------------------------------------------------------------------------
def _open_part(path: str, agreement):
    """The part to check: an FMU (in a worker process: its code is untrusted) or a component file/table."""
    ext = os.path.splitext(path)[1].lower()
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file")
    if ext == ".fmu":
        from fmus.workers import RemoteFMU

        return RemoteFMU(path), "fmu", None
    if ext in (".npz", ".h5", ".hdf5"):
        from components.formats import read_component

        comp = read_component(path)
        return comp, ext[1:], comp.f_table if isinstance(comp, Tabulated) else None
    if ext == ".csv":
        if agreement is None:
            raise InputError(f"{path}: a CSV table names no interfaces; check it with --agreement FILE.toml")
        from components.formats.tables import read_csv

        comp = read_csv(path, agreement.component, agreement.interfaces)
        return comp, "csv", comp.f_table
    raise InputError(f"{path}: uci check takes an FMU, a component file (.npz), or a D(f) table (.h5, .csv)")


def _fmu_findings(path, agreement) -> list[tuple]:
    from fmpy.validation import validate_fmu

    out = []
    try:
        problems = validate_fmu(path)
    except Exception as exc:  # noqa: BLE001  (fmpy raises several types on a damaged FMU)
        problems = [f"not readable: {exc}"]
    out.append(("FMI 2.0 validity", not problems, "; ".join(map(str, problems[:5])) if problems else
                "fmpy validate: the model description follows the FMI 2.0 schema and rules"))
    out.append(_unit_finding(path))
    try:
        rec = provenance_record(path)
    except (ValueError, KeyError) as exc:
        rec, out = None, out + [("provenance", False, f"a damaged provenance record: {exc}")]
    if rec is None:
        out.append(("provenance", None, "not wrapped by uci wrap: no agreement identity stamped"))
    elif agreement is not None and rec.get("agreement", {}).get("id") != agreement.id:
        out.append(("provenance", False, f"wrapped against agreement {rec.get('agreement', {}).get('id')!r}, not "
                                         f"{agreement.id!r} (another system version?): wrap it again against this one"))
    else:
        inp = rec.get("input", {})
        out.append(("provenance", None if agreement is None else True,
                    f"wrapped from {inp.get('file')} ({inp.get('type')}, SHA-256 {str(inp.get('sha256'))[:16]}…) "
                    f"against {rec.get('agreement', {}).get('id')}"))
    return out


def _unit_finding(path) -> tuple:
    """The units the FMU declares for its frequency and D against the contract's (Hz; N/m, N/rad, N.m/m,
    N.m/rad by DOF pair): a wrong one fails, none declared is information (the contract is SI)."""

    from fmpy import read_model_description

    try:
        variables = read_model_description(path).modelVariables
    except Exception as exc:  # noqa: BLE001  (fmpy raises several types)
        return ("units", False, f"the model description cannot be read: {exc}")
    wrong, missing = [], 0
    for v in variables:
        m = re.fullmatch(r"D_(?:re|im)\[(\d+),(\d+)\]", v.name)
        want = "Hz" if v.name == FREQUENCY else stiffness_unit(int(m[1]) - 1, int(m[2]) - 1) if m else None
        if want is None:
            continue
        if not v.unit:
            missing += 1
        elif v.unit != want:
            wrong.append(f"{v.name} in {v.unit!r}, not {want!r}")
    if wrong:
        return ("units", False, f"{len(wrong)} variable(s) in other units than the contract's, e.g. {wrong[0]}")
    if missing:
        return ("units", None, f"{missing} frequency/D variable(s) declare no unit (the contract is SI)")
    return ("units", True, "frequency in Hz and D in N/m, N/rad, N.m/m, N.m/rad by DOF pair, as the contract")


def _own_agreement(part, table_lines):
    """Without an agreement: the part's own interfaces over its own range (at most 1000 lines, 1 Hz)."""

    if table_lines is not None:
        lo, hi = float(table_lines[0]), float(table_lines[-1])
        step = float(np.diff(table_lines).max())
    else:
        lo, hi = valid_range(part)
        lo = max(lo, 1.0)
        hi = min(hi, lo + 999.0)
        step = 1.0
    return Agreement("(none)", part.name, interface_metadata(part.interfaces), (lo, hi, step),
                     list(part.load_cases))


@all_or_nothing
def _check_into(path, agreement, against, out, verdict: dict) -> list[str]:
    a = read_agreement(agreement) if agreement else None
    part, kind, lines = _open_part(os.fspath(path), a)
    ref = None
    try:
        pre = _fmu_findings(path, a) if kind == "fmu" else []
        if a is None:
            a = _own_agreement(part, lines)
        if against:
            if against.lower().endswith(".fmu"):
                from fmus.workers import RemoteFMU

                ref = RemoteFMU(against)
            else:
                ref = read_component(against)
        elif a.reference:
            ref = read_component(_reference_file(a))
        result = check_part(part, a, ref, lines)
    finally:
        part.close()
        if ref is not None:
            ref.close()
    result.findings[:0] = [Finding(*f) for f in pre]
    _report(result, path, agreement, against, out)
    verdict["conforms"], verdict["result"] = result.conforms, result
    state = "CONFORMS" if result.conforms else "DOES NOT CONFORM"
    return [f"{path}: {state} to {a.id}"] + [f"  {'ok  ' if f.passed else 'FAIL' if f.passed is False else 'info'} "
                                              f"{f.check}: {f.detail}" for f in result.findings] + [
        f"wrote {out}/check.md, check_lines.csv, check_levels.png, check_reciprocity_passivity.png"]


def check(path: str, agreement: str | None = None, against: str | None = None, out: str | None = None) -> list[str]:
    """``uci check PART --agreement FILE.toml [--against OEM_PART] --out DIR``: the acceptance test; writes
    ``check.md`` (findings and verdict), ``check_lines.csv`` and two PNGs into ``out``. Raises
    :class:`NotConforming` (exit status 1) after writing the report when the part does not conform."""
    if out is None:
        raise InputError("uci check: give --out DIR for the report")
    verdict: dict = {}
    lines = _check_into(path, agreement, against, out, verdict)
    if not verdict["conforms"]:
        failures = verdict["result"].failures()
        raise NotConforming(f"{path} does not conform: " + "; ".join(f"{f.check}: {f.detail}" for f in failures)
                            + f" (report: {os.path.join(out, 'check.md')})")
    return lines


def _report(result, path, agreement, against, out) -> None:
    """check.md, check_lines.csv and the two plots."""

    mark = {True: "pass", False: "**FAIL**", None: "info"}
    md = [f"# Acceptance of `{os.path.basename(path)}`", "",
          f"- agreement: `{result.agreement_id}`" + (f" (`{os.path.basename(agreement)}`)" if agreement else
                                                    " (none: the part's own interfaces and range)"),
          f"- compared with: `{os.path.basename(against)}`" if against else "- compared with: the agreement's "
          "reference D(f), if it has one",
          f"- verdict: **{'conforms' if result.conforms else 'does not conform'}**", "",
          "| check | result | detail |", "|---|---|---|"]
    md += [f"| {f.check} | {mark[f.passed]} | {f.detail.replace('|', '/')} |" for f in result.findings]
    md += ["", "Plots: `check_levels.png` (|D_ii| per DOF, part and reference), `check_reciprocity_passivity.png` "
           "(per line). Data: `check_lines.csv`.", ""]
    with atomic_path(os.path.join(out, "check.md")) as tmp:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write("\n".join(md))
    plt = pyplot()
    f = result.f_hz
    header = ["frequency_hz", "asymmetry", "activity"]
    rows = []
    if f is not None:
        header += [f"abs_D_{d}_n_per_m" if d.split(".")[1].startswith("u") else f"abs_D_{d}_nm_per_rad"
                   for d in result.dofs]
        if result.reference_diagonal is not None:
            header += [f"level_difference_{d}_db" for d in result.dofs]
        for k in range(f.size):
            row = [f[k], result.asymmetry[k], result.activity[k], *result.diagonal[k]]
            if result.reference_diagonal is not None:
                row += list(20 * np.log10(np.maximum(result.diagonal[k], 1e-300)
                                          / np.maximum(result.reference_diagonal[k], 1e-300)))
            rows.append(row)
    write_csv(os.path.join(out, "check_lines.csv"), header, rows)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    if f is not None:
        for k, d in enumerate(result.dofs):
            line, = ax.semilogy(f, np.maximum(result.diagonal[:, k], 1e-300), lw=1, label=d)
            if result.reference_diagonal is not None:
                ax.semilogy(f, np.maximum(result.reference_diagonal[:, k], 1e-300), "--", lw=1, color=line.get_color())
        ax.legend(fontsize=6, ncol=max(1, len(result.dofs) // 6))
    ax.set(xlabel="frequency [Hz]", ylabel="|D_ii| [N/m, N·m/rad]",
           title="part (solid) and reference (dashed)" if result.reference_diagonal is not None else "part")
    save_figure(fig, os.path.join(out, "check_levels.png"))
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    if f is not None:
        ax.semilogy(f, np.maximum(result.asymmetry, 1e-18), label="‖D − Dᵀ‖/‖D‖")
        ax.semilogy(f, np.maximum(result.activity, 1e-18), label="activity (> 0: active)")
        ax.legend()
    ax.set(xlabel="frequency [Hz]", ylabel="per line [-]", title="reciprocity and passivity")
    save_figure(fig, os.path.join(out, "check_reciprocity_passivity.png"))
    plt.close(fig)
