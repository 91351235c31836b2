"""Step 3: corner review: thumbnails, a large view with the corners and their order, a
status and an accept toggle per view, re-detection, and residual arrows after calibration."""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDoubleSpinBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from courtside.core.board.detection import detect_corners
from courtside.core.errors import CourtsideError
from courtside.core.files.images import read_gray
from courtside.widgets.image_view import ImageView
from courtside.widgets.thumbnail_strip import ThumbnailStrip


class ReviewPage(QWidget):
    def __init__(self, workspace) -> None:
        super().__init__()
        self.ws = workspace
        self.model = workspace.model
        self.camera = QComboBox()
        self.strip = ThumbnailStrip(pool=workspace.window.tasks.pool("thumbnails"))
        self.strip.setFixedHeight(128)
        self.view = ImageView()
        self.status = QLabel()
        self.status.setWordWrap(True)
        self.accept = QCheckBox("Use this view")
        self.redetect = QPushButton("Re-detect with the other detector")
        self.magnify = QDoubleSpinBox(minimum=1.0, maximum=5000.0, value=200.0, decimals=0,
                                      suffix=" x")
        self.magnify.setToolTip("Residual arrows are drawn this many times longer than they are")
        self.method = QComboBox()
        self.method.addItems(["refined", "default"])
        top = QHBoxLayout()
        top.addWidget(QLabel("Camera"))
        top.addWidget(self.camera)
        top.addStretch(1)
        top.addWidget(QLabel("Residual arrows of"))
        top.addWidget(self.method)
        top.addWidget(QLabel("magnified"))
        top.addWidget(self.magnify)
        bottom = QHBoxLayout()
        bottom.addWidget(self.status, 1)
        bottom.addWidget(self.accept)
        bottom.addWidget(self.redetect)
        lay = QVBoxLayout(self)
        lay.addWidget(QLabel("<h2>Corner review</h2>"))
        lay.addLayout(top)
        lay.addWidget(self.strip)
        lay.addWidget(self.view, 1)
        lay.addLayout(bottom)
        self.current = -1
        self._shown = None
        self.camera.currentTextChanged.connect(self._camera_changed)
        self.strip.currentChanged.connect(self.show_view)
        self.accept.toggled.connect(self._accept_toggled)
        self.redetect.clicked.connect(self._redetect)
        self.magnify.valueChanged.connect(lambda _: self.show_view(self.current))
        self.method.currentTextChanged.connect(lambda _: self.show_view(self.current))
        self.model.viewsChanged.connect(self.refresh)
        self.model.resultsChanged.connect(lambda: self.show_view(self.current))
        self.refresh()

    def cam(self):
        name = self.camera.currentText() or self.model.cameras[0].name
        return self.model.camera(name)

    def refresh(self) -> None:
        names = [c.name for c in self.model.cameras]
        if [self.camera.itemText(i) for i in range(self.camera.count())] != names:
            self.camera.blockSignals(True)
            self.camera.clear()
            self.camera.addItems(names)
            self.camera.blockSignals(False)
            self._camera_changed()
            return
        if self._shown != (self.cam().name, len(self.cam())):
            self._camera_changed()
            return
        self._update_statuses()
        self.show_view(self.current)

    def _camera_changed(self, *_):
        cam = self.cam()
        self._shown = (cam.name, len(cam))
        self.strip.set_items(list(cam.names), self._thumbnail)
        self._update_statuses()
        self.current = -1
        if len(cam):
            self.strip.set_current(0)
            self.show_view(0)
        else:
            self.view.set_image(None)
            self.view.set_message("No views yet: add images in the Capture step")
            self.status.setText("")

    def _thumbnail(self, i: int) -> np.ndarray:
        """The pixels of thumbnail ``i`` (on the strip's worker thread). A view not yet in
        memory is read for its thumbnail and not kept, so that scrolling through hundreds
        of views does not pin every full image in memory."""
        cam = self.cam()
        img = cam.images[i] if i < len(cam.images) else None
        path = cam.paths[i] if i < len(cam.paths) else None
        if img is None and path is not None:
            try:
                img = read_gray(path)
            except CourtsideError:
                img = None
        if img is None:  # unreadable: a dark tile (the status badge says why)
            return np.full((48, 64), 40, np.uint8)
        return img

    def _update_statuses(self) -> None:
        cam = self.cam()
        for i, d in enumerate(cam.detections):
            if d is None:
                self.strip.set_status(i, "grey", "not detected yet")
            elif not cam.accepted[i]:
                self.strip.set_status(i, "grey", "excluded")
            elif d.found:
                self.strip.set_status(i, "green", f"{d.detector} detector")
            else:
                self.strip.set_status(i, "red", d.reason or "board not found")

    def _result_for(self, cam_name: str, index: int):
        """The residuals of view ``index`` in the chosen method's result, if it was used."""
        out = self.model.outcome
        if out is None or cam_name not in out.results:
            return None, None
        res = out.results[cam_name][self.method.currentText()]
        used = [i for i, v in enumerate(res.views) if v.used]
        if index not in used:
            return None, res.views[index] if index < len(res.views) else None
        k = used.index(index)
        return (res.corners[k], res.residuals[k]), res.views[index]

    def show_view(self, i: int) -> None:
        cam = self.cam()
        if i < 0 or i >= len(cam):
            return
        self.current = i
        img = cam.image_safe(i)
        self.view.set_image(img)
        d = cam.detections[i]
        self.view.set_message("" if img is not None else
                              f"{cam.names[i]}: {d.reason if d is not None else 'unreadable'}")
        self.view.set_corners(d.corners if d is not None and d.found else None,
                              self.model.board.cols)
        fitted, report = self._result_for(cam.name, i)
        if fitted is not None:
            corners, res = fitted
            self.view.set_residuals(corners, np.nan_to_num(res), self.magnify.value())
        else:
            self.view.set_residuals(None, None, 1.0)
        self.accept.blockSignals(True)
        self.accept.setChecked(cam.accepted[i])
        self.accept.setEnabled(d is not None and d.found)
        self.accept.blockSignals(False)
        other = "classic" if d is None or d.detector != "classic" else "sb"
        self.redetect.setText(f"Re-detect with the {other} detector")
        self.redetect.setProperty("other", other)
        parts = [f"<b>{cam.names[i]}</b> ({i + 1} of {len(cam)})"]
        if d is None:
            parts.append("not detected yet: run detection in the Capture step")
        elif d.found:
            parts.append(f"{len(d.corners)} corners found by the {d.detector} detector")
        else:
            parts.append(f"<span style='color:#b00'>no corners: {d.reason}</span>")
        if report is not None:
            if report.used:
                parts.append(f"RMS {report.rms_px:.3f} px ({self.method.currentText()}); "
                             f"arrows x{self.magnify.value():.0f}")
            elif report.rejected_because:
                parts.append(f"not used by {self.method.currentText()}: "
                             f"{report.rejected_because}")
        if not cam.accepted[i]:
            parts.append("excluded by you")
        self.status.setText(" &nbsp;·&nbsp; ".join(parts))

    def select(self, camera: str, view: int, corner: int | None = None) -> None:
        """Open a view (and mark a corner), e.g. from a click in the results' scatter."""
        self.camera.setCurrentText(camera)
        self.strip.set_current(view)
        self.show_view(view)
        cam = self.cam()
        d = cam.detections[view]
        if corner is not None and d is not None and d.found:
            self.view.set_points(d.corners[corner : corner + 1], "magenta")

    def _accept_toggled(self, on: bool) -> None:
        if self.current >= 0:
            self.model.set_accepted(self.cam().name, self.current, on)

    def _redetect(self) -> None:
        cam, i = self.cam(), self.current
        if i < 0 or cam.image_safe(i) is None:
            return
        det = detect_corners(cam.image(i), self.model.board,
                             detector=self.redetect.property("other"), name=cam.names[i])
        if not det.found:
            self.ws.window.statusBar().showMessage(
                f"{cam.names[i]}: the {self.redetect.property('other')} detector found no "
                f"board either ({det.reason})", 8000)
            return
        self.model.set_detection(cam.name, i, det)

    def keyPressEvent(self, event) -> None:
        if event.key() in (Qt.Key.Key_Left, Qt.Key.Key_Right) and self.current >= 0:
            step = -1 if event.key() == Qt.Key.Key_Left else 1
            j = min(max(self.current + step, 0), len(self.cam()) - 1)
            self.strip.set_current(j)
            self.show_view(j)
        else:
            super().keyPressEvent(event)
