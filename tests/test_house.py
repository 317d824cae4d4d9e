"""The house rules of the packages: no module in `lfjax/` or `runtime/`'s two packages over 400 lines, no function
over 60, so a newcomer reads each top to bottom; and a script is a thin door (flags, one call, printing) of at most
150 lines."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "lfjax"
SCRIPTS = PACKAGE.parent / "scripts"
PACKAGES = (PACKAGE, PACKAGE.parent / "runtime" / "lfjax_runtime", PACKAGE.parent / "runtime" / "ros2" / "lfjax_ros2")
MAX_MODULE_LINES, MAX_FUNCTION_LINES, MAX_SCRIPT_LINES = 400, 60, 150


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
    assert [m for root in PACKAGES for m in long_modules(root)] == []


def test_no_function_over_60_lines():
    assert [f for root in PACKAGES for f in long_functions(root)] == []


def test_the_checks_see_a_long_module_and_a_long_function(tmp_path):
    body = "\n".join(f"    x{k} = {k}" for k in range(MAX_FUNCTION_LINES))
    (tmp_path / "long.py").write_text("def f():\n" + body + "\n" + "\n" * MAX_MODULE_LINES)
    assert long_functions(tmp_path) == [f"long.py:1 f: {MAX_FUNCTION_LINES + 1} lines"]
    assert long_modules(tmp_path) == [f"long.py: {MAX_FUNCTION_LINES + 1 + MAX_MODULE_LINES} lines"]


def long_scripts(root: Path = SCRIPTS) -> list[str]:
    return [f"{p.name}: {n} lines" for p in sorted(root.glob("*.py"))
            if (n := len(p.read_text().splitlines())) > MAX_SCRIPT_LINES]


def test_scripts_are_thin_doors():
    assert long_scripts() == []


def test_the_script_check_sees_a_long_script(tmp_path):
    (tmp_path / "door.py").write_text("\n" * MAX_SCRIPT_LINES)
    (tmp_path / "hall.py").write_text("\n" * (MAX_SCRIPT_LINES + 1))
    assert long_scripts(tmp_path) == [f"hall.py: {MAX_SCRIPT_LINES + 1} lines"]
