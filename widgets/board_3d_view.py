"""The checkerboards around the camera, in 3D: :class:`Board3DView`.

Each board is drawn from its corner points in the camera frame (x right, y down, z
forward, metres) as a filled outline with its corners, coloured like its view elsewhere,
in front of a camera frustum at the origin. The scene is shown in a z-up display frame,
``(x, z, -y)`` of the camera, so that "forward" runs into the screen and "down" is down,
with an orbit camera (drag to turn, wheel to zoom, middle-drag to pan).

Without OpenGL (the offscreen platform of the tests, a remote session without GL) the
widget shows a top view (x–z) and a side view (z–y) instead and says so; :attr:`is_3d`
tells which one is shown.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtGui import QColor
from PySide6.QtWidgets import QLabel, QWidget

from .frustum import frustum_lines
from .gl_fallback import FALLBACK_NOTE
from .style import (
    LABEL_FONT_PT,
    PALETTE,
    TICK_FONT_PT,
    font,
    label_style,
    view_colour,
)
from .view_3d import View3D
from .view_labels import short_view_labels

CAMERA_COLOUR = PALETTE.camera
AXIS_COLOURS = ("#d62728", "#2ca02c", "#1f77b4")  # camera x, y, z


def camera_to_display(points: np.ndarray) -> np.ndarray:
    """Camera frame (x right, y down, z forward) to the z-up display frame ``(x, z, -y)``.

    Parameters
    ----------
    points : ndarray, shape (N, 3)

    Returns
    -------
    ndarray, shape (N, 3)
        A proper rotation of the points (no mirror).
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    return np.column_stack([p[:, 0], p[:, 2], -p[:, 1]])


def board_outline(points: np.ndarray, board_shape: tuple[int, int] | None = None
                  ) -> np.ndarray:
    """Indices of the corners that outline a board, in order around it.

    Parameters
    ----------
    points : ndarray, shape (N, 3)
        The board's corners.
    board_shape : tuple of int, optional
        ``(cols, rows)`` of inner corners when the points are in row order (as OpenCV
        returns them): the outline is then the grid's four corners. Otherwise the convex
        hull of the points in the board's plane.

    Returns
    -------
    ndarray of int
    """
    n = len(points)
    if board_shape is not None and board_shape[0] * board_shape[1] == n and n >= 4:
        cols = board_shape[0]
        return np.array([0, cols - 1, n - 1, n - cols])
    if n < 3:
        return np.arange(n)
    centred = points - points.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    flat = centred @ vt[:2].T
    # Snap to a fine grid so that points in one row of the board tie exactly: the chain
    # below needs a strict left-to-right order, which rounding noise would scramble.
    scale = float(np.abs(flat).max()) or 1.0
    flat = np.round(flat / scale, 9) * scale
    order = np.lexsort((flat[:, 1], flat[:, 0]))

    def chain(idx: np.ndarray) -> list[int]:
        out: list[int] = []
        for i in idx:
            while len(out) >= 2:
                a, b = flat[out[-2]], flat[out[-1]]
                cross = (b[0] - a[0]) * (flat[i, 1] - a[1]) - (b[1] - a[1]) * (flat[i, 0] - a[0])
                if cross > 1e-12 * scale**2:
                    break
                out.pop()
            out.append(int(i))
        return out

    lower, upper = chain(order), chain(order[::-1])
    return np.array(lower[:-1] + upper[:-1])


class Board3DView(View3D):
    """Boards posed around a camera, in 3D with OpenGL or in two projections without.

    Parameters
    ----------
    parent : QWidget, optional
    prefer_3d : bool
        False shows the top and side views even where OpenGL works.
    """

    def __init__(self, parent: QWidget | None = None, *, prefer_3d: bool = True) -> None:
        super().__init__(parent, prefer_3d=prefer_3d, title="Boards in the camera frame")
        self.top_plot: pg.PlotItem | None = None
        self.side_plot: pg.PlotItem | None = None
        if self.opengl_wanted():
            self.add_gl_view(PALETTE.background)
            self.caption_label = QLabel(self)
            self.caption_label.setAlignment(Qt.AlignmentFlag.AlignCenter)
            self.caption_label.setFont(font(TICK_FONT_PT))
            self.caption_label.setStyleSheet(label_style(PALETTE.caption_text,
                                                         "2px 4px 4px 4px"))
            self.add_footer(self.caption_label)
        else:
            self.add_graphics()
            self.top_plot = self.add_projection(0, 0, title="Top view",
                                                x_label="x, right (m)",
                                                y_label="z, forward (m)")
            self.side_plot = self.add_projection(0, 1, title="Side view",
                                                 x_label="z, forward (m)",
                                                 y_label="y, down (m)")
            self.side_plot.invertY(True)
        self.show_3d(self.gl_view is not None)
        self.set_note("" if self.is_3d else FALLBACK_NOTE)
        self._boards: list[np.ndarray] = []
        self._names: list[str] = []
        self._frustum_size = 0.1
        self._aspect = 4.0 / 3.0
        self._board_shape: tuple[int, int] | None = None
        self._draw()

    # ------------------------------------------------------------------ data
    def set_data(self, boards: Sequence[np.ndarray], names: Sequence[str],
                 frustum_size: float = 0.1, *, board_shape: tuple[int, int] | None = None,
                 image_size: tuple[int, int] | None = None, title: str | None = None) -> None:
        """Show boards posed in the camera frame.

        Parameters
        ----------
        boards : sequence of ndarray, shape (N, 3)
            Each board's corner points in the camera frame (m): x right, y down, z forward.
        names : sequence of str
            One name per board (its view), for the labels.
        frustum_size : float
            Depth of the drawn camera frustum (m).
        board_shape : tuple of int, optional
            ``(cols, rows)`` of inner corners when each board's points are in row order:
            outlines then join the grid's four corners (else the points' convex hull).
        image_size : tuple of int, optional
            ``(width, height)``: the frustum gets the image's aspect (4:3 by default).
        title : str, optional
            Text above the view.
        """
        if len(boards) != len(names):
            raise ValueError(f"{len(boards)} boards for {len(names)} names: "
                             "give one name per board")
        if not (np.isfinite(frustum_size) and frustum_size > 0):
            raise ValueError(f"frustum_size must be a positive length in metres, "
                             f"got {frustum_size!r}")
        arrays = []
        for k, b in enumerate(boards):
            a = np.asarray(b, dtype=float)
            if a.ndim != 2 or a.shape[1] != 3:
                raise ValueError(f"board {k} has shape {a.shape}, expected (N, 3)")
            arrays.append(a[np.all(np.isfinite(a), axis=1)])
        self._boards = arrays
        self._names = [str(n) for n in names]
        self._frustum_size = float(frustum_size)
        self._board_shape = board_shape
        if image_size is not None:
            self._aspect = float(image_size[0]) / float(image_size[1])
        if title is not None:
            self.set_title(title)
        self._draw()

    def reset_camera(self) -> None:
        """Look at all the boards and the camera from behind and above the camera."""
        if self.gl_view is None:
            return
        pts = [np.zeros((1, 3))] + [camera_to_display(b) for b in self._boards if len(b)]
        allp = np.vstack(pts)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        centre = (lo + hi) / 2
        extent = max(float(np.linalg.norm(hi - lo)), 2 * self._frustum_size)
        self.gl_view.setCameraPosition(pos=pg.Vector(*centre), distance=1.2 * extent,
                                       elevation=20, azimuth=-115)

    # -------------------------------------------------------------- internals
    def _draw(self) -> None:
        labels, _ = short_view_labels(self._names)
        outlines = [board_outline(b, self._board_shape) for b in self._boards]
        frustum = frustum_lines(self._frustum_size, self._aspect)
        if self.gl_view is not None:
            self._draw_3d(labels, outlines, frustum)
        else:
            self._draw_2d(labels, outlines, frustum)

    def _draw_3d(self, labels: list[str], outlines: list[np.ndarray],
                 frustum: np.ndarray) -> None:
        import pyqtgraph.opengl as gl

        view = self.gl_view
        view.clear()
        everything = np.vstack([np.zeros((1, 3)), *[b for b in self._boards if len(b)]])
        disp_all = camera_to_display(everything)
        lo, hi = disp_all.min(axis=0), disp_all.max(axis=0)
        span = float(max(hi[0] - lo[0], hi[1] - lo[1], 4 * self._frustum_size))
        step = _nice_step(span / 8)
        grid = gl.GLGridItem(glOptions="translucent")
        size = step * np.ceil(1.3 * span / step)
        grid.setSize(size, size)
        grid.setSpacing(step, step)
        grid.setColor((0, 0, 0, 45))
        grid.translate((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2] - 0.05 * span)
        view.addItem(grid)
        self.caption_label.setText(f"grid squares {step:g} m, level with the lowest board; "
                                   "drag to orbit, wheel to zoom, middle-drag to pan")
        view.addItem(gl.GLLinePlotItem(pos=camera_to_display(frustum), mode="lines",
                                       color=pg.mkColor(CAMERA_COLOUR), width=2,
                                       antialias=True, glOptions="translucent"))
        axis_len = 0.7 * self._frustum_size
        for k, name in enumerate(("x", "y", "z")):
            end = np.zeros(3)
            end[k] = axis_len
            seg = camera_to_display(np.vstack([np.zeros(3), end]))
            view.addItem(gl.GLLinePlotItem(pos=seg, mode="lines", width=3, antialias=True,
                                           color=pg.mkColor(AXIS_COLOURS[k]),
                                           glOptions="translucent"))
            view.addItem(gl.GLTextItem(pos=seg[1] * 1.12, text=name,
                                       color=pg.mkColor(AXIS_COLOURS[k]),
                                       font=font(LABEL_FONT_PT, bold=True)))
        view.addItem(gl.GLTextItem(pos=np.array([0.0, 0.0, -0.45 * self._frustum_size]),
                                   text="camera", color=pg.mkColor(CAMERA_COLOUR),
                                   font=font(TICK_FONT_PT)))
        for k, (board, label, outline) in enumerate(zip(self._boards, labels, outlines,
                                                         strict=True)):
            if not len(board):
                continue
            colour = view_colour(k)
            disp = camera_to_display(board)
            ring = disp[np.append(outline, outline[0])]
            if len(outline) >= 3:
                faces = np.array([[0, i, i + 1] for i in range(1, len(outline) - 1)])
                fill = QColor(colour)
                fill.setAlphaF(0.22)
                view.addItem(gl.GLMeshItem(vertexes=disp[outline], faces=faces,
                                           color=fill, smooth=False, drawEdges=False,
                                           glOptions="translucent"))
            view.addItem(gl.GLLinePlotItem(pos=ring, mode="line_strip", width=2.5,
                                           color=colour.darker(110), antialias=True,
                                           glOptions="translucent"))
            view.addItem(gl.GLScatterPlotItem(pos=disp, size=4, color=colour.darker(125),
                                              pxMode=True, glOptions="translucent"))
            top = disp[outline][np.argmax(disp[outline][:, 2])]
            view.addItem(gl.GLTextItem(pos=top, text=label, color=colour.darker(150),
                                       font=font(TICK_FONT_PT, bold=True)))
        self.reset_camera()

    def _draw_2d(self, labels: list[str], outlines: list[np.ndarray],
                 frustum: np.ndarray) -> None:
        # (horizontal, vertical) camera axes of each projection
        for plot, (h, v) in ((self.top_plot, (0, 2)), (self.side_plot, (2, 1))):
            plot.clear()
            plot.addItem(pg.PlotDataItem(frustum[:, h], frustum[:, v], connect="pairs",
                                         pen=pg.mkPen(CAMERA_COLOUR, width=1.5),
                                         antialias=True))
            cam = pg.TextItem("camera", color=CAMERA_COLOUR, anchor=(0.5, 0.0))
            cam.setFont(font(TICK_FONT_PT))
            cam.setPos(0.0, -0.08 * self._frustum_size if v == 2 else
                       0.55 * self._frustum_size)
            plot.addItem(cam, ignoreBounds=True)
            for k, (board, label, outline) in enumerate(zip(self._boards, labels, outlines,
                                                             strict=True)):
                if not len(board):
                    continue
                colour = view_colour(k)
                ring = board[np.append(outline, outline[0])]
                plot.addItem(pg.PlotDataItem(ring[:, h], ring[:, v],
                                             pen=pg.mkPen(colour.darker(110), width=2),
                                             antialias=True))
                plot.addItem(pg.ScatterPlotItem(board[:, h], board[:, v], size=3,
                                                pen=None, brush=colour.darker(125)))
                tag = pg.TextItem(label, color=colour.darker(150), anchor=(0.5, 1.0))
                tag.setFont(font(TICK_FONT_PT, bold=True))
                centre = board[outline].mean(axis=0)
                top = board[outline][:, v].min() if v == 1 else board[outline][:, v].max()
                tag.setPos(centre[h], top)
                plot.addItem(tag, ignoreBounds=True)
            plot.autoRange(padding=0.08)


def _nice_step(x: float) -> float:
    """1, 2 or 5 times a power of ten, at least ``x``."""
    if not x > 0:
        return 0.1
    e = 10.0 ** np.floor(np.log10(x))
    return float(next(m * e for m in (1, 2, 5, 10) if m * e >= x))


__all__ = ["FALLBACK_NOTE", "Board3DView", "board_outline", "camera_to_display"]

