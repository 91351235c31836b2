"""House rules that the code itself must keep. The layering (core imports neither app nor
widgets; widgets import neither, apart from core.errors; no import cycles) is checked by
import-linter's contracts in pyproject.toml, run by `make test`."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "core"
FORBIDDEN = ("PySide6", "PyQt5", "PyQt6", "pyqtgraph", "shiboken6")
TREES = ("core", "app", "widgets", "tests", "bench")


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def _sources():
    for tree in TREES:
        yield from (ROOT / tree).rglob("*.py")


def test_core_never_imports_qt():
    offenders = {str(p.relative_to(CORE)): sorted(_imports(p) & set(FORBIDDEN))
                 for p in CORE.rglob("*.py") if _imports(p) & set(FORBIDDEN)}
    assert offenders == {}


def test_the_qt_check_would_catch_an_import(tmp_path):
    f = tmp_path / "bad.py"
    f.write_text("from PySide6 import QtCore\n")
    assert _imports(f) & set(FORBIDDEN) == {"PySide6"}


def test_core_does_not_print_outside_the_cli():
    offenders = []
    for p in CORE.rglob("*.py"):
        if p.parent.name == "cli":
            continue
        tree = ast.parse(p.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                    and node.func.id == "print"):
                offenders.append(f"{p.relative_to(ROOT)}:{node.lineno}")
    assert offenders == []


def test_everything_is_imported_through_the_courtside_namespace():
    # `import core` would work from the repository root and load a second copy of a module
    offenders = [f"{p.relative_to(ROOT)}" for p in _sources()
                 if _imports(p) & {"core", "app", "widgets", "resources"}]
    assert offenders == []


def _private_imports(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (
                node.level or (node.module or "").startswith(("courtside", "tests"))):
            found += [f"{path.name}:{node.lineno} {a.name}" for a in node.names
                      if a.name.startswith("_") and not a.name.startswith("__")]
    return found


def test_no_module_imports_a_private_name_of_another():
    offenders = [hit for p in _sources() for hit in _private_imports(p)]
    assert offenders == []


def test_the_private_name_check_would_catch_one(tmp_path):
    f = tmp_path / "bad.py"
    f.write_text("from .image_view import _cosmetic_pen\n")
    assert _private_imports(f) == ["bad.py:1 _cosmetic_pen"]


def test_core_packages_import_only_those_listed_before_them():
    """The map in core/__init__.py lists the packages bottom-up; keep it true."""
    import re

    import grimp

    import courtside.core

    order = re.findall(r"^- (``\w+``(?:, ``\w+``)*):", courtside.core.__doc__, re.M)
    names = [n for group in order for n in re.findall(r"``(\w+)``", group)]
    on_disk = {p.stem if p.is_file() else p.name for p in CORE.iterdir()
               if (p.suffix == ".py" and p.stem != "__init__") or (p / "__init__.py").is_file()}
    assert set(names) == on_disk
    graph = grimp.build_graph("courtside.core", cache_dir=None)
    upward = [(a, b) for i, a in enumerate(names) for b in names[i + 1:]
              if graph.find_matching_direct_imports(
                  import_expression=f"courtside.core.{a}.** -> courtside.core.{b}.**")
              or graph.direct_import_exists(importer=f"courtside.core.{a}",
                                            imported=f"courtside.core.{b}", as_packages=True)]
    assert upward == []
