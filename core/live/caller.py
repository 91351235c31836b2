"""The live line caller: candidates in as the cameras deliver them, calls out as soon as each
bounce is determined.

Each camera's candidates arrive in small batches, with each frame's slot and the wall time it
arrived (:mod:`.session`). A frame slot is paired once both cameras have delivered it or
reported it dropped (a camera that stopped delivers nothing more, so its side is empty and
no call is made without it). The pairs are associated and triangulated as ``courtside track``
does (:class:`~courtside.core.tracking.association.StereoAssociator`, frame by frame), into
the *rally*: the stereo points since the ball was last lost for :data:`RALLY_GAP_S`.

- **Provisional call.** When the tail of the rally shows a bounce
  (:func:`~courtside.core.tracking.segments.find_events`) followed by
  :data:`PROVISIONAL_FRAMES` frames of the outgoing flight, the bounce is placed by the quick
  fit (:mod:`.quick_bounce`) and called.
- **Serves.** A rally's first bounce is called against the service box across the
  centre mark from the server when its flight was a serve (struck high and fast from
  behind a baseline: :func:`~courtside.core.tracking.serve.serve_box`), as
  ``courtside track --serve-box auto`` calls it.
- **Final call.** When the rally is over, it is analysed exactly as ``courtside track``
  analyses a video of it (:func:`~courtside.core.tracking.pipeline.analyse_in_pixels`, the
  flights fitted to the pixels), and every bounce gets its final call. A final call that
  differs from the provisional one is a correction; one that the quick fit never made is a
  new call; a provisional call that the pixel fit finds no bounce for is withdrawn. The
  analysis waits for the end of the rally, not just of the bounce's flight, because it takes
  the better part of a second of a core: on a machine whose cores the detectors fill, it
  would slow them while the ball is in play (and the next provisional call with them).

With ``offset`` None (``--offset auto``) the pairing waits until the whole-frame offset is
found from the ball (:func:`~courtside.core.tracking.offset_search.estimate_whole_offset`
on the first :data:`OFFSET_MIN_FRAMES` frames with a moving candidate in both cameras); the
fraction is then estimated by the final analyses, and used by the next provisional ones,
until the rallies' estimates pooled settle it (:data:`OFFSET_SETTLED_FRAMES`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, Future
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import CourtsideError
from ..geometry.rig import Rig
from ..tracking.association import StereoAssociator
from ..tracking.line_call import LineCall
from ..tracking.offset_search import estimate_whole_offset
from ..tracking.pipeline import TrackPoint, analyse_in_pixels, check_inputs, check_offset
from ..tracking.pixel_analysis import SingleView
from ..tracking.segments import BREAK_S, MIN_SEGMENT_POINTS, find_events
from ..tracking.serve import AUTO, serve_flight_box
from .quick_bounce import SIDE_S, quick_bounce

PROVISIONAL_FRAMES = 16
"""Frames of the outgoing flight the provisional call waits for (47 ms at 340 fps; with
16 frames the quick fit's margin is within a millimetre or two of the final one)."""
STALL_S = 2.0
"""A camera that has delivered nothing for this long (wall time) while the other went on
has stalled (a driver whose read blocks): it is taken as stopped, with a warning, so that
the other camera's frames do not wait for it without bound."""
PAIR_BATCH = 12
"""Frame pairs associated together (each association has a fixed cost of a few ms, so
pairs wait until this many are ready) ..."""
PAIR_WAIT_S = 0.01
"""... or until the oldest of them has waited this long."""
RALLY_GAP_S = BREAK_S
"""No stereo point for this long: the rally is over, and its bounces get their final calls
(where ``courtside track`` splits the flights too)."""
TAIL_S = 0.5
"""How much of the rally's end is searched for new bounces and hits."""
SAME_BOUNCE_S = 0.02
"""Two fits of one bounce place its touch within this much time of each other."""
CHANGED_MARGIN_M = 0.001
"""A final call whose margin moved by this much from the provisional one corrects it."""
OFFSET_MIN_FRAMES = 60
"""Frames with a moving candidate, in each camera, before the whole-frame offset is
estimated."""
OFFSET_RETRY_FRAMES = 32
"""An offset search that was ambiguous is tried again once this many more frames with a
candidate have come."""
OFFSET_BUFFER_S = 4.0
"""Candidates kept, per camera, while the offset is not yet found (older ones are
dropped, so memory stays bounded when no ball is seen)."""
OFFSET_SETTLED_FRAMES = 0.01
"""Once the rallies' estimates of the offset's fraction, pooled, pin it to this (3 sigma;
one rally's flights usually do), the final analyses take it as given instead of estimating
it again (which takes three times as long). The cameras' offset does not change while they
run; one that drifts is reported by the analysis that estimates it."""


@dataclass(frozen=True)
class LiveCall:
    """One line of CALLS.jsonl (docs/design.md).

    Attributes
    ----------
    frame : int
        The left camera's slot of the bounce's touch (``round(t * fps)``); it names the
        bounce in ``corrects``.
    t : float
        Time of the touch on the left camera's clock, s.
    xy : ndarray, shape (2,)
    sigma_m : ndarray, shape (2,)
        Standard deviation of ``xy`` along the court's x and y.
    call : LineCall or None
        None for a withdrawn call.
    kind : {"provisional", "final", "withdrawn"}
    latency_s : float
        Wall time from the arrival of the bounce's frame pair to the call.
    corrects : int or None
        The ``frame`` of the provisional call this one replaces.
    changed : bool
        For a final call with a provisional one: whether it differs (call, line, or the
        margin by :data:`CHANGED_MARGIN_M`); an unchanged final call is not written.
    dropped_frames : int
        Frames either camera dropped within the stretch the call was fitted on.
    """

    frame: int
    t: float
    xy: np.ndarray
    sigma_m: np.ndarray
    call: LineCall | None
    kind: str
    latency_s: float
    corrects: int | None = None
    changed: bool = True
    dropped_frames: int = 0

    @property
    def serve_box(self) -> str | None:
        """The service box the bounce was called against: the rally's first bounce, when
        its flight was a serve (:func:`~courtside.core.tracking.serve.serve_box`)."""
        return None if self.call is None else self.call.serve_box

    @property
    def status(self) -> str:
        """"provisional", "final" (new, or confirming the provisional call), "corrected"
        (a final call that changes it) or "withdrawn"."""
        if self.call is None:
            return "withdrawn"
        if self.kind == "provisional":
            return "provisional"
        return "corrected" if self.corrects is not None and self.changed else "final"

    @property
    def written(self) -> bool:
        """Whether this call goes into CALLS.jsonl."""
        return self.kind != "final" or self.corrects is None or self.changed

    def to_json(self) -> dict[str, Any]:
        """The CALLS.jsonl object (docs/design.md); a value that is not finite is null."""
        out: dict[str, Any] = {"t": _num(self.t, 6), "frame": int(self.frame),
                               "xy": [_num(v, 5) for v in self.xy]}
        if self.call is not None:
            out.update({"call": self.call.call, "line": self.call.line,
                        "margin_m": _num(self.call.margin_m, 5),
                        "sigma_m": [_num(v, 5) for v in self.sigma_m],
                        "confidence": _num(self.call.confidence, 4)})
        else:
            out["withdrawn"] = True
        out["latency_s"] = _num(self.latency_s, 4)
        out["final"] = self.kind != "provisional"
        if self.corrects is not None:
            out["corrects"] = int(self.corrects)
        if self.dropped_frames:
            out["dropped_frames"] = int(self.dropped_frames)
        if self.serve_box is not None:
            out["serve"] = self.serve_box
        return out


def _num(value: float, digits: int) -> float | None:
    v = float(value)
    return round(v, digits) if np.isfinite(v) else None


@dataclass
class _Bounce:
    """A bounce of a rally, as far as it has been called."""

    t: float
    provisional: LiveCall | None = None
    final: LiveCall | None = None
    tries: int = 0


@dataclass
class _Rally:
    """The stereo points since the ball was last lost, and what was called of them."""

    points: list[TrackPoint] = field(default_factory=list)
    singles: list[SingleView] = field(default_factory=list)
    arrivals: dict[int, float] = field(default_factory=dict)
    dropped: list[int] = field(default_factory=list)
    bounces: list[_Bounce] = field(default_factory=list)
    checked_at: int = 0             # points when the events were last searched
    serve: tuple[str | None, float] | None = None   # (box, bounce t) once judged
    serve_from: float | None = None     # the last bounce before it (a ball bounced to serve)

    def known(self, t: float) -> _Bounce | None:
        for b in self.bounces:
            if abs(b.t - t) <= SAME_BOUNCE_S:
                return b
        return None


@dataclass
class _Camera:
    """What one camera has delivered and not yet been paired."""

    frames: dict[int, tuple[float, list]] = field(default_factory=dict)
    covered: int = -1           # every slot up to this one was delivered or dropped
    stopped: bool = False
    dropped: int = 0
    delivered: int = 0
    heard: float | None = None     # the caller's clock when it last delivered anything


@dataclass
class _FinalJob:
    """A final analysis under way, of a rally that is over."""

    rally: _Rally
    future: Future | None = None
    result: Any = None


class LiveCaller:
    """Calls bounces from two cameras' candidates as they arrive (see the module).

    Parameters
    ----------
    rig : Rig
        Registered to the court.
    fps : float
    offset : float or None
        As ``courtside track --offset``: the right camera's frame ``i + offset`` shows the
        instant of the left camera's frame ``i``; None estimates it from the ball.
    line_set : {"singles", "doubles"}
    executor : concurrent.futures.Executor, optional
        Where the final analyses run (another process, so that provisional calls go on meanwhile);
        without one they run within :meth:`step`.
    clock : callable, optional
        Wall time in seconds, on the clock the arrival times are on
        (``time.monotonic`` by default).
    """

    def __init__(self, rig: Rig, fps: float, *, offset: float | None = None,
                 line_set: str = "singles", max_reproj_px: float = 3.0,
                 executor: Executor | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        check_inputs(rig, fps, line_set)
        check_offset(offset)
        self.rig, self.fps, self.line_set = rig, float(fps), line_set
        self.clock, self.executor = clock, executor
        self.given_offset = offset
        self.shift: int | None = None if offset is None else int(np.round(offset))
        self.fraction = 0.0 if offset is None else float(offset) - int(np.round(offset))
        self.offset_sigma: float | None = None if offset is None else 0.0
        self.cameras = [_Camera(), _Camera()]
        self.full_colour: list[bool | None] = [None, None]
        self.assoc = StereoAssociator(rig, max_reproj_px=max_reproj_px)
        self.warnings: list[str] = []
        self.paired = 0
        self.calls: list[LiveCall] = []
        self.rally = _Rally()
        self._jobs: list[_FinalJob] = []
        self._next_slot: int | None = None
        self._estimates: list[tuple[float, float]] = []   # (fraction, sigma) per analysis
        self._drifting = False     # an analysis found the cameras' clocks drifting
        self._offset_tried = -OFFSET_RETRY_FRAMES
        self._finishing = False

    # -- what the cameras deliver -------------------------------------------------------

    def add_frames(self, camera: int, frames: Sequence[tuple[int, float, list]]) -> None:
        """Candidates of ``camera`` (0 left, 1 right): ``(slot, arrival time, candidates)``
        per frame, slots increasing. A slot skipped is a frame the camera dropped."""
        cam = self.cameras[camera]
        cam.heard = self.clock()
        for slot, arrival, cands in frames:
            slot = int(slot)
            if cam.covered >= 0 and slot > cam.covered + 1:
                self._count_dropped(camera, range(cam.covered + 1, slot))
            cam.frames[slot] = (float(arrival), list(cands))
            cam.covered = max(cam.covered, slot)
            cam.delivered += 1

    def add_dropped(self, camera: int, slots: Sequence[int]) -> None:
        """Slots ``camera`` dropped because the machine could not keep up, sent after the
        frames delivered before them: those older than its last frame were counted as gaps
        of its slots already."""
        cam = self.cameras[camera]
        cam.heard = self.clock()
        new = sorted(int(s) for s in slots if int(s) > cam.covered)
        if new:
            cam.covered = new[-1]
        self._count_dropped(camera, new)

    def _count_dropped(self, camera: int, slots: Sequence[int]) -> None:
        self.cameras[camera].dropped += len(slots)
        shift = int(self.shift or 0) if camera == 1 else 0
        self.rally.dropped.extend(int(s) - shift for s in slots)

    def camera_stopped(self, camera: int) -> None:
        """``camera`` delivers nothing more: its side of every later pair is empty."""
        self.cameras[camera].stopped = True

    @property
    def dropped(self) -> tuple[int, int]:
        """Frames each camera dropped so far."""
        return self.cameras[0].dropped, self.cameras[1].dropped

    @property
    def offset_frames(self) -> float | None:
        """The cameras' offset in use, whole frames and fraction (None while the whole
        frames are being found)."""
        return None if self.shift is None else self.shift + self.fraction

    @property
    def in_play(self) -> bool:
        """Whether the ball is in play: the rally has points, the last within
        :data:`RALLY_GAP_S` of the newest frame paired."""
        pts = self.rally.points
        return bool(pts) and self._next_slot is not None and \
            self._next_slot - 1 - pts[-1].frame <= RALLY_GAP_S * self.fps

    @property
    def busy(self) -> bool:
        """Whether a final analysis is still under way."""
        return bool(self._jobs)

    # -- calling --------------------------------------------------------------------------

    def step(self) -> list[LiveCall]:
        """Pair and associate what both cameras have delivered, and make every call that
        is now determined (and those of final analyses that have finished)."""
        out = self._collect(wait=False)
        if self.shift is None and not self._find_offset(final=False):
            return out
        ready = self._ready_pairs()
        if ready:
            out += self._associate(ready)
        return out + self._collect(wait=False)

    def finish(self) -> list[LiveCall]:
        """The sources ended: pair what is left, make the rally's final calls, and wait for
        every final analysis."""
        out: list[LiveCall] = []
        if self.shift is None and not self._find_offset(final=True):
            self.warnings.append("the cameras' whole-frame offset could not be found from "
                                 "the ball; give --offset")
            return self._collect(wait=True)
        for cam in self.cameras:
            cam.stopped = True
        self._finishing = True
        out += self.step()
        self._end_rally()
        return out + self._collect(wait=True)

    # -- pairing ------------------------------------------------------------------------

    def _find_offset(self, *, final: bool) -> bool:
        """Estimate the whole-frame offset once enough moving ball is buffered."""
        left, right = (self.cameras[c].frames for c in (0, 1))
        seen = [sum(1 for _, c in f.values() if c) for f in (left, right)]
        if min(seen) < OFFSET_MIN_FRAMES and not (final and min(seen) > 0):
            self._trim_offset_buffer()
            return False
        if not final and min(seen) < self._offset_tried + OFFSET_RETRY_FRAMES:
            return False            # tried on nearly these frames already
        self._offset_tried = min(seen)
        whole = estimate_whole_offset(self.rig, {s: c for s, (_, c) in left.items()},
                                      {s: c for s, (_, c) in right.items()})
        if whole.ambiguous and not final:
            self._trim_offset_buffer()
            return False
        if whole.ambiguous:
            self.warnings.append(f"the cameras' whole-frame offset is uncertain "
                                 f"({whole.shift} frames); give --offset if it is known")
        self.shift = whole.shift
        return True

    def _trim_offset_buffer(self) -> None:
        keep = OFFSET_BUFFER_S * self.fps
        for cam in self.cameras:
            if cam.frames:
                newest = max(cam.frames)
                for s in [s for s in cam.frames if s < newest - keep]:
                    del cam.frames[s]

    def _ready_pairs(self) -> list[tuple[int, float, Any, Any]]:
        """Every left slot both cameras have delivered or dropped, with the right slot
        ``slot + shift``: ``(slot, arrival of the later, left, right candidates)``."""
        shift = int(self.shift or 0)
        left, right = self.cameras
        self._check_stalled()
        lim_l = np.inf if left.stopped else left.covered
        lim_r = np.inf if right.stopped else right.covered - shift
        limit = min(lim_l, lim_r)
        slots = {s for s in left.frames if s <= limit} | \
            {s - shift for s in right.frames if s - shift <= limit}
        if self._next_slot is not None:
            for s in [s for s in slots if s < self._next_slot]:   # already paired past
                left.frames.pop(s, None)
                right.frames.pop(s + shift, None)
                slots.discard(s)
        if not self._finishing and len(slots) < PAIR_BATCH and slots:
            first = min(slots)
            waiting = [x[0] for x in (left.frames.get(first), right.frames.get(first + shift))
                       if x is not None]
            if self.clock() - max(waiting) < PAIR_WAIT_S:
                return []
        out = []
        for s in sorted(slots):
            a = left.frames.pop(s, None)
            b = right.frames.pop(s + shift, None)
            arrival = max(x[0] for x in (a, b) if x is not None)
            out.append((s, arrival, None if a is None else a[1], None if b is None else b[1]))
        if out:
            self._next_slot = out[-1][0] + 1
        return out

    def _check_stalled(self) -> None:
        """Stop waiting for a camera that has delivered nothing for :data:`STALL_S` (of the
        caller's clock) while the other went on delivering."""
        for c in (0, 1):
            cam, other = self.cameras[c], self.cameras[1 - c]
            if cam.stopped or other.stopped or cam.heard is None or other.heard is None:
                continue
            if other.heard - cam.heard > STALL_S:
                cam.stopped = True
                side = ("left", "right")[c]
                self.warnings.append(f"the {side} camera has delivered no frame for "
                                     f"{STALL_S:g} s while the other went on; it is taken "
                                     "as stopped, and no calls are made without it")

    def _associate(self, ready: list) -> list[LiveCall]:
        out: list[LiveCall] = []
        by_slot = {r[0]: r for r in ready}
        gap = RALLY_GAP_S * self.fps
        for fa in self.assoc.associate([r[0] for r in ready], [r[2] for r in ready],
                                       [r[3] for r in ready]):
            k = fa.frame
            _, arrival, lc, rc = by_slot[k]
            self.paired += 1
            rally = self.rally
            if rally.points and k - rally.points[-1].frame > gap:
                self._end_rally()
                rally = self.rally
            rally.arrivals[k] = arrival
            if fa.xyz is not None:
                cl, cr = lc[fa.left], rc[fa.right]
                rally.points.append(TrackPoint(k, k / self.fps, fa.xyz, fa.reproj_px,
                                               np.array([[cl.u, cl.v], [cr.u, cr.v]])))
                continue
            for c, cands in ((0, lc), (1, rc)):
                if cands:
                    rally.singles.append(SingleView(c, k, np.array([cands[0].u,
                                                                    cands[0].v])))
        pts = self.rally.points
        if pts and ready[-1][0] - pts[-1].frame > gap:
            self._end_rally()
        elif not pts:
            self._forget_old(ready[-1][0])
        elif len(pts) >= self.rally.checked_at + 2:
            out += self._check_events()
        return out

    def _forget_old(self, slot: int) -> None:
        """Between rallies: keep memory flat (arrivals, drops and one-camera centres of
        frames no rally will use)."""
        r = self.rally
        lo = slot - RALLY_GAP_S * self.fps
        if len(r.arrivals) > 4 * self.fps:
            r.arrivals = {s: a for s, a in r.arrivals.items() if s >= lo}
        r.dropped = [s for s in r.dropped if s >= lo]
        r.singles = [sv for sv in r.singles if sv.slot >= lo]

    # -- the calls ------------------------------------------------------------------------

    def _check_events(self) -> list[LiveCall]:
        """Provisional calls for the bounces the rally's tail now shows."""
        rally = self.rally
        rally.checked_at = len(rally.points)
        pts = rally.points
        last = pts[-1].frame
        lo = len(pts) - 1
        while lo > 0 and pts[lo - 1].frame >= last - TAIL_S * self.fps:
            lo -= 1
        tail = pts[lo:]
        frames = np.array([p.frame for p in tail], float)
        events = find_events(frames / self.fps, np.array([p.xyz for p in tail]))
        out: list[LiveCall] = []
        for e in events:
            if e.kind == "bounce":
                out += self._provisional(int(frames[e.index]))
        return out

    def _provisional(self, slot: int) -> list[LiveCall]:
        rally = self.rally
        t_guess = slot / self.fps
        known = rally.known(t_guess)
        if known is not None and (known.provisional is not None or known.final is not None
                                  or known.tries > 2 * PROVISIONAL_FRAMES):
            return []
        if rally.points[-1].frame - slot < PROVISIONAL_FRAMES:
            return []
        near = [p for p in rally.points if abs(p.frame - slot) <= SIDE_S * self.fps + 2]
        box = self._serve_box(rally, t_guess)
        qb = quick_bounce(self.rig, np.array([p.frame for p in near], float),
                          np.array([p.xyz for p in near]), np.array([p.uv for p in near]),
                          slot, self.fps, offset_frames=self.fraction,
                          line_set=self.line_set, serve_box=box)
        if known is None:
            known = _Bounce(t_guess)
            rally.bounces.append(known)
        known.tries += 1
        if qb is None:
            return []
        known.t = qb.t
        known.provisional = self._make(rally, qb.t, qb.xy, qb.cov[:2, :2], qb.call,
                                       "provisional")
        return [known.provisional]

    def _serve_box(self, rally: _Rally, t_bounce: float) -> str | None:
        """The service box the rally's bounce at ``t_bounce`` is called against: the flight
        into each bounce is judged in turn until one moved fast
        (:func:`~courtside.core.tracking.serve.serve_flight_box`), as ``courtside track
        --serve-box auto`` judges it; that bounce gets the box when it was a serve, the
        others none."""
        if rally.serve is not None:
            box, t_serve = rally.serve
            return box if abs(t_bounce - t_serve) <= SAME_BOUNCE_S else None
        since = rally.serve_from if rally.serve_from is not None else -np.inf
        if t_bounce <= since + SAME_BOUNCE_S:
            return None
        pts = rally.points
        t = np.array([p.frame for p in pts], float) / self.fps
        decided, box = serve_flight_box(t, np.array([p.xyz for p in pts]).reshape(-1, 3),
                                        since, t_bounce)
        if decided:
            rally.serve = (box, t_bounce)
            return box
        rally.serve_from = t_bounce
        return None

    def _make(self, rally: _Rally, t: float, xy: np.ndarray, cov_xy: np.ndarray,
              lc: LineCall | None, kind: str, corrects: int | None = None,
              changed: bool = True) -> LiveCall:
        frame = round(t * self.fps)
        arrival = rally.arrivals.get(frame)
        if arrival is None and rally.arrivals:
            arrival = rally.arrivals[min(rally.arrivals, key=lambda s: abs(s - frame))]
        latency = self.clock() - arrival if arrival is not None else float("nan")
        lo, hi = frame - SIDE_S * self.fps, frame + PROVISIONAL_FRAMES
        dropped = sum(1 for s in rally.dropped if lo <= s <= hi)
        call = LiveCall(frame, float(t), np.asarray(xy, float).copy(),
                        np.sqrt(np.maximum(np.diag(cov_xy), 0.0)), lc, kind, float(latency),
                        corrects, changed, dropped)
        self.calls.append(call)
        return call

    def _end_rally(self) -> None:
        """The ball is lost: the rally's remaining bounces get their final calls (or are
        withdrawn), and a new rally begins."""
        if self.rally.points:
            self._submit(self.rally)
        self.rally = _Rally(dropped=list(self.rally.dropped))   # drops just before a rally
        self.assoc.reset()

    @property
    def offset_settled(self) -> bool:
        """Whether the offset is given, or estimated well enough to be taken as given."""
        return self.given_offset is not None or self._settled() is not None

    def _settled(self) -> tuple[float, float] | None:
        """The pooled fraction and its sigma once settled, else None (always, once the
        clocks were found to drift: there is no one offset to settle on)."""
        if not self._estimates or self._drifting:
            return None
        f = np.array([e[0] for e in self._estimates])
        w = 1.0 / np.maximum(np.array([e[1] for e in self._estimates]), 1e-4) ** 2
        sigma = float(1.0 / np.sqrt(w.sum()))
        return (float(f @ w / w.sum()), sigma) if 3 * sigma <= OFFSET_SETTLED_FRAMES \
            else None

    def _submit(self, rally: _Rally) -> None:
        job = _FinalJob(rally)
        offset = self.fraction if self.offset_settled else None
        args = (self.rig, rally.points, rally.singles, self.fps, offset, self.line_set,
                tuple(self.full_colour), AUTO)
        if self.executor is None:
            job.result = analyse_rally(*args)
        else:
            job.future = self.executor.submit(analyse_rally, *args)
        self._jobs.append(job)

    def _collect(self, *, wait: bool) -> list[LiveCall]:
        """The calls of the final analyses that have finished, in the order submitted."""
        out: list[LiveCall] = []
        while self._jobs:
            job = self._jobs[0]
            if job.future is not None:
                if not wait and not job.future.done():
                    break
                try:
                    job.result = job.future.result()
                except Exception as exc:  # the analyses' process failed: say so, go on
                    job.result = ([], None, [], f"a rally could not be analysed: {exc}")
            self._jobs.pop(0)
            out += self._apply(job)
        return out

    def _apply(self, job: _FinalJob) -> list[LiveCall]:
        bounces, res, warn, error = job.result
        for w in warn + ([error] if error else []):
            if w not in self.warnings:
                self.warnings.append(w)
        estimated = not self.offset_settled and res is not None and res.flights
        if estimated and res.drift is not None:
            # Clocks that drift: each rally's offset is at its own reference frame, so
            # none is pooled, and every analysis estimates its own offset and drift. The
            # provisional calls take the offset extrapolated to the rally's end.
            self._drifting = True
            self.fraction, self.offset_sigma = res.offset_at(
                float(job.rally.points[-1].frame))
        elif estimated and res.offset_noise_sigma_frames > 0:
            # pooled over rallies by the pixels' part of each sigma; the rig's part is
            # shared by every rally, so it is added back once, not averaged away
            own = float(res.offset_noise_sigma_frames)
            self._estimates.append((float(res.offset_frames), own))
            pooled = self._settled()
            self.fraction, noise = pooled if pooled is not None else \
                (float(res.offset_frames), own)
            rig_var = max(float(res.offset_sigma_frames) ** 2 - own ** 2, 0.0)
            self.offset_sigma = float(np.sqrt(noise ** 2 + rig_var))
        rally = job.rally
        out: list[LiveCall] = []
        for b in bounces:
            known = rally.known(b.t)
            if known is not None and known.final is not None:
                continue
            prov = known.provisional if known is not None else None
            changed = prov is None or prov.call is None or \
                prov.call.call != b.call.call or prov.call.line != b.call.line or \
                abs(prov.call.margin_m - b.call.margin_m) >= CHANGED_MARGIN_M
            call = self._make(rally, b.t, b.xy, b.cov_xy, b.call, "final",
                              prov.frame if prov is not None else None, changed)
            if known is None:
                known = _Bounce(b.t)
                rally.bounces.append(known)
            known.final = call
            out.append(call)
        for b in rally.bounces:
            if b.final is None and b.provisional is not None:
                p = b.provisional
                b.final = self._make(rally, p.t, p.xy, np.diag(p.sigma_m ** 2), None,
                                     "withdrawn", p.frame)
                out.append(b.final)
        return out


def analyse_rally(rig: Rig, points: list[TrackPoint], singles: list[SingleView], fps: float,
                  offset: float | None, line_set: str, full_colour: tuple,
                  serve_box: str | None = None) -> tuple:
    """A final analysis, as ``courtside track`` makes it (``--serve-box auto`` in live):
    ``(bounces, analysis, warnings, error)``."""
    if len(points) < 2 * MIN_SEGMENT_POINTS:
        return [], None, [], None
    try:
        bounces, res, warn = analyse_in_pixels(rig, points, singles, fps, offset, line_set,
                                               serve_box, full_colour)
    except CourtsideError as exc:
        return [], None, [], f"a rally could not be analysed: {exc}"
    return bounces, res, warn, None
