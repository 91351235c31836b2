"""From two synchronized videos to a 3D ball path and a call for each bounce.

Streaming: frames are read, searched for the ball and dropped one pair at a time, so memory
stays flat however long the rally is; only the 3D points are kept. Then the track is split
at bounces and hits (:mod:`.segments`), each flight is fitted with the physics model
(:mod:`.trajectory_fit`), each bounce placed where the incoming and outgoing fits meet the
ground (:mod:`.bounce_location`), and called against the court (:mod:`.line_call`).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import CourtsideError
from ..geometry.rig import Rig
from ..progress import Cancelled, Progress, check, report
from .association import StereoAssociator
from .bounce_location import bounce_point
from .detection import BallDetector, DetectorConfig
from .line_call import LineCall, call_bounce
from .physics import BALL_RADIUS
from .segments import find_events, split
from .sync import SyncReport, pair_by_slot
from .trajectory_fit import fit_segment

BATCH_FRAMES = 32    # frame pairs associated per vectorized batch (~0.1 s at 340 fps)
POINT_SIGMA_M = 0.01  # prior 3D point noise for the flight fits, refined by the fit's RMS


@dataclass(frozen=True)
class TrackPoint:
    frame: int
    t: float
    xyz: np.ndarray          # (3,) court frame, m
    reproj_px: np.ndarray    # (2,) RMS reprojection error in the left and right image


@dataclass(frozen=True)
class BounceCall:
    t: float
    xy: np.ndarray           # (2,)
    sigma_m: np.ndarray      # (2,)
    call: LineCall
    cov_xy: np.ndarray       # (2, 2)
    speed_in_kmh: float
    speed_out_kmh: float


@dataclass(frozen=True)
class Gap:
    """A stretch without a 3D point: what a reviewer must not mistake for a clean track."""

    first_frame: int
    last_frame: int
    reason: str


@dataclass(frozen=True)
class Track:
    fps: float
    points: tuple[TrackPoint, ...]
    bounces: tuple[BounceCall, ...]
    gaps: tuple[Gap, ...]
    frames: int
    warnings: tuple[str, ...] = ()


def check_inputs(rig: Rig, fps: float, line_set: str) -> None:
    """Refuse what cannot be tracked, with a message that says what to do."""
    if rig.frame != "court":
        raise CourtsideError("the rig is not registered to the court; run "
                             "`courtside register-court` first")
    if len(rig.cameras) < 2:
        raise CourtsideError("tracking needs a rig of two cameras")
    if not (np.isfinite(fps) and fps > 0):
        raise CourtsideError(f"--fps must be a positive frame rate, got {fps}")
    if line_set not in ("singles", "doubles"):
        raise CourtsideError(f"the court is singles or doubles, got {line_set!r}")


def track_frames(rig: Rig, left: Iterable[tuple[int, np.ndarray]],
                 right: Iterable[tuple[int, np.ndarray]], fps: float, *,
                 n_frames: int | None = None, line_set: str = "singles",
                 serve_box: str | None = None,
                 config: DetectorConfig | None = None, max_reproj_px: float = 3.0,
                 progress: Progress | None = None, cancelled: Cancelled | None = None
                 ) -> Track:
    """Track the ball through synchronized frame pairs and call its bounces.

    Parameters
    ----------
    rig : Rig
        Registered to the court (``frame == "court"``).
    left, right : iterable of (int, ndarray)
        ``(frame slot, BGR frame)`` of each camera, slots increasing; a slot missing from
        one camera is a dropped frame (:func:`~.sync.pair_by_slot`).
    fps : float
        Frame rate of both cameras.
    n_frames : int, optional
        For the progress bar.
    """
    check_inputs(rig, fps, line_set)
    a, b = rig.cameras[0], rig.cameras[1]
    det_l = BallDetector(config or DetectorConfig(), image_size=a.camera.image_size)
    det_r = BallDetector(config or DetectorConfig(), image_size=b.camera.image_size)
    sync = SyncReport()
    pairs = pair_by_slot(((i, det_l.detect(img, i)) for i, img in left),
                         ((i, det_r.detect(img, i)) for i, img in right), sync)
    return track_detections(rig, pairs, fps, n_frames=n_frames, line_set=line_set,
                            serve_box=serve_box, max_reproj_px=max_reproj_px, sync=sync,
                            progress=progress, cancelled=cancelled)


def track_detections(rig: Rig, detected: Iterable[tuple[int, Any, Any]], fps: float, *,
                     n_frames: int | None = None, line_set: str = "singles",
                     serve_box: str | None = None, max_reproj_px: float = 3.0,
                     sync: SyncReport | None = None, progress: Progress | None = None,
                     cancelled: Cancelled | None = None) -> Track:
    """The stereo half of :func:`track_frames`: from each frame pair's candidates
    ``(slot, left candidates, right candidates)`` (``None`` for a dropped frame) to the
    track. Detection may run elsewhere, e.g. one process per camera (:mod:`.parallel`);
    ``sync`` is the report of the pairing, read for its warnings once the stream ends."""
    check_inputs(rig, fps, line_set)
    assoc = StereoAssociator(rig, max_reproj_px=max_reproj_px)
    points: list[TrackPoint] = []
    gaps: list[Gap] = []
    gap_start: int | None = None
    gap_reasons: list[str] = []   # distinct reasons within the open gap, in order
    frames = 0
    last_frame = -1
    for batch in _batches(detected, BATCH_FRAMES):
        check(cancelled)
        idx = [item[0] for item in batch]
        for fa in assoc.associate(idx, [item[1] for item in batch],
                                  [item[2] for item in batch]):
            i = fa.frame
            if fa.xyz is not None:
                points.append(TrackPoint(i, i / fps, fa.xyz, fa.reproj_px))
                if gap_start is not None:
                    if len(points) > 1:
                        gaps.append(Gap(gap_start, i - 1, "; ".join(gap_reasons)))
                    gap_start = None
            elif gap_start is None:
                gap_start, gap_reasons = i, [fa.reason]
            elif fa.reason not in gap_reasons:
                gap_reasons.append(fa.reason)
        frames += len(batch)
        last_frame = idx[-1]
        if n_frames:
            report(progress, min(frames / n_frames, 0.96),
                   f"tracking frame {frames} of {n_frames}")
    warnings = sync.warnings() if sync is not None else []
    if not points:
        also = "".join(f"; {w}" for w in warnings)
        raise CourtsideError("no ball was found in any frame pair: check the videos, the "
                             f"rig and the frame offset{also}")
    if gap_start is not None and gap_start > points[-1].frame:
        gaps.append(Gap(gap_start, last_frame,
                        "; ".join(gap_reasons) + " (to the end of the video)"))
    report(progress, 0.97, "fitting flights and calling bounces")
    bounces = analyse(points, line_set=line_set, serve_box=serve_box)
    report(progress, 1.0, "tracked")
    return Track(float(fps), tuple(points), tuple(bounces), tuple(gaps), frames,
                 tuple(warnings))


def _batches(items: Iterable, size: int) -> Iterator[list]:
    batch: list = []
    for item in items:
        batch.append(item)
        if len(batch) == size:
            yield batch
            batch = []
    if batch:
        yield batch


def analyse(points: list[TrackPoint] | tuple[TrackPoint, ...], *,
            line_set: str = "singles", serve_box: str | None = None) -> list[BounceCall]:
    """Split the track into flights, fit them, and call every bounce (the first against
    ``serve_box`` when the rally starts with a serve)."""
    t = np.array([p.t for p in points])
    xyz = np.array([p.xyz for p in points])
    events = find_events(t, xyz)
    segs = split(t, xyz, events)
    fits = []
    for a, b in segs:
        if b - a < 6:
            fits.append(None)
            continue
        try:
            fits.append(fit_segment(t[a:b], xyz[a:b], sigma=POINT_SIGMA_M, fit_spin=True))
        except (CourtsideError, ValueError, np.linalg.LinAlgError):
            fits.append(None)
    out = []
    for k, e in enumerate(events):
        if e.kind != "bounce" or k + 1 >= len(fits):
            continue
        inc, outg = fits[k], fits[k + 1]
        if inc is None and outg is None:
            continue
        est = bounce_point(inc, outg, BALL_RADIUS)
        v_in = inc.velocity(est.t) if inc is not None else outg.velocity(est.t)
        v_out = outg.velocity(est.t) if outg is not None else v_in
        v_in, v_out = np.asarray(v_in).reshape(-1)[:3], np.asarray(v_out).reshape(-1)[:3]
        lc = call_bounce(est.xy, est.cov_xy, normal_speed_mps=abs(float(v_in[2])),
                         line_set=line_set, serve_box=serve_box if not out else None)
        out.append(BounceCall(float(est.t), np.asarray(est.xy), est.sigma_m, lc,
                              np.asarray(est.cov_xy), float(np.linalg.norm(v_in) * 3.6),
                              float(np.linalg.norm(v_out) * 3.6)))
    return out
