"""The wheel installs one top-level package, ``courtside``, with its resources; the old
top-level names are not importable outside the repository."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RESOURCES = ("courtside.svg", "courtside.qss", "courtside.desktop", "demo.json",
             "palette.json")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> zipfile.ZipFile:
    """The wheel of the project's own files, as a clean checkout holds them (no build/)."""
    out = tmp_path_factory.mktemp("wheel")
    tree = tmp_path_factory.mktemp("tree")
    for name in ("pyproject.toml", "setup.py", "README.md"):
        shutil.copy2(ROOT / name, tree / name)
    for folder in ("core", "app", "widgets", "resources"):
        shutil.copytree(ROOT / folder, tree / folder,
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    # no build isolation: the dev extras carry a recent setuptools, so no download is needed
    run = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps",
                          "--no-build-isolation", str(tree), "-w", str(out)],
                         capture_output=True, text=True, cwd=tree, timeout=300,
                         env={**os.environ, "PIP_NO_INDEX": "1"})
    assert run.returncode == 0, run.stderr[-3000:]
    (path,) = out.glob("courtside-*.whl")
    return zipfile.ZipFile(path)


def test_the_wheel_holds_only_the_courtside_package(wheel):
    tops = {name.split("/")[0] for name in wheel.namelist()}
    assert {t for t in tops if not t.endswith(".dist-info")} == {"courtside"}
    assert len(tops) == 2


def test_the_wheel_holds_every_package_and_resource(wheel):
    names = set(wheel.namelist())
    modules = {n for n in names if n.endswith(".py")}
    sources = {"courtside/" + str(p.relative_to(ROOT)) for folder in
               ("core", "app", "widgets", "resources") for p in (ROOT / folder).rglob("*.py")}
    assert modules == sources
    for package in ("core", "core/calibration", "core/cli", "app", "app/review", "widgets"):
        assert f"courtside/{package}/__init__.py" in names
    for resource in RESOURCES:
        assert f"courtside/resources/{resource}" in names


def test_the_gui_command_is_an_entry_point_of_the_wheel(wheel):
    (entry_points,) = [n for n in wheel.namelist() if n.endswith(".dist-info/entry_points.txt")]
    text = wheel.read(entry_points).decode()
    assert "courtside = courtside.core.cli.main:main" in text
    assert "[courtside.commands]" in text and "courtside.app.cli_command:add_parser" in text


def test_only_the_namespace_imports_outside_the_repository(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}

    def imports(module: str) -> bool:
        return subprocess.run([sys.executable, "-c", f"import {module}"], cwd=tmp_path,
                              env=env, capture_output=True).returncode == 0

    assert imports("courtside.core") and imports("courtside.core.cli.main")
    assert not imports("core") and not imports("app") and not imports("widgets")
