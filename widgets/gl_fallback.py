"""What the OpenGL views share: whether OpenGL works here, the note shown when it does not,
the look of their 2D projections, and a screenshot that includes the GL scene.

:class:`~.board_3d_view.Board3DView`, :class:`~.court_3d_view.Court3DView` and
:class:`~.network_view.NetworkView` draw in 3D with ``pyqtgraph.opengl`` where a context
can be made, and otherwise in 2D projections with :data:`FALLBACK_NOTE` above them.
"""

from __future__ import annotations

from functools import cache

import pyqtgraph as pg
from PySide6.QtCore import QPoint, QRect
from PySide6.QtGui import QGuiApplication, QImage, QOffscreenSurface, QOpenGLContext, QPainter
from PySide6.QtWidgets import QWidget

FALLBACK_NOTE = "3D view unavailable (no OpenGL): showing top and side views"
NO_GL_PLATFORMS = frozenset({"offscreen", "minimal"})


@cache
def _gl_context_works() -> bool:
    try:
        import pyqtgraph.opengl  # noqa: F401  (PyOpenGL present and importable)
    except Exception:
        return False
    context = QOpenGLContext()
    if not context.create() or not context.isValid():
        return False
    surface = QOffscreenSurface()
    surface.setFormat(context.format())
    surface.create()
    current = surface.isValid() and context.makeCurrent(surface)
    if current:
        context.doneCurrent()
    surface.destroy()
    return bool(current) and context.format().majorVersion() >= 2


def opengl_available() -> bool:
    """Whether this process can draw with OpenGL (and so show the 3D view).

    False on the offscreen and minimal platforms without trying; elsewhere, True when an
    OpenGL 2+ context can be created and made current.

    Returns
    -------
    bool
    """
    if QGuiApplication.instance() is None:
        return False
    if QGuiApplication.platformName() in NO_GL_PLATFORMS:
        return False
    return _gl_context_works()


def style_projection_plot(plot: pg.PlotItem, grid_alpha: float = 0.15) -> None:
    """A 2D projection of a 3D scene: equal aspect, a light grid, no context menu."""
    plot.setAspectLocked(True, ratio=1.0)
    plot.setMenuEnabled(False)
    plot.hideButtons()
    plot.showGrid(x=True, y=True, alpha=grid_alpha)


def render_with_gl(widget: QWidget, gl_view: QWidget | None) -> QImage:
    """``widget`` as an image with the OpenGL scene of ``gl_view`` read from its
    framebuffer (``QWidget.grab`` alone may leave the OpenGL area black).

    ``gl_view`` is a descendant of ``widget``, or None.
    """
    image = widget.grab().toImage()
    if gl_view is not None:
        scene = gl_view.grabFramebuffer()
        painter = QPainter(image)
        painter.drawImage(QRect(gl_view.mapTo(widget, QPoint(0, 0)), gl_view.size()), scene)
        painter.end()
    return image
