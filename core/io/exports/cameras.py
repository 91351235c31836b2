"""The cameras an export writes, and the camera a reader builds from checked fields."""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from ...errors import FormatError
from ...files.fields import Fields
from ...geometry.camera import CameraModel


class Posed(NamedTuple):
    """One camera of an export, posed in the rig's world frame (``x_cam = R x_world + t``).

    Attributes
    ----------
    name : str
    camera : CameraModel
    R_cam_world : ndarray, shape (3, 3)
    t_cam_world : ndarray, shape (3,)
    """

    name: str
    camera: CameraModel
    R_cam_world: np.ndarray
    t_cam_world: np.ndarray


def refuse_skew(cam: CameraModel, name: str, path: Path, fmt: str) -> None:
    """Refuse a camera with skew for a format that has no skew term.

    Parameters
    ----------
    cam : CameraModel
    name : str
        The camera's name, for the message.
    path : Path
        The file that would have been written, for the message.
    fmt : str
        The format's model, for the message (``"COLMAP's OPENCV model"``).

    Raises
    ------
    FormatError
        The camera has a non-zero skew.
    """
    if cam.skew != 0:
        raise FormatError(
            f"{path}: {fmt} has no skew term, but camera '{name}' has skew = {cam.skew:.6g}; "
            f"calibrate it with zero skew, or export to opencv or ros, which keep it")


def checked_camera(f: Fields, key: str, K: np.ndarray, dist: np.ndarray,
                   size: tuple[int, int]) -> CameraModel:
    """A camera read from a file, its faults reported against the field ``key``.

    Parameters
    ----------
    f : Fields
        The fields of the file being read.
    key : str
        The field the camera matrix came from.
    K : ndarray, shape (3, 3)
    dist : ndarray, shape (N,)
        OpenCV's order; terms beyond k3 must be zero.
    size : tuple of int
        ``(width, height)``.

    Returns
    -------
    CameraModel

    Raises
    ------
    FormatError
        The values do not make a camera (naming the file and ``key``).
    """
    try:
        return CameraModel.from_matrix(K, dist, size)
    except FormatError as exc:
        f.fail(key, str(exc))
