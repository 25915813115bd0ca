"""The package's shape, read from its source with ``ast``: no import cycles (imports inside functions count: a
deferred import hides a dependency, it does not remove it), and function-level imports only of optional
dependencies."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "collocate"
#: third-party modules that may be imported inside a function: optional at run time
DEFERRED_ALLOWED = {"ezc3d", "distributed"}  # optional dependencies (extras)


def _modules(root: Path) -> dict[str, Path]:
    out = {}
    for path in root.rglob("*.py"):
        rel = path.relative_to(root.parent).with_suffix("")
        out[".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts)] = path
    return out


def _imported(module: str, path: Path, known) -> set[str]:
    """Modules of the package that ``module`` imports anywhere in its source (function bodies included)."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                parts = parts[:len(parts) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            names = [base] + [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        found.update(n for n in names if n in known)
    # a module's own package __init__ runs before it: not an edge
    return {n for n in found if n != module and not module.startswith(n + ".")}


def import_graph(root: Path) -> dict[str, set[str]]:
    modules = _modules(root)
    return {name: _imported(name, path, modules) for name, path in modules.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every elementary cycle found by a depth-first search (one per back edge)."""
    found, state, stack = [], {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for dep in sorted(graph[node]):
            if state.get(dep) == "open":
                found.append(stack[stack.index(dep):] + [dep])
            elif dep not in state:
                visit(dep)
        stack.pop()
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node)
    return found


def test_the_package_has_no_import_cycle():
    graph = import_graph(PACKAGE)
    assert len(graph) > 40 and graph["collocate.formulations.collocation"]  # the walk saw the package
    assert cycles(graph) == []


def test_a_cycle_through_a_function_level_import_is_found(tmp_path):
    """The checker itself: a cycle that only a deferred import closes, and a relative one, are reported."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from .sub import b\n")
    (pkg / "sub" / "b.py").write_text("def f():\n    from ..a import g\n")
    (pkg / "c.py").write_text("import pkg.d\n")
    (pkg / "d.py").write_text("from pkg import c\n")
    found = {tuple(c) for c in cycles(import_graph(pkg))}
    assert ("pkg.a", "pkg.sub.b", "pkg.a") in found
    assert ("pkg.c", "pkg.d", "pkg.c") in found


@pytest.mark.parametrize("path", sorted(PACKAGE.rglob("*.py")), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_function_level_imports_are_only_of_optional_dependencies(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    deferred = []
    for top in tree.body:
        for node in ast.walk(top):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for inner in ast.walk(node):
                    if isinstance(inner, ast.Import):
                        deferred += [a.name.split(".")[0] for a in inner.names]
                    elif isinstance(inner, ast.ImportFrom):
                        deferred.append("." if inner.level else (inner.module or "").split(".")[0])
    assert set(deferred) <= DEFERRED_ALLOWED, f"deferred imports of {sorted(set(deferred) - DEFERRED_ALLOWED)}"


#: the layers, lowest first (docs/architecture.md): a package may import only packages of its own rank or below.
#: Foundation: the top-level helpers, the data, the model, the OpenSim importer and what is computed from a trial
#: or a motion (gait); then the problem description, the formulations, the presentation, the orchestration.
LAYERS = [
    ("foundation", {"(root)", "conventions", "errors"}),
    ("foundation", {"data", "model"}),
    ("foundation", {"osim"}),
    ("foundation", {"gait"}),
    ("problem", {"problem"}),
    ("formulations", {"formulations"}),
    ("reports", {"reports"}),
    ("orchestration", {"api", "study", "calibration", "compare", "demo", "commands", "cli", "__main__"}),
]
RANK = {package: rank for rank, (_, packages) in enumerate(LAYERS) for package in packages}


def top_package(module: str) -> str:
    """``collocate.gait.cues`` -> ``gait``; the root package itself -> ``(root)``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "(root)"


def package_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """The module graph folded onto the top-level packages (self-edges dropped)."""
    out: dict[str, set[str]] = {}
    for module, deps in graph.items():
        out.setdefault(top_package(module), set())
        for dep in deps:
            if top_package(dep) != top_package(module):
                out[top_package(module)].add(top_package(dep))
    return out


def layer_violations(graph: dict[str, set[str]]) -> list[str]:
    """Every module-level import into a higher layer, and every top-level package no layer names."""
    found = [f"{package}: in no layer (add it to LAYERS)" for package in package_graph(graph) if package not in RANK]
    for module, deps in sorted(graph.items()):
        for dep in sorted(deps):
            low, high = top_package(module), top_package(dep)
            if low in RANK and high in RANK and RANK[high] > RANK[low]:
                found.append(f"{module} imports {dep}: {LAYERS[RANK[high]][0]} ({high}) is above "
                             f"{LAYERS[RANK[low]][0]} ({low})")
    return found


def test_imports_go_only_down_the_layers():
    graph = import_graph(PACKAGE)
    assert {"gait", "reports", "problem", "formulations"} <= set(package_graph(graph))
    assert layer_violations(graph) == []


def test_the_packages_have_no_import_cycle():
    assert cycles(package_graph(import_graph(PACKAGE))) == []


def test_an_upward_import_added_to_the_package_is_caught(tmp_path):
    """The checker itself, on a copy of the real package: one deferred import of the report into the mechanics
    (foundation -> reports), one of a formulation into the problem layer; both reported, and the package cycle."""
    import shutil

    copy = tmp_path / "collocate"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__", "*.xml", "*.npz"))
    with (copy / "gait" / "mechanics.py").open("a") as f:
        f.write("\n\ndef _upward():\n    from ..reports import report\n")
    with (copy / "problem" / "goals.py").open("a") as f:
        f.write("\nfrom collocate.formulations import schemes\n")
    graph = import_graph(copy)
    found = layer_violations(graph)
    assert any(v.startswith("collocate.gait.mechanics imports collocate.reports") for v in found), found
    assert any(v.startswith("collocate.problem.goals imports collocate.formulations") for v in found), found
    assert {v.split(' imports ')[0] for v in found} == {"collocate.gait.mechanics", "collocate.problem.goals"}
    assert cycles(package_graph(graph))  # gait -> reports -> gait, problem -> formulations -> problem
