"""The cameras an export writes, and the camera a reader builds from checked fields."""

from __future__ import annotations

from collections.abc import Sequence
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


def refuse_skew(cam: CameraModel, name: str, path: Path, fmt: str, *,
                kept_by: str = "opencv or ros, which keep it") -> None:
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
    kept_by : str
        The formats that keep the skew, for the message.

    Raises
    ------
    FormatError
        The camera has a non-zero skew.
    """
    if cam.skew != 0:
        raise FormatError(
            f"{path}: {fmt} has no skew term, but camera '{name}' has skew = {cam.skew:.6g}; "
            f"calibrate it with zero skew, or export to {kept_by}")


def distortion_vector(f: Fields, key: str, d: np.ndarray, sizes: Sequence[int]) -> np.ndarray:
    """Check the length of a distortion vector read from field ``key``.

    Parameters
    ----------
    f : Fields
        The fields of the file being read.
    key : str
        The field the vector came from.
    d : ndarray
        The values, any shape.
    sizes : sequence of int
        The lengths the field may have.

    Returns
    -------
    ndarray, shape (N,)

    Raises
    ------
    FormatError
        The vector has another length (naming the file and ``key``).
    """
    d = np.asarray(d, dtype=float).reshape(-1)
    if d.size not in sizes:
        counts = ", ".join(map(str, sizes[:-1])) + f" or {sizes[-1]}" if len(sizes) > 1 else (
            str(sizes[0]))
        f.fail(key, f"must hold {counts} distortion terms in OpenCV's order (k1, k2, p1, p2, "
               f"k3 ...), got {d.size}")
    return d


def checked_camera(f: Fields, key: str, K: np.ndarray, dist: np.ndarray,
                   size: tuple[int, int], model: str | None = None) -> CameraModel:
    """A camera read from a file, its faults reported against the field ``key``.

    Parameters
    ----------
    f : Fields
        The fields of the file being read.
    key : str
        The field the camera matrix came from.
    K : ndarray, shape (3, 3)
    dist : ndarray, shape (N,)
        OpenCV's order (``cv2.fisheye``'s for a fisheye).
    size : tuple of int
        ``(width, height)``.
    model : str, optional
        The lens model the file names; without it a pinhole vector takes the smallest
        pinhole model that holds its non-zero terms
        (:meth:`~courtside.core.geometry.camera.CameraModel.from_matrix`).

    Returns
    -------
    CameraModel

    Raises
    ------
    FormatError
        The values do not make a camera (naming the file and ``key``).
    """
    try:
        return CameraModel.from_matrix(K, dist, size, model)
    except FormatError as exc:
        f.fail(key, str(exc))
