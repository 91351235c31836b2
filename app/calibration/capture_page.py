"""Step 2: capture, for one camera or a stereo pair, from a folder of images, a video file
(frames sampled) or a live camera, with a live preview that detects the board on a worker
(:mod:`.live_preview`), captures by itself when the board is steady in a new pose, maps the
coverage (:mod:`.coverage_panel`) and says where to hold the board next (:mod:`.guidance`,
computed on the worker after each capture)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PySide6.QtCore import QTimer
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

from courtside.core.board.detection import Detection
from courtside.core.capture.guidance import Guidance
from courtside.core.errors import CourtsideError
from courtside.core.files.images import expand_image_paths
from courtside.widgets.image_view import ImageView

from .coverage_panel import CoveragePanel
from .guidance import GuidanceRunner, NextView
from .live_preview import LivePreview
from .view_model import detect_all


class CapturePage(QWidget):
    """The capture step: cameras, sources, the preview with its guidance, the counts."""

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
        self.panel = CoveragePanel()
        self.guidance: Guidance | None = None     # core's ranking, once computed
        self.guidance_runner = GuidanceRunner(workspace.window.tasks, self)
        self.guidance_runner.ready.connect(self._show_guidance)
        self.guidance_runner.failed.connect(self.panel.advice.setText)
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
        mid = QHBoxLayout()
        mid.addWidget(self.preview, 3)
        mid.addWidget(self.panel, 2)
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
        self.live = LivePreview(self.model.board, source, self.ws.window.tasks)
        self.live.auto_capture = self.auto.isChecked()
        self.live.frame.connect(self._show_frame)
        self.live.captured.connect(self._captured)
        self.live.stopped.connect(self._live_stopped)
        self.live.advice.connect(lambda r: self.panel.rate.setToolTip(r))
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
            self.panel.rate.setText(f"preview {shown:.0f} fps, detection {detected:.0f} fps, "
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

    def _guided_camera(self):
        return self.model.camera(self.target.currentText() or self.model.cameras[0].name)

    def update_coverage(self) -> None:
        cam = self._guided_camera()
        corners = [d.corners for d in cam.detections if d is not None and d.found]
        self.panel.show_coverage(corners, cam.size or (640, 480))

    def update_guidance(self) -> None:
        """Ask for advice on the next pose that most reduces the uncertainty of fx and cx
        (a quick default calibration of the views so far gives the estimate). It runs on
        the worker; :meth:`_show_guidance` shows it when it is ready."""
        cam = self._guided_camera()
        found = [d for d in cam.detections if d is not None and d.found]
        self.guidance_runner.request(self.model.board, cam.size or (640, 480), found)

    def _show_guidance(self, result: NextView) -> None:
        g = result.guidance
        self.guidance = g
        self.panel.advice.setText(g.advice)
        self.panel.show_tilts(result.R_cam_board)
        self.preview.set_polygon(g.best.outline if g.best is not None else None)

    def _clear(self) -> None:
        if self.live is not None:
            self.live.stop("views removed")
        self.model.set_camera_count(len(self.model.cameras))
