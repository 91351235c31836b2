"""The capture step's guidance, off the GUI thread: after each capture a quick default
calibration of the views so far gives the estimate from which ``core`` ranks the next
poses (:func:`courtside.core.capture.guidance.suggest_next_view`).

The calibration takes from a few milliseconds to a second, so it runs on the task
runner's worker; captures that arrive meanwhile are coalesced into one more run with the
latest views, and the result comes back through :attr:`GuidanceRunner.ready`.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from PySide6.QtCore import QObject, Signal

from courtside.core.board.detection import Detection
from courtside.core.board.spec import BoardSpec
from courtside.core.calibration.pipeline import calibrate
from courtside.core.capture.guidance import Guidance, suggest_next_view
from courtside.core.errors import CalibrationError
from courtside.core.progress import Cancelled, Progress, check

from ..task_runner import TaskRunner
from ..worker import Worker

log = logging.getLogger("courtside.capture")
MIN_VIEWS_FOR_ESTIMATE = 3


@dataclass(frozen=True)
class NextView:
    """Where to hold the board next, and the poses of the views so far.

    Attributes
    ----------
    guidance : Guidance
        ``core``'s ranking of the next poses, with its advice text.
    R_cam_board : tuple of ndarray, shape (3, 3), or None
        The views' orientations from the quick calibration (None with fewer than 3 views
        or when it failed): what the tilt summary counts.
    """

    guidance: Guidance
    R_cam_board: tuple[np.ndarray, ...] | None


def next_view(board: BoardSpec, image_size: tuple[int, int],
              detections: Sequence[Detection], *, progress: Progress | None = None,
              cancelled: Cancelled | None = None) -> NextView:
    """Worker body: a quick default calibration of ``detections`` (boards found), then the
    next view that most reduces the uncertainty of fx and cx.

    Parameters
    ----------
    board : BoardSpec
    image_size : tuple of int
        ``(width, height)`` of the camera's images.
    detections : sequence of Detection
        The views where the board was found.

    Returns
    -------
    NextView

    Raises
    ------
    CourtsideError
        When ``core`` cannot rank the next views (its message says why).
    """
    found = list(detections)
    kwargs: dict = {"corners": [d.corners for d in found]}
    poses = None
    if len(found) >= MIN_VIEWS_FOR_ESTIMATE:
        try:
            res = calibrate(found, board, image_size, method="default", cancelled=cancelled)
            kwargs = dict(camera=res.camera, corners=list(res.corners),
                          R_cam_board=list(res.R_cam_board),
                          t_cam_board=list(res.t_cam_board),
                          sigma_px=float(np.std(np.concatenate(res.residuals))))
            poses = tuple(res.R_cam_board)
        except CalibrationError:
            pass
    check(cancelled)
    return NextView(suggest_next_view(board, image_size, **kwargs), poses)


class GuidanceRunner(QObject):
    """Runs :func:`next_view` on the task runner, one at a time, newest request last.

    Signals
    -------
    ready(NextView)
        The guidance for the latest request (results of requests overtaken by a newer
        one are dropped).
    failed(str)
        ``core`` could not rank the next views: the message says why.
    """

    ready = Signal(object)
    failed = Signal(str)

    def __init__(self, tasks: TaskRunner, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.tasks = tasks
        self.worker: Worker | None = None
        self._pending: tuple | None = None
        self.runs = 0

    @property
    def running(self) -> bool:
        return self.worker is not None

    def request(self, board: BoardSpec, image_size: tuple[int, int],
                detections: Sequence[Detection]) -> None:
        """Compute the guidance for these views (now, or after the run in progress)."""
        self._pending = (board, tuple(image_size), tuple(detections))
        if self.worker is None:
            self._start_pending()

    def _start_pending(self) -> None:
        args, self._pending = self._pending, None
        if args is None:
            return
        w = Worker(next_view, *args)
        w.signals.finished.connect(lambda result: self._done(w, result))
        w.signals.failed.connect(lambda message: self._done(w, None, message))
        w.signals.cancelled.connect(lambda: self._done(w, None))
        self.worker = w
        self.runs += 1
        self.tasks.start(w, label="capture guidance")

    def _done(self, worker: Worker, result: NextView | None, message: str = "") -> None:
        if worker is not self.worker:
            return
        self.worker = None
        if self._pending is not None:      # overtaken: only the newest views count
            self._start_pending()
            return
        if result is not None:
            self.ready.emit(result)
        elif message.startswith("internal error"):    # a bug: logged whole, said short
            log.warning("capture guidance: %s", message)
            self.failed.emit("internal error: " + message.strip().splitlines()[-1])
        elif message:
            self.failed.emit(message)

    def cancel(self) -> None:
        """Forget the pending request and stop the running one."""
        self._pending = None
        if self.worker is not None:
            self.worker.cancel()
