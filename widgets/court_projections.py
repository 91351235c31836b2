"""The court view without OpenGL: a :class:`~.court_scene.CourtScene` drawn as a top view
(x-y) and a side view (x-z) on two pyqtgraph plots that share their x axis.

:func:`draw_scene_2d` draws both, :func:`show_current_2d` moves the ball of the current
frame and :func:`preset_2d` sets the ranges of a preset viewpoint.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import QColor, QPen
from PySide6.QtWidgets import QGraphicsPolygonItem, QGraphicsRectItem

from .court_colours import (
    BALL_COLOUR,
    CAMERA_COLOUR,
    COURT_COLOUR_2D,
    IN_COLOUR,
    KMH_PER_MPS,
    LINE_COLOUR,
    NET_COLOUR,
    OUT_COLOUR,
    SURROUND_COLOUR_2D,
    speed_rgba,
)
from .court_scene import FRUSTUM_DEPTH_M, CourtScene
from .frustum import frustum_in_world
from .style import TICK_FONT_PT, font

MOUSE_HINT = "drag: pan · wheel: zoom"
#: The path is drawn in this many speed colours (one plot item each).
N_COLOUR_BINS = 48


def draw_scene_2d(top: pg.PlotItem, side: pg.PlotItem, scene: CourtScene, start: np.ndarray,
                  seg_speed: np.ndarray, lo_kmh: float, hi_kmh: float) -> list:
    """Draw ``scene`` on the top and side plots, replacing what they showed.

    Parameters
    ----------
    top, side : pyqtgraph.PlotItem
    scene : CourtScene
    start : ndarray of int, shape (S,)
        The path segments drawn, and ``seg_speed`` their speeds (m/s), from
        :meth:`CourtScene.path_segments`.
    seg_speed : ndarray, shape (S,)
    lo_kmh, hi_kmh : float
        The speed colour scale.

    Returns
    -------
    list of (ScatterPlotItem, int, int)
        The current ball's item in each plot with the scene axes it shows, for
        :func:`show_current_2d`.
    """
    slo, shi = scene.surround_box()
    clo, chi = scene.court_box()
    items = []
    for plot, (h, v) in ((top, (0, 1)), (side, (0, 2))):
        plot.clear()
        if v == 1:
            rects = ((slo, shi, SURROUND_COLOUR_2D), (clo, chi, COURT_COLOUR_2D))
        else:   # the ground seen edge-on: a strip under z = 0
            rects = ((np.array([slo[0], -0.25]), np.array([shi[0], 0.0]), SURROUND_COLOUR_2D),
                     (np.array([clo[0], -0.25]), np.array([chi[0], 0.0]), COURT_COLOUR_2D))
        for lo, hi, colour in rects:
            r = QGraphicsRectItem(QRectF(lo[0], lo[1], hi[0] - lo[0], hi[1] - lo[1]))
            r.setBrush(QColor(colour))
            r.setPen(QPen(Qt.PenStyle.NoPen))
            r.setZValue(-20)
            plot.addItem(r)
        if v == 1:
            _draw_lines(plot, scene)
        if len(scene.net) >= 2:
            plot.addItem(pg.PlotDataItem(scene.net[:, h], scene.net[:, v],
                                         pen=pg.mkPen(NET_COLOUR, width=3),
                                         connect="finite", antialias=True))
        for k, (c, R) in enumerate(scene.cameras):
            fr = frustum_in_world(c, R, FRUSTUM_DEPTH_M)
            plot.addItem(pg.PlotDataItem(fr[:, h], fr[:, v], connect="pairs",
                                         pen=pg.mkPen(CAMERA_COLOUR, width=1.5),
                                         antialias=True))
            if v != 1:
                continue                 # seen from the side, the labels would overlap
            tag = pg.TextItem(f"camera {k + 1}", color=CAMERA_COLOUR, anchor=(0.5, 1.2))
            tag.setFont(font(TICK_FONT_PT))
            tag.setPos(float(c[h]), float(c[v]))
            plot.addItem(tag, ignoreBounds=True)
        if len(start):
            _draw_path(plot, scene, start, seg_speed, lo_kmh, hi_kmh, h, v)
        if len(scene.bounces):
            brushes = [pg.mkBrush(IN_COLOUR if i else OUT_COLOUR) for i in scene.bounce_in]
            plot.addItem(pg.ScatterPlotItem(scene.bounces[:, h], scene.bounces[:, v],
                                            size=12, pen=pg.mkPen("w", width=2),
                                            brush=brushes))
        ball = pg.ScatterPlotItem(size=15, pen=pg.mkPen("#101010", width=2),
                                  brush=pg.mkBrush(BALL_COLOUR))
        ball.setZValue(50)
        plot.addItem(ball)
        items.append((ball, h, v))
    return items


def _draw_lines(plot: pg.PlotItem, scene: CourtScene) -> None:
    """The painted lines, filled, on the top view."""
    for a in scene.lines:
        a = a[np.all(np.isfinite(a), axis=1)]
        if len(a) >= 3:
            poly = QGraphicsPolygonItem(pg.QtGui.QPolygonF(
                [QPointF(float(x), float(y)) for x, y in a[:, :2]]))
            pen = QPen(QColor(LINE_COLOUR), 1.2)
            pen.setCosmetic(True)
            poly.setPen(pen)
            poly.setBrush(QColor(LINE_COLOUR))
            poly.setZValue(-10)
            plot.addItem(poly)
        elif len(a) == 2:
            plot.addItem(pg.PlotDataItem(a[:, 0], a[:, 1], pen=pg.mkPen(LINE_COLOUR, width=2)))


def _draw_path(plot: pg.PlotItem, scene: CourtScene, start: np.ndarray,
               seg_speed: np.ndarray, lo_kmh: float, hi_kmh: float, h: int, v: int) -> None:
    """The ball path over a dark edge, in :data:`N_COLOUR_BINS` speed colours."""
    a, b = scene.path[start], scene.path[start + 1]
    xs = np.column_stack([a[:, h], b[:, h]]).reshape(-1)
    ys = np.column_stack([a[:, v], b[:, v]]).reshape(-1)
    plot.addItem(pg.PlotDataItem(xs, ys, connect="pairs", antialias=True,
                                 pen=pg.mkPen((25, 25, 25, 220), width=5)))
    f = (seg_speed * KMH_PER_MPS - lo_kmh) / (hi_kmh - lo_kmh)
    bins = np.where(np.isfinite(f), np.clip(
        (np.nan_to_num(f) * N_COLOUR_BINS).astype(int), 0, N_COLOUR_BINS - 1), -1)
    for k in np.unique(bins):
        sel = np.flatnonzero(bins == k)
        idx = np.column_stack([2 * sel, 2 * sel + 1]).reshape(-1)
        speed = np.nan if k < 0 else (lo_kmh + (k + 0.5) / N_COLOUR_BINS
                                      * (hi_kmh - lo_kmh)) / KMH_PER_MPS
        colour = speed_rgba(np.array([speed]), lo_kmh, hi_kmh)[0]
        plot.addItem(pg.PlotDataItem(xs[idx], ys[idx], connect="pairs", antialias=True,
                                     pen=pg.mkPen(QColor.fromRgbF(*colour), width=2.5)))


def show_current_2d(items: list, p: np.ndarray | None) -> None:
    """Put the current ball (items of :func:`draw_scene_2d`) at ``p``, or hide it."""
    for ball, h, v in items:
        if p is None:
            ball.setData([], [])
        else:
            ball.setData([p[h]], [p[v]])


def preset_2d(top: pg.PlotItem, side: pg.PlotItem, scene: CourtScene, name: str,
              t: np.ndarray | None) -> None:
    """Set the ranges of the top and side plots for preset ``name`` (``t``: the point of
    "line")."""
    lo, hi = scene.surround_box()
    zmax = 3.0
    if len(scene.path):
        z = scene.path[:, 2]
        if np.any(np.isfinite(z)):
            zmax = max(zmax, float(np.nanmax(z)) + 0.5)
    if name == "line":
        w = 0.6
        # The side view first: the x axes are linked, and the top view's range wins.
        side.setRange(xRange=(t[0] - w, t[0] + w), yRange=(-0.1, 0.5), padding=0)
        top.setRange(xRange=(t[0] - w, t[0] + w), yRange=(t[1] - w, t[1] + w), padding=0)
        return
    if name == "broadcast":      # everything, the cameras too
        pts = [np.array([[lo[0], lo[1], 0.0], [hi[0], hi[1], zmax]])]
        pts += [c[None, :] for c, _ in scene.cameras]
        allp = np.vstack(pts)
        lo, hi = allp[:, :2].min(axis=0), allp[:, :2].max(axis=0)
        zmax = max(zmax, float(allp[:, 2].max()) + 0.5)
    side.setRange(xRange=(lo[0], hi[0]), yRange=(-0.5, zmax), padding=0.02)
    top.setRange(xRange=(lo[0], hi[0]), yRange=(lo[1], hi[1]), padding=0.02)


__all__ = ["MOUSE_HINT", "N_COLOUR_BINS", "draw_scene_2d", "preset_2d", "show_current_2d"]
