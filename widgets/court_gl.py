"""The court view in 3D: :func:`draw_scene_gl` draws a :class:`~.court_scene.CourtScene`
on a ``pyqtgraph.opengl`` view, :func:`show_current_gl` moves the ball of the current
frame and :func:`preset_gl` moves the viewpoint.

``pyqtgraph.opengl`` (and PyOpenGL) are imported when drawing: this module is only used
once :func:`~.gl_fallback.opengl_available` has said yes.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtGui import QColor

from .court_colours import (
    BALL_COLOUR,
    CAMERA_COLOUR,
    COURT_COLOUR_3D,
    IN_COLOUR,
    LINE_COLOUR,
    NET_COLOUR,
    OUT_COLOUR,
    SURROUND_COLOUR_3D,
)
from .court_scene import FRUSTUM_DEPTH_M, CourtScene
from .frustum import frustum_in_world
from .style import TICK_FONT_PT, font

SKY_COLOUR = "#dfe6ee"
MOUSE_HINT = "drag: orbit · wheel: zoom · middle- or Ctrl-drag: pan"


def draw_scene_gl(view, scene: CourtScene, start: np.ndarray, rgba: np.ndarray) -> list:
    """Draw ``scene`` on ``view`` (a GLViewWidget), replacing what it showed.

    Parameters
    ----------
    view : pyqtgraph.opengl.GLViewWidget
    scene : CourtScene
    start : ndarray of int, shape (S,)
        The path segments drawn (:meth:`CourtScene.path_segments`).
    rgba : ndarray, shape (S, 4)
        Their colours.

    Returns
    -------
    list
        The items of the current ball (its drop line, shadow, edge and ball), hidden, for
        :func:`show_current_gl`.
    """
    import pyqtgraph.opengl as gl
    from OpenGL import GL

    flat = {GL.GL_DEPTH_TEST: False, GL.GL_BLEND: True, GL.GL_CULL_FACE: False,
            "glBlendFunc": (GL.GL_SRC_ALPHA, GL.GL_ONE_MINUS_SRC_ALPHA)}
    view.clear()
    order = iter(range(-100, 100))

    def add(item, depth: int | None = None) -> None:
        item.setDepthValue(next(order) if depth is None else depth)
        view.addItem(item)

    def quad(lo: np.ndarray, hi: np.ndarray, colour: str) -> gl.GLMeshItem:
        v = np.array([[lo[0], lo[1], 0], [hi[0], lo[1], 0], [hi[0], hi[1], 0],
                      [lo[0], hi[1], 0]], dtype=float)
        return gl.GLMeshItem(vertexes=v, faces=np.array([[0, 1, 2], [0, 2, 3]]),
                             color=QColor(colour), smooth=False, glOptions=flat)

    # The ground and its lines are drawn first without depth test: nothing lies under
    # them, and a shared depth would make them flicker (z-fighting).
    add(quad(*scene.surround_box(), SURROUND_COLOUR_3D))
    add(quad(*scene.court_box(), COURT_COLOUR_3D))
    for a in scene.lines:
        a = a[np.all(np.isfinite(a), axis=1)]
        if len(a) >= 3:
            faces = np.array([[0, i, i + 1] for i in range(1, len(a) - 1)])
            add(gl.GLMeshItem(vertexes=a, faces=faces, color=QColor(LINE_COLOUR),
                              smooth=False, glOptions=flat))
            ring = np.vstack([a, a[:1]])
        else:
            ring = a
        if len(ring) >= 2:
            add(gl.GLLinePlotItem(pos=ring, mode="line_strip", width=1.5,
                                  color=QColor(LINE_COLOUR), antialias=True, glOptions=flat))
    if len(scene.net) >= 2:
        net = scene.net
        ok = np.all(np.isfinite(net), axis=1)
        faces, verts = [], []
        for i in np.flatnonzero(ok[:-1] & ok[1:]):
            a, b = net[i], net[i + 1]
            k = len(verts)
            verts += [a, b, [b[0], b[1], 0.0], [a[0], a[1], 0.0]]
            faces += [[k, k + 1, k + 2], [k, k + 2, k + 3]]
        if faces:
            add(gl.GLMeshItem(vertexes=np.array(verts, float), faces=np.array(faces),
                              color=QColor(20, 20, 20, 70), smooth=False,
                              glOptions="translucent"), depth=10)
        add(gl.GLLinePlotItem(pos=net, mode="line_strip", width=3, color=QColor(NET_COLOUR),
                              antialias=True, glOptions="translucent"), depth=11)
    for k, (c, R) in enumerate(scene.cameras):
        add(gl.GLLinePlotItem(pos=frustum_in_world(c, R, FRUSTUM_DEPTH_M), mode="lines",
                              width=2, color=QColor(CAMERA_COLOUR), antialias=True,
                              glOptions="translucent"), depth=12)
        add(gl.GLTextItem(pos=c + np.array([0.0, 0.0, 0.35]), text=f"camera {k + 1}",
                          color=QColor(CAMERA_COLOUR), font=font(TICK_FONT_PT)), depth=13)
    if len(start):
        seg = np.empty((2 * len(start), 3))
        seg[0::2], seg[1::2] = scene.path[start], scene.path[start + 1]
        colours = np.repeat(rgba, 2, axis=0)
        # The path is always visible: a dark edge, then its speed colour, on top.
        add(gl.GLLinePlotItem(pos=seg, mode="lines", width=6, color=(0.08, 0.08, 0.08, 0.85),
                              antialias=True, glOptions=flat), depth=20)
        add(gl.GLLinePlotItem(pos=seg, mode="lines", width=3.5, color=colours,
                              antialias=True, glOptions=flat), depth=21)
    if len(scene.bounces):
        b = scene.bounces.copy()
        cols = np.array([QColor(IN_COLOUR if i else OUT_COLOUR).getRgbF()[:4]
                         for i in scene.bounce_in])
        add(gl.GLScatterPlotItem(pos=b, size=19, color=(1, 1, 1, 1), pxMode=True,
                                 glOptions=flat), depth=30)
        add(gl.GLScatterPlotItem(pos=b, size=13, color=cols, pxMode=True,
                                 glOptions=flat), depth=31)
    drop = gl.GLLinePlotItem(pos=np.zeros((2, 3)), mode="lines", width=1.5,
                             color=(0.1, 0.1, 0.1, 0.9), antialias=True, glOptions=flat)
    shadow = gl.GLScatterPlotItem(pos=np.zeros((1, 3)), size=9, color=(0, 0, 0, 0.6),
                                  pxMode=True, glOptions=flat)
    edge = gl.GLScatterPlotItem(pos=np.zeros((1, 3)), size=22, color=(0.05, 0.05, 0.05, 1),
                                pxMode=True, glOptions=flat)
    ball = gl.GLScatterPlotItem(pos=np.zeros((1, 3)), size=16,
                                color=QColor(BALL_COLOUR).getRgbF()[:4], pxMode=True,
                                glOptions=flat)
    for depth, item in enumerate((drop, shadow, edge, ball), start=40):
        add(item, depth=depth)
    return [drop, shadow, edge, ball]


def show_current_gl(items: list, p: np.ndarray | None) -> None:
    """Put the current ball's items (from :func:`draw_scene_gl`) at ``p``, or hide them."""
    if not items:
        return
    drop, shadow, edge, ball = items
    for item in items:
        item.setVisible(p is not None)
    if p is not None:
        ground = np.array([p[0], p[1], 0.0])
        drop.setData(pos=np.vstack([p, ground]))
        shadow.setData(pos=ground[None, :])
        edge.setData(pos=p[None, :])
        ball.setData(pos=p[None, :])


def preset_gl(view, scene: CourtScene, name: str, t: np.ndarray | None) -> None:
    """Move the camera of ``view`` to preset ``name`` (``t``: the point of "line")."""
    lo, hi = scene.surround_box()
    clo, chi = scene.court_box()
    centre = (lo + hi) / 2
    if name == "line":
        view.setCameraPosition(pos=pg.Vector(float(t[0]), float(t[1]), 0.0), elevation=35.0,
                               azimuth=scene.line_azimuth(t), distance=2.2)
        return
    if name == "broadcast":    # the court and a little of the run-off, from behind
        elev, azim, look = 24.0, 180.0, np.array([centre[0] - 2.0, centre[1], 0.0])
        box_lo, box_hi = clo - [2.0, 1.0], chi + [2.0, 1.0]
    elif name == "top":
        elev, azim, look = 90.0, -90.0, np.array([centre[0], centre[1], 0.0])
        box_lo, box_hi = lo, hi
    else:
        elev, azim, look = 8.0, -90.0, np.array([centre[0], centre[1], 1.2])
        box_lo, box_hi = clo - [0.5, 0.0], chi + [0.5, 0.0]
    corners = np.array([[x, y, 0.0] for x in (box_lo[0], box_hi[0])
                        for y in (box_lo[1], box_hi[1])])
    dist = fit_distance(view, look, elev, azim, corners)
    view.setCameraPosition(pos=pg.Vector(*look), elevation=elev, azimuth=azim, distance=dist)


def fit_distance(view, look: np.ndarray, elev: float, azim: float,
                 points: np.ndarray) -> float:
    """The smallest camera distance (m) at which ``points`` (N, 3) are all in the picture
    of ``view``, looking at ``look`` from elevation ``elev`` and azimuth ``azim`` (deg)."""
    aspect = max(view.width(), 1) / max(view.height(), 1)
    tan_x = np.tan(np.radians(0.5 * view.opts["fov"]))   # horizontal
    tan_y = tan_x / aspect
    e, a = np.radians(elev), np.radians(azim)
    back = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    fwd = -back
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    if np.linalg.norm(right) < 1e-6:          # straight down: right follows azimuth
        right = np.array([-np.sin(a), np.cos(a), 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    dist = 1.0
    while dist < 1e4:
        d = points - (look + dist * back)
        z = d @ fwd
        if np.all(z > 0) and np.all(np.abs(d @ right) <= 0.97 * tan_x * z) and \
                np.all(np.abs(d @ up) <= 0.95 * tan_y * z):
            return dist
        dist *= 1.03
    return dist


__all__ = ["MOUSE_HINT", "SKY_COLOUR", "draw_scene_gl", "fit_distance", "preset_gl",
           "show_current_gl"]
