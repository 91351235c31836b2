"""A live session: one detector process per camera and a caller process, alive for the
whole match.

Each detector process opens its camera's source, reads it on a thread
(:class:`~.sources.PacedFeed`), searches every frame for the ball
(:class:`~courtside.core.tracking.detection.BallDetector`) and sends the caller batches of
candidates (a few numbers a frame, never frames). The caller process pairs, associates and
calls (:class:`~.caller.LiveCaller`, its final analyses in a process of their own, paused
while the ball is in play: :class:`FinalWorker`) and sends
each call, and the session's health twice a second, to the process that started the
session, which reads them from :meth:`LiveSession.events`. The caller runs at a lower
priority than the detectors: when the machine is short of time, a final call waits rather
than a frame being dropped.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import queue
import signal
import threading
import time
from collections.abc import Iterator
from concurrent.futures import Executor, Future
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import CourtsideError
from ..geometry.rig import Rig
from ..tracking.detection import BallDetector, DetectorConfig
from ..tracking.pipeline import check_inputs, check_offset
from .caller import LiveCall, LiveCaller
from .sources import PACES, LiveSource, PacedFeed, SourceInfo

BATCH = 4
"""Frames per batch of candidates (12 ms at 340 fps)."""
DRAIN_MAX = 1000
"""The caller reads every message waiting (up to this many) before it pairs and calls: a
step costs about the same for one frame pair as for twenty, so a caller that read a few
messages a step would fall further behind the more it had to do."""
HEALTH_S = 0.5
"""How often the caller reports the session's health, s."""
FPS_TOLERANCE = 0.01
"""A source's stated frame rate may differ from ``--fps`` by this fraction."""
CALLER_NICE = 5
"""How much lower the caller runs than the detectors. While the ball is in play the
detectors and the caller want more than two cores: at the same priority the detectors fell
0.25 s behind and dropped frames (about 60 in 10,000 pairs, and the calls waited for them
too); five lower, none was dropped in 20 runs of 23 (3, 5 and 18 in the others), and the
calls came sooner (ten lower, later again: the caller itself waited)."""
FINAL_NICE = 14
"""How much lower than the caller the final analyses' process runs (it inherits the
caller's :data:`CALLER_NICE`: 19 in all, the lowest priority there is): a final call may
wait for idle time, a provisional one and the detectors should not."""
MAX_PAUSE_S = 15.0
"""The final analyses are paused while the ball is in play or the detectors are behind,
but not for longer than this (a warm-up, a ball bounced by the server: play that is not a
rally would hold them up)."""
BEHIND_S = 0.04
"""A detector that sent its newest candidates this long after their frame arrived is
behind: the final analyses are paused until both are back within :data:`CAUGHT_UP_S` (an
analysis beside the detectors slows them by a fifth or more on a machine they fill, ball in
play or not) ..."""
CAUGHT_UP_S = 0.02
"""... of their frames."""
MAX_HOLD_S = 2.0
"""The longest the final analyses are paused at a stretch for detectors that are behind;
they then run for at least :data:`MIN_RUN_S` before being paused for it again, so that on a
machine that is always short of time the final calls still come."""
MIN_RUN_S = 0.5
STALE_S = 0.5
"""How old a detector's report of its lag may be and still count (a camera that stalled
reports nothing more)."""
WORKER_START_S = 20.0
"""How long the final analyses' process may take to start (its imports: 2-3 s here), less
than the session's own start timeout."""
START_DELAY_S = 0.3
"""Between the last process being ready and slot 0 being due."""
PREVIEW_FPS = 15.0
"""How often each camera's newest frame is sent for display."""
RECORD_BUSY_FRAMES = BATCH
"""A detector with more frames than this waiting is behind: the recorder skips the frame
(calling comes first)."""
LIVE_DETECTOR = DetectorConfig(full_search_every=3, subpixel="centroid")
"""The detectors' settings unless given: one frame in three searched whole, the others
round the ball (half a detector's time: the whole frame's downscaling is most of it). A ball
entering the view is found up to two frames later than ``track`` finds it. The centre is the
coverage's centroid, not ``track``'s fitted disc: the fit's 0.3-0.5 ms a frame per camera
made two detectors at 340 fps drop frames on a 2-core machine (3 dropped, provisional p95
246 ms), and it moves a final call's margin by tenths of a millimetre. Like ``track``'s, it
weighs the chroma half on cameras whose colour is at half resolution."""


@dataclass(frozen=True)
class Health:
    """What the health strip shows.

    Attributes
    ----------
    fps : (float, float)
        Frames each camera's detector handled per second, over the last report.
    dropped : (int, int)
        Frames each camera dropped so far.
    paired : int
        Frame pairs handled so far.
    latency_s : float or None
        The last call's latency.
    offset_frames : float or None
        The cameras' offset in use (None while it is being estimated).
    stopped : (bool, bool)
        Cameras that stopped delivering frames.
    lag_s : (float, float)
        The longest a frame of each camera took, over the last report, from its arrival to
        its candidates reaching the caller (detection, and the wait for it).
    recording : ((int, int, int), (int, int, int)) or None
        Each camera's ``(recorded, skipped, bytes)`` so far, when recording.
    """

    fps: tuple[float, float]
    dropped: tuple[int, int]
    paired: int
    latency_s: float | None
    offset_frames: float | None
    stopped: tuple[bool, bool]
    lag_s: tuple[float, float] = (0.0, 0.0)
    recording: tuple[tuple[int, int, int], tuple[int, int, int]] | None = None

    @property
    def recorded_share(self) -> float | None:
        """The share of both cameras' frames recorded so far (None when not recording;
        1 before the first frame)."""
        if self.recording is None:
            return None
        got = sum(r[0] for r in self.recording)
        seen = got + sum(r[1] for r in self.recording)
        return got / seen if seen else 1.0

    @property
    def recorded_bytes(self) -> int:
        """Compressed footage written so far, both cameras."""
        return 0 if self.recording is None else sum(r[2] for r in self.recording)


@dataclass(frozen=True)
class Summary:
    """How a session ended."""

    calls: tuple[LiveCall, ...]
    dropped: tuple[int, int]
    paired: int
    delivered: tuple[int, int]
    offset_frames: float | None
    offset_3sigma_frames: float | None
    warnings: tuple[str, ...]
    recording: tuple[tuple[int, int, int], tuple[int, int, int]] | None = None


@dataclass(frozen=True)
class RecordSpec:
    """Where and how a session records (``--record DIR [--record-minutes N]``)."""

    folder: str
    keep_minutes: float | None = None


def _recorder(record: RecordSpec | None, camera: int, fps: float, source: LiveSource,
              pace: str, start_at: float, stride, busy, status):
    """The camera's :class:`~.recording.Recorder`, or None; one that cannot start is a
    warning, and calling goes on without it."""
    if record is None:
        return None
    try:
        from .recording import Recorder

        return Recorder(Path(record.folder), camera, fps, source.info.size,
                        start_at=start_at, keep_minutes=record.keep_minutes,
                        blocking=pace == "asap" and not source.paces_itself, busy=busy,
                        stride=stride)
    except Exception as exc:    # a missing library, a folder gone: calling goes on
        status.put(("warning", camera, f"recording could not start ({exc}); calling goes "
                    "on without it"))
        return None


def detector_process(spec, camera: int, fps: float, pace: str, config: DetectorConfig | None,
                     image_size, to_caller, status, start_at, stop,
                     record: RecordSpec | None = None, previews=None,
                     stride=None) -> None:
    """One camera's process: open the source, report ``("ready", camera, SourceInfo)`` (or
    ``("error", camera, text)``) on ``status``, wait for ``start_at``, then send the caller
    ``(camera, "frames", ([(slot, arrival, candidates), ...], lag))`` (``lag``: from the
    newest frame's arrival to its candidates being sent, s), ``(camera, "dropped",
    slots)``, ``(camera, "colour", full)``, ``(camera, "recording", (recorded, skipped,
    bytes))`` and at the end ``(camera, "end", reason or None)``. With ``previews``, the
    newest frame, a quarter of its area, goes there :data:`PREVIEW_FPS` times a second as
    ``(camera, slot, image)`` (none waits: a full queue skips it)."""
    _one_core()
    try:
        source = LiveSource(spec)
    except CourtsideError as exc:
        status.put(("error", camera, str(exc)))
        return
    except Exception as exc:
        status.put(("error", camera, f"the source could not be opened: {exc!r}"))
        return
    status.put(("ready", camera, source.info))
    while start_at.value <= 0.0:
        if stop.is_set():
            source.close()
            to_caller.put((camera, "end", None))
            return
        time.sleep(0.005)
    # every source hands over each frame in an array of its own (LiveSource)
    det = BallDetector(config or LIVE_DETECTOR, image_size=image_size, frames_kept=True)
    feed: PacedFeed | None = None
    if previews is not None:        # frames for display may be thrown away at the end
        previews.cancel_join_thread()
    recorder = _recorder(record, camera, fps, source, pace, start_at.value, stride,
                         lambda: feed is not None and feed.waiting > RECORD_BUSY_FRAMES,
                         status)
    feed = PacedFeed(source, fps, pace=pace, start_at=start_at.value,
                     tap=None if recorder is None else recorder.offer)
    colour = None
    said_recording = False
    last_report = last_preview = 0.0

    def report_recording() -> None:
        nonlocal said_recording
        to_caller.put((camera, "recording",
                       (recorder.recorded, recorder.skipped, recorder.bytes)))
        if recorder.warning and not said_recording:
            said_recording = True
            status.put(("warning", camera, recorder.warning))

    try:
        while True:
            stopping = stop.is_set()
            if stopping:
                feed.stop()     # no more reading; what is waiting is still detected
            got = feed.take(BATCH, timeout=0.0 if stopping else 0.05)
            dropped = feed.take_dropped()       # after the frames they came after
            if got:
                found = [(s, a, det.detect(img, s)) for s, a, img in got]
                to_caller.put((camera, "frames", (found, time.monotonic() - got[-1][1])))
                if det.full_colour != colour:
                    colour = det.full_colour
                    to_caller.put((camera, "colour", colour))
            if dropped:
                to_caller.put((camera, "dropped", dropped))
            now = time.monotonic()
            if previews is not None and got and now - last_preview >= 1.0 / PREVIEW_FPS:
                last_preview = now
                _send_preview(previews, camera, got[-1][0], got[-1][2])
            if recorder is not None and now - last_report >= HEALTH_S:
                last_report = now
                report_recording()
            if not got and (feed.ended or stopping):
                break
        feed.stop()
        if recorder is not None:
            recorder.close()
            report_recording()
            recorder = None
        if feed.error:
            status.put(("warning", camera, feed.error))
        if source.truncation:
            status.put(("warning", camera, source.truncation))
        to_caller.put((camera, "end", feed.stopped_reason or feed.error))
    except Exception as exc:  # a bug: report it rather than hang the caller
        to_caller.put((camera, "end", f"internal error in the detector process: {exc!r}"))
    finally:
        feed.stop()
        if recorder is not None:
            recorder.close()
        source.close()


def _send_preview(previews, camera: int, slot: int, frame) -> None:
    import cv2

    h, w = frame.shape[:2]
    small = cv2.resize(frame, (w // 2, h // 2), interpolation=cv2.INTER_AREA)
    with contextlib.suppress(queue.Full):
        previews.put_nowait((camera, int(slot), small))


def _one_core(nice: int = 0) -> None:
    """Set a live process up: Ctrl+C is the session's to handle, one thread for OpenCV and
    for BLAS (the processes share two cores; BLAS's threads would spin against the
    detectors), and a priority ``nice`` lower."""
    import cv2
    from threadpoolctl import threadpool_limits

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    cv2.setNumThreads(1)
    threadpool_limits(limits=1)
    if nice:
        with contextlib.suppress(OSError):
            os.nice(nice)


def _final_worker(jobs, results) -> None:
    """The final analyses' process: run each ``(key, fn, args)`` job of ``jobs`` and put
    ``(key, result or None, error or None)`` on ``results``, until a None job. It yields to
    the other processes, and ends with the caller (which may be killed, not ended)."""
    _one_core(FINAL_NICE)
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(0)

    threading.Thread(target=watch, name="live-final-watch", daemon=True).start()
    results.put(("ready", None, None))     # its imports are done (seconds of a core)
    while True:
        job = jobs.get()
        if job is None:
            return
        key, fn, args = job
        try:
            results.put((key, fn(*args), None))
        except Exception as exc:  # a bug: report it rather than hang the caller
            results.put((key, None, f"internal error in a final analysis: {exc!r}"))


class AnalysisGate:
    """When the final analyses may run: not while the ball is in play (for at most
    :data:`MAX_PAUSE_S` at a stretch), and not while a detector is behind (for at most
    :data:`MAX_HOLD_S` at a stretch, then they run for :data:`MIN_RUN_S` at least). Pure:
    fed the caller's state and the clock, it answers whether to pause.

    Parameters
    ----------
    paced : bool
        The frames arrive at their rate (``--pace realtime``, or a camera). Files read
        ``asap`` "arrive" when the reader can hand them over, so the detectors' lag says
        nothing, and only play pauses the analyses.
    """

    def __init__(self, paced: bool, now: float) -> None:
        self.paced = bool(paced)
        self.behind = [(0.0, -np.inf), (0.0, -np.inf)]   # (lag, when reported) per camera
        self.held = False
        self.in_play_since = now
        self.held_since = now
        self.run_until = -np.inf

    def report(self, camera: int, lag_s: float, now: float) -> None:
        """``camera``'s detector sent candidates ``lag_s`` after their frame arrived."""
        self.behind[camera] = (float(lag_s), now)

    def forget(self, camera: int) -> None:
        """``camera`` stopped: its lag no longer counts."""
        self.behind[camera] = (0.0, -np.inf)

    def pause(self, in_play: bool, now: float) -> bool:
        """Whether the final analyses should be paused now."""
        if not in_play:
            self.in_play_since = now
        lag = max((lag for lag, when in self.behind if now - when <= STALE_S), default=0.0)
        was = self.held
        self.held = self.paced and lag > (CAUGHT_UP_S if was else BEHIND_S)
        if self.held and not was:
            self.held_since = now
        if self.held and now - self.held_since >= MAX_HOLD_S and now >= self.run_until:
            self.run_until = now + MIN_RUN_S      # they have waited long enough: a turn
            self.held_since = self.run_until
        hold = self.held and now >= self.run_until
        return hold or (in_play and now - self.in_play_since < MAX_PAUSE_S)


class FinalWorker(Executor):
    """One process for the final analyses, that the caller pauses while the ball is in play
    or a detector is behind (:meth:`pause`, :meth:`resume`; :class:`AnalysisGate`): on a
    machine whose cores the detectors fill, an analysis running beside them slows them by a
    fifth or more, whatever its priority (the cores share their caches and memory), and the
    frames and the provisional calls would wait for it. It runs in the idle time between
    rallies instead. It starts once its imports are done, or raises CourtsideError."""

    def __init__(self) -> None:
        ctx = mp.get_context("spawn")
        self._jobs, self._results = ctx.Queue(), ctx.Queue()
        self._proc = ctx.Process(target=_final_worker, args=(self._jobs, self._results),
                                 daemon=True)
        self._proc.start()
        # wait for its imports (a spawned process imports the main module again: the whole
        # command line), which would otherwise take seconds of a core from the detectors
        deadline = time.monotonic() + WORKER_START_S
        ready = None
        while ready is None and self._proc.exitcode is None and time.monotonic() < deadline:
            with contextlib.suppress(queue.Empty):
                ready = self._results.get(timeout=0.25)
        if ready is None or ready[0] != "ready":
            code = self._proc.exitcode
            self._proc.kill()
            self._proc.join(timeout=1.0)
            raise CourtsideError(
                "the final analyses' process " + (f"ended as it started (exit code {code})"
                                                  if code is not None else
                                                  f"did not start within {WORKER_START_S:g} s")
                + "; run the session again, and report it if it happens again")
        self._futures: dict[int, Future] = {}
        self._next = 0
        self._lock = threading.Lock()
        self._paused = False
        self._reader = threading.Thread(target=self._read, name="live-final-results",
                                        daemon=True)
        self._reader.start()

    def submit(self, fn, /, *args, **kwargs) -> Future:
        """Run the picklable ``fn(*args)`` in the process (no keywords)."""
        if kwargs:
            raise ValueError("the final worker takes positional arguments only")
        fut: Future = Future()
        with self._lock:
            key, self._next = self._next, self._next + 1
            self._futures[key] = fut
        self._jobs.put((key, fn, args))
        return fut

    def _read(self) -> None:
        while True:
            try:
                key, result, error = self._results.get(timeout=1.0)
            except queue.Empty:
                if self._proc.is_alive():
                    continue
                with self._lock:          # it died (the OOM killer): fail what it had
                    for fut in self._futures.values():
                        fut.set_exception(RuntimeError("the final analyses' process died"))
                    self._futures.clear()
                return
            except (EOFError, OSError):
                return
            with self._lock:
                fut = self._futures.pop(key, None)
            if fut is None:
                continue
            if error is None:
                fut.set_result(result)
            else:
                fut.set_exception(RuntimeError(error))

    def pause(self) -> None:
        """Stop the analysis under way until :meth:`resume` (POSIX; elsewhere a no-op)."""
        if not self._paused and hasattr(signal, "SIGSTOP") and self._proc.is_alive():
            os.kill(self._proc.pid, signal.SIGSTOP)
            self._paused = True

    def resume(self) -> None:
        if self._paused and self._proc.is_alive():
            os.kill(self._proc.pid, signal.SIGCONT)
        self._paused = False

    def kill(self) -> None:
        """End the process now (no lock taken: safe in a signal handler)."""
        if self._proc.is_alive():
            self._proc.kill()

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self.resume()
        with contextlib.suppress(Exception):
            self._jobs.put(None)
        self._proc.join(timeout=5.0 if wait else 0.5)
        if self._proc.is_alive():
            self._proc.terminate()
        with self._lock:
            for fut in self._futures.values():
                fut.cancel()
            self._futures.clear()


def _relay_warnings(caller: LiveCaller, said: set[str], out) -> None:
    """Send each of the caller's warnings once."""
    for w in caller.warnings:
        if w not in said:
            said.add(w)
            out.put(("warning", w))


def _recorded(recording: list) -> tuple | None:
    if recording[0] is None and recording[1] is None:
        return None
    return tuple(r or (0, 0, 0) for r in recording)


def caller_process(rig: Rig, fps: float, offset: float | None, line_set: str,
                   inputs, out, status, paced: bool = True) -> None:
    """The caller's process: report ``("ready", -1, None)`` on ``status`` (or ``("error",
    -1, text)``) once its final analyses' process has started, then feed both
    cameras' candidates to a :class:`LiveCaller`, send ``("call", LiveCall)`` as each is
    made, ``("health", Health)`` every :data:`HEALTH_S`, ``("warning", text)``, and at the
    end ``("done", Summary)``."""
    _one_core(CALLER_NICE)
    parent = os.getppid()
    try:
        pool = FinalWorker()
    except CourtsideError as exc:
        status.put(("error", -1, str(exc)))
        return

    def on_term(signum, frame) -> None:     # never leave the analyses' process stopped
        pool.resume()
        pool.kill()
        raise SystemExit(1)

    signal.signal(signal.SIGTERM, on_term)
    try:
        caller = LiveCaller(rig, fps, offset=offset, line_set=line_set, executor=pool)
        status.put(("ready", -1, None))
        ended = [False, False]
        last_counts = [0, 0]
        last_health = time.monotonic()
        last_latency: float | None = None
        lag = [0.0, 0.0]
        gate = AnalysisGate(paced, time.monotonic())
        said: set[str] = set()
        recording: list[tuple[int, int, int] | None] = [None, None]
        while not all(ended):
            got = False
            for _ in range(DRAIN_MAX):
                try:
                    c, kind, payload = inputs.get(timeout=0.0 if got else
                                                  0.005 if caller.busy else 0.05)
                except queue.Empty:
                    break
                got = True
                if kind == "frames":
                    frames, behind = payload
                    caller.add_frames(c, frames)
                    now = time.monotonic()
                    lag[c] = max(lag[c], now - frames[0][1])
                    gate.report(c, behind, now)
                elif kind == "dropped":
                    caller.add_dropped(c, payload)
                elif kind == "colour":
                    caller.full_colour[c] = payload
                elif kind == "recording":
                    recording[c] = tuple(payload)
                elif kind == "end":
                    ended[c] = True
                    gate.forget(c)
                    caller.camera_stopped(c)
                    if payload:
                        out.put(("warning", f"the {('left', 'right')[c]} camera: {payload}; "
                                 "no calls are made without both cameras"))
            calls = caller.step()
            if gate.pause(caller.in_play, time.monotonic()):
                pool.pause()
            else:
                pool.resume()
            for call in calls:
                out.put(("call", call))
                last_latency = call.latency_s
            _relay_warnings(caller, said, out)
            now = time.monotonic()
            if now - last_health >= HEALTH_S:
                if os.getppid() != parent:
                    return      # the session's process is gone: nobody reads the calls
                counts = [cam.delivered for cam in caller.cameras]
                rates = tuple((counts[c] - last_counts[c]) / (now - last_health)
                              for c in (0, 1))
                last_counts, last_health = counts, now
                out.put(("health", Health(rates, caller.dropped, caller.paired, last_latency,
                                          caller.offset_frames, (ended[0], ended[1]),
                                          (lag[0], lag[1]), _recorded(recording))))
                lag = [0.0, 0.0]
        pool.resume()
        for call in caller.finish():
            out.put(("call", call))
        _relay_warnings(caller, said, out)
        sigma = None if caller.offset_sigma is None else 3.0 * caller.offset_sigma
        out.put(("done", Summary(tuple(caller.calls), caller.dropped, caller.paired,
                                 tuple(cam.delivered for cam in caller.cameras),
                                 caller.offset_frames, sigma, tuple(caller.warnings),
                                 _recorded(recording))))
    except CourtsideError as exc:
        out.put(("error", str(exc)))
    except Exception as exc:  # a bug: report it rather than hang the session
        out.put(("error", f"internal error in the caller process: {exc!r}"))
    finally:
        pool.shutdown(wait=False)
        if os.getppid() != parent:      # nobody reads: do not wait to flush at exit
            out.cancel_join_thread()


class LiveSession:
    """Two cameras called live (see the module).

    Parameters
    ----------
    rig : Rig
        Registered to the court; its first two cameras are the left and the right.
    left, right : str or callable
        Each camera's SOURCE (:class:`~.sources.LiveSource`).
    fps : float
    offset : float or None
        As ``courtside track --offset``; None estimates it from the ball.
    pace : {"realtime", "asap"}
    line_set : {"singles", "doubles"}
    config : DetectorConfig, optional
        The detectors' settings (:data:`LIVE_DETECTOR` by default).
    record : str or Path, optional
        Record both cameras there (:mod:`.recording`); the folder is created, and refused
        when it cannot be written or already holds a recording.
    record_minutes : float, optional
        Keep only the last this many minutes of the recording (a ring).
    previews : bool
        Send each camera's newest frame for display (:meth:`previews`).
    """

    def __init__(self, rig: Rig, left, right, fps: float, *, offset: float | None = None,
                 pace: str = "realtime", line_set: str = "singles",
                 config: DetectorConfig | None = None, record: str | Path | None = None,
                 record_minutes: float | None = None, previews: bool = False) -> None:
        check_inputs(rig, fps, line_set)
        check_offset(offset)
        if pace not in PACES:
            raise CourtsideError(f"--pace is 'realtime' or 'asap', got {pace!r}")
        if record_minutes is not None and not (np.isfinite(record_minutes)
                                               and record_minutes > 0):
            raise CourtsideError(f"--record-minutes must be a positive number of minutes, "
                                 f"got {record_minutes}")
        self.record: RecordSpec | None = None
        if record is not None:
            from .recording import check_record_folder

            folder = check_record_folder(record, fps)
            self.record = RecordSpec(str(folder), record_minutes)
        self.rig, self.fps, self.offset, self.pace = rig, float(fps), offset, pace
        self.line_set, self.config = line_set, config
        self.sources = (left, right)
        self.infos: list[SourceInfo | None] = [None, None]
        self._ctx = mp.get_context("spawn")
        self._stop = self._ctx.Event()
        self._procs: list[Any] = []
        self._out = self._ctx.Queue()
        self._dead: set[int] = set()
        self._previews = self._ctx.Queue(maxsize=4) if previews else None
        self._started: str | None = None        # when recording started (UTC, ISO)
        self.summary: Summary | None = None

    def start(self, timeout: float = 30.0) -> list[SourceInfo]:
        """Start the processes, check the sources against the rig, and start the clock.

        Raises
        ------
        CourtsideError
            A source that cannot be opened, of another size than the rig's camera, or
            whose frame rate contradicts ``fps``; a process of the session that did not
            start.
        """
        ctx = self._ctx
        status = ctx.Queue()
        start_at = ctx.Value("d", 0.0)
        stride = ctx.Value("i", 1)      # the recorders' shared stride
        to_caller = ctx.Queue(maxsize=8192)
        self._queues = (status, start_at, to_caller, stride)   # alive while unpickled
        for c in (0, 1):
            size = self.rig.cameras[c].camera.image_size
            p = ctx.Process(target=detector_process, daemon=True,
                            args=(self.sources[c], c, self.fps, self.pace, self.config, size,
                                  to_caller, status, start_at, self._stop, self.record,
                                  self._previews, stride))
            p.start()
            self._procs.append(p)
        try:
            problems = []
            answered: set[int] = set()
            deadline = time.monotonic() + timeout
            while len(answered) < 2:
                try:
                    kind, c, payload = status.get(timeout=0.2)
                except queue.Empty:
                    dead = [c for c in (0, 1) if c not in answered
                            and self._procs[c].exitcode is not None]
                    if dead:
                        raise CourtsideError(
                            f"the {('left', 'right')[dead[0]]} camera's process ended before "
                            f"opening its source (exit code {self._procs[dead[0]].exitcode})"
                            "; run it again, and report it if it happens again") from None
                    if time.monotonic() > deadline:
                        raise CourtsideError("the sources did not open within "
                                             f"{timeout:g} s") from None
                    continue
                side = ("left", "right")[c]
                answered.add(c)
                if kind == "error":
                    problems.append(f"the {side} source: {payload}")
                elif kind == "ready":
                    self.infos[c] = payload
                    problems += self._check_source(c, payload)
            if problems:
                raise CourtsideError("; ".join(problems))
        except BaseException:
            self.close()
            raise
        # not a daemon: it keeps a process of its own for the final analyses; it ends when
        # both detectors have, or when this process is gone
        caller = ctx.Process(target=caller_process, daemon=False,
                             args=(self.rig, self.fps, self.offset, self.line_set,
                                   to_caller, self._out, status,
                                   self.pace == "realtime" or any(
                                       i is not None and i.kind == "camera"
                                       for i in self.infos)))
        caller.start()
        self._procs.append(caller)
        self._status = status
        deadline = time.monotonic() + timeout
        while True:
            try:
                kind, c, payload = status.get(timeout=0.1)
            except queue.Empty:
                if not caller.is_alive() or time.monotonic() > deadline:
                    self.close()
                    raise CourtsideError("the caller process did not start") from None
                continue
            if kind == "ready" and c == -1:
                break
            if kind == "error" and c == -1:
                self.close()
                raise CourtsideError(payload)
        if self.record is not None:
            try:
                self._write_manifest()
            except CourtsideError as exc:
                self.close()
                raise CourtsideError(f"the record folder cannot be written: {exc}") from None
        start_at.value = time.monotonic() + START_DELAY_S
        return [i for i in self.infos if i is not None]

    def _write_manifest(self, summary: Summary | None = None) -> None:
        from datetime import UTC, datetime

        from .recording import write_manifest

        if self._started is None:
            self._started = datetime.now(UTC).isoformat(timespec="seconds")
        extra = {"sources": [i.name if i else None for i in self.infos],
                 "rig_cameras": [pc.name for pc in self.rig.cameras[:2]],
                 "offset_frames": None if summary is None else summary.offset_frames}
        write_manifest(Path(self.record.folder), self.fps,
                       keep_minutes=self.record.keep_minutes, started=self._started,
                       extra=extra)

    def previews(self) -> dict[int, tuple[int, np.ndarray]]:
        """Each camera's newest frame sent since the last call, ``{camera: (slot, BGR
        image at half the size)}`` (empty without ``previews=True``)."""
        out: dict[int, tuple[int, np.ndarray]] = {}
        if self._previews is None:
            return out
        with contextlib.suppress(queue.Empty):
            while True:
                c, slot, img = self._previews.get_nowait()
                out[c] = (slot, img)
        return out

    def _check_source(self, c: int, info: SourceInfo) -> list[str]:
        side = ("left", "right")[c]
        pc = self.rig.cameras[c]
        out = []
        if tuple(info.size) != tuple(pc.camera.image_size):
            w, h = pc.camera.image_size
            out.append(f"the {side} source ({info.name}) is {info.size[0]}x{info.size[1]}, "
                       f"but the rig's camera {pc.name!r} is {w}x{h}; use this camera's rig "
                       "or set the camera to its calibrated resolution")
        if info.fps and abs(info.fps - self.fps) > FPS_TOLERANCE * self.fps:
            out.append(f"the {side} source ({info.name}) runs at {info.fps:g} fps, not at "
                       f"--fps {self.fps:g}; give the cameras' real frame rate")
        return out

    def events(self, timeout: float = 0.1) -> Iterator[tuple[str, Any]]:
        """What the session reports, until it is done: ``("call", LiveCall)``,
        ``("health", Health)``, ``("warning", text)``, finally ``("done", Summary)``.
        Yields ``("idle", None)`` when nothing came within ``timeout``.

        Raises
        ------
        CourtsideError
            The caller failed.
        """
        while True:
            for kind, cam, payload in self._status_messages():
                if kind in ("warning", "error"):
                    yield "warning", f"the {('left', 'right')[cam]} camera: {payload}"
            try:
                kind, payload = self._out.get(timeout=timeout)
            except queue.Empty:
                if not self._procs[-1].is_alive():
                    raise CourtsideError("the caller process died unexpectedly") from None
                self._check_detectors()
                yield "idle", None
                continue
            if kind == "error":
                raise CourtsideError(payload)
            if kind == "done":
                self.summary = payload
                if self.record is not None:
                    try:                                # the offset, for the review
                        self._write_manifest(payload)
                    except CourtsideError as exc:       # a full disk: the calls stand
                        yield "warning", f"the recording's manifest was not updated: {exc}"
                yield kind, payload
                return
            yield kind, payload

    def _check_detectors(self) -> None:
        """A detector process that died (a crash, the OOM killer) sent no end: say it on its
        behalf, so that the caller goes on with the other camera."""
        for c in (0, 1):
            p = self._procs[c]
            if c not in self._dead and not p.is_alive() and p.exitcode not in (0, None):
                self._dead.add(c)
                self._queues[2].put((c, "end", f"its detector process stopped (exit code "
                                               f"{p.exitcode})"))

    def _status_messages(self) -> list[tuple[str, int, Any]]:
        out = []
        with contextlib.suppress(queue.Empty):
            while True:
                out.append(self._status.get_nowait())
        return out

    def stop(self) -> None:
        """Ask every process to finish: the sources stop, the last calls are made."""
        self._stop.set()

    def close(self) -> None:
        """Stop and end every process."""
        self._stop.set()
        for p in self._procs:
            p.join(timeout=10.0)
            if p.is_alive():
                p.terminate()
                p.join(timeout=2.0)
            if p.is_alive():
                p.kill()
        self._procs = []

    def __enter__(self) -> LiveSession:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
