"""A localized sensor network, in 2D or in 3D: :class:`NetworkView`.

It draws what a beacon run produced, from plain arrays: the nodes at their true
positions, the static beacons, the virtual beacons (broadcast points of mobile beacons)
and the mobile beacons' paths, the radio links (which can be hidden), and for every
localized unknown node an *error segment* from its true position to its estimate,
coloured by its error as a fraction of the radio range R, with a colour bar. Unlocalized
nodes are marked with a cross. Hovering or clicking a node emits its index.

It is built to redraw a 10,000-node network quickly: every kind of mark is one
``ScatterPlotItem`` or one line item drawn with ``connect="pairs"`` (error segments are
grouped into a few colour bins, one item per bin), and links beyond
:data:`LINK_BUDGET` are decimated, with a note saying so. A larger network (100,000 nodes)
is drawn decimated as well: at most :data:`NODE_BUDGET` unknown nodes and error segments,
an even sample (localized and unlocalized in proportion), with a note saying so; the static
beacons are always all drawn, and hovering or clicking picks among all the nodes.

A 2D network is a pyqtgraph plot. A 3D network uses ``pyqtgraph.opengl`` where OpenGL
works (:func:`courtside.widgets.gl_fallback.opengl_available`); elsewhere the x-y projection is
drawn instead and a note says so (:attr:`NetworkView.is_3d` tells which).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QEvent, QObject, QPointF, Qt, Signal
from PySide6.QtGui import QColor, QFont, QImage
from PySide6.QtWidgets import QHBoxLayout, QLabel, QVBoxLayout, QWidget

from .gl_fallback import opengl_available, render_with_gl, style_projection_plot
from .residual_plot import LABEL_FONT_PT, TICK_FONT_PT, TITLE_FONT_PT, style_plot_item

LINK_BUDGET = 30_000
NODE_BUDGET = 20_000    # unknown nodes (and their error segments) drawn at most
ERROR_BINS = 12
ERROR_COLORMAP = "CET-L8"          # blue - magenta - yellow, dark enough on white
NODE_COLOUR = "#5a5a5a"
BEACON_COLOUR = "#d62728"
VIRTUAL_COLOUR = "#2ca02c"
PATH_COLOURS = ("#17becf", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2")
LINK_COLOUR = (120, 120, 120, 70)
UNLOCALIZED_COLOUR = "#000000"
HOVER_COLOUR = "#000000"
FALLBACK_NOTE = "3D view unavailable (no OpenGL): showing the x-y projection (top view)"
PICK_RADIUS_PX = 8.0


@dataclass
class NetworkPicture:
    """What :class:`NetworkView` draws (plain arrays; NaN rows where there is nothing).

    Attributes
    ----------
    positions : ndarray, shape (N, dim)
        True node positions, metres.
    is_beacon : ndarray of bool, shape (N,)
    estimates : ndarray, shape (N, dim), optional
        Estimated positions; NaN rows for unlocalized nodes.
    errors_r : ndarray, shape (N,), optional
        Each node's error as a fraction of R (NaN for beacons and unlocalized nodes).
    links : ndarray of int, shape (E, 2), optional
        Node index pairs.
    virtual_beacons : ndarray, shape (V, dim), optional
    paths : sequence of ndarray, each shape (P, dim)
        Mobile-beacon routes.
    title : str
    """

    positions: np.ndarray
    is_beacon: np.ndarray
    estimates: np.ndarray | None = None
    errors_r: np.ndarray | None = None
    links: np.ndarray | None = None
    virtual_beacons: np.ndarray | None = None
    paths: Sequence[np.ndarray] = field(default_factory=list)
    title: str = "Network"


def _font(points: int, *, italic: bool = False) -> QFont:
    font = QFont()
    font.setPointSize(points)
    font.setItalic(italic)
    return font


def error_levels(errors_r: np.ndarray) -> float:
    """The top of the colour bar: the 99th percentile of the errors, rounded up to 0.1
    (at least 0.5), so one wild node does not wash out the others."""
    e = errors_r[np.isfinite(errors_r)]
    if e.size == 0:
        return 1.0
    return max(0.5, float(np.ceil(np.percentile(e, 99) * 10) / 10))


def decimate_links(links: np.ndarray, budget: int) -> np.ndarray:
    """At most ``budget`` links, an even stride through the list (deterministic)."""
    if len(links) <= budget:
        return links
    idx = np.linspace(0, len(links) - 1, budget).astype(np.int64)
    return links[idx]


def decimate_nodes(index: np.ndarray, budget: int) -> np.ndarray:
    """At most ``budget`` of the node indices ``index``, an even stride (deterministic)."""
    if len(index) <= budget:
        return index
    return index[np.linspace(0, len(index) - 1, budget).astype(np.int64)]


def _pairs(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Segments a[i] -> b[i] interleaved, shape (2M, dim), for ``connect="pairs"``."""
    out = np.empty((2 * len(a), a.shape[1]))
    out[0::2], out[1::2] = a, b
    return out


class NetworkView(QWidget):
    """A beacon network with its localization errors, in 2D or 3D.

    Parameters
    ----------
    parent : QWidget, optional
    prefer_3d : bool
        False draws 3D networks as their x-y projection even where OpenGL works.

    Signals
    -------
    nodeClicked(int)
        The index of the node clicked (the nearest within a few pixels).
    nodeHovered(int)
        The node under the mouse, -1 when the mouse leaves it (2D only).
    """

    nodeClicked = Signal(int)
    nodeHovered = Signal(int)

    def __init__(self, parent: QWidget | None = None, *, prefer_3d: bool = True) -> None:
        super().__init__(parent)
        self._prefer_3d = bool(prefer_3d)
        self._gl_ok: bool | None = None
        self._picture: NetworkPicture | None = None
        self._show_links = True
        self._hovered = -1
        self._selected = -1
        self._press: QPointF | None = None
        self._gl_mode = False
        self._links_drawn = 0
        self._nodes_drawn = 0
        self._levels = 1.0
        self.colormap = pg.colormap.get(ERROR_COLORMAP)
        self.title_label = QLabel("Network", self)
        self.title_label.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.title_label.setFont(_font(TITLE_FONT_PT))
        self.note_label = QLabel("", self)
        self.note_label.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.note_label.setFont(_font(TICK_FONT_PT, italic=True))
        self.note_label.setWordWrap(True)
        self.title_label.setStyleSheet("QLabel { background: white; color: black; "
                                       "padding: 4px; }")
        self.note_label.setStyleSheet("QLabel { background: white; color: #8a4b00; "
                                      "padding: 0px 4px 4px 4px; }")
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(0)
        layout.addWidget(self.title_label)
        layout.addWidget(self.note_label)
        self.body = QWidget(self)
        self.body.setStyleSheet("background: white;")
        self._body_layout = QHBoxLayout(self.body)
        self._body_layout.setContentsMargins(0, 0, 0, 0)
        self._body_layout.setSpacing(0)
        layout.addWidget(self.body, 1)
        self.gl_view = None
        self._build_2d()
        self._bar_graphics = pg.GraphicsLayoutWidget(self.body)
        self._bar_graphics.setBackground("w")
        self._bar_graphics.setFixedWidth(110)
        self.colour_bar = pg.ColorBarItem(values=(0.0, 1.0), colorMap=self.colormap,
                                          interactive=False, width=16)
        self.colour_bar.axis.enableAutoSIPrefix(False)
        self.colour_bar.axis.setTickFont(_font(TICK_FONT_PT))
        self.colour_bar.axis.setTextPen(pg.mkPen("k"))
        self.colour_bar.axis.setPen(pg.mkPen("k"))
        self.colour_bar.axis.setLabel("error (fraction of R)", color="#000000",
                                      **{"font-size": f"{LABEL_FONT_PT}pt"})
        self._bar_graphics.addItem(self.colour_bar, row=0, col=0)
        self._body_layout.addWidget(self._bar_graphics)
        self.legend_label = QLabel("", self)
        self.legend_label.setFont(_font(TICK_FONT_PT))
        self.legend_label.setWordWrap(True)
        self.legend_label.setStyleSheet("QLabel { background: white; color: black; "
                                        "padding: 2px 6px 4px 6px; }")
        layout.addWidget(self.legend_label)
        self._update_note()

    # ------------------------------------------------------------------ build
    def _build_2d(self) -> None:
        self.graphics = pg.GraphicsLayoutWidget(self.body)
        self.graphics.setBackground("w")
        self.plot_item: pg.PlotItem = self.graphics.addPlot(row=0, col=0)
        style_projection_plot(self.plot_item, grid_alpha=0.12)
        style_plot_item(self.plot_item, x_label="x (m)", y_label="y (m)")
        p = self.plot_item
        self._links_item = pg.PlotDataItem(connect="pairs", pen=pg.mkPen(LINK_COLOUR, width=1))
        self._path_items: list[pg.PlotDataItem] = []
        self._error_items = [pg.PlotDataItem(connect="pairs") for _ in range(ERROR_BINS)]
        self._nodes_item = pg.ScatterPlotItem(size=5, pen=None,
                                              brush=pg.mkBrush(NODE_COLOUR), pxMode=True)
        self._virtual_item = pg.ScatterPlotItem(size=5, symbol="d", pen=None,
                                                brush=pg.mkBrush(VIRTUAL_COLOUR))
        self._beacons_item = pg.ScatterPlotItem(size=11, symbol="t1",
                                                pen=pg.mkPen("#7a0000", width=1),
                                                brush=pg.mkBrush(BEACON_COLOUR))
        self._unloc_item = pg.ScatterPlotItem(size=10, symbol="x", pen=None,
                                              brush=pg.mkBrush(UNLOCALIZED_COLOUR))
        self._hover_item = pg.ScatterPlotItem(size=18, symbol="o",
                                              pen=pg.mkPen(HOVER_COLOUR, width=2), brush=None)
        for item in (self._links_item, *self._error_items, self._nodes_item,
                     self._virtual_item, self._beacons_item, self._unloc_item):
            p.addItem(item)
        p.addItem(self._hover_item, ignoreBounds=True)
        for item in (self._links_item, *self._error_items):
            item.setDownsampling(auto=False)
            item.setClipToView(False)
        self.graphics.scene().sigMouseMoved.connect(self._on_mouse_moved)
        self.graphics.scene().sigMouseClicked.connect(self._on_mouse_clicked)
        self._body_layout.addWidget(self.graphics, 1)

    def _ensure_gl(self) -> bool:
        """Create the OpenGL view on first need; False where OpenGL does not work."""
        if self.gl_view is not None:
            return True
        if self._gl_ok is None:
            self._gl_ok = self._prefer_3d and opengl_available()
        if not self._gl_ok:
            return False
        import pyqtgraph.opengl as gl

        self.gl_view = gl.GLViewWidget(self.body)
        self.gl_view.setBackgroundColor("w")
        self.gl_view.setMinimumSize(200, 150)
        self.gl_view.installEventFilter(self)
        self._body_layout.insertWidget(1, self.gl_view, 1)
        return True

    # ------------------------------------------------------------------ API
    @property
    def is_3d(self) -> bool:
        """True when a 3D network is drawn with OpenGL (False: 2D, or the projection)."""
        return self._gl_mode

    @property
    def picture(self) -> NetworkPicture | None:
        return self._picture

    @property
    def links_shown(self) -> int:
        """How many links are drawn now (after decimation; 0 when links are hidden)."""
        return self._links_drawn

    @property
    def nodes_shown(self) -> int:
        """How many unknown nodes are drawn now (after decimation)."""
        return self._nodes_drawn

    @property
    def decimated(self) -> bool:
        """True when some nodes or links are not drawn (the note says so)."""
        pic = self._picture
        return pic is not None and (self._unknown_count() > NODE_BUDGET or (
            pic.links is not None and self._show_links and len(pic.links) > LINK_BUDGET))

    def _unknown_count(self) -> int:
        return 0 if self._picture is None else int(np.sum(~self._picture.is_beacon))

    def set_picture(self, picture: NetworkPicture) -> None:
        """Draw a network.

        Parameters
        ----------
        picture : NetworkPicture
        """
        pos = np.asarray(picture.positions, dtype=float)
        if pos.ndim != 2 or pos.shape[1] not in (2, 3):
            raise ValueError(f"positions must have shape (N, 2) or (N, 3), got {pos.shape}")
        n = len(pos)
        beacon = np.asarray(picture.is_beacon, dtype=bool)
        if beacon.shape != (n,):
            raise ValueError(f"is_beacon has shape {beacon.shape}, expected ({n},)")
        picture.positions, picture.is_beacon = pos, beacon
        if picture.estimates is None:
            picture.estimates = np.full_like(pos, np.nan)
        if picture.errors_r is None:
            picture.errors_r = np.full(n, np.nan)
        self._picture = picture
        self._hovered = self._selected = -1
        self.title_label.setText(picture.title)
        self._draw()

    def set_links_visible(self, on: bool) -> None:
        """Show or hide the radio links."""
        self._show_links = bool(on)
        if self._picture is not None:
            self._draw_links()
            self._update_note()

    def select_node(self, index: int) -> None:
        """Ring node ``index`` (-1: none)."""
        self._selected = int(index)
        self._draw_ring()

    def render_image(self) -> QImage:
        """The widget as an image, with the OpenGL scene read from its framebuffer."""
        return render_with_gl(self, self.gl_view if self._gl_mode else None)

    # -------------------------------------------------------------- drawing
    def _use_gl(self) -> bool:
        return self._picture is not None and self._picture.positions.shape[1] == 3 \
            and self._ensure_gl()

    def _draw(self) -> None:
        pic = self._picture
        assert pic is not None
        gl_mode = self._use_gl()
        self._gl_mode = gl_mode
        self.graphics.setVisible(not gl_mode)
        if self.gl_view is not None:
            self.gl_view.setVisible(gl_mode)
        self._levels = error_levels(pic.errors_r)
        self.colour_bar.setLevels((0.0, self._levels))
        if gl_mode:
            self._draw_gl()
        else:
            self._draw_plot()
        self._update_legend()
        self._update_note()

    def _shown_unknown(self) -> tuple[np.ndarray, np.ndarray]:
        """Indices of the unknown nodes drawn: (localized, unlocalized), together at most
        :data:`NODE_BUDGET` (an even sample of each, in proportion)."""
        pic = self._picture
        assert pic is not None
        located = np.all(np.isfinite(pic.estimates), axis=1)
        plain = np.flatnonzero(~pic.is_beacon & located)
        unloc = np.flatnonzero(~pic.is_beacon & ~located)
        total = len(plain) + len(unloc)
        if total > NODE_BUDGET:
            keep = max(1, round(NODE_BUDGET * len(unloc) / total)) if len(unloc) else 0
            plain = decimate_nodes(plain, NODE_BUDGET - keep)
            unloc = decimate_nodes(unloc, keep)
        self._nodes_drawn = len(plain) + len(unloc)
        return plain, unloc

    def _error_bins(self, shown: np.ndarray) -> list[np.ndarray]:
        """Indices of the nodes among ``shown`` with an error, one array per colour bin."""
        e = self._picture.errors_r  # type: ignore[union-attr]
        ok = shown[np.isfinite(e[shown])]
        b = np.clip((e[ok] / self._levels * ERROR_BINS).astype(int), 0, ERROR_BINS - 1)
        return [ok[b == k] for k in range(ERROR_BINS)]

    def _bin_colour(self, k: int) -> QColor:
        return self.colormap.map((k + 0.5) / ERROR_BINS, mode="qcolor")

    def _draw_plot(self) -> None:
        pic = self._picture
        assert pic is not None
        xy = pic.positions[:, :2]
        est = pic.estimates[:, :2]
        plain, unloc = self._shown_unknown()
        size = 5 if len(xy) <= 1500 else 3 if len(xy) <= 5000 else 2.5
        self._nodes_item.setData(pos=xy[plain], size=size)
        self._beacons_item.setData(pos=xy[pic.is_beacon])
        self._unloc_item.setData(pos=xy[unloc])
        vb = pic.virtual_beacons
        self._virtual_item.setData(pos=np.empty((0, 2)) if vb is None or not len(vb)
                                   else np.asarray(vb)[:, :2])
        for item in self._path_items:
            self.plot_item.removeItem(item)
        self._path_items = []
        for k, path in enumerate(pic.paths):
            path = np.asarray(path)
            item = pg.PlotDataItem(path[:, 0], path[:, 1],
                                   pen=pg.mkPen(PATH_COLOURS[k % len(PATH_COLOURS)], width=1.5,
                                                style=Qt.PenStyle.DashLine))
            self.plot_item.addItem(item)
            item.setZValue(-5)
            self._path_items.append(item)
        for k, (item, idx) in enumerate(zip(self._error_items, self._error_bins(plain),
                                                  strict=True)):
            seg = _pairs(xy[idx], est[idx])
            item.setData(seg[:, 0], seg[:, 1], connect="pairs")
            item.setPen(pg.mkPen(self._bin_colour(k), width=1.6))
        self._links_item.setZValue(-10)
        self._draw_links()
        self._draw_ring()
        lo, hi = np.nanmin(pic.positions[:, :2], axis=0), np.nanmax(pic.positions[:, :2], axis=0)
        self.plot_item.setRange(xRange=(lo[0], hi[0]), yRange=(lo[1], hi[1]), padding=0.04)

    def _draw_links(self) -> None:
        pic = self._picture
        assert pic is not None
        links = np.empty((0, 2), np.int64) if pic.links is None or not self._show_links \
            else decimate_links(np.asarray(pic.links, dtype=np.int64), LINK_BUDGET)
        self._links_drawn = len(links)
        if self._gl_mode:
            self._gl_links(links)
            return
        xy = pic.positions[:, :2]
        seg = _pairs(xy[links[:, 0]], xy[links[:, 1]]) if len(links) else np.empty((0, 2))
        self._links_item.setData(seg[:, 0], seg[:, 1], connect="pairs")

    def _draw_ring(self) -> None:
        pic = self._picture
        idx = self._selected if self._selected >= 0 else self._hovered
        if pic is None or idx < 0 or idx >= len(pic.positions):
            self._hover_item.setData(pos=np.empty((0, 2)))
            return
        if not self._gl_mode:
            self._hover_item.setData(pos=pic.positions[idx:idx + 1, :2])

    # ---------------------------------------------------------------- 3D
    def _centre(self) -> np.ndarray:
        pos = self._picture.positions  # type: ignore[union-attr]
        return (pos.min(axis=0) + pos.max(axis=0)) / 2

    def _draw_gl(self) -> None:
        import pyqtgraph.opengl as gl

        pic = self._picture
        view = self.gl_view
        assert pic is not None and view is not None
        view.clear()
        c = self._centre()
        pos = pic.positions - c
        est = pic.estimates - c
        plain, unloc = self._shown_unknown()
        span = float(np.max(pic.positions.max(axis=0) - pic.positions.min(axis=0)))
        grid = gl.GLGridItem(glOptions="translucent")
        step = 10.0 ** np.floor(np.log10(max(span, 1e-6) / 5))
        grid.setSize(span, span)
        grid.setSpacing(step, step)
        grid.setColor((0, 0, 0, 40))
        grid.translate(0, 0, float(pos[:, 2].min()))
        view.addItem(grid)
        self._gl_links_item = gl.GLLinePlotItem(pos=np.zeros((0, 3)), mode="lines",
                                                color=tuple(v / 255 for v in LINK_COLOUR),
                                                width=1, glOptions="translucent")
        view.addItem(self._gl_links_item)
        for k, path in enumerate(pic.paths):
            view.addItem(gl.GLLinePlotItem(pos=np.asarray(path) - c, mode="line_strip",
                                           color=pg.mkColor(PATH_COLOURS[k % len(PATH_COLOURS)]),
                                           width=1.5, antialias=True, glOptions="translucent"))
        segs, cols = [], []
        for k, idx in enumerate(self._error_bins(plain)):
            if len(idx):
                segs.append(_pairs(pos[idx], est[idx]))
                cols.append(np.tile(self._bin_colour(k).getRgbF(), (2 * len(idx), 1)))
        if segs:
            view.addItem(gl.GLLinePlotItem(pos=np.vstack(segs), color=np.vstack(cols),
                                           mode="lines", width=2, antialias=True,
                                           glOptions="translucent"))
        marks = ((pos[plain], NODE_COLOUR, 5), (pos[pic.is_beacon], BEACON_COLOUR, 11),
                 (pos[unloc], UNLOCALIZED_COLOUR, 9))
        vb = pic.virtual_beacons
        if vb is not None and len(vb):
            marks += ((np.asarray(vb) - c, VIRTUAL_COLOUR, 5),)
        for p, colour, size in marks:
            if len(p):
                view.addItem(gl.GLScatterPlotItem(pos=p, color=pg.mkColor(colour).getRgbF(),
                                                  size=size, pxMode=True,
                                                  glOptions="translucent"))
        self._draw_links()
        view.setCameraPosition(pos=pg.Vector(0, 0, 0), distance=1.9 * span, elevation=24,
                               azimuth=-60)

    def _gl_links(self, links: np.ndarray) -> None:
        pos = self._picture.positions - self._centre()  # type: ignore[union-attr]
        seg = _pairs(pos[links[:, 0]], pos[links[:, 1]]) if len(links) else np.zeros((0, 3))
        self._gl_links_item.setData(pos=seg)

    def _gl_pick(self, x: float, y: float) -> int:
        """The node nearest to widget pixel (x, y) on the OpenGL view, or -1."""
        view = self.gl_view
        pic = self._picture
        if view is None or pic is None:
            return -1
        w, h = view.width(), view.height()
        m = view.projectionMatrix((0, 0, w, h), (0, 0, w, h)) * view.viewMatrix()
        mat = np.array(m.data(), dtype=float).reshape(4, 4).T
        p = np.column_stack([pic.positions - self._centre(), np.ones(len(pic.positions))])
        clip = p @ mat.T
        front = clip[:, 3] > 1e-9
        ndc = clip[:, :2] / np.where(front, clip[:, 3], 1.0)[:, None]
        px = np.column_stack([(ndc[:, 0] + 1) / 2 * w, (1 - ndc[:, 1]) / 2 * h])
        d = np.hypot(px[:, 0] - x, px[:, 1] - y)
        d[~front] = np.inf
        i = int(np.argmin(d))
        return i if d[i] <= PICK_RADIUS_PX else -1

    def eventFilter(self, obj: QObject, event: QEvent) -> bool:
        if obj is self.gl_view:
            if event.type() == QEvent.Type.MouseButtonPress:
                self._press = event.position()
            elif event.type() == QEvent.Type.MouseButtonRelease and self._press is not None:
                moved = (event.position() - self._press).manhattanLength()
                self._press = None
                if moved < 4:
                    i = self._gl_pick(event.position().x(), event.position().y())
                    if i >= 0:
                        self.nodeClicked.emit(i)
        return super().eventFilter(obj, event)

    # ---------------------------------------------------------------- 2D picking
    def _pick(self, scene_pos: QPointF) -> int:
        pic = self._picture
        if pic is None or not len(pic.positions):
            return -1
        vb = self.plot_item.vb
        if not vb.sceneBoundingRect().contains(scene_pos):
            return -1
        p = vb.mapSceneToView(scene_pos)
        sx, sy = vb.viewPixelSize()
        d = np.hypot((pic.positions[:, 0] - p.x()) / sx, (pic.positions[:, 1] - p.y()) / sy)
        i = int(np.argmin(d))
        return i if d[i] <= PICK_RADIUS_PX else -1

    def _on_mouse_moved(self, scene_pos: QPointF) -> None:
        i = self._pick(scene_pos)
        if i != self._hovered:
            self._hovered = i
            self._draw_ring()
            self.nodeHovered.emit(i)

    def _on_mouse_clicked(self, event) -> None:
        i = self._pick(event.scenePos())
        if i >= 0:
            self._selected = i
            self._draw_ring()
            self.nodeClicked.emit(i)

    # ---------------------------------------------------------------- text
    def _update_legend(self) -> None:
        pic = self._picture
        if pic is None:
            return
        n_b = int(pic.is_beacon.sum())
        unloc = int(np.sum(~pic.is_beacon & ~np.all(np.isfinite(pic.estimates), axis=1)))
        parts = [f"<span style='color:{NODE_COLOUR}'>&#9679;</span> unknown node, true "
                 f"position ({len(pic.positions) - n_b - unloc})",
                 f"<span style='color:{BEACON_COLOUR}'>&#9650;</span> static beacon ({n_b})"]
        vb = pic.virtual_beacons
        if vb is not None and len(vb):
            parts.append(f"<span style='color:{VIRTUAL_COLOUR}'>&#9670;</span> virtual "
                         f"beacon, a mobile broadcast ({len(vb)})")
        if len(pic.paths):
            dashes = "".join(f"<span style='color:{PATH_COLOURS[k % len(PATH_COLOURS)]}'>"
                             "- -</span>" for k in range(len(pic.paths)))
            parts.append(f"{dashes} mobile beacon path ({len(pic.paths)}, one colour each)")
        parts.append("<b>&#10005;</b> unlocalized node (" + str(unloc) + ")")
        second = ["coloured segment: true position &#8594; estimate, coloured by its error "
                  "(colour bar)"]
        if pic.links is not None:
            second.append("<span style='color:#888888'>&#8212;</span> radio link")
        self.legend_label.setText(" &nbsp;&nbsp; ".join(parts) + "<br>"
                                  + " &nbsp;&nbsp; ".join(second))

    def _update_note(self) -> None:
        notes = []
        pic = self._picture
        if pic is not None and pic.positions.shape[1] == 3 and not self._gl_mode:
            notes.append(FALLBACK_NOTE)
        if pic is not None and self._unknown_count() > NODE_BUDGET:
            notes.append(f"nodes decimated for speed: showing {self._nodes_drawn:,} of "
                         f"{self._unknown_count():,} unknown nodes and their error segments "
                         "(an even sample; hover or click any node to inspect it)")
        if pic is not None and pic.links is not None and self._show_links \
                and len(pic.links) > LINK_BUDGET:
            notes.append(f"links decimated for speed: showing {LINK_BUDGET:,} of "
                         f"{len(pic.links):,}")
        if self._gl_mode:
            notes.append("drag to orbit, wheel to zoom, click a node to inspect it")
        self.note_label.setText("; ".join(notes))
        self.note_label.setVisible(bool(notes))


__all__ = ["FALLBACK_NOTE", "LINK_BUDGET", "NODE_BUDGET", "NetworkPicture", "NetworkView",
           "decimate_links", "decimate_nodes", "error_levels"]
