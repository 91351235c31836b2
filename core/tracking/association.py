"""Stereo association: which candidate in the left view is the same ball as which in the
right view, frame by frame.

A pair is plausible when the right candidate lies near the epipolar line of the left one
(symmetric epipolar distance in undistorted pixels) and the triangulated point continues the
track (close to the position predicted from the previous points). Each frame keeps the pair
with the best combined cost, or none when no pair is plausible, so a distractor seen by one
camera only never becomes a 3D point.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..epipolar import fundamental_matrix, symmetric_epipolar_distance
from ..rig import Rig


@dataclass(frozen=True)
class StereoMatch:
    """The chosen pair of one frame."""

    frame: int
    left: int    # index into the left candidates
    right: int   # index into the right candidates
    epipolar_px: float


class StereoAssociator:
    """Pairs candidates of synchronized frames.

    Parameters
    ----------
    rig : Rig
        The calibrated pair (its first two cameras).
    max_epipolar_px : float
        Pairs farther than this from each other's epipolar lines are not the same ball.
    max_jump_m : float
        The most the ball may move between consecutive matched frames (60 m/s at 340 fps
        is 0.18 m per frame; the default allows a few dropped frames).
    """

    def __init__(self, rig: Rig, *, max_epipolar_px: float = 3.0, max_jump_m: float = 0.6):
        a, b = rig.cameras[0], rig.cameras[1]
        self.left_cam, self.right_cam = a.camera, b.camera
        self.F = fundamental_matrix(a.camera, b.camera, rig.R_right_left, rig.t_right_left)
        self.rig = rig
        self.max_epipolar_px = max_epipolar_px
        self.max_jump_m = max_jump_m
        self._last: tuple[int, np.ndarray] | None = None  # (frame, xyz)
        self._prev: tuple[int, np.ndarray] | None = None

    def match(self, frame: int, left_uv: np.ndarray, right_uv: np.ndarray,
              left_score: Sequence[float] | None = None,
              right_score: Sequence[float] | None = None) -> StereoMatch | None:
        """The best pair of this frame's candidates, or None.

        Parameters
        ----------
        left_uv, right_uv : ndarray, shape (N, 2) and (M, 2)
            Candidate centres (distorted pixels).
        left_score, right_score : sequence of float, optional
            Detector scores in [0, 1]; better-looking candidates win ties.
        """
        from ..triangulate import triangulate

        left_uv = np.asarray(left_uv, float).reshape(-1, 2)
        right_uv = np.asarray(right_uv, float).reshape(-1, 2)
        if not len(left_uv) or not len(right_uv):
            return None
        li, ri = np.meshgrid(np.arange(len(left_uv)), np.arange(len(right_uv)), indexing="ij")
        li, ri = li.ravel(), ri.ravel()
        ul = self.left_cam.undistort_pixels(left_uv)[li]
        ur = self.right_cam.undistort_pixels(right_uv)[ri]
        epi = symmetric_epipolar_distance(self.F, ul, ur)
        ok = epi <= self.max_epipolar_px
        if not ok.any():
            return None
        li, ri, epi = li[ok], ri[ok], epi[ok]
        cost = epi / self.max_epipolar_px
        if left_score is not None and right_score is not None:
            ls = np.asarray(left_score, float)[li]
            rs = np.asarray(right_score, float)[ri]
            cost = cost + (2.0 - ls - rs)
        if self._last is not None:
            pts = triangulate(left_uv[li], right_uv[ri], self.rig, method="dlt").points
            f_last, x_last = self._last
            gap = max(frame - f_last, 1)
            predicted = x_last
            if self._prev is not None:
                f_prev, x_prev = self._prev
                predicted = x_last + (x_last - x_prev) * gap / max(f_last - f_prev, 1)
            jump = np.linalg.norm(pts - predicted, axis=1)
            allowed = self.max_jump_m * min(gap, 10)
            near = jump <= allowed
            if near.any():
                li, ri, epi, cost, pts = li[near], ri[near], epi[near], cost[near], pts[near]
                cost = cost + jump[near] / allowed
            elif gap < 5:
                return None
        k = int(np.argmin(cost))
        return StereoMatch(frame, int(li[k]), int(ri[k]), float(epi[k]))

    def accept(self, frame: int, xyz: np.ndarray) -> None:
        """Record the triangulated point of an accepted match (for the continuity test)."""
        self._prev = self._last
        self._last = (frame, np.asarray(xyz, float))

    def reset(self) -> None:
        self._last = self._prev = None
