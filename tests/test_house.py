"""The house rules of the package: no module in `lfjax/` over 400 lines, no function over 60, so a newcomer
reads each top to bottom."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "lfjax"
MAX_MODULE_LINES, MAX_FUNCTION_LINES = 400, 60


def long_modules(root: Path = PACKAGE) -> list[str]:
    return [f"{p.relative_to(root)}: {n} lines" for p in sorted(root.rglob("*.py"))
            if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES]


def long_functions(root: Path = PACKAGE) -> list[str]:
    out = []
    for p in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES:
                    out.append(f"{p.relative_to(root)}:{node.lineno} {node.name}: {n} lines")
    return out


def test_no_module_over_400_lines():
    assert long_modules() == []


def test_no_function_over_60_lines():
    assert long_functions() == []


def test_the_checks_see_a_long_module_and_a_long_function(tmp_path):
    body = "\n".join(f"    x{k} = {k}" for k in range(MAX_FUNCTION_LINES))
    (tmp_path / "long.py").write_text("def f():\n" + body + "\n" + "\n" * MAX_MODULE_LINES)
    assert long_functions(tmp_path) == [f"long.py:1 f: {MAX_FUNCTION_LINES + 1} lines"]
    assert long_modules(tmp_path) == [f"long.py: {MAX_FUNCTION_LINES + 1 + MAX_MODULE_LINES} lines"]
