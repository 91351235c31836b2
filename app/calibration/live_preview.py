"""The capture step's live preview: frames from a camera or a video at the display rate,
the board detected on a worker, and the auto-capture state machine of ``core`` deciding
when a steady board in a new pose is captured."""

from __future__ import annotations

import time

from PySide6.QtCore import QObject, QTimer, Signal

from courtside.core.board.detection import detect_corners_fast
from courtside.core.capture.auto_capture import AutoCapture
from courtside.core.errors import CourtsideError

from ..task_runner import TaskRunner
from ..worker import Worker


class LivePreview(QObject):
    """Pulls frames from a source at the display rate, detects the board on a worker (one
    at a time: frames that arrive meanwhile are dropped, never queued), and feeds the
    auto-capture state machine.

    Parameters
    ----------
    board : BoardSpec
    source : object
        With ``read() -> ndarray or None`` (None: the source ended) and ``close()``.
    tasks : TaskRunner
        Where the detections run.
    interval_ms : int
        The display period.
    """

    frame = Signal(object, object)        # image, Detection or None
    captured = Signal(object, object)     # image, corners
    stopped = Signal(str)                 # reason
    advice = Signal(str)

    def __init__(self, board, source, tasks: TaskRunner, *, interval_ms: int = 33) -> None:
        super().__init__()
        self.board = board
        self.source = source
        self.tasks = tasks
        self.auto = None  # made at the first frame, when the image size is known
        self.timer = QTimer(self)
        self.timer.setInterval(interval_ms)
        self.timer.timeout.connect(self._tick)
        self._busy = False
        self._last = None
        self._worker: Worker | None = None
        self.auto_capture = True
        self.frames_shown = 0
        self.detections_done = 0
        self.frames_dropped = 0
        self.t0 = time.monotonic()

    def start(self) -> None:
        self.t0 = time.monotonic()
        self.timer.start()

    def stop(self, reason: str = "stopped") -> None:
        if self.timer.isActive():
            self.timer.stop()
            try:
                self.source.close()
            finally:
                self.stopped.emit(reason)

    def _tick(self) -> None:
        try:
            img = self.source.read()
        except CourtsideError as exc:
            self.stop(str(exc))
            return
        if img is None:
            self.stop("the source ended or was unplugged")
            return
        self.frames_shown += 1
        self.frame.emit(img, self._last)
        if self._busy:
            self.frames_dropped += 1
            return
        self._busy = True
        w = Worker(detect_corners_fast, img, self.board, pass_callbacks=False)
        w.signals.finished.connect(lambda det, img=img: self._detected(img, det))
        w.signals.failed.connect(lambda _m: self._free())
        w.signals.cancelled.connect(self._free)
        self._worker = w
        self.tasks.start(w, label="live preview detection")

    def _free(self) -> None:
        self._busy = False

    def _detected(self, img, det) -> None:
        self._busy = False
        self.detections_done += 1
        self._last = det
        if not self.timer.isActive():
            return
        if self.auto is None:
            self.auto = AutoCapture(self.board, (img.shape[1], img.shape[0]))
        decision = self.auto.feed(time.monotonic(), det.corners if det.found else None)
        self.advice.emit(decision.reason)
        if self.auto_capture and decision.capture and det.found:
            self.captured.emit(img, det.corners)

    def rates(self) -> tuple[float, float]:
        """Frames shown and detections done per second since the start."""
        dt = max(time.monotonic() - self.t0, 1e-6)
        return self.frames_shown / dt, self.detections_done / dt
