"""ROS ``camera_info`` YAML (``camera_calibration_parsers`` layout), one file a camera.

The distortion model is ``plumb_bob``. A single camera's projection matrix is OpenCV's
optimal new camera matrix of only valid pixels; a pair's rectification and projection
matrices are those of ``cv2.stereoRectify``. Files: ``<camera name>.yaml`` in a folder, or
for a pair and a file name, its stem (``calib.yaml`` gives ``calib_left.yaml`` and
``calib_right.yaml``).
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from ...files.fields import Fields
from ...geometry.camera import CameraModel
from .cameras import checked_camera
from .destination import safe_file_name, target_file
from .request import ExportRequest, ExportResult
from .stereo import rectify_pair, relative_pose, stereo_pair
from .yaml_text import dump_yaml, float_list, load_yaml


def _ros_matrix(a: np.ndarray) -> dict:
    a = np.atleast_2d(np.asarray(a, dtype=float))
    return {"rows": int(a.shape[0]), "cols": int(a.shape[1]), "data": float_list(a)}


def _ros_doc(name: str, cam: CameraModel, R_rect: np.ndarray, P: np.ndarray) -> dict:
    return {"image_width": int(cam.image_size[0]), "image_height": int(cam.image_size[1]),
            "camera_name": name, "camera_matrix": _ros_matrix(cam.K),
            "distortion_model": "plumb_bob", "distortion_coefficients": _ros_matrix(cam.dist),
            "rectification_matrix": _ros_matrix(R_rect), "projection_matrix": _ros_matrix(P)}


def export_ros(request: ExportRequest) -> ExportResult:
    """Write one ``camera_info`` file for a camera, or one for each camera of a pair.

    Parameters
    ----------
    request : ExportRequest
        One camera, or exactly two.

    Returns
    -------
    ExportResult
        One file, or two for a pair (first camera first).

    Raises
    ------
    CourtsideError
        More than two cameras.
    """
    cameras = request.cameras
    if len(cameras) == 1:
        name, cam = cameras[0].name, cameras[0].camera
        newK, _ = cv2.getOptimalNewCameraMatrix(cam.K, cam.dist, cam.image_size, 0.0)
        P = np.column_stack([newK, np.zeros(3)])
        path = target_file(request.out_path, f"{safe_file_name(name)}.yaml")
        return ExportResult((dump_yaml(path, _ros_doc(name, cam, np.eye(3), P)),))
    a, b = stereo_pair(cameras, "ros")
    R, T = relative_pose(a, b)
    R1, R2, P1, P2, _ = rectify_pair(a.camera, b.camera, R, T)
    out = Path(request.out_path)
    paths = []
    for posed, R_rect, P in ((a, R1, P1), (b, R2, P2)):
        file_name = safe_file_name(posed.name)
        path = (out.with_name(f"{out.stem}_{file_name}{out.suffix}")
                if out.suffix and not out.is_dir() else out / f"{file_name}.yaml")
        paths.append(dump_yaml(path, _ros_doc(posed.name, posed.camera, R_rect, P)))
    return ExportResult(tuple(paths))


def _ros_matrix_field(f: Fields, key: str, rows: int, cols: int | tuple[int, ...]) -> np.ndarray:
    m = f.sub(key)
    r, c = m.integer("rows", minimum=1), m.integer("cols", minimum=1)
    allowed = (cols,) if isinstance(cols, int) else cols
    if r != rows or c not in allowed:
        f.fail(key, f"must be {rows}x{' or '.join(map(str, allowed))}, got {r}x{c}")
    data = m.array("data", (r * c,))
    return data.reshape(r, c)


def import_ros_yaml(path: str | os.PathLike) -> CameraModel:
    """Read a ROS ``camera_info`` YAML file (``camera_calibration_parsers`` layout).

    Parameters
    ----------
    path : str or path-like
        One camera. A stereo pair is two such files.

    Returns
    -------
    CameraModel

    Raises
    ------
    InputFileError
        The file is missing.
    FormatError
        It is not YAML, a field is missing or malformed, or the distortion model is not
        ``plumb_bob`` (or ``rational_polynomial`` with zero extra terms).
    """
    hint = "check that it is a ROS camera_info YAML file"
    doc = load_yaml(path, "a ROS camera_info YAML file", hint)
    f = Fields(doc, path, hint=hint, numeric_strings=True)
    size = (f.integer("image_width", minimum=1), f.integer("image_height", minimum=1))
    K = _ros_matrix_field(f, "camera_matrix", 3, 3)
    model = f.string("distortion_model")
    if model not in ("plumb_bob", "rational_polynomial"):
        f.fail("distortion_model", f"is {model!r}; courtside reads plumb_bob")
    d = _ros_matrix_field(f, "distortion_coefficients", 1, (4, 5, 8)).reshape(-1)
    for key, shape in (("rectification_matrix", (3, 3)), ("projection_matrix", (3, 4))):
        if f.has(key):
            _ros_matrix_field(f, key, *shape)
    return checked_camera(f, "camera_matrix", f.check_camera_matrix("camera_matrix", K),
                          f.check_dist("distortion_coefficients", d, sizes=(4, 5, 8)), size)
