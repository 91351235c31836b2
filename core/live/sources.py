"""Where live frames come from: a camera, a video file or a folder of frames, each paced the
way a camera delivers them, with the frames a slow machine cannot take dropped and counted.

A SOURCE of ``courtside live`` is a camera index (``0``), a device path (``/dev/video2``), a
video file or a folder of frames. A camera delivers frames at its own rate; a file or folder
is played at the given frame rate with ``pace="realtime"`` (a rehearsal behaves like a
match) or as fast as it is read with ``pace="asap"``.

:class:`PacedFeed` runs the reading on a thread: frames wait in a queue of at most
``max_lag_s`` of footage for the detector, and when the detector falls further behind, the
oldest waiting frame is dropped (and counted), never queued without bound. A file or folder
that cannot be read as fast as its frames are due (decoding a video can be the slower part)
runs behind the clock: the frames' arrival is when they were read, and nothing is dropped
for the lateness alone. With ``pace="asap"`` the reader waits for the detector instead and
nothing is dropped.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from ..errors import CourtsideError, ImageError
from ..tracking.frames import FrameStream

PACES = ("realtime", "asap")
MAX_LAG_S = 0.25
"""Footage that may wait for the detector before the oldest frame is dropped, s."""


@dataclass(frozen=True)
class SourceInfo:
    """What a source says of itself once opened.

    Attributes
    ----------
    name : str
    kind : {"camera", "video", "folder", "memory"}
    size : (int, int)
        Width and height of its frames.
    fps : float or None
        The rate it states (a video's header, a camera's setting), when it states one.
    frames : int or None
        Frames in a file or folder, when known.
    """

    name: str
    kind: str
    size: tuple[int, int]
    fps: float | None
    frames: int | None


class LiveSource:
    """One camera's frames, opened in the process that reads them.

    Parameters
    ----------
    spec : str or callable
        A camera index, a device path, a video file, a folder of frames; or a picklable
        callable returning ``(SourceInfo, iterable of (slot, BGR frame))`` (frames already
        in memory, a capture card's own reader). Every frame must be an array of its own,
        never written to once handed over (the detector keeps the last few by reference).
    """

    def __init__(self, spec: str | Callable[[], tuple[SourceInfo, Iterable]]) -> None:
        self.spec = spec
        self._cap: cv2.VideoCapture | None = None
        self._frames: Iterable | None = None
        if callable(spec):
            self.info, self._frames = spec()
            return
        text = str(spec).strip()
        if text.isdigit() or text.startswith("/dev/"):
            self._open_camera(int(text) if text.isdigit() else text)
            return
        path = Path(text)
        if not path.exists():
            raise ImageError(f"the source {text} is neither a camera index, a device nor an "
                             "existing video file or folder of frames")
        stream = FrameStream(path)
        self._stream = stream
        self.info = SourceInfo(path.name, "folder" if path.is_dir() else "video",
                               tuple(stream.size), stream.fps, stream.count)
        self._frames = stream

    def _open_camera(self, device: int | str) -> None:
        cap = cv2.VideoCapture(device)
        if not cap.isOpened():
            cap.release()
            raise CourtsideError(f"camera {device} could not be opened; check that it is "
                                 "plugged in and not in use by another program")
        ok, frame = cap.read()
        if not ok or frame is None:
            cap.release()
            raise CourtsideError(f"camera {device} opened but delivers no frame")
        fps = cap.get(cv2.CAP_PROP_FPS)
        self._cap = cap
        self.info = SourceInfo(f"camera {device}", "camera",
                               (int(frame.shape[1]), int(frame.shape[0])),
                               float(fps) if fps and fps > 0 else None, None)

    @property
    def paces_itself(self) -> bool:
        """A camera delivers frames at its own rate (it is never paced here)."""
        return self.info.kind == "camera"

    def frames(self, fps: float, t0: float | None = None) -> Iterator[tuple[int, np.ndarray]]:
        """``(slot, BGR frame)``: a file's or folder's own slots, a camera's from the time
        each frame arrived, ``fps`` frames a second since ``t0`` (``time.monotonic()``; the
        session gives both cameras the same one, so that their slots share a clock). A
        camera's frames read before ``t0`` are left out."""
        if self._cap is None:
            yield from self._frames  # type: ignore[misc]
            return
        t0 = time.monotonic() if t0 is None else float(t0)
        last = -1                   # (the frame read when it was opened is stale by now)
        while True:
            ok, frame = self._cap.read()
            if not ok or frame is None:
                return
            slot = round((time.monotonic() - t0) * fps)
            if slot < 0:
                continue
            slot = max(slot, last + 1)
            last = slot
            yield slot, frame

    @property
    def truncation(self) -> str | None:
        """A video that ended before its header says: what is wrong with it."""
        stream = getattr(self, "_stream", None)
        return getattr(stream, "truncation", None)

    def close(self) -> None:
        if self._cap is not None:
            self._cap.release()
            self._cap = None


class PacedFeed:
    """A source read on its own thread, paced and with drops (see the module).

    Parameters
    ----------
    source : LiveSource
    fps : float
        The rate a file or folder is played at with ``pace="realtime"``.
    pace : {"realtime", "asap"}
    start_at : float
        ``time.monotonic()`` at which slot 0 is due (both cameras share it).
    max_lag_s : float
    tap : callable, optional
        ``tap(slot, arrival, frame)`` for every frame read, dropped or not, on the reading
        thread (the recorder's :meth:`~.recording.Recorder.offer`).
    """

    def __init__(self, source: LiveSource, fps: float, *, pace: str = "realtime",
                 start_at: float | None = None, max_lag_s: float = MAX_LAG_S,
                 tap: Callable[[int, float, np.ndarray], None] | None = None) -> None:
        if pace not in PACES:
            raise CourtsideError(f"--pace is 'realtime' or 'asap', got {pace!r}")
        self.source, self.fps, self.pace = source, float(fps), pace
        self.start_at = time.monotonic() if start_at is None else float(start_at)
        self.max_lag_s = float(max_lag_s)
        self.tap = tap
        self.capacity = max(round(max_lag_s * fps), 2)
        self._queue: deque[tuple[int, float, np.ndarray]] = deque()
        self._cond = threading.Condition()
        self._dropped: list[int] = []
        self._ended = False
        self._stop = False
        self.error: str | None = None
        self.stopped_reason: str | None = None
        self._thread = threading.Thread(target=self._run, name="live-reader", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        paced = self.pace == "realtime" and not self.source.paces_itself
        try:
            for slot, frame in self.source.frames(self.fps, self.start_at):
                if self._stop:
                    break
                if paced:
                    wait = self.start_at + slot / self.fps - time.monotonic()
                    if wait > 0:
                        time.sleep(wait)
                arrival = time.monotonic()
                if self.tap is not None:
                    self.tap(int(slot), arrival, frame)
                with self._cond:
                    if self.pace == "asap" and not self.source.paces_itself:
                        while len(self._queue) >= self.capacity and not self._stop:
                            self._cond.wait(0.05)
                        arrival = time.monotonic()     # (it arrives when taken in)
                    elif len(self._queue) >= self.capacity:
                        self._dropped.append(self._queue.popleft()[0])
                    self._queue.append((int(slot), arrival, frame))
                    self._cond.notify_all()
            if self.source.paces_itself and not self._stop:
                self.stopped_reason = f"{self.source.info.name} stopped delivering frames"
        except CourtsideError as exc:
            self.error = str(exc)
        except Exception as exc:  # a bug or a driver failure: report it, do not hang
            self.error = f"reading {self.source.info.name} failed: {exc!r}"
        finally:
            with self._cond:
                self._ended = True
                self._cond.notify_all()

    def take(self, most: int, timeout: float = 0.05) -> list[tuple[int, float, np.ndarray]]:
        """Up to ``most`` waiting frames, oldest first, ``(slot, arrival, frame)``; waits up
        to ``timeout`` for the first. Empty when none came (or the source ended)."""
        with self._cond:
            if not self._queue and not self._ended:
                self._cond.wait(timeout)
            out = [self._queue.popleft() for _ in range(min(most, len(self._queue)))]
            self._cond.notify_all()
            return out

    @property
    def waiting(self) -> int:
        """Frames waiting for the detector."""
        return len(self._queue)

    def take_dropped(self) -> list[int]:
        """The slots dropped since the last call."""
        with self._cond:
            out, self._dropped = self._dropped, []
            return out

    @property
    def ended(self) -> bool:
        """The source has no more frames and none is waiting."""
        with self._cond:
            return self._ended and not self._queue

    def stop(self) -> None:
        with self._cond:
            self._stop = True
            self._cond.notify_all()
        self._thread.join(timeout=2.0)
