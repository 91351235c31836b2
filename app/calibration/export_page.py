"""Step 7: export the calibration: courtside JSON, OpenCV YAML, ROS, Kalibr, COLMAP."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtWidgets import (
    QComboBox,
    QFileDialog,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QPlainTextEdit,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from courtside.core.errors import CourtsideError
from courtside.core.io import export_camera, export_rig, save_camera, save_rig

FORMATS = (("courtside", "courtside JSON", "json"), ("opencv", "OpenCV YAML", "yaml"),
           ("ros", "ROS camera_info", "yaml"), ("kalibr", "Kalibr camchain", "yaml"),
           ("colmap", "COLMAP cameras.txt", "txt"))


class ExportPage(QWidget):
    def __init__(self, workspace) -> None:
        super().__init__()
        self.ws = workspace
        self.model = workspace.model
        self.method = QComboBox()
        self.method.addItems(["refined", "default"])
        self.what = QComboBox()
        self.log = QPlainTextEdit(readOnly=True)
        grid = QGridLayout()
        self.buttons = {}
        for k, (fmt, label, _) in enumerate(FORMATS):
            b = QPushButton(f"Export {label}...")
            b.clicked.connect(lambda _=False, f=fmt: self._ask(f))
            grid.addWidget(b, k // 3, k % 3)
            self.buttons[fmt] = b
        top = QHBoxLayout()
        top.addWidget(QLabel("Method"))
        top.addWidget(self.method)
        top.addWidget(QLabel("Export"))
        top.addWidget(self.what)
        top.addStretch(1)
        lay = QVBoxLayout(self)
        lay.addWidget(QLabel("<h2>Export</h2>Each format uses its own ecosystem's field names; "
                             "a camera with terms a format cannot hold is refused, not "
                             "exported wrong."))
        lay.addLayout(top)
        lay.addLayout(grid)
        lay.addWidget(self.log, 1)
        self.model.resultsChanged.connect(self.refresh)
        self.what.setSizeAdjustPolicy(QComboBox.SizeAdjustPolicy.AdjustToContents)
        self.what.setMinimumContentsLength(14)
        ws_window = workspace.window
        ws_window.save_action.triggered.connect(lambda: self._ask("courtside"))
        for fmt, label, _ in FORMATS[1:]:
            action = ws_window.export_menu.addAction(f"{label}...")
            action.triggered.connect(lambda _=False, f=fmt: self._ask(f))
        self.refresh()

    def refresh(self) -> None:
        out = self.model.outcome
        items = []
        if out is not None:
            if out.stereo:
                items.append("stereo rig")
            items += [f"camera {c}" for c in out.results]
        self.what.clear()
        self.what.addItems(items)
        for b in self.buttons.values():
            b.setEnabled(bool(items))

    def _ask(self, fmt: str) -> None:
        if self.model.outcome is None:
            self.ws.window.statusBar().showMessage("nothing to export yet: calibrate first", 5000)
            return
        ext = dict((f, e) for f, _, e in FORMATS)[fmt]
        path, _ = QFileDialog.getSaveFileName(self, "Export", f"calibration.{ext}")
        if path:
            self.export_to(fmt, path)

    def export_to(self, fmt: str, path: str) -> list[Path]:
        """Export the chosen item; errors go to the log and a dialog, never a crash."""
        out = self.model.outcome
        method = self.method.currentText()
        what = self.what.currentText()
        try:
            if what == "stereo rig":
                rig = out.stereo[method].rig
                if fmt == "courtside":
                    written, refits = [save_rig(path, rig)], ()
                else:
                    result = export_rig(rig, fmt, path)
                    written, refits = list(result.files), result.refits
            else:
                res = out.results[what.split(" ", 1)[1]][method]
                if fmt == "courtside":
                    written, refits = [save_camera(path, res)], ()
                else:
                    result = export_camera(res, fmt, path)
                    written, refits = list(result.files), result.refits
        except CourtsideError as exc:
            self.log.appendPlainText(f"{fmt}: {exc}")
            self.ws.window.show_error("Export", str(exc))
            return []
        for refit in refits:   # a format without the lens model: what the refit costs, in pixels
            self.log.appendPlainText(f"{fmt}: {refit.summary()}")
        for p in written:
            self.log.appendPlainText(f"wrote {p}")
        return written
