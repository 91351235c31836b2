"""The whole-frame part of the cameras' time offset, from the ball candidates themselves.

Cameras that are not genlocked start their recordings at different moments. Before the
flights can be fitted (which then estimates the fraction, :mod:`.pixel_fit`), the frames must
be paired to within half a frame. For each candidate shift ``n`` (the right camera's frame
``i + n`` paired with the left camera's frame ``i``), every pair of frames is scored by the
smallest symmetric epipolar distance between their candidates: a moving ball seen at the same
instant lies on its epipolar line, seen at different instants it lies off it by the distance
it moved across the line. The shift is the one with the most consistent frames, counting
only frames that hold a *moving* candidate in both views (a ball at rest, such as a spare one
by the net post, agrees at every shift and says nothing).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..geometry.epipolar import fundamental_matrix, symmetric_epipolar_distance
from ..geometry.rig import Rig
from .detection import Candidate

CONSISTENT_PX = 2.0
"""A frame pair is consistent when two of its candidates lie this close to each other's
epipolar lines (undistorted px)."""
MAX_SHIFT_FRAMES = 60
"""Shifts searched each way (0.18 s at 340 fps; two hand-started recordings are further apart
than that and want a clap or a flash to align them first)."""
MOVED_PX = 1.0
"""A candidate is moving when no candidate of the camera's neighbouring frames lies closer."""
PAIR_BLOCK = 512
"""Left candidates scored at a time (each against the right ones within the shifts): about
60 000 pairs, a few MB."""


@dataclass(frozen=True)
class WholeOffset:
    """The chosen whole-frame shift and the evidence for it.

    Attributes
    ----------
    shift : int
        Right frame ``i + shift`` is paired with left frame ``i``.
    shifts : ndarray of int, shape (S,)
        The shifts tried.
    consistent : ndarray of int, shape (S,)
        Consistent frame pairs at each.
    runner_up : int
        The best count at a shift other than ``shift`` and its neighbours.
    """

    shift: int
    shifts: np.ndarray
    consistent: np.ndarray
    runner_up: int

    @property
    def ambiguous(self) -> bool:
        """The best shift is not clearly better than one two or more frames away."""
        best = int(self.consistent.max()) if self.consistent.size else 0
        return best == 0 or self.runner_up >= 0.8 * best


def _moving(found: Mapping[int, Sequence[Candidate]]) -> dict[int, np.ndarray]:
    """Per frame slot, the undistorted-later centres (K, 2) of the candidates that moved."""
    slots = sorted(found)
    out: dict[int, np.ndarray] = {}
    for s in slots:
        cands = found[s]
        if not cands:
            continue
        uv = np.array([(c.u, c.v) for c in cands], float)
        others = [np.array([(c.u, c.v) for c in found[q]], float)
                  for q in (s - 1, s + 1) if found.get(q)]
        if others:
            near = np.vstack(others)
            d = np.min(np.linalg.norm(uv[:, None] - near[None], axis=2), axis=1)
            uv = uv[d > MOVED_PX]
        if len(uv):
            out[s] = uv
    return out


def estimate_whole_offset(rig: Rig, left: Mapping[int, Sequence[Candidate]],
                          right: Mapping[int, Sequence[Candidate]], *,
                          max_shift: int = MAX_SHIFT_FRAMES) -> WholeOffset:
    """The shift that makes the most frame pairs epipolar-consistent (see the module).

    Parameters
    ----------
    rig : Rig
        Its first two cameras are the left and the right.
    left, right : mapping of int to sequence of Candidate
        Each camera's candidates by frame slot.
    max_shift : int
        Shifts ``-max_shift .. max_shift`` are tried.
    """
    a, b = rig.cameras[0], rig.cameras[1]
    F = fundamental_matrix(a.camera, b.camera, rig.R_right_left, rig.t_right_left)
    ml, mr = _moving(left), _moving(right)
    shifts = np.arange(-int(max_shift), int(max_shift) + 1)
    counts = np.zeros(shifts.size, int)
    if ml and mr:
        # every moving candidate once, undistorted, with its frame slot
        sl = np.concatenate([np.full(len(uv), s) for s, uv in ml.items()])
        ul = a.camera.undistort_pixels(np.vstack(list(ml.values())))
        sr = np.concatenate([np.full(len(uv), s) for s, uv in mr.items()])
        ur = b.camera.undistort_pixels(np.vstack(list(mr.values())))
        order = np.argsort(sr, kind="stable")
        sr, ur = sr[order], ur[order]
        # all (left, right) pairs whose slots differ by at most max_shift, a block of left
        # candidates at a time (the memory stays bounded however long the videos)
        lo = np.searchsorted(sr, sl - max_shift, side="left")
        hi = np.searchsorted(sr, sl + max_shift, side="right")
        width = int(sl.max()) + 1
        keys = []
        for start in range(0, sl.size, PAIR_BLOCK):
            blk = np.arange(start, min(start + PAIR_BLOCK, sl.size))
            n = hi[blk] - lo[blk]
            il = np.repeat(blk, n)
            ir = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n) + np.repeat(lo[blk], n)
            ok = symmetric_epipolar_distance(F, ul[il], ur[ir]) <= CONSISTENT_PX
            keys.append((sr[ir[ok]] - sl[il[ok]] + max_shift) * width + sl[il[ok]])
        key = np.unique(np.concatenate(keys))
        counts = np.bincount(key // width, minlength=shifts.size)[:shifts.size]
    best = int(np.argmax(counts)) if counts.size else 0
    far = np.abs(shifts - shifts[best]) >= 2
    runner = int(counts[far].max()) if far.any() else 0
    return WholeOffset(int(shifts[best]), shifts, counts, runner)
