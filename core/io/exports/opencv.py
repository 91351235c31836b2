"""OpenCV FileStorage YAML (``cv2.FileStorage``), written and read back.

One camera: ``image_width``, ``image_height``, ``camera_matrix``, ``distortion_coefficients``
(and, from a calibration, ``board_width``, ``board_height``, ``square_size``,
``avg_reprojection_error``). A pair: ``M1 D1 M2 D2 R T E F``, the rectification
``R1 R2 P1 P2 Q`` and ``image_width_1``, ``image_height_1``, ``image_width_2``,
``image_height_2``. Files go to ``camera.yaml`` / ``stereo.yaml`` in a folder.

Every lens model is written as it is: a pinhole camera's ``distortionCoeffs`` as
``cv2.projectPoints`` takes them (5, 8 or 12 rows for ``pinhole-opencv5``, ``-opencv8``,
``-opencv12``); a fisheye camera's 4 coefficients as ``cv2.fisheye`` takes them, with
``distortion_model: fisheye`` (a pair of fisheye cameras: one such field). ``cv2.fisheye``
reads no skew from the camera matrix: it takes it as ``alpha = K[0, 1] / K[0, 0]``. A pair
of a pinhole and a fisheye camera is refused (OpenCV rectifies no such pair).
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from ...errors import CourtsideError, FormatError
from ...files.atomic import atomic_output
from ...files.fields import Fields
from ...files.reading import read_text, require_file
from ...geometry.camera import CameraModel
from ...geometry.distortion import is_fisheye
from ...geometry.rig import PosedCamera, Rig
from ...geometry.rotations import skew_matrix
from .cameras import checked_camera, distortion_vector
from .destination import target_file
from .request import ExportRequest, ExportResult
from .stereo import rectify_pair, relative_pose, stereo_pair

FISHEYE = "fisheye"  # the distortion_model of cv2.fisheye's cameras
FISHEYE_MODEL = "fisheye-kb4"
PINHOLE_NAMES = ("pinhole", "plumb_bob", "rational_polynomial")  # read, never written


def _write_filestorage(path: Path, entries: list[tuple[str, Any]]) -> Path:
    with atomic_output(path) as tmp:
        fs = cv2.FileStorage(str(tmp), cv2.FILE_STORAGE_WRITE)
        if not fs.isOpened():
            raise CourtsideError(f"cannot write {path}: OpenCV cannot open it for writing; "
                                 "give a .yaml, .yml, .xml or .json path in a writable folder")
        try:
            for key, value in entries:
                fs.write(key, value)
        finally:
            fs.release()
    return path


def _size_entries(cam: CameraModel, n: str = "") -> list[tuple[str, Any]]:
    w, h = cam.image_size
    return [(f"image_width{n}", int(w)), (f"image_height{n}", int(h))]


def _dist_column(cam: CameraModel) -> np.ndarray:
    return cam.dist.reshape(-1, 1).copy()


def _model_entries(*cams: CameraModel) -> list[tuple[str, Any]]:
    """``distortion_model: fisheye`` for fisheye cameras; nothing for pinhole ones."""
    return [("distortion_model", FISHEYE)] if any(is_fisheye(c.model) for c in cams) else []


def export_opencv(request: ExportRequest) -> ExportResult:
    """Write one camera, or a pair with its rectification, as OpenCV FileStorage YAML.

    Parameters
    ----------
    request : ExportRequest
        One camera, or exactly two.

    Returns
    -------
    ExportResult
        The one file written.

    Raises
    ------
    CourtsideError
        More than two cameras, a pair of a pinhole and a fisheye camera, or OpenCV cannot
        write the path.
    """
    cameras, result = request.cameras, request.result
    if len(cameras) == 1:
        cam = cameras[0].camera
        path = target_file(request.out_path, "camera.yaml")
        entries = [*_size_entries(cam), *_model_entries(cam), ("camera_matrix", cam.K),
                   ("distortion_coefficients", _dist_column(cam))]
        if result is not None:
            entries += [("board_width", result.board.cols), ("board_height", result.board.rows),
                        ("square_size", float(result.board.square_m)),
                        ("avg_reprojection_error", float(result.rms_px))]
        return ExportResult((_write_filestorage(path, entries),))
    a, b = stereo_pair(cameras, "opencv")
    path = target_file(request.out_path, "stereo.yaml")
    K1, D1 = a.camera.K, _dist_column(a.camera)
    K2, D2 = b.camera.K, _dist_column(b.camera)
    R, T = relative_pose(a, b)
    E = skew_matrix(T) @ R
    F = np.linalg.inv(K2).T @ E @ np.linalg.inv(K1)
    if abs(F[2, 2]) > 1e-300:
        F = F / F[2, 2]  # as cv2.stereoCalibrate normalizes it
    R1, R2, P1, P2, Q = rectify_pair(a.camera, b.camera, R, T)
    entries = [*_size_entries(a.camera, "_1"), *_size_entries(b.camera, "_2"),
               *_model_entries(a.camera, b.camera), ("M1", K1), ("D1", D1), ("M2", K2),
               ("D2", D2), ("R", R), ("T", T.reshape(3, 1)), ("E", E), ("F", F), ("R1", R1),
               ("R2", R2), ("P1", P1), ("P2", P2), ("Q", Q)]
    return ExportResult((_write_filestorage(path, entries),))


def _cv_reason(exc: BaseException) -> str:
    """The useful part of an OpenCV parser error: ``"line 3: Missing , between ..."``."""
    text = " ".join(str(exc.__cause__ or exc).split())
    m = re.search(r"\((\d+)\): (.+?)'?$", text)
    if m:
        return f"line {m.group(1)}: {m.group(2)}"
    return text.split("error: ", 1)[-1]


class _BadMatrix(ValueError):
    pass


_MATRIX_KEYS = ("rows", "cols", "dt", "data")


def _matrix_value(node: cv2.FileNode, name: str) -> np.ndarray:
    """An ``!!opencv-matrix`` node, built here and not by ``FileNode.mat()``: OpenCV 5.1
    corrupts its heap (and the process aborts) on a matrix whose ``data`` does not hold
    ``rows x cols`` values, so the shape is checked before anything is allocated."""
    rows, cols, dt, data = (node.getNode(k) for k in _MATRIX_KEYS)
    if not (rows.isInt() and cols.isInt() and dt.isString() and data.isSeq()):
        raise _BadMatrix(f"the matrix '{name}' must have whole-number rows and cols, a dt "
                         "and a data list")
    m = re.fullmatch(r"([1-4]?)([ucwsifdh])", dt.string())
    if m is None:
        raise _BadMatrix(f"the matrix '{name}' has the unknown element type dt: "
                         f"{dt.string()[:20]!r}")
    r, c, ch = int(rows.real()), int(cols.real()), int(m.group(1) or 1)
    if r < 0 or c < 0 or r * c * ch != data.size():
        raise _BadMatrix(f"the matrix '{name}' says it is {r}x{c}"
                         f"{f'x{ch}' if ch > 1 else ''} but holds {data.size()} values")
    items = [data.at(i) for i in range(data.size())]
    if not all(v.isInt() or v.isReal() for v in items):
        raise _BadMatrix(f"the matrix '{name}' holds values that are not numbers")
    values = np.array([v.real() for v in items], dtype=float)
    return values.reshape((r, c, ch) if ch > 1 else (r, c))


def _node_value(node: cv2.FileNode, name: str) -> Any:
    if node.isNone():
        return None
    if node.isInt() or node.isReal():
        return node.real()
    if node.isString():
        return node.string()
    if node.isSeq():
        return [_node_value(node.at(i), f"{name}[{i}]") for i in range(node.size())]
    keys = node.keys()
    if sorted(keys) == sorted(_MATRIX_KEYS):  # an !!opencv-matrix
        return _matrix_value(node, name)
    return {k: _node_value(node.getNode(k), f"{name}.{k}") for k in keys}


def import_opencv_yaml(path: str | os.PathLike) -> CameraModel | Rig:
    """Read an OpenCV FileStorage calibration (YAML, or XML / JSON by its content).

    Parameters
    ----------
    path : str or path-like
        A single-camera file (``camera_matrix``, ``distortion_coefficients``,
        ``image_width``, ``image_height``) or a stereo file (``M1 D1 M2 D2 R T`` and the
        image sizes ``image_width_1`` ... or a common ``image_width`` / ``image_height``).

    Returns
    -------
    CameraModel or Rig
        A rig (cameras ``"left"`` and ``"right"``, frame ``"left"``) for a stereo file. A
        pinhole vector of 4, 5, 8, 12 or 14 terms gives the smallest pinhole model that holds
        its non-zero terms (the tilted-sensor terms of 14 must be zero); a fisheye file
        (``distortion_model: fisheye`` or ``fisheye_model: 1``) 4 terms, ``fisheye-kb4``.

    Raises
    ------
    InputFileError
        The file is missing.
    FormatError
        OpenCV cannot parse it, a node is missing or of the wrong shape, or the distortion
        model is unknown.
    """
    p = require_file(path, "an OpenCV FileStorage calibration file")
    hint = "check that it is an OpenCV calibration file (cv2.FileStorage)"
    if p.stat().st_size == 0:
        raise FormatError(f"{p} is empty; {hint}")
    read_text(p, "an OpenCV FileStorage calibration file")  # refuses what is not UTF-8 text
    try:
        fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_READ)
        try:
            root = fs.root()
            data = ({k: _node_value(root.getNode(k), k) for k in root.keys()}
                    if fs.isOpened() and root.isMap() else None)
        finally:
            fs.release()
    except _BadMatrix as exc:
        raise FormatError(f"{p}: {exc}; {hint}") from exc
    except (cv2.error, SystemError, UnicodeDecodeError) as exc:
        raise FormatError(f"{p}: OpenCV cannot parse it ({_cv_reason(exc)}); {hint}") from exc
    except RecursionError as exc:
        raise FormatError(f"{p} nests its nodes too deeply to be a calibration; {hint}") from exc
    if data is None:
        raise FormatError(f"{p}: OpenCV finds no mapping of named nodes in it; {hint}")
    for key in ("distortion_coefficients", "D1", "D2", "T"):  # stored as N x 1 or 1 x N
        if isinstance(data.get(key), np.ndarray):
            data[key] = data[key].reshape(-1)
    f = Fields(data, p, hint=hint)

    def size(n: str) -> tuple[int, int]:
        w, h = (f"image_width{n}", f"image_height{n}") if f.has(f"image_width{n}") else (
            "image_width", "image_height")
        return (f.integer(w, minimum=1), f.integer(h, minimum=1))

    model = _lens_model(f)

    def camera(m: str, d: str, n: str) -> CameraModel:
        sizes = (4,) if model else (4, 5, 8, 12, 14)
        dist = distortion_vector(f, d, f.array(d, (-1,)), sizes)
        return checked_camera(f, m, f.camera_matrix(m), dist, size(n), model)

    if f.has("M1"):
        cams = [camera(m, d, n) for m, d, n in (("M1", "D1", "_1"), ("M2", "D2", "_2"))]
        R, T = f.rotation("R"), f.array("T", (3,))
        return Rig((PosedCamera("left", cams[0], np.eye(3), np.zeros(3)),
                    PosedCamera("right", cams[1], R, T)), frame="left")
    if not f.has("camera_matrix"):
        f.fail("camera_matrix", "is missing (and so is M1 of a stereo file)")
    return camera("camera_matrix", "distortion_coefficients", "")


def _lens_model(f: Fields) -> str | None:
    """``"fisheye-kb4"`` when the file says its cameras are ``cv2.fisheye``'s
    (``distortion_model: fisheye``, or ``fisheye_model: 1`` as OpenCV's calibration sample
    writes it), None for pinhole cameras."""
    name = f.string("distortion_model", optional=True)
    if name is not None and name not in (FISHEYE, *PINHOLE_NAMES):
        f.fail("distortion_model", f"is {name!r}; courtside reads {FISHEYE} (cv2.fisheye) or "
               f"{', '.join(PINHOLE_NAMES)} (OpenCV's pinhole model)")
    sample = f.integer("fisheye_model", optional=True, default=0)
    if sample not in (0, 1):
        f.fail("fisheye_model", f"must be 0 or 1, got {sample}")
    if sample and name in PINHOLE_NAMES:
        f.fail("fisheye_model", f"is 1, but 'distortion_model' is {name!r}")
    return FISHEYE_MODEL if name == FISHEYE or sample else None
