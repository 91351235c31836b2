"""The longest event-loop stall while 25 views calibrate on the worker (target 100 ms).

A QTimer ticks every 10 ms on the GUI thread while the Calibrate step runs both methods on
25 rendered views; the longest gap between ticks is the stall a user would feel. Beside it,
the same calibration run on the GUI thread itself, the naive way, as the reference.

    .venv/bin/python bench/gui_responsiveness.py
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
    a = argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()
    bench = Bench(__file__, a)
    import numpy as np
    from PySide6.QtCore import QSettings, QTimer
    from PySide6.QtWidgets import QApplication

    from courtside.app.calibration.view_model import run_calibration
    from courtside.app.calibration.workspace import CalibrationWorkspace
    from courtside.app.main_window import MainWindow
    from courtside.core.board.spec import BoardSpec
    from courtside.core.synth import default_paper_camera, render_capture, write_capture

    app = QApplication.instance() or QApplication([])
    board = BoardSpec(9, 6, 0.03)
    with tempfile.TemporaryDirectory() as tmp:
        write_capture(render_capture(default_paper_camera(), board, 25, seed=4), tmp)
        settings = QSettings(os.path.join(tmp, "s.ini"), QSettings.Format.IniFormat)
        w = MainWindow(settings)
        cal = CalibrationWorkspace(w)
        w.add_workspace("Calibration", cal)
        w.show()
        cal.capture_page.add_folder_path(tmp)
        while w.busy:
            app.processEvents()
        for c in cal.model.cameras:
            for i in range(len(c)):
                c.image(i)  # load the images now; the stall measured is the calibration's
        ticks: list[float] = []
        timer = QTimer()
        timer.setInterval(10)
        timer.timeout.connect(lambda: ticks.append(time.perf_counter()))
        timer.start()
        t0 = time.perf_counter()
        cal.calibrate_page.start()
        while w.busy:
            app.processEvents()
            time.sleep(0.001)
        worker_s = time.perf_counter() - t0
        timer.stop()
        gaps = np.diff(ticks)
        t0 = time.perf_counter()
        run_calibration(cal.model.board, cal.model.cameras)  # on the GUI thread
        naive = time.perf_counter() - t0
    print("event-loop stall while 25 views calibrate (default + refined + split halves)")
    print(f"  on the worker: longest stall {1000 * gaps.max():6.1f} ms, 99th percentile "
          f"{1000 * np.percentile(gaps, 99):5.1f} ms over {len(gaps)} ticks in "
          f"{worker_s:.1f} s   (target <= 100 ms)")
    print(f"  on the GUI thread (naive): the loop stalls for the whole {1000 * naive:.0f} ms")
    print(f"  ratio naive / worker stall: {naive / gaps.max():.0f} x")
    bench.figure("stall_p99_ms", 1000 * float(np.percentile(gaps, 99)))
    bench.figure("worker_s", worker_s)
    bench.figure("naive_stall_ms", 1000 * naive)
    bench.target("stall_ms", "longest event-loop stall while 25 views calibrate on the worker",
                 1000 * float(gaps.max()), "<=", 100.0, "ms")
    return bench.finish()


if __name__ == "__main__":
    sys.exit(main())
