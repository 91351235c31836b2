"""Step 7: register the calibrated cameras to the court, each on its own.

Per camera: open a court image or a frame of a video; click named keypoints (with a loupe;
drag to adjust, Delete to remove) or let core find the court; then refine the pose on the
painted lines, on the worker with progress and Cancel. The page shows the court model over
the image before and after the refinement, each edge point the fit used coloured by its
residual, each click's residual, the lines' estimated widths, and every camera on a top
view of the court with the uncertainty of its position. "Save registered rig" writes
``courtside.rig/1`` with its ``"registration"`` block, atomically; the rig then opens in the
Review workspace and goes into the session.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDoubleSpinBox,
    QFileDialog,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from courtside.core.errors import CourtsideError
from courtside.core.io import load_camera

from . import court_tasks as tasks
from .court_jobs import CourtJobs
from .court_model import CourtModel
from .court_rig import CourtRigActions
from .court_state import court_state, restore_court
from .court_view import CourtRegistrationView

IMAGE_FILTER = "Images (*.png *.jpg *.jpeg *.bmp *.tif *.tiff);;All files (*)"
VIDEO_FILTER = "Videos (*.mp4 *.avi *.mov *.mkv);;All files (*)"
ERROR_STYLE = "color: #c00000;"


class CourtPage(QWidget):
    """The Court step of the calibration wizard."""

    def __init__(self, workspace) -> None:
        super().__init__()
        self.ws = workspace
        self.window = workspace.window
        self.court = CourtModel()
        # cameras
        self.camera = QComboBox()
        self.camera.setMinimumContentsLength(12)
        self.name = QLineEdit()
        self.name.setPlaceholderText("camera name")
        self.name.setMaximumWidth(150)
        self.add_file = QPushButton("Add a camera file…")
        self.add_file.setToolTip("a courtside.camera/1 file (courtside calibrate)")
        self.remove = QPushButton("Remove camera")
        self.earlier = QPushButton("▲")
        self.later = QPushButton("▼")
        for b, where in ((self.earlier, "earlier"), (self.later, "later")):
            b.setToolTip(f"move this camera {where} in the rig's camera order (track "
                         "--left/--right read the first two)")
            b.setFixedWidth(30)
        # image
        self.open_image = QPushButton("Open court image…")
        self.open_video = QPushButton("Frame of a video…")
        self.frame = QSpinBox(minimum=0, maximum=10_000_000)
        self.frame.setPrefix("frame ")
        self.frame.setToolTip("the frame of the video to use (0 is the first)")
        self.source = QLabel()
        self.source.setStyleSheet("color: #606060;")
        # actions
        self.find = QPushButton("Find the court")
        self.find.setToolTip("find the court in the image alone (the camera must see at "
                             "least the near half of the court)")
        self.refine = QPushButton("Refine on the lines")
        self.refine.setToolTip("fit both edges of every visible painted line, starting from "
                               "the clicks (or the court found)")
        self.distortion = QCheckBox("also refine k1, k2")
        self.distortion.setToolTip("refine the lens distortion on the lines too, with the "
                                   "checkerboard calibration as its prior")
        self.principal = QCheckBox("and cx, cy")
        self.principal.setToolTip("refine the principal point on the lines too, with the "
                                  "checkerboard calibration as its prior (the court is flat: "
                                  "it tells the principal point from a turn of the camera "
                                  "only weakly)")
        self.noise = QDoubleSpinBox(minimum=0.1, maximum=20.0, value=tasks.CLICK_SIGMA_PX,
                                    singleStep=0.5)
        self.noise.setSuffix(" px")
        self.noise.setToolTip("how far off a click may be (1 sigma): scales the test that "
                              "finds clicks contradicting the others")
        self.save = QPushButton("Save registered rig…")
        self.to_review = QPushButton("Open in Review…")
        self.message = QLabel()
        self.message.setWordWrap(True)
        self.message.setObjectName("courtMessage")
        self.view = CourtRegistrationView()
        self.picker = self.view.picker
        self.jobs = CourtJobs(self)
        self.rig_actions = CourtRigActions(self)
        self._layout()
        self._connect()
        self._calibrated()
        self.refresh_cameras()

    # ------------------------------------------------------------------ layout
    def _layout(self) -> None:
        r1 = QHBoxLayout()
        r1.addWidget(QLabel("<h2>Court</h2>"))
        r1.addSpacing(12)
        for w in (QLabel("Camera"), self.camera, self.earlier, self.later, QLabel("name"),
                  self.name, self.add_file, self.remove):
            r1.addWidget(w)
        r1.addStretch(1)
        r2 = QHBoxLayout()
        for w in (self.open_image, self.open_video, self.frame):
            r2.addWidget(w)
        r2.addWidget(self.source, 1)
        r3 = QHBoxLayout()
        for w in (self.find, self.refine, self.distortion, self.principal,
                  QLabel("click noise"), self.noise):
            r3.addWidget(w)
        r3.addStretch(1)
        r3.addWidget(self.save)
        r3.addWidget(self.to_review)
        lay = QVBoxLayout(self)
        lay.addLayout(r1)
        lay.addLayout(r2)
        lay.addLayout(r3)
        lay.addWidget(self.message)
        lay.addWidget(self.view, 1)

    def _connect(self) -> None:
        model = self.ws.model
        model.resultsChanged.connect(self._calibrated)
        self.court.camerasChanged.connect(self.refresh_cameras)
        self.court.cameraChanged.connect(self._camera_changed)
        self.court.rigChanged.connect(self._update_buttons)
        self.camera.currentIndexChanged.connect(lambda _: self.show_camera())
        self.name.editingFinished.connect(self._rename)
        self.add_file.clicked.connect(self._ask_camera_file)
        self.remove.clicked.connect(self._remove_camera)
        self.earlier.clicked.connect(lambda: self._move(-1))
        self.later.clicked.connect(lambda: self._move(+1))
        self.open_image.clicked.connect(self._ask_image)
        self.open_video.clicked.connect(self._ask_video)
        self.frame.editingFinished.connect(self._frame_changed)
        self.noise.editingFinished.connect(self._noise_changed)
        self.find.clicked.connect(self.find_court)
        self.refine.clicked.connect(self.refine_lines)
        self.save.clicked.connect(self.rig_actions.ask_save)
        self.to_review.clicked.connect(lambda: self.open_in_review())
        self.picker.keypointPlaced.connect(self._placed)
        self.picker.keypointRemoved.connect(self._removed)
        self.view.lines.lineSelected.connect(self._line_selected)
        self.window.busyChanged.connect(lambda _: self._update_buttons())

    # ------------------------------------------------------------------ cameras
    def current_index(self) -> int | None:
        i = self.camera.currentIndex()
        return i if 0 <= i < len(self.court.cameras) else None

    def current(self):
        i = self.current_index()
        return None if i is None else self.court.cameras[i]

    def _calibrated(self) -> None:
        self.court.sync_calibration(self.ws.model.outcome, self.ws.model.cameras)

    def refresh_cameras(self) -> None:
        keep = self.camera.currentText()
        names = self.court.names()
        self.camera.blockSignals(True)
        self.camera.clear()
        self.camera.addItems(names)
        self.camera.setCurrentIndex(names.index(keep) if keep in names else (0 if names
                                                                              else -1))
        self.camera.blockSignals(False)
        self.show_camera()
        self.show_top_view()

    def fit_options(self) -> dict:
        """The line fit's options as chosen on the page, for the worker bodies."""
        return {"refine_distortion": self.distortion.isChecked(),
                "refine_principal_point": self.principal.isChecked(),
                "point_sigma_px": self.noise.value()}

    def select_camera(self, name: str) -> None:
        self.camera.setCurrentIndex(self.court.index(name))

    def _rename(self) -> None:
        i = self.current_index()
        if i is None or self.name.text().strip() == self.court.cameras[i].name:
            return
        if not self.court.rename(i, self.name.text()):
            self.say("a camera name must be given and differ from the other cameras'",
                     error=True)
            self.name.setText(self.court.cameras[i].name)

    def _ask_camera_file(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "A calibrated camera",
                                              "", "Camera (*.json)")
        if path:
            self.add_camera_file(path)

    def add_camera_file(self, path: str) -> int | None:
        """Add a camera calibrated elsewhere (``courtside.camera/1``)."""
        try:
            result = load_camera(path)
        except CourtsideError as exc:
            self.say(str(exc), error=True)
            return None
        i = self.court.add_camera(Path(path).stem, result, str(path))
        self.camera.setCurrentIndex(i)
        return i

    def _move(self, step: int) -> None:
        i = self.current_index()
        if i is not None and 0 <= i + step < len(self.court.cameras):
            name = self.court.cameras[i].name
            self.court.move(i, i + step)
            self.select_camera(name)

    def _remove_camera(self) -> None:
        i = self.current_index()
        if i is not None:
            self.court.remove_camera(i)

    # ------------------------------------------------------------------ images
    def _ask_image(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "A frame of the court from this camera",
                                              "", IMAGE_FILTER)
        if path:
            self.open_court_image(path)

    def _ask_video(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "A video from this camera", "",
                                              VIDEO_FILTER)
        if path:
            self.open_court_image(path, self.frame.value())

    def _frame_changed(self) -> None:
        cam = self.current()
        if cam is not None and cam.frame is not None and cam.image_path is not None \
                and cam.frame != self.frame.value():
            self.open_court_image(str(cam.image_path), self.frame.value())

    # ------------------------------------------------------------------ clicks
    def _placed(self, name: str, u: float, v: float) -> None:
        i = self.current_index()
        if i is not None:
            self.court.set_click(i, name, u, v)

    def _removed(self, name: str) -> None:
        i = self.current_index()
        if i is not None:
            self.court.remove_click(i, name)

    def _noise_changed(self) -> None:
        """The click test scales with the stated noise: test the clicks again."""
        i = self.current_index()
        if i is not None and self.court.cameras[i].clicks:
            self.court.set_clicks(i, self.court.cameras[i].clicks)

    # ------------------------------------------------------------------ core work
    def open_court_image(self, path: str, frame: int | None = None) -> None:
        """Read a court image (or frame ``frame`` of a video) for the current camera."""
        self.jobs.open_court_image(path, frame)

    def find_court(self) -> None:
        self.jobs.find_court()

    def refine_lines(self) -> None:
        self.jobs.refine_lines()

    def failed(self, i: int, title: str, message: str) -> None:
        self.jobs.failed(i, title, message)

    def save_rig(self, path: str) -> None:
        """Register every camera with a court image together and write the rig to
        ``path`` (:class:`~.court_rig.CourtRigActions`)."""
        self.rig_actions.save_rig(path)

    def open_in_review(self, ask: bool = True) -> bool:
        return self.rig_actions.open_in_review(ask)

    # ------------------------------------------------------------------ session
    def state(self, folder: Path) -> dict | None:
        """What a session keeps of this page (:mod:`.court_state`)."""
        return court_state(self, folder)

    def restore(self, state: dict | None, folder: Path, find) -> list[str]:
        """Put a session's state back (nothing for a session without one)."""
        return [] if state is None else restore_court(self, state, folder, find)

    def clear(self) -> None:
        """No camera, no rig (a session is being opened)."""
        self.court.restore([], None, None, None, ())

    # ------------------------------------------------------------------ showing
    def say(self, text: str, *, error: bool = False) -> None:
        self.message.setText(text)
        self.message.setStyleSheet(ERROR_STYLE if error else "")

    def _camera_changed(self, i: int) -> None:
        if i == self.current_index():
            cam = self.court.cameras[i]
            if cam.clicked is None and len(cam.clicks) >= tasks.MIN_CLICKS and not cam.error:
                self.jobs.update_clicked_pose(i)   # emits cameraChanged again when posed
                if self.court.cameras[i].clicked is not None:
                    return
            self.show_camera()
        self.show_top_view()

    def show_camera(self) -> None:
        """Everything about the current camera: image, clicks, overlays, tables."""
        cam = self.current()
        self._update_buttons()
        if cam is None:
            self.name.setText("")
            self.source.setText("")
            self.view.show_nothing("No camera to register yet: calibrate one in this "
                                   "wizard, or add a camera file")
            return
        self.name.setText(cam.name)
        self.source.setText(self._source_text(cam))
        if cam.frame is not None:
            self.frame.setValue(cam.frame)
        self.view.show_camera(cam)
        if cam.error:
            self.say(f"{cam.name}: {cam.error}", error=True)
        elif self.message.styleSheet() == ERROR_STYLE:    # what went wrong was put right
            self.say("")

    def _source_text(self, cam) -> str:
        if cam.image_path is None:
            return "no court image yet"
        where = f"frame {cam.frame} of " if cam.frame is not None else ""
        size = f" ({cam.image.shape[1]}x{cam.image.shape[0]})" if cam.image is not None else ""
        return f"{where}{cam.image_path}{size}"

    def show_top_view(self) -> None:
        self.view.show_cameras(self.court.cameras)

    def _line_selected(self, line: str) -> None:
        table = self.view.lines
        self.say(f"{line.replace('_', ' ')}: {table.cell_text(line, 'points')} edge "
                 f"points, rms {table.cell_text(line, 'rms (px)')} px")

    def _update_buttons(self) -> None:
        cam = self.current()
        idle = not self.window.busy
        has_image = cam is not None and cam.image is not None
        for w in (self.remove, self.open_image, self.open_video, self.name):
            w.setEnabled(cam is not None and idle)
        i = self.current_index()
        self.earlier.setEnabled(idle and i is not None and i > 0)
        self.later.setEnabled(idle and i is not None and i < len(self.court.cameras) - 1)
        self.find.setEnabled(has_image and idle)
        self.refine.setEnabled(has_image and idle)
        with_images = sum(c.image is not None for c in self.court.cameras)
        self.save.setEnabled(idle and with_images >= 2)
        self.to_review.setEnabled(self.court.rig_path is not None)
