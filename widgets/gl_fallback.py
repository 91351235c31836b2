"""Whether OpenGL works here, the note shown when it does not, and a screenshot that
includes an OpenGL scene.

The views derived from :class:`~.view_3d.View3D` draw in 3D with ``pyqtgraph.opengl``
where a context can be made, and otherwise in 2D projections with :data:`FALLBACK_NOTE`
(or a note of their own) above them.
"""

from __future__ import annotations

from functools import cache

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


__all__ = ["FALLBACK_NOTE", "NO_GL_PLATFORMS", "opengl_available", "render_with_gl"]
