"""Pair two cameras' streams frame by frame, by frame slot, so that a frame one camera
dropped leaves that camera's side empty instead of shifting every later pair.

The streams carry increasing frame slots (:class:`~.frames.FrameStream`); whatever rides
along (an image, a list of candidates) is passed through untouched. Only one item per
camera is held at a time, so memory stays flat.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any


@dataclass
class SyncReport:
    """What the streams and their pairing showed, for the warnings of the track and the fit.

    Attributes
    ----------
    dropped : dict of str to list of int
        Frame slots each camera is missing while the other has them.
    ended_first : str or None
        The camera whose stream ended while the other still had frames.
    notes : list of str
        Other warnings from the streams (a video that ended before its stated length).
    full_colour : list of (bool or None)
        Per camera (left, right), whether its frames carry their colour at full resolution
        (the detector's :attr:`~.detection.BallDetector.full_colour`, as far as it has
        read); None when unknown.
    """

    dropped: dict[str, list[int]] = field(default_factory=lambda: {"left": [], "right": []})
    ended_first: str | None = None
    notes: list[str] = field(default_factory=list)
    full_colour: list[bool | None] = field(default_factory=lambda: [None, None])

    def warnings(self) -> list[str]:
        out = list(self.notes)
        for side, slots in self.dropped.items():
            if slots:
                shown = ", ".join(str(s) for s in slots[:5]) + (", ..." if len(slots) > 5
                                                                 else "")
                out.append(f"the {side} camera dropped {len(slots)} frame(s) (frames "
                           f"{shown}); those frames are gaps in the track")
        if self.ended_first is not None:
            other = "left" if self.ended_first == "right" else "right"
            out.append(f"the {self.ended_first} video ended first: the videos differ in "
                       f"length, the rest of the {other} video is not tracked")
        return out


def pair_by_slot(left: Iterable[tuple[int, Any]], right: Iterable[tuple[int, Any]],
                 report: SyncReport | None = None, *, shift: int = 0
                 ) -> Iterator[tuple[int, Any, Any]]:
    """Merge two streams of ``(slot, item)`` into ``(slot, left item, right item)``.

    A slot that only one stream has yields ``None`` for the other side and is recorded in
    ``report.dropped``. The pairing stops when either stream ends; if the other still has
    frames, ``report.ended_first`` names the one that ended.

    Parameters
    ----------
    left, right : iterable of (int, object)
        Increasing slots.
    report : SyncReport, optional
        Filled in as the streams are consumed.
    shift : int
        The right camera's slot ``i + shift`` is paired with the left camera's slot ``i``
        (the whole frames of the cameras' offset); the slots yielded are the left
        camera's. The frames of the camera that started first, before the other's first
        frame, are left out (not counted as dropped).
    """
    rep = report if report is not None else SyncReport()
    it_l = iter(left)
    it_r = ((j - shift, item) for j, item in right) if shift else iter(right)
    a, b = next(it_l, None), next(it_r, None)
    if shift:
        while a is not None and b is not None and a[0] != b[0]:
            if a[0] < b[0]:
                a = next(it_l, None)
            else:
                b = next(it_r, None)
    while a is not None and b is not None:
        if a[0] == b[0]:
            yield a[0], a[1], b[1]
            a, b = next(it_l, None), next(it_r, None)
        elif a[0] < b[0]:
            rep.dropped["right"].append(a[0])
            yield a[0], a[1], None
            a = next(it_l, None)
        else:
            rep.dropped["left"].append(b[0])
            yield b[0], None, b[1]
            b = next(it_r, None)
    # The camera that started later ends later too: up to |shift| frames of the other are
    # past the overlap, not a shorter video.
    if a is not None and not _ends_within(it_l, abs(shift)):
        rep.ended_first = "right"
    elif b is not None and not _ends_within(it_r, abs(shift)):
        rep.ended_first = "left"


def _ends_within(it: Iterator, n: int) -> bool:
    """Whether ``it`` (one item already taken from it) ends within ``n`` more items."""
    if n == 0:
        return False
    for _ in range(n):
        if next(it, None) is None:
            return True
    return False
