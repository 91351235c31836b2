"""Stereo rectification: both views turned so that epipolar lines become image rows.

A thin layer over ``cv2.stereoRectify`` (Bouguet's method, as in the MATLAB toolbox the seed
paper used), with the maps to resample images and a function to rectify points, so that the
residual vertical disparity of matched points can be measured.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..errors import CalibrationError
from ..geometry.camera import CameraModel, undistortion_map
from ..geometry.distortion import is_fisheye
from ..geometry.rig import Rig


@dataclass(frozen=True)
class Rectification:
    """Rectifying rotations and projections of a pair (OpenCV's names).

    ``R1``, ``R2`` (3, 3) turn each camera's frame into the rectified frame; ``P1``, ``P2``
    (3, 4) project rectified points; ``Q`` (4, 4) maps ``(u, v, disparity, 1)`` to 3D.
    """

    left: CameraModel
    right: CameraModel
    R1: np.ndarray
    R2: np.ndarray
    P1: np.ndarray
    P2: np.ndarray
    Q: np.ndarray
    image_size: tuple[int, int]

    def maps(self) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        """``cv2.remap`` maps (x, y) for the left and the right image."""
        out = []
        for cam, R, P in ((self.left, self.R1, self.P1), (self.right, self.R2, self.P2)):
            out.append(undistortion_map(cam, R, P, self.image_size))
        return out[0], out[1]

    def rectify_images(self, left: np.ndarray, right: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Resample a pair of images into the rectified views."""
        (lx, ly), (rx, ry) = self.maps()
        return (cv2.remap(left, lx, ly, cv2.INTER_LINEAR),
                cv2.remap(right, rx, ry, cv2.INTER_LINEAR))

    def rectify_points(self, uv: np.ndarray, side: str) -> np.ndarray:
        """Distorted pixels of one camera, shape (N, 2), to rectified pixels."""
        cam, R, P = ((self.left, self.R1, self.P1) if side == "left"
                     else (self.right, self.R2, self.P2))
        rays = np.column_stack([cam.undistort_normalized(uv), np.ones(len(uv))]) @ R.T
        h = rays @ P[:, :3].T
        return h[:, :2] / h[:, 2:3]


def rectify(rig: Rig, *, alpha: float = 0.0) -> Rectification:
    """Rectify the rig's first two cameras.

    Parameters
    ----------
    rig : Rig
    alpha : float
        0 keeps only valid pixels, 1 keeps every source pixel (``cv2.stereoRectify``).
    """
    if len(rig.cameras) < 2:
        raise CalibrationError("rectification needs a rig of two cameras")
    a, b = rig.cameras[0].camera, rig.cameras[1].camera
    if a.image_size != b.image_size:
        raise CalibrationError(
            f"rectification needs one image size; the cameras have {a.image_size} and "
            f"{b.image_size}")
    R1, R2, P1, P2, Q = stereo_rectification(a, b, rig.R_right_left, rig.t_right_left,
                                             alpha=alpha)
    return Rectification(a, b, R1, R2, P1, P2, Q, a.image_size)


def stereo_rectification(first: CameraModel, second: CameraModel, R: np.ndarray,
                         T: np.ndarray, *, alpha: float = 0.0) -> tuple[np.ndarray, ...]:
    """``R1, R2, P1, P2, Q`` of a pair with equal principal points (``CALIB_ZERO_DISPARITY``).

    A pinhole pair is rectified by ``cv2.stereoRectify`` with each camera's whole distortion
    vector (5, 8 or 12 terms), a fisheye pair by ``cv2.fisheye.stereoRectify`` (``alpha`` as
    its ``balance``). A pinhole camera with a fisheye has the same rectifying rotations;
    only ``alpha``'s crop is then computed as if the fisheye had no distortion.

    Parameters
    ----------
    first, second : CameraModel
        Of one image size.
    R : ndarray, shape (3, 3)
    T : ndarray, shape (3,) or (3, 1)
        The second camera from the first, ``x_2 = R x_1 + T``.
    alpha : float
        0 keeps only valid pixels, 1 keeps every source pixel.
    """
    R = np.asarray(R, dtype=float).reshape(3, 3)
    T = np.asarray(T, dtype=float).reshape(3, 1)
    size = first.image_size
    if is_fisheye(first.model) and is_fisheye(second.model):
        return tuple(cv2.fisheye.stereoRectify(
            first.K, first.dist.reshape(-1, 1), second.K, second.dist.reshape(-1, 1), size, R,
            T, cv2.CALIB_ZERO_DISPARITY, newImageSize=size, balance=alpha, fov_scale=1.0))
    R1, R2, P1, P2, Q, _, _ = cv2.stereoRectify(
        first.K, _cv_dist(first), second.K, _cv_dist(second), size, R, T,
        flags=cv2.CALIB_ZERO_DISPARITY, alpha=alpha)
    return R1, R2, P1, P2, Q


def _cv_dist(camera: CameraModel) -> np.ndarray:
    d = np.zeros(5) if is_fisheye(camera.model) else camera.dist
    return d.reshape(-1, 1).copy()
