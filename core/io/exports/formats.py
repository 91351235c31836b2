"""The export formats by name, and the two entry points: a rig, or one camera."""

from __future__ import annotations

import numbers
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ...calibration.result import CalibrationResult
from ...errors import CourtsideError
from ...geometry.camera import CameraModel
from ...geometry.rig import PosedCamera, Rig
from .cameras import Posed
from .colmap import export_colmap
from .kalibr import export_kalibr
from .lens_refit import DEFAULT_MAX_REFIT_PX
from .opencv import export_opencv
from .request import ExportRequest, ExportResult
from .ros import export_ros

EXPORT_FORMATS = ("opencv", "ros", "kalibr", "colmap")
EXPORTERS: dict[str, Callable[[ExportRequest], ExportResult]] = {
    "opencv": export_opencv, "ros": export_ros, "kalibr": export_kalibr,
    "colmap": export_colmap,
}


def _exporter(fmt: str) -> Callable[[ExportRequest], ExportResult]:
    try:
        return EXPORTERS[fmt]
    except KeyError:
        raise CourtsideError(f"unknown export format {fmt!r}; choose one of "
                             f"{', '.join(EXPORT_FORMATS)}") from None


def _tolerance(max_refit_px: float) -> float:
    if not (isinstance(max_refit_px, numbers.Real) and max_refit_px >= 0):  # NaN fails too
        raise CourtsideError(f"the refit tolerance must be a number of pixels, zero or more, "
                             f"got {max_refit_px!r}")
    return float(max_refit_px)


def export_rig(rig: Rig, fmt: str, out_path: str | os.PathLike, *,
               max_refit_px: float = DEFAULT_MAX_REFIT_PX) -> ExportResult:
    """Export a rig's cameras and their relative poses.

    Parameters
    ----------
    rig : Rig
    fmt : {"opencv", "ros", "kalibr", "colmap"}
        ``opencv`` and ``ros`` take exactly two cameras; ``colmap`` keeps no poses.
    out_path : str or path-like
        A file, or a folder (see the package notes for the names used).
    max_refit_px : float
        The largest pixel difference a refit into the format's lens model may introduce
        (0.05 px by default; ``math.inf`` accepts any): ``kalibr``'s ``radtan`` for a
        pinhole camera with k3 or higher terms, ``ros``'s ``rational_polynomial`` and
        ``colmap``'s ``FULL_OPENCV`` for a 12-term camera with thin-prism terms.

    Returns
    -------
    ExportResult
        The files written (two for ``ros``, one otherwise), each atomically, and the refits
        made; it is the sequence of those files.

    Raises
    ------
    CourtsideError
        Unknown format, the wrong number of cameras for it, a negative tolerance, or an
        ``opencv`` or ``ros`` pair of a pinhole and a fisheye camera.
    FormatError
        A camera has terms the format cannot hold (skew for kalibr and colmap, and for a
        fisheye in ros), or its refit exceeds ``max_refit_px``.
    """
    exporter, tolerance = _exporter(fmt), _tolerance(max_refit_px)
    cameras = tuple(Posed(c.name, c.camera, np.asarray(c.R_cam_world, float),
                          np.asarray(c.t_cam_world, float).reshape(3)) for c in rig.cameras)
    return exporter(ExportRequest(cameras, Path(out_path), None, tolerance))


def export_camera(result_or_camera: CalibrationResult | CameraModel | PosedCamera, fmt: str,
                  out_path: str | os.PathLike, *, name: str = "camera",
                  max_refit_px: float = DEFAULT_MAX_REFIT_PX) -> ExportResult:
    """Export one camera's intrinsics.

    Parameters
    ----------
    result_or_camera : CalibrationResult, CameraModel or PosedCamera
        A calibration result also gives OpenCV's ``avg_reprojection_error`` and board size.
    fmt : {"opencv", "ros", "kalibr", "colmap"}
    out_path : str or path-like
        A file, or a folder (see the package notes for the names used).
    name : str
        The camera's name where the format keeps one (ROS ``camera_name``, Kalibr
        ``rostopic``); a PosedCamera's own name wins.
    max_refit_px : float
        As for :func:`export_rig`.

    Returns
    -------
    ExportResult
        The one file written, atomically, and the refit made, if any.

    Raises
    ------
    CourtsideError
        Unknown format, or a negative tolerance.
    FormatError
        The camera has terms the format cannot hold (skew for kalibr and colmap, and for a
        fisheye in ros), or its refit exceeds ``max_refit_px``.
    """
    exporter, tolerance = _exporter(fmt), _tolerance(max_refit_px)
    result = result_or_camera if isinstance(result_or_camera, CalibrationResult) else None
    if isinstance(result_or_camera, PosedCamera):
        name, cam = result_or_camera.name, result_or_camera.camera
    elif result is not None:
        cam = result.camera
    elif isinstance(result_or_camera, CameraModel):
        cam = result_or_camera
    else:
        raise TypeError(f"expected a CalibrationResult, CameraModel or PosedCamera, got "
                        f"{type(result_or_camera).__name__}")
    camera = Posed(name, cam, np.eye(3), np.zeros(3))
    return exporter(ExportRequest((camera,), Path(out_path), result, tolerance))
