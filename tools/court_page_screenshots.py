"""Screenshots of the Court page for docs/technician.md, made as a technician would make them.

On the rendered installation of seed 2 (a camera high behind the centre of the near
baseline, one beside the left sideline, 1280x720): each camera is calibrated by
``courtside calibrate`` from 40 rendered checkerboard views (the capture the guide asks of a
court camera: the board filling 50-90 % of the width, tilted up to 60 degrees), its court
image opened on the Court page, 4 keypoints clicked 3 px off, and the camera refined on the
lines; the sideline camera is also found without clicks in a fresh window. Writes
``court-page-before.png``, ``court-page-after.png``, ``court-page-found.png`` and
``court-page-top-view.png``.

    QT_QPA_PLATFORM=offscreen .venv/bin/python tools/court_page_screenshots.py \\
        [--out docs/screenshots] [--size 1760x960]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("COURTSIDE_DATA_DIR", tempfile.mkdtemp(prefix="court-shots-"))

import cv2
import numpy as np
from PySide6.QtCore import QEvent, QPoint, QPointF, Qt
from PySide6.QtGui import QMouseEvent
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication, QSplitter

from courtside.app.calibration.steps import STEPS
from courtside.core.cli.main import main as courtside
from courtside.core.synth.installation import (
    CALIBRATION_BOARD,
    COURT_CAPTURE_POSES,
    COURT_CAPTURE_VIEWS,
    clicked_points,
    random_installation,
    render_calibration_views,
    render_installation_images,
    write_calibration_views,
)

ROOT = Path(__file__).resolve().parents[1]
SEED = 2
CLICK_SEED = 5
RIGHT_PANE_PX = 480


def make_data(folder: Path) -> dict[str, dict[str, tuple[float, float]]]:
    """Court images, camera files and 4 clicks per camera, named by the cameras' spots."""
    inst = random_installation(np.random.default_rng(SEED))
    images = render_installation_images(inst)
    views = write_calibration_views(
        render_calibration_views(inst, n_views=COURT_CAPTURE_VIEWS,
                                 pose_options=COURT_CAPTURE_POSES),
        folder / "views")
    clicks = {}
    for c in inst.cameras:
        name = c.placement
        cv2.imwrite(str(folder / f"{name}.png"), images[c.name].image)
        code = courtside(["calibrate", str(views[c.name][0].parent), "--board",
                          f"{CALIBRATION_BOARD.cols}x{CALIBRATION_BOARD.rows}", "--square",
                          str(CALIBRATION_BOARD.square_m), "--out", str(folder / f"{name}.json")])
        if code:
            raise SystemExit(f"calibrating {name} failed")
        clicks[name] = clicked_points(images[c.name], np.random.default_rng(CLICK_SEED), 4, 3.0)
    return clicks


class Session:
    """The desktop application in one process, driven by events."""

    def __init__(self, size: tuple[int, int], data: Path, out: Path) -> None:
        self.app = QApplication.instance() or QApplication([])
        self.size, self.data, self.out = size, data, out

    def settle(self, ms: int = 200) -> None:
        end = time.monotonic() + ms / 1000
        while time.monotonic() < end:
            self.app.processEvents()
            time.sleep(0.01)

    def window(self):
        from courtside.app.main import build_window

        w = build_window(demo=False)
        w.errors = []
        w.show_error = lambda title, msg: w.errors.append((title, msg))
        w.ask_recover = lambda rec: False
        w.resize(*self.size)
        w.show()
        w.calibration.go(next(i for i, step in enumerate(STEPS) if step.endswith("Court")))
        self.settle()
        split = w.calibration.court_page.view.findChild(QSplitter, "courtSplitter")
        total = sum(split.sizes())
        split.setSizes([total - RIGHT_PANE_PX, RIGHT_PANE_PX])
        self.settle()
        return w

    def idle(self, w, timeout_s: float = 300.0) -> None:
        self.settle(50)
        end = time.monotonic() + timeout_s
        while w.busy:
            if time.monotonic() > end:
                raise RuntimeError("the window is still busy")
            self.app.processEvents()
            time.sleep(0.02)
        self.settle()
        if w.errors:
            raise RuntimeError(w.errors)

    def add(self, w, name: str):
        page = w.calibration.court_page
        page.add_camera_file(str(self.data / f"{name}.json"))
        page.open_court_image(str(self.data / f"{name}.png"))
        self.idle(w)
        return page

    def click(self, page, points: dict[str, tuple[float, float]]) -> None:
        view = page.picker.view
        for kp, (u, v) in points.items():
            page.picker.set_current(kp)
            QTest.mouseClick(view.viewport(), Qt.MouseButton.LeftButton,
                             Qt.KeyboardModifier.NoModifier, view.mapFromScene(QPointF(u, v)))
            self.settle(50)

    def hover(self, view, pos: QPoint) -> None:
        vp = view.viewport()
        ev = QMouseEvent(QEvent.Type.MouseMove, QPointF(pos), vp.mapToGlobal(QPointF(pos)),
                         Qt.MouseButton.NoButton, Qt.MouseButton.NoButton,
                         Qt.KeyboardModifier.NoModifier)
        QApplication.sendEvent(vp, ev)

    def leave(self, view) -> None:
        QApplication.sendEvent(view.viewport(), QEvent(QEvent.Type.Leave))

    def save(self, widget, name: str) -> None:
        self.settle()
        path = self.out / name
        widget.grab().save(str(path))
        print(f"wrote {path} ({widget.width()}x{widget.height()})", flush=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "screenshots")
    ap.add_argument("--size", default="1760x960", help="window size, WxH (the docs' shots)")
    a = ap.parse_args()
    size = tuple(int(v) for v in a.size.split("x"))
    a.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp)
        clicks = make_data(data)
        s = Session(size, data, a.out)
        w = s.window()
        page = s.add(w, "centre")
        s.click(page, clicks["centre"])
        view = page.picker.view
        u, v = next(iter(clicks["centre"].values()))
        s.hover(view, view.mapFromScene(QPointF(u + 1.5, v - 1.0)))     # the loupe on a click
        s.save(page, "court-page-before.png")
        s.leave(view)
        QTest.mouseClick(page.refine, Qt.MouseButton.LeftButton)
        s.idle(w)
        s.hover(view, QPoint(2, 2))
        s.leave(view)
        s.save(page, "court-page-after.png")
        print(page.message.text())
        page = s.add(w, "sideline")
        s.click(page, clicks["sideline"])
        page.refine_lines()
        s.idle(w)
        page.select_camera("centre")
        s.settle()
        page.view.top.resize(640, 400)
        s.save(page.view.top, "court-page-top-view.png")
        for c in page.court.cameras:
            reg = c.registration
            print(c.name, "at", reg.position_m.round(3).tolist(), "3 sigma mm",
                  (1000 * reg.position_3sigma_m).round(1).tolist(), "rotation 3 sigma deg",
                  round(reg.rotation_3sigma_deg, 4), "edge rms px", round(reg.edge_rms_px, 3))
        w2 = s.window()
        page2 = s.add(w2, "sideline")
        QTest.mouseClick(page2.find, Qt.MouseButton.LeftButton)
        s.idle(w2)
        s.save(page2, "court-page-found.png")
        print(page2.message.text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
