"""The layers of docs/design.md, from the source: no import cycle between treadsim's modules,
and the physics, geometry and solver layers never import the app or the decisions
(effects, problem), physics never geometry or solvers, geometry never solvers.

Every ``import`` and ``from ... import`` counts, at module level or inside a function (a lazy
import still ties the modules together); relative imports are resolved against the module's
package, and the package folders come from pyproject.toml's ``package-dir``.
"""

import ast
import tomllib
from pathlib import Path

from conftest import ROOT

APP = ("treadsim.run", "treadsim.study", "treadsim.cli", "treadsim.plan",
       "treadsim.convergence", "treadsim.outputs")
"""The app: commands, drivers and their outputs."""

TOP = ("treadsim.effects", "treadsim.problem")
"""The decisions: they read every layer below, none of those reads them."""

LOWER = {"treadsim.physics": TOP + ("treadsim.geometry", "treadsim.solvers"),
         "treadsim.geometry": TOP + ("treadsim.solvers",),
         "treadsim.solvers": TOP}
"""Each lower layer, and the layers above it (besides the app) that it must not import."""

LAYERS = (
    ("base", ("treadsim", "treadsim.scene", "treadsim.units", "treadsim.errors", "treadsim.fem",
              "treadsim.interrupt")),
    ("physics", ("treadsim.physics",)),
    ("geometry", ("treadsim.geometry",)),
    ("solvers", ("treadsim.solvers",)),
    ("decisions", TOP),
    ("outputs", ("treadsim.outputs",)),
    ("app", ("treadsim.__main__", "treadsim.checkpoint") + tuple(a for a in APP
                                                                if a != "treadsim.outputs")),
)
"""docs/design.md s. 5, lowest first: a module imports its own layer and the ones below."""

ALLOWED_CYCLE_EDGES: dict = {}
"""(importer, imported) -> why a lazy import that closes a cycle must stay. Empty: none may."""


def _modules() -> dict:
    """Module name -> source file, for every module of the installed treadsim packages."""
    setup = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    dirs = setup.get("package-dir", {})
    modules = {}
    for package in setup["packages"]:
        folder = ROOT / dirs.get(package, package.replace(".", "/"))
        for path in folder.glob("*.py"):
            name = package if path.stem == "__init__" else f"{package}.{path.stem}"
            modules[name] = path
    return modules


def _within(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


def _imports(name: str, path: Path, modules: dict) -> set:
    """The treadsim modules that ``name`` imports anywhere in its source."""
    package = name if path.stem == "__init__" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                anchor = ".".join(parts[:len(parts) - node.level + 1])
                base = f"{anchor}.{base}" if base else anchor
            # ``from package import module`` imports the module; else the names live in base
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base
                       for alias in node.names]
        else:
            continue
        for target in targets:
            while target and target not in modules:  # ``import a.b.c`` of a module a.b
                target = target.rpartition(".")[0]
            if target and target != name:
                found.add(target)
    return found


def _graph() -> dict:
    modules = _modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def _cycles(graph: dict) -> list:
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_import_parser_sees_lazy_and_relative_imports():
    graph = _graph()
    # study.py imports outputs.report inside run_study, relatively
    assert "treadsim.outputs.report" in graph["treadsim.study"]
    # geometry/sizing.py: ``from .kinds import kind_of`` in the package treadsim.geometry
    assert "treadsim.geometry.kinds" in graph["treadsim.geometry.sizing"]
    # solvers/homogenize.py: absolute ``from treadsim.geometry.kinds import ...``
    assert "treadsim.geometry.kinds" in graph["treadsim.solvers.homogenize"]
    assert "treadsim.problem" in graph["treadsim.plan"]


def test_no_import_cycle_between_treadsim_modules():
    graph = _graph()
    for edge in ALLOWED_CYCLE_EDGES:
        graph[edge[0]].discard(edge[1])
    assert _cycles(graph) == []


def test_physics_geometry_and_solvers_never_import_the_app_or_a_layer_above():
    wrong = []
    for name, imported in sorted(_graph().items()):
        for layer, above in LOWER.items():
            if _within(name, layer):
                wrong += [f"{name} -> {t}" for t in sorted(imported)
                          if any(_within(t, x) for x in APP + above)]
    assert wrong == []


def test_no_test_file_imports_another_test_file():
    """Shared fixtures live in conftest.py or a helpers module (``*_cases.py`` and the test
    oracles): a test file, a script a test writes, or a benchmark never imports a ``test_*``
    module."""
    import re

    pattern = re.compile(r"^\s*(?:from|import)\s+test_\w+", re.MULTILINE)
    files = sorted((ROOT / "tests").glob("*.py")) + sorted((ROOT / "benchmarks").glob("*.py"))
    offenders = [p.name for p in files if pattern.search(p.read_text())]
    assert offenders == []


PACKAGES = ("treadsim.physics", "treadsim.geometry", "treadsim.solvers", "treadsim.outputs")
"""The layers that are packages: they hold every module inside them; others name modules."""


def _layer(name: str) -> int | None:
    """The index in ``LAYERS`` of the layer that holds ``name`` (None: unplaced)."""
    for i, (_, members) in enumerate(LAYERS):
        if any(name == m or (m in PACKAGES and _within(name, m)) for m in members):
            return i
    return None


def test_every_module_has_a_layer_and_imports_only_its_own_or_lower_ones():
    """Every module is placed (a new module must be named in ``LAYERS``, except inside a
    layer's package), and no module imports a higher layer: the base nothing above it,
    the decisions (effects, problem) no output or command, the outputs no command."""
    graph = _graph()
    unplaced = [name for name in sorted(graph) if _layer(name) is None]
    assert unplaced == []
    upward = [f"{name} ({LAYERS[_layer(name)][0]}) -> {t} ({LAYERS[_layer(t)][0]})"
              for name, imported in sorted(graph.items()) for t in sorted(imported)
              if _layer(t) > _layer(name)]
    assert upward == []


def test_the_layer_check_sees_an_upward_import():
    graph = _graph()
    assert _layer("treadsim.problem") > _layer("treadsim.solvers.rigid")
    assert _layer("treadsim.outputs.run_output") < _layer("treadsim.run")
    assert "treadsim.physics.closures" in graph["treadsim.outputs.run_output"]
    assert _layer("treadsim.treadsim_new_module") is None  # a new top-level module: unplaced
