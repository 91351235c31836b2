"""A 3D network on a ``pyqtgraph.opengl`` view: :func:`draw_network_gl` draws it,
:func:`show_links_gl` (re)draws its links and :func:`pick_gl` finds the node under a
pixel.

The scene is centred on the network's bounding box (OpenGL works in single precision).
``pyqtgraph.opengl`` is imported when drawing: this module is only used once
:func:`~.gl_fallback.opengl_available` has said yes.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtGui import QColor

from .network_picture import (
    BEACON_COLOUR,
    LINK_COLOUR,
    NODE_COLOUR,
    UNLOCALIZED_COLOUR,
    VIRTUAL_COLOUR,
    NetworkPicture,
    path_colour,
    segment_pairs,
)

PICK_RADIUS_PX = 8.0


def network_centre(picture: NetworkPicture) -> np.ndarray:
    """The centre of the network's bounding box, shape (3,): the scene's origin."""
    pos = picture.positions
    return (pos.min(axis=0) + pos.max(axis=0)) / 2


def draw_network_gl(view, picture: NetworkPicture, plain: np.ndarray, unloc: np.ndarray,
                    bins: list[np.ndarray], bin_colours: list[QColor]):
    """Draw ``picture`` (3D) on ``view``, replacing what it showed, with its links empty.

    Parameters
    ----------
    view : pyqtgraph.opengl.GLViewWidget
    picture : NetworkPicture
    plain, unloc : ndarray of int
        The localized and the unlocalized unknown nodes drawn.
    bins : list of ndarray of int
        The nodes of each error colour bin, and ``bin_colours`` the bins' colours.
    bin_colours : list of QColor

    Returns
    -------
    pyqtgraph.opengl.GLLinePlotItem
        The links' item, for :func:`show_links_gl`.
    """
    import pyqtgraph.opengl as gl

    view.clear()
    c = network_centre(picture)
    pos = picture.positions - c
    est = picture.estimates - c
    span = float(np.max(picture.positions.max(axis=0) - picture.positions.min(axis=0)))
    grid = gl.GLGridItem(glOptions="translucent")
    step = 10.0 ** np.floor(np.log10(max(span, 1e-6) / 5))
    grid.setSize(span, span)
    grid.setSpacing(step, step)
    grid.setColor((0, 0, 0, 40))
    grid.translate(0, 0, float(pos[:, 2].min()))
    view.addItem(grid)
    links_item = gl.GLLinePlotItem(pos=np.zeros((0, 3)), mode="lines",
                                   color=tuple(v / 255 for v in LINK_COLOUR), width=1,
                                   glOptions="translucent")
    view.addItem(links_item)
    for k, path in enumerate(picture.paths):
        view.addItem(gl.GLLinePlotItem(pos=np.asarray(path) - c, mode="line_strip",
                                       color=pg.mkColor(path_colour(k)), width=1.5,
                                       antialias=True, glOptions="translucent"))
    segs, cols = [], []
    for idx, colour in zip(bins, bin_colours, strict=True):
        if len(idx):
            segs.append(segment_pairs(pos[idx], est[idx]))
            cols.append(np.tile(colour.getRgbF(), (2 * len(idx), 1)))
    if segs:
        view.addItem(gl.GLLinePlotItem(pos=np.vstack(segs), color=np.vstack(cols),
                                       mode="lines", width=2, antialias=True,
                                       glOptions="translucent"))
    marks = ((pos[plain], NODE_COLOUR, 5), (pos[picture.is_beacon], BEACON_COLOUR, 11),
             (pos[unloc], UNLOCALIZED_COLOUR, 9))
    vb = picture.virtual_beacons
    if vb is not None and len(vb):
        marks += ((np.asarray(vb) - c, VIRTUAL_COLOUR, 5),)
    for p, colour, size in marks:
        if len(p):
            view.addItem(gl.GLScatterPlotItem(pos=p, color=pg.mkColor(colour).getRgbF(),
                                              size=size, pxMode=True,
                                              glOptions="translucent"))
    view.setCameraPosition(pos=pg.Vector(0, 0, 0), distance=1.9 * span, elevation=24,
                           azimuth=-60)
    return links_item


def show_links_gl(links_item, picture: NetworkPicture, links: np.ndarray) -> None:
    """Draw ``links`` (node index pairs, shape (E, 2)) on the item of
    :func:`draw_network_gl`."""
    pos = picture.positions - network_centre(picture)
    seg = segment_pairs(pos[links[:, 0]], pos[links[:, 1]]) if len(links) else np.zeros((0, 3))
    links_item.setData(pos=seg)


def pick_gl(view, picture: NetworkPicture, x: float, y: float) -> int:
    """The node nearest to widget pixel (x, y) on ``view``, or -1 beyond
    :data:`PICK_RADIUS_PX`."""
    w, h = view.width(), view.height()
    m = view.projectionMatrix((0, 0, w, h), (0, 0, w, h)) * view.viewMatrix()
    mat = np.array(m.data(), dtype=float).reshape(4, 4).T
    p = np.column_stack([picture.positions - network_centre(picture),
                         np.ones(len(picture.positions))])
    clip = p @ mat.T
    front = clip[:, 3] > 1e-9
    ndc = clip[:, :2] / np.where(front, clip[:, 3], 1.0)[:, None]
    px = np.column_stack([(ndc[:, 0] + 1) / 2 * w, (1 - ndc[:, 1]) / 2 * h])
    d = np.hypot(px[:, 0] - x, px[:, 1] - y)
    d[~front] = np.inf
    i = int(np.argmin(d))
    return i if d[i] <= PICK_RADIUS_PX else -1


__all__ = ["PICK_RADIUS_PX", "draw_network_gl", "network_centre", "pick_gl", "show_links_gl"]
