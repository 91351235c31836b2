"""Step 1: the board: inner corners, square size, a drawing, and a printable export."""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtGui import QImage, QPixmap
from PySide6.QtWidgets import (
    QComboBox,
    QDoubleSpinBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from courtside.core.board.spec import BoardSpec
from courtside.core.errors import CourtsideError


def board_drawing(board: BoardSpec, px_per_square: int = 28) -> np.ndarray:
    """A picture of the board (with its quiet zone and corner 0 marked), uint8 RGB."""
    n_x, n_y = board.cols + 1, board.rows + 1
    m = px_per_square // 2
    w, h = n_x * px_per_square + 2 * m, n_y * px_per_square + 2 * m
    yy, xx = np.mgrid[0:h, 0:w]
    bx = ((xx - m) / px_per_square - 1) * board.square_m
    by = ((yy - m) / px_per_square - 1) * board.square_m
    inside = (xx >= m) & (xx < w - m) & (yy >= m) & (yy < h - m)
    black = board.is_black(bx, by) & inside
    img = np.full((h, w, 3), 245, np.uint8)
    img[black] = 30
    # corner 0 (at board (0, 0)): a red dot; the direction of corner 1: a short red tick
    cx, cy = m + px_per_square, m + px_per_square
    r = max(3, px_per_square // 6)
    dot = (xx - cx) ** 2 + (yy - cy) ** 2 <= r * r
    img[dot] = (220, 40, 40)
    return img


class BoardPage(QWidget):
    def __init__(self, workspace) -> None:
        super().__init__()
        self.ws = workspace
        s = workspace.model
        self.cols = QSpinBox(minimum=2, maximum=40, value=s.board.cols)
        self.rows = QSpinBox(minimum=2, maximum=40, value=s.board.rows)
        self.square = QDoubleSpinBox(minimum=1.0, maximum=500.0, decimals=2, suffix=" mm",
                                     value=s.board.square_m * 1000)
        self.paper = QComboBox()
        self.paper.addItems(["A4", "A3"])
        for w in (self.cols, self.rows, self.square):
            w.setMaximumWidth(140)
        form = QFormLayout()
        form.addRow("Inner corners across (columns)", self.cols)
        form.addRow("Inner corners down (rows)", self.rows)
        form.addRow("Square size", self.square)
        self.note = QLabel()
        self.note.setWordWrap(True)
        self.picture = QLabel(alignment=Qt.AlignmentFlag.AlignCenter)
        self.picture.setMinimumSize(320, 240)
        pdf = QPushButton("Export printable PDF...")
        png = QPushButton("Export printable PNG...")
        pdf.clicked.connect(lambda: self._export("pdf"))
        png.clicked.connect(lambda: self._export("png"))
        nxt = QPushButton("Next: capture  ›")
        nxt.clicked.connect(lambda: self.ws.go(1))
        row = QHBoxLayout()
        row.addWidget(QLabel("Paper"))
        row.addWidget(self.paper)
        row.addWidget(pdf)
        row.addWidget(png)
        row.addStretch(1)
        row.addWidget(nxt)
        lay = QVBoxLayout(self)
        title = QLabel("<h2>Board</h2>Count the <b>inner</b> corners, where four squares meet "
                       "(9x6 for OpenCV's sample board). The red dot marks corner 0.")
        title.setWordWrap(True)
        lay.addWidget(title)
        lay.addLayout(form)
        lay.addWidget(self.picture, 1)
        lay.addWidget(self.note)
        lay.addLayout(row)
        for w in (self.cols, self.rows, self.square):
            w.valueChanged.connect(self._changed)
        self._changed()

    def board(self) -> BoardSpec:
        return BoardSpec(self.cols.value(), self.rows.value(), self.square.value() / 1000)

    def _changed(self) -> None:
        b = self.board()
        self.ws.model.set_board(b)
        img = np.ascontiguousarray(board_drawing(b))
        q = QImage(img.data, img.shape[1], img.shape[0], 3 * img.shape[1],
                   QImage.Format.Format_RGB888).copy()
        self.picture.setPixmap(QPixmap.fromImage(q).scaled(
            640, 420, Qt.AspectRatioMode.KeepAspectRatio,
            Qt.TransformationMode.SmoothTransformation))
        sym = ("corner 0 is fixed by the colours" if b.colour_asymmetric else
               "colour-symmetric board: keep it roughly upright so corner 0 stays the same")
        self.note.setText(f"{b.cols} x {b.rows} inner corners ({b.cols + 1} x {b.rows + 1} "
                          f"squares), {(b.cols + 1) * b.square_m * 100:.1f} x "
                          f"{(b.rows + 1) * b.square_m * 100:.1f} cm without the white margin; "
                          f"{sym}.")

    def _export(self, kind: str) -> None:
        path, _ = QFileDialog.getSaveFileName(self, "Save the printable board",
                                              f"board-{self.cols.value()}x{self.rows.value()}"
                                              f".{kind}", f"{kind.upper()} (*.{kind})")
        if path:
            self.export_to(path, kind)

    def export_to(self, path: str, kind: str) -> bool:
        from courtside.core.capture.printable_board import save_board_pdf, save_board_png

        try:
            if kind == "pdf":
                save_board_pdf(path, self.board(), paper=self.paper.currentText())
            else:
                save_board_png(path, self.board(), dpi=300, paper=self.paper.currentText())
        except CourtsideError as exc:
            self.ws.window.show_error("Printable board", str(exc))
            return False
        self.ws.window.statusBar().showMessage(f"wrote {path}", 6000)
        return True
