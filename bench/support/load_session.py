"""Load benchmark, part (a): a session of 500 calibration images (see ``load_test.py``)."""

from __future__ import annotations

import shutil
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from .load_harness import StallMeter, dispose, new_window, pump
from .memory import rss_mb

N_IMAGES = 500


def make_calibration_session(tmp: Path, app, n: int, src: list[Path], dets) -> Path:
    """A session of ``n`` calibration images (copies of the rendered ``src`` views) with
    their detections, saved by the application itself."""
    from courtside.core.board.spec import BoardSpec

    folder = tmp / f"images{n}"
    folder.mkdir()
    w = new_window()
    cal = w.calibration
    cal.model.set_board(BoardSpec(9, 6, 0.03))
    cam = cal.model.camera("left")
    for k in range(n):
        p = folder / f"view{k:03d}.png"
        shutil.copyfile(src[k % len(src)], p)
        i = cam.add(p.name, None, p)
        cam.detections[i] = replace(dets[k % len(src)], image=p.name)
    cal.model.viewsChanged.emit()
    cal.go(2)                                   # reopen at the corner review
    path = w.sessions.save_as(str(tmp / f"session{n}.json"))
    dispose(app, w)
    assert path is not None
    return path


def open_session(app, path: Path):
    """Open a session in a fresh window; seconds to ``open`` returning, to the first
    thumbnails shown, and the window."""
    w = new_window()
    pump(app, 0.1)
    t0 = time.perf_counter()
    assert w.sessions.open(str(path))
    t_open = time.perf_counter() - t0
    page = w.calibration.review_page
    model = page.strip.model()

    def shown() -> bool:
        first, last = page.strip.visible_range()
        return last >= first and all(r in model._cache for r in range(first, last + 1))

    pump(app, until=lambda: not w.busy and shown(), timeout=60)
    return t_open, time.perf_counter() - t0, w


def part_a(app) -> dict:
    """Part (a), printed; returns its figures."""
    import numpy as np
    from PySide6.QtCore import QSize, Qt
    from PySide6.QtGui import QImage
    from PySide6.QtTest import QTest

    from courtside.core.board.detection import detect_corners
    from courtside.core.board.spec import BoardSpec
    from courtside.core.files.images import read_gray
    from courtside.core.synth import default_paper_camera, render_capture, write_capture

    board = BoardSpec(9, 6, 0.03)
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        t0 = time.perf_counter()
        src = write_capture(render_capture(default_paper_camera(), board, 20, seed=4),
                            tmp / "rendered")
        dets = [detect_corners(read_gray(p), board, name=p.name) for p in src]
        sessions = {n: make_calibration_session(tmp, app, n, src, dets) for n in (50, N_IMAGES)}
        prep = time.perf_counter() - t0
        opened = {}
        for n, path in sessions.items():
            t_open, t_thumbs, w = open_session(app, path)
            cam = w.calibration.model.camera("left")
            decoded = sum(im is not None for im in cam.images)
            opened[n] = (t_open, t_thumbs, decoded, len(cam))
            if n != N_IMAGES:
                dispose(app, w)
        # scrolling the thumbnail strip from the first image to the last
        page = w.calibration.review_page
        strip = page.strip
        bar = strip.horizontalScrollBar()
        step = max(strip.viewport().width() // 4, 1)
        rss0 = rss_mb()
        with StallMeter() as fling:
            t0 = time.perf_counter()
            for v in range(0, bar.maximum() + step, step):
                bar.setValue(min(v, bar.maximum()))
                pump(app, 1 / 60)   # the loop runs (timers tick) between steps
            fling_s = time.perf_counter() - t0
            pump(app, until=lambda: strip.visible_range()[1] in strip.model()._cache,
                 timeout=30)
            settle_s = time.perf_counter() - t0 - fling_s
        rss1 = rss_mb()
        cam = w.calibration.model.camera("left")
        held = sum(im is not None for im in cam.images)
        # the corner review, stepping through 100 views with the arrow key
        page.setFocus()
        strip.set_current(0)
        page.show_view(0)
        pump(app, 0.2)
        steps = []
        with StallMeter() as stepping:
            for _ in range(100):
                t = time.perf_counter()
                QTest.keyClick(page, Qt.Key.Key_Right)
                page.view.repaint()
                strip.viewport().repaint()
                steps.append(1000 * (time.perf_counter() - t))
                pump(app, 1 / 30)   # the loop runs (timers tick) between steps
        assert page.current == 100, page.current
        dispose(app, w)
        # naive: every thumbnail made on the GUI thread when the strip is filled
        files = sorted((tmp / f"images{N_IMAGES}").iterdir())
        t0 = time.perf_counter()
        thumbs = [QImage(str(p)).scaled(QSize(128, 96), Qt.AspectRatioMode.KeepAspectRatio,
                                        Qt.TransformationMode.SmoothTransformation)
                  for p in files]
        naive_s = time.perf_counter() - t0
        assert len(thumbs) == N_IMAGES
    steps_a = np.array(steps)
    o50, o500 = opened[50], opened[N_IMAGES]
    print(f"(a) a session of {N_IMAGES} calibration images (640x480, stored detections; "
          f"inputs made in {prep:.1f} s)")
    for n, (t_open, t_thumbs, decoded, count) in opened.items():
        print(f"  open {n:4d} images: sessions.open {1000 * t_open:7.0f} ms, first thumbnails "
              f"shown at {1000 * t_thumbs:7.0f} ms, images decoded {decoded} of {count}")
    print(f"  ratio 500 / 50 images: open {o500[0] / o50[0]:.1f} x, to thumbnails "
          f"{o500[1] / o50[1]:.1f} x   (10 x the images)")
    print(f"  fling the strip over {N_IMAGES} thumbnails in {fling_s:.1f} s (+{settle_s:.1f} s "
          f"until the last ones are drawn): longest stall {fling.longest_ms():6.1f} ms   "
          "(target <= 100 ms)")
    print(f"    resident memory {rss0:.0f} -> {rss1:.0f} MB; full images held afterwards: "
          f"{held} of {N_IMAGES}")
    print(f"  corner review, 100 arrow-key steps: median {np.median(steps_a):5.1f} ms, max "
          f"{steps_a.max():5.1f} ms per step; longest stall {stepping.longest_ms():6.1f} ms")
    print(f"  naive strip, all {N_IMAGES} thumbnails made on the GUI thread: the loop stalls "
          f"{1000 * naive_s:6.0f} ms   ratio naive / ours {1000 * naive_s / fling.longest_ms():.0f}"
          " x")
    return {"open": {str(n): dict(zip(("open_s", "thumbnails_s", "decoded", "images"), v,
                                      strict=True)) for n, v in opened.items()},
            "fling_s": fling_s, "settle_s": settle_s, "fling_stall_ms": fling.longest_ms(),
            "rss_mb": [rss0, rss1], "images_held": held,
            "review_step_ms": {"median": float(np.median(steps_a)), "max": float(steps_a.max())},
            "review_stall_ms": stepping.longest_ms(), "naive_strip_ms": 1000 * naive_s}


