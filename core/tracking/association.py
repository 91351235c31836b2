"""Stereo association: which candidate in the left view is the same ball as which in the
right view, frame by frame, and the triangulated point of the chosen pair.

A pair is plausible when the right candidate lies near the epipolar line of the left one
(symmetric epipolar distance in undistorted pixels), its optimal triangulation reprojects
within ``max_reproj_px`` in both views, and the point continues the track (close to the
position extrapolated from the last two accepted points). Each frame keeps the plausible
pair of lowest combined cost, or none, so a distractor seen by one camera only never
becomes a 3D point.

Frames are handled in batches: undistortion, epipolar distances and the triangulation of
every candidate pair of a batch are single vectorized calls; only the continuity choice,
which depends on the previous frame's answer, runs frame by frame over precomputed arrays.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..geometry.epipolar import fundamental_matrix, symmetric_epipolar_distance
from ..geometry.rig import Rig
from ..geometry.triangulate import triangulate
from .detection import Candidate

NO_BALL = "no ball seen by either camera"
NO_EPIPOLAR = "no candidate pair agrees with the epipolar geometry"
HIGH_REPROJ = "reprojection error too high"
OFF_TRACK = "no candidate pair continues the track"


def seen_by_one(side: str) -> str:
    return f"the ball was seen by the {side} camera only"


def dropped_by(side: str) -> str:
    return f"the {side} camera dropped this frame"


@dataclass(frozen=True)
class FrameAssociation:
    """What one frame pair gave.

    Attributes
    ----------
    frame : int
    left, right : int
        Indices of the chosen candidates (-1 when there is no pair).
    xyz : ndarray, shape (3,) or None
        The triangulated ball centre in the rig's world frame, m.
    reproj_px : ndarray, shape (2,) or None
        Its reprojection error in the left and right view, px.
    epipolar_px : float
        Symmetric epipolar distance of the pair (NaN without a pair).
    reason : str
        Why there is no point ("" when there is one).
    """

    frame: int
    left: int
    right: int
    xyz: np.ndarray | None
    reproj_px: np.ndarray | None
    epipolar_px: float
    reason: str


class StereoAssociator:
    """Pairs candidates of synchronized frames and triangulates the chosen pair.

    Parameters
    ----------
    rig : Rig
        The calibrated pair (its first two cameras).
    max_epipolar_px : float
        Pairs farther than this from each other's epipolar lines are not the same ball.
    max_reproj_px : float
        Pairs whose optimal triangulation reprojects farther than this in either view are
        rejected.
    max_jump_m : float
        The most the ball may move between consecutive matched frames, beyond the
        extrapolated position (60 m/s at 340 fps is 0.18 m per frame; the default allows a
        few dropped frames and hits).
    """

    def __init__(self, rig: Rig, *, max_epipolar_px: float = 3.0, max_reproj_px: float = 3.0,
                 max_jump_m: float = 0.6) -> None:
        a, b = rig.cameras[0], rig.cameras[1]
        self.left_cam, self.right_cam = a.camera, b.camera
        self.F = fundamental_matrix(a.camera, b.camera, rig.R_right_left, rig.t_right_left)
        self.rig = rig
        self.max_epipolar_px = float(max_epipolar_px)
        self.max_reproj_px = float(max_reproj_px)
        self.max_jump_m = float(max_jump_m)
        self._last: tuple[int, np.ndarray] | None = None  # (frame, xyz)
        self._prev: tuple[int, np.ndarray] | None = None

    def reset(self) -> None:
        """Forget the track (after a cut)."""
        self._last = self._prev = None

    def associate(self, frames: Sequence[int],
                  left: Sequence[Sequence[Candidate] | None],
                  right: Sequence[Sequence[Candidate] | None]) -> list[FrameAssociation]:
        """Choose and triangulate the ball's pair in each of a batch of frames.

        Parameters
        ----------
        frames : sequence of int, length K
            Frame indices, increasing.
        left, right : sequence of K candidate lists
            Each frame's candidates per camera (best first); ``None`` where that camera
            dropped the frame.

        Returns
        -------
        list of FrameAssociation, length K
        """
        k_frames = len(frames)
        if not (len(left) == len(right) == k_frames):
            raise ValueError("frames, left and right must have the same length")
        pl, pr, pf = _pair_indices(left, right)
        uv_l = _centres(left)
        uv_r = _centres(right)
        sc_l = _scores(left)
        sc_r = _scores(right)
        n_pairs = len(pl)
        epi = np.full(n_pairs, np.inf)
        xyz = np.full((n_pairs, 3), np.nan)
        reproj = np.full((n_pairs, 2), np.inf)
        if n_pairs:
            xl = self.left_cam.undistort_normalized(uv_l)
            xr = self.right_cam.undistort_normalized(uv_r)
            epi = symmetric_epipolar_distance(self.F, self.left_cam.undistorted_pixels(xl)[pl],
                                              self.right_cam.undistorted_pixels(xr)[pr])
            ok = epi <= self.max_epipolar_px
            if ok.any():
                tri = triangulate(uv_l[pl[ok]], uv_r[pr[ok]], self.rig,
                                  normalized=(xl[pl[ok]], xr[pr[ok]]))
                xyz[ok] = tri.points
                reproj[ok] = np.where(np.isfinite(tri.reprojection_px),
                                      tri.reprojection_px, np.inf)
        cost = epi / self.max_epipolar_px + (2.0 - sc_l[pl] - sc_r[pr])
        plausible = (epi <= self.max_epipolar_px)
        fits = plausible & np.all(reproj <= self.max_reproj_px, axis=1)
        bounds = np.searchsorted(pf, np.arange(k_frames + 1))
        off_l = np.concatenate([[0], np.cumsum([len(c or ()) for c in left])])
        off_r = np.concatenate([[0], np.cumsum([len(c or ()) for c in right])])
        out: list[FrameAssociation] = []
        for k, frame in enumerate(frames):
            a, b = bounds[k], bounds[k + 1]
            reason = ""
            if left[k] is None or right[k] is None:
                reason = dropped_by("left" if left[k] is None else "right")
            elif not left[k] and not right[k]:
                reason = NO_BALL
            elif not left[k] or not right[k]:
                reason = seen_by_one("right" if not left[k] else "left")
            elif not plausible[a:b].any():
                reason = NO_EPIPOLAR
            elif not fits[a:b].any():
                reason = HIGH_REPROJ
            if reason:
                out.append(FrameAssociation(int(frame), -1, -1, None, None, float("nan"),
                                            reason))
                continue
            idx = np.flatnonzero(fits[a:b]) + a
            chosen = self._choose(int(frame), idx, xyz, cost)
            if chosen is None:
                out.append(FrameAssociation(int(frame), -1, -1, None, None, float("nan"),
                                            OFF_TRACK))
                continue
            self._prev, self._last = self._last, (int(frame), xyz[chosen])
            out.append(FrameAssociation(int(frame), int(pl[chosen] - off_l[k]),
                                        int(pr[chosen] - off_r[k]), xyz[chosen].copy(),
                                        reproj[chosen].copy(), float(epi[chosen]), ""))
        return out

    def _choose(self, frame: int, idx: np.ndarray, xyz: np.ndarray, cost: np.ndarray
                ) -> int | None:
        """The pair (an index into the batch's pairs) that best continues the track."""
        c = cost[idx]
        if self._last is not None:
            f_last, x_last = self._last
            gap = max(frame - f_last, 1)
            predicted = x_last
            if self._prev is not None:
                f_prev, x_prev = self._prev
                predicted = x_last + (x_last - x_prev) * gap / max(f_last - f_prev, 1)
            jump = np.linalg.norm(xyz[idx] - predicted, axis=1)
            allowed = self.max_jump_m * min(gap, 10)
            near = jump <= allowed
            if near.any():
                idx, c = idx[near], c[near] + jump[near] / allowed
            elif gap < 5:
                return None   # a short break cannot jump that far: a distractor
            # after a longer break a new track may start anywhere
        return int(idx[int(np.argmin(c))])


def _pair_indices(left, right) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every (left, right) candidate combination of each frame, as indices into the
    batch's flattened candidate lists, and the frame of each, in frame order."""
    pl, pr, pf = [], [], []
    ol = orr = 0
    for k, (cl, cr) in enumerate(zip(left, right, strict=True)):
        nl, nr = len(cl or ()), len(cr or ())
        if nl and nr:
            pl.append(np.repeat(np.arange(ol, ol + nl), nr))
            pr.append(np.tile(np.arange(orr, orr + nr), nl))
            pf.append(np.full(nl * nr, k))
        ol += nl
        orr += nr
    if not pl:
        e = np.empty(0, int)
        return e, e, e
    return np.concatenate(pl), np.concatenate(pr), np.concatenate(pf)


def _centres(lists) -> np.ndarray:
    return np.array([(c.u, c.v) for cands in lists for c in (cands or ())],
                    float).reshape(-1, 2)


def _scores(lists) -> np.ndarray:
    return np.array([c.score for cands in lists for c in (cands or ())], float)
