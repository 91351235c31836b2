"""A zoom loupe: a magnified, pixel-exact view of an image around the cursor.

:class:`Loupe` floats over a :class:`~.image_view.ImageView`'s viewport beside the cursor.
It draws the image's pixels as squares (nearest neighbour, so a click can be put on the
right pixel of a 5 cm line seen from 20 m) and the view's overlays on top, with a cross
hair on the point under the cursor.
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QPoint, QPointF, QRectF, Qt
from PySide6.QtGui import QColor, QImage, QPainter, QPaintEvent, QPen, QTransform
from PySide6.QtWidgets import (
    QGraphicsItem,
    QGraphicsPixmapItem,
    QGraphicsView,
    QStyleOptionGraphicsItem,
    QWidget,
)

from .overlay_items import LabelItem
from .qt_images import numpy_to_qimage
from .style import TICK_FONT_PT, font

#: Screen pixels per image pixel in the loupe, at least (and 3 times the view's zoom).
LOUPE_ZOOM = 8.0
LOUPE_SIZE_PX = 160
_OFFSET_PX = 28


class Loupe(QWidget):
    """A square of ``size_px`` screen pixels showing the image around a point, magnified.

    Parameters
    ----------
    view : QGraphicsView
        The image view it floats over (it becomes a child of its viewport); its scene's
        items other than the image are drawn over the magnified pixels.
    size_px : int
    """

    def __init__(self, view: QGraphicsView, size_px: int = LOUPE_SIZE_PX) -> None:
        super().__init__(view.viewport())
        self._view = view
        self._image: QImage | None = None
        self._centre: QPointF | None = None
        self.setFixedSize(size_px, size_px)
        self.setAttribute(Qt.WidgetAttribute.WA_TransparentForMouseEvents)
        self.hide()

    def set_image(self, image: np.ndarray | None) -> None:
        """The image to magnify: uint8, (H, W) grey or (H, W, 3) RGB, or None."""
        self._image = None if image is None else numpy_to_qimage(image)
        if image is None:
            self.hide()

    def magnification(self) -> float:
        """Screen pixels per image pixel in the loupe."""
        zoom = float(self._view.transform().m11()) or 1.0
        return max(LOUPE_ZOOM, 3.0 * zoom)

    def centre(self) -> QPointF | None:
        """The image point shown at the loupe's centre, or None when hidden."""
        return self._centre if self.isVisible() else None

    def show_at(self, image_point: QPointF, viewport_pos: QPoint) -> None:
        """Magnify around ``image_point`` and float beside ``viewport_pos`` (kept inside
        the viewport, on the side away from the cursor's quadrant edge)."""
        if self._image is None:
            self.hide()
            return
        self._centre = QPointF(image_point)
        area = self.parentWidget().rect()
        x = viewport_pos.x() + _OFFSET_PX
        y = viewport_pos.y() + _OFFSET_PX
        if x + self.width() > area.right():
            x = viewport_pos.x() - _OFFSET_PX - self.width()
        if y + self.height() > area.bottom():
            y = viewport_pos.y() - _OFFSET_PX - self.height()
        self.move(max(area.left(), x), max(area.top(), y))
        self.show()
        self.raise_()
        self.update()

    def paintEvent(self, event: QPaintEvent) -> None:
        if self._image is None or self._centre is None:
            return
        mag = self.magnification()
        w, h = self.width(), self.height()
        p = QPainter(self)
        p.fillRect(self.rect(), QColor(20, 20, 20))
        # image point (u, v) -> loupe pixel: centre of the widget at the cursor's point
        to_loupe = QTransform()
        to_loupe.translate(w / 2.0, h / 2.0)
        to_loupe.scale(mag, mag)
        to_loupe.translate(-self._centre.x(), -self._centre.y())
        half_w, half_h = w / 2.0 / mag, h / 2.0 / mag
        source = QRectF(self._centre.x() - half_w + 0.5, self._centre.y() - half_h + 0.5,
                        2 * half_w, 2 * half_h)     # QImage pixel (0, 0) spans [0, 1)
        p.setRenderHint(QPainter.RenderHint.SmoothPixmapTransform, False)
        p.drawImage(QRectF(0, 0, w, h), self._image, source)
        p.setRenderHint(QPainter.RenderHint.Antialiasing, True)
        self._paint_overlays(p, to_loupe)
        p.resetTransform()
        cx, cy = w / 2.0, h / 2.0
        for colour, width in (("black", 3.0), ("white", 1.0)):
            p.setPen(QPen(QColor(colour), width))
            p.drawLine(QPointF(cx - 14, cy), QPointF(cx - 4, cy))
            p.drawLine(QPointF(cx + 4, cy), QPointF(cx + 14, cy))
            p.drawLine(QPointF(cx, cy - 14), QPointF(cx, cy - 4))
            p.drawLine(QPointF(cx, cy + 4), QPointF(cx, cy + 14))
        p.setFont(font(TICK_FONT_PT - 1))
        label = f"{self._centre.x():.1f}, {self._centre.y():.1f}  ×{mag:.0f}"
        fm = p.fontMetrics()
        box = QRectF(2, h - fm.height() - 4, fm.horizontalAdvance(label) + 8, fm.height() + 2)
        p.fillRect(box, QColor(0, 0, 0, 170))
        p.setPen(QColor("white"))
        p.drawText(box, Qt.AlignmentFlag.AlignCenter, label)
        p.setPen(QPen(QColor("#e0e0e0"), 1.5))
        p.setBrush(Qt.BrushStyle.NoBrush)
        p.drawRect(QRectF(0.75, 0.75, w - 1.5, h - 1.5))
        p.end()

    def _paint_overlays(self, p: QPainter, to_loupe: QTransform) -> None:
        """The scene's visible items other than the image, magnified like the pixels
        (cosmetic pens and constant-size markers keep their screen size). Text labels are
        left out: beside a point at the loupe's size they would cover its cross hair, and
        the view beneath shows them."""
        scene = self._view.scene()
        items = [i for i in scene.items() if i.isVisible()
                 and not isinstance(i, QGraphicsPixmapItem | LabelItem)]
        option = QStyleOptionGraphicsItem()
        ignores = QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations
        for item in sorted(items, key=lambda i: i.zValue()):
            if item.flags() & ignores:
                at = to_loupe.map(item.scenePos())
                t = QTransform.fromTranslate(at.x(), at.y())
            else:
                t = item.sceneTransform() * to_loupe
            p.setTransform(t)
            p.save()
            item.paint(p, option, None)
            p.restore()


__all__ = ["LOUPE_SIZE_PX", "LOUPE_ZOOM", "Loupe"]
