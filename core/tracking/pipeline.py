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
from .offset_search import estimate_whole_offset
from .physics import BALL_RADIUS
from .pixel_analysis import SingleView, analyse_pixels
from .segments import find_events, split
from .serve import bounce_serve_boxes
from .sync import SyncReport, pair_by_slot
from .trajectory_fit import fit_segments

BATCH_FRAMES = 32    # frame pairs associated per vectorized batch (~0.1 s at 340 fps)
POINT_SIGMA_M = 0.01  # prior 3D point noise for the flight fits, refined by the fit's RMS


@dataclass(frozen=True)
class TrackPoint:
    frame: int
    t: float
    xyz: np.ndarray          # (3,) court frame, m
    reproj_px: np.ndarray    # (2,) RMS reprojection error in the left and right image
    uv: np.ndarray | None = None   # (2, 2) the left and the right pixel centre


@dataclass(frozen=True)
class BounceCall:
    t: float
    xy: np.ndarray           # (2,)
    sigma_m: np.ndarray      # (2,)
    call: LineCall
    cov_xy: np.ndarray       # (2, 2)
    speed_in_kmh: float
    speed_out_kmh: float
    xy_end: np.ndarray | None = None   # (2,) ball centre at lift-off (the pixel fit's)
    contact_time_s: float = float("nan")


@dataclass(frozen=True)
class SyncEstimate:
    """The cameras' time offset the track was made with (docs/design.md's ``"sync"``).

    Attributes
    ----------
    offset_frames : float
        The right camera's frame ``i + offset_frames`` shows the instant of the left
        camera's frame ``i``.
    offset_3sigma_frames : float
        Three standard deviations of it (0 when given).
    method : {"estimated", "given"}
    drift_per_1000_frames : float
        How much the offset grows over 1000 frames when the cameras' clocks run at different
        rates (0 when no drift was found); ``offset_frames`` is then the offset at frame 0.
    """

    offset_frames: float
    offset_3sigma_frames: float
    method: str
    drift_per_1000_frames: float = 0.0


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
    sync: SyncEstimate | None = None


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
                 offset: float | None = None, n_frames: int | None = None,
                 line_set: str = "singles", serve_box: str | None = None,
                 config: DetectorConfig | None = None, max_reproj_px: float = 3.0,
                 method: str = "pixels", progress: Progress | None = None,
                 cancelled: Cancelled | None = None) -> Track:
    """Track the ball through two cameras' frames and call its bounces.

    Parameters
    ----------
    rig : Rig
        Registered to the court (``frame == "court"``).
    left, right : iterable of (int, ndarray)
        ``(frame slot, BGR frame)`` of each camera, slots increasing; a slot missing from
        one camera is a dropped frame (:func:`~.sync.pair_by_slot`).
    fps : float
        Frame rate of both cameras.
    offset : float or None
        The right camera's frame ``i + offset`` shows the instant of the left camera's
        frame ``i`` (fractional for cameras that are not genlocked); None estimates it
        from the ball (:func:`track_candidates`).
    n_frames : int, optional
        For the progress bar.
    method : {"pixels", "points"}
        See :func:`track_detections`.
    """
    check_inputs(rig, fps, line_set)
    check_offset(offset)
    a, b = rig.cameras[0], rig.cameras[1]
    sync = SyncReport()
    found_l = _detected(BallDetector(config or DetectorConfig(), image_size=a.camera.image_size),
                        left, sync, 0)
    found_r = _detected(BallDetector(config or DetectorConfig(), image_size=b.camera.image_size),
                        right, sync, 1)
    if offset is None:
        found_l, found_r = list(found_l), list(found_r)
    return track_candidates(rig, found_l, found_r, fps, offset=offset, sync=sync,
                            n_frames=n_frames, line_set=line_set, serve_box=serve_box,
                            max_reproj_px=max_reproj_px, method=method, progress=progress,
                            cancelled=cancelled)


def _detected(det: BallDetector, frames: Iterable[tuple[int, np.ndarray]], sync: SyncReport,
              camera: int) -> Iterator[tuple[int, list]]:
    """Each frame's candidates; what the detector saw of the frames' colour goes to
    ``sync`` as it goes (the pairing may stop reading before the stream ends)."""
    for i, img in frames:
        found = det.detect(img, i)
        sync.full_colour[camera] = det.full_colour
        yield i, found


def check_offset(offset: float | None) -> None:
    if offset is not None and not (np.isfinite(offset) and abs(offset) < 1e6):
        raise CourtsideError(f"--offset must be 'auto' or a number of frames, got {offset}")


def track_candidates(rig: Rig, left: Iterable[tuple[int, Any]],
                     right: Iterable[tuple[int, Any]], fps: float, *,
                     offset: float | None = None, sync: SyncReport | None = None,
                     **kwargs: Any) -> Track:
    """Pair two cameras' candidates by slot, at the cameras' offset, and track.

    With ``offset`` None the candidates must be sequences (all of them are needed first):
    the whole frames of the offset are found by the epipolar consistency of the moving
    candidates (:func:`~.offset_search.estimate_whole_offset`), the fraction by the pixel
    fit. A given offset is split into the whole frames the pairing shifts by and the
    fraction the flights are fitted with. Other keywords go to :func:`track_detections`.
    """
    check_offset(offset)
    sync = sync if sync is not None else SyncReport()
    if offset is None:
        whole = estimate_whole_offset(rig, dict(left), dict(right))
        shift, frac = whole.shift, None
        if whole.ambiguous:
            sync.notes.append(
                f"the cameras' whole-frame offset is uncertain ({whole.shift} frames, "
                f"{int(whole.consistent.max())} consistent frames against "
                f"{whole.runner_up} at another offset); give --offset if it is known")
    else:
        shift = int(np.round(offset))
        frac = float(offset) - shift
    pairs = pair_by_slot(left, right, sync, shift=shift)
    return track_detections(rig, pairs, fps, sync=sync, offset_frames=frac, pair_shift=shift,
                            **kwargs)


def track_detections(rig: Rig, detected: Iterable[tuple[int, Any, Any]], fps: float, *,
                     n_frames: int | None = None, line_set: str = "singles",
                     serve_box: str | None = None, max_reproj_px: float = 3.0,
                     sync: SyncReport | None = None, offset_frames: float | None = 0.0,
                     pair_shift: int = 0, method: str = "pixels",
                     progress: Progress | None = None, cancelled: Cancelled | None = None
                     ) -> Track:
    """The stereo half of :func:`track_frames`: from each frame pair's candidates
    ``(slot, left candidates, right candidates)`` (``None`` for a dropped frame) to the
    track. Detection may run elsewhere, e.g. one process per camera (:mod:`.parallel`);
    ``sync`` is the report of the pairing, read for its warnings once the stream ends.

    Parameters
    ----------
    offset_frames : float or None
        The right camera's time offset beyond the ``pair_shift`` whole frames the pairing
        already applied (the right slot ``i`` shows the instant of the left slot
        ``i - offset_frames``); None estimates it (:mod:`.pixel_fit`).
    pair_shift : int
        Whole frames the pairing shifted the right camera by, for the reported offset.
    method : {"pixels", "points"}
        Fit the flights to the pixel centres (default) or to the triangulated points (the
        earlier pipeline, kept for comparison; it assumes ``offset_frames`` 0).
    """
    check_inputs(rig, fps, line_set)
    if method not in ("pixels", "points"):
        raise CourtsideError(f"the flight fit is 'pixels' or 'points', got {method!r}")
    if offset_frames is not None and not np.isfinite(offset_frames):
        raise CourtsideError(f"the frame offset must be finite, got {offset_frames}")
    assoc = StereoAssociator(rig, max_reproj_px=max_reproj_px)
    points: list[TrackPoint] = []
    singles: list[SingleView] = []
    gaps: list[Gap] = []
    gap_start: int | None = None
    gap_reasons: list[str] = []   # distinct reasons within the open gap, in order
    frames = 0
    last_frame = -1
    for batch in _batches(detected, BATCH_FRAMES):
        check(cancelled)
        idx = [item[0] for item in batch]
        for k, fa in enumerate(assoc.associate(idx, [item[1] for item in batch],
                                               [item[2] for item in batch])):
            i = fa.frame
            if fa.xyz is not None:
                cl, cr = batch[k][1][fa.left], batch[k][2][fa.right]
                points.append(TrackPoint(i, i / fps, fa.xyz, fa.reproj_px,
                                         np.array([[cl.u, cl.v], [cr.u, cr.v]])))
                if gap_start is not None:
                    if len(points) > 1:
                        gaps.append(Gap(gap_start, i - 1, "; ".join(gap_reasons)))
                    gap_start = None
                continue
            for c in (0, 1):
                cands = batch[k][1 + c]
                if cands:
                    singles.append(SingleView(c, i, np.array([cands[0].u, cands[0].v])))
            if gap_start is None:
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
    given = 0.0 if offset_frames is None else float(offset_frames)
    sync_est = SyncEstimate(pair_shift + given, 0.0, "given")
    if method == "points":
        bounces = analyse(points, line_set=line_set, serve_box=serve_box)
    else:
        bounces, fitted, sync_warn = analyse_in_pixels(
            rig, points, singles, fps, offset_frames, line_set, serve_box,
            tuple(sync.full_colour) if sync is not None else (None, None))
        warnings += sync_warn
        if offset_frames is None and fitted is not None and fitted.flights:
            rate = fitted.drift[0] if fitted.drift is not None else 0.0
            at_zero, sigma = fitted.offset_at(0.0)
            sync_est = SyncEstimate(pair_shift + at_zero, 3.0 * sigma, "estimated", rate)
        elif offset_frames is None:
            warnings.append("the cameras' time offset could not be estimated (no flight "
                            "long enough); the track assumes whole frames as paired")
            sync_est = SyncEstimate(float(pair_shift), float("nan"), "estimated")
    report(progress, 1.0, "tracked")
    return Track(float(fps), tuple(points), tuple(bounces), tuple(gaps), frames,
                 tuple(warnings), sync_est)


def analyse_in_pixels(rig: Rig, points: list[TrackPoint], singles: list[SingleView],
                      fps: float, offset_frames: float | None, line_set: str,
                      serve_box: str | None,
                      full_colour: tuple[bool | None, bool | None] = (None, None)
                      ) -> tuple[list[BounceCall], Any, list[str]]:
    """Bounce calls from the pixel fit; falls back to the point fit when the flights
    cannot be fitted in the pixels (too few points), with a warning.

    What :func:`track_detections` does once the points are in, and ``courtside live`` for
    its final calls, so that both call a rally alike.

    Returns
    -------
    bounces : list of BounceCall
    analysis : PixelAnalysis or None
        None when the point fit was used.
    warnings : list of str
    """
    frames = np.array([p.frame for p in points], float)
    xyz = np.array([p.xyz for p in points])
    uv = np.array([p.uv for p in points])
    try:
        res = analyse_pixels(rig, frames, xyz, uv, singles, fps,
                             offset_frames=0.0 if offset_frames is None else offset_frames,
                             estimate_offset=offset_frames is None, line_set=line_set,
                             serve_box=serve_box, full_colour=full_colour)
    except CourtsideError as exc:
        return (analyse(points, line_set=line_set, serve_box=serve_box), None,
                [f"{exc}; the bounces are from the triangulated points"])
    out = []
    warn = []
    for pb in res.bounces:
        fb, lc = pb.fitted, pb.call
        v_in = fb.v_in if np.all(np.isfinite(fb.v_in)) else fb.v_out
        v_out = fb.v_out if np.all(np.isfinite(fb.v_out)) else v_in
        out.append(BounceCall(fb.t, fb.xy.copy(), np.sqrt(np.diag(fb.cov_xy)), lc,
                              fb.cov_xy.copy(), float(np.linalg.norm(v_in) * 3.6),
                              float(np.linalg.norm(v_out) * 3.6), fb.xy_end.copy(),
                              float(fb.contact_time_s)))
    if res.drift is not None:
        warn.append(f"the cameras' clocks run at different rates: their offset drifts by "
                    f"{res.drift[0]:+.3f} frames per 1000 frames; the track follows it, but "
                    "genlock the cameras or trigger them together for reliable calls")
    return out, res, warn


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
    ``serve_box`` when the rally starts with a serve; ``"auto"``: each rally's first one
    when its flight was a serve, :func:`~.serve.bounce_serve_boxes`)."""
    t = np.array([p.t for p in points])
    xyz = np.array([p.xyz for p in points])
    events = find_events(t, xyz)
    segs = split(t, xyz, events)
    fits = fit_segments(t, xyz, segs, sigma=POINT_SIGMA_M)
    placed = []
    for k, e in enumerate(events):
        if e.kind != "bounce" or k + 1 >= len(fits):
            continue
        inc, outg = fits[k], fits[k + 1]
        if inc is None and outg is None:
            continue
        placed.append((inc, outg, bounce_point(inc, outg, BALL_RADIUS)))
    boxes = bounce_serve_boxes(serve_box, t, xyz, events, [est.t for _, _, est in placed])
    out = []
    for (inc, outg, est), box in zip(placed, boxes, strict=True):
        v_in = inc.velocity(est.t) if inc is not None else outg.velocity(est.t)
        v_out = outg.velocity(est.t) if outg is not None else v_in
        v_in, v_out = np.asarray(v_in).reshape(-1)[:3], np.asarray(v_out).reshape(-1)[:3]
        lc = call_bounce(est.xy, est.cov_xy, normal_speed_mps=abs(float(v_in[2])),
                         line_set=line_set, serve_box=box)
        out.append(BounceCall(float(est.t), np.asarray(est.xy), est.sigma_m, lc,
                              np.asarray(est.cov_xy), float(np.linalg.norm(v_in) * 3.6),
                              float(np.linalg.norm(v_out) * 3.6)))
    return out
