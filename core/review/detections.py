"""One detection pass over a review's two videos: every frame's ball candidates, kept for
the player's overlay, and the track made from them when no track file was given.

The candidates are what the tracking engine saw, frame by frame; showing them beside the
chosen ball is how an official sees a distractor that was (rightly) not taken.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..geometry.rig import Rig
from ..progress import Cancelled, Progress, check, report
from ..tracking.detection import BallDetector, Candidate, DetectorConfig
from ..tracking.pipeline import Track, track_candidates
from ..tracking.sync import SyncReport


@dataclass(frozen=True)
class FrameCandidates:
    """Ball candidates of every frame slot of both cameras.

    Attributes
    ----------
    left, right : dict of int to tuple of Candidate
        Per frame slot present in that camera's video, best first.
    full_colour : (bool or None, bool or None)
        Whether each camera's frames carry full-resolution colour
        (:attr:`~courtside.core.tracking.detection.BallDetector.full_colour`).
    """

    left: dict[int, tuple[Candidate, ...]]
    right: dict[int, tuple[Candidate, ...]]
    full_colour: tuple[bool | None, bool | None] = (None, None)

    def at(self, slot: int) -> tuple[tuple[Candidate, ...], tuple[Candidate, ...]]:
        """Both cameras' candidates at ``slot`` (empty where a camera has none)."""
        return self.left.get(slot, ()), self.right.get(slot, ())


def detect_all(left, right, *, config: DetectorConfig | None = None,
               progress: Progress | None = None, cancelled: Cancelled | None = None
               ) -> FrameCandidates:
    """Run the ball detector over every frame of both cameras, in order.

    Parameters
    ----------
    left, right : FrameReader
        The review's frame readers (:mod:`courtside.core.review.frames`); read in slot order.
    config : DetectorConfig, optional

    Returns
    -------
    FrameCandidates
    """
    out: list[dict[int, tuple[Candidate, ...]]] = []
    colour: list[bool | None] = []
    total = len(left) + len(right)
    done = 0
    for k, reader in enumerate((left, right)):
        det = BallDetector(config or DetectorConfig(), image_size=reader.size)
        found: dict[int, tuple[Candidate, ...]] = {}
        for slot in reader.slots.tolist():
            if done % 16 == 0:
                check(cancelled)
                report(progress, done / max(total, 1),
                       f"detecting the ball, {'left' if k == 0 else 'right'} camera, frame "
                       f"{slot}")
            img = reader.read(int(slot))
            if img is not None:
                found[int(slot)] = tuple(det.detect(img, int(slot)))
            done += 1
        out.append(found)
        colour.append(det.full_colour)
    report(progress, 1.0, "ball candidates found")
    return FrameCandidates(out[0], out[1], (colour[0], colour[1]))


def track_from_candidates(rig: Rig, candidates: FrameCandidates, fps: float, *,
                          line_set: str = "singles", serve_box: str | None = None,
                          progress: Progress | None = None, cancelled: Cancelled | None = None
                          ) -> Track:
    """The track the engine makes from these candidates (as ``courtside track`` would,
    with ``--offset auto``: the cameras' offset beyond the frames the review skipped is
    estimated from the ball)."""
    def listed(found: dict[int, tuple[Candidate, ...]]) -> list:
        return [(slot, list(found[slot])) for slot in sorted(found)]

    n = max(len(candidates.left), len(candidates.right))
    sync = SyncReport(full_colour=list(candidates.full_colour))
    return track_candidates(rig, listed(candidates.left), listed(candidates.right), fps,
                            offset=None, sync=sync, n_frames=n, line_set=line_set,
                            serve_box=serve_box, progress=progress, cancelled=cancelled)
