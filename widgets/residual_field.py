"""The binned residual fields of one calibration, as a Qt view: :class:`ResidualFieldView`.

Two plots side by side, from what ``core`` computed (``residual_structure.check_model``):

* **fixed in the image**: the mean residual vector in each bin of the image, drawn as an
  arrow from the bin's centre, magnified so the longest is about a bin long (the scale is
  in the title); a model that fits leaves arrows of noise, a lens model too simple leaves
  a smooth swirl or a radial pattern;
* **fixed to the board**: the height off the fitted board surface that explains each
  corner's residuals in every view, as a colour per corner on the board's grid, in
  micrometres; a bowed board fitted flat shows a dome, one fitted with its bow shows noise.

Above them, the verdict: the warning, or that the residuals look like noise. Image
coordinates: u to the right, v downward; board coordinates: x along a row of corners, y
down the columns, as the board is printed.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtWidgets import QLabel, QVBoxLayout, QWidget

from .style import label_style, set_plot_title, style_plot_item

ARROW_COLOUR = "#1f4e9c"
FRAME_COLOUR = "#9a9a9a"
HEIGHT_MAP = "RdBu"
WARN_COLOUR = "#b35c00"
GOOD_COLOUR = "#1a6e1a"


def _arrow_segments(centres: np.ndarray, vectors: np.ndarray, head: float
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Shaft and two head strokes per arrow, as ``connect="pairs"`` x, y arrays."""
    tips = centres + vectors
    length = np.linalg.norm(vectors, axis=1, keepdims=True)
    unit = np.where(length > 0, vectors / np.maximum(length, 1e-12), 0.0)
    side = np.column_stack([-unit[:, 1], unit[:, 0]])
    h = np.minimum(head, 0.4 * length)
    left = tips - h * unit + 0.5 * h * side
    right = tips - h * unit - 0.5 * h * side
    pts = np.stack([centres, tips, tips, left, tips, right], axis=1).reshape(-1, 2)
    return pts[:, 0], pts[:, 1]


class ResidualFieldView(QWidget):
    """The image-fixed and board-fixed residual fields of one calibration, and the verdict.

    Parameters
    ----------
    parent : QWidget, optional
    """

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.verdict = QLabel()
        self.verdict.setWordWrap(True)
        self.graphics = pg.GraphicsLayoutWidget(self)
        self.graphics.setBackground("w")
        self.graphics.setAntialiasing(True)
        self.image_plot: pg.PlotItem = self.graphics.addPlot(row=0, col=0)
        self.board_plot: pg.PlotItem = self.graphics.addPlot(row=0, col=1)
        for p in (self.image_plot, self.board_plot):
            p.setAspectLocked(True, ratio=1.0)
            p.setMenuEnabled(False)
            p.hideButtons()
            p.invertY(True)
        style_plot_item(self.image_plot, title="fixed in the image", x_label="u (px)",
                        y_label="v (px)")
        style_plot_item(self.board_plot, title="fixed to the board", x_label="x (mm)",
                        y_label="y (mm)")
        self._arrows = pg.PlotDataItem(connect="pairs", pen=pg.mkPen(ARROW_COLOUR, width=1.6))
        self._frame = pg.PlotDataItem(pen=pg.mkPen(FRAME_COLOUR, width=1))
        self.image_plot.addItem(self._frame)
        self.image_plot.addItem(self._arrows)
        self._heights = pg.ImageItem()
        self.board_plot.addItem(self._heights)
        self._bar = pg.ColorBarItem(colorMap=pg.colormap.get(HEIGHT_MAP, source="matplotlib"),
                                    label="height off the board (µm)", interactive=False,
                                    width=14)
        self._bar.setImageItem(self._heights, insert_in=self.board_plot)
        self.graphics.ci.layout.setColumnStretchFactor(0, 1)
        self.graphics.ci.layout.setColumnStretchFactor(1, 1)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self.verdict)
        lay.addWidget(self.graphics, 1)

    def clear(self, message: str) -> None:
        """Show no fields, and ``message`` in place of the verdict."""
        self._arrows.setData([], [])
        self._frame.setData([], [])
        self._heights.clear()
        self.verdict.setText(message)
        self.verdict.setStyleSheet(label_style(WARN_COLOUR))

    def set_fields(self, title: str, image_size: tuple[int, int], image_centres: np.ndarray,
                   image_mean_px: np.ndarray, image_count: np.ndarray,
                   board_xy_m: np.ndarray, board_height_m: np.ndarray, grid: tuple[int, int],
                   warning: str | None) -> None:
        """Show one calibration's fields.

        Parameters
        ----------
        title : str
            The calibration (method, camera), shown before the verdict.
        image_size : tuple of int
            ``(width, height)``.
        image_centres : ndarray, shape (B, 2)
            Bin centres, pixels.
        image_mean_px : ndarray, shape (B, 2)
            Mean residual per bin, pixels.
        image_count : ndarray, shape (B,)
            Residuals per bin; bins with none are not drawn.
        board_xy_m : ndarray, shape (cols * rows, 2)
            The board's corners, metres, row by row.
        board_height_m : ndarray, shape (cols * rows,)
            The height off the board at each corner, metres.
        grid : tuple of int
            ``(cols, rows)``.
        warning : str or None
            The model check's warning; None when the residuals look like noise.
        """
        c = np.asarray(image_centres, float)
        m = np.asarray(image_mean_px, float)
        n = np.asarray(image_count)
        if c.shape != m.shape or c.ndim != 2 or c.shape[1] != 2 or len(n) != len(c):
            raise ValueError("image_centres and image_mean_px must both have shape (B, 2), "
                             "image_count shape (B,)")
        cols, rows = grid
        h = np.asarray(board_height_m, float)
        xy = np.asarray(board_xy_m, float)
        if h.shape != (cols * rows,) or xy.shape != (cols * rows, 2):
            raise ValueError(f"board heights and corners must hold {cols} x {rows} corners")
        w, hgt = image_size
        self._frame.setData([0, w, w, 0, 0], [0, 0, hgt, hgt, 0])
        use = n > 0
        longest = float(np.max(np.linalg.norm(m[use], axis=1))) if use.any() else 0.0
        bin_px = float(np.min(np.diff(np.unique(c[:, 0])))) if len(np.unique(c[:, 0])) > 1 \
            else float(w)
        scale = 0.9 * bin_px / longest if longest > 0 else 1.0
        x, y = _arrow_segments(c[use], scale * m[use], 0.25 * bin_px)
        self._arrows.setData(x, y)
        set_plot_title(self.image_plot, f"fixed in the image (arrows x{scale:.0f}; longest "
                                        f"{longest:.3f} px)")
        img = 1e6 * h.reshape(rows, cols)
        lim = max(float(np.max(np.abs(img))), 1.0)
        self._heights.setImage(img.T, autoLevels=False)
        self._bar.setLevels((-lim, lim))
        step = 1e3 * (xy[1, 0] - xy[0, 0]) if cols > 1 else 1.0
        self._heights.setRect(1e3 * xy[0, 0] - step / 2, 1e3 * xy[0, 1] - step / 2,
                              step * cols, step * rows)
        set_plot_title(self.board_plot, f"fixed to the board (largest {lim:.0f} µm)")
        if warning:
            self.verdict.setText(f"<b>{title}</b>: {warning}")
            self.verdict.setStyleSheet(label_style(WARN_COLOUR))
        else:
            self.verdict.setText(f"<b>{title}</b>: the residuals look like noise, across the "
                                 "image and across the board: the model fits")
            self.verdict.setStyleSheet(label_style(GOOD_COLOUR))
