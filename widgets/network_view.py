"""A localized sensor network, in 2D or in 3D: :class:`NetworkView`.

It draws what a beacon run produced, from plain arrays (:class:`NetworkPicture`): the
nodes at their true positions, the static beacons, the virtual beacons (broadcast points
of mobile beacons) and the mobile beacons' paths, the radio links (which can be hidden),
and for every localized unknown node an *error segment* from its true position to its
estimate, coloured by its error as a fraction of the radio range R, with a colour bar.
Unlocalized nodes are marked with a cross. Hovering or clicking a node emits its index.

It is built to redraw a 10,000-node network quickly: every kind of mark is one
``ScatterPlotItem`` or one line item drawn with ``connect="pairs"`` (error segments are
grouped into a few colour bins, one item per bin), and links beyond
:data:`LINK_BUDGET` are decimated, with a note saying so. A larger network (100,000 nodes)
is drawn decimated as well: at most :data:`NODE_BUDGET` unknown nodes and error segments,
an even sample (localized and unlocalized in proportion), with a note saying so; the static
beacons are always all drawn, and hovering or clicking picks among all the nodes
(:mod:`.network_picture`).

A 2D network is a pyqtgraph plot. A 3D network uses ``pyqtgraph.opengl`` where OpenGL
works (:mod:`.network_gl`); elsewhere the x-y projection is drawn instead and a note says
so (:attr:`NetworkView.is_3d` tells which).
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QEvent, QObject, QPointF, Qt, Signal
from PySide6.QtGui import QColor
from PySide6.QtWidgets import QLabel, QWidget

from .network_gl import PICK_RADIUS_PX, draw_network_gl, pick_gl, show_links_gl
from .network_picture import (
    BEACON_COLOUR,
    ERROR_BINS,
    ERROR_COLORMAP,
    HOVER_COLOUR,
    LINK_BUDGET,
    LINK_COLOUR,
    NODE_BUDGET,
    NODE_COLOUR,
    UNLOCALIZED_COLOUR,
    VIRTUAL_COLOUR,
    NetworkPicture,
    decimate_links,
    error_bins,
    error_levels,
    path_colour,
    segment_pairs,
    shown_unknown,
)
from .style import PALETTE, TICK_FONT_PT, axis_label_style, font, label_style
from .view_3d import View3D

FALLBACK_NOTE = "3D view unavailable (no OpenGL): showing the x-y projection (top view)"


class NetworkView(View3D):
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
        super().__init__(parent, prefer_3d=prefer_3d, title="Network")
        self._picture: NetworkPicture | None = None
        self._show_links = True
        self._hovered = -1
        self._selected = -1
        self._press: QPointF | None = None
        self._links_drawn = 0
        self._nodes_drawn = 0
        self._levels = 1.0
        self._gl_links_item = None
        self.colormap = pg.colormap.get(ERROR_COLORMAP)
        self.body.setStyleSheet(f"background: {PALETTE.background};")
        self._build_2d()
        self._bar_graphics = pg.GraphicsLayoutWidget(self.body)
        self._bar_graphics.setBackground(PALETTE.background)
        self._bar_graphics.setFixedWidth(110)
        self.colour_bar = pg.ColorBarItem(values=(0.0, 1.0), colorMap=self.colormap,
                                          interactive=False, width=16)
        self.colour_bar.axis.enableAutoSIPrefix(False)
        self.colour_bar.axis.setTickFont(font(TICK_FONT_PT))
        self.colour_bar.axis.setTextPen(pg.mkPen(PALETTE.text))
        self.colour_bar.axis.setPen(pg.mkPen(PALETTE.text))
        self.colour_bar.axis.setLabel("error (fraction of R)", **axis_label_style())
        self._bar_graphics.addItem(self.colour_bar, row=0, col=0)
        self.body_layout.addWidget(self._bar_graphics)
        self.legend_label = QLabel("", self)
        self.legend_label.setFont(font(TICK_FONT_PT))
        self.legend_label.setWordWrap(True)
        self.legend_label.setStyleSheet(label_style(PALETTE.text, "2px 6px 4px 6px"))
        self.add_footer(self.legend_label)
        self._update_note()

    # ------------------------------------------------------------------ build
    def _build_2d(self) -> None:
        self.add_graphics(antialias=False)
        self.plot_item: pg.PlotItem = self.add_projection(0, 0, x_label="x (m)",
                                                          y_label="y (m)", grid_alpha=0.12)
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

    def _ensure_gl(self) -> bool:
        """Create the OpenGL view on first need; False where OpenGL does not work."""
        if self.gl_view is not None:
            return True
        if not self.opengl_wanted():
            return False
        self.add_gl_view(PALETTE.background, index=1)
        self.gl_view.installEventFilter(self)
        return True

    # ------------------------------------------------------------------ API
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
        self.set_title(picture.title)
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

    # -------------------------------------------------------------- drawing
    def _use_gl(self) -> bool:
        return self._picture is not None and self._picture.positions.shape[1] == 3 \
            and self._ensure_gl()

    def _draw(self) -> None:
        pic = self._picture
        assert pic is not None
        self.show_3d(self._use_gl())
        self._levels = error_levels(pic.errors_r)
        self.colour_bar.setLevels((0.0, self._levels))
        plain, unloc = shown_unknown(pic, NODE_BUDGET)
        self._nodes_drawn = len(plain) + len(unloc)
        bins = error_bins(pic.errors_r, plain, self._levels)
        if self.is_3d:
            self._gl_links_item = draw_network_gl(
                self.gl_view, pic, plain, unloc, bins,
                [self._bin_colour(k) for k in range(ERROR_BINS)])
            self._draw_links()
        else:
            self._draw_plot(plain, unloc, bins)
        self._update_legend()
        self._update_note()

    def _bin_colour(self, k: int) -> QColor:
        return self.colormap.map((k + 0.5) / ERROR_BINS, mode="qcolor")

    def _draw_plot(self, plain: np.ndarray, unloc: np.ndarray,
                   bins: list[np.ndarray]) -> None:
        pic = self._picture
        assert pic is not None
        xy = pic.positions[:, :2]
        est = pic.estimates[:, :2]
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
                                   pen=pg.mkPen(path_colour(k), width=1.5,
                                                style=Qt.PenStyle.DashLine))
            self.plot_item.addItem(item)
            item.setZValue(-5)
            self._path_items.append(item)
        for k, (item, idx) in enumerate(zip(self._error_items, bins, strict=True)):
            seg = segment_pairs(xy[idx], est[idx])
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
        if self.is_3d:
            show_links_gl(self._gl_links_item, pic, links)
            return
        xy = pic.positions[:, :2]
        seg = segment_pairs(xy[links[:, 0]], xy[links[:, 1]]) if len(links) \
            else np.empty((0, 2))
        self._links_item.setData(seg[:, 0], seg[:, 1], connect="pairs")

    def _draw_ring(self) -> None:
        pic = self._picture
        idx = self._selected if self._selected >= 0 else self._hovered
        if pic is None or idx < 0 or idx >= len(pic.positions):
            self._hover_item.setData(pos=np.empty((0, 2)))
            return
        if not self.is_3d:
            self._hover_item.setData(pos=pic.positions[idx:idx + 1, :2])

    # ------------------------------------------------------------- picking
    def eventFilter(self, obj: QObject, event: QEvent) -> bool:
        if obj is self.gl_view:
            if event.type() == QEvent.Type.MouseButtonPress:
                self._press = event.position()
            elif event.type() == QEvent.Type.MouseButtonRelease and self._press is not None:
                moved = (event.position() - self._press).manhattanLength()
                self._press = None
                if moved < 4 and self._picture is not None:
                    i = pick_gl(self.gl_view, self._picture, event.position().x(),
                                event.position().y())
                    if i >= 0:
                        self.nodeClicked.emit(i)
        return super().eventFilter(obj, event)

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
            dashes = "".join(f"<span style='color:{path_colour(k)}'>- -</span>"
                             for k in range(len(pic.paths)))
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
        if pic is not None and pic.positions.shape[1] == 3 and not self.is_3d:
            notes.append(FALLBACK_NOTE)
        if pic is not None and self._unknown_count() > NODE_BUDGET:
            notes.append(f"nodes decimated for speed: showing {self._nodes_drawn:,} of "
                         f"{self._unknown_count():,} unknown nodes and their error segments "
                         "(an even sample; hover or click any node to inspect it)")
        if pic is not None and pic.links is not None and self._show_links \
                and len(pic.links) > LINK_BUDGET:
            notes.append(f"links decimated for speed: showing {LINK_BUDGET:,} of "
                         f"{len(pic.links):,}")
        if self.is_3d:
            notes.append("drag to orbit, wheel to zoom, click a node to inspect it")
        self.set_note("; ".join(notes))


__all__ = ["FALLBACK_NOTE", "LINK_BUDGET", "NODE_BUDGET", "NetworkPicture", "NetworkView"]
