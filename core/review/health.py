"""Tracking health frame by frame, for the strip under the player: where the 3D track is
clean, and where it is missing or uncertain, so that a gap is never mistaken for a clean
track.

Statuses (``uint8``): :data:`TRACKED` (a 3D point with a low reprojection error),
:data:`NO_BALL` (no point: no ball seen, no consistent pair, or before/after the
tracked stretch), :data:`ONE_CAMERA` (only one camera saw the ball), :data:`HIGH_REPROJ`
(a point, or a pair refused, with a high reprojection error) and :data:`DROPPED` (a camera
dropped the frame). A gap the tracker gave several reasons for takes the most specific:
dropped, then one camera, then reprojection, then no ball.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..tracking.pipeline import Track

TRACKED = np.uint8(0)
NO_BALL = np.uint8(1)
ONE_CAMERA = np.uint8(2)
HIGH_REPROJ = np.uint8(3)
DROPPED = np.uint8(4)

STATUS_NAMES = {int(TRACKED): "tracked", int(NO_BALL): "no ball",
                int(ONE_CAMERA): "one camera", int(HIGH_REPROJ): "high reprojection error",
                int(DROPPED): "dropped frame"}


@dataclass(frozen=True)
class HealthStretch:
    """A run of frames with one status that is not :data:`TRACKED`.

    Attributes
    ----------
    first_frame, last_frame : int
        Inclusive.
    status : int
    text : str
        For the official: ``"frames 120-131: the ball was seen by the left camera only"``.
    """

    first_frame: int
    last_frame: int
    status: int
    text: str


def _gap_status(reason: str) -> int:
    r = reason.lower()
    if "dropped" in r:
        return int(DROPPED)
    if "camera only" in r:
        return int(ONE_CAMERA)
    if "reprojection" in r:
        return int(HIGH_REPROJ)
    return int(NO_BALL)


def _frame_reasons(track: Track, n_frames: int, high_reproj_px: float
                   ) -> tuple[np.ndarray, list[str]]:
    if n_frames < 0:
        raise ValueError(f"n_frames must be 0 or more, got {n_frames}")
    status = np.full(n_frames, NO_BALL, dtype=np.uint8)
    reasons = ["no ball tracked"] * n_frames
    for g in track.gaps:
        a, b = max(g.first_frame, 0), min(g.last_frame, n_frames - 1)
        if b < a:
            continue
        status[a:b + 1] = _gap_status(g.reason)
        text = g.reason or "no 3D point"
        for k in range(a, b + 1):
            reasons[k] = text
    for p in track.points:
        if not 0 <= p.frame < n_frames:
            continue
        worst = float(np.max(p.reproj_px))
        if worst > high_reproj_px:
            status[p.frame] = HIGH_REPROJ
            reasons[p.frame] = f"reprojection error above {high_reproj_px:g} px"
        else:
            status[p.frame] = TRACKED
            reasons[p.frame] = ""
    return status, reasons


def frame_status(track: Track, n_frames: int, *, high_reproj_px: float = 1.5) -> np.ndarray:
    """The health status of every frame slot.

    Parameters
    ----------
    track : Track
    n_frames : int
        Slots to cover, ``0 .. n_frames - 1`` (the videos' ``last_slot + 1``).
    high_reproj_px : float
        A point whose reprojection error exceeds this in either view is uncertain.

    Returns
    -------
    ndarray, shape (n_frames,), uint8
        One of :data:`TRACKED`, :data:`NO_BALL`, :data:`ONE_CAMERA`, :data:`HIGH_REPROJ`,
        :data:`DROPPED` per slot; slots that no point or gap covers are :data:`NO_BALL`.
    """
    return _frame_reasons(track, int(n_frames), float(high_reproj_px))[0]


def _span(a: int, b: int) -> str:
    return f"frame {a}" if a == b else f"frames {a}-{b}"


def health_stretches(track: Track, n_frames: int, *, high_reproj_px: float = 1.5
                     ) -> list[HealthStretch]:
    """Every stretch of frames that is not cleanly tracked, with a sentence for each.

    Parameters
    ----------
    track, n_frames, high_reproj_px
        As for :func:`frame_status`.

    Returns
    -------
    list of HealthStretch
        In frame order; adjacent frames with the same status and reason form one stretch.
    """
    status, reasons = _frame_reasons(track, int(n_frames), float(high_reproj_px))
    out: list[HealthStretch] = []
    k = 0
    n = len(status)
    while k < n:
        j = k
        while j + 1 < n and status[j + 1] == status[k] and reasons[j + 1] == reasons[k]:
            j += 1
        if status[k] != TRACKED:
            worst = ""
            if status[k] == HIGH_REPROJ and reasons[k].startswith("reprojection error above"):
                errs = [float(np.max(p.reproj_px)) for p in track.points if k <= p.frame <= j]
                worst = f" (up to {max(errs):.1f} px)" if errs else ""
            out.append(HealthStretch(k, j, int(status[k]),
                                     f"{_span(k, j)}: {reasons[k]}{worst}"))
        k = j + 1
    return out
