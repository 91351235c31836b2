"""Step 2: capture, for one camera or a stereo pair, from a folder of images, a video file
(frames sampled) or a live camera, with a live preview that detects the board on a worker,
captures by itself when the board is steady in a new pose, maps the coverage and says where
to hold the board next."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from PySide6.QtCore import QObject, QTimer, Signal
from PySide6.QtWidgets import (
    QButtonGroup,
    QCheckBox,
    QComboBox,
    QFileDialog,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QRadioButton,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from courtside.core.board.detection import detect_corners_fast
from courtside.core.errors import CourtsideError
from courtside.core.files.images import expand_image_paths
from courtside.widgets.heatmap import HeatmapView
from courtside.widgets.image_view import ImageView

from ..worker import Worker, start
from .view_model import detect_all


class LivePreview(QObject):
    """Pulls frames from a source at the display rate, detects the board on a worker (one
    at a time: frames that arrive meanwhile are dropped, never queued), and feeds the
    auto-capture state machine."""

    frame = Signal(object, object)        # image, Detection or None
    captured = Signal(object, object)     # image, corners
    stopped = Signal(str)                 # reason
    advice = Signal(str)

    def __init__(self, board, source, *, interval_ms: int = 33) -> None:
        super().__init__()
        self.board = board
        self.source = source
        self.auto = None  # made at the first frame, when the image size is known
        self.timer = QTimer(self)
        self.timer.setInterval(interval_ms)
        self.timer.timeout.connect(self._tick)
        self._busy = False
        self._last = None
        self.auto_capture = True
        self.frames_shown = 0
        self.detections_done = 0
        self.frames_dropped = 0
        self.t0 = time.monotonic()

    def start(self) -> None:
        self.t0 = time.monotonic()
        self.timer.start()

    def stop(self, reason: str = "stopped") -> None:
        if self.timer.isActive():
            self.timer.stop()
            try:
                self.source.close()
            finally:
                self.stopped.emit(reason)

    def _tick(self) -> None:
        try:
            img = self.source.read()
        except CourtsideError as exc:
            self.stop(str(exc))
            return
        if img is None:
            self.stop("the source ended or was unplugged")
            return
        self.frames_shown += 1
        self.frame.emit(img, self._last)
        if self._busy:
            self.frames_dropped += 1
            return
        self._busy = True
        w = Worker(detect_corners_fast, img, self.board, pass_callbacks=False)
        w.signals.finished.connect(lambda det, img=img: self._detected(img, det))
        w.signals.failed.connect(lambda _m: self._free())
        self._worker = w
        start(w)

    def _free(self) -> None:
        self._busy = False

    def _detected(self, img, det) -> None:
        self._busy = False
        self.detections_done += 1
        self._last = det
        if not self.timer.isActive():
            return
        if self.auto is None:
            from courtside.core.capture.auto_capture import AutoCapture

            self.auto = AutoCapture(self.board, (img.shape[1], img.shape[0]))
        decision = self.auto.feed(time.monotonic(), det.corners if det.found else None)
        self.advice.emit(decision.reason)
        if self.auto_capture and decision.capture and det.found:
            self.captured.emit(img, det.corners)

    def rates(self) -> tuple[float, float]:
        """Frames shown and detections done per second since the start."""
        dt = max(time.monotonic() - self.t0, 1e-6)
        return self.frames_shown / dt, self.detections_done / dt


class CapturePage(QWidget):
    def __init__(self, workspace) -> None:
        super().__init__()
        self.ws = workspace
        self.model = workspace.model
        self.live: LivePreview | None = None
        # cameras
        self.mono = QRadioButton("One camera")
        self.pair = QRadioButton("Stereo pair (left and right)")
        self.mono.setChecked(len(self.model.cameras) == 1)
        self.pair.setChecked(len(self.model.cameras) == 2)
        grp = QButtonGroup(self)
        grp.addButton(self.mono)
        grp.addButton(self.pair)
        self.target = QComboBox()
        # sources
        self.add_folder = QPushButton("Add a folder of images...")
        self.add_video = QPushButton("Sample frames from a video...")
        self.n_frames = QSpinBox(minimum=3, maximum=500, value=20)
        self.n_frames.setSuffix(" frames")
        self.devices = QComboBox()
        self.refresh_devices = QPushButton("Find cameras")
        self.live_button = QPushButton("Start live preview")
        self.live_video = QPushButton("Preview a video file as live...")
        self.auto = QCheckBox("Capture automatically when steady in a new pose")
        self.auto.setChecked(True)
        self.capture_now = QPushButton("Capture this frame")
        self.detect = QPushButton("Detect corners in all views")
        self.clear = QPushButton("Remove all views")
        self.counts = QLabel()
        self.preview = ImageView()
        self.preview.set_message("No preview: choose a source")
        self.coverage = HeatmapView()
        self.advice = QLabel()
        self.advice.setWordWrap(True)
        self.advice.setStyleSheet("font-size: 13px; padding: 4px; background: #eef5ff;")
        self.rate = QLabel()
        self.tilts = QLabel()
        self.tilts.setWordWrap(True)
        box_cam = QGroupBox("Cameras")
        lc = QHBoxLayout(box_cam)
        lc.addWidget(self.mono)
        lc.addWidget(self.pair)
        lc.addStretch(1)
        lc.addWidget(QLabel("Add views to"))
        lc.addWidget(self.target)
        box_src = QGroupBox("Sources")
        gs = QGridLayout(box_src)
        gs.addWidget(self.add_folder, 0, 0)
        gs.addWidget(self.add_video, 0, 1)
        gs.addWidget(self.n_frames, 0, 2)
        gs.addWidget(QLabel("Live camera"), 1, 0)
        gs.addWidget(self.devices, 1, 1)
        gs.addWidget(self.refresh_devices, 1, 2)
        gs.addWidget(self.live_button, 2, 0)
        gs.addWidget(self.live_video, 2, 1)
        gs.addWidget(self.capture_now, 2, 2)
        gs.addWidget(self.auto, 3, 0, 1, 3)
        right = QVBoxLayout()
        right.addWidget(QLabel("<b>Coverage</b>: corners captured per image cell"))
        right.addWidget(self.coverage, 1)
        right.addWidget(self.tilts)
        right.addWidget(QLabel("<b>Where to hold the board next</b>"))
        right.addWidget(self.advice)
        right.addWidget(self.rate)
        mid = QHBoxLayout()
        mid.addWidget(self.preview, 3)
        mid.addLayout(right, 2)
        bottom = QHBoxLayout()
        bottom.addWidget(self.counts, 1)
        bottom.addWidget(self.clear)
        bottom.addWidget(self.detect)
        nxt = QPushButton("Next: review  ›")
        nxt.clicked.connect(lambda: self.ws.go(2))
        bottom.addWidget(nxt)
        lay = QVBoxLayout(self)
        lay.addWidget(QLabel("<h2>Capture</h2>"))
        lay.addWidget(box_cam)
        lay.addWidget(box_src)
        lay.addLayout(mid, 1)
        lay.addLayout(bottom)
        self.pair.toggled.connect(self._camera_count)
        self.add_folder.clicked.connect(self._ask_folder)
        self.add_video.clicked.connect(self._ask_video)
        self.refresh_devices.clicked.connect(self.find_cameras)
        self.live_button.clicked.connect(self._toggle_live_camera)
        self.live_video.clicked.connect(self._ask_live_video)
        self.capture_now.clicked.connect(self._capture_now)
        self.auto.toggled.connect(lambda on: setattr(self.live, "auto_capture", on)
                                  if self.live else None)
        self.detect.clicked.connect(self.detect_views)
        self.clear.clicked.connect(self._clear)
        self.model.viewsChanged.connect(self._update)
        self._last_frame = None
        self._rate_timer = QTimer(self)
        self._rate_timer.setInterval(1000)
        self._rate_timer.timeout.connect(self._show_rate)
        self._update()
        self.update_guidance()
        self.find_cameras(quiet=True)

    # cameras ------------------------------------------------------------------------
    def _camera_count(self, pair: bool) -> None:
        if any(len(c) for c in self.model.cameras):
            self.ws.window.statusBar().showMessage(
                "changing between one camera and a pair starts a new capture", 6000)
        self.model.set_camera_count(2 if pair else 1)

    def _update(self) -> None:
        names = [c.name for c in self.model.cameras]
        if [self.target.itemText(i) for i in range(self.target.count())] != names:
            self.target.clear()
            self.target.addItems(names)
        parts = []
        for c in self.model.cameras:
            found = sum(1 for d in c.detections if d is not None and d.found)
            pending = sum(1 for d in c.detections if d is None)
            parts.append(f"{c.name}: {len(c)} views, board found in {found}"
                         + (f", {pending} not detected yet" if pending else ""))
        self.counts.setText(";  ".join(parts))
        self.detect.setEnabled(any(len(c) for c in self.model.cameras))
        self.update_coverage()

    # sources ------------------------------------------------------------------------
    def _ask_folder(self) -> None:
        folder = QFileDialog.getExistingDirectory(self, "Folder of calibration images")
        if folder:
            self.add_folder_path(folder)

    def add_folder_path(self, folder: str, camera: str | None = None) -> int:
        """Add every image of ``folder`` to a camera; returns how many were added. A folder
        holding ``left*`` and ``right*`` images fills both cameras of a pair."""
        try:
            paths = expand_image_paths([folder])
        except CourtsideError as exc:
            self.ws.window.show_error("Add images", str(exc))
            return 0
        added = 0
        if camera is None and len(self.model.cameras) == 2:
            left = [p for p in paths if p.name.lower().startswith("left")]
            right = [p for p in paths if p.name.lower().startswith("right")]
            if left and len(left) == len(right):
                for p in left:
                    self.model.camera("left").add(p.name, None, p)
                for p in right:
                    self.model.camera("right").add(p.name, None, p)
                added = len(left) + len(right)
        if not added:
            cam = self.model.camera(camera or self.target.currentText() or "left")
            for p in paths:
                cam.add(p.name, None, p)
            added = len(paths)
        self.ws.window.add_recent(str(folder))
        self.model.viewsChanged.emit()
        self.detect_views()
        return added

    def _ask_video(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Video of the board")
        if path:
            self.add_video_frames(path, self.n_frames.value())

    def add_video_frames(self, path: str, n: int) -> int:
        from courtside.core.capture.sources import sample_frames

        try:
            frames = sample_frames(path, n)
        except CourtsideError as exc:
            self.ws.window.show_error("Sample a video", str(exc))
            return 0
        cam = self.model.camera(self.target.currentText() or "left")
        stem = Path(path).stem
        for k, f in enumerate(frames):
            cam.add(f"{stem}#{k + 1:03d}", f)
        self.model.viewsChanged.emit()
        self.detect_views()
        return len(frames)

    def find_cameras(self, quiet: bool = False) -> list[int]:
        from courtside.core.capture.sources import list_cameras

        found = list_cameras()
        self.devices.clear()
        if not found:
            self.devices.addItem("no camera found")
            self.devices.setEnabled(False)
            self.live_button.setEnabled(False)
            if not quiet:
                self.ws.window.statusBar().showMessage(
                    "no camera found: plug one in and press Find cameras, or use a folder or "
                    "a video", 8000)
        else:
            self.devices.setEnabled(True)
            self.live_button.setEnabled(True)
            self.devices.addItems([f"camera {i}" for i in found])
        return found

    # live preview -------------------------------------------------------------------
    def _toggle_live_camera(self) -> None:
        if self.live is not None:
            self.live.stop("stopped by you")
            return
        from courtside.core.capture.sources import CameraSource

        text = self.devices.currentText()
        if not text.startswith("camera "):
            self.find_cameras()
            return
        try:
            src = CameraSource(int(text.split()[1]))
        except CourtsideError as exc:
            self.ws.window.show_error("Live camera", str(exc))
            return
        self.start_live(src)

    def _ask_live_video(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Video of the board")
        if path:
            from courtside.core.capture.sources import VideoFileSource

            try:
                self.start_live(VideoFileSource(path))
            except CourtsideError as exc:
                self.ws.window.show_error("Preview a video", str(exc))

    def start_live(self, source) -> LivePreview:
        if self.live is not None:
            self.live.stop("replaced")
        self.live = LivePreview(self.model.board, source)
        self.live.auto_capture = self.auto.isChecked()
        self.live.frame.connect(self._show_frame)
        self.live.captured.connect(self._captured)
        self.live.stopped.connect(self._live_stopped)
        self.live.advice.connect(lambda r: self.rate.setToolTip(r))
        self.live_button.setText("Stop live preview")
        self.live_button.setEnabled(True)
        self.live.start()
        self._rate_timer.start()
        return self.live

    def _show_frame(self, img, det) -> None:
        self._last_frame = (img, det)
        self.preview.set_message("")
        self.preview.set_image(img)
        self.preview.set_corners(det.corners if det is not None and det.found else None,
                                 self.model.board.cols)

    def _captured(self, img, corners) -> None:
        from courtside.core.board.detection import Detection

        cam = self.model.camera(self.target.currentText() or "left")
        i = cam.add(f"capture{len(cam) + 1:03d}", img.copy())
        if corners is not None:
            # Provisional: the preview's fast corners; all views are detected again with the
            # full detector when the preview stops.
            cam.detections[i] = Detection(cam.names[i], np.asarray(corners, float), None,
                                          "fast")
        self.model.viewsChanged.emit()
        self.ws.window.statusBar().showMessage(f"captured view {len(cam)} of {cam.name}", 3000)
        self.update_guidance()

    def _capture_now(self) -> None:
        if self._last_frame is not None:
            img, det = self._last_frame
            self._captured(img, det.corners if det is not None and det.found else None)

    def _live_stopped(self, reason: str) -> None:
        self.live = None
        self._rate_timer.stop()
        self.live_button.setText("Start live preview")
        self.live_button.setEnabled(self.devices.currentText().startswith("camera "))
        self.ws.window.statusBar().showMessage(f"live preview: {reason}", 8000)
        if self._last_frame is None:
            self.preview.set_message(f"No preview: {reason}")
        if any(d is None or d.detector == "fast" for c in self.model.cameras
               for d in c.detections):
            self.detect_views()

    def _show_rate(self) -> None:
        if self.live is not None:
            shown, detected = self.live.rates()
            self.rate.setText(f"preview {shown:.0f} fps, detection {detected:.0f} fps, "
                              f"{self.live.frames_dropped} frames dropped while detecting")

    # detection and guidance ---------------------------------------------------------
    def detect_views(self) -> None:
        if self.ws.window.busy:
            return
        self.ws.window.run_task("detecting corners", detect_all, self.model.board,
                                self.model.cameras, on_done=self._detected)

    def _detected(self, detections) -> None:
        self.model.apply_detections(detections)
        missing = [f"{c.name} {c.names[i]}" for c in self.model.cameras
                   for i, d in enumerate(c.detections) if d is not None and not d.found]
        if missing and all(not d.found for c in self.model.cameras for d in c.detections
                           if d is not None):
            b = self.model.board
            self.ws.window.show_error(
                "Board not found", f"No {b.cols}x{b.rows} board was found in any view. Check "
                "the inner-corner counts in the Board step (9x6 for a 10x7-square board).")
        self.update_guidance()

    def update_coverage(self) -> None:
        from courtside.core.capture.coverage import coverage_map

        cam = self.model.camera(self.target.currentText() or self.model.cameras[0].name)
        size = cam.size or (640, 480)
        corners = [d.corners for d in cam.detections if d is not None and d.found]
        cov = coverage_map(corners, size)
        w, h = size
        gx, gy = cov.grid
        u = (np.arange(gx) + 0.5) * w / gx
        v = (np.arange(gy) + 0.5) * h / gy
        self.coverage.set_mask(cov.counts, f"{100 * cov.fraction_covered:.0f}% of the image "
                               "covered", u=u, v=v, label="corners", units="count",
                               image_size=size)

    def update_guidance(self) -> None:
        """Advice from the engine on the next pose that most reduces the uncertainty of fx
        and cx (a quick default calibration of the views so far gives the estimate)."""
        from courtside.core.calibration.pipeline import calibrate
        from courtside.core.capture.guidance import suggest_next_view
        from courtside.core.errors import CalibrationError

        cam = self.model.camera(self.target.currentText() or self.model.cameras[0].name)
        size = cam.size or (640, 480)
        found = [d for d in cam.detections if d is not None and d.found]
        kwargs: dict = {"corners": [d.corners for d in found]}
        if len(found) >= 3:
            try:
                res = calibrate(found, self.model.board, size, method="default")
                kwargs = dict(camera=res.camera, corners=list(res.corners),
                              R_cam_board=list(res.R_cam_board),
                              t_cam_board=list(res.t_cam_board),
                              sigma_px=float(np.std(np.concatenate(res.residuals))))
            except CalibrationError:
                kwargs = dict(corners=[d.corners for d in found])
        try:
            g = suggest_next_view(self.model.board, size, **kwargs)
        except CourtsideError as exc:
            self.advice.setText(str(exc))
            return
        self.guidance = g
        self.advice.setText(g.advice)
        self.show_tilts(kwargs.get("R_cam_board"))
        self.preview.set_polygon(g.best.outline if g.best is not None else None)

    def show_tilts(self, R_cam_board) -> None:
        """Which tilt directions the views cover, from the engine's poses."""
        from courtside.core.capture.coverage import TILT_BINS, tilt_coverage

        if not R_cam_board:
            self.tilts.setText("<b>Tilts</b>: known once 3 views are calibrated")
            return
        tc = tilt_coverage(R_cam_board)
        parts = [f"{b} {tc.counts[b]}" + (f" (up to {tc.max_angle_deg[b]:.0f}°)"
                                          if b != "flat" and tc.counts[b] else "")
                 for b in TILT_BINS]
        missing = (f"; <span style='color:#b00'>missing: {', '.join(tc.missing)}</span>"
                   if tc.missing else "")
        self.tilts.setText("<b>Tilts</b>: " + ", ".join(parts) + missing)

    def _clear(self) -> None:
        if self.live is not None:
            self.live.stop("views removed")
        self.model.set_camera_count(len(self.model.cameras))
