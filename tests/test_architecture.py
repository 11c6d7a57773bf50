"""The package's architecture: no import cycles between its modules nor between its folders
(every import statement counts), no module over the size limit, no private name imported
across modules, a wheel that carries every subpackage and data file and imports on its own, a
light top-level import, and one test file per module."""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "casadi_interp"
NAME = "casadi_interp"


# --- the import graph -----------------------------------------------------------------------


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _imports(tree: ast.AST):
    """Every import statement of a module, wherever it stands: the module body, function and
    class bodies, ``if TYPE_CHECKING:`` blocks. Each ties the two modules together."""
    return (n for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom)))


def _resolve(node: ast.ImportFrom, module: str, is_package: bool) -> str:
    if node.level == 0:
        return node.module or ""
    base = module.split(".")
    if not is_package:
        base.pop()
    if node.level > 1:
        base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def import_edges(node: ast.Import | ast.ImportFrom, module: str, is_package: bool,
                 modules: set[str]) -> set[str]:
    """The package modules one import statement of ``module`` runs.

    ``from .x import y`` is an edge to ``x.y`` when that is a module, else to ``x``; importing
    ``a.b.c`` also runs ``a`` and ``a.b`` (their ``__init__``), which are edges too, except the
    packages that contain the importer (they are already importing when it runs). Taking a *name*
    from a containing package (``from .. import __version__``) is an edge to it: that name may
    not be defined yet."""
    edges: set[str] = set()

    def add(target: str) -> None:
        parts = target.split(".")
        for i in range(1, len(parts) + 1):
            prefix = ".".join(parts[:i])
            if prefix not in modules or prefix == module:
                continue
            if module.startswith(prefix + ".") and prefix != target:
                continue  # a containing package, passed through on the way down
            edges.add(prefix)

    if isinstance(node, ast.Import):
        for alias in node.names:
            if alias.name.split(".")[0] == NAME:
                add(alias.name)
        return edges
    base = _resolve(node, module, is_package)
    if base.split(".")[0] != NAME:
        return edges
    names = [f"{base}.{alias.name}" for alias in node.names]
    for name in names:
        if name in modules:
            add(name)
    if any(name not in modules for name in names):
        add(base)
    return edges


def module_edges(source: str, module: str, is_package: bool, modules: set[str]) -> set[str]:
    """The package modules that ``module`` (its ``source``) imports, by any import statement."""
    edges: set[str] = set()
    for node in _imports(ast.parse(source)):
        edges |= import_edges(node, module, is_package, modules)
    return edges


def import_graph() -> dict[str, set[str]]:
    """module → the package modules it imports (every import statement, see module_edges)."""
    modules = _modules()
    return {m: module_edges(p.read_text(encoding="utf-8"), m, p.name == "__init__.py", set(modules))
            for m, p in modules.items()}  # fmt: skip


def folder_graph(graph: dict[str, set[str]], packages: set[str]) -> dict[str, set[str]]:
    """``graph`` with each subpackage of the package (``packages``: e.g. casadi_interp.robot)
    collapsed to one node, so that two folders importing each other through different modules
    are a cycle; top-level modules stay nodes of their own."""

    def node(m: str) -> str:
        parts = m.split(".")
        return ".".join(parts[:2]) if ".".join(parts[:2]) in packages else m

    out: dict[str, set[str]] = {}
    for m, deps in graph.items():
        out.setdefault(node(m), set())
        for d in deps:
            if node(d) != node(m):
                out[node(m)].add(node(d))
                out.setdefault(node(d), set())
    return out


def _packages() -> set[str]:
    return {f"{NAME}.{p.parent.name}" for p in PACKAGE.glob("*/__init__.py")}


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle (as a closed path) per strongly connected component larger than one module,
    plus self-loops (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    components: list[list[str]] = []
    counter = 0
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            for child in children:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                    break
                if child in on_stack:
                    low[node] = min(low[node], index[child])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == node:
                            break
                    if len(comp) > 1 or node in graph[node]:
                        components.append(sorted(comp))
    cycles = []
    for comp in components:
        members = set(comp)
        start = comp[0]
        # breadth-first search back to start inside the component: a shortest cycle through it
        prev: dict[str, str] = {}
        frontier = [start]
        found = None
        while frontier and found is None:
            nxt = []
            for node in frontier:
                for child in sorted(graph[node] & members):
                    if child == start:
                        found = node
                        break
                    if child not in prev:
                        prev[child] = node
                        nxt.append(child)
                if found is not None:
                    break
            frontier = nxt
        path = [start]
        node = found
        while node is not None and node != start:
            path.append(node)
            node = prev.get(node)
        cycles.append([start] + path[1:][::-1] + [start])
    return cycles


def test_graph_sees_the_layers():
    graph = import_graph()
    assert f"{NAME}.planning.planner" in graph and f"{NAME}.robot.model" in graph
    assert f"{NAME}.errors" in graph[f"{NAME}.planning.planner"]
    # the lazy codegen/plots are attributes loaded by importlib (PEP 562), not import statements
    assert f"{NAME}.plots" not in graph[NAME]
    assert f"{NAME}.codegen" not in graph[NAME]
    assert f"{NAME}.plots" in graph[f"{NAME}.results.export"]  # a function-local import is an edge


def test_every_kind_of_import_is_an_edge():
    modules = {f"{NAME}.{m}" for m in ("a", "b", "c", "d", "e", "pkg", "pkg.f")}
    source = (
        "from typing import TYPE_CHECKING\n"
        "from . import b\n"
        "if TYPE_CHECKING:\n"
        "    from .c import Thing\n"
        "def f():\n"
        "    from .d import helper\n"
        "class K:\n"
        "    import casadi_interp.pkg.f\n"
        "import numpy\n"
    )  # fmt: skip
    got = module_edges(source, f"{NAME}.a", False, modules)
    assert got == {f"{NAME}.{m}" for m in ("b", "c", "d", "pkg", "pkg.f")}


def test_cycle_finder_finds_a_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert find_cycles(graph) == [["a", "b", "c", "a"]]
    assert find_cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycles():
    cycles = find_cycles(import_graph())
    text = "\n".join(" -> ".join(c) for c in cycles)
    assert not cycles, f"import cycles in {NAME} (every import counts):\n{text}"


def test_folder_graph_finds_a_cycle_between_folders():
    graph = {"p.x.a": {"p.y.b"}, "p.y.c": {"p.x.d"}, "p.x.d": set(), "p.y.b": set(), "p.m": set()}
    folders = folder_graph(graph, {"p.x", "p.y"})
    assert folders == {"p.x": {"p.y"}, "p.y": {"p.x"}, "p.m": set()}
    assert find_cycles(folders) == [["p.x", "p.y", "p.x"]]
    assert find_cycles(graph) == []  # no module cycle: only the folders form one


def test_no_folder_cycles():
    packages = _packages()
    assert {f"{NAME}.robot", f"{NAME}.solvers", f"{NAME}.codegen"} <= packages
    cycles = find_cycles(folder_graph(import_graph(), packages))
    text = "\n".join(" -> ".join(c) for c in cycles)
    assert not cycles, f"import cycles between the folders of {NAME}:\n{text}"


# --- the layers ----------------------------------------------------------------------------

#: The package's layers, lowest first: a folder (or top-level module) imports only from layers
#: below its own, never from one beside it or above (the top-level ``__init__`` gathers the
#: public names and is outside the order). The optional heavy parts (plots, codegen) are
#: imported on use; the edge still counts.
LAYERS: list[tuple[str, ...]] = [
    ("errors", "rotation", "tolerances"),
    ("_util",),
    ("robot",),  # numpy data, loaders, numeric kinematics and dynamics, IK
    ("symbolic",),  # CasADi graphs of FK, Jacobian and inverse dynamics
    ("motion",),  # the integrator chain, its exact polynomial, the trajectory
    ("collision",),
    ("plots", "viewer"),  # drawing a robot, a path, a scene
    ("task",),  # what is asked: targets, goals, the task
    ("nlp",),  # the one NLP: its blocks, layout and bounds
    ("compiled",),
    ("solvers",),  # every engine the NLP is lowered to
    ("check",),  # the independent dense check
    ("results",),
    ("planning",),  # attempts, seeds, duration search, diagnosis, outcome
    ("batch", "problem_file", "codegen"),
    ("cli",),
]


def _layer_of(node: str) -> int | None:
    parts = node.split(".")
    if len(parts) < 2:
        return None  # the top-level package
    for rank, names in enumerate(LAYERS):
        if parts[1] in names:
            return rank
    raise AssertionError(f"{node} is in no layer of LAYERS: add its folder")


def test_folders_import_only_lower_layers():
    folders = folder_graph(import_graph(), _packages())
    wrong = []
    for node, deps in folders.items():
        rank = _layer_of(node)
        if rank is None:
            continue
        for dep in deps:
            dep_rank = _layer_of(dep)
            if dep_rank is not None and dep_rank >= rank:
                wrong.append(f"{node} (layer {rank}) imports {dep} (layer {dep_rank})")
    assert not wrong, "imports against the layer order:\n" + "\n".join(sorted(wrong))


def test_top_level_keeps_only_the_base_modules():
    flat = sorted(p.stem for p in PACKAGE.glob("*.py") if p.stem != "__init__")
    assert flat == ["_util", "errors", "rotation", "tolerances"], flat


# --- module size ------------------------------------------------------------------------------

#: one concept per module, each readable in one sitting
MAX_MODULE_LINES = 300
# Modules still over it (not yet cut): remove an entry when its module is split (the
# test fails on an entry that is no longer over).
OVERSIZED_LEFT: set[str] = set()


def module_lines() -> dict[str, int]:
    """Every package module (relative path) → its number of lines."""
    return {p.relative_to(PACKAGE).as_posix(): len(p.read_text(encoding="utf-8").splitlines())
            for p in sorted(PACKAGE.rglob("*.py"))}  # fmt: skip


def test_no_module_is_over_the_size_limit():
    lines = module_lines()
    assert lines["nlp/problem.py"] > 100  # the counter sees the tree
    over = {m: n for m, n in lines.items() if n > MAX_MODULE_LINES}
    new = {m: n for m, n in over.items() if m not in OVERSIZED_LEFT}
    assert not new, f"modules over {MAX_MODULE_LINES} lines (cut them by concept): {new}"
    fixed = sorted(OVERSIZED_LEFT - set(over))
    assert not fixed, f"OVERSIZED_LEFT lists modules no longer over the limit (remove): {fixed}"


# --- function-local imports ----------------------------------------------------------------

#: the optional, heavy parts a function may import on use (matplotlib; templates and compiler)
LAZY_PARTS = (f"{NAME}.plots", f"{NAME}.codegen")
# Other function-local imports of the package still there: keep it empty (import at module
# level; no cycle follows, the test above says so).
LOCAL_IMPORTS_LEFT: set[tuple[str, str]] = set()


def local_imports() -> set[tuple[str, str]]:
    """(module, imported package module) for every import inside a function body."""
    modules = _modules()
    out = set()
    for module, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for fn in ast.walk(tree):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for node in _imports(fn):
                    for target in import_edges(node, module, path.name == "__init__.py",
                                               set(modules)):  # fmt: skip
                        out.add((module, target))
    return out


def test_function_local_imports_only_for_heavy_optional_parts():
    found = local_imports()
    assert (f"{NAME}.results.export", f"{NAME}.plots") in found  # the finder sees them
    heavy = {(m, t) for m, t in found if t.startswith(LAZY_PARTS)}
    assert len(heavy) <= 3, f"more than three lazy imports of heavy parts: {sorted(heavy)}"
    other = sorted(found - heavy - LOCAL_IMPORTS_LEFT)
    assert not other, f"function-local imports of the package (import at module level): {other}"
    gone = sorted(LOCAL_IMPORTS_LEFT - found)
    assert not gone, f"LOCAL_IMPORTS_LEFT lists imports that are gone (remove them): {gone}"


# --- private names ---------------------------------------------------------------------------

# Private names still imported from another module: shrink this, never grow it (make a genuinely
# shared helper public instead).
PRIVATE_IMPORTS_LEFT: set[tuple[str, str, str]] = set()


def private_imports() -> set[tuple[str, str, str]]:
    """(importer, module, name) for every ``from module import _name`` across package modules
    (dunder names and private submodules excepted)."""
    modules = _modules()
    out = set()
    for module, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in _imports(tree):
            if not isinstance(node, ast.ImportFrom):
                continue
            base = _resolve(node, module, path.name == "__init__.py")
            if base.split(".")[0] != NAME or base == module:
                continue
            for alias in node.names:
                private = alias.name.startswith("_") and not alias.name.startswith("__")
                if private and f"{base}.{alias.name}" not in modules:
                    out.add((module, base, alias.name))
    return out


def test_no_private_names_imported_across_modules():
    found = private_imports()
    new = sorted(found - PRIVATE_IMPORTS_LEFT)
    assert not new, f"private names imported from another module (make them public): {new}"
    gone = sorted(PRIVATE_IMPORTS_LEFT - found)
    assert not gone, f"PRIVATE_IMPORTS_LEFT lists imports that are gone (remove them): {gone}"


# --- the wheel ------------------------------------------------------------------------------


def _subpackages() -> list[str]:
    return sorted(_module_name(p.parent / "__init__.py") for p in PACKAGE.rglob("__init__.py"))


def _can_build_without_isolation() -> bool:
    """setuptools ≥ 70.1 has bdist_wheel itself; older ones need the ``wheel`` package."""
    try:
        import setuptools
    except ImportError:
        return False
    major, minor = (int(x) for x in setuptools.__version__.split(".")[:2])
    if (major, minor) >= (70, 1):
        return True
    try:
        import wheel  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel, built from a copy of the source tree (no stale build/ or egg-info in it)."""
    src = tmp_path_factory.mktemp("src") / "casadi_interp"
    skip = shutil.ignore_patterns(
        ".git", "build", "dist", "*.egg-info", "__pycache__", ".*_cache", ".hypothesis", "*.so",
        "*.o", "out", "paper_out",
    )  # fmt: skip
    shutil.copytree(ROOT, src, ignore=skip)
    out = tmp_path_factory.mktemp("wheel")
    env = dict(os.environ, PIP_NO_INPUT="1", PIP_DISABLE_PIP_VERSION_CHECK="1")
    isolation = ["--no-build-isolation"] if _can_build_without_isolation() else []
    proc = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", *isolation, "-w", str(out), str(src)],
        capture_output=True, text=True, env=env, cwd=src.parent, timeout=600,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    wheels = list(out.glob("casadi_interp-*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


def test_wheel_contains_every_subpackage_and_data_file(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for pkg in _subpackages():
        assert pkg.replace(".", "/") + "/__init__.py" in names, pkg
    for module in _modules().values():
        assert module.relative_to(ROOT).as_posix() in names, module
    data = {p.relative_to(ROOT).as_posix() for p in (PACKAGE / "robot" / "data").iterdir()}
    assert {
        "casadi_interp/robot/data/irb120.toml",
        "casadi_interp/robot/data/panda.toml",
        "casadi_interp/robot/data/ur5.urdf",
    } <= data
    assert any("licen" in Path(d).name.lower() for d in data), data
    assert data <= names, data - names
    templates = {
        p.relative_to(ROOT).as_posix() for p in (PACKAGE / "codegen" / "templates").glob("*.in")
    }
    assert templates and templates <= names, templates - names
    viewer = {p.relative_to(ROOT).as_posix() for d in ("assets", "vendor")
              for p in (PACKAGE / "viewer" / d).iterdir()}  # fmt: skip
    assert "casadi_interp/viewer/vendor/three.min.js" in viewer
    assert "casadi_interp/viewer/vendor/LICENSE-three.txt" in viewer
    assert viewer <= names, viewer - names
    assert "casadi_interp/py.typed" in names


def test_wheel_imports_on_its_own(wheel, tmp_path):
    target = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(target)
    site = sysconfig.get_paths()["purelib"]
    platsite = sysconfig.get_paths()["platlib"]
    code = (
        "import importlib, sys\n"
        f"for name in {_subpackages()!r}:\n"
        "    importlib.import_module(name)\n"
        "import casadi_interp as ci\n"
        "print(ci.__file__)\n"
        "print(ci.load_robot('irb120').dof, ci.load_robot('ur5').dof, ci.load_robot('panda').dof)\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    # -S: no site.py, so the editable install's path hook cannot put the source tree back
    env["PYTHONPATH"] = os.pathsep.join([str(target), site, platsite])
    proc = subprocess.run(
        [sys.executable, "-S", "-c", code],
        capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    file_line, dofs = proc.stdout.strip().splitlines()[-2:]
    assert Path(file_line).resolve().is_relative_to(target.resolve()), file_line
    assert dofs.split() == ["6", "6", "7"]


# --- the top-level import -------------------------------------------------------------------


def test_top_level_import_is_light_and_all_names_resolve():
    code = (
        "import sys\n"
        "import casadi_interp as ci\n"
        "heavy = sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib')\n"
        "assert not heavy, heavy\n"
        "assert 'casadi_interp.plots' not in sys.modules\n"
        "for name in ci.__all__:\n"
        "    getattr(ci, name)\n"
        "    exec(f'from casadi_interp import {name}')\n"
        "assert 'casadi_interp.plots' in sys.modules\n"
        "print('ok')\n"
    )
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.strip().endswith("ok")


# --- one test file per module -----------------------------------------------------------------

# Test files named after a module's last part only, older than the flat naming rule.
SHORT_NAMES = {
    "robot/builtins": "test_builtins.py",
    "robot/model": "test_model.py",
    "robot/urdf": "test_urdf.py",
    "codegen/cplan": "test_solvers_cplan.py",
    "symbolic/dynamics": "test_dynamics.py",
    "symbolic/kinematics": "test_kinematics.py",
    "solvers/sqp": "test_sqp.py",
}
# Modules without a file of their own, and why.
NO_TEST_FILE = {
    "cli/__main__": "two lines calling cli.main (test_cli.test_as_a_subprocess runs it)",
}


def module_test_files() -> dict[str, str]:
    """Every package module (``__init__`` excluded) → its test file: ``test_<path with _>.py``,
    e.g. collision/distance → test_collision_distance.py, unless listed in SHORT_NAMES."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.stem == "__init__":
            continue
        key = path.relative_to(PACKAGE).with_suffix("").as_posix()
        out[key] = SHORT_NAMES.get(key, "test_" + key.replace("/", "_").lstrip("_") + ".py")
    return out


def test_every_module_has_its_test_file():
    tests = Path(__file__).resolve().parent
    mapping = module_test_files()
    assert "collision/distance" in mapping and "_util" in mapping  # the map sees the tree
    missing = {m: f for m, f in mapping.items()
               if m not in NO_TEST_FILE and not (tests / f).is_file()}  # fmt: skip
    assert not missing, f"modules without their test file (module: expected file): {missing}"
    stale = (set(SHORT_NAMES) | set(NO_TEST_FILE)) - set(mapping)
    assert not stale, f"exceptions naming modules that no longer exist: {sorted(stale)}"
