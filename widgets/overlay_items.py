"""The graphics items that image overlays are drawn with, at float pixel coordinates.

Lines are cosmetic (constant width on screen at any zoom) and markers and labels keep a
constant screen size, whatever the zoom of the view that shows them:

- :class:`MarkerItem`: crosses, x-crosses or rings at many points;
- :class:`SegmentsItem`: many straight segments in one item;
- :class:`LabelItem`: a short text on a dark box beside an anchor point;

with :func:`cosmetic_pen`, :func:`as_points`, :func:`polyline_segments` and
:func:`clip_line` to build them. :class:`~.image_view.ImageView` and
:class:`~.layered_image_view.LayeredImageView` draw with these.
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QLineF, QPointF, QRectF, Qt
from PySide6.QtGui import QColor, QFontMetricsF, QPainter, QPainterPath, QPen
from PySide6.QtWidgets import (
    QGraphicsItem,
    QGraphicsPathItem,
    QStyleOptionGraphicsItem,
    QWidget,
)

from .style import font


def cosmetic_pen(colour: str | QColor, width: float = 1.5,
                 style: Qt.PenStyle = Qt.PenStyle.SolidLine) -> QPen:
    """A pen of constant screen width (px) with square caps.

    Parameters
    ----------
    colour : str or QColor
    width : float
        Screen pixels.
    style : Qt.PenStyle

    Returns
    -------
    QPen
    """
    pen = QPen(QColor(colour), width, style)
    pen.setCosmetic(True)
    pen.setCapStyle(Qt.PenCapStyle.SquareCap)   # round caps are ~30x slower to rasterize
    return pen


def as_points(uv: np.ndarray, name: str = "uv") -> np.ndarray:
    """``uv`` as a float array of shape (N, 2), or a ValueError naming ``name``.

    Parameters
    ----------
    uv : array_like, shape (N, 2)
    name : str
        What ``uv`` is, for the message.

    Returns
    -------
    ndarray, shape (N, 2)
    """
    points = np.asarray(uv, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2:
        raise ValueError(f"{name} must have shape (N, 2), got {points.shape}")
    return points


def polyline_segments(points: np.ndarray) -> np.ndarray:
    """The segments ``(u0, v0, u1, v1)`` joining consecutive points, shape (N - 1, 4)."""
    return np.concatenate([points[:-1], points[1:]], axis=1)


def clip_line(line: np.ndarray, width: int, height: int) -> tuple[QPointF, QPointF] | None:
    """Clip the infinite line ``a u + b v + c = 0`` to an image's area.

    Parameters
    ----------
    line : array_like, shape (3,)
        Coefficients ``a, b, c``.
    width, height : int
        Image size in pixels; the area is ``[-0.5, width - 0.5] x [-0.5, height - 0.5]``.

    Returns
    -------
    tuple of QPointF or None
        The two end points of the visible segment, or None when the line misses the image.
    """
    a, b, c = (float(x) for x in line)
    u0, u1, v0, v1 = -0.5, width - 0.5, -0.5, height - 0.5
    eps = 1e-9
    hits: list[tuple[float, float]] = []
    if abs(b) > eps:
        hits += [(u, -(a * u + c) / b) for u in (u0, u1)]
    if abs(a) > eps:
        hits += [(-(b * v + c) / a, v) for v in (v0, v1)]
    inside = [(u, v) for u, v in hits
              if u0 - 1e-6 <= u <= u1 + 1e-6 and v0 - 1e-6 <= v <= v1 + 1e-6]
    if len(inside) < 2:
        return None
    pts = np.array(inside)
    d = np.linalg.norm(pts[:, None] - pts[None], axis=2)
    i, j = np.unravel_index(np.argmax(d), d.shape)
    if d[i, j] < eps:
        return None
    return QPointF(*pts[i]), QPointF(*pts[j])


class MarkerItem(QGraphicsItem):
    """Markers of constant screen size (crosses, x-crosses or rings) at many points.

    Parameters
    ----------
    points : ndarray, shape (N, 2)
        Scene (image) coordinates, N >= 1.
    colour : str or QColor
    shape : {"+", "x", "ring"}
    size_px : float
        Half the cross's arm, or the ring's radius, in screen pixels.
    width : float
        Pen width, screen pixels.

    The view that shows the item tells it its zoom with :meth:`set_scene_per_px`, so that
    its bounding box covers the markers.
    """

    def __init__(self, points: np.ndarray, colour: str | QColor, shape: str,
                 size_px: float = 4.0, width: float = 1.5) -> None:
        super().__init__()
        self._points = points
        self._pen = cosmetic_pen(colour, width)
        self._shape = shape
        self._size = size_px
        self._scene_per_px = 1.0
        lo, hi = points.min(axis=0), points.max(axis=0)
        self._bounds = QRectF(lo[0], lo[1], hi[0] - lo[0], hi[1] - lo[1])

    def set_scene_per_px(self, scene_per_px: float) -> None:
        """Scene units per screen pixel (1 / zoom) of the view showing the item."""
        self.prepareGeometryChange()
        self._scene_per_px = scene_per_px

    def boundingRect(self) -> QRectF:
        m = (self._size + 2.0) * self._scene_per_px
        return self._bounds.adjusted(-m, -m, m, m)

    def paint(self, painter: QPainter, option: QStyleOptionGraphicsItem,
              widget: QWidget | None = None) -> None:
        t = painter.worldTransform()
        u, v = self._points[:, 0], self._points[:, 1]
        xs = t.m11() * u + t.m21() * v + t.dx()
        ys = t.m12() * u + t.m22() * v + t.dy()
        s = self._size
        painter.save()
        painter.resetTransform()
        painter.setPen(self._pen)
        painter.setBrush(Qt.BrushStyle.NoBrush)
        if self._shape == "ring":
            for x, y in zip(xs, ys, strict=True):
                painter.drawEllipse(QPointF(x, y), s, s)
        else:
            lines = []
            for x, y in zip(xs, ys, strict=True):
                if self._shape == "x":
                    lines += [QLineF(x - s, y - s, x + s, y + s),
                              QLineF(x - s, y + s, x + s, y - s)]
                else:
                    lines += [QLineF(x - s, y, x + s, y), QLineF(x, y - s, x, y + s)]
            painter.drawLines(lines)
        painter.restore()


class SegmentsItem(QGraphicsPathItem):
    """Straight segments in one path item, painted as separate lines.

    ``drawLines`` strokes each segment on its own, which stays fast for wide antialiased
    cosmetic pens even when the segments cross (stroking the joined path does not); square
    caps keep consecutive segments looking joined. ``path()`` holds the same segments,
    consecutive ones joined into polylines; a dashed pen strokes that path instead, so that
    its dashes run along a polyline rather than restarting at every short segment.

    Parameters
    ----------
    segments : ndarray, shape (S, 4)
        ``(u0, v0, u1, v1)`` of each segment, scene coordinates.
    pen : QPen
    """

    def __init__(self, segments: np.ndarray, pen: QPen) -> None:
        path = QPainterPath()
        end = None
        for u0, v0, u1, v1 in segments.tolist():
            if end != (u0, v0):
                path.moveTo(u0, v0)
            path.lineTo(u1, v1)
            end = (u1, v1)
        super().__init__(path)
        self.setPen(pen)
        self._lines = [QLineF(*seg) for seg in segments.tolist()]
        self._segments = np.array(segments, float).reshape(-1, 4)

    def segments(self) -> np.ndarray:
        """The segments drawn, ``(u0, v0, u1, v1)`` each, shape (S, 4)."""
        return self._segments.copy()

    def paint(self, painter: QPainter, option: QStyleOptionGraphicsItem,
              widget: QWidget | None = None) -> None:
        painter.setPen(self.pen())
        if self.pen().style() == Qt.PenStyle.SolidLine:
            painter.drawLines(self._lines)
        else:
            painter.drawPath(self.path())


class LabelItem(QGraphicsItem):
    """A short text on a dark rounded box, constant size on screen, offset from its anchor.

    Parameters
    ----------
    text : str
    colour : str or QColor
        The text's colour.
    offset : tuple of float
        Screen pixels from the anchor (the item's position) to the box's corner.
    anchor : {"bottom-left", "top-left"}
        Which corner of the box ``offset`` places.
    """

    def __init__(self, text: str, colour: str | QColor, offset: tuple[float, float] = (7, -7),
                 anchor: str = "bottom-left") -> None:
        super().__init__()
        self.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations)
        self._text = text
        self._colour = QColor(colour)
        self._font = font(bold=True)
        fm = QFontMetricsF(self._font)
        w, h = fm.horizontalAdvance(text) + 8.0, fm.height() + 2.0
        top = offset[1] - h if anchor == "bottom-left" else offset[1]
        self._rect = QRectF(offset[0], top, w, h)

    def boundingRect(self) -> QRectF:
        return self._rect.adjusted(-1, -1, 1, 1)

    def paint(self, painter: QPainter, option: QStyleOptionGraphicsItem,
              widget: QWidget | None = None) -> None:
        painter.setPen(Qt.PenStyle.NoPen)
        painter.setBrush(QColor(0, 0, 0, 180))
        painter.drawRoundedRect(self._rect, 3, 3)
        painter.setFont(self._font)
        painter.setPen(self._colour)
        painter.drawText(self._rect, Qt.AlignmentFlag.AlignCenter, self._text)


__all__ = ["LabelItem", "MarkerItem", "SegmentsItem", "as_points", "clip_line",
           "cosmetic_pen", "polyline_segments"]
