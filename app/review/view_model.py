"""The review workspace's view-model: the loaded rig, videos and track, the current frame,
and everything derived from them once (by ``core``) for the views to draw.

Frames come from the inputs' :class:`~courtside.core.review.frames.FrameReader` s, which cache
recent frames and are safe to share between the player (GUI thread) and the read-ahead,
which runs on the ``prefetch`` lane of the application's
:class:`~courtside.app.task_runner.TaskRunner`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from PySide6.QtCore import QObject, Signal

from courtside.core.review.closeup import BounceCloseup, bounce_closeup
from courtside.core.review.detections import FrameCandidates
from courtside.core.review.health import TRACKED, frame_status, health_stretches
from courtside.core.review.inputs import ReviewInputs
from courtside.core.review.overlays import court_polylines_px, point_speeds, track_px

from ..task_runner import TaskRunner

PREFETCH = 6   # frames read ahead of the one shown, in the direction of travel
COURT_STEP_M = 0.25   # sampling of the court lines: lens curvature is smooth at this scale


@dataclass(frozen=True)
class CameraView:
    """What one camera's view draws, computed once per session."""

    name: str
    court_px: tuple[np.ndarray, ...]
    track_px: np.ndarray        # (N, 2), one per track point


class ReviewModel(QObject):
    """State of one review: inputs, derived overlays, the current frame and bounce.

    Parameters
    ----------
    parent : QObject, optional
    tasks : TaskRunner, optional
        Whose ``prefetch`` lane reads frames ahead (the main window's; without one the
        model has a runner of its own).
    """

    loaded = Signal()
    frameChanged = Signal(int)
    candidatesChanged = Signal()
    bounceSelected = Signal(int)

    def __init__(self, parent: QObject | None = None, *, tasks: TaskRunner | None = None
                 ) -> None:
        super().__init__(parent)
        self.tasks = tasks if tasks is not None else TaskRunner(self)
        self._closed = False
        self.inputs: ReviewInputs | None = None
        self.frame = 0
        self.n_frames = 0
        self.bounce_index = -1
        self.candidates: FrameCandidates | None = None
        self.views: tuple[CameraView, ...] = ()
        self.closeups: tuple[BounceCloseup, ...] = ()
        self.bounce_frames: tuple[int, ...] = ()
        self.status = np.zeros(0, np.uint8)
        self.stretches: list = []
        self.point_frames = np.zeros(0, int)
        self.xyz = np.zeros((0, 3))
        self.speeds = np.zeros(0)
        self._point_of: dict[int, int] = {}
        self._direction = 1

    # ------------------------------------------------------------------ loading
    def set_inputs(self, inputs: ReviewInputs, candidates: FrameCandidates | None = None
                   ) -> None:
        """Adopt a review's inputs and derive what the views draw."""
        self.inputs = inputs
        self.candidates = candidates
        rig, track = inputs.rig, inputs.track
        last = max(int(inputs.left.last_slot), int(inputs.right.last_slot))
        self.n_frames = last + 1
        if track is not None and track.points:
            self.xyz = np.array([p.xyz for p in track.points], float)
            self.point_frames = np.array([p.frame for p in track.points], int)
            self.speeds = np.asarray(point_speeds(track), float)
        else:
            self.xyz, self.point_frames, self.speeds = np.zeros((0, 3)), np.zeros(0, int), \
                np.zeros(0)
        self._point_of = {int(f): k for k, f in enumerate(self.point_frames.tolist())}
        self.views = tuple(
            CameraView(cam.name, tuple(court_polylines_px(cam, step_m=COURT_STEP_M)),
                       track_px(self.xyz, cam) if len(self.xyz) else np.zeros((0, 2)))
            for cam in rig.cameras[:2])
        if track is not None:
            self.closeups = tuple(bounce_closeup(b) for b in track.bounces)
            self.bounce_frames = tuple(round(b.t * track.fps) for b in track.bounces)
            self.status = frame_status(track, self.n_frames)
            self.stretches = list(health_stretches(track, self.n_frames))
        else:
            self.closeups, self.bounce_frames = (), ()
            self.status = np.full(self.n_frames, 1, np.uint8)
            self.stretches = []
        self.frame = -1
        self.bounce_index = -1
        self.loaded.emit()
        first = self.bounce_frames[0] if self.bounce_frames else int(
            min(inputs.left.slots[0], inputs.right.slots[0]))
        self.set_frame(first)
        if self.closeups:
            self.select_bounce(0)

    def set_candidates(self, candidates: FrameCandidates) -> None:
        self.candidates = candidates
        self.candidatesChanged.emit()

    @property
    def fps(self) -> float:
        if self.inputs is None:
            return 0.0
        if self.inputs.track is not None:
            return float(self.inputs.track.fps)
        return float(self.inputs.left.fps or self.inputs.right.fps or 0.0)

    # ------------------------------------------------------------------ frames
    def set_frame(self, frame: int) -> None:
        if self.inputs is None:
            return
        frame = int(np.clip(frame, 0, max(self.n_frames - 1, 0)))
        if frame == self.frame:
            return
        self._direction = 1 if frame >= self.frame else -1
        self.frame = frame
        self.frameChanged.emit(frame)
        self._prefetch(frame)

    def step(self, delta: int) -> None:
        self.set_frame(self.frame + int(delta))

    def images(self, frame: int | None = None) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Both cameras' BGR frames at ``frame`` (None where a camera has no such frame)."""
        f = self.frame if frame is None else int(frame)
        return self._read(0, f), self._read(1, f)

    def _read(self, cam: int, frame: int) -> np.ndarray | None:
        if self.inputs is None:
            return None
        return (self.inputs.left, self.inputs.right)[cam].read(frame)

    def _prefetch(self, frame: int) -> None:
        """Read the next frames in the direction of travel into the readers' caches."""
        if self.inputs is None or self._closed:
            return
        ahead = [frame + self._direction * k for k in range(1, PREFETCH + 1)]
        for reader in (self.inputs.left, self.inputs.right):
            todo = [f for f in ahead if 0 <= f < self.n_frames and not reader.is_cached(f)]
            if todo:
                # one job per camera: decoding releases the GIL, so both decode at once
                self.tasks.submit(lambda r=reader, todo=todo: [r.read(f) for f in todo],
                                  lane="prefetch", label=f"read ahead {reader.path.name}")

    # ------------------------------------------------------------------ track
    def point_index(self, frame: int | None = None) -> int | None:
        """Index of the track point at ``frame`` (the current one by default), or None."""
        return self._point_of.get(self.frame if frame is None else int(frame))

    def status_text(self, frame: int | None = None) -> str:
        """Why there is no clean point at ``frame`` ("" when tracked)."""
        f = self.frame if frame is None else int(frame)
        if not (0 <= f < len(self.status)) or self.status[f] == TRACKED:
            return ""
        for s in self.stretches:
            if s.first_frame <= f <= s.last_frame:
                return s.text
        return "no 3D point at this frame"

    # ------------------------------------------------------------------ bounces
    def select_bounce(self, index: int) -> None:
        if not (0 <= index < len(self.closeups)):
            return
        self.bounce_index = int(index)
        self.bounceSelected.emit(self.bounce_index)

    def jump_bounce(self, direction: int) -> None:
        """Go to the next (+1) or previous (-1) bounce from the current frame."""
        frames = self.bounce_frames
        if not frames:
            return
        if direction > 0:
            later = [k for k, f in enumerate(frames) if f > self.frame]
            k = later[0] if later else None
        else:
            earlier = [k for k, f in enumerate(frames) if f < self.frame]
            k = earlier[-1] if earlier else None
        if k is not None:
            self.select_bounce(k)
            self.set_frame(frames[k])

    def close(self) -> None:
        """Stop reading ahead (reads already running finish)."""
        self._closed = True
        self.tasks.drop_queued("prefetch")
