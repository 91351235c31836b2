"""A disputed bounce, drawn to scale: :class:`BounceCloseupView`.

The close-up shows the painted lines near the bounce, the ball's contact footprint, the
95% uncertainty ellipse of its position, the margin between the footprint and the line's
outer edge in mm, and above it a large call badge (IN green, OUT red) with the line, the
confidence and the ball's speed before and after the bounce. When the margin is within
two standard deviations an amber "too close to call" warning is shown, and the call too.

The ground (:mod:`.closeup_ground`) is drawn as seen from above by a viewer behind the
near baseline: up on the screen is +x (towards the far baseline), right is -y. Every
number comes from the caller, the line's outer edge too: the widget only draws it.
"""

from __future__ import annotations

import math

import numpy as np
from PySide6.QtCore import QPointF, QRectF, QSize, Qt
from PySide6.QtGui import QColor, QFontMetricsF, QPainter, QPen
from PySide6.QtWidgets import QWidget

from .atomic_file import write_atomic
from .closeup_ground import Ground, paint_ground
from .style import PALETTE, call_colour, pixel_font

IN_COLOUR = PALETTE.calls["IN"]
OUT_COLOUR = PALETTE.calls["OUT"]
WARNING_COLOUR = PALETTE.warning
TOO_CLOSE_TEXT = "TOO CLOSE TO CALL (|margin| < 2σ)"
CALLS = ("IN", "OUT")


def _pretty_line(name: str) -> str:
    text = str(name).replace("_", " ").strip()
    return text[:1].upper() + text[1:] if text else "line"


def _kmh(v: float) -> str:
    return f"{v:.0f}" if math.isfinite(v) else "-"


def _edge(point: np.ndarray | None, normal: np.ndarray | None
          ) -> tuple[np.ndarray, np.ndarray] | None:
    """The outer edge as given, checked: both None, or a finite point and a unit normal."""
    if point is None and normal is None:
        return None
    if point is None or normal is None:
        raise ValueError("give edge_point_m and edge_normal together (or neither)")
    e = np.asarray(point, dtype=float).reshape(-1)
    n = np.asarray(normal, dtype=float).reshape(-1)
    if e.shape != (2,) or n.shape != (2,) or not np.all(np.isfinite(np.r_[e, n])):
        raise ValueError(f"the edge needs a finite (2,) point and normal, got {point!r} "
                         f"and {normal!r}")
    length = float(np.linalg.norm(n))
    if not length > 0:
        raise ValueError("edge_normal must not be zero")
    return e, n / length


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
        self._ground: Ground | None = None
        self._message = "No bounce selected"
        self.setAutoFillBackground(False)

    def sizeHint(self) -> QSize:
        return QSize(600, 450)

    # ------------------------------------------------------------------ data
    def set_closeup(self, *, xy: np.ndarray, line: str, call: str, margin_mm: float,
                    sigma_mm: float, confidence: float, too_close: bool,
                    footprint_radius_m: float, ellipse_axes_m: np.ndarray,
                    ellipse_angle_rad: float, line_polygons: list[np.ndarray],
                    window_m: float, speed_in_kmh: float, speed_out_kmh: float,
                    edge_point_m: np.ndarray | None, edge_normal: np.ndarray | None,
                    trail_centres_m: np.ndarray | None = None,
                    trail_radii_m: np.ndarray | None = None) -> None:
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
        edge_point_m : ndarray, shape (2,), or None
            A point of the deciding line's outer edge, where the margin is measured to
            (court frame, m): the margin's dimension is drawn from the footprint to it.
        edge_normal : ndarray, shape (2,), or None
            That edge's normal, pointing into the court. None with ``edge_point_m``
            None: no edge is known, and none is drawn.
        trail_centres_m, trail_radii_m : ndarray, shape (S, 2) and (S,), optional
            The contact patches of a ball that skidded on the court, from its first touch
            to its lift-off: the footprint is drawn as their union (``xy`` is then the
            deciding patch's centre, ``footprint_radius_m`` its radius).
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
        edge = _edge(edge_point_m, edge_normal)
        trail = None
        if trail_centres_m is not None and trail_radii_m is not None:
            tc = np.asarray(trail_centres_m, dtype=float).reshape(-1, 2)
            tr = np.asarray(trail_radii_m, dtype=float).reshape(-1)
            if tc.shape[0] != tr.shape[0] or not (np.all(np.isfinite(tc))
                                                  and np.all(np.isfinite(tr))
                                                  and np.all(tr >= 0)):
                raise ValueError("the footprint trail needs as many finite centres as "
                                 "non-negative radii")
            trail = (tc, tr)
        self._data = dict(
            line=str(line), call=call, margin_mm=float(margin_mm), sigma_mm=float(sigma_mm),
            confidence=float(confidence), too_close=bool(too_close),
            v_in=float(speed_in_kmh), v_out=float(speed_out_kmh))
        self._ground = Ground(
            xy=p, r=float(footprint_radius_m), axes=axes, angle=float(ellipse_angle_rad),
            polys=tuple(polys), window=float(window_m), edge=edge,
            margin_mm=float(margin_mm), call=call, trail=trail)
        self.update()

    def clear(self, message: str) -> None:
        """Show no bounce, only ``message`` ("This track has no bounces", say).

        Parameters
        ----------
        message : str
        """
        self._data = self._ground = None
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
        def write(tmp: str) -> None:
            if not self.grab().save(tmp, "PNG"):
                raise OSError(f"could not write the close-up image to {path}")

        write_atomic(path, write)

    # -------------------------------------------------------------- painting
    def paintEvent(self, event) -> None:
        p = QPainter(self)
        p.setRenderHint(QPainter.RenderHint.Antialiasing)
        p.setRenderHint(QPainter.RenderHint.TextAntialiasing)
        p.fillRect(self.rect(), QColor(PALETTE.background))
        if self._data is None or self._ground is None:
            p.setPen(QColor(PALETTE.muted_text))
            p.setFont(pixel_font(18))
            p.drawText(QRectF(self.rect()), Qt.AlignmentFlag.AlignCenter
                       | Qt.TextFlag.TextWordWrap, self._message)
            p.end()
            return
        d = self._data
        s = max(0.6, min(self.width() / 600.0, self.height() / 450.0, 2.5))
        top = self._paint_header(p, d, s)
        if d["too_close"]:
            top = self._paint_warning(p, s, top)
        pad = 8 * s
        area = QRectF(pad, top + 4 * s, self.width() - 2 * pad,
                      self.height() - top - 4 * s - pad)
        if area.width() > 20 and area.height() > 20:
            paint_ground(p, self._ground, s, area)
        p.end()

    def _paint_header(self, p: QPainter, d: dict, s: float) -> float:
        """The call badge and its numbers; returns the header's bottom (px)."""
        h = 92 * s
        badge = QRectF(10 * s, 8 * s, 150 * s, h - 14 * s)
        p.setPen(Qt.PenStyle.NoPen)
        p.setBrush(call_colour(d["call"]))
        p.drawRoundedRect(badge, 10 * s, 10 * s)
        p.setPen(QColor("white"))
        p.setFont(pixel_font(52 * s, bold=True))
        p.drawText(badge, Qt.AlignmentFlag.AlignCenter, d["call"])
        x = badge.right() + 16 * s
        width = self.width() - x - 8 * s
        p.setPen(QColor(PALETTE.text))
        p.setFont(pixel_font(22 * s, bold=True))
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
            p.setFont(pixel_font(16 * s, bold=True))
            fm = QFontMetricsF(p.font())
            p.setPen(QColor("#101010"))
            p.drawText(QPointF(x, y + fm.ascent()), bold_part)
            p.setFont(pixel_font(14 * s))
            p.setPen(QColor("#505050"))
            p.drawText(QPointF(x + fm.horizontalAdvance(bold_part), y + fm.ascent()), rest)
            y += fm.height() * 0.98
        return h

    def _paint_warning(self, p: QPainter, s: float, top: float) -> float:
        """The amber "too close to call" band under the header; returns its bottom (px)."""
        band = QRectF(8 * s, top, self.width() - 16 * s, 38 * s)
        p.setPen(QPen(QColor("#8a5a00"), 1.5 * s))
        p.setBrush(QColor(WARNING_COLOUR))
        p.drawRoundedRect(band, 6 * s, 6 * s)
        p.setPen(QColor(PALETTE.text))
        p.setFont(pixel_font(20 * s, bold=True))
        p.drawText(band, Qt.AlignmentFlag.AlignCenter, TOO_CLOSE_TEXT)
        return band.bottom()


__all__ = ["CALLS", "TOO_CLOSE_TEXT", "BounceCloseupView"]
