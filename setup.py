"""Maps the top-level folders onto the one ``courtside`` import namespace.

``core/``, ``app/``, ``widgets/`` and ``resources/`` stay at the top of the repository and
install as ``courtside.core``, ``courtside.app``, ``courtside.widgets`` and
``courtside.resources``; nothing else is installed at the top level. Everything else about
the project is in ``pyproject.toml``.
"""

from setuptools import find_packages, setup

FOLDERS = ("core", "app", "widgets", "resources")
PACKAGES = {f"courtside.{name}": name.replace(".", "/")
            for folder in FOLDERS for name in find_packages(include=[folder, f"{folder}.*"])}

setup(packages=sorted(PACKAGES), package_dir=PACKAGES)
