"""A disputed bounce, drawn to scale: :class:`BounceCloseupView`.

The close-up shows the painted lines near the bounce, the ball's contact footprint, the
95% uncertainty ellipse of its position, the margin between the footprint and the line's
outer edge in mm, and above it a large call badge (IN green, OUT red) with the line, the
confidence and the ball's speed before and after the bounce. When the margin is within
two standard deviations an amber "too close to call" warning is shown, and the call too.

The ground is drawn as seen from above by a viewer behind the near baseline: up on the
screen is +x (towards the far baseline), right is -y. Every number comes from the caller.
"""

from __future__ import annotations

import math
import os
import tempfile

import numpy as np
from PySide6.QtCore import QPointF, QRectF, QSize, Qt
from PySide6.QtGui import (
    QBrush,
    QColor,
    QFont,
    QFontMetricsF,
    QPainter,
    QPainterPath,
    QPen,
    QPolygonF,
    QTransform,
)
from PySide6.QtWidgets import QWidget

IN_COLOUR = "#1a9e3a"
OUT_COLOUR = "#d7261e"
WARNING_COLOUR = "#ffb000"
COURT_COLOUR = "#3b6aa0"
OUTSIDE_COLOUR = "#4a7c59"
FOOTPRINT_FILL = QColor(255, 236, 0, 200)
FOOTPRINT_EDGE = "#b58900"
ELLIPSE_COLOUR = "#111111"
TOO_CLOSE_TEXT = "TOO CLOSE TO CALL (|margin| < 2σ)"
CALLS = ("IN", "OUT")
#: How far (m) the margin may disagree with the drawn geometry for the line's outer edge to
#: be recognised among ``line_polygons`` (the edges of a line are 5 cm apart).
_EDGE_MATCH_M = 0.01


def _find_outer_edge(xy: np.ndarray, radius: float, margin_m: float,
                     polygons: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray] | None:
    """The outer edge of the deciding line, for drawing the margin where it was measured.

    The margin is ``r - e`` where ``e`` is the offset of the line's outer edge from the
    footprint centre along the inward normal (the normal pointing into the painted line).
    The edge whose offset agrees best with the margin given is the one drawn.

    Returns
    -------
    (point, inward_normal) or None
        A point of the edge line through the foot of the centre, and the unit normal that
        points into the court; None when no edge agrees within :data:`_EDGE_MATCH_M`.
    """
    best, found = _EDGE_MATCH_M, None
    for poly in polygons:
        q = np.asarray(poly, dtype=float).reshape(-1, 2)
        if len(q) < 3 or not np.all(np.isfinite(q)):
            continue
        centroid = q.mean(axis=0)
        lengths = np.linalg.norm(np.roll(q, -1, axis=0) - q, axis=1)
        for i in range(len(q)):
            a, b = q[i], q[(i + 1) % len(q)]
            if lengths[i] < 0.5 * lengths.max():
                continue                     # the short end of a line is no boundary
            t = (b - a) / lengths[i]
            n = np.array([-t[1], t[0]])
            if (centroid - a) @ n < 0:
                n = -n                       # into the painted line: into the court
            s = (xy - a) @ t
            if s < -radius - 0.05 or s > lengths[i] + radius + 0.05:
                continue                     # beside the ball, not far along the court
            e = (a - xy) @ n
            err = abs(e - (radius - margin_m))
            if err < best:
                best, found = err, (xy + e * n, n)
    return found


def _nice_mm(x: float) -> float:
    """1, 2 or 5 times a power of ten (mm), at most ``x``."""
    e = 10.0 ** math.floor(math.log10(max(x, 1e-9)))
    return max(m * e for m in (1, 2, 5) if m * e <= x + 1e-12)


def _px_font(px: float, *, bold: bool = False) -> QFont:
    font = QFont()
    font.setPixelSize(max(8, round(px)))
    font.setBold(bold)
    return font


def _pretty_line(name: str) -> str:
    text = str(name).replace("_", " ").strip()
    return text[:1].upper() + text[1:] if text else "line"


class BounceCloseupView(QWidget):
    """The call on one bounce, with the ball's footprint drawn to scale over the line.

    Parameters
    ----------
    parent : QWidget, optional
    """

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setMinimumSize(360, 280)
        self._data: dict | None = None
        self._message = "No bounce selected"
        self.setAutoFillBackground(False)

    def sizeHint(self) -> QSize:
        return QSize(600, 450)

    # ------------------------------------------------------------------ data
    def set_closeup(self, *, xy: np.ndarray, line: str, call: str, margin_mm: float,
                    sigma_mm: float, confidence: float, too_close: bool,
                    footprint_radius_m: float, ellipse_axes_m: np.ndarray,
                    ellipse_angle_rad: float, line_polygons: list[np.ndarray],
                    window_m: float, speed_in_kmh: float, speed_out_kmh: float) -> None:
        """Show one bounce.

        Parameters
        ----------
        xy : ndarray, shape (2,)
            The footprint centre on the ground, court frame (m).
        line : str
            The deciding line, ``"near_baseline"`` (shown as "Near baseline").
        call : {"IN", "OUT"}
        margin_mm : float
            Signed distance from the footprint to the line's outer edge (mm), positive
            inside.
        sigma_mm : float
            Standard deviation of the margin (mm).
        confidence : float
            Probability that the call is right, 0 to 1.
        too_close : bool
            Show the "too close to call" warning (the call is shown as well).
        footprint_radius_m : float
            Radius of the ball's contact footprint (m).
        ellipse_axes_m : ndarray, shape (2,)
            Semi-axes of the 95% uncertainty ellipse of ``xy`` (m).
        ellipse_angle_rad : float
            Angle of the first semi-axis from the court's x axis (rad, towards +y).
        line_polygons : list of ndarray, shape (4, 2)
            The painted lines near the bounce, as ground rectangles (m).
        window_m : float
            Side of the square of ground shown around ``xy`` (m), at the least.
        speed_in_kmh, speed_out_kmh : float
            The ball's speed just before and just after the bounce (km/h); NaN is "-".
        """
        p = np.asarray(xy, dtype=float).reshape(-1)
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise ValueError(f"xy must be a finite (2,) point, got {xy!r}")
        if call not in CALLS:
            raise ValueError(f"call must be 'IN' or 'OUT', got {call!r}")
        axes = np.asarray(ellipse_axes_m, dtype=float).reshape(-1)
        if axes.shape != (2,):
            raise ValueError(f"ellipse_axes_m must have shape (2,), got {axes.shape}")
        if not (math.isfinite(window_m) and window_m > 0):
            raise ValueError(f"window_m must be a positive length (m), got {window_m!r}")
        if not (math.isfinite(footprint_radius_m) and footprint_radius_m >= 0):
            raise ValueError(f"footprint_radius_m must be >= 0 (m), got {footprint_radius_m!r}")
        polys = []
        for k, poly in enumerate(line_polygons):
            q = np.asarray(poly, dtype=float)
            if q.ndim != 2 or q.shape[1] != 2:
                raise ValueError(f"line polygon {k} has shape {q.shape}, expected (4, 2)")
            polys.append(q)
        r = float(footprint_radius_m)
        self._data = dict(
            xy=p, line=str(line), call=call, margin_mm=float(margin_mm),
            sigma_mm=float(sigma_mm), confidence=float(confidence), too_close=bool(too_close),
            r=r, axes=axes, angle=float(ellipse_angle_rad), polys=polys,
            window=float(window_m), v_in=float(speed_in_kmh), v_out=float(speed_out_kmh),
            edge=_find_outer_edge(p, r, float(margin_mm) / 1000.0, polys))
        self.update()

    def clear(self, message: str) -> None:
        """Show no bounce, only ``message`` ("This track has no bounces", say).

        Parameters
        ----------
        message : str
        """
        self._data = None
        self._message = str(message)
        self.update()

    @property
    def message(self) -> str | None:
        """The message shown when no bounce is, else None."""
        return self._message if self._data is None else None

    def render_png(self, path: str) -> None:
        """Save the close-up as a PNG, atomically (a temporary file, then a rename).

        Parameters
        ----------
        path : str
            Where to write; an existing file is replaced.

        Raises
        ------
        OSError
            When the image cannot be written.
        """
        target = os.path.abspath(os.fspath(path))
        fd, tmp = tempfile.mkstemp(prefix=".closeup-", suffix=".png",
                                   dir=os.path.dirname(target))
        os.close(fd)
        try:
            if not self.grab().save(tmp, "PNG"):
                raise OSError(f"could not write the close-up image to {target}")
            os.replace(tmp, target)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise

    # -------------------------------------------------------------- painting
    def paintEvent(self, event) -> None:
        p = QPainter(self)
        p.setRenderHint(QPainter.RenderHint.Antialiasing)
        p.setRenderHint(QPainter.RenderHint.TextAntialiasing)
        p.fillRect(self.rect(), QColor("white"))
        if self._data is None:
            p.setPen(QColor("#606060"))
            p.setFont(_px_font(18))
            p.drawText(QRectF(self.rect()), Qt.AlignmentFlag.AlignCenter
                       | Qt.TextFlag.TextWordWrap, self._message)
            p.end()
            return
        d = self._data
        s = max(0.6, min(self.width() / 600.0, self.height() / 450.0, 2.5))
        top = self._paint_header(p, d, s)
        if d["too_close"]:
            top = self._paint_warning(p, d, s, top)
        pad = 8 * s
        area = QRectF(pad, top + 4 * s, self.width() - 2 * pad,
                      self.height() - top - 4 * s - pad)
        if area.width() > 20 and area.height() > 20:
            self._paint_ground(p, d, s, area)
        p.end()

    def _paint_header(self, p: QPainter, d: dict, s: float) -> float:
        """The call badge and its numbers; returns the header's bottom (px)."""
        h = 92 * s
        colour = QColor(IN_COLOUR if d["call"] == "IN" else OUT_COLOUR)
        badge = QRectF(10 * s, 8 * s, 150 * s, h - 14 * s)
        p.setPen(Qt.PenStyle.NoPen)
        p.setBrush(colour)
        p.drawRoundedRect(badge, 10 * s, 10 * s)
        p.setPen(QColor("white"))
        p.setFont(_px_font(52 * s, bold=True))
        p.drawText(badge, Qt.AlignmentFlag.AlignCenter, d["call"])
        x = badge.right() + 16 * s
        width = self.width() - x - 8 * s
        p.setPen(QColor("black"))
        p.setFont(_px_font(22 * s, bold=True))
        title_h = QFontMetricsF(p.font()).height()
        p.drawText(QRectF(x, badge.top() - 2 * s, width, title_h),
                   Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignVCenter,
                   _pretty_line(d["line"]))
        sigma = f"σ {d['sigma_mm']:.1f} mm" if math.isfinite(d["sigma_mm"]) else "σ -"
        conf = d["confidence"]
        conf_text = "-" if not math.isfinite(conf) else (
            f"{100 * conf:.1f}%" if conf >= 0.99 else f"{100 * conf:.0f}%")
        rows = [(f"margin {d['margin_mm']:+.1f} mm", f"   {sigma}"),
                (f"confidence {conf_text}", ""),
                (f"speed {_kmh(d['v_in'])} → {_kmh(d['v_out'])} km/h", "  (in → out)")]
        y = badge.top() - 2 * s + title_h
        for bold_part, rest in rows:
            p.setFont(_px_font(16 * s, bold=True))
            fm = QFontMetricsF(p.font())
            p.setPen(QColor("#101010"))
            p.drawText(QPointF(x, y + fm.ascent()), bold_part)
            p.setFont(_px_font(14 * s))
            p.setPen(QColor("#505050"))
            p.drawText(QPointF(x + fm.horizontalAdvance(bold_part), y + fm.ascent()), rest)
            y += fm.height() * 0.98
        return h

    def _paint_warning(self, p: QPainter, d: dict, s: float, top: float) -> float:
        band = QRectF(8 * s, top, self.width() - 16 * s, 38 * s)
        p.setPen(QPen(QColor("#8a5a00"), 1.5 * s))
        p.setBrush(QColor(WARNING_COLOUR))
        p.drawRoundedRect(band, 6 * s, 6 * s)
        p.setPen(QColor("black"))
        p.setFont(_px_font(20 * s, bold=True))
        p.drawText(band, Qt.AlignmentFlag.AlignCenter, TOO_CLOSE_TEXT)
        return band.bottom()

    def _paint_ground(self, p: QPainter, d: dict, s: float, area: QRectF) -> None:
        xy, window = d["xy"], d["window"]
        k = min(area.width(), area.height()) / window          # px per metre
        world = _world_to_screen(xy, k, area.center())

        def to_screen(q: np.ndarray) -> QPointF:
            return world.map(QPointF(float(q[0]), float(q[1])))

        p.save()
        p.setClipRect(area)
        self._paint_surface(p, d, s, area, world, ellipse_at=xy)
        cs = to_screen(xy)
        p.setPen(QPen(QColor("black"), 2 * s))
        arm = 7 * s
        p.drawLine(QPointF(cs.x() - arm, cs.y()), QPointF(cs.x() + arm, cs.y()))
        p.drawLine(QPointF(cs.x(), cs.y() - arm), QPointF(cs.x(), cs.y() + arm))
        edge = d["edge"]
        if edge is not None:
            self._paint_region_labels(p, s, area, cs, _screen_dir(edge[1]))
            self._paint_margin(p, d, s, k, to_screen, edge, area)
        p.restore()
        self._paint_scale_bar(p, s, k, area)
        self._paint_key(p, d, s, area)
        if edge is not None:
            self._paint_magnifier(p, d, s, area, k)

    def _paint_surface(self, p: QPainter, d: dict, s: float, rect: QRectF,
                       world: QTransform, *, ellipse_at: np.ndarray) -> None:
        """Court, out-of-court side, lines, the outer edge, the footprint and the ellipse
        (centred on ``ellipse_at``), under the world transform ``world``."""
        xy, r = d["xy"], d["r"]
        p.fillRect(rect, QColor(COURT_COLOUR))
        half = 2.0 * d["window"]
        p.save()
        p.setTransform(world)
        edge = d["edge"]
        if edge is not None:
            e_pt, n_in = edge
            t = np.array([-n_in[1], n_in[0]])
            out = [e_pt + half * t, e_pt - half * t, e_pt - half * t - half * n_in,
                   e_pt + half * t - half * n_in]
            p.setPen(Qt.PenStyle.NoPen)
            p.setBrush(QColor(OUTSIDE_COLOUR))
            p.drawPolygon(QPolygonF([QPointF(*q) for q in out]))
        p.setBrush(QColor("white"))
        p.setPen(Qt.PenStyle.NoPen)
        for poly in d["polys"]:
            p.drawPolygon(QPolygonF([QPointF(float(a), float(b)) for a, b in poly]))
        if edge is not None:                    # the outer edge the margin is measured to
            pen = QPen(QColor("#0b2545"), 1.6 * s)
            pen.setCosmetic(True)
            p.setPen(pen)
            p.drawLine(QPointF(*(e_pt + half * t)), QPointF(*(e_pt - half * t)))
        pen = QPen(QColor(FOOTPRINT_EDGE), 2.2 * s)
        pen.setCosmetic(True)
        p.setPen(pen)
        p.setBrush(FOOTPRINT_FILL)
        p.drawEllipse(QPointF(*xy), r, r)
        p.translate(float(ellipse_at[0]), float(ellipse_at[1]))
        p.rotate(math.degrees(d["angle"]))
        pen = QPen(QColor(ELLIPSE_COLOUR), 2.0 * s, Qt.PenStyle.DashLine)
        pen.setCosmetic(True)
        p.setPen(pen)
        p.setBrush(Qt.BrushStyle.NoBrush)
        a, b = (float(v) for v in d["axes"])
        if a > 0 and b > 0:
            p.drawEllipse(QPointF(0, 0), a, b)
        p.restore()

    def _paint_magnifier(self, p: QPainter, d: dict, s: float, area: QRectF,
                         k_main: float) -> None:
        """A magnified inset of where the footprint meets the line's outer edge, with the
        95% ellipse moved onto the footprint's court-side point (its uncertainty is the
        centre's)."""
        e_pt, n_in = d["edge"]
        f_pt = d["xy"] + d["r"] * n_in
        span = max(5.0 * float(np.max(d["axes"])), 2.5 * abs(d["margin_mm"]) / 1000.0, 0.012)
        side = 0.40 * min(area.width(), area.height())
        rect = QRectF(area.left() + 10 * s, area.top() + 10 * s, side, side)   # clear of the label
        k = side / span
        if k < 2.0 * k_main:
            return                               # the main view is close enough already
        world = _world_to_screen((e_pt + f_pt) / 2, k, rect.center())
        p.save()
        p.setClipRect(rect)
        self._paint_surface(p, d, s, rect, world, ellipse_at=f_pt)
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
        p.setFont(_px_font(12.5 * s, bold=True))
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

    def _paint_region_labels(self, p: QPainter, s: float, area: QRectF, centre: QPointF,
                             n_in_screen: np.ndarray) -> None:
        p.setFont(_px_font(17 * s, bold=True))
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

    def _paint_margin(self, p: QPainter, d: dict, s: float, k: float, to_screen,
                      edge: tuple[np.ndarray, np.ndarray], area: QRectF) -> None:
        """The dimension from the footprint's court-side edge to the line's outer edge."""
        xy, r = d["xy"], d["r"]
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
        label = f"{d['margin_mm']:+.1f} mm"
        p.setFont(_px_font(21 * s, bold=True))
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
        p.setPen(QColor(IN_COLOUR if d["call"] == "IN" else OUT_COLOUR).darker(135))
        p.drawText(box, Qt.AlignmentFlag.AlignCenter, label)

    def _paint_scale_bar(self, p: QPainter, s: float, k: float, area: QRectF) -> None:
        mm = _nice_mm(0.25 * area.width() / k * 1000.0)
        length = mm / 1000.0 * k
        x0, y0 = area.left() + 14 * s, area.bottom() - 14 * s
        p.setFont(_px_font(13 * s, bold=True))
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

    def _paint_key(self, p: QPainter, d: dict, s: float, area: QRectF) -> None:
        p.setFont(_px_font(12.5 * s))
        fm = QFontMetricsF(p.font())
        items = [("disc", f"ball footprint (r {1000 * d['r']:.0f} mm)"),
                 ("ellipse", "95% position uncertainty"),
                 ("edge", "outer edge of the line")]
        if d["edge"] is None:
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
                p.setPen(QPen(QColor("#0b2545"), 2 * s))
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


def _kmh(v: float) -> str:
    return f"{v:.0f}" if math.isfinite(v) else "-"


__all__ = ["CALLS", "TOO_CLOSE_TEXT", "BounceCloseupView"]
