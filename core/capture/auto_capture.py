"""Automatic capture: take a view when the board has been held still in a new pose.

:class:`AutoCapture` is a small state machine fed with the detections of a live stream,
one frame at a time, with the frame's time. It has no thread, clock or camera of its own,
so the same code runs under a GUI timer, in a script over a video file and in a test.

A frame is captured when

1. the board is in view;
2. it is *novel*: for every earlier capture, either the mean displacement of the corners
   exceeds ``novelty`` times the image diagonal, or the board's tilt differs by more than
   ``novelty_tilt_deg`` (the tilt is read from the board's homography with a nominal
   camera, focal length = image width, so it needs no calibration);
3. it is *steady*: the RMS displacement of the corners from where they were when the
   board came to rest has stayed under ``steady_px`` for ``steady_s`` seconds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..board.spec import BoardSpec
from ..calibration.zhang import board_homography, pose_from_homography
from ..errors import CalibrationError, CourtsideError


@dataclass(frozen=True)
class AutoCaptureConfig:
    """Thresholds of :class:`AutoCapture`.

    Attributes
    ----------
    steady_px : float
        Largest RMS corner motion, pixels, that still counts as held still.
    steady_s : float
        How long the board must be held still, seconds.
    novelty : float
        Smallest mean corner displacement from every earlier capture, as a fraction of the
        image diagonal, for a pose to count as new by position.
    novelty_tilt_deg : float
        Smallest change of the board's plane orientation, degrees, for a pose to count as
        new by tilt.
    """

    steady_px: float = 1.5
    steady_s: float = 0.4
    novelty: float = 0.10
    novelty_tilt_deg: float = 10.0

    def __post_init__(self) -> None:
        if not (self.steady_px > 0 and self.steady_s >= 0 and self.novelty >= 0
                and self.novelty_tilt_deg >= 0):
            raise CourtsideError(
                "auto-capture thresholds must be positive: got steady_px="
                f"{self.steady_px}, steady_s={self.steady_s}, novelty={self.novelty}, "
                f"novelty_tilt_deg={self.novelty_tilt_deg}")


@dataclass(frozen=True)
class CaptureDecision:
    """What to do with one frame.

    Attributes
    ----------
    capture : bool
        Take this frame (it has been recorded as a capture already).
    reason : str
        For the user: ``"steady and new: capturing"``, ``"hold still"`` ...,
        ``"move to a new pose: too close to capture 3"``, ``"no board in view"``.
    steady_for_s : float
        How long the board has been still.
    motion_px : float
        RMS corner motion since the board came to rest (NaN without a board).
    nearest_capture : int or None
        1-based number of the most similar earlier capture.
    n_captured : int
        Captures so far, this one included.
    """

    capture: bool
    reason: str
    steady_for_s: float
    motion_px: float
    nearest_capture: int | None
    n_captured: int


def _normal(grid_xy: np.ndarray, corners: np.ndarray, K: np.ndarray) -> np.ndarray | None:
    """Unit normal of the board plane in the (nominal) camera frame, from its homography."""
    try:
        R, _ = pose_from_homography(K, board_homography(grid_xy, corners))
    except (CalibrationError, np.linalg.LinAlgError):
        return None
    n = R[:, 2]
    return n if n[2] >= 0 else -n


class AutoCapture:
    """Decide frame by frame when to capture a view of the board.

    Parameters
    ----------
    board : BoardSpec
        The board, for the corner grid of the homography.
    image_size : tuple of int
        ``(width, height)``.
    config : AutoCaptureConfig, optional
    """

    def __init__(self, board: BoardSpec, image_size: tuple[int, int],
                 config: AutoCaptureConfig | None = None) -> None:
        self.board = board
        self.image_size = (int(image_size[0]), int(image_size[1]))
        self.config = config or AutoCaptureConfig()
        w, h = self.image_size
        self._diagonal = float(np.hypot(w, h))
        self._K = np.array([[w, 0.0, (w - 1) / 2], [0.0, w, (h - 1) / 2], [0.0, 0.0, 1.0]])
        self._grid = board.object_points()[:, :2]
        self._captures: list[tuple[np.ndarray, np.ndarray | None]] = []
        self._anchor: np.ndarray | None = None
        self._since = 0.0
        self._last_t: float | None = None

    @property
    def captures(self) -> tuple[np.ndarray, ...]:
        """The corners of each capture, shape (N, 2), in order."""
        return tuple(c for c, _ in self._captures)

    def reset(self) -> None:
        """Forget the captures and the motion history."""
        self._captures.clear()
        self._anchor = None
        self._last_t = None

    def add_capture(self, corners: np.ndarray) -> None:
        """Record a capture made by other means (a button), so it counts for novelty."""
        c = self._check(corners)
        self._captures.append((c, _normal(self._grid, c, self._K)))

    def forget(self, index: int) -> None:
        """Drop capture ``index`` (0-based), e.g. when the user deletes that view."""
        del self._captures[index]

    def _check(self, corners: np.ndarray) -> np.ndarray:
        c = np.asarray(corners, float)
        if c.shape != (self.board.n_corners, 2):
            raise CourtsideError(
                f"expected {self.board.n_corners} corners of shape (N, 2) for a "
                f"{self.board.cols}x{self.board.rows} board, got shape {c.shape}")
        return c

    def _nearest(self, corners: np.ndarray, normal: np.ndarray | None
                 ) -> tuple[bool, int | None]:
        """Whether the pose is new, and the 1-based number of the most similar capture."""
        if not self._captures:
            return True, None
        cfg = self.config
        best, best_d = None, np.inf
        novel = True
        for k, (c, n) in enumerate(self._captures):
            d = float(np.mean(np.linalg.norm(corners - c, axis=1))) / self._diagonal
            if normal is not None and n is not None:
                tilt = float(np.degrees(np.arccos(np.clip(normal @ n, -1.0, 1.0))))
            else:
                tilt = 0.0
            if d < best_d:
                best, best_d = k + 1, d
            if d <= cfg.novelty and tilt <= cfg.novelty_tilt_deg:
                novel = False
        return novel, best

    def feed(self, t: float, corners: np.ndarray | None) -> CaptureDecision:
        """Take one frame's detection.

        Parameters
        ----------
        t : float
            The frame's time, seconds (any origin; must not go backwards).
        corners : ndarray, shape (N, 2), or None
            The detected corners in :class:`BoardSpec` order, or None when the board was
            not found.

        Returns
        -------
        CaptureDecision
        """
        t = float(t)
        if self._last_t is not None and t < self._last_t:
            raise CourtsideError(f"frame time went backwards ({t} s after {self._last_t} s); "
                                 "feed frames in order")
        self._last_t = t
        n = len(self._captures)
        if corners is None:
            self._anchor = None
            return CaptureDecision(False, "no board in view", 0.0, float("nan"), None, n)
        c = self._check(corners)
        if not np.all(np.isfinite(c)):
            self._anchor = None
            return CaptureDecision(False, "no board in view", 0.0, float("nan"), None, n)
        cfg = self.config
        if self._anchor is None:  # the board has just appeared
            self._anchor, self._since, motion = c, t, 0.0
        else:
            motion = float(np.sqrt(np.mean(np.sum((c - self._anchor) ** 2, axis=1))))
            if motion >= cfg.steady_px:  # it moved: rest starts again from here
                self._anchor, self._since = c, t
        steady_for = t - self._since
        normal = _normal(self._grid, c, self._K)
        novel, nearest = self._nearest(c, normal)
        if not novel:
            return CaptureDecision(False, f"move to a new pose: too close to capture {nearest}",
                                   steady_for, motion, nearest, n)
        if steady_for < cfg.steady_s:
            left = cfg.steady_s - steady_for
            return CaptureDecision(False, f"hold still ({left:.1f} s more)", steady_for,
                                   motion, nearest, n)
        self._captures.append((c, normal))
        self._anchor, self._since = c, t
        return CaptureDecision(True, "steady and new: capturing", steady_for, motion, nearest,
                               n + 1)
