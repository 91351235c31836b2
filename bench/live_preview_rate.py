"""The live preview's frame rate with detection, on a 640x480 video source (target 15 fps).

A video of a moving board is rendered, then played through the Capture step's live preview
(frames pulled at 30 Hz, the board detected on a worker, frames dropped while a detection is
running). Reported: frames shown and detections completed per second. Beside it, the rate of
the full detector (findChessboardCornersSB, what a naive preview would run on every frame).

    .venv/bin/python bench/live_preview_rate.py [--seconds 6]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from support.common import Bench

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=6.0)
    a = ap.parse_args()
    bench = Bench(__file__, a)
    import cv2
    import numpy as np
    from PySide6.QtCore import QSettings
    from PySide6.QtWidgets import QApplication

    from courtside.app.calibration.workspace import CalibrationWorkspace
    from courtside.app.main_window import MainWindow
    from courtside.core.board.detection import detect_corners
    from courtside.core.board.spec import BoardSpec
    from courtside.core.capture.sources import VideoFileSource
    from courtside.core.geometry.rotations import rotation_from_rvec
    from courtside.core.synth import default_paper_camera, render_checkerboard

    board = BoardSpec(9, 6, 0.03)
    cam = default_paper_camera()
    app = QApplication.instance() or QApplication([])
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "board.avi")
        vw = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"MJPG"), 30, (640, 480))
        frames = []
        for k in range(60):
            s = k / 60
            R = rotation_from_rvec([0.3 * np.sin(2 * np.pi * s), 0.3 * np.cos(2 * np.pi * s), 0])
            t = np.array([-0.12 + 0.04 * np.sin(2 * np.pi * s), -0.07, 0.55]) - R @ np.zeros(3)
            img = render_checkerboard(cam, board, R, t, rng=k, supersample=2).image
            frames.append(img)
            vw.write(cv2.cvtColor(img, cv2.COLOR_GRAY2BGR))
        vw.release()

        class Looping:
            """Replays the video file endlessly, as a camera would keep delivering."""

            def __init__(self):
                self.src = VideoFileSource(path)

            def read(self):
                img = self.src.read()
                if img is None:
                    self.src.close()
                    self.src = VideoFileSource(path)
                    img = self.src.read()
                return img

            def close(self):
                self.src.close()

        w = MainWindow(QSettings(os.path.join(tmp, "s.ini"), QSettings.Format.IniFormat))
        cal = CalibrationWorkspace(w)
        w.add_workspace("Calibration", cal)
        w.show()
        page = cal.capture_page
        page.auto.setChecked(False)
        live = page.start_live(Looping())
        t_end = time.monotonic() + a.seconds
        while time.monotonic() < t_end:
            app.processEvents()
            time.sleep(0.002)
        shown, detected = live.rates()
        dropped = live.frames_dropped
        live.stop("benchmark over")
        t0 = time.perf_counter()
        n = 0
        for img in frames[:20]:
            detect_corners(img, board, detector="sb")
            n += 1
        full_rate = n / (time.perf_counter() - t0)
    print("live preview on a 640x480 video source")
    print(f"  frames shown          {shown:6.1f} fps")
    print(f"  detections completed  {detected:6.1f} fps   (target >= 15 fps), "
          f"{dropped} frames dropped while detecting")
    print(f"  full SB detector      {full_rate:6.1f} fps   (a naive preview's rate)")
    print(f"  ratio                 {detected / full_rate:6.1f} x")
    bench.figure("shown_fps", shown)
    bench.figure("dropped", dropped)
    bench.figure("full_sb_fps", full_rate)
    bench.target("detections_fps", "live preview detections completed per second", detected,
                 ">=", 15.0, "fps")
    return bench.finish()


if __name__ == "__main__":
    sys.exit(main())
