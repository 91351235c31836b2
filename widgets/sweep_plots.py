"""The comparison plots of a beacon sweep: the paper's Figs. 6-8, done properly.

- :class:`StatsVsParameterPlot`: a statistic (the average localization error, or the
  coverage) against the swept parameter, one series per algorithm: the mean over the
  trials with error bars of one standard deviation, thin capped whiskers from the minimum
  to the maximum, and every trial's value behind, faint and jittered sideways so that
  the trials do not hide each other. Series are dodged a little apart so that their bars
  do not overlap.
- :class:`CdfPlot`: the empirical CDF of the per-node errors of one or more runs.

They take plain arrays (the statistics are ``core``'s) and update in place, so a sweep
can stream into them trial by trial. A sweep that stopped early is marked with
:meth:`StatsVsParameterPlot.set_partial`. Every plot exports itself as PNG and SVG
(pyqtgraph's exporters) and its data as CSV; files are written atomically (a temporary
file beside the target, then ``os.replace``).
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pyqtgraph as pg
import pyqtgraph.exporters
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QVBoxLayout, QWidget

from .atomic_file import write_atomic
from .style import PALETTE, TICK_FONT_PT, axis_label_style, set_plot_title, style_plot_item

SERIES_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b",
                  "#17becf")
SERIES_SYMBOLS = ("o", "s", "t", "d", "t1", "p", "h")
PARTIAL_COLOUR = "#b00000"
EXPORT_SCALE = 2  # PNG exports at twice the on-screen size (print resolution)


def series_colour(index: int) -> str:
    """The colour of series ``index`` (the same in every plot)."""
    return SERIES_COLOURS[index % len(SERIES_COLOURS)]


class _ExportablePlot(QWidget):
    """One styled plot in a layout, with a caption under it, that exports itself."""

    def __init__(self, parent: QWidget | None, *, title: str, x_label: str,
                 y_label: str) -> None:
        super().__init__(parent)
        self.graphics = pg.GraphicsLayoutWidget(self)
        self.graphics.setBackground("w")
        self.graphics.setAntialiasing(True)
        self.graphics.ci.setContentsMargins(8, 8, 8, 8)
        self.plot_item: pg.PlotItem = self.graphics.addPlot(row=0, col=0)
        self.plot_item.setMenuEnabled(False)
        self.plot_item.showGrid(x=True, y=True, alpha=0.15)
        self._title, self._x_label, self._y_label = title, x_label, y_label
        style_plot_item(self.plot_item, title=title, x_label=x_label, y_label=y_label)
        self.legend = self.plot_item.addLegend(offset=(-10, 10), labelTextColor=PALETTE.text,
                                               labelTextSize=f"{TICK_FONT_PT}pt",
                                               brush=pg.mkBrush(255, 255, 255, 220),
                                               pen=pg.mkPen("#b0b0b0"))
        self.caption = pg.LabelItem("", color=PALETTE.caption_text, size=f"{TICK_FONT_PT}pt",
                                    justify="left")
        self.graphics.addItem(self.caption, row=1, col=0)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.graphics)
        self._partial: str | None = None

    @property
    def title(self) -> str:
        """The title shown (with the PARTIAL mark when there is one)."""
        return self._title if self._partial is None else f"PARTIAL: {self._partial}"

    def set_partial(self, note: str | None) -> None:
        """Mark the plot as partial (a sweep stopped early), or clear the mark (None).

        Parameters
        ----------
        note : str or None
            What is partial, e.g. ``"340 of 1,000 trials (cancelled)"``.
        """
        self._partial = note
        self._retitle()

    @property
    def partial(self) -> str | None:
        return self._partial

    def set_title(self, title: str) -> None:
        self._title = title
        self._retitle()

    def _retitle(self) -> None:
        if self._partial is None:
            set_plot_title(self.plot_item, self._title)
        else:
            set_plot_title(self.plot_item, f"{self._title}<br><span style='color:"
                           f"{PARTIAL_COLOUR}; font-weight:bold'>PARTIAL: {self._partial}"
                           "</span>")

    # ------------------------------------------------------------------ export
    def export_png(self, path: str | os.PathLike) -> Path:
        """The plot as a PNG at :data:`EXPORT_SCALE` times its size on screen."""
        exporter = pg.exporters.ImageExporter(self.graphics.scene())
        exporter.parameters()["width"] = int(max(self.graphics.width(), 400) * EXPORT_SCALE)
        exporter.parameters()["antialias"] = True
        return write_atomic(path, lambda p: exporter.export(fileName=p))

    def export_svg(self, path: str | os.PathLike) -> Path:
        """The plot as SVG (vector; for a paper)."""
        def write(p: str) -> None:
            try:
                pg.exporters.SVGExporter(self.graphics.scene()).export(fileName=p)
            except ValueError:
                # pyqtgraph 0.14's SVG exporter cannot parse some error-bar paths; render
                # the scene through Qt's own SVG generator instead (still vector).
                self._render_svg(p)

        return write_atomic(path, write)

    def _render_svg(self, path: str) -> None:
        from PySide6.QtCore import QRectF, QSize
        from PySide6.QtGui import QPainter
        from PySide6.QtSvg import QSvgGenerator

        scene = self.graphics.scene()
        rect = self.graphics.ci.sceneBoundingRect()
        gen = QSvgGenerator()
        gen.setFileName(path)
        gen.setSize(QSize(int(rect.width()), int(rect.height())))
        gen.setViewBox(QRectF(0, 0, rect.width(), rect.height()))
        gen.setTitle(self.title)
        painter = QPainter(gen)
        painter.fillRect(QRectF(0, 0, rect.width(), rect.height()), pg.mkColor("w"))
        scene.render(painter, QRectF(0, 0, rect.width(), rect.height()), rect)
        painter.end()

    def export_csv(self, path: str | os.PathLike) -> Path:
        """The plotted data as CSV (each plot's own ``csv_text()``)."""
        text = self.csv_text()  # type: ignore[attr-defined]

        def write(p: str) -> None:
            with open(p, "w", encoding="utf-8", newline="") as f:
                f.write(text)

        return write_atomic(path, write)


class StatsVsParameterPlot(_ExportablePlot):
    """A statistic against the swept parameter: mean, ±1 std, min-max, and each trial.

    Parameters
    ----------
    parent : QWidget, optional
    title, y_label : str
        The y label carries the unit, e.g. ``"average error (fraction of R)"``.
    y_percent : bool
        Values are fractions shown as percentages (coverage).
    """

    def __init__(self, parent: QWidget | None = None, *, title: str, y_label: str,
                 y_percent: bool = False) -> None:
        super().__init__(parent, title=title, x_label="", y_label=y_label)
        self._scale = 100.0 if y_percent else 1.0
        self._series: list[str] = []
        self._labels: dict[str, str] = {}
        self._values = np.zeros(0)
        self._stats: dict[str, dict[str, np.ndarray]] = {}
        self._points: dict[str, list[np.ndarray]] = {}
        self._items: dict[str, dict[str, pg.GraphicsObject]] = {}
        self.caption.setText("marker and line: mean over trials &nbsp; thick bar: &plusmn;1 "
                             "std &nbsp; thin capped whisker: min to max &nbsp; faint dots: "
                             "each trial (jittered sideways)")

    # ------------------------------------------------------------------ data
    def reset(self, series: Sequence[str], values: Sequence[float], x_label: str, *,
              labels: Sequence[str] | None = None, title: str | None = None) -> None:
        """Start a new sweep: its series (algorithms), parameter values and x label.

        Parameters
        ----------
        series : sequence of str
            Series keys, in legend order.
        values : sequence of float
            The swept parameter's values (the x positions).
        x_label : str
            With the unit, e.g. ``"radio range R (m)"``.
        labels : sequence of str, optional
            Legend names (default: the keys).
        title : str, optional
        """
        self.plot_item.clear()
        self.legend.clear()
        self._series = [str(s) for s in series]
        self._labels = dict(zip(self._series, labels or self._series, strict=True))
        self._values = np.asarray(values, dtype=float)
        self._stats, self._points, self._items = {}, {}, {}
        self._partial = None
        if title is not None:
            self._title = title
        self._retitle()
        self.plot_item.setLabel("bottom", x_label, **axis_label_style())
        self._x_label = x_label
        self.plot_item.getAxis("bottom").setTicks(
            [[(float(v), f"{v:g}") for v in self._values]])
        n = len(self._values)
        nan = np.full(n, np.nan)
        for k, s in enumerate(self._series):
            colour = pg.mkColor(series_colour(k))
            faint = pg.mkColor(series_colour(k))
            faint.setAlpha(95)
            items = {
                "trials": pg.ScatterPlotItem(size=6, pen=None, brush=pg.mkBrush(faint)),
                "range": pg.ErrorBarItem(x=nan, y=nan, top=nan, bottom=nan,
                                         pen=pg.mkPen(colour, width=1), beam=0.0),
                "std": pg.ErrorBarItem(x=nan, y=nan, top=nan, bottom=nan,
                                       pen=pg.mkPen(colour, width=2.5), beam=0.0),
                "mean": pg.PlotDataItem(pen=pg.mkPen(colour, width=2),
                                        symbol=SERIES_SYMBOLS[k % len(SERIES_SYMBOLS)],
                                        symbolSize=9, symbolBrush=colour,
                                        symbolPen=pg.mkPen("w", width=1),
                                        name=self._labels[s]),
            }
            for z, item in enumerate(items.values()):
                item.setZValue(z)
                self.plot_item.addItem(item)
            self._items[s] = items
            self._stats[s] = {k2: nan.copy() for k2 in ("mean", "std", "min", "max")}
            self._stats[s]["n"] = np.zeros(n, dtype=np.int64)
            self._points[s] = []
        if n:
            span = float(np.ptp(self._values)) or max(abs(float(self._values[0])), 1.0)
            pad = 0.08 * span + self._spacing()
            self.plot_item.setXRange(float(self._values.min()) - pad,
                                     float(self._values.max()) + pad, padding=0)
        self.plot_item.enableAutoRange(axis="y")

    def _spacing(self) -> float:
        v = np.unique(self._values)
        if v.size > 1:
            return float(np.min(np.diff(v)))
        return max(abs(float(v[0])) * 0.2, 1.0) if v.size else 1.0

    def _dodge(self, k: int) -> float:
        m = len(self._series)
        return (k - (m - 1) / 2) * 0.12 * self._spacing() if m > 1 else 0.0

    def set_stats(self, series: str, mean: Sequence[float], std: Sequence[float],
                  lo: Sequence[float], hi: Sequence[float], n: Sequence[int]) -> None:
        """The statistics of one series at every parameter value (NaN: none yet).

        Parameters
        ----------
        series : str
        mean, std, lo, hi : sequence of float, length V
            Mean, standard deviation, minimum and maximum over the trials.
        n : sequence of int, length V
            Trials behind each value.
        """
        st = {"mean": np.asarray(mean, float), "std": np.asarray(std, float),
              "min": np.asarray(lo, float), "max": np.asarray(hi, float),
              "n": np.asarray(n, np.int64)}
        self._stats[series] = st
        k = self._series.index(series)
        x = self._values + self._dodge(k)
        s = self._scale
        y = st["mean"] * s
        ok = np.isfinite(y)
        items = self._items[series]
        items["mean"].setData(x[ok], y[ok])
        beam = 0.05 * self._spacing()
        items["std"].setData(x=x[ok], y=y[ok], top=st["std"][ok] * s,
                             bottom=st["std"][ok] * s, beam=0.0)
        items["range"].setData(x=x[ok], y=y[ok], top=(st["max"][ok] - st["mean"][ok]) * s,
                               bottom=(st["mean"][ok] - st["min"][ok]) * s, beam=beam)

    def add_points(self, series: str, value_index: Sequence[int], trial: Sequence[int],
                   y: Sequence[float]) -> None:
        """Append trials of one series (each trial's value of the statistic)."""
        vi = np.asarray(value_index, np.int64)
        tr = np.asarray(trial, np.int64)
        yy = np.asarray(y, float)
        if not len(vi):
            return
        self._points[series].append(np.column_stack([vi, tr, yy]))
        pts = np.vstack(self._points[series])
        self._points[series] = [pts]
        k = self._series.index(series)
        jitter = (((pts[:, 1] * 0.6180339887) % 1.0) - 0.5) * 0.09 * self._spacing()
        x = self._values[pts[:, 0].astype(np.int64)] + self._dodge(k) + jitter
        ok = np.isfinite(pts[:, 2])
        self._items[series]["trials"].setData(x[ok], pts[ok, 2] * self._scale)

    # -------------------------------------------------------------- read back
    def plotted_means(self, series: str) -> np.ndarray:
        """The means drawn for ``series``, in the statistic's own units (shape (V,))."""
        return self._stats[series]["mean"].copy()

    def trial_count(self, series: str) -> int:
        """How many trials of ``series`` are drawn (finite ones)."""
        pts = self._points.get(series) or [np.zeros((0, 3))]
        return int(np.isfinite(np.vstack(pts)[:, 2]).sum())

    def csv_text(self) -> str:
        """One row per (series, value) with the statistics, then one per trial."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["row", "series", self._x_label or "value", "trials", "mean", "std",
                    "min", "max", "trial", "trial_value"])
        for s in self._series:
            st = self._stats[s]
            for i, v in enumerate(self._values):
                w.writerow(["summary", self._labels[s], f"{v:g}", int(st["n"][i])]
                           + [_num(st[k][i]) for k in ("mean", "std", "min", "max")]
                           + ["", ""])
        for s in self._series:
            pts = np.vstack(self._points[s]) if self._points[s] else np.zeros((0, 3))
            for vi, t, y in pts[np.lexsort((pts[:, 1], pts[:, 0]))]:
                w.writerow(["trial", self._labels[s], f"{self._values[int(vi)]:g}", "", "",
                            "", "", "", int(t), _num(y)])
        if self._partial:
            w.writerow(["note", f"PARTIAL: {self._partial}"] + [""] * 8)
        return buf.getvalue()


def _num(v: float) -> str:
    return "" if not np.isfinite(v) else repr(float(v))


class CdfPlot(_ExportablePlot):
    """The empirical CDF of per-node localization errors, one curve per run."""

    def __init__(self, parent: QWidget | None = None, *,
                 title: str = "CDF of per-node localization error") -> None:
        super().__init__(parent, title=title, x_label="localization error (fraction of R)",
                         y_label="share of localized unknown nodes (%)")
        self._curves: dict[str, np.ndarray] = {}
        self.legend.setOffset((-10, -10))   # bottom right: the curves rise to the top right
        self.plot_item.setYRange(0, 100, padding=0.02)
        self.caption.setText("each curve: the share of a run's localized unknown nodes "
                             "whose error is at most x")

    def set_curves(self, curves: dict[str, np.ndarray], *, title: str | None = None) -> None:
        """Show the CDFs of the given per-node errors.

        Parameters
        ----------
        curves : dict of str to ndarray, shape (M,)
            Legend name -> the errors of the localized unknown nodes (fractions of R).
        title : str, optional
        """
        self.plot_item.clear()
        self.legend.clear()
        self._curves = {}
        if title is not None:
            self._title = title
            self._retitle()
        for k, (name, e) in enumerate(curves.items()):
            e = np.sort(np.asarray(e, float)[np.isfinite(e)])
            self._curves[name] = e
            if not e.size:
                continue
            x = np.repeat(e, 2)
            y = np.repeat(np.arange(1, e.size + 1) / e.size * 100, 2)
            y = np.concatenate([[0.0], y[:-1]])
            self.plot_item.plot(x, y, pen=pg.mkPen(series_colour(k), width=2,
                                                   style=[Qt.PenStyle.SolidLine,
                                                          Qt.PenStyle.DashLine,
                                                          Qt.PenStyle.DotLine,
                                                          Qt.PenStyle.DashDotLine][k % 4]),
                                name=f"{name} ({e.size} nodes)")
        self.plot_item.setYRange(0, 100, padding=0.02)

    def csv_text(self) -> str:
        """One row per node: series, error (fraction of R), cumulative share (%)."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["series", "error_fraction_of_R", "cumulative_share_percent"])
        for name, e in self._curves.items():
            for i, v in enumerate(e):
                w.writerow([name, repr(float(v)), repr(100.0 * (i + 1) / e.size)])
        return buf.getvalue()


__all__ = ["CdfPlot", "StatsVsParameterPlot", "series_colour"]
