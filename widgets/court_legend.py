"""The key under the court view: :class:`SpeedLegend`.

It shows the speed colour bar in km/h (:mod:`.court_colours`), what the marks mean (no
speed, bounce IN, bounce OUT, the ball now) and, in its bottom-right corner, a hint of
what the mouse does.
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import QBrush, QColor, QLinearGradient, QPainter, QPen
from PySide6.QtWidgets import QSizePolicy, QWidget

from .court_colours import BALL_COLOUR, IN_COLOUR, NO_SPEED_COLOUR, OUT_COLOUR, SPEED_COLOURS
from .style import PALETTE, TICK_FONT_PT, font

MARK_EDGE_COLOUR = "#202020"


class SpeedLegend(QWidget):
    """The speed colour bar (km/h) and the marks' meanings, in one row.

    Attributes
    ----------
    range_kmh : tuple of float
        The ends of the colour bar.
    has_speeds : bool
        False draws "no speeds given" in place of the bar.
    hint : str
        What the mouse does, in small italics at the bottom right.
    """

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.range_kmh = (0.0, 200.0)
        self.has_speeds = False
        self.hint = ""
        self.setFixedHeight(46)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Fixed)

    def paintEvent(self, event) -> None:
        p = QPainter(self)
        p.setRenderHint(QPainter.RenderHint.Antialiasing)
        p.fillRect(self.rect(), QColor(PALETTE.background))
        p.setFont(font(TICK_FONT_PT))
        fm = p.fontMetrics()
        x, y_bar, bar_h = 10, 6, 12
        p.setPen(QColor(PALETTE.text))
        caption = "ball speed (km/h)"
        p.drawText(QPointF(x, y_bar + bar_h - 1), caption)
        x += fm.horizontalAdvance(caption) + 10
        bar_w = max(120, min(260, self.width() // 3))
        bar = QRectF(x, y_bar, bar_w, bar_h)
        if self.has_speeds:
            self._paint_bar(p, bar)
        else:
            p.setPen(QColor(PALETTE.muted_text))
            p.drawText(bar, Qt.AlignmentFlag.AlignVCenter, "no speeds given")
        x = bar.right() + 18
        swatches = ((NO_SPEED_COLOUR, "no speed", "line"), (IN_COLOUR, "bounce IN", "dot"),
                    (OUT_COLOUR, "bounce OUT", "dot"), (BALL_COLOUR, "ball now", "dot"))
        for colour, text, kind in swatches:
            cy = y_bar + bar_h / 2
            if kind == "line":
                p.setPen(QPen(QColor(colour), 4))
                p.drawLine(QPointF(x, cy), QPointF(x + 16, cy))
                x += 20
            else:
                p.setPen(QPen(QColor(MARK_EDGE_COLOUR), 1.2))
                p.setBrush(QColor(colour))
                p.drawEllipse(QPointF(x + 6, cy), 6, 6)
                x += 16
            p.setPen(QColor(PALETTE.text))
            p.drawText(QPointF(x, cy + fm.ascent() / 2 - 1), text)
            x += fm.horizontalAdvance(text) + 14
        if self.hint:
            p.setPen(QColor(PALETTE.muted_text))
            p.setFont(font(TICK_FONT_PT - 1, italic=True))
            p.drawText(QRectF(0, 0, self.width() - 8, self.height() - 3),
                       Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignBottom, self.hint)
        p.end()

    def _paint_bar(self, p: QPainter, bar: QRectF) -> None:
        """The gradient with its ticks in km/h under it."""
        fm = p.fontMetrics()
        grad = QLinearGradient(bar.topLeft(), bar.topRight())
        for k, c in enumerate(SPEED_COLOURS):
            grad.setColorAt(k / (len(SPEED_COLOURS) - 1), QColor(c))
        p.fillRect(bar, QBrush(grad))
        p.setPen(QPen(QColor(PALETTE.caption_text), 1))
        p.drawRect(bar)
        lo, hi = self.range_kmh
        step = next(s for s in (10, 20, 25, 50, 100, 200, 500) if (hi - lo) / s <= 5)
        v = np.ceil(lo / step) * step
        while v <= hi + 1e-9:
            tx = bar.left() + (v - lo) / (hi - lo) * bar.width()
            p.drawLine(QPointF(tx, bar.bottom()), QPointF(tx, bar.bottom() + 3))
            label = f"{v:g}"
            p.drawText(QPointF(tx - fm.horizontalAdvance(label) / 2,
                               bar.bottom() + 4 + fm.ascent()), label)
            v += step


__all__ = ["SpeedLegend"]
