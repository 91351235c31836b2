"""A value over the image, on its pixel grid, with a colour bar: :class:`HeatmapView`.

Two uses: the split-halves projection difference (a value per grid node, in pixels, with
the verdict as title and an optional limit contour) and a coverage map (how many views
saw each part of the image, or a covered / not covered mask), drawn with another colour
map. Image coordinates: u to the right, v downward, pixel (0, 0) the centre of the
top-left pixel.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QRectF, Qt
from PySide6.QtWidgets import QLabel, QVBoxLayout, QWidget

from .style import (
    PALETTE,
    TICK_FONT_PT,
    TITLE_FONT_PT,
    axis_label_style,
    font,
    label_style,
    style_plot_item,
)

VALUE_COLOUR_MAP = PALETTE.difference_map   # as the report's split-halves figure
COUNT_COLOUR_MAP = "viridis"
MASK_COLOURS = ((0.93, 0.93, 0.93), (0.16, 0.55, 0.45))  # not covered, covered
CONTOUR_COLOUR = "#ffffff"
LIMIT_COLOUR = PALETTE.limit


def _grid_rect(u: np.ndarray, v: np.ndarray) -> QRectF:
    """The rectangle the cells of grid nodes ``u`` x ``v`` cover (each node in its cell)."""
    du = (u[-1] - u[0]) / (len(u) - 1) if len(u) > 1 else 1.0
    dv = (v[-1] - v[0]) / (len(v) - 1) if len(v) > 1 else 1.0
    return QRectF(u[0] - du / 2, v[0] - dv / 2, du * len(u), dv * len(v))


def _check_grid(u: np.ndarray, v: np.ndarray, values: np.ndarray) -> None:
    if values.ndim != 2 or values.shape != (len(v), len(u)):
        raise ValueError(f"values have shape {values.shape}; expected (len(v), len(u)) = "
                         f"({len(v)}, {len(u)})")
    for name, axis in (("u", u), ("v", v)):
        if len(axis) > 1 and not np.all(np.diff(axis) > 0):
            raise ValueError(f"{name} must be increasing grid positions in pixels")


class HeatmapView(QWidget):
    """A 2D array shown over the image plane, with a labelled colour bar and a title.

    Parameters
    ----------
    parent : QWidget, optional
    """

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.title_label = QLabel(self)
        self.title_label.setWordWrap(True)
        self.title_label.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.title_label.setFont(font(TITLE_FONT_PT))
        self.title_label.setStyleSheet(label_style(PALETTE.text, "6px 8px 2px 8px"))
        self.graphics = pg.GraphicsLayoutWidget(self)
        self.graphics.setBackground("w")
        self.graphics.setAntialiasing(True)
        self.plot_item: pg.PlotItem = self.graphics.addPlot(row=0, col=0)
        self.plot_item.setMenuEnabled(False)
        self.plot_item.hideButtons()
        self.plot_item.invertY(True)  # image coordinates: v downward
        self.plot_item.setAspectLocked(True, ratio=1.0)
        style_plot_item(self.plot_item, x_label="u (px)", y_label="v (px)")
        self.plot_item.setTitle(None)
        self.image_item = pg.ImageItem(axisOrder="row-major")
        self.plot_item.addItem(self.image_item)
        self.colour_bar = pg.ColorBarItem(values=(0.0, 1.0), colorMap=VALUE_COLOUR_MAP,
                                          interactive=False, width=18, colorMapMenu=False,
                                          label="value")
        self.colour_bar.setImageItem(self.image_item, insert_in=self.plot_item)
        tick_font = font(TICK_FONT_PT)
        for side in ("left", "right", "top", "bottom"):
            axis = self.colour_bar.getAxis(side)
            axis.setPen(pg.mkPen(PALETTE.text))
            axis.setTextPen(pg.mkPen(PALETTE.text))
            axis.setTickFont(tick_font)
            axis.enableAutoSIPrefix(False)
        self._contour: pg.IsocurveItem | None = None
        self._limit_mark: pg.InfiniteLine | None = None
        self._contour_tag: pg.TextItem | None = None
        self._values = np.zeros((0, 0))
        self._mode = "values"
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(0)
        layout.addWidget(self.title_label)
        layout.addWidget(self.graphics, 1)

    # ------------------------------------------------------------------ data
    def set_data(self, u: Sequence[float], v: Sequence[float], values: np.ndarray,
                 title: str = "", units: str = "px", vmax: float | None = None, *,
                 label: str = "value", contour: float | None = None,
                 image_size: tuple[int, int] | None = None) -> None:
        """Show values given on a grid of image positions.

        Parameters
        ----------
        u : sequence of float, shape (gx,)
            Grid columns, pixels, increasing.
        v : sequence of float, shape (gy,)
            Grid rows, pixels, increasing (drawn downward).
        values : ndarray, shape (gy, gx)
            The value at each node; NaN cells are left blank.
        title : str
            Text above the plot (a verdict, say); wraps to the widget's width.
        units : str
            The values' units, for the colour bar's label.
        vmax : float, optional
            The top of the colour scale; the largest value by default.
        label : str
            What the values are, for the colour bar: ``"{label} ({units})"``.
        contour : float, optional
            Draw this level as a contour over the image and as a mark on the colour bar
            (the split-halves limit, for example).
        image_size : tuple of int, optional
            ``(width, height)``: show exactly the image, not the grid's cells.
        """
        u = np.asarray(u, dtype=float).ravel()
        v = np.asarray(v, dtype=float).ravel()
        values = np.asarray(values, dtype=float)
        _check_grid(u, v, values)
        finite = values[np.isfinite(values)]
        lo = min(0.0, float(finite.min())) if finite.size else 0.0
        hi = float(vmax) if vmax is not None else (float(finite.max()) if finite.size else 1.0)
        if contour is not None:
            hi = max(hi, 1.05 * float(contour))
        if not hi > lo:
            hi = lo + 1.0
        self._mode = "values"
        self._show(u, v, values, title, (lo, hi), VALUE_COLOUR_MAP,
                   f"{label} ({units})" if units else label, image_size)
        self._set_contour(values, contour, units)

    def set_mask(self, values: np.ndarray, title: str = "Coverage", *,
                 u: Sequence[float] | None = None, v: Sequence[float] | None = None,
                 label: str = "views seeing the area", units: str = "count",
                 image_size: tuple[int, int] | None = None) -> None:
        """Show a coverage map: a boolean mask or counts, with its own colour map.

        Parameters
        ----------
        values : ndarray, shape (gy, gx)
            Booleans (covered or not) or counts (how many views saw the cell).
        title : str
            Text above the plot.
        u, v : sequence of float, optional
            Grid columns and rows in pixels; by default one cell per pixel (0, 1, ...).
        label, units : str
            For the colour bar of counts; a boolean mask is labelled "covered".
        image_size : tuple of int, optional
            ``(width, height)``: show exactly the image, not the grid's cells.
        """
        raw = np.asarray(values)
        gy, gx = raw.shape if raw.ndim == 2 else (0, 0)
        u = np.arange(gx, dtype=float) if u is None else np.asarray(u, dtype=float).ravel()
        v = np.arange(gy, dtype=float) if v is None else np.asarray(v, dtype=float).ravel()
        data = raw.astype(float)
        _check_grid(u, v, data)
        self._mode = "mask"
        if raw.dtype == bool:
            no, yes = (tuple(int(255 * c) for c in rgb) for rgb in MASK_COLOURS)
            cmap = pg.ColorMap([0.0, 0.499, 0.501, 1.0], [no, no, yes, yes])  # two steps
            self._show(u, v, data, title, (0.0, 1.0), cmap, "covered", image_size)
            self.colour_bar.axis.setTicks([[(0.25, "no"), (0.75, "yes")], []])
        else:
            finite = data[np.isfinite(data)]
            hi = float(finite.max()) if finite.size and finite.max() > 0 else 1.0
            self._show(u, v, data, title, (0.0, hi), COUNT_COLOUR_MAP,
                       f"{label} ({units})" if units else label, image_size)
        self._set_contour(data, None)

    def levels(self) -> tuple[float, float]:
        """The colour scale's range ``(low, high)``, in the values' units."""
        lo, hi = self.colour_bar.levels()
        return float(lo), float(hi)

    def values(self) -> np.ndarray:
        """A copy of the array shown, shape (gy, gx)."""
        return self._values.copy()

    def mode(self) -> str:
        """``"values"`` after :meth:`set_data`, ``"mask"`` after :meth:`set_mask`."""
        return self._mode

    # -------------------------------------------------------------- internals
    def _show(self, u: np.ndarray, v: np.ndarray, values: np.ndarray, title: str,
              levels: tuple[float, float], cmap, bar_label: str,
              image_size: tuple[int, int] | None) -> None:
        self._values = values.copy()
        self.title_label.setText(title)
        self.title_label.setVisible(bool(title))
        self.colour_bar.setColorMap(cmap)
        self.colour_bar.axis.setTicks(None)
        self.image_item.setImage(values, autoLevels=False)
        self.image_item.setRect(_grid_rect(u, v))
        self.colour_bar.setLevels(levels)
        bar_axis = self.colour_bar.getAxis("left")
        bar_axis.setLabel(bar_label, **axis_label_style())
        bar_axis.resizeEvent()  # pyqtgraph centres a new label only when the axis resizes
        rect = _grid_rect(u, v)
        if image_size is not None:  # the image itself, cells beyond its border clipped
            w, h = image_size
            rect = QRectF(-0.5, -0.5, float(w), float(h))
        self.plot_item.setRange(rect=rect, padding=0.02)

    def _set_contour(self, values: np.ndarray, level: float | None, units: str = "") -> None:
        if self._contour is not None:
            self.plot_item.removeItem(self._contour)
            self._contour = None
        if self._limit_mark is not None:
            self.colour_bar.removeItem(self._limit_mark)
            self._limit_mark = None
        if self._contour_tag is not None:
            self.plot_item.removeItem(self._contour_tag)
            self._contour_tag = None
        if level is None:
            return
        # The isocurve lives in the image's own (row, column) cells: a child of the image.
        curve = pg.IsocurveItem(data=np.nan_to_num(values.T, nan=0.0), level=float(level),
                                pen=pg.mkPen(CONTOUR_COLOUR, width=1.5))
        curve.setParentItem(self.image_item)
        self._contour = curve
        curve.generatePath()
        if curve.path is not None and not curve.path.isEmpty():
            box = self.image_item.mapRectToParent(curve.mapRectToParent(curve.boundingRect()))
            tag = pg.TextItem(f"{level:g} {units}".strip(), color=CONTOUR_COLOUR,
                              anchor=(0.5, 1.0), fill=pg.mkBrush(0, 0, 0, 110))
            tag.setFont(font(TICK_FONT_PT))
            tag.setPos(box.center().x(), box.top())
            self.plot_item.addItem(tag, ignoreBounds=True)
            self._contour_tag = tag
        lo, hi = self.levels()
        # The colour bar draws its gradient over 0..256 whatever the levels.
        mark = pg.InfiniteLine(pos=256.0 * (level - lo) / (hi - lo), angle=0,
                               pen=pg.mkPen(LIMIT_COLOUR, width=2.5))
        self.colour_bar.addItem(mark)
        self._limit_mark = mark


__all__ = ["HeatmapView"]
