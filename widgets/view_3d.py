"""What the 3D views share: :class:`View3D`, a scene in 3D with OpenGL where it works and
in 2D projections elsewhere, under a title and a note that says which.

:class:`~.board_3d_view.Board3DView`, :class:`~.court_3d_view.Court3DView` and
:class:`~.network_view.NetworkView` derive from it. The widget is, top to bottom:

- :attr:`View3D.title_label`, hidden when the view has no title;
- :attr:`View3D.note_label`, hidden while it is empty: the fallback note (:data:`FALLBACK_NOTE`)
  and whatever else the view must say about what it shows;
- :attr:`View3D.body`, a row holding the OpenGL view (:attr:`View3D.gl_view`) or the
  projections (:attr:`View3D.graphics`), and whatever the view puts beside them;
- the footers the view adds (a caption, a legend).
"""

from __future__ import annotations

import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtGui import QImage
from PySide6.QtWidgets import QHBoxLayout, QLabel, QVBoxLayout, QWidget

from .gl_fallback import FALLBACK_NOTE, opengl_available, render_with_gl
from .style import (
    PALETTE,
    TICK_FONT_PT,
    TITLE_FONT_PT,
    font,
    label_style,
    style_plot_item,
    style_projection_plot,
)

GL_MIN_SIZE = (200, 150)


class View3D(QWidget):
    """The frame of a 3D view: title, note, the OpenGL view or its 2D projections, footers.

    A subclass builds its body in its ``__init__``: when :meth:`opengl_wanted`, the OpenGL
    view with :meth:`add_gl_view`, else the projections with :meth:`add_graphics` and
    :meth:`add_projection`; then it says which is shown with :meth:`show_3d`.

    Parameters
    ----------
    parent : QWidget, optional
    prefer_3d : bool
        False shows the 2D projections even where OpenGL works.
    title : str, optional
        Text above the view; None shows no title.
    """

    def __init__(self, parent: QWidget | None = None, *, prefer_3d: bool = True,
                 title: str | None = None) -> None:
        super().__init__(parent)
        self._prefer_3d = bool(prefer_3d)
        self._gl_ok: bool | None = None
        self._is_3d = False
        self.gl_view = None
        self.graphics: pg.GraphicsLayoutWidget | None = None
        self.title_label = QLabel(title or "", self)
        self.title_label.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.title_label.setFont(font(TITLE_FONT_PT))
        self.title_label.setStyleSheet(label_style(PALETTE.text))
        self.title_label.setVisible(title is not None)
        self.note_label = QLabel("", self)
        self.note_label.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.note_label.setFont(font(TICK_FONT_PT, italic=True))
        self.note_label.setWordWrap(True)
        # under a title the note needs no room above it
        self.note_label.setStyleSheet(label_style(
            PALETTE.note_text, "0px 4px 4px 4px" if title is not None else "4px"))
        self.note_label.setVisible(False)
        self.body = QWidget(self)
        self.body_layout = QHBoxLayout(self.body)
        self.body_layout.setContentsMargins(0, 0, 0, 0)
        self.body_layout.setSpacing(0)
        self._layout = QVBoxLayout(self)
        self._layout.setContentsMargins(0, 0, 0, 0)
        self._layout.setSpacing(0)
        self._layout.addWidget(self.title_label)
        self._layout.addWidget(self.note_label)
        self._layout.addWidget(self.body, 1)

    @property
    def is_3d(self) -> bool:
        """True when the OpenGL 3D view is shown, False for the 2D projections."""
        return self._is_3d

    # ------------------------------------------------------------ building
    def opengl_wanted(self) -> bool:
        """Whether to draw in 3D: asked for, and OpenGL works in this process."""
        if self._gl_ok is None:
            self._gl_ok = self._prefer_3d and opengl_available()
        return self._gl_ok

    def add_gl_view(self, background: str, *, index: int = -1):
        """Make the OpenGL view (:attr:`gl_view`) and put it in the body.

        Parameters
        ----------
        background : str
            The scene's background colour.
        index : int
            Its place in the body's row (-1: last).

        Returns
        -------
        pyqtgraph.opengl.GLViewWidget
        """
        # pyqtgraph.opengl imports PyOpenGL, which may fail where OpenGL does not work:
        # imported only once the check has passed.
        import pyqtgraph.opengl as gl

        self.gl_view = gl.GLViewWidget(self.body)
        self.gl_view.setBackgroundColor(background)
        self.gl_view.setMinimumSize(*GL_MIN_SIZE)
        self.body_layout.insertWidget(index, self.gl_view, 1)
        return self.gl_view

    def add_graphics(self, *, antialias: bool = True) -> pg.GraphicsLayoutWidget:
        """Make the 2D graphics (:attr:`graphics`) that hold the projections, in the body.

        Parameters
        ----------
        antialias : bool
            Smooth lines (off for views that draw many thousand marks).

        Returns
        -------
        pyqtgraph.GraphicsLayoutWidget
        """
        self.graphics = pg.GraphicsLayoutWidget(self.body)
        self.graphics.setBackground(PALETTE.background)
        if antialias:
            self.graphics.setAntialiasing(True)
        self.body_layout.addWidget(self.graphics, 1)
        return self.graphics

    def add_projection(self, row: int, col: int, *, title: str = "", x_label: str = "",
                       y_label: str = "", grid_alpha: float = 0.15) -> pg.PlotItem:
        """A 2D projection of the scene in :attr:`graphics`: equal axes, a light grid.

        Parameters
        ----------
        row, col : int
            Its cell in the graphics' layout.
        title, x_label, y_label : str
            Put the units in the labels, "x, right (m)".
        grid_alpha : float

        Returns
        -------
        pyqtgraph.PlotItem
        """
        if self.graphics is None:
            raise RuntimeError("add_graphics() first: the projections live in its layout")
        plot = self.graphics.addPlot(row=row, col=col)
        style_plot_item(plot, title=title, x_label=x_label, y_label=y_label)
        style_projection_plot(plot, grid_alpha=grid_alpha)
        return plot

    def add_footer(self, widget: QWidget) -> None:
        """Put ``widget`` under the body (a caption, a legend)."""
        self._layout.addWidget(widget)

    def show_3d(self, on: bool) -> None:
        """Show the OpenGL view (True) or the projections (False), whichever exist."""
        self._is_3d = bool(on) and self.gl_view is not None
        if self.gl_view is not None:
            self.gl_view.setVisible(self._is_3d)
        if self.graphics is not None:
            self.graphics.setVisible(not self._is_3d)

    # ---------------------------------------------------------------- text
    def set_title(self, text: str) -> None:
        """Show ``text`` above the view."""
        self.title_label.setText(text)
        self.title_label.setVisible(True)

    def set_note(self, text: str) -> None:
        """Show ``text`` under the title; an empty text hides the note."""
        self.note_label.setText(text)
        self.note_label.setVisible(bool(text))

    # ------------------------------------------------------------ pictures
    def render_image(self) -> QImage:
        """The widget as an image, with the OpenGL scene read from its framebuffer.

        Returns
        -------
        QImage
            (``QWidget.grab`` alone may leave the OpenGL area black.)
        """
        return render_with_gl(self, self.gl_view if self._is_3d else None)


__all__ = ["FALLBACK_NOTE", "View3D"]
