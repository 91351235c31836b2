"""The ground of the bounce close-up, drawn to scale: :func:`paint_ground`.

What it draws is a :class:`Ground`: the painted lines near the bounce, the ball's contact
footprint, the 95% uncertainty ellipse of its position and, when ``core`` gave it, the
deciding line's outer edge with the margin's dimension to it. The ground is seen from
above by a viewer behind the near baseline: up on the screen is +x (towards the far
baseline), right is -y. :class:`~.bounce_closeup.BounceCloseupView` puts it under the call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import (
    QBrush,
    QColor,
    QFontMetricsF,
    QPainter,
    QPainterPath,
    QPen,
    QPolygonF,
    QTransform,
)

from .style import PALETTE, call_colour, pixel_font

COURT_COLOUR = PALETTE.court_surface
OUTSIDE_COLOUR = PALETTE.court_surround
LINE_COLOUR = PALETTE.court_lines
EDGE_COLOUR = "#0b2545"
FOOTPRINT_FILL = QColor(255, 236, 0, 200)
FOOTPRINT_EDGE = "#b58900"
ELLIPSE_COLOUR = "#111111"


@dataclass(frozen=True)
class Ground:
    """What the ground of the close-up shows, court frame, metres.

    Attributes
    ----------
    xy : ndarray, shape (2,)
        The footprint centre.
    r : float
        The footprint's radius.
    axes : ndarray, shape (2,)
        Semi-axes of the 95% ellipse of ``xy``.
    angle : float
        Angle of its first semi-axis from the court's x axis (rad, towards +y).
    polys : tuple of ndarray, each shape (K, 2)
        The painted lines near the bounce.
    window : float
        Side of the square of ground shown around ``xy``, at the least.
    edge : (ndarray (2,), ndarray (2,)) or None
        A point of the deciding line's outer edge and its unit normal into the court.
    margin_mm : float
        The call's margin, for the dimension's label.
    call : {"IN", "OUT"}
        For the label's colour.
    trail : (ndarray (S, 2), ndarray (S,)) or None
        The contact patches of a ball that skidded, centres and radii: the footprint is
        their union.
    """

    xy: np.ndarray
    r: float
    axes: np.ndarray
    angle: float
    polys: tuple[np.ndarray, ...]
    window: float
    edge: tuple[np.ndarray, np.ndarray] | None
    margin_mm: float
    call: str
    trail: tuple[np.ndarray, np.ndarray] | None = None


def _nice_mm(x: float) -> float:
    """1, 2 or 5 times a power of ten (mm), at most ``x``."""
    e = 10.0 ** math.floor(math.log10(max(x, 1e-9)))
    return max(m * e for m in (1, 2, 5) if m * e <= x + 1e-12)


def paint_ground(p: QPainter, g: Ground, s: float, area: QRectF) -> None:
    """Draw ``g`` to scale in ``area`` of painter ``p``, ``s`` the view's scale (1 at its
    reference size of 600 x 450 px).

    The ground fills ``area`` (clipped to it): court, lines, footprint, ellipse, the
    margin's dimension to the outer edge with the COURT and OUT sides named, then a scale
    bar, the key and, when the margin is small on screen, a magnified inset.
    """
    xy, window = g.xy, g.window
    k = min(area.width(), area.height()) / window          # px per metre
    world = _world_to_screen(xy, k, area.center())

    def to_screen(q: np.ndarray) -> QPointF:
        return world.map(QPointF(float(q[0]), float(q[1])))

    p.save()
    p.setClipRect(area)
    _paint_surface(p, g, s, area, world, ellipse_at=xy)
    cs = to_screen(xy)
    p.setPen(QPen(QColor("black"), 2 * s))
    arm = 7 * s
    p.drawLine(QPointF(cs.x() - arm, cs.y()), QPointF(cs.x() + arm, cs.y()))
    p.drawLine(QPointF(cs.x(), cs.y() - arm), QPointF(cs.x(), cs.y() + arm))
    edge = g.edge
    if edge is not None:
        _paint_region_labels(p, s, area, cs, _screen_dir(edge[1]))
        _paint_margin(p, g, s, k, to_screen, edge, area)
    p.restore()
    _paint_scale_bar(p, s, k, area)
    _paint_key(p, g, s, area)
    if edge is not None:
        _paint_magnifier(p, g, s, area, k)


def _paint_surface(p: QPainter, g: Ground, s: float, rect: QRectF,
                   world: QTransform, *, ellipse_at: np.ndarray) -> None:
    """Court, out-of-court side, lines, the outer edge, the footprint and the ellipse
    (centred on ``ellipse_at``), under the world transform ``world``."""
    xy, r = g.xy, g.r
    p.fillRect(rect, QColor(COURT_COLOUR))
    half = 2.0 * g.window
    p.save()
    p.setTransform(world)
    edge = g.edge
    if edge is not None:
        e_pt, n_in = edge
        t = np.array([-n_in[1], n_in[0]])
        out = [e_pt + half * t, e_pt - half * t, e_pt - half * t - half * n_in,
               e_pt + half * t - half * n_in]
        p.setPen(Qt.PenStyle.NoPen)
        p.setBrush(QColor(OUTSIDE_COLOUR))
        p.drawPolygon(QPolygonF([QPointF(*q) for q in out]))
    p.setBrush(QColor(LINE_COLOUR))
    p.setPen(Qt.PenStyle.NoPen)
    for poly in g.polys:
        p.drawPolygon(QPolygonF([QPointF(float(a), float(b)) for a, b in poly]))
    if edge is not None:                    # the outer edge the margin is measured to
        pen = QPen(QColor(EDGE_COLOUR), 1.6 * s)
        pen.setCosmetic(True)
        p.setPen(pen)
        p.drawLine(QPointF(*(e_pt + half * t)), QPointF(*(e_pt - half * t)))
    pen = QPen(QColor(FOOTPRINT_EDGE), 2.2 * s)
    pen.setCosmetic(True)
    p.setPen(pen)
    p.setBrush(FOOTPRINT_FILL)
    if g.trail is not None:      # a skidding ball: the union of its patches
        path = QPainterPath()
        path.setFillRule(Qt.FillRule.WindingFill)
        for (cx, cy), rr in zip(g.trail[0], g.trail[1], strict=True):
            if rr > 0:
                path.addEllipse(QPointF(float(cx), float(cy)), float(rr), float(rr))
        p.drawPath(path.simplified())
    else:
        p.drawEllipse(QPointF(*xy), r, r)
    p.translate(float(ellipse_at[0]), float(ellipse_at[1]))
    p.rotate(math.degrees(g.angle))
    pen = QPen(QColor(ELLIPSE_COLOUR), 2.0 * s, Qt.PenStyle.DashLine)
    pen.setCosmetic(True)
    p.setPen(pen)
    p.setBrush(Qt.BrushStyle.NoBrush)
    a, b = (float(v) for v in g.axes)
    if a > 0 and b > 0:
        p.drawEllipse(QPointF(0, 0), a, b)
    p.restore()


def _paint_magnifier(p: QPainter, g: Ground, s: float, area: QRectF,
                     k_main: float) -> None:
    """A magnified inset of where the footprint meets the line's outer edge, with the
    95% ellipse moved onto the footprint's court-side point (its uncertainty is the
    centre's)."""
    e_pt, n_in = g.edge
    f_pt = g.xy + g.r * n_in
    span = max(5.0 * float(np.max(g.axes)), 2.5 * abs(g.margin_mm) / 1000.0, 0.012)
    side = 0.40 * min(area.width(), area.height())
    rect = QRectF(area.left() + 10 * s, area.top() + 10 * s, side, side)   # clear of the label
    k = side / span
    if k < 2.0 * k_main:
        return                               # the main view is close enough already
    world = _world_to_screen((e_pt + f_pt) / 2, k, rect.center())
    p.save()
    p.setClipRect(rect)
    _paint_surface(p, g, s, rect, world, ellipse_at=f_pt)
    a = world.map(QPointF(*e_pt))
    b = world.map(QPointF(*f_pt))
    av, bv = np.array([a.x(), a.y()]), np.array([b.x(), b.y()])
    gap = float(np.linalg.norm(bv - av))
    head = 9 * s
    p.setPen(QPen(QColor("black"), 2.2 * s))
    if gap > 1.0:
        u = (bv - av) / gap
        if gap >= 2.6 * head:
            p.drawLine(a, b)
            _arrow_head(p, av, -u, head)
            _arrow_head(p, bv, u, head)
        else:
            p.drawLine(QPointF(*(av - 2.2 * head * u)), QPointF(*(bv + 2.2 * head * u)))
            _arrow_head(p, av, u, head)
            _arrow_head(p, bv, -u, head)
    p.setFont(pixel_font(12.5 * s, bold=True))
    fm = QFontMetricsF(p.font())
    caption = f"×{k / k_main:.0f}"
    box = QRectF(rect.left() + 4 * s, rect.top() + 4 * s,
                 fm.horizontalAdvance(caption) + 10 * s, fm.height() + 4 * s)
    p.setPen(Qt.PenStyle.NoPen)
    p.setBrush(QColor(255, 255, 255, 225))
    p.drawRoundedRect(box, 3 * s, 3 * s)
    p.setPen(QColor("black"))
    p.drawText(box, Qt.AlignmentFlag.AlignCenter, caption)
    p.restore()
    p.setPen(QPen(QColor("black"), 2 * s))
    p.setBrush(Qt.BrushStyle.NoBrush)
    p.drawRect(rect)


def _paint_region_labels(p: QPainter, s: float, area: QRectF, centre: QPointF,
                         n_in_screen: np.ndarray) -> None:
    p.setFont(pixel_font(17 * s, bold=True))
    fm = QFontMetricsF(p.font())
    reach = max(area.width(), area.height())       # to the area's edge
    for text, sign in (("COURT", 1.0), ("OUT", -1.0)):
        q = np.array([centre.x(), centre.y()]) + sign * reach * n_in_screen
        w, h = fm.horizontalAdvance(text) + 12 * s, fm.height() + 4 * s
        x = min(max(q[0] - w / 2, area.left() + 6 * s), area.right() - w - 6 * s)
        y = min(max(q[1] - h / 2, area.top() + 8 * s), area.bottom() - h - 60 * s)
        box = QRectF(x, y, w, h)
        p.setPen(Qt.PenStyle.NoPen)
        p.setBrush(QColor(0, 0, 0, 90))
        p.drawRoundedRect(box, 4 * s, 4 * s)
        p.setPen(QColor("white"))
        p.drawText(box, Qt.AlignmentFlag.AlignCenter, text)


def _paint_margin(p: QPainter, g: Ground, s: float, k: float, to_screen,
                  edge: tuple[np.ndarray, np.ndarray], area: QRectF) -> None:
    """The dimension from the footprint's court-side edge to the line's outer edge."""
    xy, r = g.xy, g.r
    e_pt, n_in = edge
    f_pt = xy + r * n_in                          # footprint point nearest the court
    t = np.array([-n_in[1], n_in[0]])
    if _screen_dir(t)[0] < 0 or (abs(_screen_dir(t)[0]) < 1e-9 and _screen_dir(t)[1] > 0):
        t = -t                                    # put the dimension to the right / up
    lateral = r + 34 * s / k
    a_w, b_w = e_pt + lateral * t, f_pt + lateral * t
    a, b = to_screen(a_w), to_screen(b_w)
    ext = QPen(QColor("black"), 1.2 * s, Qt.PenStyle.DashLine)
    p.setPen(ext)
    p.drawLine(to_screen(f_pt), to_screen(b_w + 8 * s / k * t))
    p.drawLine(to_screen(e_pt + (r + 8 * s / k) * t), to_screen(a_w + 8 * s / k * t))
    pen = QPen(QColor("black"), 2.4 * s)
    pen.setCapStyle(Qt.PenCapStyle.FlatCap)
    p.setPen(pen)
    av, bv = np.array([a.x(), a.y()]), np.array([b.x(), b.y()])
    gap = float(np.linalg.norm(bv - av))
    u = (bv - av) / gap if gap > 1e-6 else _screen_dir(n_in)
    head = 10 * s
    if gap >= 2.6 * head:           # arrows inside, pointing at the two edges
        p.drawLine(a, b)
        _arrow_head(p, av, -u, head)
        _arrow_head(p, bv, u, head)
    else:                           # too short: arrows outside, pointing in
        out = 2.2 * head
        p.drawLine(QPointF(*(av - u * out)), a)
        p.drawLine(QPointF(*(bv + u * out)), b)
        if gap > 0.5:
            p.drawLine(a, b)
        _arrow_head(p, av, u, head)
        _arrow_head(p, bv, -u, head)
    label = f"{g.margin_mm:+.1f} mm"
    p.setFont(pixel_font(21 * s, bold=True))
    fm = QFontMetricsF(p.font())
    mid = (av + bv) / 2
    side = _screen_dir(t)
    w, h = fm.horizontalAdvance(label) + 14 * s, fm.height() + 6 * s
    centre = mid + side * (12 * s + 0.5 * abs(side[0]) * w + 0.5 * abs(side[1]) * h)
    x = min(max(centre[0] - w / 2, area.left() + 4 * s), area.right() - w - 4 * s)
    y = min(max(centre[1] - h / 2, area.top() + 4 * s), area.bottom() - h - 4 * s)
    box = QRectF(x, y, w, h)
    p.setPen(QPen(QColor("black"), 1.5 * s))
    p.setBrush(QColor(255, 255, 255, 235))
    p.drawRoundedRect(box, 5 * s, 5 * s)
    p.setPen(call_colour(g.call).darker(135))
    p.drawText(box, Qt.AlignmentFlag.AlignCenter, label)


def _paint_scale_bar(p: QPainter, s: float, k: float, area: QRectF) -> None:
    mm = _nice_mm(0.25 * area.width() / k * 1000.0)
    length = mm / 1000.0 * k
    x0, y0 = area.left() + 14 * s, area.bottom() - 14 * s
    p.setFont(pixel_font(13 * s, bold=True))
    fm = QFontMetricsF(p.font())
    label = f"{mm:g} mm"
    box = QRectF(x0 - 8 * s, y0 - fm.height() - 12 * s,
                 max(length, fm.horizontalAdvance(label)) + 16 * s, fm.height() + 20 * s)
    p.setPen(Qt.PenStyle.NoPen)
    p.setBrush(QColor(255, 255, 255, 215))
    p.drawRoundedRect(box, 4 * s, 4 * s)
    p.setPen(QPen(QColor("black"), 2.5 * s))
    p.drawLine(QPointF(x0, y0), QPointF(x0 + length, y0))
    for x in (x0, x0 + length):
        p.drawLine(QPointF(x, y0 - 6 * s), QPointF(x, y0 + 3 * s))
    p.drawText(QPointF(x0, y0 - 8 * s), label)


def _paint_key(p: QPainter, g: Ground, s: float, area: QRectF) -> None:
    p.setFont(pixel_font(12.5 * s))
    fm = QFontMetricsF(p.font())
    if g.trail is not None:
        skid = float(np.linalg.norm(g.trail[0][-1] - g.trail[0][0]))
        what = f"ball footprint (skid {1000 * skid:.0f} mm)"
    else:
        what = f"ball footprint (r {1000 * g.r:.0f} mm)"
    items = [("disc", what),
             ("ellipse", "95% position uncertainty"),
             ("edge", "outer edge of the line")]
    if g.edge is None:
        items = items[:2]
    row = fm.height() + 3 * s
    w = max(fm.horizontalAdvance(t) for _, t in items) + 38 * s
    box = QRectF(area.right() - w - 8 * s, area.bottom() - row * len(items) - 14 * s,
                 w, row * len(items) + 8 * s)
    p.setPen(Qt.PenStyle.NoPen)
    p.setBrush(QColor(255, 255, 255, 215))
    p.drawRoundedRect(box, 4 * s, 4 * s)
    for i, (kind, text) in enumerate(items):
        cy = box.top() + 4 * s + row * (i + 0.5)
        sx = box.left() + 16 * s
        if kind == "disc":
            p.setPen(QPen(QColor(FOOTPRINT_EDGE), 1.8 * s))
            p.setBrush(FOOTPRINT_FILL)
            p.drawEllipse(QPointF(sx, cy), 7 * s, 7 * s)
        elif kind == "ellipse":
            p.setPen(QPen(QColor(ELLIPSE_COLOUR), 1.8 * s, Qt.PenStyle.DashLine))
            p.setBrush(Qt.BrushStyle.NoBrush)
            p.drawEllipse(QPointF(sx, cy), 10 * s, 6 * s)
        else:
            p.setPen(QPen(QColor(EDGE_COLOUR), 2 * s))
            p.drawLine(QPointF(sx - 10 * s, cy), QPointF(sx + 10 * s, cy))
        p.setPen(QColor("black"))
        p.drawText(QPointF(sx + 16 * s, cy + fm.ascent() / 2 - 1), text)


def _world_to_screen(centre: np.ndarray, k: float, at: QPointF) -> QTransform:
    """Court (x, y) to screen, ``centre`` at ``at``, ``k`` px per metre: up is +x and right
    is -y, as seen from behind the near baseline."""
    return QTransform(0.0, -k, -k, 0.0, at.x() + k * float(centre[1]),
                      at.y() + k * float(centre[0]))


def _screen_dir(v: np.ndarray) -> np.ndarray:
    """A court direction (x, y) as a screen direction (px right, px down)."""
    return np.array([-v[1], -v[0]])


def _arrow_head(p: QPainter, tip: np.ndarray, direction: np.ndarray, size: float) -> None:
    """A filled arrow head at ``tip`` pointing along ``direction`` (screen px)."""
    u = direction / (np.linalg.norm(direction) or 1.0)
    n = np.array([-u[1], u[0]])
    base = tip - u * size
    path = QPainterPath(QPointF(*tip))
    path.lineTo(QPointF(*(base + n * 0.45 * size)))
    path.lineTo(QPointF(*(base - n * 0.45 * size)))
    path.closeSubpath()
    p.fillPath(path, QBrush(QColor("black")))


__all__ = ["Ground", "paint_ground"]
