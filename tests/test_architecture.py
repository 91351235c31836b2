"""House rules that the code itself must keep."""

import ast
from pathlib import Path

CORE = Path(__file__).resolve().parents[1] / "core"
FORBIDDEN = ("PySide6", "PyQt5", "PyQt6", "pyqtgraph", "shiboken6")


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def test_core_never_imports_qt():
    offenders = {str(p.relative_to(CORE)): sorted(_imports(p) & set(FORBIDDEN))
                 for p in CORE.rglob("*.py") if _imports(p) & set(FORBIDDEN)}
    assert offenders == {}


def test_core_does_not_print_outside_the_cli():
    offenders = []
    for p in CORE.rglob("*.py"):
        if p.name == "cli.py":
            continue
        tree = ast.parse(p.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                    and node.func.id == "print"):
                offenders.append(f"{p.name}:{node.lineno}")
    assert offenders == []


def test_the_qt_check_would_catch_an_import(tmp_path):
    f = tmp_path / "bad.py"
    f.write_text("from PySide6 import QtCore\n")
    assert _imports(f) & set(FORBIDDEN) == {"PySide6"}
