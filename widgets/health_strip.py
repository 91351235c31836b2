"""The tracking health of every frame as a thin timeline: :class:`HealthStrip`.

One colour per frame (see :data:`LEGEND`): tracked, no ball, one camera lost the ball,
high reprojection error, dropped frame; bounces are ticks on top and the current frame is
a cursor. Click or drag to go to a frame (:attr:`HealthStrip.frameClicked`); hover for the
status of the frame under the mouse.

When there are more frames than pixels, each pixel column shows the *worst* status of the
frames it covers, so that a short gap is never hidden inside a clean stretch.
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QEvent, QPointF, QRect, QRectF, QSize, Qt, Signal
from PySide6.QtGui import QColor, QHelpEvent, QImage, QMouseEvent, QPainter, QPen, QPolygonF
from PySide6.QtWidgets import QSizePolicy, QToolTip, QWidget

from .style import PALETTE

#: Status code -> (colour, what it means).
LEGEND: dict[int, tuple[str, str]] = {
    0: ("#2ca02c", "tracked"),
    1: ("#d4d4d4", "no ball"),
    2: (PALETTE.warning, "one camera lost the ball"),
    3: ("#e8491d", "high reprojection error"),
    4: ("#8e44ad", "dropped frame"),
}
#: Which status wins a pixel column that covers several frames (higher wins): a problem
#: over a clean track over no ball.
SEVERITY: dict[int, int] = {1: 0, 0: 1, 4: 2, 2: 3, 3: 4}
BOUNCE_COLOUR = "#111111"
CURSOR_COLOUR = "#000000"
STRIP_HEIGHT_PX = 22

_LUT = np.array([QColor(LEGEND[k][0]).rgb() for k in range(len(LEGEND))], dtype=np.uint32)
_RANK = np.array([SEVERITY[k] for k in range(len(LEGEND))], dtype=np.uint8)
_BY_RANK = np.argsort(_RANK).astype(np.uint8)          # rank -> status code


class HealthStrip(QWidget):
    """A timeline of per-frame tracking status, with bounce ticks and a cursor.

    Parameters
    ----------
    parent : QWidget, optional

    Signals
    -------
    frameClicked(int)
        The frame under the mouse when pressed, and each new frame while dragging.
    """

    frameClicked = Signal(int)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setMouseTracking(True)
        self.setMinimumHeight(STRIP_HEIGHT_PX)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Fixed)
        self._status = np.zeros(0, dtype=np.uint8)
        self._image = QImage()                 # one pixel per frame (or per column)
        self._image_width = -1                 # the widget width the image was made for
        self._bounces: list[int] = []
        self._current = -1
        self._last_emitted = -1

    def sizeHint(self) -> QSize:
        return QSize(600, STRIP_HEIGHT_PX)

    # ------------------------------------------------------------------ data
    @property
    def n_frames(self) -> int:
        """How many frames the strip shows."""
        return len(self._status)

    def set_status(self, status: np.ndarray, bounce_frames: list[int] | None = None) -> None:
        """Show the status of every frame.

        Parameters
        ----------
        status : ndarray of uint8, shape (n_frames,)
            One code of :data:`LEGEND` per frame.
        bounce_frames : list of int, optional
            Frames with a bounce, ticked on top.
        """
        s = np.asarray(status).reshape(-1)
        if len(s) and (s.min() < 0 or s.max() >= len(LEGEND)):
            bad = sorted(set(np.unique(s[(s < 0) | (s >= len(LEGEND))]).tolist()))
            raise ValueError(f"unknown status codes {bad}: use {sorted(LEGEND)}")
        self._status = s.astype(np.uint8)
        self._bounces = [int(f) for f in (bounce_frames or []) if 0 <= int(f) < len(s)]
        self._image_width = -1
        self.update()

    def set_current(self, frame: int) -> None:
        """Draw the cursor at ``frame`` (a frame outside the strip hides it).

        Parameters
        ----------
        frame : int
        """
        self._current = int(frame)
        self.update()

    def frame_at(self, x: float) -> int:
        """The frame under widget x coordinate ``x`` (clamped to the strip), -1 if empty.

        Parameters
        ----------
        x : float
            Pixels from the widget's left edge.

        Returns
        -------
        int
        """
        n = len(self._status)
        if n == 0:
            return -1
        return int(np.clip(np.floor(x / max(self.width(), 1) * n), 0, n - 1))

    def frame_x(self, frame: float) -> float:
        """The widget x coordinate of the centre of ``frame``.

        Parameters
        ----------
        frame : float

        Returns
        -------
        float
        """
        return (frame + 0.5) * self.width() / max(len(self._status), 1)

    # -------------------------------------------------------------- internals
    def _column_image(self) -> QImage:
        """The strip as a one-row image, one pixel per frame or per column if fewer."""
        width = self.width()
        if self._image_width == width and not self._image.isNull():
            return self._image
        n = len(self._status)
        if n > width > 0:                      # worst status of the frames in each column
            edges = (np.arange(width) * n) // width
            ranks = np.maximum.reduceat(_RANK[self._status], edges)
            codes = _BY_RANK[ranks]
        else:
            codes = self._status
        pixels = np.ascontiguousarray(_LUT[codes].reshape(1, -1))
        image = QImage(pixels.data, pixels.shape[1], 1, 4 * pixels.shape[1],
                       QImage.Format.Format_RGB32)
        self._image = image.copy()             # own the pixels
        self._image_width = width
        return self._image

    def paintEvent(self, event) -> None:
        p = QPainter(self)
        p.fillRect(self.rect(), QColor("#f4f4f4"))
        if not len(self._status):
            p.end()
            return
        p.setRenderHint(QPainter.RenderHint.SmoothPixmapTransform, False)
        p.drawImage(QRect(0, 0, self.width(), self.height()), self._column_image())
        p.setRenderHint(QPainter.RenderHint.Antialiasing)
        h = self.height()
        size = max(4.0, 0.36 * h)
        p.setPen(QPen(QColor("white"), 1))
        p.setBrush(QColor(BOUNCE_COLOUR))
        for f in self._bounces:
            x = self.frame_x(f)
            p.drawPolygon(QPolygonF([QPointF(x - 0.6 * size, -0.5), QPointF(x + 0.6 * size, -0.5),
                                     QPointF(x, size)]))
        if 0 <= self._current < len(self._status):
            # A hollow bracket round the current frame, so that its status stays visible.
            x = self.frame_x(self._current)
            half = max(3.0, 0.5 * self.width() / len(self._status) + 2.0)
            p.setBrush(Qt.BrushStyle.NoBrush)
            for colour, width in (("white", 4.0), (CURSOR_COLOUR, 2.0)):
                p.setPen(QPen(QColor(colour), width))
                p.drawRect(QRectF(x - half, 1.0, 2 * half, h - 2.0))
        p.end()

    def _emit_at(self, x: float) -> None:
        frame = self.frame_at(x)
        if frame >= 0 and frame != self._last_emitted:
            self._last_emitted = frame
            self.frameClicked.emit(frame)

    def mousePressEvent(self, event: QMouseEvent) -> None:
        if event.button() == Qt.MouseButton.LeftButton:
            self._last_emitted = -1
            self._emit_at(event.position().x())
            event.accept()
        else:
            super().mousePressEvent(event)

    def mouseMoveEvent(self, event: QMouseEvent) -> None:
        if event.buttons() & Qt.MouseButton.LeftButton:
            self._emit_at(event.position().x())
            event.accept()
        else:
            super().mouseMoveEvent(event)

    def tooltip_text(self, x: float) -> str:
        """What the tooltip says at widget x coordinate ``x``.

        Parameters
        ----------
        x : float

        Returns
        -------
        str
            The frame and its status and, when the pixel column covers several frames,
            the worst status among them.
        """
        frame = self.frame_at(x)
        if frame < 0:
            return ""
        text = f"frame {frame}: {LEGEND[int(self._status[frame])][1]}"
        n, width = len(self._status), max(self.width(), 1)
        if n > width:
            col = min(int(x), width - 1)
            a, b = (col * n) // width, max(((col + 1) * n) // width, (col * n) // width + 1)
            worst = int(_BY_RANK[_RANK[self._status[a:b]].max()])
            if worst != int(self._status[frame]):
                text += f"\nframes {a}-{b - 1}: {LEGEND[worst][1]}"
        if frame in self._bounces:
            text += "\nbounce"
        return text

    def event(self, event: QEvent) -> bool:
        if event.type() == QEvent.Type.ToolTip and isinstance(event, QHelpEvent):
            text = self.tooltip_text(event.pos().x())
            if text:
                QToolTip.showText(event.globalPos(), text, self)
            else:
                QToolTip.hideText()
            return True
        return super().event(event)


__all__ = ["LEGEND", "SEVERITY", "HealthStrip"]
