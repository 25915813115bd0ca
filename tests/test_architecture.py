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
