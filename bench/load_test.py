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
    each (``ru_maxrss``, a high-water mark) is that run's own. Then two 20,000-frame MJPG
    videos (the demo rally looped) open in the review workspace; the time to open and the
    frame-step latency near the end of the video are measured against a 2,000-frame copy,
    and ``core.review.frames.FrameReader`` reads 4,000 frames in order plus 200 random
    jumps while its resident memory is watched.
(c) A 100,000-node DV-Hop network (3.2 km square, R = 25 m, about 975,000 links) is run in
    the beacon workspace (on the worker) and drawn by ``widgets.network_view.NetworkView``,
    decimated to its node and link budgets with a note saying so; the longest event-loop
    stall from "Run" to the network painted is measured, and the redraw time against the
    full drawing of every node and every error segment (the view with its budgets lifted).

    .venv/bin/python bench/load_test.py [--only a|b|c]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

N_IMAGES = 500
N_FRAMES = 20_000
N_NODES = 100_000
LOOP_FRAMES = 48       # distinct frame pairs looped by the tracking runs


def rss_mb() -> float:
    """The resident memory now (not the high-water mark), MB."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


class StallMeter:
    """A 10 ms QTimer on the GUI thread; the longest gap between its ticks is the stall."""

    def __init__(self) -> None:
        from PySide6.QtCore import QTimer

        self.ticks: list[float] = []
        self.timer = QTimer()
        self.timer.setInterval(10)
        self.timer.timeout.connect(lambda: self.ticks.append(time.perf_counter()))

    def __enter__(self) -> StallMeter:
        self.ticks.clear()
        self.timer.start()
        return self

    def __exit__(self, *exc) -> None:
        self.timer.stop()

    def longest_ms(self) -> float:
        import numpy as np

        return 1000.0 * float(np.diff(self.ticks).max()) if len(self.ticks) > 1 else 0.0


def pump(app, seconds: float = 0.0, until=None, timeout: float = 600.0) -> None:
    """Run the event loop for ``seconds``, or until ``until()`` is true."""
    t_end = time.perf_counter() + (timeout if until else seconds)
    while time.perf_counter() < t_end:
        app.processEvents()
        if until is not None and until():
            return
        time.sleep(0.001)


def new_window():
    from courtside.app.main import build_window

    w = build_window(demo=False)
    w.show_error = lambda title, msg: print(f"  ! {title}: {msg.splitlines()[0]}")
    w.ask_recover = lambda rec: False
    w.locate_media = lambda p: None
    w.resize(1400, 900)
    w.show()
    return w


def dispose(app, w) -> None:
    w.sessions.timer.stop()
    w.hide()
    w.deleteLater()
    pump(app, 0.05)


# ------------------------------------------------------------------------------- (a)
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


def part_a(app) -> None:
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


# ------------------------------------------------------------------------------- (b)
def track_child(count: int) -> None:
    """In a fresh process: track ``count`` looped frame pairs, print the memory as JSON."""
    import cv2

    from courtside.core.demo.review import review_demo
    from courtside.core.io.rig_file import load_rig
    from courtside.core.tracking.pipeline import track_frames

    cv2.setNumThreads(1)
    demo = review_demo()
    rig = load_rig(demo.rig_path)
    frames = {}
    for side, folder in (("left", demo.left_dir), ("right", demo.right_dir)):
        files = sorted(Path(folder).iterdir())
        mid = len(files) // 2 - LOOP_FRAMES // 2
        frames[side] = [cv2.imread(str(p)) for p in files[mid:mid + LOOP_FRAMES]]
    before_peak, before = peak_mb(), rss_mb()

    def stream(side):
        fs = frames[side]
        for i in range(count):
            yield i, fs[i % len(fs)]

    t0 = time.perf_counter()
    tr = track_frames(rig, stream("left"), stream("right"), 340.0, n_frames=count)
    dt = time.perf_counter() - t0
    print(json.dumps({"count": count, "before": before, "before_peak": before_peak,
                      "peak": peak_mb(), "after": rss_mb(), "points": len(tr.points),
                      "bounces": len(tr.bounces), "seconds": dt}))


def write_videos(tmp: Path) -> dict[str, dict[int, Path]]:
    """The demo rally looped into MJPG videos of 2,000 and 20,000 frames per camera (one
    thread per camera; encoding releases the GIL)."""
    import cv2

    from courtside.core.demo.review import review_demo

    demo = review_demo()
    out: dict[str, dict[int, Path]] = {}

    def write(side: str, folder: Path) -> None:
        imgs = [cv2.imread(str(p)) for p in sorted(Path(folder).iterdir())]
        h, w = imgs[0].shape[:2]
        paths = {n: tmp / f"{side}{n}.avi" for n in (2_000, N_FRAMES)}
        writers = {n: cv2.VideoWriter(str(p), cv2.VideoWriter_fourcc(*"MJPG"), 340.0, (w, h))
                   for n, p in paths.items()}
        for v in writers.values():
            v.set(cv2.VIDEOWRITER_PROP_QUALITY, 75)
        for i in range(N_FRAMES):
            for n, v in writers.items():
                if i < n:
                    v.write(imgs[i % len(imgs)])
        for v in writers.values():
            v.release()
        out[side] = paths

    threads = [threading.Thread(target=write, args=(s, f))
               for s, f in (("left", demo.left_dir), ("right", demo.right_dir))]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    return out


def review_steps(app, ws, start: int, n: int = 40):
    """Step ``n`` frames forward from ``start`` (painted at once, 60 Hz key repeat)."""
    import numpy as np

    s, player = ws.model, ws.player
    s.set_frame(start)
    pump(app, 0.3)
    out = []
    with StallMeter() as meter:
        for _ in range(n):
            t = time.perf_counter()
            s.step(1)
            for v in player.views:
                v.viewport().repaint()
            out.append(1000 * (time.perf_counter() - t))
            pump(app, 1 / 60)   # the loop runs (timers tick) between steps
    return np.array(out), meter.longest_ms()


def part_b(app) -> None:
    import numpy as np

    from courtside.core.demo.review import review_demo
    from courtside.core.review.frames import FrameReader

    review_demo()   # rendered once (cached) before the children need it
    runs = []
    for count in (2_000, N_FRAMES):
        res = subprocess.run([sys.executable, __file__, "--track-child", str(count)],
                             capture_output=True, text=True, check=True, cwd=ROOT)
        runs.append(json.loads(res.stdout.strip().splitlines()[-1]))
    r2, r20 = runs
    print(f"(b) tracking {N_FRAMES:,} frame pairs at 1280x720 (track_frames, the demo rally, "
          f"{LOOP_FRAMES} pairs looped in memory), each size in a fresh process")
    for r in runs:
        print(f"  {r['count']:6,d} pairs: peak RSS {r['peak']:7.1f} MB, of which "
              f"{r['peak'] - r['before']:6.1f} MB above the {r['before']:.0f} MB held before "
              f"tracking (frames included); {r['points']:,} points, {r['bounces']} bounces, "
              f"{r['count'] / r['seconds']:.0f} pairs/s")
    grow2, grow20 = r2["peak"] - r2["before"], r20["peak"] - r20["before"]
    print(f"  ratio 20,000 / 2,000 pairs: peak RSS {r20['peak'] / r2['peak']:.2f} x, growth "
          f"during tracking {grow20:+.1f} vs {grow2:+.1f} MB   (10 x the frames)")

    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        t0 = time.perf_counter()
        videos = write_videos(tmp)
        write_s = time.perf_counter() - t0
        demo = review_demo()
        opened, steps = {}, {}
        for n in (2_000, N_FRAMES):
            w = new_window()
            ws = w.review
            pump(app, 0.1)
            t0 = time.perf_counter()
            with StallMeter() as meter:
                ws.open(str(demo.rig_path), str(videos["left"][n]), str(videos["right"][n]),
                        str(demo.track_path))
                pump(app, until=lambda ws=ws: ws.model.inputs is not None, timeout=600)
            opened[n] = (time.perf_counter() - t0, meter.longest_ms())
            # step near the end of the video, while every frame's candidates are found in
            # the background (as an official would, straight after opening)
            steps[n] = review_steps(app, ws, ws.model.n_frames - 200)
            w.cancel_work()
            pump(app, until=lambda w=w: not w.busy, timeout=120)
            ws.model.inputs.close()
            dispose(app, w)
        # FrameReader's memory over a long stream
        rss0 = rss_mb()
        t0 = time.perf_counter()
        reader = FrameReader(videos["left"][N_FRAMES])
        scan_s = time.perf_counter() - t0
        rss_open = rss_mb()
        marks = []
        t0 = time.perf_counter()
        for slot in range(4_000):
            reader.read(slot)
            if slot % 500 == 0:
                marks.append(rss_mb())
        seq_s = time.perf_counter() - t0
        rng = np.random.default_rng(1)
        t0 = time.perf_counter()
        for slot in rng.integers(0, len(reader), 200):
            reader.read(int(slot))
        jump_ms = 1000 * (time.perf_counter() - t0) / 200
        rss_end = rss_mb()
        reader.close()
        size_mb = sum(p.stat().st_size for d in videos.values() for p in d.values()) / 2**20
    print(f"  review of {N_FRAMES:,}-frame MJPG videos, 1280x720 (both cameras written in "
          f"{write_s:.0f} s, {size_mb:.0f} MB in all)")
    for n in (2_000, N_FRAMES):
        o, (st, stall) = opened[n], steps[n]
        print(f"  {n:6,d} frames: open to the first frame shown {o[0]:6.1f} s (longest "
              f"stall {o[1]:5.1f} ms); step latency median {np.median(st):5.1f} ms, 95th "
              f"percentile {np.percentile(st, 95):5.1f} ms, max {st.max():5.1f} ms, stall "
              f"{stall:5.1f} ms")
    print(f"  ratio 20,000 / 2,000 frames: open {opened[N_FRAMES][0] / opened[2_000][0]:.1f} x,"
          f" step median {np.median(steps[N_FRAMES][0]) / np.median(steps[2_000][0]):.2f} x"
          "   (target for the step: 1 x and <= 30 ms)")
    print(f"  FrameReader on the {N_FRAMES:,}-frame video: index scan {scan_s:.1f} s; resident "
          f"memory {rss0:.0f} MB -> {rss_open:.0f} MB open -> {rss_end:.0f} MB after 4,000 "
          f"frames in order ({4_000 / seq_s:.0f} fps) and 200 random jumps "
          f"({jump_ms:.1f} ms each); samples every 500 frames: "
          + ", ".join(f"{m:.0f}" for m in marks))


# ------------------------------------------------------------------------------- (c)
def part_c(app) -> None:
    import courtside.widgets.network_view as nv

    w = new_window()
    ws = w.beacons
    w.sidebar.setCurrentRow(w.stack.indexOf(ws))
    pump(app, until=lambda: ws.model.bundle is not None and not w.busy, timeout=60)
    p = ws.panel
    p.set_algorithms(["dv-hop"])
    p.side.setValue(3162)
    p.nodes.setValue(N_NODES)
    p.beacons.setValue(300)
    p.radius.setValue(25)
    ws.tabs.setCurrentIndex(0)
    pump(app, 0.2)
    view = ws.network_view
    with StallMeter() as meter:
        t0 = time.perf_counter()
        ws.run_one()
        pump(app, until=lambda: not w.busy, timeout=300)
        view.repaint()
        pump(app, 0.05)
        run_s = time.perf_counter() - t0
    assert view.picture is not None and len(view.picture.positions) == N_NODES, "not drawn"
    pic = view.picture
    links = 0 if pic.links is None else len(pic.links)
    note = view.note_label.text() if view.note_label.isVisibleTo(view) else ""

    def redraw() -> float:
        best = []
        for _ in range(3):
            t = time.perf_counter()
            view.set_picture(pic)
            view.set_links_visible(True)
            view.repaint()
            view.grab()
            app.processEvents()
            best.append(time.perf_counter() - t)
        return min(best)

    ours = redraw()
    shown, links_shown = view.nodes_shown, view.links_shown
    budgets = nv.NODE_BUDGET, nv.LINK_BUDGET
    nv.NODE_BUDGET = nv.LINK_BUDGET = 10**9       # the naive drawing: every mark
    try:
        full = redraw()
        full_nodes, full_links = view.nodes_shown, view.links_shown
    finally:
        nv.NODE_BUDGET, nv.LINK_BUDGET = budgets
    dispose(app, w)
    print(f"(c) a {N_NODES:,}-node DV-Hop network (3.2 km square, R = 25 m, 300 beacons, "
          f"{links:,} links) in the beacon workspace")
    print(f"  Run -> network painted: {run_s:.1f} s (on the worker); longest event-loop stall "
          f"{meter.longest_ms():6.0f} ms")
    print(f"  redraw, decimated ({shown:,} nodes, {links_shown:,} links drawn): "
          f"{1000 * ours:6.0f} ms")
    print(f"  redraw, everything ({full_nodes:,} nodes, {full_links:,} links drawn): "
          f"{1000 * full:6.0f} ms   ratio full / decimated {full / ours:.1f} x")
    print(f"  note shown to the user: \"{note}\"")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", choices=("a", "b", "c"))
    ap.add_argument("--track-child", type=int, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.track_child:
        track_child(a.track_child)
        return 0
    from PySide6.QtWidgets import QApplication

    data = tempfile.mkdtemp(prefix="courtside-load-")
    os.environ.setdefault("COURTSIDE_DATA_DIR", data)   # autosaves stay out of the user's
    app = QApplication.instance() or QApplication([])
    t0 = time.perf_counter()
    try:
        for name, part in (("a", part_a), ("b", part_b), ("c", part_c)):
            if a.only in (None, name):
                part(app)
    finally:
        shutil.rmtree(data, ignore_errors=True)
    print(f"(whole bench: {time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
