"""What the GUI tests share: screenshots checked to be non-blank, and OpenGL views run in
a child process on the Xvfb display of pytest-xvfb."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from PySide6.QtGui import QImage

ROOT = Path(__file__).resolve().parents[2]
SCREENSHOTS = ROOT / "bench-out" / "screenshots"


def shoot(widget, folder: Path, name: str) -> QImage:
    """Save ``widget`` as ``folder/name.png`` and fail when the picture is blank."""
    folder.mkdir(parents=True, exist_ok=True)
    pix = widget.grab()
    pix.save(str(folder / f"{name}.png"))
    img = pix.toImage()
    colours = {img.pixel(x, y) for x in range(0, img.width(), 7) for y in range(0, img.height(), 7)}
    assert len(colours) > 10, f"screenshot {name} is blank"
    return img


def run_gl_child(xvfb, script: str, *args: str) -> dict:
    """Run ``script`` (Python source that prints a JSON report as its last line) with the
    xcb platform on pytest-xvfb's display, and return the report. Skips when Xvfb is
    missing, since the offscreen platform has no OpenGL."""
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb is not installed (apt-get install xvfb): cannot test the 3D view")
    if xvfb is None or xvfb.display is None:
        pytest.skip("pytest-xvfb did not start Xvfb (--no-xvfb given?): cannot test the 3D view")
    env = {**os.environ, "QT_QPA_PLATFORM": "xcb", "DISPLAY": f":{xvfb.display}",
           "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    run = subprocess.run([sys.executable, "-c", script, *map(str, args)], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-3000:]
    report = json.loads(run.stdout.strip().splitlines()[-1])
    assert report == {"platform": "xcb", "is_3d": True, "saved": True}, run.stderr[-3000:]
    return report
