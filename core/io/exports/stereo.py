"""The relative pose and the rectification of two exported cameras (OpenCV and ROS pairs,
Kalibr's chain)."""

from __future__ import annotations

import numpy as np

from ...calibration.rectify import stereo_rectification
from ...errors import CalibrationError, CourtsideError
from ...geometry.camera import CameraModel
from ...geometry.distortion import is_fisheye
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
    """``R1, R2, P1, P2, Q`` of the pair with ROS's defaults: principal points made equal
    (``CALIB_ZERO_DISPARITY``), only valid pixels.

    :func:`courtside.core.calibration.rectify.stereo_rectification` with ``alpha = 0``: a
    pinhole pair by ``cv2.stereoRectify`` with each camera's whole distortion vector, a
    fisheye pair by ``cv2.fisheye.stereoRectify``, as ROS's ``camera_calibration`` does.

    Parameters
    ----------
    first, second : CameraModel
        The cameras as the file holds them, of one image size.
    R : ndarray, shape (3, 3)
    T : ndarray, shape (3,) or (3, 1)
        The second camera from the first, ``x_2 = R x_1 + T``.

    Returns
    -------
    tuple of ndarray
        ``R1, R2`` (3, 3), ``P1, P2`` (3, 4) and ``Q`` (4, 4).

    Raises
    ------
    CourtsideError
        The cameras differ in image size, or one is a fisheye and the other is not (OpenCV
        rectifies no such pair).
    """
    if first.image_size != second.image_size:
        raise CalibrationError(
            f"rectification needs one image size; the cameras have {first.image_size} and "
            f"{second.image_size}")
    if is_fisheye(first.model) == is_fisheye(second.model):
        return stereo_rectification(first, second, R, T, alpha=0.0)
    raise CourtsideError(
        f"the pair has a {first.model} and a {second.model} camera, and OpenCV rectifies a "
        f"pair of pinhole cameras or a pair of fisheye cameras only; export it to kalibr, or "
        f"each camera on its own")
