"""The court model drawn over a camera's image: the projected lines before and after the
refinement on the painted lines, and the edge points found, coloured by their residual.

:class:`CourtOverlay` draws on the layers of a
:class:`~.layered_image_view.LayeredImageView`; :class:`CourtOverlayLegend` is the key that
goes under the view. Both take plain data (polylines and points in distorted pixels,
residuals in pixels); what they show was projected and fitted by the caller.

The residual colour scale runs from green (0 px) through yellow to red (``scale_px`` and
beyond) in :data:`N_RESIDUAL_BINS` steps; the line table
(:mod:`.line_residuals`) colours each line's rms on the same scale.
"""

from __future__ import annotations

from collections.abc import Sequence
from types import MappingProxyType

import numpy as np
from PySide6.QtCore import QPointF, QRectF, QSize, Qt
from PySide6.QtGui import (
    QBrush,
    QColor,
    QFontMetricsF,
    QLinearGradient,
    QPainter,
    QPaintEvent,
    QPen,
)
from PySide6.QtWidgets import QSizePolicy, QWidget

from .layered_image_view import LayeredImageView, LayerStyle
from .style import PALETTE, TICK_FONT_PT, font

#: The court as the clicked (or found) pose projects it, before the refinement.
BEFORE_COLOUR = PALETTE.warning
#: The court as the pose refined on the painted lines projects it.
AFTER_COLOUR = "#00e5ff"
#: Green (no residual) to red (``scale_px`` or more).
RESIDUAL_COLOURS: tuple[str, ...] = ("#1a9850", "#91cf60", "#d9ef8b", "#fee08b", "#fc8d59",
                                     "#d73027")
#: The edge points are drawn in this many colours (one layer each).
N_RESIDUAL_BINS = 12
KINDS = ("before", "after")
_SWATCH_PX = MappingProxyType({"clicks": 18, "before": 32, "after": 32, "edges": 0})
_BAR_PX = 110
_EDGE_LAYER = "court edges {}"


def residual_bins(residual_px: np.ndarray, scale_px: float) -> np.ndarray:
    """The colour bin of each residual: 0 for 0 px up to ``N_RESIDUAL_BINS - 1`` for
    ``scale_px`` and beyond (absolute values; NaN goes to the last bin).

    Parameters
    ----------
    residual_px : ndarray, shape (M,)
    scale_px : float
        The residual shown in the last (red) colour, > 0.

    Returns
    -------
    ndarray of int, shape (M,)
    """
    if not scale_px > 0:
        raise ValueError(f"scale_px must be positive, got {scale_px}")
    r = np.abs(np.asarray(residual_px, dtype=float).reshape(-1)) / float(scale_px)
    r = np.where(np.isfinite(r), r, 1.0)
    return np.clip((r * N_RESIDUAL_BINS).astype(int), 0, N_RESIDUAL_BINS - 1)


def bin_colour(k: int) -> QColor:
    """The colour of residual bin ``k`` (interpolated along :data:`RESIDUAL_COLOURS`)."""
    f = (k + 0.5) / N_RESIDUAL_BINS * (len(RESIDUAL_COLOURS) - 1)
    i = min(int(f), len(RESIDUAL_COLOURS) - 2)
    a, b = QColor(RESIDUAL_COLOURS[i]), QColor(RESIDUAL_COLOURS[i + 1])
    w = f - i
    return QColor.fromRgbF((1 - w) * a.redF() + w * b.redF(),
                           (1 - w) * a.greenF() + w * b.greenF(),
                           (1 - w) * a.blueF() + w * b.blueF())


def residual_colour(residual_px: float, scale_px: float) -> QColor:
    """The colour of one residual on the scale of :func:`residual_bins`."""
    return bin_colour(int(residual_bins(np.array([residual_px]), scale_px)[0]))


def nice_scale_px(residual_px: np.ndarray) -> float:
    """A round colour scale for these residuals: their 95th percentile (of the absolute
    values) rounded up to 0.5, 1, 2 or 5 times a power of ten, at least 0.5 px."""
    r = np.abs(np.asarray(residual_px, dtype=float).reshape(-1))
    r = r[np.isfinite(r)]
    top = float(np.percentile(r, 95)) if len(r) else 1.0
    top = max(top, 0.5)
    power = 10.0 ** np.floor(np.log10(top))
    for step in (1.0, 2.0, 5.0, 10.0):
        if top <= step * power + 1e-12:
            return float(step * power)
    return float(10.0 * power)


class CourtOverlay:
    """The court model's lines and the edge residuals, on layers of ``view``.

    Parameters
    ----------
    view : LayeredImageView
        The image of the court; the overlay owns its layers ``"court before"``,
        ``"court after"`` and ``"court edges 0"`` ... (created in that order).
    """

    def __init__(self, view: LayeredImageView) -> None:
        self.view = view
        self.scale_px = 1.0
        self._edges = 0
        self._bin_counts = [0] * N_RESIDUAL_BINS
        for kind in KINDS:
            view.set_layer_visible(self.layer(kind), True)
        for k in range(N_RESIDUAL_BINS):
            view.set_layer_visible(_EDGE_LAYER.format(k), True)

    @staticmethod
    def layer(kind: str) -> str:
        """The layer name of ``kind`` ("before" or "after")."""
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
        return f"court {kind}"

    def set_court(self, kind: str, polylines: Sequence[np.ndarray] | None) -> None:
        """Draw the court's projected lines for ``kind``, or clear them with None.

        Parameters
        ----------
        kind : {"before", "after"}
            The starting pose (clicked or found), or the one refined on the lines.
        polylines : sequence of ndarray, shape (K, 2)
            Distorted pixels; NaN rows break a polyline (where it leaves the image or
            passes behind the camera).
        """
        colour = BEFORE_COLOUR if kind == "before" else AFTER_COLOUR
        style = LayerStyle(colour=colour, width=1.2 if kind == "after" else 1.5,
                           dashed=kind == "before")
        self.view.set_layer(self.layer(kind), polylines=list(polylines or ()), style=style)

    def has_court(self, kind: str) -> bool:
        return bool(self.view.layer_items(self.layer(kind)))

    def set_edges(self, uv: np.ndarray | None, residual_px: np.ndarray | None = None,
                  scale_px: float | None = None) -> None:
        """Draw the edge points the fit used, coloured by residual, or clear them.

        Parameters
        ----------
        uv : ndarray, shape (M, 2), or None
            The edge points found in the image, distorted pixels.
        residual_px : ndarray, shape (M,)
            Each point's distance to its projected model edge after the fit, pixels.
        scale_px : float, optional
            The residual drawn red; by default :func:`nice_scale_px` of the residuals.
        """
        if uv is None or len(uv) == 0:
            self._edges = 0
            self._bin_counts = [0] * N_RESIDUAL_BINS
            for k in range(N_RESIDUAL_BINS):
                self.view.clear_layer(_EDGE_LAYER.format(k))
            return
        points = np.asarray(uv, dtype=float).reshape(-1, 2)
        if residual_px is None or len(residual_px) != len(points):
            raise ValueError("residual_px must give one residual per edge point")
        self.scale_px = float(scale_px) if scale_px else nice_scale_px(residual_px)
        bins = residual_bins(residual_px, self.scale_px)
        self._bin_counts = [int(np.sum(bins == k)) for k in range(N_RESIDUAL_BINS)]
        for k in range(N_RESIDUAL_BINS):
            sel = points[bins == k]
            self.view.set_layer(_EDGE_LAYER.format(k), points=sel if len(sel) else None,
                                style=LayerStyle(colour=bin_colour(k).name(), width=1.6,
                                                 marker="+", size=1.6))
        self._edges = len(points)

    @property
    def edge_count(self) -> int:
        """How many edge points are drawn."""
        return self._edges

    def bin_counts(self) -> list[int]:
        """How many edge points are drawn in each colour bin, green to red."""
        return list(self._bin_counts)

    def set_visible(self, what: str, visible: bool) -> None:
        """Show or hide "before", "after" or "edges"."""
        if what == "edges":
            for k in range(N_RESIDUAL_BINS):
                self.view.set_layer_visible(_EDGE_LAYER.format(k), visible)
        else:
            self.view.set_layer_visible(self.layer(what), visible)

    def clear(self) -> None:
        for kind in KINDS:
            self.set_court(kind, None)
        self.set_edges(None)


class CourtOverlayLegend(QWidget):
    """The key of a :class:`CourtOverlay`: the clicks, the two line colours and the
    residual scale, wrapped onto as many rows as the width needs.

    Only what is drawn is listed: :meth:`set_entries` says which.
    """

    ROW_PX = 24

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.before = self.after = False
        self.scale_px: float | None = None
        self.clicks = False
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Fixed)
        self._fit_height()

    def set_entries(self, *, before: bool, after: bool, scale_px: float | None,
                    clicks: bool = False) -> None:
        """Which entries to show: the court before and after refinement, the edge
        residual bar up to ``scale_px`` (None: no edges drawn), and the clicks."""
        self.before, self.after, self.scale_px, self.clicks = before, after, scale_px, clicks
        self._fit_height()
        self.update()

    def _entries(self) -> list[tuple[str, str]]:
        out = []
        if self.clicks:
            out.append(("clicks", "click (its residual, px)"))
        if self.before:
            out.append(("before", "court from the clicks or the search"))
        if self.after:
            out.append(("after", "court refined on the lines"))
        if self.scale_px is not None:
            out.append(("edges", f"edge residual 0 to {self.scale_px:g} px"))
        return out

    def entries(self) -> list[str]:
        """The texts of the entries shown (for tests and tooltips)."""
        return [text for _, text in self._entries()]

    def _layout(self, width: int) -> list[tuple[str, str, float, int]]:
        """Each entry with its x and its row, wrapped to ``width``."""
        fm = QFontMetricsF(font(TICK_FONT_PT))
        placed, x, row = [], 6.0, 0
        for kind, text in self._entries():
            w = _SWATCH_PX[kind] + fm.horizontalAdvance(text) + 18
            if kind == "edges":
                w += _BAR_PX + 8
            if x > 6.0 and x + w > width:
                x, row = 6.0, row + 1
            placed.append((kind, text, x, row))
            x += w
        return placed

    def _fit_height(self) -> None:
        rows = 1 + max((r for *_, r in self._layout(max(self.width(), 200))), default=0)
        self.setFixedHeight(rows * self.ROW_PX + 8)

    def resizeEvent(self, event) -> None:
        super().resizeEvent(event)
        self._fit_height()

    def sizeHint(self) -> QSize:
        return QSize(640, self.height())

    def paintEvent(self, event: QPaintEvent) -> None:
        p = QPainter(self)
        p.setRenderHint(QPainter.RenderHint.Antialiasing)
        p.setFont(font(TICK_FONT_PT))
        fm = p.fontMetrics()
        placed = self._layout(self.width())
        if not placed:
            p.setPen(QColor(PALETTE.muted_text))
            p.drawText(QPointF(6, 4 + self.ROW_PX / 2 + fm.ascent() / 2 - 1),
                       "nothing drawn yet")
            p.end()
            return
        for kind, text, x, row in placed:
            cy = 4 + row * self.ROW_PX + self.ROW_PX / 2
            base = cy + fm.ascent() / 2 - 1
            if kind == "clicks":
                for colour, width in (("black", 3.5), ("#ffe600", 2.0)):
                    p.setPen(QPen(QColor(colour), width))
                    p.drawEllipse(QPointF(x + 6, cy), 5, 5)
            elif kind in ("before", "after"):
                p.setPen(QPen(QColor("#303030"), 5))
                p.drawLine(QPointF(x, cy), QPointF(x + 24, cy))
                style = Qt.PenStyle.DashLine if kind == "before" else Qt.PenStyle.SolidLine
                p.setPen(QPen(QColor(BEFORE_COLOUR if kind == "before" else AFTER_COLOUR),
                              2.5, style))
                p.drawLine(QPointF(x, cy), QPointF(x + 24, cy))
            x += _SWATCH_PX[kind]
            p.setPen(QColor(PALETTE.text))
            if kind != "edges":
                p.drawText(QPointF(x, base), text)
                continue
            label = "edge residual"
            p.drawText(QPointF(x, base), label)
            bar = QRectF(x + fm.horizontalAdvance(label) + 8, cy - 6, _BAR_PX, 12)
            grad = QLinearGradient(bar.topLeft(), bar.topRight())
            for k, c in enumerate(RESIDUAL_COLOURS):
                grad.setColorAt(k / (len(RESIDUAL_COLOURS) - 1), QColor(c))
            p.fillRect(bar, QBrush(grad))
            p.setPen(QPen(QColor(PALETTE.caption_text), 1))
            p.drawRect(bar)
            p.setPen(QColor(PALETTE.text))
            p.drawText(QPointF(bar.right() + 6, base), f"0 to {self.scale_px:g} px")
        p.end()


__all__ = ["AFTER_COLOUR", "BEFORE_COLOUR", "N_RESIDUAL_BINS", "RESIDUAL_COLOURS",
           "CourtOverlay", "CourtOverlayLegend", "bin_colour", "nice_scale_px",
           "residual_bins", "residual_colour"]
