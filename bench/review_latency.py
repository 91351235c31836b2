"""Review latency: the time to step one frame at 1280x720 with every overlay on (target
30 ms), and the time from opening a session to the first bounce shown.

The demo rally (two 1280x720 frame folders, a rig and a track) is opened in the review
workspace; then frames are stepped forward one at a time, each step painted at once
(``repaint``), as an official stepping with the arrow key sees it. Beside it, in the same
run, the naive player: no read-ahead (each frame decoded when asked for) and every overlay
rebuilt at every step.

    .venv/bin/python bench/review_latency.py [--steps 60]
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
    ap.add_argument("--steps", type=int, default=60)
    a = ap.parse_args()
    bench = Bench(__file__, a)
    import numpy as np
    from PySide6.QtCore import QSettings
    from PySide6.QtWidgets import QApplication

    from courtside.app.main_window import MainWindow
    from courtside.app.review.workspace import ReviewWorkspace
    from courtside.core.demo.review import review_demo

    app = QApplication.instance() or QApplication([])
    t0 = time.perf_counter()
    demo = review_demo()
    demo_s = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        settings = QSettings(os.path.join(tmp, "s.ini"), QSettings.Format.IniFormat)
        w = MainWindow(settings)
        ws = ReviewWorkspace(w)
        w.add_workspace("Review", ws)
        w.resize(1600, 900)
        w.show()
        app.processEvents()
        shown: list[float] = []
        ws.model.bounceSelected.connect(lambda _: shown.append(time.perf_counter()))
        t0 = time.perf_counter()
        ws.open(demo.rig_path, demo.left_dir, demo.right_dir, demo.track_path)
        while not shown:
            app.processEvents()
            time.sleep(0.001)
        ws.bounces.closeup.repaint()
        first_bounce_s = time.perf_counter() - t0
        while w.busy:                       # the candidates of every frame, in the background
            app.processEvents()
            time.sleep(0.001)
        candidates_s = time.perf_counter() - t0
        s, player = ws.model, ws.player
        for box in player.toggles.values():
            box.setChecked(True)
        player.click(0, 640.0, 360.0)   # the epipolar overlay on as well
        start = max(s.frame - a.steps // 2, 0)
        s.set_frame(start)
        app.processEvents()

        def step_times(naive: bool) -> np.ndarray:
            s.set_frame(start)
            app.processEvents()
            time.sleep(0.2)
            out = []
            for _ in range(a.steps):
                if naive:
                    for reader in (s.inputs.left, s.inputs.right):
                        reader.clear_cache()         # nothing read ahead
                t = time.perf_counter()
                if naive:
                    player._on_loaded()              # every overlay rebuilt
                s.step(1)
                for v in player.views:
                    v.viewport().repaint()
                out.append(time.perf_counter() - t)
                if not naive:
                    app.processEvents()
                    time.sleep(1.0 / 60.0)       # an official pressing the arrow key
            return np.array(out) * 1000.0

        ours = step_times(False)
        s._prefetch = lambda frame: None
        naive = step_times(True)
        w.close()
    print(f"review latency at 1280x720, every overlay on, {a.steps} single-frame steps")
    print(f"  step one frame (ours)      median {np.median(ours):6.1f} ms, 95th percentile "
          f"{np.percentile(ours, 95):6.1f} ms, max {ours.max():6.1f} ms   (target 30 ms)")
    print(f"  naive player               median {np.median(naive):6.1f} ms, 95th percentile "
          f"{np.percentile(naive, 95):6.1f} ms   ratio {np.median(naive) / np.median(ours):.1f}"
          " x")
    print(f"  open the session -> first bounce shown: {first_bounce_s:.2f} s; candidates of "
          f"every frame in the background by {candidates_s:.1f} s (demo data ready in "
          f"{demo_s:.1f} s)")
    bench.figure("step_ms", {"median": float(np.median(ours)),
                             "p95": float(np.percentile(ours, 95)), "max": float(ours.max())})
    bench.figure("naive_step_ms", {"median": float(np.median(naive)),
                                   "p95": float(np.percentile(naive, 95))})
    bench.figure("first_bounce_s", first_bounce_s)
    bench.figure("candidates_s", candidates_s)
    bench.target("step_median_ms", "one-frame step at 1280x720 with every overlay on, median",
                 float(np.median(ours)), "<=", 30.0, "ms")
    return bench.finish()


if __name__ == "__main__":
    sys.exit(main())
