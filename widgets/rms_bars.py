"""The RMS reprojection error of each view as bars, with a threshold the user drags.

:class:`ViewRmsBars` draws one bar per view and method (one or two methods side by side),
marks the views a method did not use, and carries a horizontal threshold line: bars above
it are drawn in a warning colour. Dragging the line emits
:attr:`ViewRmsBars.thresholdChanged`; clicking a view's bars emits
:attr:`ViewRmsBars.viewClicked`. Which views to reject is the caller's decision.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, Qt, Signal
from PySide6.QtWidgets import QVBoxLayout, QWidget

from .style import (
    PALETTE,
    TICK_FONT_PT,
    axis_label_style,
    font,
    set_plot_title,
    style_plot_item,
)
from .view_labels import short_view_labels

# The methods' colours and their warning shades, as in the HTML report's figures.
METHOD_COLOURS = PALETTE.methods
WARNING_COLOURS = PALETTE.methods_flagged
OTHER_COLOURS = (("#8fbc8f", "#e9967a"), ("#2e6b30", "#b22222"))
THRESHOLD_COLOUR = "#d97800"
NOT_USED_COLOUR = "#555555"
GROUP_WIDTH = 0.8


class ViewRmsBars(QWidget):
    """Per-view RMS reprojection error (px) of one or two methods, with a threshold.

    Parameters
    ----------
    threshold : float
        The threshold's first position, in pixels.
    parent : QWidget, optional

    Signals
    -------
    thresholdChanged(float)
        The threshold moved (dragged, or :meth:`set_threshold`), in pixels.
    viewClicked(int)
        A view's bars (its column) were clicked; the view's index.
    """

    thresholdChanged = Signal(float)
    viewClicked = Signal(int)

    def __init__(self, threshold: float = 1.0, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.graphics = pg.PlotWidget(self, background="w")
        self.graphics.setAntialiasing(True)
        self.plot_item: pg.PlotItem = self.graphics.getPlotItem()
        self.plot_item.setMenuEnabled(False)
        self.plot_item.hideButtons()
        self.plot_item.setMouseEnabled(x=False, y=False)
        self.plot_item.showGrid(x=False, y=True, alpha=0.15)
        self.plot_item.setContentsMargins(4, 4, 10, 8)
        style_plot_item(self.plot_item, title="Reprojection error of each view",
                        x_label="view", y_label="RMS reprojection error (px)")
        self._legend = self.plot_item.addLegend(offset=(-8, 8), labelTextColor=PALETTE.text,
                                                labelTextSize=f"{TICK_FONT_PT}pt",
                                                brush=pg.mkBrush(255, 255, 255, 220),
                                                pen=pg.mkPen("#c8c8c8"))
        self._threshold = float(threshold)
        self._line = pg.InfiniteLine(
            pos=self._threshold, angle=0, movable=True, bounds=(0.0, None),
            pen=pg.mkPen(THRESHOLD_COLOUR, width=2, style=Qt.PenStyle.DashLine),
            hoverPen=pg.mkPen(THRESHOLD_COLOUR, width=4),
            label="threshold {value:.2f} px", labelOpts={
                "position": 0.02, "anchors": [(0, 1), (0, 1)], "color": THRESHOLD_COLOUR,
                "fill": pg.mkBrush(255, 255, 255, 200), "movable": True})
        self._line.label.setFont(font(TICK_FONT_PT))
        self._line.setZValue(10)
        self._line.sigPositionChanged.connect(self._on_line_moved)
        self._names: list[str] = []
        self._series: dict[str, list[float | None]] = {}
        self._bars: dict[str, pg.BarGraphItem] = {}
        self._positions: dict[str, np.ndarray] = {}
        self.graphics.scene().sigMouseClicked.connect(self._on_scene_clicked)
        self.graphics.scene().sigMouseMoved.connect(self._on_scene_hovered)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.graphics)
        self._rebuild()

    # ------------------------------------------------------------------ data
    def set_data(self, view_names: Sequence[str],
                 series: Mapping[str, Sequence[float | None]], *,
                 title: str = "Reprojection error of each view") -> None:
        """Show the views' RMS errors.

        Parameters
        ----------
        view_names : sequence of str
            One name per view; tick labels drop what all names share.
        series : mapping of str to sequence of (float or None)
            ``{method: [rms_px per view]}``, one or two methods drawn side by side in
            mapping order; None marks a view the method did not use.
        title : str
            The plot's title.
        """
        names = [str(n) for n in view_names]
        if not 1 <= len(series) <= 2:
            raise ValueError(f"give one or two methods to compare, got {len(series)}")
        clean: dict[str, list[float | None]] = {}
        for method, values in series.items():
            values = list(values)
            if len(values) != len(names):
                raise ValueError(f"method {method!r} has {len(values)} values for "
                                 f"{len(names)} views: give one per view (None if unused)")
            clean[str(method)] = [None if v is None or not np.isfinite(v) else float(v)
                                  for v in values]
        self._names = names
        self._series = clean
        set_plot_title(self.plot_item, title)
        self._rebuild()

    def threshold(self) -> float:
        """The threshold's position (px)."""
        return self._threshold

    def set_threshold(self, value: float) -> None:
        """Move the threshold line; bars recolour and :attr:`thresholdChanged` fires.

        Parameters
        ----------
        value : float
            The new threshold in pixels, at least 0.
        """
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"threshold must be a number of pixels >= 0, got {value!r}")
        self._line.setValue(float(value))  # -> _on_line_moved
        self._update_range()  # (not while dragging: the axis would run from the mouse)

    def views_above(self, threshold: float | None = None, method: str | None = None
                    ) -> list[int]:
        """The views whose RMS error is above a threshold.

        Parameters
        ----------
        threshold : float, optional
            In pixels; the line's position by default.
        method : str, optional
            Only this method's values; by default a view counts if any method's value is
            above. Views a method did not use never count for it.

        Returns
        -------
        list of int
            View indices, ascending.
        """
        limit = self._threshold if threshold is None else float(threshold)
        if method is not None and method not in self._series:
            raise KeyError(f"no method {method!r} shown; methods: {sorted(self._series)}")
        methods = [method] if method is not None else list(self._series)
        return [k for k in range(len(self._names))
                if any(self._series[m][k] is not None and self._series[m][k] > limit
                       for m in methods)]

    def bar_centre(self, view_index: int, method: str | None = None) -> QPointF:
        """Where a view's bar is drawn, in coordinates of :attr:`graphics`'s viewport.

        Parameters
        ----------
        view_index : int
        method : str, optional
            The first method by default.

        Returns
        -------
        QPointF
            The middle of the bar (of the column, for a view the method did not use).
        """
        method = next(iter(self._series)) if method is None else method
        value = self._series[method][view_index] or 0.0
        x = float(self._positions[method][view_index])
        scene = self.plot_item.getViewBox().mapViewToScene(QPointF(x, value / 2))
        return QPointF(self.graphics.mapFromScene(scene))

    # -------------------------------------------------------------- internals
    def _colours(self, k: int, method: str) -> tuple[str, str]:
        if method in METHOD_COLOURS:
            return METHOD_COLOURS[method], WARNING_COLOURS[method]
        return OTHER_COLOURS[k % len(OTHER_COLOURS)]

    def _rebuild(self) -> None:
        self.plot_item.clear()
        self._legend.clear()
        self._bars = {}
        self._positions = {}
        n = len(self._names)
        x = np.arange(n, dtype=float)
        width = GROUP_WIDTH / max(len(self._series), 1)
        unused_x: list[float] = []
        for k, (method, values) in enumerate(self._series.items()):
            pos = x - GROUP_WIDTH / 2 + width * (k + 0.5)
            self._positions[method] = pos
            heights = np.array([0.0 if v is None else v for v in values])
            normal, _ = self._colours(k, method)
            bars = pg.BarGraphItem(x=pos, height=heights, width=0.92 * width,
                                   pen=pg.mkPen("w", width=0.5), brush=normal, name=method)
            self.plot_item.addItem(bars)
            self._bars[method] = bars
            unused_x += [float(p) for p, v in zip(pos, values, strict=True) if v is None]
        for k, method in enumerate(self._series):  # warning swatches after the methods
            warn = self._colours(k, method)[1]
            swatch = pg.BarGraphItem(x=[0], height=[0], width=1, brush=warn,
                                     pen=pg.mkPen("w", width=0.5))
            self._legend.addItem(swatch, f"{method}, above threshold")
        if unused_x:
            self.plot_item.addItem(pg.ScatterPlotItem(
                x=unused_x, y=np.zeros(len(unused_x)), symbol="x", size=11,
                pen=pg.mkPen(NOT_USED_COLOUR, width=1), brush=NOT_USED_COLOUR,
                name="view not used"))
        self.plot_item.addItem(self._line)
        labels, pattern = short_view_labels(self._names)
        self.plot_item.getAxis("bottom").setTicks([list(enumerate(labels)), []])
        self.plot_item.setLabel("bottom", f"view ({pattern})" if pattern else "view",
                                **axis_label_style())
        self.plot_item.getAxis("bottom").resizeEvent()  # re-centre the new label
        self._legend.setColumnCount(2 if len(self._series) == 2 else 1)
        self._recolour()
        self._update_range()

    def _update_range(self) -> None:
        values = [v for vs in self._series.values() for v in vs if v is not None]
        top = max([*values, self._threshold, 0.1])
        # Headroom for the legend above the bars; a little below 0 for the "not used" marks.
        self.plot_item.setRange(xRange=(-0.6, max(len(self._names), 1) - 0.4),
                                yRange=(-0.03 * top, 1.35 * top), padding=0.0)

    def _recolour(self) -> None:
        for k, (method, bars) in enumerate(self._bars.items()):
            normal, warn = self._colours(k, method)
            brushes = [pg.mkBrush(warn if v is not None and v > self._threshold else normal)
                       for v in self._series[method]]
            bars.setOpts(brushes=brushes)

    def _on_line_moved(self, line: pg.InfiniteLine) -> None:
        value = float(line.value())
        if value == self._threshold:
            return
        self._threshold = value
        self._recolour()
        self.thresholdChanged.emit(value)

    def _view_at(self, scene_pos: QPointF) -> int | None:
        vb = self.plot_item.getViewBox()
        if not vb.sceneBoundingRect().contains(scene_pos) or self._line.mouseHovering:
            return None
        x = vb.mapSceneToView(scene_pos).x()
        k = round(x)
        if 0 <= k < len(self._names) and abs(x - k) <= GROUP_WIDTH / 2:
            return k
        return None

    def _on_scene_clicked(self, ev) -> None:
        if ev.button() != Qt.MouseButton.LeftButton or ev.isAccepted():
            return
        k = self._view_at(ev.scenePos())
        if k is not None:
            self.viewClicked.emit(k)

    def _on_scene_hovered(self, scene_pos: QPointF) -> None:
        k = self._view_at(scene_pos)
        if k is None:
            self.plot_item.getViewBox().setToolTip("")
            return
        lines = [self._names[k]]
        for method, values in self._series.items():
            v = values[k]
            lines.append(f"{method}: " + ("not used" if v is None else f"{v:.3f} px"))
        # Qt shows it when the mouse rests, as for the scatter's points.
        self.plot_item.getViewBox().setToolTip("\n".join(lines))


__all__ = ["ViewRmsBars"]
