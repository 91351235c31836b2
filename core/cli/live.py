"""``courtside live``: call each bounce while the rally is played."""

from __future__ import annotations

import signal
import sys
import threading
import time
from collections.abc import Callable
from typing import Any, TextIO

from ..errors import CourtsideError, InputFileError
from ..io.rig_file import load_rig
from ..live.caller import LiveCall
from ..live.calls_file import CallsFile
from ..live.session import Health, LiveSession, Summary
from .track import parse_offset

STATUS_S = 10.0
"""How often the health is printed when stderr is not a terminal, s."""


def describe_call(call: LiveCall) -> str:
    """The one terminal line of a call."""
    if call.call is None:
        return (f"t={call.t:.4f} s frame {call.frame}: call withdrawn (the pixel fit finds "
                "no bounce there)")
    c = call.call
    what = {"corrected": "final, corrects the provisional call",
            "final": "final, confirms" if call.corrects is not None else "final"
            }.get(call.status, call.status)
    drop = f", {call.dropped_frames} frames dropped near it" if call.dropped_frames else ""
    serve = f"serve into {call.serve_box}: " if call.serve_box else ""
    return (f"t={call.t:.4f} s frame {call.frame}: {serve}{c.call} by "
            f"{1000 * c.margin_m:+.1f} mm "
            f"from {c.line} (sigma {1000 * c.sigma_m:.1f} mm, confidence "
            f"{c.confidence:.3f}) in {1000 * call.latency_s:.0f} ms [{what}{drop}]")


def describe_health(h: Health) -> str:
    off = "estimating" if h.offset_frames is None else f"{h.offset_frames:+.3f}"
    lat = "-" if h.latency_s is None else f"{1000 * h.latency_s:.0f} ms"
    stopped = "".join(f", {side} camera stopped" for side, s in zip(("left", "right"),
                                                                     h.stopped, strict=True)
                      if s)
    share = h.recorded_share
    rec = ("" if share is None else
           f", recorded {100 * share:.0f}% ({h.recorded_bytes / 1e6:.0f} MB)")
    return (f"live: {h.fps[0]:.0f}/{h.fps[1]:.0f} fps, dropped {h.dropped[0]}/{h.dropped[1]}, "
            f"last latency {lat}, offset {off} frames{stopped}{rec}")


def run_session(session: LiveSession, *, calls: CallsFile | None, out: TextIO,
                err: TextIO, on_event: Callable[[str, Any], None] | None = None) -> Summary:
    """Relay a started session's events: each call to ``calls`` (when it is written) and to
    ``out``, warnings and the health to ``err``; returns the summary. Ctrl+C asks the
    session to stop and the last calls are still made and written."""
    tty = err.isatty()
    last_status = time.monotonic()
    interrupted = []

    def on_sigint(signum, frame) -> None:
        if interrupted:           # a second Ctrl+C: stop waiting for the last calls
            raise KeyboardInterrupt
        interrupted.append(True)
        session.stop()

    main = threading.current_thread() is threading.main_thread()   # signals need it
    old = signal.signal(signal.SIGINT, on_sigint) if main else None
    try:
        for kind, payload in session.events():
            if on_event is not None:
                on_event(kind, payload)
            if kind == "call":
                if calls is not None and payload.written:
                    try:
                        calls.write(payload.to_json())
                    except InputFileError as exc:   # a full disk: the calls go on
                        text = f"{exc}; the calls are still printed, not written"
                        err.write(f"courtside: warning: {text}\n")
                        if on_event is not None:
                            on_event("warning", text)
                        calls = None
                if tty:
                    err.write("\r" + " " * 120 + "\r")
                out.write(describe_call(payload) + "\n")
                out.flush()
            elif kind == "warning":
                err.write(("\n" if tty else "") + f"courtside: warning: {payload}\n")
            elif kind == "health":
                now = time.monotonic()
                if tty:
                    err.write("\r" + describe_health(payload)[:120].ljust(120))
                    err.flush()
                elif now - last_status >= STATUS_S:
                    last_status = now
                    err.write(describe_health(payload) + "\n")
            elif kind == "done":
                if tty:
                    err.write("\n")
                return payload
    finally:
        if old is not None:
            signal.signal(signal.SIGINT, old)
    raise AssertionError("the session ended without a summary")  # pragma: no cover


def cmd_live(args) -> int:
    if args.record_minutes is not None and args.record is None:
        raise CourtsideError("--record-minutes keeps the last minutes of a recording: give "
                             "--record DIR as well")
    rig = load_rig(args.rig)
    calls = None
    try:
        with LiveSession(rig, args.left, args.right, args.fps, offset=args.offset,
                         pace=args.pace, line_set=args.court, record=args.record,
                         record_minutes=args.record_minutes) as session:
            # (after the session's checks: a refused command leaves an old file as it was)
            calls = CallsFile(args.calls) if args.calls else None
            infos = session.start()
            for side, info in zip(("left", "right"), infos, strict=True):
                sys.stderr.write(f"courtside: {side}: {info.name} ({info.kind}, "
                                 f"{info.size[0]}x{info.size[1]})\n")
            summary = run_session(session, calls=calls, out=sys.stdout, err=sys.stderr)
    finally:
        if calls is not None:
            calls.close()
    written = sum(1 for c in summary.calls if c.written)
    bounces = sum(1 for c in summary.calls if c.kind != "provisional" and c.call is not None)
    off = "not found" if summary.offset_frames is None else \
        f"{summary.offset_frames:+.3f} frames"
    print(f"{summary.paired} frame pairs, {summary.dropped[0]}/{summary.dropped[1]} frames "
          f"dropped (left/right), {bounces} bounces called, camera offset {off}")
    if args.calls:
        print(f"wrote {written} lines to {args.calls}")
    if summary.recording is not None:
        for side, (got, skipped, size) in zip(("left", "right"), summary.recording,
                                              strict=True):
            print(f"recorded {got} {side} frames ({size / 1e6:.0f} MB), {skipped} not "
                  "recorded (the machine was short of time, or the recording stopped)")
        print(f"the recording is in {args.record}")
    return 0


def add_parser(sub) -> None:
    q = sub.add_parser("live", help="call each bounce while the rally is played, from two "
                       "cameras, videos or frame folders")
    q.add_argument("--rig", required=True, metavar="RIG.json",
                   help="a rig registered to the court")
    q.add_argument("--left", required=True, metavar="SOURCE",
                   help="a camera index (0), a device (/dev/video0), a video file or a "
                   "folder of frames")
    q.add_argument("--right", required=True, metavar="SOURCE")
    q.add_argument("--fps", required=True, type=float,
                   help="the cameras' frame rate (a file or folder is played at it)")
    q.add_argument("--offset", type=parse_offset, default=None, metavar="auto|FRAMES",
                   help="as for `courtside track`; 'auto' (the default) estimates it from "
                   "the ball before the first call")
    q.add_argument("--pace", choices=("realtime", "asap"), default="realtime",
                   help="play files and folders at --fps (realtime, the default: a "
                   "rehearsal behaves like a match) or as fast as they are read")
    q.add_argument("--calls", metavar="CALLS.jsonl", default=None,
                   help="write each call as one JSON line as soon as it is made")
    q.add_argument("--record", metavar="DIR", default=None,
                   help="record both cameras there (MJPG segments and their timestamps, "
                   "which the Review workspace opens); a new or empty folder")
    q.add_argument("--record-minutes", type=float, default=None, metavar="N",
                   help="keep only the last N minutes of the recording (a ring of "
                   "segments); by default all of it, until the disk is full")
    q.add_argument("--court", choices=("singles", "doubles"), default="singles")
    q.set_defaults(func=cmd_live)
