"""The relative pose and the rectification of two exported cameras (OpenCV and ROS pairs,
Kalibr's chain)."""

from __future__ import annotations

import numpy as np

from ...calibration.rectify import rectify
from ...errors import CourtsideError
from ...geometry.camera import CameraModel
from ...geometry.rig import PosedCamera, Rig
from .cameras import Posed


def relative_pose(a: Posed, b: Posed) -> tuple[np.ndarray, np.ndarray]:
    """Pose of camera ``b`` from camera ``a``: ``x_b = R x_a + T``.

    Parameters
    ----------
    a, b : Posed

    Returns
    -------
    R : ndarray, shape (3, 3)
    T : ndarray, shape (3,)
    """
    R = b.R_cam_world @ a.R_cam_world.T
    return R, b.t_cam_world - R @ a.t_cam_world


def stereo_pair(cameras: tuple[Posed, ...], fmt: str) -> tuple[Posed, Posed]:
    """The two cameras of a stereo export.

    Parameters
    ----------
    cameras : tuple of Posed
    fmt : str
        The format's name, for the message.

    Returns
    -------
    tuple of Posed
        The first and the second camera.

    Raises
    ------
    CourtsideError
        There are not exactly two cameras.
    """
    if len(cameras) != 2:
        raise CourtsideError(f"the {fmt} stereo export holds two cameras, the rig has "
                             f"{len(cameras)}; export to kalibr or colmap instead")
    return cameras[0], cameras[1]


def rectify_pair(first: CameraModel, second: CameraModel, R: np.ndarray, T: np.ndarray
                 ) -> tuple[np.ndarray, ...]:
    """``R1, R2, P1, P2, Q`` of :func:`courtside.core.calibration.rectify.rectify` with ROS's
    defaults: principal points made equal (``CALIB_ZERO_DISPARITY``), only valid pixels
    (``alpha = 0``).

    Parameters
    ----------
    first, second : CameraModel
    R : ndarray, shape (3, 3)
    T : ndarray, shape (3,) or (3, 1)
        The second camera from the first, ``x_2 = R x_1 + T``.

    Returns
    -------
    tuple of ndarray
        ``R1, R2`` (3, 3), ``P1, P2`` (3, 4) and ``Q`` (4, 4).
    """
    rig = Rig((PosedCamera("first", first, np.eye(3), np.zeros(3)),
               PosedCamera("second", second, np.asarray(R, float),
                           np.asarray(T, float).reshape(3))))
    r = rectify(rig, alpha=0.0)
    return r.R1, r.R2, r.P1, r.P2, r.Q
