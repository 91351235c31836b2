"""Shared fixtures: the real photographs beside the project, and rendered captures."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
# autosaves and the log of the tests never go to the user's own data folder
os.environ.setdefault("COURTSIDE_DATA_DIR", tempfile.mkdtemp(prefix="courtside-test-data-"))

ROOT = Path(__file__).resolve().parents[1]
REAL = ROOT.parent / "shared" / "data" / "real"


def real_set(name: str) -> Path:
    path = REAL / name
    if not path.is_dir():
        pytest.skip(f"real data set {path} is not present")
    return path


@pytest.fixture(scope="session")
def opencv_left() -> list[Path]:
    return sorted(real_set("opencv-left").glob("*.jpg"))
