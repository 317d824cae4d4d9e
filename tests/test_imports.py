"""No import knots: the import graph of `lfjax/` and of `runtime/`'s two packages has no cycle, read with `ast`.

Every import counts, at the top of a module or deferred inside a function (a deferred import that unties a cycle
is still a knot); an import under `if TYPE_CHECKING:` runs no code and does not. `from pkg import sub` needs the
module `pkg.sub`; `from pkg import name` needs `pkg` itself (its `__init__`)."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TREES = {"lfjax": ROOT, "lfjax_runtime": ROOT / "runtime", "lfjax_ros2": ROOT / "runtime" / "ros2"}


def module_files(package: str, root: Path) -> dict[str, Path]:
    """Dotted module name → file, for every module of `package` under `root`."""
    out = {}
    for p in sorted((root / package).rglob("*.py")):
        parts = list(p.relative_to(root).with_suffix("").parts)
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = p
    return out


def _type_only(tree: ast.AST) -> set[int]:
    """The ids of the nodes under `if TYPE_CHECKING:`."""
    return {id(n) for node in ast.walk(tree) if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
            for b in node.body for n in ast.walk(b)}


def _imported(node: ast.Import | ast.ImportFrom, module: str, is_package: bool, known: dict) -> list[str]:
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    base = node.module or ""
    if node.level:  # relative: from the module's package, up level − 1 more
        here = module.split(".") if is_package else module.split(".")[:-1]
        base = ".".join(here[:len(here) - node.level + 1] + ([node.module] if node.module else []))
    return [f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names]


def import_graph(files: dict[str, Path]) -> dict[str, set[str]]:
    """Module → the modules of `files` it imports (an import of anything else is left out)."""
    edges: dict[str, set[str]] = {m: set() for m in files}
    for module, path in files.items():
        tree = ast.parse(path.read_text())
        skip = _type_only(tree)
        for node in ast.walk(tree):
            if id(node) in skip or not isinstance(node, (ast.Import, ast.ImportFrom)):
                continue
            for name in _imported(node, module, path.name == "__init__.py", files):
                while name and name not in files:  # `import a.b.c` of a name inside a module: the module
                    name = name.rpartition(".")[0]
                if name and name != module:
                    edges[module].add(name)
    return edges


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected set of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while not comp or comp[-1] != v:
                comp.append(stack.pop())
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle():
    for package, root in TREES.items():
        files = module_files(package, root)
        assert len(files) > 3, package
        assert cycles(import_graph(files)) == [], package


def test_the_check_sees_a_cycle_a_deferred_one_and_not_a_type_only_one(tmp_path):
    pkg = tmp_path / "knot"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from knot import b\n")
    (pkg / "b.py").write_text("def f():\n    from knot.a import g\n")  # deferred: still an edge
    (pkg / "c.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from knot.d import T\n")
    (pkg / "d.py").write_text("from . import c\n")  # relative
    edges = import_graph(module_files("knot", tmp_path))
    assert edges["knot.d"] == {"knot.c"} and edges["knot.c"] == set()
    assert cycles(edges) == [["knot.a", "knot.b"]]
