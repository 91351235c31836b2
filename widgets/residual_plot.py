"""The reprojection-error scatter of the seed paper's Figs. 4 and 5, as a Qt view.

:class:`ResidualScatter` plots residual x against residual y (pixels), one colour per view,
on equal axes with a crosshair at zero. It takes the residuals ``core`` computed and emits
:attr:`ResidualScatter.pointClicked` with the view and corner under the mouse. A view has
the colour of :func:`~.style.view_colour` and the label of
:func:`~.view_labels.short_view_labels`, as in every other widget and in the report.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, Qt, Signal
from PySide6.QtWidgets import QVBoxLayout, QWidget

from .style import (
    LABEL_FONT_PT,
    PALETTE,
    TICK_FONT_PT,
    set_plot_title,
    style_plot_item,
    view_colour,
)
from .view_labels import short_view_labels

CROSSHAIR_COLOUR = "#9a9a9a"
SELECTION_COLOUR = "#000000"


def _finite_rows(r: np.ndarray) -> np.ndarray:
    """Indices of the rows of an (N, 2) array whose two values are finite."""
    return np.flatnonzero(np.all(np.isfinite(r), axis=1))


class ResidualScatter(QWidget):
    """Residual x against residual y of every corner, coloured by view.

    Rows of NaN (corners left out of the solve) are not drawn, and the other corners keep
    their row index, so :attr:`pointClicked` names the corner as the caller numbered it.

    Parameters
    ----------
    parent : QWidget, optional

    Signals
    -------
    pointClicked(int, int)
        The view index and the corner index of the point clicked (the nearest one when
        points overlap).
    """

    pointClicked = Signal(int, int)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.graphics = pg.GraphicsLayoutWidget(self)
        self.graphics.setBackground("w")
        self.graphics.setAntialiasing(True)
        self.graphics.ci.setContentsMargins(6, 6, 6, 6)
        self.plot_item: pg.PlotItem = self.graphics.addPlot(row=0, col=0)
        self.plot_item.setAspectLocked(True, ratio=1.0)
        self.plot_item.setMenuEnabled(False)
        self.plot_item.hideButtons()
        self.plot_item.showGrid(x=True, y=True, alpha=0.12)
        style_plot_item(self.plot_item, title="Reprojection error",
                        x_label="residual x (px)", y_label="residual y (px)")
        # The colour key hangs off the plot's top-right corner, over a spacer column that
        # keeps its room (a legend inside a layout cell is resized badly by pyqtgraph).
        self._key_room = pg.GraphicsWidget()
        self.graphics.addItem(self._key_room, row=0, col=1)
        self._legend_title = pg.LabelItem("view", color=PALETTE.text,
                                          size=f"{LABEL_FONT_PT}pt", justify="left")
        self._legend_title.setParentItem(self.plot_item)
        self._legend_title.anchor(itemPos=(0, 0), parentPos=(1, 0), offset=(14, 6))
        self._legend = pg.LegendItem(labelTextColor=PALETTE.text,
                                     labelTextSize=f"{TICK_FONT_PT}pt",
                                     verSpacing=-6, horSpacing=8, offset=None)
        self._legend.setParentItem(self.plot_item)
        self._legend.anchor(itemPos=(0, 0), parentPos=(1, 0), offset=(10, 34))
        self.graphics.ci.layout.setColumnStretchFactor(0, 1)
        crosshair = pg.mkPen(CROSSHAIR_COLOUR, width=1, style=pg.QtCore.Qt.PenStyle.DashLine)
        self._crosshair = (pg.InfiniteLine(pos=0.0, angle=90, pen=crosshair),
                           pg.InfiniteLine(pos=0.0, angle=0, pen=crosshair))
        self._selection = pg.ScatterPlotItem(symbol="o", size=16, pen=pg.mkPen(
            SELECTION_COLOUR, width=1.5), brush=None, pxMode=True)
        self._items: list[pg.ScatterPlotItem] = []
        self._names: list[str] = []
        self._residuals: list[np.ndarray] = []
        self._limit: float | None = None
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.graphics)
        self._rebuild()

    # ------------------------------------------------------------------ data
    def set_data(self, residuals: Sequence[np.ndarray], view_names: Sequence[str],
                 title: str = "Reprojection error") -> None:
        """Show the residuals of a calibration.

        Parameters
        ----------
        residuals : sequence of ndarray, shape (N_i, 2)
            Detected minus projected corner, in pixels, one array per view; rows of NaN are
            corners that were left out.
        view_names : sequence of str
            One name per view, for the legend and the tool tips.
        title : str
            The plot's title (the method, the camera).
        """
        if len(residuals) != len(view_names):
            raise ValueError(f"{len(residuals)} residual arrays for {len(view_names)} view "
                             "names: give one name per view")
        arrays = []
        for k, r in enumerate(residuals):
            a = np.asarray(r, dtype=float).reshape(-1, 2) if np.size(r) else np.zeros((0, 2))
            if a.ndim != 2 or a.shape[1] != 2:
                raise ValueError(f"residuals of view {k} have shape {np.shape(r)}, "
                                 "expected (N, 2)")
            arrays.append(a)
        self._residuals = arrays
        self._names = [str(n) for n in view_names]
        set_plot_title(self.plot_item, title)
        self._rebuild()

    def set_limits(self, r: float | None) -> None:
        """Show ``[-r, r]`` on both axes, so that two plots share their scale.

        Parameters
        ----------
        r : float or None
            Half-width of the axes in pixels; None returns to fitting the data.
        """
        if r is not None and not (np.isfinite(r) and r > 0):
            raise ValueError(f"axis limit must be a positive number of pixels, got {r!r}")
        self._limit = None if r is None else float(r)
        self._apply_range()

    def data_extent(self) -> float:
        """The largest absolute residual shown (px), 0 without data.

        Returns
        -------
        float
            Give the larger of two plots' extents (times a margin) to both
            :meth:`set_limits` to compare them on one scale.
        """
        finite = [r[_finite_rows(r)] for r in self._residuals]
        finite = [f for f in finite if len(f)]
        return float(max(np.abs(f).max() for f in finite)) if finite else 0.0

    def point_count(self) -> int:
        """The number of points drawn (corners with finite residuals)."""
        return sum(len(item.data) for item in self._items)

    def view_names(self) -> list[str]:
        """The names of the views shown, in order."""
        return list(self._names)

    def select_point(self, view_index: int, corner_index: int) -> None:
        """Ring one point (a corner picked elsewhere, or the one clicked).

        Parameters
        ----------
        view_index, corner_index : int
            The corner; an index out of range, or a corner left out, clears the ring.
        """
        self._selection.setData([], [])
        if 0 <= view_index < len(self._residuals):
            r = self._residuals[view_index]
            if 0 <= corner_index < len(r) and np.all(np.isfinite(r[corner_index])):
                self._selection.setData([r[corner_index, 0]], [r[corner_index, 1]])

    def map_to_widget(self, x: float, y: float) -> QPointF:
        """Where residual ``(x, y)`` px is drawn, in coordinates of :attr:`graphics`.

        Parameters
        ----------
        x, y : float
            A residual in pixels.

        Returns
        -------
        QPointF
            A position in the graphics view's viewport (for tests and tool tips).
        """
        scene = self.plot_item.getViewBox().mapViewToScene(QPointF(x, y))
        return QPointF(self.graphics.mapFromScene(scene))

    # -------------------------------------------------------------- internals
    def _rebuild(self) -> None:
        for item in self._items:
            self.plot_item.removeItem(item)
            item.sigClicked.disconnect(self._on_clicked)
        self._items = []
        self._legend.clear()
        self.plot_item.clear()
        for line in self._crosshair:
            self.plot_item.addItem(line, ignoreBounds=True)
        # LegendItem re-lays itself out after every entry (quadratic in the views); lay it
        # out once, after the last entry.
        self._legend.updateSize = lambda: None
        labels, pattern = short_view_labels(self._names)
        self._legend_title.setText(f"view ({pattern})" if pattern else "view",
                                   color=PALETTE.text, size=f"{LABEL_FONT_PT}pt")
        for k, (name, label, r) in enumerate(zip(self._names, labels, self._residuals,
                                                 strict=True)):
            rows = _finite_rows(r)
            colour = view_colour(k)
            item = pg.ScatterPlotItem(
                x=r[rows, 0], y=r[rows, 1], data=rows, symbol="+", size=9, pxMode=True,
                pen=pg.mkPen(colour.darker(115), width=0.8), brush=pg.mkBrush(colour),
                hoverable=True, tip=self._tip(name), hoverSize=13, antialias=True,
                name=label)
            item.sigClicked.connect(self._on_clicked)
            item.setProperty("view_index", k)
            self.plot_item.addItem(item)
            self._legend.addItem(item, label)
            self._items.append(item)
        del self._legend.updateSize  # back to the class's method
        self._legend.setColumnCount(1 if len(self._names) <= 14 else 2)
        self._legend.updateSize()
        # LegendItem sizes itself from its entries' current heights, which may be stale
        # when it is refilled on screen: take its layout's own preferred size instead.
        self._legend.layout.invalidate()
        self._legend.resize(self._legend.layout.effectiveSizeHint(Qt.SizeHint.PreferredSize))
        title_width = self._legend_title.item.boundingRect().width()
        room = max(self._legend.width() + 10, title_width + 14) + 8
        self._key_room.setFixedWidth(room)
        self._selection.setData([], [])
        self.plot_item.addItem(self._selection, ignoreBounds=True)
        self._apply_range()

    @staticmethod
    def _tip(name: str):
        def tip(x: float, y: float, data: int) -> str:
            return (f"view {name}\ncorner {int(data)}\n"
                    f"residual ({x:+.3f}, {y:+.3f}) px, |r| = {np.hypot(x, y):.3f} px")
        return tip

    def _apply_range(self) -> None:
        r = self._limit
        if r is None:
            extent = self.data_extent()
            r = 1.08 * extent if extent > 0 else 1.0
        self.plot_item.setRange(xRange=(-r, r), yRange=(-r, r), padding=0.0)

    def _on_clicked(self, item: pg.ScatterPlotItem, points, ev) -> None:
        if not len(points):
            return
        view_index = int(item.property("view_index"))
        vb = self.plot_item.getViewBox()
        click = vb.mapSceneToView(ev.scenePos())
        # In pixels of the screen, not of the residual: the nearest point as the user sees it.
        px, py = vb.viewPixelSize()
        best = min(points, key=lambda p: ((p.pos().x() - click.x()) / px) ** 2
                   + ((p.pos().y() - click.y()) / py) ** 2)
        corner_index = int(best.data())
        self.select_point(view_index, corner_index)
        self.pointClicked.emit(view_index, corner_index)


__all__ = ["ResidualScatter"]
