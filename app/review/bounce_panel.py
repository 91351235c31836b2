"""Bounce review: the list of bounces, the line close-up of the selected one, the raw
frames around it from both cameras, and its speeds."""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QRect, QSize, Qt, Signal
from PySide6.QtGui import QColor, QPainter, QPen, QPixmap
from PySide6.QtWidgets import (
    QAbstractItemView,
    QGridLayout,
    QHeaderView,
    QLabel,
    QSizePolicy,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from courtside.widgets.bounce_closeup import BounceCloseupView
from courtside.widgets.qt_images import numpy_to_qimage

from .view_model import ReviewModel

COLUMNS = ("t (s)", "call", "line", "margin (mm)", "± σ (mm)", "confidence",
           "in / out (km/h)")
AROUND = 3          # raw frames shown either side of the bounce
CROP_PX = 128       # side of each raw-frame crop around the ball
THUMB_PX = 112      # side of a crop on screen, at most
MIN_THUMB_PX = 56   # ... and at least, when the panel is narrow or short
LIST_ROWS = 3       # the bounce list is as tall as this many rows (scrolling beyond) ...
LIST_MAX_PX = 150   # ... and never taller


class BounceList(QTableWidget):
    """One row per bounce of the track; selecting a row emits :attr:`bounceChosen`."""

    bounceChosen = Signal(int)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(0, len(COLUMNS), parent)
        self.setHorizontalHeaderLabels(COLUMNS)
        self.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.verticalHeader().setVisible(False)
        self.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        self.horizontalHeader().setStretchLastSection(True)
        self.itemSelectionChanged.connect(self._selected)

    def minimumSizeHint(self) -> QSize:
        """Wide enough for every column's contents: the table never hides a column."""
        header = self.horizontalHeader()
        columns = sum(max(header.sectionSizeHint(c), self.sizeHintForColumn(c))
                      for c in range(self.columnCount()))
        width = columns + 2 * self.frameWidth() + self.verticalScrollBar().sizeHint().width()
        return QSize(width, super().minimumSizeHint().height())

    def set_rows(self, rows: list[tuple[str, ...]], too_close: list[bool]) -> None:
        self.blockSignals(True)
        self.setRowCount(len(rows))
        for r, (row, close) in enumerate(zip(rows, too_close, strict=True)):
            for c, text in enumerate(row):
                item = QTableWidgetItem(text)
                item.setTextAlignment(Qt.AlignmentFlag.AlignCenter)
                if c == 1:
                    item.setForeground(Qt.GlobalColor.darkGreen if text == "IN"
                                       else Qt.GlobalColor.red)
                if close and c in (1, 3):
                    item.setBackground(Qt.GlobalColor.yellow)
                    item.setToolTip("too close to call: |margin| is under 2 sigma")
                self.setItem(r, c, item)
        self.blockSignals(False)
        rows_px = self.verticalHeader().defaultSectionSize() * max(len(rows), LIST_ROWS)
        self.setMaximumHeight(min(LIST_MAX_PX, self.horizontalHeader().sizeHint().height()
                                  + rows_px + 2 * self.frameWidth()))
        self.updateGeometry()

    def select(self, index: int) -> None:
        if 0 <= index < self.rowCount() and self.currentRow() != index:
            self.blockSignals(True)
            self.selectRow(index)
            self.blockSignals(False)

    def _selected(self) -> None:
        rows = {i.row() for i in self.selectedIndexes()}
        if rows:
            self.bounceChosen.emit(min(rows))


class CropCell(QWidget):
    """One raw-frame crop: a square as large as its cell allows (``MIN_THUMB_PX`` to
    ``THUMB_PX``), framed in yellow at the bounce, grey otherwise."""

    def __init__(self, crop: np.ndarray | None, highlighted: bool,
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.pixmap = (None if crop is None else
                       QPixmap.fromImage(numpy_to_qimage(crop[:, :, ::-1].copy())))
        self.highlighted = highlighted
        self.setMinimumSize(MIN_THUMB_PX, MIN_THUMB_PX)
        self.setMaximumSize(THUMB_PX, THUMB_PX)
        self.setSizePolicy(QSizePolicy.Policy.Preferred, QSizePolicy.Policy.Preferred)
        if crop is None:
            self.setToolTip("this camera dropped the frame")

    def sizeHint(self) -> QSize:
        return QSize(THUMB_PX, THUMB_PX)

    def minimumSizeHint(self) -> QSize:
        return QSize(MIN_THUMB_PX, MIN_THUMB_PX)

    def square(self) -> QRect:
        """Where the crop is drawn, border included."""
        side = min(self.width(), self.height())
        return QRect((self.width() - side) // 2, (self.height() - side) // 2, side, side)

    def paintEvent(self, event) -> None:
        painter = QPainter(self)
        painter.setRenderHint(QPainter.RenderHint.SmoothPixmapTransform)
        box = self.square()
        inner = box.adjusted(2, 2, -2, -2)
        if self.pixmap is None:
            painter.fillRect(inner, QColor("#555555"))
            painter.setPen(QColor("white"))
            painter.drawText(inner, Qt.AlignmentFlag.AlignCenter, "dropped")
        else:
            painter.drawPixmap(inner, self.pixmap)
        painter.setPen(QPen(QColor("#ffe600" if self.highlighted else "#333333"), 2))
        painter.setBrush(Qt.BrushStyle.NoBrush)
        painter.drawRect(box.adjusted(1, 1, -1, -1))
        painter.end()


class RawFrames(QWidget):
    """The raw frames around a bounce, cropped around the ball, both cameras side by side
    (one row per camera, one column per frame). The crops are as large as the width
    allows, and the rows take no more height than the crops need."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.grid = QGridLayout(self)
        self.grid.setSpacing(2)
        self.grid.setContentsMargins(0, 0, 0, 0)
        self.cells: list[CropCell] = []
        self._labels: tuple[list[QLabel], list[QLabel]] = ([], [])   # frame heads, names

    def sizeHint(self) -> QSize:
        """As wide as the crops at full size, as tall as the crops at this width need (so
        that a narrow panel leaves no gaps between the rows)."""
        hint = super().sizeHint()
        heads, names = self._labels
        if not self.cells or not heads or not names:
            return hint
        gap = self.grid.spacing()
        name_w = max(n.sizeHint().width() for n in names)
        side = (self.width() - name_w - gap * len(heads)) // len(heads)
        side = max(MIN_THUMB_PX, min(THUMB_PX, side))
        head_h = max(h.sizeHint().height() for h in heads)
        return QSize(hint.width(), head_h + len(names) * (side + gap))

    def resizeEvent(self, event) -> None:
        super().resizeEvent(event)
        if event.size().width() != event.oldSize().width():
            self.updateGeometry()     # the height it asks for follows its width

    def show_frames(self, crops: list[list[np.ndarray | None]], frames: list[int],
                    names: tuple[str, str], bounce_frame: int) -> None:
        while self.grid.count():
            w = self.grid.takeAt(0).widget()
            if w is not None:
                w.deleteLater()
        self.cells = []
        head_labels, name_labels = self._labels = ([], [])
        for c, f in enumerate(frames):
            head = QLabel(f"{f - bounce_frame:+d}" if f != bounce_frame else "bounce")
            head.setAlignment(Qt.AlignmentFlag.AlignCenter)
            head.setStyleSheet("font-weight: bold;" if f == bounce_frame else "")
            self.grid.addWidget(head, 0, c + 1)
            head_labels.append(head)
        for r, row in enumerate(crops):
            name = QLabel(names[r])
            self.grid.addWidget(name, r + 1, 0)
            name_labels.append(name)
            for c, crop in enumerate(row):
                cell = CropCell(crop, frames[c] == bounce_frame)
                self.grid.addWidget(cell, r + 1, c + 1)
                self.cells.append(cell)
        self.updateGeometry()


class BouncePanel(QWidget):
    """The bounce list, the close-up of the selected bounce, and its raw frames."""

    def __init__(self, model: ReviewModel, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.model = model
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        self.list = BounceList()
        self.list.setMaximumHeight(LIST_MAX_PX)
        self.list.bounceChosen.connect(self._chosen)
        lay.addWidget(self.list)
        self.review = QWidget()   # what "export review image" saves
        rl = QVBoxLayout(self.review)
        rl.setContentsMargins(0, 0, 0, 0)
        self.closeup = BounceCloseupView()
        rl.addWidget(self.closeup, 1)
        self.speeds = QLabel()
        self.speeds.setStyleSheet("font-size: 13pt;")
        rl.addWidget(self.speeds)
        self.raw = RawFrames()
        rl.addWidget(self.raw)
        lay.addWidget(self.review, 1)
        model.loaded.connect(self._on_loaded)
        model.bounceSelected.connect(self._show_bounce)

    def _on_loaded(self) -> None:
        s = self.model
        rows = [(f"{c.t:.4f}", c.call, c.line.replace("_", " "), f"{c.margin_mm:+.1f}",
                 f"{c.sigma_mm:.1f}", f"{c.confidence:.3f}",
                 f"{c.speed_in_kmh:.0f} / {c.speed_out_kmh:.0f}") for c in s.closeups]
        self.list.set_rows(rows, [c.too_close for c in s.closeups])
        if not s.closeups:
            self.closeup.clear("No bounce in this track: nothing to review. The path is "
                               "still shown in the player and the 3D view.")
            self.speeds.setText("")
            self.raw.show_frames([], [], ("left", "right"), 0)

    def _chosen(self, index: int) -> None:
        self.model.select_bounce(index)
        if 0 <= index < len(self.model.bounce_frames):
            self.model.set_frame(self.model.bounce_frames[index])

    def _show_bounce(self, index: int) -> None:
        from courtside.core.review.closeup import lines_in_window

        s = self.model
        c = s.closeups[index]
        self.list.select(index)
        # the lines as far as the widget's wider-than-tall view reaches, not only the window
        polygons, _ = lines_in_window(np.asarray(c.xy), 4.0 * c.window_m)
        self.closeup.set_closeup(
            xy=c.xy, line=c.line, call=c.call, margin_mm=c.margin_mm, sigma_mm=c.sigma_mm,
            confidence=c.confidence, too_close=c.too_close,
            footprint_radius_m=c.footprint_radius_m, ellipse_axes_m=c.ellipse_axes_m,
            ellipse_angle_rad=c.ellipse_angle_rad, line_polygons=list(polygons),
            window_m=c.window_m, speed_in_kmh=c.speed_in_kmh, speed_out_kmh=c.speed_out_kmh,
            edge_point_m=c.edge_point_m, edge_normal=c.edge_normal,
            trail_centres_m=c.trail_centres_m, trail_radii_m=c.trail_radii_m)
        self.speeds.setText(f"speed before the bounce <b>{c.speed_in_kmh:.0f} km/h</b>, "
                            f"after <b>{c.speed_out_kmh:.0f} km/h</b>")
        self._show_raw(index)

    def _show_raw(self, index: int) -> None:
        s = self.model
        b = s.bounce_frames[index]
        frames = [f for f in range(b - AROUND, b + AROUND + 1) if 0 <= f < s.n_frames]
        centre = self._ball_px_near(b)
        crops: list[list[np.ndarray | None]] = [[], []]
        for f in frames:
            imgs = s.images(f)
            for cam in (0, 1):
                crops[cam].append(_crop(imgs[cam], centre[cam]))
        self.raw.show_frames(crops, frames, tuple(v.name for v in s.views), b)

    def _ball_px_near(self, frame: int) -> list[np.ndarray | None]:
        """Each view's reprojected ball at the track point nearest ``frame``."""
        s = self.model
        if not len(s.point_frames):
            return [None, None]
        k = int(np.argmin(np.abs(s.point_frames - frame)))
        return [v.track_px[k] for v in s.views]


def _crop(img: np.ndarray | None, centre: np.ndarray | None) -> np.ndarray | None:
    if img is None:
        return None
    h, w = img.shape[:2]
    if centre is None or not np.all(np.isfinite(centre)):
        cu, cv = w // 2, h // 2
    else:
        cu, cv = round(centre[0]), round(centre[1])
    half = CROP_PX // 2
    x0 = int(np.clip(cu - half, 0, max(w - CROP_PX, 0)))
    y0 = int(np.clip(cv - half, 0, max(h - CROP_PX, 0)))
    return np.ascontiguousarray(img[y0:y0 + CROP_PX, x0:x0 + CROP_PX])
