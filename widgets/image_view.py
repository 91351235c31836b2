"""A zoomable image view with overlays drawn at float pixel coordinates.

Pixel (0, 0) is the centre of the top-left pixel (the OpenCV convention): the pixmap sits
at (-0.5, -0.5) in the scene, so an overlay at ``(u, v)`` lands exactly where ``core``
computed it. Overlay lines are cosmetic (constant width on screen at any zoom) and markers
keep a constant screen size.
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QPointF, QRectF, Qt, Signal
from PySide6.QtGui import (
    QColor,
    QKeyEvent,
    QMouseEvent,
    QPainter,
    QPixmap,
    QPolygonF,
    QResizeEvent,
    QWheelEvent,
)
from PySide6.QtWidgets import (
    QApplication,
    QGraphicsItem,
    QGraphicsPixmapItem,
    QGraphicsPolygonItem,
    QGraphicsScene,
    QGraphicsView,
    QLabel,
    QWidget,
)

from .overlay_items import (
    LabelItem,
    MarkerItem,
    SegmentsItem,
    as_points,
    clip_line,
    cosmetic_pen,
    polyline_segments,
)
from .qt_images import numpy_to_qimage
from .style import PALETTE

#: Row colours of OpenCV's ``drawChessboardCorners`` (converted from BGR), cycled per row.
ROW_COLOURS = ("#ff0000", "#ff8000", "#c8c800", "#00ff00", "#00c8c8", "#0000ff", "#ff00ff")

_Z = {"hlines": 1, "polygon": 2, "lines": 3, "corners": 4, "residuals": 5, "points": 6}
_CLICK_RADIUS_PX = 8.0
_MIN_ZOOM, _MAX_ZOOM = 0.02, 64.0


class ImageView(QGraphicsView):
    """Show a numpy image with zoom, pan and overlays at float pixel coordinates.

    Wheel zooms about the cursor, dragging pans, ``+``/``-`` zoom and ``0`` fits. Until
    the user zooms, the image stays fitted to the view when it is resized.

    Signals
    -------
    pointClicked(float, float)
        Image coordinates ``(u, v)`` of a left click without drag on the image.
    cornerClicked(int)
        Index of the nearest shown corner within 8 screen pixels of a left click.
    """

    pointClicked = Signal(float, float)
    cornerClicked = Signal(int)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setScene(QGraphicsScene(self))
        self.setBackgroundBrush(QColor(38, 40, 44))
        self.setRenderHint(QPainter.RenderHint.Antialiasing)
        self.setDragMode(QGraphicsView.DragMode.ScrollHandDrag)
        self.setTransformationAnchor(QGraphicsView.ViewportAnchor.NoAnchor)
        self.setResizeAnchor(QGraphicsView.ViewportAnchor.AnchorViewCenter)
        self.setViewportUpdateMode(QGraphicsView.ViewportUpdateMode.SmartViewportUpdate)
        self.setFocusPolicy(Qt.FocusPolicy.StrongFocus)
        self.setMinimumSize(120, 90)
        self._pixmap_item = QGraphicsPixmapItem()
        self._pixmap_item.setPos(-0.5, -0.5)
        self._pixmap_item.setShapeMode(QGraphicsPixmapItem.ShapeMode.BoundingRectShape)
        self.scene().addItem(self._pixmap_item)
        self._image: np.ndarray | None = None
        self._overlays: dict[str, list[QGraphicsItem]] = {name: [] for name in _Z}
        self._corners: np.ndarray | None = None
        self._lines: tuple[np.ndarray, str] | None = None
        self._hlines: tuple[np.ndarray, str] | None = None
        self._fit_mode = True
        self._press: QPointF | None = None
        self._message = QLabel(self.viewport())
        self._message.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self._message.setWordWrap(True)
        self._message.setStyleSheet("QLabel { background: rgba(0, 0, 0, 170); color: white;"
                                    " padding: 10px 16px; border-radius: 6px; }")
        self._message.hide()

    # ------------------------------------------------------------------ image
    def set_image(self, image: np.ndarray | None) -> None:
        """Show ``image`` (uint8, (H, W) grey or (H, W, 3) RGB), or nothing for None.

        The zoom is kept when the new image has the size of the previous one.
        """
        old_size = self.image_size()
        if image is None:
            self._image = None
            self._pixmap_item.setPixmap(QPixmap())
            return
        self._pixmap_item.setPixmap(QPixmap.fromImage(numpy_to_qimage(image)))
        self._image = np.asarray(image)
        size = self.image_size()
        self.scene().setSceneRect(QRectF(-0.5, -0.5, size[0], size[1]))
        if size != old_size:
            self._rebuild_lines()
            self._rebuild_hlines()
        if self._fit_mode or size != old_size:
            self.fit()

    def image(self) -> np.ndarray | None:
        """The image shown, as given to `set_image`."""
        return self._image

    def image_size(self) -> tuple[int, int] | None:
        """``(width, height)`` of the image shown, or None."""
        if self._image is None:
            return None
        return int(self._image.shape[1]), int(self._image.shape[0])

    def image_rect(self) -> QRectF:
        """The image's area in scene (image) coordinates, from (-0.5, -0.5)."""
        size = self.image_size() or (0, 0)
        return QRectF(-0.5, -0.5, size[0], size[1])

    # ------------------------------------------------------------------- zoom
    def fit(self) -> None:
        """Fit the whole image in the view and keep it fitted on resize."""
        self._fit_mode = True
        if self._image is None:
            return
        self.resetTransform()
        self.fitInView(self.image_rect(), Qt.AspectRatioMode.KeepAspectRatio)
        self._scale_changed()

    def zoom(self) -> float:
        """Screen pixels per image pixel."""
        return float(self.transform().m11())

    def zoom_by(self, factor: float, anchor: QPointF | None = None) -> None:
        """Zoom by ``factor`` keeping the image point under ``anchor`` (viewport px) fixed."""
        current = self.zoom()
        factor = float(np.clip(current * factor, _MIN_ZOOM, _MAX_ZOOM)) / current
        if self._image is None or factor == 1.0:
            return
        self._fit_mode = False
        if anchor is None:
            anchor = QPointF(self.viewport().rect().center())
        before = self._to_scene(anchor)
        self.scale(factor, factor)
        after = self._to_scene(anchor)
        centre = self._to_scene(QPointF(self.viewport().rect().center()))
        self.centerOn(centre - (after - before))
        self._scale_changed()

    def _to_scene(self, viewport_pos: QPointF) -> QPointF:
        return self.viewportTransform().inverted()[0].map(viewport_pos)

    def _scale_changed(self) -> None:
        zoom = self.zoom()
        mode = (Qt.TransformationMode.SmoothTransformation if zoom < 1.0
                else Qt.TransformationMode.FastTransformation)
        self._pixmap_item.setTransformationMode(mode)
        for items in self._overlays.values():
            for item in items:
                if isinstance(item, MarkerItem):
                    item.set_scene_per_px(1.0 / zoom)

    # --------------------------------------------------------------- overlays
    def overlay_items(self, name: str) -> list[QGraphicsItem]:
        """The scene items of one overlay: hlines, polygon, lines, corners, residuals, points."""
        return list(self._overlays[name])

    def clear_overlays(self) -> None:
        """Remove every overlay (the image and the message stay)."""
        self._corners, self._lines, self._hlines = None, None, None
        for name in _Z:
            self._replace(name, [])

    def _replace(self, name: str, items: list[QGraphicsItem]) -> None:
        for item in self._overlays[name]:
            self.scene().removeItem(item)
        zoom = self.zoom()
        for item in items:
            item.setZValue(_Z[name])
            if isinstance(item, MarkerItem):
                item.set_scene_per_px(1.0 / zoom)
            self.scene().addItem(item)
        self._overlays[name] = items

    def set_corners(self, uv: np.ndarray | None, cols: int = 1) -> None:
        """Draw detected board corners in their order, or clear them with None.

        Parameters
        ----------
        uv : ndarray, shape (N, 2), or None
            Corner pixels in detection order, row by row.
        cols : int
            Corners per row. Each row is a polyline of its own colour (OpenCV's palette,
            cycled), dashed segments join a row's end to the next row's start, corner 0
            has a ring and the label "0", and the last corner is labelled with its index.
        """
        if uv is None or len(uv) == 0:
            self._corners = None
            self._replace("corners", [])
            return
        points = as_points(uv)
        cols = max(1, int(cols))
        self._corners = points
        n_rows = -(-len(points) // cols)
        n_colours = len(ROW_COLOURS)
        items: list[QGraphicsItem] = []
        for k, colour in enumerate(ROW_COLOURS[:n_rows]):
            rows = [points[r * cols:(r + 1) * cols] for r in range(k, n_rows, n_colours)]
            solid = np.concatenate([polyline_segments(row) for row in rows])
            joins = np.array([[*points[r * cols - 1], *points[r * cols]]
                              for r in range(max(k, 1), n_rows, n_colours)]).reshape(-1, 4)
            if len(solid):
                items.append(SegmentsItem(solid, cosmetic_pen(colour, 1.5)))
            if len(joins):
                items.append(SegmentsItem(joins, cosmetic_pen(colour, 1.0,
                                                                Qt.PenStyle.DashLine)))
            items.append(MarkerItem(np.concatenate(rows), colour, "x", 4.0))
        first = points[:1]
        items.append(MarkerItem(first, "white", "ring", 9.0, 2.5))
        items.append(MarkerItem(first, ROW_COLOURS[0], "ring", 9.0, 1.2))
        label = LabelItem("0", "white", (8, -8))
        label.setPos(*first[0])
        items.append(label)
        if len(points) > 1:
            last = LabelItem(str(len(points) - 1), "white", (8, 8), anchor="top-left")
            last.setPos(*points[-1])
            items.append(last)
        self._replace("corners", items)

    def set_residuals(self, uv: np.ndarray | None, residual: np.ndarray | None = None,
                      magnify: float = 1.0, colour: str = "#ff3b6b") -> None:
        """Draw reprojection residuals as arrows, or clear them with None.

        Parameters
        ----------
        uv : ndarray, shape (N, 2), or None
            Where each arrow starts (the detected corners).
        residual : ndarray, shape (N, 2)
            Residual vectors in pixels; each arrow is ``residual * magnify`` long.
        magnify : float
            Scale applied to the residuals; shown in a legend at the image's top left.
        colour : str
            Any colour name QColor understands.
        """
        if uv is None or len(uv) == 0:
            self._replace("residuals", [])
            return
        start = as_points(uv)
        if residual is None:
            raise ValueError("residual is required with uv")
        vec = as_points(residual, "residual") * float(magnify)
        if vec.shape != start.shape:
            raise ValueError(f"residual shape {vec.shape} does not match uv {start.shape}")
        end = start + vec
        length = np.linalg.norm(vec, axis=1)
        unit = vec / np.maximum(length, 1e-12)[:, None]
        head = np.minimum(0.3 * length, 12.0)[:, None]
        cos, sin = np.cos(np.radians(25)), np.sin(np.radians(25))
        back = -unit
        left = np.stack([cos * back[:, 0] - sin * back[:, 1],
                         sin * back[:, 0] + cos * back[:, 1]], axis=1)
        right = np.stack([cos * back[:, 0] + sin * back[:, 1],
                          -sin * back[:, 0] + cos * back[:, 1]], axis=1)
        hl, hr = end + head * left, end + head * right
        has_head = length > 1e-9
        segments = np.concatenate([np.hstack([start, end]),
                                   np.hstack([hl, end])[has_head],
                                   np.hstack([hr, end])[has_head]])
        arrows = SegmentsItem(segments, cosmetic_pen(colour, 1.5))
        legend = LabelItem(f"residual × {magnify:g}", colour, (6, 6), anchor="top-left")
        legend.setPos(self.image_rect().topLeft())
        self._replace("residuals", [arrows, legend])

    def set_lines(self, lines: np.ndarray | None, colour: str = "#00e5ff") -> None:
        """Draw infinite lines ``a u + b v + c = 0`` (shape (K, 3)) clipped to the image."""
        if lines is None or len(lines) == 0:
            self._lines = None
        else:
            array = np.asarray(lines, dtype=float)
            if array.ndim != 2 or array.shape[1] != 3:
                raise ValueError(f"lines must have shape (K, 3), got {array.shape}")
            self._lines = (array, colour)
        self._rebuild_lines()

    def _rebuild_lines(self) -> None:
        size = self.image_size()
        if self._lines is None or size is None:
            self._replace("lines", [])
            return
        array, colour = self._lines
        ends = [clip_line(line, *size) for line in array]
        segments = np.array([[p.x(), p.y(), q.x(), q.y()] for p, q in filter(None, ends)])
        item = SegmentsItem(segments.reshape(-1, 4), cosmetic_pen(colour, 1.5))
        self._replace("lines", [item])

    def set_points(self, uv: np.ndarray | None, colour: str = "#ffe600") -> None:
        """Mark points (shape (N, 2)) with rings of constant screen size, or clear them."""
        if uv is None or len(uv) == 0:
            self._replace("points", [])
            return
        points = as_points(uv)
        self._replace("points", [MarkerItem(points, "black", "ring", 6.0, 3.5),
                                 MarkerItem(points, colour, "ring", 6.0, 2.0)])

    def set_polygon(self, uv: np.ndarray | None, colour: str = PALETTE.warning) -> None:
        """Outline a closed polygon (shape (N, 2), e.g. a suggested board pose), or clear it."""
        if uv is None or len(uv) < 2:
            self._replace("polygon", [])
            return
        points = as_points(uv)
        item = QGraphicsPolygonItem(QPolygonF([QPointF(u, v) for u, v in points.tolist()]))
        item.setPen(cosmetic_pen(colour, 2.0, Qt.PenStyle.DashLine))
        fill = QColor(colour)
        fill.setAlpha(40)
        item.setBrush(fill)
        self._replace("polygon", [item])

    def set_hlines(self, ys: np.ndarray | list[float] | None, colour: str = "#7CFC00") -> None:
        """Draw horizontal guide lines across the image at rows ``ys``, or clear them."""
        if ys is None or len(ys) == 0:
            self._hlines = None
        else:
            self._hlines = (np.asarray(ys, dtype=float).ravel(), colour)
        self._rebuild_hlines()

    def _rebuild_hlines(self) -> None:
        size = self.image_size()
        if self._hlines is None or size is None:
            self._replace("hlines", [])
            return
        ys, colour = self._hlines
        segments = np.stack([np.full_like(ys, -0.5), ys, np.full_like(ys, size[0] - 0.5), ys],
                            axis=1)
        pen_colour = QColor(colour)
        pen_colour.setAlpha(170)
        item = SegmentsItem(segments, cosmetic_pen(pen_colour, 1.0, Qt.PenStyle.DashLine))
        self._replace("hlines", [item])

    def set_message(self, text: str | None) -> None:
        """Show ``text`` centred over the view (for "no image" or an error); None hides it."""
        if not text:
            self._message.hide()
            return
        self._message.setText(text)
        self._place_message()
        self._message.show()

    def message(self) -> str:
        """The message shown, or an empty string."""
        return self._message.text() if self._message.isVisible() else ""

    def _place_message(self) -> None:
        area = self.viewport().rect()
        self._message.setMaximumWidth(max(60, area.width() - 24))
        self._message.adjustSize()
        box = self._message.rect()
        box.moveCenter(area.center())
        self._message.move(box.topLeft())

    # ----------------------------------------------------------------- events
    def resizeEvent(self, event: QResizeEvent) -> None:
        super().resizeEvent(event)
        if self._fit_mode:
            self.fit()
        self._place_message()

    def wheelEvent(self, event: QWheelEvent) -> None:
        steps = event.angleDelta().y() / 120.0
        if steps:
            self.zoom_by(1.25 ** steps, event.position())
        event.accept()

    def keyPressEvent(self, event: QKeyEvent) -> None:
        key = event.key()
        if key in (Qt.Key.Key_Plus, Qt.Key.Key_Equal):
            self.zoom_by(1.25)
        elif key in (Qt.Key.Key_Minus, Qt.Key.Key_Underscore):
            self.zoom_by(0.8)
        elif key == Qt.Key.Key_0:
            self.fit()
        else:
            super().keyPressEvent(event)

    def mousePressEvent(self, event: QMouseEvent) -> None:
        if event.button() == Qt.MouseButton.LeftButton:
            self._press = event.position()
        super().mousePressEvent(event)

    def mouseReleaseEvent(self, event: QMouseEvent) -> None:
        super().mouseReleaseEvent(event)
        if event.button() != Qt.MouseButton.LeftButton or self._press is None:
            return
        moved = (event.position() - self._press).manhattanLength()
        self._press = None
        if moved >= QApplication.startDragDistance() or self._image is None:
            return
        pos = event.position()
        scene = self._to_scene(pos)
        if not self.image_rect().contains(scene):
            return
        self.pointClicked.emit(float(scene.x()), float(scene.y()))
        corner = self._corner_near(pos)
        if corner is not None:
            self.cornerClicked.emit(corner)

    def _corner_near(self, pos: QPointF) -> int | None:
        if self._corners is None:
            return None
        t = self.viewportTransform()
        u, v = self._corners[:, 0], self._corners[:, 1]
        xs = t.m11() * u + t.m21() * v + t.dx()
        ys = t.m12() * u + t.m22() * v + t.dy()
        d = np.hypot(xs - pos.x(), ys - pos.y())
        i = int(np.argmin(d))
        return i if d[i] <= _CLICK_RADIUS_PX else None


__all__ = ["ROW_COLOURS", "ImageView"]
