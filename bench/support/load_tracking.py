"""Load benchmark, part (b): tracking and reviewing a 20,000-frame rally (see
``load_test.py``)."""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from .load_harness import StallMeter, dispose, new_window, pump
from .memory import peak_rss_mb, rss_mb

N_FRAMES = 20_000
LOOP_FRAMES = 48       # distinct frame pairs looped by the tracking runs
ROOT = Path(__file__).resolve().parents[2]                 # the project
LOAD_TEST = ROOT / "bench" / "load_test.py"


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
    before_peak, before = peak_rss_mb(), rss_mb()

    def stream(side):
        fs = frames[side]
        for i in range(count):
            yield i, fs[i % len(fs)]

    t0 = time.perf_counter()
    tr = track_frames(rig, stream("left"), stream("right"), 340.0, n_frames=count)
    dt = time.perf_counter() - t0
    print(json.dumps({"count": count, "before": before, "before_peak": before_peak,
                      "peak": peak_rss_mb(), "after": rss_mb(), "points": len(tr.points),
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


def part_b(app) -> dict:
    """Part (b), printed; returns its figures."""
    import numpy as np

    from courtside.core.demo.review import review_demo
    from courtside.core.review.frames import FrameReader

    review_demo()   # rendered once (cached) before the children need it
    runs = []
    for count in (2_000, N_FRAMES):
        res = subprocess.run([sys.executable, str(LOAD_TEST), "--track-child", str(count)],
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
    return {"tracking": runs, "growth_mb": {"2000": grow2, str(N_FRAMES): grow20},
            "videos_written_s": write_s, "videos_mb": size_mb,
            "review": {str(n): {"open_s": opened[n][0], "open_stall_ms": opened[n][1],
                                "step_median_ms": float(np.median(steps[n][0])),
                                "step_p95_ms": float(np.percentile(steps[n][0], 95)),
                                "step_max_ms": float(steps[n][0].max()),
                                "step_stall_ms": steps[n][1]} for n in (2_000, N_FRAMES)},
            "frame_reader": {"scan_s": scan_s, "rss_mb": [rss0, rss_open, rss_end],
                             "sequential_fps": 4_000 / seq_s, "jump_ms": jump_ms,
                             "rss_samples_mb": marks}}


