"""A camera drawn as its viewing frustum, for the 3D views.

:func:`frustum_lines` gives the frustum in the camera's own frame (x right, y down, z
forward); :func:`frustum_in_world` poses it in a world frame. A small triangle on the far
rectangle's top edge shows which way is up in the image.
"""

from __future__ import annotations

import numpy as np


def frustum_lines(size: float, aspect: float) -> np.ndarray:
    """The camera's frustum as line segments in the camera frame.

    Parameters
    ----------
    size : float
        Depth of the far rectangle (m).
    aspect : float
        Image width over height.

    Returns
    -------
    ndarray, shape (2 * S, 3)
        Segment end points, pairwise: the four edges from the centre, the far rectangle
        and a small triangle on its top (image up, camera -y) edge.
    """
    hh = 0.375 * size
    hw = hh * aspect
    c = np.array([[-hw, -hh, size], [hw, -hh, size], [hw, hh, size], [-hw, hh, size]])
    o = np.zeros(3)
    segments = [(o, p) for p in c] + [(c[k], c[(k + 1) % 4]) for k in range(4)]
    tip = np.array([0.0, -hh - 0.45 * hh, size])
    segments += [(c[0] * [0.35, 1, 1], tip), (tip, c[1] * [0.35, 1, 1])]
    return np.array([p for seg in segments for p in seg])


def frustum_in_world(centre: np.ndarray, R_cam_world: np.ndarray, depth: float,
                     aspect: float = 4.0 / 3.0) -> np.ndarray:
    """A camera's frustum posed in the world, as line segments.

    Parameters
    ----------
    centre : ndarray, shape (3,)
        The camera's centre in the world.
    R_cam_world : ndarray, shape (3, 3)
        World to camera rotation: its rows are the camera's x (right), y (down) and z
        (forward) axes in the world.
    depth : float
        Depth of the far rectangle, in world units.
    aspect : float
        Image width over height.

    Returns
    -------
    ndarray, shape (2 * S, 3)
        Segment end points, pairwise, in the world (see :func:`frustum_lines`).
    """
    R = np.asarray(R_cam_world, dtype=float).reshape(3, 3)
    return frustum_lines(depth, aspect) @ R + np.asarray(centre, dtype=float).reshape(3)


__all__ = ["frustum_in_world", "frustum_lines"]
