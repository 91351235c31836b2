"""The court seen from above with the registered cameras: where each stands, where it
looks, and how well its position is known.

:class:`CourtTopView` draws the painted lines (rectangles in court metres), the net, and
for each camera (:class:`CameraMark`) a dot at its position, an arrow along its view
direction and the ellipse of its position's 3-sigma uncertainty in x and y. A position
known to a few millimetres would draw a dot-sized ellipse at court scale, so the ellipses
are enlarged by one round factor for all cameras, stated in the corner ("ellipses × 200").

The view's x axis is the court's x (near baseline on the left), its y axis the court's y
(up, so the picture is the court seen from above with ``z`` towards the viewer).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from PySide6.QtCore import QPointF, QRectF, QSize, Qt
from PySide6.QtGui import QBrush, QColor, QPainter, QPainterPath, QPaintEvent, QPen, QPolygonF
from PySide6.QtWidgets import QSizePolicy, QWidget

from .style import PALETTE, TICK_FONT_PT, font, view_colour

#: The largest drawn ellipse's semi-axis, metres on the drawing (before rounding the factor).
ELLIPSE_TARGET_M = 1.5
ARROW_M = 3.5
_MARGIN_M = 2.5
_SURROUND_M = (6.4, 3.66)   # the run-off the ITF recommends behind the baselines, beside


@dataclass(frozen=True)
class CameraMark:
    """One camera on the top view.

    Attributes
    ----------
    name : str
    position_m : ndarray, shape (3,)
        The optical centre in the court frame, metres.
    cov_xy_m2 : ndarray, shape (2, 2), or None
        Covariance of the position's x and y, m^2 (None: not known, no ellipse).
    direction_xy : ndarray, shape (2,), or None
        The optical axis projected on the ground (any length; None: looking straight
        down, no arrow).
    position_3sigma_m : ndarray, shape (3,), or None
        3 sigma of x, y, z, metres, for the label.
    """

    name: str
    position_m: np.ndarray
    cov_xy_m2: np.ndarray | None = None
    direction_xy: np.ndarray | None = None
    position_3sigma_m: np.ndarray | None = None


def ellipse_axes(cov_xy_m2: np.ndarray, sigmas: float = 3.0) -> tuple[float, float, float]:
    """The ``sigmas`` ellipse of a 2x2 covariance: semi-axes (major, minor) in metres and
    the major axis's angle from x, radians."""
    C = 0.5 * (np.asarray(cov_xy_m2, float) + np.asarray(cov_xy_m2, float).T)
    w, V = np.linalg.eigh(C)
    w = np.maximum(w, 0.0)
    major = V[:, 1]
    return (sigmas * math.sqrt(w[1]), sigmas * math.sqrt(w[0]),
            math.atan2(major[1], major[0]))


def round_factor(largest_m: float, target_m: float = ELLIPSE_TARGET_M) -> float:
    """The enlargement of the ellipses: ``target_m / largest_m`` rounded down to 1, 2 or 5
    times a power of ten, never below 1."""
    if not largest_m > 0 or not math.isfinite(largest_m):
        return 1.0
    raw = target_m / largest_m
    if raw <= 1.0:
        return 1.0
    power = 10.0 ** math.floor(math.log10(raw))
    for step in (5.0, 2.0, 1.0):
        if step * power <= raw:
            return step * power
    return power


class CourtTopView(QWidget):
    """The court from above with the cameras, their view directions and uncertainty."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._court: list[np.ndarray] = []
        self._net: np.ndarray | None = None
        self._cameras: list[CameraMark] = []
        self._factor = 1.0
        self.message = "No camera registered yet."
        self.setMinimumSize(260, 180)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)

    # ------------------------------------------------------------------ data
    def set_court(self, rectangles: Sequence[np.ndarray], net: np.ndarray | None = None
                  ) -> None:
        """The painted lines as ground polygons, each shape (K, 2) in metres, and the
        net's ends, shape (2, 2)."""
        self._court = [np.asarray(r, float).reshape(-1, 2) for r in rectangles]
        self._net = None if net is None else np.asarray(net, float).reshape(2, 2)
        self.update()

    def set_cameras(self, cameras: Sequence[CameraMark]) -> None:
        """The cameras to draw (replacing those drawn)."""
        self._cameras = list(cameras)
        largest = max((ellipse_axes(c.cov_xy_m2)[0] for c in self._cameras
                       if c.cov_xy_m2 is not None), default=0.0)
        self._factor = round_factor(largest)
        self.update()

    def cameras(self) -> list[CameraMark]:
        return list(self._cameras)

    def ellipse_factor(self) -> float:
        """How much the drawn ellipses are enlarged."""
        return self._factor

    def sizeHint(self) -> QSize:
        return QSize(520, 320)

    # ------------------------------------------------------------------ geometry
    def world_bounds(self) -> QRectF:
        """The court area shown, metres: the court with its run-off and every camera."""
        pts = [np.vstack(self._court)] if self._court else [np.array([[-11.885, -5.485],
                                                                        [11.885, 5.485]])]
        lo, hi = np.vstack(pts).min(axis=0), np.vstack(pts).max(axis=0)
        lo = lo - _SURROUND_M
        hi = hi + _SURROUND_M
        for c in self._cameras:
            xy = np.asarray(c.position_m, float)[:2]
            if np.all(np.isfinite(xy)):
                lo, hi = np.minimum(lo, xy - _MARGIN_M), np.maximum(hi, xy + _MARGIN_M)
        return QRectF(lo[0], lo[1], hi[0] - lo[0], hi[1] - lo[1])

    def to_screen(self, xy: np.ndarray) -> QPointF:
        """Where a court point (x, y metres) is drawn, widget pixels."""
        s, ox, oy = self._mapping()
        return QPointF(ox + s * float(xy[0]), oy - s * float(xy[1]))

    def _mapping(self) -> tuple[float, float, float]:
        b = self.world_bounds()
        top_band = 22.0
        w, h = max(self.width() - 16, 1), max(self.height() - 16 - top_band, 1)
        s = min(w / b.width(), h / b.height())
        ox = 8 + (w - s * b.width()) / 2 - s * b.left()
        oy = 8 + top_band + (h - s * b.height()) / 2 + s * b.bottom()
        return s, ox, oy

    # ------------------------------------------------------------------ painting
    def paintEvent(self, event: QPaintEvent) -> None:
        p = QPainter(self)
        p.setRenderHint(QPainter.RenderHint.Antialiasing)
        p.fillRect(self.rect(), QColor(PALETTE.background))
        s, _, _ = self._mapping()
        b = self.world_bounds()
        tl, br = self.to_screen((b.left(), b.bottom())), self.to_screen((b.right(), b.top()))
        p.fillRect(QRectF(tl, br), QColor(PALETTE.court_surround))
        if self._court:
            allp = np.vstack(self._court)
            lo, hi = allp.min(axis=0), allp.max(axis=0)
            p.fillRect(QRectF(self.to_screen((lo[0], hi[1])), self.to_screen((hi[0], lo[1]))),
                       QColor(PALETTE.court_surface))
        line_pen = QPen(QColor(PALETTE.court_lines), max(1.0, 0.05 * s))
        p.setPen(line_pen)
        p.setBrush(QBrush(QColor(PALETTE.court_lines)))
        for poly in self._court:
            p.drawPolygon(QPolygonF([self.to_screen(q) for q in poly]))
        if self._net is not None:
            p.setPen(QPen(QColor("#202020"), 2.0))
            p.drawLine(self.to_screen(self._net[0]), self.to_screen(self._net[1]))
        for k, cam in enumerate(self._cameras):
            self._paint_camera(p, cam, view_colour(2 * k), s)
        self._paint_caption(p)
        p.end()

    def _paint_camera(self, p: QPainter, cam: CameraMark, colour: QColor, s: float) -> None:
        xy = np.asarray(cam.position_m, float)[:2]
        if not np.all(np.isfinite(xy)):
            return
        at = self.to_screen(xy)
        away = QPointF(1.0, 1.0)      # the label goes on the side away from the arrow
        if cam.direction_xy is not None and np.linalg.norm(cam.direction_xy) > 1e-9:
            d = np.asarray(cam.direction_xy, float)
            d = d / np.linalg.norm(d)
            tip = self.to_screen(xy + ARROW_M * d)
            self._arrow(p, at, tip, colour)
            away = QPointF(-1.0 if tip.x() > at.x() else 1.0, -1.0 if tip.y() > at.y() else 1.0)
        if cam.cov_xy_m2 is not None:
            major, minor, angle = ellipse_axes(cam.cov_xy_m2)
            path = QPainterPath()
            t = np.linspace(0, 2 * math.pi, 73)
            ca, sa = math.cos(angle), math.sin(angle)
            ex = self._factor * (major * np.cos(t) * ca - minor * np.sin(t) * sa)
            ey = self._factor * (major * np.cos(t) * sa + minor * np.sin(t) * ca)
            pts = [self.to_screen(xy + np.array([x, y])) for x, y in zip(ex, ey, strict=True)]
            path.addPolygon(QPolygonF(pts))
            fill = QColor(colour)
            fill.setAlpha(70)
            p.setPen(QPen(QColor("#101010"), 2.4))
            p.setBrush(Qt.BrushStyle.NoBrush)
            p.drawPath(path)
            p.setPen(QPen(colour, 1.4))
            p.setBrush(QBrush(fill))
            p.drawPath(path)
        p.setPen(QPen(QColor("#101010"), 1.5))
        p.setBrush(QBrush(colour))
        p.drawEllipse(at, 5.0, 5.0)
        lines = [cam.name, f"height {cam.position_m[2]:.2f} m"]
        if cam.position_3sigma_m is not None:
            mm = 1000 * np.asarray(cam.position_3sigma_m, float)
            lines.append("±3σ " + " ".join(f"{v:.0f}" if v >= 10 else f"{v:.1f}" for v in mm)
                         + " mm")
        self._label(p, at, lines, colour, away)

    @staticmethod
    def _arrow(p: QPainter, a: QPointF, b: QPointF, colour: QColor) -> None:
        for pen in (QPen(QColor("#101010"), 4.0), QPen(colour, 2.0)):
            p.setPen(pen)
            p.drawLine(a, b)
            d = b - a
            n = math.hypot(d.x(), d.y())
            if n < 1e-6:
                return
            ux, uy = d.x() / n, d.y() / n
            for sign in (1, -1):
                c, s = math.cos(math.radians(28)), sign * math.sin(math.radians(28))
                bx, by = -ux, -uy
                hx, hy = c * bx - s * by, s * bx + c * by
                p.drawLine(b, QPointF(b.x() + 10 * hx, b.y() + 10 * hy))

    def _label(self, p: QPainter, at: QPointF, lines: list[str], colour: QColor,
               away: QPointF) -> None:
        """A box of ``lines`` beside ``at``, in the screen quadrant ``away`` (signs of x, y)
        when it fits there."""
        p.setFont(font(TICK_FONT_PT - 1))
        fm = p.fontMetrics()
        w = max(fm.horizontalAdvance(t) for t in lines) + 10
        h = fm.height() * len(lines) + 6
        x = at.x() + 10 if away.x() > 0 else at.x() - 10 - w
        y = at.y() + 8 if away.y() > 0 else at.y() - 8 - h
        x = min(max(x, 2.0), self.width() - w - 2.0)
        y = min(max(y, 24.0), self.height() - h - 2.0)
        box = QRectF(x, y, w, h)
        p.setPen(QPen(colour, 1.2))
        p.setBrush(QColor(255, 255, 255, 225))
        p.drawRoundedRect(box, 3, 3)
        p.setPen(QColor(PALETTE.text))
        for i, text in enumerate(lines):
            p.drawText(QPointF(x + 5, y + 3 + fm.ascent() + i * fm.height()), text)

    def _paint_caption(self, p: QPainter) -> None:
        p.setFont(font(TICK_FONT_PT))
        p.setPen(QColor(PALETTE.caption_text))
        fm = p.fontMetrics()
        if not self._cameras:
            text = self.message
        else:
            factor = f"× {self._factor:g}" if self._factor > 1 else "to scale"
            text = f"arrows: view direction · ellipses: 3σ of the position, {factor}"
        p.drawText(QPointF(8, 6 + fm.ascent()), text)


__all__ = ["CameraMark", "CourtTopView", "ellipse_axes", "round_factor"]
