"""The Live workspace: start a live session on two sources, watch both cameras, read each
call as it is made, and challenge any call on the recording.

The session runs in processes of its own (:mod:`courtside.core.live.session`), relayed by a
:class:`~.runner.LiveRunner` thread; the views sample each camera's newest frame
:data:`PREVIEW_MS` apart, so the window never waits for the cameras. **Challenge** cuts the
bounce out of the recording (:func:`courtside.core.live.recording.extract_clip`, on the task
pool) and opens the Review workspace on it, at that bounce, with everything the review
offers (the ball tracked again from the recorded frames, the close-up, the 3D path).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from PySide6.QtCore import Qt, QTimer
from PySide6.QtWidgets import (
    QComboBox,
    QDoubleSpinBox,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QSplitter,
    QVBoxLayout,
    QWidget,
)

from courtside.widgets.image_view import ImageView
from courtside.widgets.live_calls import CallBanner, CallRow, LiveHealth, RecentCalls

from ..review.open_dialog import VIDEO_FILTER, PathField
from .runner import LiveRunner, LiveSettings

PREVIEW_MS = 66
"""How often the views show each camera's newest frame (15 a second)."""
CLIP_BEFORE_S = 2.0
"""Footage cut out before a challenged bounce (the flight into it, the shot before) ..."""
CLIP_AFTER_S = 1.5
"""... and after it."""
NO_RECORDING = "record the session (a record folder) to challenge its calls"


def call_row(call) -> CallRow:
    """What the strip and the banner show of a :class:`~courtside.core.live.caller.LiveCall`."""
    c = call.call
    return CallRow(int(call.frame), float(call.t), None if c is None else c.call,
                   "" if c is None else c.line,
                   float("nan") if c is None else 1000.0 * c.margin_m,
                   float("nan") if c is None else 1000.0 * c.sigma_m, call.status,
                   1000.0 * float(call.latency_s), int(call.dropped_frames), call.serve_box)


def parse_offset_text(text: str) -> float | None:
    """The offset field: "auto" (or empty) or a number of frames."""
    from courtside.core.errors import CourtsideError

    t = text.strip().lower()
    if t in ("", "auto"):
        return None
    try:
        return float(t)
    except ValueError:
        raise CourtsideError(f"the offset is 'auto' or a number of frames, got {text!r}") \
            from None


class LiveWorkspace(QWidget):
    """Start, watch and stop a live session; challenge its calls (see the module)."""

    def __init__(self, window) -> None:
        super().__init__()
        self.window = window
        self.runner: LiveRunner | None = None
        self.settings: LiveSettings | None = None
        self.last_call = None
        self.calls: list = []
        self.summary = None
        self._rig = None
        self._marks: dict[int, np.ndarray] = {}
        lay = QVBoxLayout(self)
        lay.setContentsMargins(6, 6, 6, 6)
        lay.addWidget(self._build_form())
        split = QSplitter(Qt.Orientation.Vertical)
        split.setObjectName("liveSplitter")
        split.setChildrenCollapsible(False)
        cams = QWidget()
        cl = QHBoxLayout(cams)
        cl.setContentsMargins(0, 0, 0, 0)
        self.views: list[ImageView] = []
        for side in ("left", "right"):
            box = QVBoxLayout()
            cap = QLabel(f"{side} camera")
            cap.setObjectName(f"liveCaption_{side}")
            view = ImageView()
            view.set_message("not started")
            box.addWidget(cap)
            box.addWidget(view, 1)
            cl.addLayout(box, 1)
            self.views.append(view)
        split.addWidget(cams)
        below = QWidget()
        bl = QHBoxLayout(below)
        bl.setContentsMargins(0, 0, 0, 0)
        self.banner = CallBanner()
        self.recent = RecentCalls()
        self.recent.set_challenge(False, NO_RECORDING)
        self.recent.challengeRequested.connect(self.challenge)
        bl.addWidget(self.banner, 2)
        bl.addWidget(self.recent, 3)
        split.addWidget(below)
        split.setStretchFactor(0, 3)
        split.setStretchFactor(1, 2)
        lay.addWidget(split, 1)
        self.health = LiveHealth()
        lay.addWidget(self.health)
        self.message = QLabel("Choose the rig and the two sources, or rehearse the demo "
                              "rally.")
        self.message.setWordWrap(True)
        lay.addWidget(self.message)
        self.timer = QTimer(self)
        self.timer.setInterval(PREVIEW_MS)
        self.timer.timeout.connect(self._show_previews)

    # ------------------------------------------------------------------ the form
    def _build_form(self) -> QGroupBox:
        group = QGroupBox("Session")
        self.rig_field = PathField("file", "The registered rig", "Rig (*.json)")
        self.left_field = PathField("video", "The left camera: a video or frame folder "
                                    "(or type a camera index or device)", VIDEO_FILTER)
        self.right_field = PathField("video", "The right camera", VIDEO_FILTER)
        self.fps = QDoubleSpinBox()
        self.fps.setRange(1.0, 1000.0)
        self.fps.setDecimals(2)
        self.fps.setValue(340.0)
        self.offset = QLineEdit("auto")
        self.offset.setToolTip("'auto' estimates it from the ball; or the right camera's "
                               "offset in frames")
        self.pace = QComboBox()
        self.pace.addItems(["realtime", "asap"])
        self.pace.setToolTip("play files and folders at the frame rate (realtime: a "
                             "rehearsal behaves like a match) or as fast as they are read")
        self.record_field = PathField("dir", "A new folder for the recording")
        self.keep = QDoubleSpinBox()
        self.keep.setRange(0.0, 100000.0)
        self.keep.setDecimals(0)
        self.keep.setSpecialValueText("all")
        self.keep.setSuffix(" min")
        self.keep.setToolTip("keep only the last minutes of the recording (a ring)")
        self.calls_field = PathField("save", "Write the calls to", "Calls (*.jsonl)")
        self.court = QComboBox()
        self.court.addItems(["singles", "doubles"])
        rows = QVBoxLayout(group)
        rows.setContentsMargins(8, 4, 8, 4)
        top = QHBoxLayout()
        for label, field in (("Rig:", self.rig_field), ("Left:", self.left_field),
                             ("Right:", self.right_field)):
            top.addWidget(QLabel(label))
            top.addWidget(field, 1)
        middle = QHBoxLayout()
        for label, w, stretch in (("Record to:", self.record_field, 2),
                                  ("keep", self.keep, 0),
                                  ("Calls file:", self.calls_field, 1)):
            middle.addWidget(QLabel(label))
            middle.addWidget(w, stretch)
        small = QHBoxLayout()
        for label, w in (("fps", self.fps), ("offset", self.offset), ("pace", self.pace),
                         ("court", self.court)):
            small.addWidget(QLabel(label))
            small.addWidget(w)
        small.addStretch(1)
        self.start_button = QPushButton("Start")
        self.start_button.clicked.connect(lambda: self.start())
        self.stop_button = QPushButton("Stop")
        self.stop_button.setEnabled(False)
        self.stop_button.clicked.connect(self.stop)
        self.demo_button = QPushButton("Rehearse the demo rally")
        self.demo_button.setToolTip("a rendered rally played as two cameras, recorded, so "
                                    "that its call can be challenged")
        self.demo_button.clicked.connect(self.rehearse_demo)
        for b in (self.start_button, self.stop_button, self.demo_button):
            small.addWidget(b)
        for row in (top, middle, small):
            rows.addLayout(row)
        return group

    def form_settings(self) -> LiveSettings:
        """The form as ``courtside live`` would take it.

        Raises
        ------
        CourtsideError
            A field is missing or malformed.
        """
        from courtside.core.errors import CourtsideError

        missing = [name for name, f in (("the rig", self.rig_field), ("the left source",
                                        self.left_field), ("the right source",
                                                           self.right_field)) if not f.text()]
        if missing:
            raise CourtsideError("choose " + ", ".join(missing))
        keep = float(self.keep.value()) or None
        record = self.record_field.text() or None
        if keep is not None and record is None:
            raise CourtsideError("keeping the last minutes needs a record folder")
        return LiveSettings(self.rig_field.text(), self.left_field.text(),
                            self.right_field.text(), float(self.fps.value()),
                            parse_offset_text(self.offset.text()), self.pace.currentText(),
                            record, keep, self.calls_field.text() or None,
                            self.court.currentText())

    # ------------------------------------------------------------------ running
    @property
    def running(self) -> bool:
        return self.runner is not None and self.runner.running

    def start(self, settings: LiveSettings | None = None) -> None:
        """Start a session with ``settings`` (the form's by default)."""
        from courtside.core.errors import CourtsideError

        if self.running:
            self._say("a session is running: stop it first", error=True)
            return
        try:
            settings = settings or self.form_settings()
            from courtside.core.io.rig_file import load_rig

            self._rig = load_rig(settings.rig)
        except CourtsideError as exc:
            self._say(f"cannot start: {exc}", error=True)
            return
        self.settings = settings
        self._show_settings(settings)
        self.calls, self.last_call, self.summary = [], None, None
        self._marks = {}
        self.recent.clear_calls()
        self.banner.set_call(None)
        self.recent.set_challenge(settings.record is not None, NO_RECORDING)
        runner = LiveRunner(settings, self)
        runner.started.connect(self._on_started)
        runner.call.connect(self._on_call)
        runner.health.connect(self._on_health)
        runner.warning.connect(lambda text: self._say(f"warning: {text}", error=True))
        runner.finished.connect(self._on_finished)
        runner.failed.connect(self._on_failed)
        self.runner = runner
        for b, on in ((self.start_button, False), (self.demo_button, False),
                      (self.stop_button, True)):
            b.setEnabled(on)
        for v in self.views:
            v.set_message("opening the source …")
        self.health.set_state("starting")
        self._say("starting the session: the sources open, the processes start …")
        runner.start()
        self.timer.start()

    def _show_settings(self, s: LiveSettings) -> None:
        """The form shows what runs."""
        for field, value in ((self.rig_field, s.rig), (self.left_field, s.left),
                             (self.right_field, s.right), (self.record_field, s.record),
                             (self.calls_field, s.calls)):
            field.edit.setText(value or "")
        self.fps.setValue(s.fps)
        self.offset.setText("auto" if s.offset is None else f"{s.offset:g}")
        self.pace.setCurrentText(s.pace)
        self.keep.setValue(s.record_minutes or 0.0)
        self.court.setCurrentText(s.court)

    def stop(self) -> None:
        """Finish the session: the sources stop, the rally under way gets its calls."""
        if self.runner is not None:
            self.runner.stop()
            self.stop_button.setEnabled(False)
            self.health.set_state("stopping")
            self._say("stopping: the last calls are being made …")

    def shutdown(self, timeout: float = 15.0) -> None:
        """End a session still running (the window closes)."""
        if self.runner is not None:
            self.runner.stop()
            self.runner.join(timeout)

    def _on_started(self, infos) -> None:
        names = ", ".join(f"{side}: {i.name} ({i.size[0]}x{i.size[1]})"
                          for side, i in zip(("left", "right"), infos, strict=False))
        self.health.set_state("live")
        self._say(f"live — {names}")
        for v in self.views:
            v.set_message(None)

    def _on_call(self, call) -> None:
        self.calls.append(call)
        row = call_row(call)
        self.recent.add_call(row, corrects=call.corrects)
        self.last_call = call
        self.banner.set_call(row)
        if call.call is not None:
            self._mark_bounce(np.array([call.xy[0], call.xy[1], 0.0]))

    def _mark_bounce(self, xyz: np.ndarray) -> None:
        from courtside.core.review.overlays import track_px

        for c, cam in enumerate(self._rig.cameras[:2]):
            self._marks[c] = track_px(xyz.reshape(1, 3), cam)
        self._draw_marks()

    def _draw_marks(self) -> None:
        """The last call's bounce, ringed in each view (the previews are scaled down)."""
        for c, view in enumerate(self.views):
            mark, size = self._marks.get(c), view.image_size()
            if mark is None or size is None or self._rig is None:
                continue
            view.set_points(mark * (size[0] / self._rig.cameras[c].camera.image_size[0]),
                            "#ffe600")

    def _on_health(self, h) -> None:
        share = h.recorded_share
        pct = None if share is None else 100.0 * share
        gb = None if share is None else h.recorded_bytes / 1e9
        self.health.set_health(fps=h.fps, target_fps=self.settings.fps, dropped=h.dropped,
                               latency_ms=None if h.latency_s is None else 1000 * h.latency_s,
                               offset_frames=h.offset_frames, stopped=h.stopped,
                               recorded_pct=pct, recorded_gb=gb)
        for c, stop in enumerate(h.stopped):
            if stop:
                self.views[c].set_message("this camera stopped: no calls without it")

    def _show_previews(self) -> None:
        if self.runner is None:
            return
        shown = self.runner.previews()
        for c, (_slot, img) in shown.items():
            self.views[c].set_image(np.ascontiguousarray(img[..., ::-1]))
        if shown:
            self._draw_marks()

    def _ended(self) -> None:
        self.timer.stop()
        self._show_previews()
        for b, on in ((self.start_button, True), (self.demo_button, True),
                      (self.stop_button, False)):
            b.setEnabled(on)

    def _on_finished(self, summary) -> None:
        self.summary = summary
        self._ended()
        for v in self.views:    # the sources ended with the session: no camera to flag
            v.set_message(None)
        self.health.set_state("stopped")
        bounces = sum(1 for c in summary.calls if c.kind != "provisional" and c.call)
        where = (f"; the recording is in {self.settings.record}"
                 if self.settings.record else "")
        self._say(f"session over: {summary.paired} frame pairs, {bounces} bounces called, "
                  f"{summary.dropped[0]}/{summary.dropped[1]} frames dropped{where}")

    def _on_failed(self, message: str) -> None:
        self._ended()
        self.health.set_state("failed", problem=True)
        first = message.splitlines()[0] if message else "the session failed"
        self._say(f"the session failed: {first}", error=True)
        self.window.show_error("Live session", message)

    def _say(self, text: str, error: bool = False) -> None:
        self.message.setText(text)
        self.message.setStyleSheet("color: #b36b00;" if error else "")

    # ------------------------------------------------------------------ the demo
    def rehearse_demo(self) -> None:
        """The review demo's rendered rally, played as two cameras at 340 fps and recorded
        in the user's data folder."""
        from courtside.core.demo.review import FPS, review_demo

        from ..settings import data_dir

        def ready(demo) -> None:
            folder = data_dir() / "live-recordings" / time.strftime("demo-%Y%m%d-%H%M%S")
            self.start(LiveSettings(str(demo.rig_path), str(demo.left_dir),
                                    str(demo.right_dir), FPS, 0.0,
                                    self.pace.currentText(), str(folder)))

        if self.window.run_task("preparing the demo rally", review_demo,
                                on_done=ready) is None:
            self._say("another task is running; wait for it, or cancel it", error=True)
            return
        self._say("preparing the demo rally …")

    # ------------------------------------------------------------------ challenge
    def challenge(self, frame: int) -> None:
        """Open the Review workspace at the bounce of ``frame``, on the recording."""
        from courtside.core.live.recording import extract_clip
        from courtside.core.tracking.serve import AUTO  # serves judged as live judges them

        s = self.settings
        if s is None or s.record is None:
            self._say(NO_RECORDING, error=True)
            return
        fps = s.fps
        out = Path(s.record) / "challenges" / f"frame_{frame:08d}"
        first, last = frame - round(CLIP_BEFORE_S * fps), frame + round(CLIP_AFTER_S * fps)

        def cut(progress=None, cancelled=None):
            return extract_clip(s.record, max(first, 0), last, out, progress=progress,
                                cancelled=cancelled)

        def done(clip) -> None:
            review = getattr(self.window, "review", None)
            if review is None:
                self._say(f"the clip is in {out}; no Review workspace to open it in")
                return
            target = frame - clip.first_slot

            def at_bounce() -> None:
                model = review.model
                frames = list(model.bounce_frames)
                if frames:
                    k = int(np.argmin([abs(f - target) for f in frames]))
                    model.select_bounce(k)
                    model.set_frame(frames[k])
                else:
                    model.set_frame(max(target, 0))

            review.open(s.rig, str(clip.left), str(clip.right), None, fps=fps,
                        then=at_bounce, line_set=s.court, serve_box=AUTO)
            self.window.sidebar.setCurrentRow(self.window.stack.indexOf(review))
            after = (clip.first_slot + clip.frames - 1 - frame) / fps
            short = (f"; the clip ends {after:.2f} s after the bounce (the recording had "
                     "not gone further yet: challenge again for more)"
                     if after < CLIP_AFTER_S - 0.1 else "")
            self._say(f"challenge: the bounce at frame {frame} opened in Review "
                      f"(clip in {out}){short}")

        if self.window.run_task("cutting the challenged bounce out of the recording", cut,
                                on_done=done) is None:
            self._say("challenge: another task is running; wait for it, or cancel it, and "
                      "challenge again", error=True)
            return
        self._say(f"challenge: cutting frame {frame} out of the recording …")
