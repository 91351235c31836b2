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
from ..progress import Cancelled, Progress, check, report
from .detection import BallDetector, DetectorConfig
from .frames import FrameStream
from .pipeline import Track, check_inputs, check_offset, track_candidates
from .sync import SyncReport

BATCH = 64


FrameSource = str | Path | Callable[[], Iterable[tuple[int, np.ndarray]]]


def detect_worker(source: FrameSource, offset: int, image_size, config, out) -> None:
    """The detector process of one camera: detect in every frame of ``source`` and send to
    ``out`` (a queue) ``("frames", [(slot, candidates), ...])`` batches, ``("colour", full)``
    as soon as the frames' colour resolution is known or changes, a ``("warning", text)`` for
    a video shorter than its header says, then ``("end", None)``; or ``("error", text)``."""
    import cv2

    cv2.setNumThreads(1)
    try:
        det = BallDetector(config or DetectorConfig(), image_size=image_size)
        frames = (FrameStream(source, offset=offset) if isinstance(source, str | Path)
                  else source())
        batch = []
        colour = None
        for i, img in frames:
            batch.append((i, det.detect(img, i)))
            if len(batch) >= BATCH:
                out.put(("frames", batch))
                batch = []
                if det.full_colour != colour:   # as soon as it is known: the pairing may
                    colour = det.full_colour    # stop reading before this stream ends
                    out.put(("colour", colour))
        out.put(("frames", batch))
        if getattr(frames, "truncation", None):
            out.put(("warning", frames.truncation))
        out.put(("colour", det.full_colour))
        out.put(("end", None))
    except CourtsideError as exc:
        out.put(("error", str(exc)))
    except Exception as exc:  # a bug: report it rather than hang the parent
        out.put(("error", f"internal error in the detector process: {exc!r}"))


def _next_message(q, proc, timeout: float, sync: SyncReport, camera: int):
    """The next ``(kind, payload)`` from a detector process, ``kind`` "frames" or "end", or
    None when none came within ``timeout``; a warning it sent goes to ``sync.notes`` and
    what it saw of the frames' colour to ``sync.full_colour``; an error it sent, or its
    death, is raised."""
    try:
        kind, payload = q.get(timeout=timeout)
    except queue.Empty:
        if not proc.is_alive():
            raise CourtsideError("a detector process died unexpectedly") from None
        return None
    if kind == "error":
        raise CourtsideError(payload)
    if kind == "warning":
        sync.notes.append(str(payload))
        return None
    if kind == "colour":
        sync.full_colour[camera] = payload
        return None
    return kind, payload


def _frames_of(q, proc, sync: SyncReport, camera: int):
    while True:
        msg = _next_message(q, proc, 5.0, sync, camera)
        if msg is not None:
            if msg[0] == "end":
                return
            yield from msg[1]


def _collect(queues, procs, sync: SyncReport, n_frames: int | None,
             progress: Progress | None, cancelled: Cancelled | None) -> list[list]:
    """Every camera's candidates, read from both processes in turn (so both keep working)."""
    out: list[list] = [[] for _ in queues]
    open_ = set(range(len(queues)))
    while open_:
        check(cancelled)
        for k in sorted(open_):
            msg = _next_message(queues[k], procs[k], 0.05, sync, k)
            if msg is not None and msg[0] == "end":
                open_.discard(k)
            elif msg is not None:
                out[k].extend(msg[1])
        if n_frames:
            done = min(len(c) for c in out)
            report(progress, min(0.9 * done / n_frames, 0.9),
                   f"detecting the ball, frame {done} of {n_frames}")
    return out


def track_videos(rig: Rig, left: FrameSource, right: FrameSource, fps: float, *,
                 offset: float | None = None, n_frames: int | None = None,
                 line_set: str = "singles", serve_box: str | None = None,
                 config: DetectorConfig | None = None, method: str = "pixels",
                 progress: Progress | None = None, cancelled: Cancelled | None = None
                 ) -> Track:
    """:func:`~.pipeline.track_frames` on two videos (or frame folders), with each camera's
    reading and detection in its own process.

    ``left`` and ``right`` are paths, or picklable callables returning an iterable of
    ``(frame slot, BGR frame)`` (a capture card's stream, frames already in memory).
    ``offset`` is as for :func:`~.pipeline.track_frames`: None (``--offset auto``) reads
    both cameras' candidates in full before pairing them; a given offset pairs them as they
    come, so memory stays flat. ``method`` is as for :func:`~.pipeline.track_detections`.
    """
    check_inputs(rig, fps, line_set)
    check_offset(offset)
    ctx = mp.get_context("spawn")
    qs, procs = [], []
    for path, cam in ((left, rig.cameras[0]), (right, rig.cameras[1])):
        q = ctx.Queue(maxsize=8)  # bounded: a fast reader waits, memory stays flat
        src = str(path) if isinstance(path, str | Path) else path
        p = ctx.Process(target=detect_worker,
                        args=(src, 0, cam.camera.image_size, config, q), daemon=True)
        p.start()
        qs.append(q)
        procs.append(p)

    sync = SyncReport()
    try:
        if offset is None:
            found_l, found_r = _collect(qs, procs, sync, n_frames, progress, cancelled)

            def later(value, text):
                report(progress, 0.9 + 0.1 * value, text)
            return track_candidates(rig, found_l, found_r, fps, offset=None, sync=sync,
                                    n_frames=n_frames, line_set=line_set,
                                    serve_box=serve_box, method=method,
                                    progress=later if progress else None,
                                    cancelled=cancelled)
        return track_candidates(rig, _frames_of(qs[0], procs[0], sync, 0),
                                _frames_of(qs[1], procs[1], sync, 1), fps, offset=offset,
                                sync=sync, n_frames=n_frames, line_set=line_set,
                                serve_box=serve_box, method=method, progress=progress,
                                cancelled=cancelled)
    finally:
        for p in procs:
            p.terminate()
            p.join(timeout=5)
