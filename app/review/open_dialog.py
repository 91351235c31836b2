"""The dialog that picks a review's inputs: the rig, the two videos (or frame folders) and,
optionally, a track file."""

from __future__ import annotations

from PySide6.QtWidgets import (
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QSpinBox,
    QWidget,
)

VIDEO_FILTER = "Videos (*.mp4 *.avi *.mov *.mkv);;All files (*)"


class PathField(QWidget):
    """A path typed or browsed for. ``kind``: "file" (one to open), "save" (one to write),
    "dir" (a folder), or "video" (a file or a folder of frames)."""

    def __init__(self, kind: str, caption: str, filters: str = "") -> None:
        super().__init__()
        self.kind, self.caption, self.filters = kind, caption, filters
        lay = QHBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        self.edit = QLineEdit()
        lay.addWidget(self.edit, 1)
        modes = {"file": ("file",), "save": ("save",), "dir": ("dir",),
                 "video": ("file", "dir")}[kind]
        for mode in modes:
            b = QPushButton("Folder…" if mode == "dir" else "File…")
            b.clicked.connect(lambda _=False, m=mode: self._browse(m))
            lay.addWidget(b)

    def _browse(self, mode: str) -> None:
        if mode == "dir":
            path = QFileDialog.getExistingDirectory(self, self.caption)
        elif mode == "save":
            path, _ = QFileDialog.getSaveFileName(self, self.caption, "", self.filters)
        else:
            path, _ = QFileDialog.getOpenFileName(self, self.caption, "", self.filters)
        if path:
            self.edit.setText(path)

    def text(self) -> str:
        return self.edit.text().strip()


class OpenReviewDialog(QDialog):
    """Pick the rig, the left and right videos, an optional track file and a frame offset."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Open a review")
        form = QFormLayout(self)
        self.rig = PathField("file", "The registered rig", "Rig (*.json)")
        self.left = PathField("video", "The left camera's video or frame folder",
                               VIDEO_FILTER)
        self.right = PathField("video", "The right camera's video or frame folder",
                                VIDEO_FILTER)
        self.track = PathField("file", "A track file (courtside track)", "Track (*.json)")
        self.offset = QSpinBox()
        self.offset.setRange(0, 100000)
        self.offset.setToolTip("frames to skip at the start of the right video")
        form.addRow("Rig (courtside.rig/1, court frame):", self.rig)
        form.addRow("Left video or folder:", self.left)
        form.addRow("Right video or folder:", self.right)
        form.addRow("Track file (optional):", self.track)
        form.addRow("Right frame offset:", self.offset)
        self.fps = QDoubleSpinBox()
        self.fps.setRange(0.0, 10000.0)
        self.fps.setDecimals(2)
        self.fps.setSpecialValueText("from the videos")
        self.fps.setToolTip("frame rate for tracking here; image folders state none")
        form.addRow("Frame rate (fps):", self.fps)
        note = QLabel("Without a track file the ball is tracked here, which takes a while "
                      "for long videos.")
        note.setWordWrap(True)
        form.addRow(note)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Open
                                   | QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self._accept)
        buttons.rejected.connect(self.reject)
        form.addRow(buttons)
        self.error = QLabel()
        self.error.setStyleSheet("color: #c00000;")
        form.addRow(self.error)

    def _accept(self) -> None:
        missing = [name for name, f in (("the rig", self.rig), ("the left video", self.left),
                                        ("the right video", self.right)) if not f.text()]
        if missing:
            self.error.setText("choose " + ", ".join(missing))
            return
        self.accept()

    def values(self) -> tuple[str, str, str, str | None, int, float | None]:
        return (self.rig.text(), self.left.text(), self.right.text(),
                self.track.text() or None, int(self.offset.value()),
                float(self.fps.value()) or None)
