"""Under load: a 500-image calibration session, a 20,000-frame rally, a 100,000-node network.

(a) A session holding 500 calibration images (640x480 renders, a few views copied to 500
    distinct files, with their stored detections) is opened with ``window.sessions.open``
    until the corner review shows its first thumbnails; beside it the same session with 50
    images. Then the thumbnail strip is flung from the first image to the last (one
    quarter of its width per 60 Hz frame) while a 10 ms QTimer measures the longest
    event-loop stall, and the corner review steps through 100 views with the arrow key.
    The naive reference: all 500 thumbnails made on the GUI thread at once.
(b) Tracking (``core.tracking.pipeline.track_frames``) over 2,000 and 20,000 looped frame
    pairs of the demo rally (1280x720), each in a fresh process, so that the peak RSS of
    each (``VmHWM``, a high-water mark) is that run's own. Then two 20,000-frame MJPG
    videos (the demo rally looped) open in the review workspace; the time to open and the
    frame-step latency near the end of the video are measured against a 2,000-frame copy,
    and ``core.review.frames.FrameReader`` reads 4,000 frames in order plus 200 random
    jumps while its resident memory is watched.
(c) A 100,000-node DV-Hop network (3.2 km square, R = 25 m, about 975,000 links) is run in
    the beacon workspace (on the worker) and drawn by ``widgets.network_view.NetworkView``,
    decimated to its node and link budgets with a note saying so; the longest event-loop
    stall from "Run" to the network painted is measured, and the redraw time against the
    full drawing of every node and every error segment (the view with its budgets lifted).

Targets: (a) the longest stall while the strip is flung, 100 ms or less; (b) the step near
the end of the 20,000-frame video, median 30 ms or less, and the tracking's memory growth
no more than 20 MB larger over 20,000 frame pairs than over 2,000 (one frame pair is
5.5 MB); (c) the longest stall from "Run" to the network painted, 100 ms or less. The parts
are in ``support/load_session.py``, ``support/load_tracking.py`` and ``support/load_network.py``.

    .venv/bin/python bench/load_test.py [--only a|b|c]
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
sys.path.insert(0, str(Path(__file__).resolve().parent))
from support.common import Bench
from support.load_network import N_NODES, part_c
from support.load_session import N_IMAGES, part_a
from support.load_tracking import N_FRAMES, part_b, track_child

STALL_MS = 100.0
STEP_MS = 30.0
GROWTH_MB = 20.0


def check_a(bench: Bench, f: dict | None) -> None:
    what = f"longest stall while the strip is flung over {N_IMAGES} thumbnails"
    if f is None:
        bench.skip("fling_stall_ms", what, "<=", STALL_MS, "ms", "--only")
        return
    bench.figure("a", f)
    bench.target("fling_stall_ms", what, f["fling_stall_ms"], "<=", STALL_MS, "ms")


def check_b(bench: Bench, f: dict | None) -> None:
    step = f"review step near the end of the {N_FRAMES:,}-frame video, median"
    growth = (f"tracking's memory growth over {N_FRAMES:,} frame pairs beyond that over "
              "2,000")
    if f is None:
        bench.skip("step_median_ms", step, "<=", STEP_MS, "ms", "--only")
        bench.skip("growth_excess_mb", growth, "<=", GROWTH_MB, "MB", "--only")
        return
    bench.figure("b", f)
    bench.target("step_median_ms", step, f["review"][str(N_FRAMES)]["step_median_ms"], "<=",
                 STEP_MS, "ms")
    g = f["growth_mb"]
    bench.target("growth_excess_mb", growth, g[str(N_FRAMES)] - g["2000"], "<=", GROWTH_MB,
                 "MB")


def check_c(bench: Bench, f: dict | None) -> None:
    what = f"longest stall from Run to the {N_NODES:,}-node network painted"
    if f is None:
        bench.skip("run_stall_ms", what, "<=", STALL_MS, "ms", "--only")
        return
    bench.figure("c", f)
    bench.target("run_stall_ms", what, f["run_stall_ms"], "<=", STALL_MS, "ms")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", choices=("a", "b", "c"))
    ap.add_argument("--track-child", type=int, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.track_child:
        track_child(a.track_child)
        return 0
    from PySide6.QtWidgets import QApplication

    bench = Bench(__file__, a)
    data = tempfile.mkdtemp(prefix="courtside-load-")
    os.environ.setdefault("COURTSIDE_DATA_DIR", data)   # autosaves stay out of the user's
    app = QApplication.instance() or QApplication([])
    t0 = time.perf_counter()
    try:
        for name, part, check in (("a", part_a, check_a), ("b", part_b, check_b),
                                  ("c", part_c, check_c)):
            check(bench, part(app) if a.only in (None, name) else None)
    finally:
        shutil.rmtree(data, ignore_errors=True)
    print(f"(whole bench: {time.perf_counter() - t0:.0f} s)")
    return bench.finish()


if __name__ == "__main__":
    sys.exit(main())
