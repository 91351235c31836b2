"""Tracking with one process per camera: each reads and searches its own video, so the two
cores of a courtside PC each carry one camera, and only the candidates (a few numbers a
frame) travel to the process that pairs, triangulates and calls."""

from __future__ import annotations

import multiprocessing as mp
import queue
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from ..errors import CourtsideError
from ..geometry.rig import Rig
from ..progress import Cancelled, Progress
from .detection import BallDetector, DetectorConfig
from .frames import FrameStream
from .pipeline import Track, check_inputs, track_detections
from .sync import SyncReport, pair_by_slot

BATCH = 64


FrameSource = str | Path | Callable[[], Iterable[tuple[int, np.ndarray]]]


def _detect_worker(source: FrameSource, offset: int, image_size, config, out) -> None:
    """Runs in a child process: detect in every frame, send batches of candidates."""
    import cv2

    cv2.setNumThreads(1)
    try:
        det = BallDetector(config or DetectorConfig(), image_size=image_size)
        frames = (FrameStream(source, offset=offset) if isinstance(source, str | Path)
                  else source())
        batch = []
        for i, img in frames:
            batch.append((i, det.detect(img, i)))
            if len(batch) >= BATCH:
                out.put(("frames", batch))
                batch = []
        out.put(("frames", batch))
        if getattr(frames, "truncation", None):
            out.put(("warning", frames.truncation))
        out.put(("end", None))
    except CourtsideError as exc:
        out.put(("error", str(exc)))
    except Exception as exc:  # a bug: report it rather than hang the parent
        out.put(("error", f"internal error in the detector process: {exc!r}"))


def _frames_of(q, proc, notes: list[str]):
    while True:
        try:
            kind, payload = q.get(timeout=5.0)
        except queue.Empty:
            if not proc.is_alive():
                raise CourtsideError("a detector process died unexpectedly") from None
            continue
        if kind == "error":
            raise CourtsideError(payload)
        if kind == "warning":
            notes.append(str(payload))
            continue
        if kind == "end":
            return
        yield from payload


def track_videos(rig: Rig, left: FrameSource, right: FrameSource, fps: float, *,
                 offset: int = 0, n_frames: int | None = None, line_set: str = "singles",
                 serve_box: str | None = None, config: DetectorConfig | None = None,
                 progress: Progress | None = None, cancelled: Cancelled | None = None
                 ) -> Track:
    """:func:`~.pipeline.track_frames` on two videos (or frame folders), with each camera's
    reading and detection in its own process.

    ``left`` and ``right`` are paths, or picklable callables returning an iterable of
    ``(frame slot, BGR frame)`` (a capture card's stream, frames already in memory); a
    callable's frames are taken as they come, ``offset`` applies to paths only.
    """
    check_inputs(rig, fps, line_set)
    ctx = mp.get_context("spawn")
    qs, procs = [], []
    for path, off, cam in ((left, 0, rig.cameras[0]), (right, offset, rig.cameras[1])):
        q = ctx.Queue(maxsize=8)  # bounded: a fast reader waits, memory stays flat
        src = str(path) if isinstance(path, str | Path) else path
        p = ctx.Process(target=_detect_worker,
                        args=(src, off, cam.camera.image_size, config, q), daemon=True)
        p.start()
        qs.append(q)
        procs.append(p)

    sync = SyncReport()
    pairs = pair_by_slot(_frames_of(qs[0], procs[0], sync.notes),
                         _frames_of(qs[1], procs[1], sync.notes), sync)
    try:
        return track_detections(rig, pairs, fps, n_frames=n_frames, line_set=line_set,
                                serve_box=serve_box, sync=sync, progress=progress,
                                cancelled=cancelled)
    finally:
        for p in procs:
            p.terminate()
            p.join(timeout=5)
