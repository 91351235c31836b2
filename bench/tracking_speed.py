"""Tracking speed at 1280x720, and memory over a long input.

- Frames per second per camera for ball detection, and for stereo association plus
  triangulation per frame pair, each on one thread;
- the whole pipeline as ``courtside track`` runs it (one detector process per camera,
  pairing, triangulation and calls in the main process) on frames in memory: target
  340 frame pairs per second, real time for two cameras on this 2-core machine;
- beside it, in the same run, OpenCV's MOG2 background subtractor on the same frames (what
  a naive detector would start with), given what our motion stage is given: each frame
  downscaled the same way (``DetectorConfig.downscale``, area averaging by halvings, 320x180
  by default) and timed with its downscale, shadow detection off;
- the peak memory (RSS) of the whole tracking pipeline over 1,000 and 10,000 frame pairs,
  which must not grow with the length (each run in a fresh process, so that the peak is its
  own; target: at most 20 MB more for the longer run; one frame pair alone is 5.5 MB);
- end to end from two MJPG video files, decoding included, and beside it the earlier
  pipeline on the same files (a whole-frame ``--offset 0``, the flights fitted to the
  triangulated points): the pixel fit with ``--offset auto`` may cost at most 1.5 times its
  time.

    .venv/bin/python bench/tracking_speed.py [--frames 10000]
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from support.common import Bench
from support.memory import peak_rss_mb

from courtside.core.synth.rally import RallyRenderer, courtside_rig
from courtside.core.tracking.association import StereoAssociator
from courtside.core.tracking.detection import BallDetector, DetectorConfig
from courtside.core.tracking.physics import simulate_shot
from courtside.core.tracking.pipeline import BATCH_FRAMES, track_frames


class LoopedFrames:
    """A camera stream from frames held in memory (what a capture card hands over): the
    frames of an ``.npy`` file, looped to ``count``. Picklable, so a detector process can
    load it itself."""

    def __init__(self, path: str, count: int) -> None:
        self.path, self.count = path, count

    def __call__(self):
        frames = np.load(self.path)
        for k in range(self.count):
            yield k, frames[k % len(frames)]


def _detect_rate(path: str) -> float:
    """Detection rate of one camera in its own process."""
    cv2.setNumThreads(1)
    frames = np.load(path)
    det = BallDetector(image_size=(1280, 720))
    t0 = time.perf_counter()
    for i in range(3 * len(frames)):
        det.detect(frames[i % len(frames)], i)
    return 3 * len(frames) / (time.perf_counter() - t0)


def mog2_rate(frames: list[np.ndarray], downscale: int) -> float:
    """Frames per second of OpenCV's MOG2 on what our motion stage sees: each frame reduced
    ``downscale`` times by area averaging (by halvings when a power of two, as
    :class:`BallDetector` does), the reduction timed with it; shadow detection off (ours
    has none)."""
    h, w = frames[0].shape[:2]
    small = (max(w // downscale, 1), max(h // downscale, 1))
    halvings = downscale.bit_length() - 1 if downscale & (downscale - 1) == 0 else 0
    mog = cv2.createBackgroundSubtractorMOG2(detectShadows=False)
    t0 = time.perf_counter()
    for f in frames:
        g = f
        for _ in range(halvings):
            g = cv2.resize(g, (g.shape[1] // 2, g.shape[0] // 2), interpolation=cv2.INTER_AREA)
        if (g.shape[1], g.shape[0]) != small:
            g = cv2.resize(g, small, interpolation=cv2.INTER_AREA)
        mog.apply(g)
    return len(frames) / (time.perf_counter() - t0)


def _memory_run(paths: dict[str, str], count: int) -> tuple[float, float, int, float]:
    """In a fresh process: track ``count`` frame pairs looped from the ``.npy`` frames in
    one process; returns the peak RSS (MB) after and before tracking (the frames loaded),
    the 3D points and the seconds."""
    cv2.setNumThreads(1)
    rig = courtside_rig()
    frames = {side: np.load(p) for side, p in paths.items()}
    before = peak_rss_mb()

    def stream(side):
        for i in range(count):
            yield i, frames[side][i % len(frames[side])]

    t0 = time.perf_counter()
    tr = track_frames(rig, stream("left"), stream("right"), 340.0)
    return peak_rss_mb(), before, len(tr.points), time.perf_counter() - t0


class RateMeter:
    """A progress callback that measures the steady-state frame rate between its first and
    last report (process start-up and the final flight fit excluded)."""

    def __init__(self, n_frames: int) -> None:
        self.n = n_frames
        self.marks: list[tuple[float, float]] = []

    def __call__(self, fraction: float, message: str) -> None:
        if message.startswith("tracking frame"):
            self.marks.append((time.perf_counter(), fraction * self.n))

    def rate(self) -> float:
        (t0, f0), (t1, f1) = self.marks[0], self.marks[-1]
        return (f1 - f0) / (t1 - t0)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=10_000)
    a = ap.parse_args()
    bench = Bench(__file__, a)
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
    reps = 10
    t0 = time.perf_counter()
    for _ in range(reps):
        assoc.reset()
        for b in range(0, len(cands), BATCH_FRAMES):
            chunk = cands[b:b + BATCH_FRAMES]
            assoc.associate(range(b, b + len(chunk)), [c[0] for c in chunk],
                            [c[1] for c in chunk])
    assoc_fps = reps * len(cands) / (time.perf_counter() - t0)
    per_pair = 2.0 / det_fps + 1.0 / assoc_fps
    downscale = int(DetectorConfig().downscale)
    mog_fps = mog2_rate([fl for fl, _ in pairs * 2], downscale)
    print(f"speed at 1280x720 over {2 * n} frames per camera (one thread)")
    print(f"  ball detection                 {det_fps:7.0f} fps per camera")
    print(f"  association + triangulation    {assoc_fps:7.0f} frame pairs per second")
    print(f"  all three on one core          {1 / per_pair:7.0f} frame pairs per second")
    mog_label = f"OpenCV MOG2 {1280 // downscale}x{720 // downscale} no shadows"
    print(f"  {mog_label:<30} {mog_fps:7.0f} fps per camera   (our motion stage's downscale, "
          "timed with it)")
    print(f"  detection / MOG2               {det_fps / mog_fps:7.1f} x")
    with tempfile.TemporaryDirectory() as tmp:
        paths = {}
        for k, side in enumerate(("left", "right")):
            paths[side] = os.path.join(tmp, f"{side}.npy")
            np.save(paths[side], np.stack([p[k] for p in pairs]))
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(2) as ex:
            both = list(ex.map(_detect_rate, [paths["left"], paths["right"]]))
        print(f"  both cameras at once, one process each: {both[0]:.0f} and {both[1]:.0f} fps")
        live = realtime(rig, paths)
        ctx = multiprocessing.get_context("spawn")
        peaks = []
        for count in (1000, a.frames):
            with ctx.Pool(1) as pool:   # a fresh process: its peak RSS is this run's own
                peaks.append((count, *pool.apply(_memory_run, (paths, count))))
    print("memory of the whole pipeline in one process (peak RSS of a fresh process each, "
          "the frames held in memory included)")
    for count, peak, before, npts, dt in peaks:
        print(f"  {count:6d} frame pairs: peak {peak:7.1f} MB (was {before:7.1f} MB before), "
              f"{npts} points, {count / dt:5.0f} pairs/s end to end")
    grow = peaks[-1][1] - peaks[0][1]
    print(f"  growth from {peaks[0][0]} to {peaks[-1][0]} frames: {grow:+.1f} MB")
    video = end_to_end(rig, pairs)
    bench.figure("detection_fps_per_camera", det_fps)
    bench.figure("association_pairs_per_s", assoc_fps)
    bench.figure("one_core_pairs_per_s", 1 / per_pair)
    bench.figure("mog2_fps_per_camera", mog_fps)
    bench.figure("mog2_downscale", downscale)
    bench.figure("both_cameras_fps", both)
    bench.figure("realtime", live)
    bench.figure("memory", [dict(zip(("frames", "peak_mb", "before_mb", "points", "seconds"),
                                     p, strict=True)) for p in peaks])
    bench.figure("video", video)
    bench.target("detection_fps", "ball detection per camera, one thread", det_fps,
                 ">=", 200.0, "fps")
    bench.target("pairs_per_s", "whole pipeline from memory, one process per camera",
                 live["one_process_per_camera"], ">=", 340.0, "pairs/s")
    bench.target("memory_growth_mb", f"peak RSS growth from {peaks[0][0]} to "
                 f"{peaks[-1][0]} frame pairs", grow, "<=", 20.0, "MB")
    bench.target("pixel_fit_time_ratio", "courtside track's time (--offset auto, pixel fit) "
                 "over the earlier pipeline's (--offset 0, point fit), same MJPG files",
                 video["points_fit"] / video["one_process_per_camera"], "<=", 1.5, "x")
    return bench.finish()


def realtime(rig, paths: dict[str, str], seconds: float = 10.0) -> dict:
    """The whole pipeline as ``courtside track`` runs it -- one detector process per camera,
    association, triangulation and the line call in the main process -- on frames already
    in memory (a live capture: no video decoding), against the same in one process."""
    from courtside.core.tracking.parallel import track_videos

    count = int(340 * seconds)
    meter = RateMeter(count)
    t0 = time.perf_counter()
    tr = track_videos(rig, LoopedFrames(paths["left"], count),
                      LoopedFrames(paths["right"], count), 340.0, n_frames=count,
                      progress=meter)
    wall = count / (time.perf_counter() - t0)
    par = meter.rate()
    meter1 = RateMeter(count)
    track_frames(rig, LoopedFrames(paths["left"], count)(),
                 LoopedFrames(paths["right"], count)(), 340.0, n_frames=count,
                 progress=meter1)
    one = meter1.rate()
    print(f"whole pipeline, detection + association + triangulation, {count} frame pairs "
          f"({seconds:g} s at 340 fps) from memory")
    print(f"  one process per camera   {par:6.0f} frame pairs/s = fps per camera   "
          f"(target 340; {wall:.0f} with start-up and the flight fit), {len(tr.points)} points")
    print(f"  all in one process       {one:6.0f} frame pairs/s   ratio {par / one:.2f} x")
    print(f"  real time at 340 fps     {'yes' if par >= 340 else 'NO'}")
    return {"one_process_per_camera": par, "with_start_up": wall, "one_process": one,
            "points": len(tr.points)}


def end_to_end(rig, pairs) -> dict:
    """``courtside track``'s path: two MJPG videos, decoding included, with one process per
    camera (:mod:`courtside.core.tracking.parallel`) against everything in one process."""
    from courtside.core.tracking.frames import FrameStream
    from courtside.core.tracking.parallel import track_videos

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
        # the earlier pipeline on the same files: a whole-frame offset given, the flights
        # fitted to the triangulated points
        t0 = time.perf_counter()
        track_videos(rig, paths["left"], paths["right"], 340.0, offset=0.0, method="points")
        old = n / (time.perf_counter() - t0)
        t0 = time.perf_counter()
        track_frames(rig, iter(FrameStream(paths["left"])), iter(FrameStream(paths["right"])),
                     340.0)
        one = n / (time.perf_counter() - t0)
        t0 = time.perf_counter()
        for _ in FrameStream(paths["left"]):
            pass
        dec = n / (time.perf_counter() - t0)
    print(f"end to end from two MJPG videos ({n} frame pairs, decoding included)")
    print(f"  one process per camera   {par:6.0f} pairs/s   (--offset auto, the pixel fit)")
    print(f"  the point fit, --offset 0 {old:5.0f} pairs/s   (the earlier pipeline; time "
          f"ratio {old / par:.2f} x)")
    print(f"  all in one process       {one:6.0f} pairs/s   ratio {par / one:.1f} x")
    print(f"  decoding alone           {dec:6.0f} frames/s per camera (the bound here)")
    return {"one_process_per_camera": par, "one_process": one, "decoding_fps": dec,
            "points_fit": old}


if __name__ == "__main__":
    sys.exit(main())
