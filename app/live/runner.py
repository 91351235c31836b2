"""A live session run off the GUI thread: :class:`LiveRunner` starts
:class:`~courtside.core.live.session.LiveSession` on a thread of its own (it lasts the match,
so it does not hold one of the task pool's threads) and relays its calls, health and
warnings as Qt signals, queued to the GUI thread.
"""

from __future__ import annotations

import io
import threading
import traceback
from dataclasses import dataclass

from PySide6.QtCore import QObject, Signal

from courtside.core.errors import CourtsideError


@dataclass(frozen=True)
class LiveSettings:
    """What the Live workspace's form holds (as ``courtside live`` takes it)."""

    rig: str
    left: str
    right: str
    fps: float
    offset: float | None = None
    pace: str = "realtime"
    record: str | None = None
    record_minutes: float | None = None
    calls: str | None = None
    court: str = "singles"


class _Discard(io.TextIOBase):
    """A text stream that keeps nothing (the session's terminal lines: the GUI shows them
    its own way)."""

    def write(self, text: str) -> int:
        return len(text)

    def isatty(self) -> bool:
        return False


class LiveRunner(QObject):
    """One live session (see the module). Signals: ``started(list of SourceInfo)``,
    ``call(LiveCall)``, ``health(Health)``, ``warning(str)``, then ``finished(Summary)``
    or ``failed(str)``."""

    started = Signal(object)
    call = Signal(object)
    health = Signal(object)
    warning = Signal(str)
    finished = Signal(object)
    failed = Signal(str)

    def __init__(self, settings: LiveSettings, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.settings = settings
        self.session = None
        self._stop_asked = threading.Event()
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._run, name="live-session", daemon=True)

    def start(self) -> None:
        self._thread.start()

    @property
    def running(self) -> bool:
        """Started and not yet ended (its processes closed)."""
        return self._thread.is_alive() and not self._done.is_set()

    def stop(self) -> None:
        """Ask the session to finish (the rally under way still gets its calls)."""
        self._stop_asked.set()
        if self.session is not None:
            self.session.stop()

    def join(self, timeout: float | None = None) -> bool:
        """Wait for the session to end; whether it did."""
        if self._thread.is_alive():
            self._thread.join(timeout)
        return not self._thread.is_alive()

    def previews(self) -> dict:
        """Each camera's newest frame since the last call (see ``LiveSession.previews``)."""
        session = self.session
        return {} if session is None else session.previews()

    def _relay(self, kind: str, payload) -> None:
        if kind == "call":
            self.call.emit(payload)
        elif kind == "health":
            self.health.emit(payload)
        elif kind == "warning":
            self.warning.emit(str(payload))

    def _run(self) -> None:
        from courtside.core.cli.live import run_session
        from courtside.core.io.rig_file import load_rig
        from courtside.core.live.calls_file import CallsFile
        from courtside.core.live.session import LiveSession

        s = self.settings
        calls = None
        session = None
        try:
            rig = load_rig(s.rig)
            session = LiveSession(rig, s.left, s.right, s.fps, offset=s.offset, pace=s.pace,
                                  line_set=s.court, record=s.record,
                                  record_minutes=s.record_minutes, previews=True)
            calls = CallsFile(s.calls) if s.calls else None
            infos = session.start()
            self.session = session
            if self._stop_asked.is_set():
                session.stop()
            self.started.emit(infos)
            summary = run_session(session, calls=calls, out=_Discard(), err=_Discard(),
                                  on_event=self._relay)
            outcome = (self.finished, summary)
        except CourtsideError as exc:
            outcome = (self.failed, str(exc))
        except Exception:  # a bug: show it rather than lose it
            outcome = (self.failed, traceback.format_exc())
        finally:
            if session is not None:
                session.close()
            if calls is not None:
                calls.close()
        self._done.set()        # (before the signal: the next Start may come at once)
        outcome[0].emit(outcome[1])
