"""Tracking speed at 1280x720, and memory over a long input.

- Frames per second per camera for ball detection, and for stereo association plus
  triangulation per frame pair (target: 340 fps, real time for two cameras here);
- beside it, in the same run, OpenCV's full-frame MOG2 background subtractor on the same
  frames (what a naive detector would start with);
- the peak memory (RSS) of the whole tracking pipeline over 1,000 and 10,000 frame pairs,
  which must not grow with the length.

    .venv/bin/python bench/tracking_speed.py [--frames 10000]
"""

from __future__ import annotations

import argparse
import resource
import sys
import time

import cv2
import numpy as np

from core.synth.rally import RallyRenderer, courtside_rig
from core.tracking.association import StereoAssociator
from core.tracking.detection import BallDetector
from core.tracking.physics import simulate_shot
from core.tracking.pipeline import track_frames
from core.triangulate import triangulate


def _detect_rate(args) -> float:
    """Detection rate of one camera in its own process (frames rendered there)."""
    side, seed = args
    cv2.setNumThreads(1)
    rig = courtside_rig()
    shot = simulate_shot(np.array([10.0, 1.0, 1.0]), np.array([-30.0, -0.8, 3.2]),
                         np.array([0, -150.0, 0]), 0.9, n_bounces_max=1)
    frames = [f[side] for f, _ in RallyRenderer(rig, shot, fps=340, seed=seed).frames()][:150]
    det = BallDetector(image_size=(1280, 720))
    t0 = time.perf_counter()
    for i, f in enumerate(frames * 3):
        det.detect(f, i)
    return 3 * len(frames) / (time.perf_counter() - t0)


def rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=10_000)
    a = ap.parse_args()
    cv2.setNumThreads(1)
    rig = courtside_rig()
    shot = simulate_shot(np.array([10.0, 1.0, 1.0]), np.array([-30.0, -0.8, 3.2]),
                         np.array([0, -150.0, 0]), 0.9, n_bounces_max=1)
    rend = RallyRenderer(rig, shot, fps=340, seed=3)
    pairs = [(f["left"], f["right"]) for f, _ in rend.frames()][:120]
    n = len(pairs)
    det_l = BallDetector(image_size=(1280, 720))
    det_r = BallDetector(image_size=(1280, 720))
    t0 = time.perf_counter()
    cands = []
    for i, (fl, fr) in enumerate(pairs * 2):
        cands.append((det_l.detect(fl, i), det_r.detect(fr, i)))
    det_fps = 2 * len(cands) / (time.perf_counter() - t0)  # frames per second, per camera
    assoc = StereoAssociator(rig)
    t0 = time.perf_counter()
    for i, (cl, cr) in enumerate(cands):
        if cl and cr:
            m = assoc.match(i, np.array([[c.u, c.v] for c in cl]),
                            np.array([[c.u, c.v] for c in cr]))
            if m is not None:
                tri = triangulate(np.array([[cl[m.left].u, cl[m.left].v]]),
                                  np.array([[cr[m.right].u, cr[m.right].v]]), rig)
                assoc.accept(i, tri.points[0])
    assoc_fps = len(cands) / (time.perf_counter() - t0)
    per_pair = 2.0 / det_fps + 1.0 / assoc_fps
    mog = cv2.createBackgroundSubtractorMOG2()
    t0 = time.perf_counter()
    for fl, _ in pairs * 2:
        mog.apply(fl)
    mog_fps = 2 * n / (time.perf_counter() - t0)
    print(f"speed at 1280x720 over {2 * n} frames per camera (one thread)")
    print(f"  ball detection                 {det_fps:7.0f} fps per camera")
    print(f"  association + triangulation    {assoc_fps:7.0f} frame pairs per second")
    print(f"  whole pair (2 detections + 1)  {1 / per_pair:7.0f} pairs per second   "
          "(target 340)")
    print(f"  OpenCV MOG2, full frame        {mog_fps:7.0f} fps per camera")
    print(f"  detection / MOG2               {det_fps / mog_fps:7.1f} x")
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(2) as ex:
        both = list(ex.map(_detect_rate, [("left", 3), ("right", 3)]))
    print(f"  both cameras at once, one process each: {both[0]:.0f} and {both[1]:.0f} fps "
          "(the 2 cores each running one camera's detection)")

    def stream(count, side):
        for i in range(count):
            yield i, pairs[i % n][0 if side == "left" else 1]

    peaks = []
    for count in (1000, a.frames):
        before = rss_mb()
        t0 = time.perf_counter()
        tr = track_frames(rig, stream(count, "left"), stream(count, "right"), 340.0)
        dt = time.perf_counter() - t0
        peaks.append((count, rss_mb(), before, len(tr.points), dt))
    print("memory of the whole pipeline (peak RSS of the process)")
    for count, peak, before, npts, dt in peaks:
        print(f"  {count:6d} frame pairs: peak {peak:7.1f} MB (was {before:7.1f} MB before), "
              f"{npts} points, {count / dt:5.0f} pairs/s end to end")
    grow = peaks[-1][1] - peaks[0][1]
    print(f"  growth from {peaks[0][0]} to {peaks[-1][0]} frames: {grow:+.1f} MB")
    end_to_end(rig, pairs)
    return 0


def end_to_end(rig, pairs) -> None:
    """``courtside track``'s path: two MJPG videos, decoding included, with one process per
    camera (:mod:`core.tracking.parallel`) against everything in one process."""
    import os
    import tempfile

    from core.tracking.frames import FrameStream
    from core.tracking.parallel import track_videos

    with tempfile.TemporaryDirectory() as tmp:
        paths = {s: os.path.join(tmp, f"{s}.avi") for s in ("left", "right")}
        writers = {s: cv2.VideoWriter(p, cv2.VideoWriter_fourcc(*"MJPG"), 340, (1280, 720))
                   for s, p in paths.items()}
        for _ in range(6):
            for fl, fr in pairs:
                writers["left"].write(fl)
                writers["right"].write(fr)
        for w in writers.values():
            w.release()
        n = 6 * len(pairs)
        t0 = time.perf_counter()
        track_videos(rig, paths["left"], paths["right"], 340.0)
        par = n / (time.perf_counter() - t0)
        t0 = time.perf_counter()
        track_frames(rig, iter(FrameStream(paths["left"])), iter(FrameStream(paths["right"])),
                     340.0)
        one = n / (time.perf_counter() - t0)
        t0 = time.perf_counter()
        for _ in FrameStream(paths["left"]):
            pass
        dec = n / (time.perf_counter() - t0)
    print(f"end to end from two MJPG videos ({n} frame pairs, decoding included)")
    print(f"  one process per camera   {par:6.0f} pairs/s")
    print(f"  all in one process       {one:6.0f} pairs/s   ratio {par / one:.1f} x")
    print(f"  decoding alone           {dec:6.0f} frames/s per camera (the bound here)")


if __name__ == "__main__":
    sys.exit(main())
