"""The package's import graph, walked with ``ast``: no circles, counting the imports inside
functions and those under TYPE_CHECKING; and what a light import leaves out."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import dampath

PACKAGE = Path(dampath.__file__).parent


def _module(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _exists(name: str) -> bool:
    """Whether ``name`` is a module: a package, a .py file or a compiled one (.pyx, .so)."""
    base = PACKAGE.parent.joinpath(*name.split("."))
    return (
        (base / "__init__.py").exists()
        or any(base.parent.glob(f"{base.name}.*py*"))
        or any(base.parent.glob(f"{base.name}.*.so"))
    )


def graph() -> dict[str, set[str]]:
    """dampath's modules and the dampath modules each imports, anywhere in its file: ``from
    dampath.a import b`` is an import of ``dampath.a.b`` where that is a module, else of
    ``dampath.a``."""
    edges: dict[str, set[str]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        name = _module(path)
        found = edges.setdefault(name, set())
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                targets = [
                    f"{node.module}.{a.name}" if _exists(f"{node.module}.{a.name}") else node.module
                    for a in node.names
                ]
            else:
                continue
            found.update(t for t in targets if t.split(".")[0] == "dampath" and t != name)
    return edges


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected component of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        for other in edges.get(node, ()):
            if other not in index:
                visit(other)
                low[node] = min(low[node], low[other])
            elif other in stack:
                low[node] = min(low[node], index[other])
        if low[node] == index[node]:
            component = []
            while True:
                top = stack.pop()
                component.append(top)
                if top == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(edges):
        if node not in index:
            visit(node)
    return found


def test_the_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_the_import_graph_has_no_circles():
    edges = graph()
    assert "dampath.client" in edges and "dampath.protocol" in edges["dampath.client"]
    assert cycles(edges) == []


def test_a_client_and_the_bare_package_load_only_what_they_need():
    """``import dampath.client`` loads no solver, server or scenario; ``import dampath``
    none of the picture, network or viewer libraries."""
    code = (
        "import sys, dampath.client;"
        "print(sorted(m for m in ('dampath.qp', 'dampath.service', 'dampath.scenario',"
        " 'dampath.solver', 'dampath.working_set') if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"
    code = (
        "import sys, dampath;"
        "print(sorted(m for m in ('matplotlib', 'PIL', 'zmq', 'meshcat') if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"
