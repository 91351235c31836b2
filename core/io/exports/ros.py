"""ROS ``camera_info`` YAML (``camera_calibration_parsers`` layout), one file a camera.

==================  ===========================================================
lens model          ``distortion_model`` (``distortion_coefficients``)
==================  ===========================================================
pinhole-opencv5     ``plumb_bob`` (k1, k2, p1, p2, k3)
pinhole-opencv8     ``rational_polynomial`` (k1, k2, p1, p2, k3, k4, k5, k6)
pinhole-opencv12    ``rational_polynomial``, refit over the image when s1-s4 are
                    not zero (:mod:`.lens_refit`; the figure is a comment at the
                    top of the file and in :attr:`ExportResult.refits`)
fisheye-kb4         ``equidistant`` (k1, k2, k3, k4, as ``cv2.fisheye``)
==================  ===========================================================

A single camera's projection matrix is what ROS's ``camera_calibration`` writes at zoom 0:
for a pinhole camera OpenCV's optimal new camera matrix of only valid pixels for the
coefficients written, for a fisheye ``[K | 0]``. A pair's rectification and projection
matrices are those of ``cv2.stereoRectify`` (``cv2.fisheye.stereoRectify`` for a fisheye
pair) for the coefficients written. ``image_geometry`` hands an ``equidistant`` camera's K
to ``cv2.fisheye``, which reads no skew: a fisheye camera with skew is refused. Files:
``<camera name>.yaml`` in a folder, or for a pair and a file name, its stem (``calib.yaml``
gives ``calib_left.yaml`` and ``calib_right.yaml``).
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from ...files.fields import Fields
from ...geometry.camera import CameraModel
from ...geometry.distortion import MODEL_TERMS, is_fisheye
from .cameras import Posed, checked_camera, distortion_vector, refuse_skew
from .destination import safe_file_name, target_file
from .lens_refit import FormatLens, LensRefit, written_camera
from .request import ExportRequest, ExportResult
from .stereo import rectify_pair, relative_pose, stereo_pair
from .yaml_text import dump_yaml, float_list, load_yaml

PLUMB_BOB = FormatLens("ROS", "plumb_bob", "pinhole-opencv5", MODEL_TERMS["pinhole-opencv5"])
RATIONAL_POLYNOMIAL = FormatLens("ROS", "rational_polynomial", "pinhole-opencv8",
                                 MODEL_TERMS["pinhole-opencv8"])
EQUIDISTANT = FormatLens("ROS", "equidistant", "fisheye-kb4", MODEL_TERMS["fisheye-kb4"])
#: The ``distortion_model`` each lens model is written as; the 12-term model is refit.
ROS_LENSES = {"pinhole-opencv5": PLUMB_BOB, "pinhole-opencv8": RATIONAL_POLYNOMIAL,
              "pinhole-opencv12": RATIONAL_POLYNOMIAL, "fisheye-kb4": EQUIDISTANT}
_BY_NAME = {lens.name: lens for lens in ROS_LENSES.values()}


def _ros_matrix(a: np.ndarray) -> dict:
    a = np.atleast_2d(np.asarray(a, dtype=float))
    return {"rows": int(a.shape[0]), "cols": int(a.shape[1]), "data": float_list(a)}


def _ros_doc(name: str, cam: CameraModel, R_rect: np.ndarray, P: np.ndarray) -> dict:
    return {"image_width": int(cam.image_size[0]), "image_height": int(cam.image_size[1]),
            "camera_name": name, "camera_matrix": _ros_matrix(cam.K),
            "distortion_model": ROS_LENSES[cam.model].name,
            "distortion_coefficients": _ros_matrix(cam.dist),
            "rectification_matrix": _ros_matrix(R_rect), "projection_matrix": _ros_matrix(P)}


def _written(posed: Posed, request: ExportRequest, path: Path
             ) -> tuple[CameraModel, LensRefit | None]:
    cam = posed.camera
    if is_fisheye(cam.model):  # image_geometry hands K to cv2.fisheye, which reads no skew
        refuse_skew(cam, posed.name, path, "ROS's equidistant model (cv2.fisheye)",
                    kept_by="opencv, whose cv2.fisheye takes it as alpha = skew / fx")
    return written_camera(cam, ROS_LENSES[cam.model], name=posed.name, path=path,
                          max_refit_px=request.max_refit_px)


def single_projection(cam: CameraModel) -> np.ndarray:
    """A single camera's projection matrix, as ROS's ``camera_calibration`` writes it.

    Pinhole: OpenCV's optimal new camera matrix of only valid pixels
    (``cv2.getOptimalNewCameraMatrix``, ``alpha = 0``) for the coefficients written.
    Fisheye: ``[K | 0]`` (``camera_calibration`` at zoom 0, rather than
    ``cv2.fisheye.estimateNewCameraMatrixForUndistortRectify``).

    Parameters
    ----------
    cam : CameraModel
        The camera as the file holds it.

    Returns
    -------
    ndarray, shape (3, 4)
    """
    if is_fisheye(cam.model):
        return np.column_stack([cam.K, np.zeros(3)])
    newK, _ = cv2.getOptimalNewCameraMatrix(cam.K, cam.dist, cam.image_size, 0.0)
    return np.column_stack([newK, np.zeros(3)])


def export_ros(request: ExportRequest) -> ExportResult:
    """Write one ``camera_info`` file for a camera, or one for each camera of a pair.

    Parameters
    ----------
    request : ExportRequest
        One camera, or exactly two.

    Returns
    -------
    ExportResult
        One file, or two for a pair (first camera first), and a refit for each 12-term
        camera with thin-prism terms.

    Raises
    ------
    CourtsideError
        More than two cameras, or a pair of a pinhole and a fisheye camera.
    FormatError
        A fisheye camera has skew, or a refit differs by more than ``request.max_refit_px``
        (no file is written then).
    """
    cameras = request.cameras
    if len(cameras) == 1:
        name = cameras[0].name
        path = target_file(request.out_path, f"{safe_file_name(name)}.yaml")
        cam, refit = _written(cameras[0], request, path)
        doc = _ros_doc(name, cam, np.eye(3), single_projection(cam))
        comments = (refit.summary(),) if refit else ()
        return ExportResult((dump_yaml(path, doc, comments=comments),),
                            (refit,) if refit else ())
    a, b = stereo_pair(cameras, "ros")
    out = Path(request.out_path)
    paths, written = [], []
    for posed in (a, b):
        file_name = safe_file_name(posed.name)
        paths.append(out.with_name(f"{out.stem}_{file_name}{out.suffix}")
                     if out.suffix and not out.is_dir() else out / f"{file_name}.yaml")
        written.append(_written(posed, request, paths[-1]))
    R, T = relative_pose(a, b)
    R1, R2, P1, P2, _ = rectify_pair(written[0][0], written[1][0], R, T)
    files = tuple(
        dump_yaml(path, _ros_doc(posed.name, cam, R_rect, P),
                  comments=(refit.summary(),) if refit else ())
        for path, posed, (cam, refit), R_rect, P in zip(paths, (a, b), written, (R1, R2),
                                                        (P1, P2), strict=True))
    return ExportResult(files, tuple(refit for _, refit in written if refit))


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
        ``plumb_bob`` gives the 5-term pinhole model, ``rational_polynomial`` the 8-term one
        and ``equidistant`` the Kannala-Brandt fisheye (``fisheye-kb4``).

    Raises
    ------
    InputFileError
        The file is missing.
    FormatError
        It is not YAML, a field is missing or malformed, the distortion model is none of
        those three, or its coefficients are not that model's.
    """
    hint = "check that it is a ROS camera_info YAML file"
    doc = load_yaml(path, "a ROS camera_info YAML file", hint)
    f = Fields(doc, path, hint=hint, numeric_strings=True)
    size = (f.integer("image_width", minimum=1), f.integer("image_height", minimum=1))
    K = _ros_matrix_field(f, "camera_matrix", 3, 3)
    name = f.string("distortion_model")
    if name not in _BY_NAME:
        f.fail("distortion_model", f"is {name!r}; courtside reads {', '.join(_BY_NAME)}")
    lens = _BY_NAME[name]
    d = _ros_matrix_field(f, "distortion_coefficients", 1, (4, 5, 8, 12, 14)).reshape(-1)
    for key, shape in (("rectification_matrix", (3, 3)), ("projection_matrix", (3, 4))):
        if f.has(key):
            _ros_matrix_field(f, key, *shape)
    K = f.check_camera_matrix("camera_matrix", K)
    if lens is EQUIDISTANT:
        if d.size != 4:
            f.fail("distortion_model", f"is 'equidistant', whose 4 coefficients are k1, k2, "
                   f"k3, k4, but 'distortion_coefficients' holds {d.size}")
        return checked_camera(f, "camera_matrix", K, d, size, lens.model)
    d = distortion_vector(f, "distortion_coefficients", d,
                          (4, 5, 8) if lens is PLUMB_BOB else (5, 8))
    if np.any(d[len(lens.terms):] != 0):
        f.fail("distortion_coefficients", f"has non-zero terms beyond "
               f"{lens.terms[-1]}, which {name} does not have")
    return checked_camera(f, "camera_matrix", K, d[:len(lens.terms)], size, lens.model)
