"""The layout: imports point only downward, no cycles, every component kind is a Component, the CLI is thin,
and the docstring examples run."""
import ast
import doctest
import importlib
import os
import pkgutil

import numpy as np
import pytest

from orchestrator.cache import import_statements

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGES = ("components", "fmus", "orchestrator")
#: packages, lowest first: a module may import its own package and those before it
PACKAGE_ORDER = {p: k for k, p in enumerate(PACKAGES)}
#: layers inside components/, lowest first (same rule)
COMPONENT_LAYERS = {"errors": 0, "values": 0, "budget": 0, "evaluation": 0, "contract": 1, "checks": 1, "acceptance": 1, "brake": 1, "tpa": 1, "fe": 2,
                    "reduction": 3, "coupling": 3, "acoustics": 3, "parts": 4, "formats": 5}


def _modules():
    out = {}
    for pkg in PACKAGES:
        base = importlib.import_module(pkg)
        out[pkg] = base.__file__
        for info in pkgutil.walk_packages(base.__path__, prefix=f"{pkg}."):
            spec = importlib.util.find_spec(info.name)
            out[info.name] = spec.origin
    return out


def _imports(name, path, mods):
    """Project modules imported by ``name``; ``from P import m`` of a module m depends on P.m, not on P."""
    found = set()
    for base, names in import_statements(path, name, path.endswith("__init__.py")):
        found |= (set(names) & set(mods)) or {base}
    return found


@pytest.fixture(scope="module")
def graph():
    mods = _modules()
    return {m: {i for i in _imports(m, p, mods) if i in mods and i != m} for m, p in mods.items()}


def _layer(module):
    parts = module.split(".")
    rank = PACKAGE_ORDER[parts[0]] * 100
    if parts[0] == "components":  # the package's own __init__ is its facade: above its layers
        rank += COMPONENT_LAYERS[parts[1]] if len(parts) > 1 else max(COMPONENT_LAYERS.values()) + 1
    return rank


def test_imports_point_only_downward(graph):
    bad = [(m, i) for m, deps in graph.items() for i in deps if _layer(i) > _layer(m)]
    assert not bad, f"upward imports: {bad}"


def test_no_import_cycles(graph):
    # package-level cycles count too: a module of package P importing package Q while Q imports P
    state, stack = {}, []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for d in sorted(graph[m]):
            if state.get(d) == 1:
                raise AssertionError("import cycle: " + " → ".join(stack[stack.index(d):] + [d]))
            if d not in state:
                visit(d)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    subpackage = {m: ".".join(m.split(".")[:2]) for m in graph}
    pkg_graph = {}
    for m, deps in graph.items():
        for d in deps:
            if subpackage[d] != subpackage[m] and not subpackage[m].startswith(subpackage[d] + "."):
                pkg_graph.setdefault(subpackage[m], set()).add(subpackage[d])
    cycles = [(a, b) for a, ds in pkg_graph.items() for b in ds if a in pkg_graph.get(b, set())]
    assert not cycles, f"sub-packages importing each other: {cycles}"


def test_cli_modules_only_parse_and_call_the_engine(graph):
    """orchestrator.cli.* imports nothing but the orchestrator's engine (no components, no fmus, no numpy)."""
    for m, deps in graph.items():
        if not m.startswith("orchestrator.cli"):
            continue
        tree = ast.parse(open(importlib.util.find_spec(m).origin, encoding="utf-8").read())
        modules = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and not n.level}
        modules |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        assert modules <= {"argparse", "re", "sys", "warnings", "__future__", "components.errors"}, (m, modules)
        assert all(d.startswith("orchestrator") or d == "components.errors" for d in deps), (m, deps)


def test_every_component_kind_implements_the_protocol(tmp_path, structure):
    from components.contract import Component
    from components.fe.rubber import default_rubber
    from components.formats import load_component, save_component
    from components.formats.tables import read_hdf5, write_hdf5
    from components.parts import BUILTIN, bushing3d, tyre
    from components.reduction import craig_bampton
    from fmus.loader import FMUComponent
    from fmus.workers import RemoteFMU

    red = craig_bampton(structure.substructures["sub2"], "uci", modes=3)
    t = tyre.make({}, "t")
    write_hdf5(t, [1.0, 30.0], tmp_path / "t.h5", load="fy")
    kinds = [red, t, BUILTIN["bushing"].make({"inner_radius": 0.01, "outer_radius": 0.02, "length": 0.03,
                                              "n_radial": 2}, "b"),
             bushing3d.Bushing3D(0.01, 0.02, 0.03, default_rubber(), n_radial=1, n_theta=8, n_axial=2),
             read_hdf5(tmp_path / "t.h5")]
    for c in kinds:
        assert isinstance(c, Component), type(c)
        D, T = c.dynamic_stiffness([10.0, 20.0], c.load_cases[0] if c.load_cases else None)
        assert D.shape == (2, c.n_dofs, c.n_dofs) and T.shape == (2, c.n_dofs)
        assert c.reference_stiffness().shape == (c.n_dofs,)
        assert isinstance(c.tunable_parameters(), dict)
        c.set_parameters({})
        c.close()
    save_component(red, tmp_path / "r.npz")
    assert isinstance(load_component(tmp_path / "r.npz"), Component)
    for cls in (FMUComponent, RemoteFMU):  # the FMU proxies: the same members (instances need an FMU)
        for member in ("n_dofs", "dynamic_stiffness", "reference_stiffness", "tunable_parameters",
                       "set_parameters", "close"):
            assert hasattr(cls, member), (cls, member)
    with pytest.raises(Exception, match="no load case 'nope'"):
        t.dynamic_stiffness([1.0], "nope")


@pytest.mark.parametrize("module", ["components.contract", "components.coupling", "components.reduction.dense",
                                    "components.reduction.craig_bampton", "components.fe.mesh"])
def test_docstring_examples_run(module):
    mod = importlib.import_module(module)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert res.attempted > 0 and res.failed == 0


def test_rotated_interface_axes_couple_in_global_axes():
    """A component whose interface axes are rotated, given in those axes, couples like the same spring in
    global axes: the coupling engine joins interfaces in global axes (D′ = TᵀDT), axes need not agree."""
    from components.coupling import Coupling, interface_transform, rotation
    from components.reduction import from_matrices

    Kg = np.diag([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]) * 1e6
    Kg[0, 4] = Kg[4, 0] = 2e5
    M = 1e-3 * np.eye(6)
    f = np.eye(6)[0] + 0.3 * np.eye(6)[4]
    a = from_matrices("a", Kg, M, [{"name": "p", "ref_point": [0, 0, 0]}], eta=0.1, loads={"f": f})
    Q = rotation([20.0, -35.0, 50.0])
    Tc = interface_transform(from_matrices("x", Kg, M, [{"name": "p", "ref_point": [0, 0, 0], "axes": Q}]).interfaces,
                             np.eye(3))
    b_local = from_matrices("b", Tc @ Kg @ Tc.T, M, [{"name": "p", "ref_point": [0, 0, 0], "axes": Q}], eta=0.1)
    b_global = from_matrices("b", Kg, M, [{"name": "p", "ref_point": [0, 0, 0]}], eta=0.1)
    fr = [0.0, 100.0]
    U_local = Coupling({"a": a, "b": b_local}, [("a.p", "b.p")]).response(fr, "f").U
    U_global = Coupling({"a": a, "b": b_global}, [("a.p", "b.p")]).response(fr, "f").U
    assert np.abs(U_local - U_global).max() <= 1e-12 * np.abs(U_global).max()
    exact = np.linalg.solve(2 * Kg * (1 + 0.1j), -(-f))
    assert np.allclose(U_global[0, :, 0], exact, rtol=1e-10)


#: uci commands that take no system, component file or FMU of a partner's (nothing to check on every route)
NOT_A_ROUTE = {"cms-study": "the shipped test structure, verified against direct FE (tests/test_cms_study.py)",
               "brake": "closed-form laws on measured spectra (tests/test_brake.py)",
               "rim-study": "the shipped rims (tests/test_rim.py)",
               "main": "build + run + orientation-study of the shipped suspension, each a route of its own",
               "tpa": "blocked-force identification on a system, checked in closed form (tests/test_tpa.py)",
               "bushing": "the bushing FE itself (tests/test_bushing.py); its --rotate is a route",
               "clean": "computes nothing: removes what stopped runs left (tests/test_hostile_inputs.py)",
               "show": "computes no response: draws a system as placed, at the coupling's reference points "
                       "(tests/test_show.py)",
               "report": "computes nothing: a page of an output folder's files (tests/test_report.py)",
               "modes": "a built-in part's own reduction, shown (tests/test_show.py)"}


def test_every_input_route_joins_the_route_matrix():
    """Every partner-matrix reader, D(ω)-table reader, NTF reader, FMU kind and uci command is checked on the
    route matrix (tests/test_routes.py, against an exact dense reference) or says here why it is not a route:
    a newcomer who adds one must add it there."""
    import inspect

    import test_routes

    from components.formats import ntf, partner, tables
    from orchestrator.cli import build_parser

    routes = set(test_routes.ROUTES)
    readers = [n for n, f in inspect.getmembers(partner, inspect.isfunction) if n.startswith("from_")]
    readers += [n for n, f in inspect.getmembers(tables, inspect.isfunction) if n.startswith("read_")
                and f.__module__ == tables.__name__]
    ntf_readers = {"_read_csv": "ntf_csv", "_read_hdf5": "ntf_hdf5", "read_ntf_uff58": "ntf_uff58"}
    found = {n for n, _ in inspect.getmembers(ntf, inspect.isfunction) if n.startswith(("_read_", "read_ntf_"))}
    assert found == set(ntf_readers), f"NTF readers changed: {sorted(found)}; add the new ones to the route matrix"
    readers += list(ntf_readers.values())
    missing = [r for r in readers if r not in routes]
    assert not missing, f"readers without a route-matrix check: {missing}"
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    commands = set(sub.choices)
    for c in commands - routes - set(NOT_A_ROUTE):
        raise AssertionError(f"uci {c}: join the route matrix (tests/test_routes.py ROUTES) or say in NOT_A_ROUTE "
                             "why it is not a route")
    assert {"ssp:pythonfmu", "ssp:native"} <= routes, "both FMU kinds"


def test_every_data_file_of_the_packages_is_installed():
    """Each tracked non-Python file inside the packages (C sources and headers the FMU build compiles,
    licences, shipped systems) matches a [tool.setuptools.package-data] pattern, so a regular (non-editable)
    install carries it — a new source file left out would break `uci build --native` only once installed."""
    import fnmatch
    import subprocess
    import tomllib
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    data = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    files = subprocess.run(["git", "ls-files", "components", "fmus", "orchestrator"], cwd=root, capture_output=True,
                           text=True).stdout.split()
    if not files:
        pytest.skip("not a git checkout")
    missing = []
    for f in files:
        if f.endswith(".py"):
            continue
        ok = False
        for package, patterns in data.items():
            base = package.replace(".", "/") + "/"
            if f.startswith(base) and any(fnmatch.fnmatch(f[len(base):], p) for p in patterns):
                ok = True
        if not ok:
            missing.append(f)
    assert not missing, missing


def test_every_module_is_named_in_the_architecture_page():
    """docs/architecture.md names every module of the three packages (a newcomer's map of the tree): a module
    added without its line there fails here."""
    doc = open(os.path.join(ROOT, "docs", "architecture.md"), encoding="utf-8").read()
    missing = []
    for name, path in _modules().items():
        parts = name.split(".")
        if parts[-1] == "__main__" or len(parts) == 1:
            continue
        leaf = parts[-1] + ("/" if path.endswith("__init__.py") else ".py")
        rel = "/".join(parts[1:-1] + [leaf])
        if f"`{rel}" not in doc and f"`{leaf}`" not in doc and f", `{leaf}" not in doc and f"`{rel}`" not in doc:
            missing.append(name)
    assert not missing, f"modules not named in docs/architecture.md: {missing}"


def test_no_capability_is_found_by_probing():
    """Optional capabilities are declared protocols in components.contract (HasValidity, HasOutputs,
    HasVariants, Recoverable, Tabulated), asked with isinstance: no hasattr/getattr probe of a member of the
    contract or of these protocols anywhere in the three packages."""
    from components import contract

    members = set()
    for proto in (contract.Component, contract.HasValidity, contract.HasOutputs, contract.HasVariants,
                  contract.Recoverable, contract.Tabulated):
        members |= {m for m in dir(proto) if not m.startswith("_")} | set(getattr(proto, "__annotations__", {}))
    probes = []
    for name, path in _modules().items():
        if not path.endswith(".py"):
            continue
        tree = ast.parse(open(path, encoding="utf-8").read())
        for node in ast.walk(tree):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in ("hasattr", "getattr")
                    and len(node.args) >= 2 and isinstance(node.args[1], ast.Constant) and node.args[1].value in members):
                probes.append(f"{name}:{node.lineno} {node.func.id}(…, {node.args[1].value!r})")
    assert not probes, f"capability probes (declare a protocol in components.contract instead): {probes}"


#: libraries imported where they are used, not at module top: optional extras, or costly enough to import that
#: ``uci --help`` and the FMU runtimes should not pay for them
HEAVY = ("h5py", "matplotlib", "tqdm", "distributed", "dask", "scipy.stats", "scipy.optimize", "pyuff", "pyyeti",
         "meshio", "fmpy", "pythonfmu", "threadpoolctl", "multiprocessing", "jsonschema", "plotly", "mpl_toolkits")


def test_imports_sit_at_module_top_unless_they_are_heavy():
    """An import inside a function is for a heavy library (HEAVY) or a project module that imports one at its
    top, or for the CLI's command dispatch; anything else goes at the module's top, once."""
    mods = _modules()

    def heavy_name(n):
        return any(n == h or n.startswith(h + ".") for h in HEAVY)

    def top_level(m):
        tree = ast.parse(open(mods[m], encoding="utf-8").read())
        top = [s for s in tree.body if isinstance(s, (ast.Import, ast.ImportFrom))]
        top += [s for t in tree.body if isinstance(t, ast.Try) for s in t.body if isinstance(s, (ast.Import, ast.ImportFrom))]
        return tree, top

    def names(node, m):
        if isinstance(node, ast.Import):
            return [a.name for a in node.names]
        base = node.module or ""
        if node.level:
            pkg = (m if mods[m].endswith("__init__.py") else m.rpartition(".")[0]).split(".")
            base = ".".join(pkg[: len(pkg) - node.level + 1] + ([base] if base else []))
        return [base] + [f"{base}.{a.name}" for a in node.names]

    memo = {}

    def heavy(m, seen=()):
        if m not in mods:
            return heavy_name(m)
        if m not in memo:
            memo[m] = m not in seen and any(heavy_name(n) or (n in mods and heavy(n, seen + (m,)))
                                             for s in top_level(m)[1] for n in names(s, m))
        return memo[m]

    bad = []
    for m in mods:
        if m == "orchestrator.cli":
            continue
        tree, _ = top_level(m)
        for fn in ast.walk(tree):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for s in fn.body:
                    if isinstance(s, (ast.Import, ast.ImportFrom)) and not any(heavy(n) for n in names(s, m)):
                        bad.append(f"{m}:{s.lineno}")
    assert not bad, f"imports inside functions of light modules: {bad}"
