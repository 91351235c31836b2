"""What the Live workspace shows of the calls and of the session's health.

- :class:`CallBanner`: the last call, large: IN or OUT, the line, the margin.
- :class:`RecentCalls`: the calls so far, newest first, each with a Challenge button
  (:attr:`RecentCalls.challengeRequested`); a correction replaces the call it corrects.
- :class:`LiveHealth`: frames per second of each camera, frames dropped, latency, the
  cameras' offset and the recording.

They take plain values (no engine types) and draw them; the workspace wires them.
"""

from __future__ import annotations

from dataclasses import dataclass

from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QBrush, QColor
from PySide6.QtWidgets import (
    QAbstractItemView,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QPushButton,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from .style import PALETTE

MAX_ROWS = 200
"""Calls kept in the strip (the calls file has them all)."""
COLUMNS = ("t (s)", "call", "line", "margin (mm)", "± σ (mm)", "", "")


@dataclass(frozen=True)
class CallRow:
    """One call as the Live workspace shows it.

    Attributes
    ----------
    frame : int
        The bounce's frame (left camera slot); names the bounce.
    t : float
        Its time, s.
    call : {"IN", "OUT"} or None
        None for a withdrawn call.
    line : str
    margin_mm, sigma_mm : float
    status : str
        "provisional", "final", "corrected" or "withdrawn".
    latency_ms : float
    dropped_frames : int
    serve_box : str or None
        The service box a serve's bounce was called against.
    """

    frame: int
    t: float
    call: str | None
    line: str
    margin_mm: float
    sigma_mm: float
    status: str
    latency_ms: float
    dropped_frames: int = 0
    serve_box: str | None = None


def _call_colour(call: str | None) -> str:
    return PALETTE.calls.get(call or "", PALETTE.muted_text)


class CallBanner(QWidget):
    """The last call, large."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        lay = QHBoxLayout(self)
        lay.setContentsMargins(12, 6, 12, 6)
        self.verdict = QLabel("—")
        self.verdict.setObjectName("liveVerdict")
        self.verdict.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.verdict.setFixedSize(210, 120)
        self.detail = QLabel("no call yet")
        self.detail.setObjectName("liveCallDetail")
        self.detail.setWordWrap(True)
        self.detail.setAlignment(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignTop)
        lay.addWidget(self.verdict, 0, Qt.AlignmentFlag.AlignTop)
        lay.addWidget(self.detail, 1)
        self._style(None)

    def _style(self, call: str | None) -> None:
        colour = _call_colour(call)
        self.verdict.setStyleSheet(f"QLabel {{ font-size: 56px; font-weight: bold; color: "
                                   f"white; background: {colour}; border-radius: 8px; "
                                   "padding: 4px 18px; }")
        self.detail.setStyleSheet("QLabel { font-size: 22px; padding-top: 8px; }")

    def set_call(self, row: CallRow | None) -> None:
        """Show ``row`` (None: no call yet)."""
        if row is None:
            self.verdict.setText("—")
            self.detail.setText("no call yet")
            self._style(None)
            return
        if row.call is None:
            self.verdict.setText("—")
            self.detail.setText(f"t = {row.t:.3f} s: the call was withdrawn (the final "
                                "analysis finds no bounce there)")
            self._style(None)
            return
        self.verdict.setText(row.call)
        self._style(row.call)
        dropped = (f"<br><span style='color:{PALETTE.warning}'>{row.dropped_frames} frames "
                   "dropped near it</span>" if row.dropped_frames else "")
        serve = (f"serve into the {row.serve_box.replace('_', ' ')} box: "
                 if row.serve_box else "")
        self.detail.setText(
            f"{serve}<b>{row.margin_mm:+.1f} mm</b> from the "
            f"<b>{row.line.replace('_', ' ')}</b>"
            f"<br><span style='font-size:14px'>± {row.sigma_mm:.1f} mm (1σ) · t = "
            f"{row.t:.3f} s · {row.status} · called in {row.latency_ms:.0f} ms</span>"
            + dropped)


class RecentCalls(QTableWidget):
    """The calls so far, newest first; each row's Challenge button emits
    :attr:`challengeRequested` with the bounce's frame."""

    challengeRequested = Signal(int)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(0, len(COLUMNS), parent)
        self.setHorizontalHeaderLabels(list(COLUMNS))
        self.verticalHeader().setVisible(False)
        self.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        head = self.horizontalHeader()
        head.setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        head.setSectionResizeMode(2, QHeaderView.ResizeMode.Stretch)
        self._rows: list[CallRow] = []
        self.challenge_enabled = False
        self.challenge_note = ""

    @property
    def calls(self) -> list[CallRow]:
        """The calls shown, newest first."""
        return list(self._rows)

    def add_call(self, row: CallRow, corrects: int | None = None) -> None:
        """Add a call; one that corrects (or confirms) an earlier call replaces it."""
        key = row.frame if corrects is None else corrects
        for k, old in enumerate(self._rows):
            if old.frame == key:
                self._rows.pop(k)
                break
        self._rows.insert(0, row)
        del self._rows[MAX_ROWS:]
        self._rebuild()

    def clear_calls(self) -> None:
        self._rows = []
        self._rebuild()

    def set_challenge(self, enabled: bool, note: str = "") -> None:
        """Whether calls can be challenged (a recording is needed), and why not."""
        self.challenge_enabled, self.challenge_note = bool(enabled), note
        self._rebuild()

    def _rebuild(self) -> None:
        self.setRowCount(len(self._rows))
        for r, row in enumerate(self._rows):
            values = (f"{row.t:.3f}", row.call or "—", row.line.replace("_", " "),
                      f"{row.margin_mm:+.1f}" if row.call else "",
                      f"{row.sigma_mm:.1f}" if row.call else "", row.status)
            for c, text in enumerate(values):
                item = QTableWidgetItem(text)
                if c == 1 and row.call:
                    item.setForeground(Qt.GlobalColor.white)
                    item.setBackground(QBrush(QColor(_call_colour(row.call))))
                    item.setTextAlignment(Qt.AlignmentFlag.AlignCenter)
                if c == 5 and row.dropped_frames:
                    item.setToolTip(f"{row.dropped_frames} frames dropped near this bounce")
                self.setItem(r, c, item)
            button = QPushButton("Challenge")
            button.setEnabled(self.challenge_enabled and row.call is not None)
            button.setToolTip("open the Review workspace at this bounce, on the recording"
                              if self.challenge_enabled else self.challenge_note)
            button.clicked.connect(lambda _=False, f=row.frame: self.challengeRequested.emit(f))
            self.setCellWidget(r, len(COLUMNS) - 1, button)


class LiveHealth(QWidget):
    """The session's health in one strip of labelled values; a problem shows in amber."""

    FIELDS = ("fps", "dropped", "latency", "offset", "recording")

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        lay = QHBoxLayout(self)
        lay.setContentsMargins(6, 2, 6, 2)
        self.labels: dict[str, QLabel] = {}
        for name in self.FIELDS:
            box = QVBoxLayout()
            cap = QLabel(name)
            cap.setStyleSheet(f"color: {PALETTE.caption_text}; font-size: 11px;")
            value = QLabel("—")
            value.setObjectName(f"liveHealth_{name}")
            value.setStyleSheet("font-size: 15px;")
            box.addWidget(cap)
            box.addWidget(value)
            lay.addLayout(box)
            lay.addSpacing(18)
            self.labels[name] = value
        self.state = QLabel("stopped")
        self.state.setStyleSheet("font-size: 15px; font-weight: bold;")
        lay.addStretch(1)
        lay.addWidget(self.state)

    def _set(self, name: str, text: str, problem: bool = False) -> None:
        label = self.labels[name]
        label.setText(text)
        label.setStyleSheet("font-size: 15px;" + (f" color: {PALETTE.warning}; font-weight: "
                                                  "bold;" if problem else ""))

    def set_health(self, *, fps: tuple[float, float], target_fps: float,
                   dropped: tuple[int, int], latency_ms: float | None,
                   offset_frames: float | None, stopped: tuple[bool, bool],
                   recorded_pct: float | None, recorded_gb: float | None) -> None:
        """Show one health report (values as :class:`courtside.core.live.session.Health`
        has them)."""
        parts = []
        for side, rate, stop in zip(("L", "R"), fps, stopped, strict=True):
            parts.append(f"{side} stopped" if stop else f"{side} {rate:.0f}")
        slow = any(stopped) or min(fps) < 0.95 * target_fps
        self._set("fps", " · ".join(parts), slow)
        self._set("dropped", f"{dropped[0]} / {dropped[1]}", sum(dropped) > 0)
        self._set("latency", "—" if latency_ms is None else f"{latency_ms:.0f} ms",
                  latency_ms is not None and latency_ms > 500)
        self._set("offset", "estimating" if offset_frames is None
                  else f"{offset_frames:+.3f} frames")
        if recorded_pct is None:
            self._set("recording", "off")
        else:
            size = (f"{recorded_gb:.1f} GB" if recorded_gb >= 1.0
                    else f"{1000 * recorded_gb:.0f} MB")
            self._set("recording", f"{recorded_pct:.0f}% of frames · {size}",
                      recorded_pct < 99.5)

    def set_state(self, text: str, problem: bool = False) -> None:
        """What the session is doing (starting, live, stopping, stopped)."""
        self.state.setText(text)
        self.state.setStyleSheet("font-size: 15px; font-weight: bold;"
                                 + (f" color: {PALETTE.warning};" if problem else ""))
