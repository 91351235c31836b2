"""Time from launch to the first painted main window (target: 2 s or less).

Starts a fresh Python process that imports the application, builds the main window without
the demo data, shows it and stops at its first paint, then reports the wall time from
process start. Beside it, the same for a bare QMainWindow, as the reference: what Qt itself
costs on this machine.

    .venv/bin/python bench/gui_startup.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from support.common import Bench

CHILD = r"""
import sys, time
t0 = float(sys.argv[1])
from PySide6.QtCore import QEvent, QObject, QTimer
from PySide6.QtWidgets import QApplication, QMainWindow
app = QApplication([])
if sys.argv[2] == "courtside":
    from courtside.app.main import build_window
    w = build_window(None, demo=False)
else:
    w = QMainWindow()
    w.resize(1280, 820)

class Painted(QObject):
    def eventFilter(self, obj, ev):
        if ev.type() == QEvent.Type.Paint:
            print(f"{time.time() - t0:.4f}", flush=True)
            QTimer.singleShot(0, app.quit)
        return False

f = Painted()
w.installEventFilter(f)
w.show()
QTimer.singleShot(10000, app.quit)
app.exec()
"""


def launch(kind: str) -> float:
    env = dict(os.environ, QT_QPA_PLATFORM=os.environ.get("QT_QPA_PLATFORM", "offscreen"))
    t0 = time.time()
    out = subprocess.run([sys.executable, "-c", CHILD, str(t0), kind], capture_output=True,
                         text=True, env=env, timeout=60, check=True)
    return float(out.stdout.strip().splitlines()[0])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    bench = Bench(__file__, a)
    ours = sorted(launch("courtside") for _ in range(a.repeat))
    bare = sorted(launch("bare") for _ in range(a.repeat))
    med_o, med_b = ours[len(ours) // 2], bare[len(bare) // 2]
    print(f"launch to first paint, median of {a.repeat} (platform "
          f"{os.environ.get('QT_QPA_PLATFORM', 'offscreen')})")
    print(f"  courtside main window   {med_o:6.2f} s   (target <= 2 s)")
    print(f"  bare QMainWindow        {med_b:6.2f} s")
    print(f"  ratio                   {med_o / med_b:6.2f} x")
    bench.figure("courtside_s", ours)
    bench.figure("bare_s", bare)
    bench.target("launch_s", "launch to the first painted main window (median)", med_o, "<=",
                 2.0, "s")
    return bench.finish()


if __name__ == "__main__":
    sys.exit(main())
