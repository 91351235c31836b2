"""Calibration in other tools' formats, each with that ecosystem's own field names.

========  =========================================  ==========================================
format    file                                       holds
========  =========================================  ==========================================
opencv    FileStorage YAML (``cv2.FileStorage``)     one camera: ``image_width``,
                                                     ``image_height``, ``camera_matrix``,
                                                     ``distortion_coefficients``; a pair:
                                                     ``M1 D1 M2 D2 R T E F``, the rectification
                                                     ``R1 R2 P1 P2 Q`` and ``image_width_1``,
                                                     ``image_height_1``, ``image_width_2``,
                                                     ``image_height_2``
ros       ``camera_info`` YAML, one file a camera    ``plumb_bob``; for a pair, the
                                                     rectification and projection matrices of
                                                     ``cv2.stereoRectify``
kalibr    camchain YAML                              ``cam0``, ``cam1`` ...: ``pinhole`` /
                                                     ``radtan``; ``T_cn_cnm1`` for cam1 on
colmap    ``cameras.txt``                            one ``OPENCV`` line a camera (no poses)
========  =========================================  ==========================================

Where files go: ``out_path`` with an extension is the file written (for ``ros`` and a rig,
the stem: ``calib.yaml`` gives ``calib_left.yaml`` and ``calib_right.yaml``). ``out_path``
without an extension, or an existing folder, is a folder (created if missing) that receives
``camera.yaml`` / ``stereo.yaml`` (opencv), ``<camera name>.yaml`` (ros), ``camchain.yaml``
(kalibr) or ``cameras.txt`` (colmap).

Stereo extrinsics are the pose of the second camera from the first (``R``, ``T`` with
``x_2 = R x_1 + T``), whatever the rig's world frame; importing a stereo file gives a rig in
the frame of its first camera. Kalibr's ``radtan`` and COLMAP's ``OPENCV`` have no ``k3``
and no skew: cameras with either are refused rather than exported wrong. COLMAP puts the
centre of the top-left pixel at (0.5, 0.5) where OpenCV and courtside put it at (0, 0):
its principal point is shifted by half a pixel on the way out and back on the way in.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import yaml

from ..calibration.result import CalibrationResult
from ..errors import CourtsideError, FormatError
from ..files.atomic import atomic_output, write_text_atomic
from ..files.json_files import Fields, read_text, require_file
from ..geometry.camera import CameraModel
from ..geometry.rig import PosedCamera, Rig
from ..geometry.rotations import skew_matrix

EXPORT_FORMATS = ("opencv", "ros", "kalibr", "colmap")
_COLMAP_HEADER = ("# Camera list with one line of data per camera:\n"
                  "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n")
# COLMAP pinhole models and where their parameters go in [fx, fy, cx, cy, k1, k2, p1, p2, k3].
_COLMAP_MODELS = {
    "SIMPLE_PINHOLE": (0, 0, 2, 3), "PINHOLE": (0, 1, 2, 3),
    "SIMPLE_RADIAL": (0, 0, 2, 3, 4), "RADIAL": (0, 0, 2, 3, 4, 5),
    "OPENCV": (0, 1, 2, 3, 4, 5, 6, 7), "FULL_OPENCV": (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11),
}

Posed = tuple[str, CameraModel, np.ndarray, np.ndarray]  # name, camera, R_cam_world, t


# --- shared -------------------------------------------------------------------------------

def _target(out_path: str | os.PathLike, default_name: str) -> Path:
    out = Path(out_path)
    return out / default_name if out.is_dir() or not out.suffix else out


def _relative(a: Posed, b: Posed) -> tuple[np.ndarray, np.ndarray]:
    """Pose of camera ``b`` from camera ``a``: ``x_b = R x_a + T``."""
    R = b[2] @ a[2].T
    return R, b[3] - R @ a[3]


def _pair(posed: list[Posed], fmt: str) -> tuple[Posed, Posed]:
    if len(posed) != 2:
        raise CourtsideError(f"the {fmt} stereo export holds two cameras, the rig has "
                             f"{len(posed)}; export to kalibr or colmap instead")
    return posed[0], posed[1]


def _refuse_unsupported(cam: CameraModel, name: str, path: Path, fmt: str,
                        note: str = "") -> None:
    """Refuse a camera with k3 or skew for a format that has neither."""
    if cam.dist[4] != 0:
        raise FormatError(
            f"{path}: {fmt} has no k3 term, but camera '{name}' has k3 = {cam.dist[4]:.6g}; "
            f"calibrate it with k3 fixed at zero, or export to opencv or ros, which keep k3"
            f"{note}")
    if cam.skew != 0:
        raise FormatError(
            f"{path}: {fmt} has no skew term, but camera '{name}' has skew = {cam.skew:.6g}; "
            f"calibrate it with zero skew, or export to opencv or ros, which keep it")


def _dump_yaml(path: Path, doc: dict) -> Path:
    return write_text_atomic(path, yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))


def _load_yaml(path: str | os.PathLike, expected: str, hint: str) -> Any:
    text = read_text(path, expected)
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise FormatError(f"{path} is not valid YAML ({problem}{where}); {hint}") from exc
    except (ValueError, TypeError, OverflowError, AttributeError, KeyError,
            IndexError) as exc:  # a tagged value PyYAML's constructors cannot build
        raise FormatError(f"{path}: a value cannot be read ({exc}); {hint}") from exc
    except RecursionError as exc:
        raise FormatError(f"{path} nests lists or mappings too deeply to be {expected}; "
                          f"{hint}") from exc


def _camera(f: Fields, key: str, K: np.ndarray, dist: np.ndarray,
            size: tuple[int, int]) -> CameraModel:
    try:
        return CameraModel.from_matrix(K, dist, size)
    except FormatError as exc:
        f.fail(key, str(exc))


def _stereo_rectify(first: CameraModel, second: CameraModel, R: np.ndarray, T: np.ndarray
                    ) -> tuple[np.ndarray, ...]:
    """``R1, R2, P1, P2, Q`` of :func:`courtside.core.calibration.rectify.rectify`, with ROS's
    defaults:
    principal points made equal (``CALIB_ZERO_DISPARITY``), only valid pixels (``alpha = 0``)."""
    from ..calibration.rectify import rectify

    rig = Rig((PosedCamera("first", first, np.eye(3), np.zeros(3)),
               PosedCamera("second", second, np.asarray(R, float),
                           np.asarray(T, float).reshape(3))))
    r = rectify(rig, alpha=0.0)
    return r.R1, r.R2, r.P1, r.P2, r.Q


def _floats(a: np.ndarray) -> list[float]:
    return [float(v) for v in np.asarray(a, dtype=float).reshape(-1)]


# --- OpenCV FileStorage ---------------------------------------------------------------------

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


def _opencv_camera_entries(cam: CameraModel, n: str = "") -> list[tuple[str, Any]]:
    w, h = cam.image_size
    return [(f"image_width{n}", int(w)), (f"image_height{n}", int(h))]


def _export_opencv(posed: list[Posed], out_path: Path, result: CalibrationResult | None
                   ) -> list[Path]:
    if len(posed) == 1:
        cam = posed[0][1]
        path = _target(out_path, "camera.yaml")
        entries = [*_opencv_camera_entries(cam), ("camera_matrix", cam.K),
                   ("distortion_coefficients", cam.dist.reshape(5, 1).copy())]
        if result is not None:
            entries += [("board_width", result.board.cols), ("board_height", result.board.rows),
                        ("square_size", float(result.board.square_m)),
                        ("avg_reprojection_error", float(result.rms_px))]
        return [_write_filestorage(path, entries)]
    a, b = _pair(posed, "opencv")
    path = _target(out_path, "stereo.yaml")
    K1, D1, K2, D2 = a[1].K, a[1].dist.reshape(5, 1).copy(), b[1].K, b[1].dist.reshape(5, 1).copy()
    R, T = _relative(a, b)
    E = skew_matrix(T) @ R
    F = np.linalg.inv(K2).T @ E @ np.linalg.inv(K1)
    if abs(F[2, 2]) > 1e-300:
        F = F / F[2, 2]  # as cv2.stereoCalibrate normalizes it
    R1, R2, P1, P2, Q = _stereo_rectify(a[1], b[1], R, T)
    entries = [*_opencv_camera_entries(a[1], "_1"), *_opencv_camera_entries(b[1], "_2"),
               ("M1", K1), ("D1", D1), ("M2", K2), ("D2", D2), ("R", R), ("T", T.reshape(3, 1)),
               ("E", E), ("F", F), ("R1", R1), ("R2", R2), ("P1", P1), ("P2", P2), ("Q", Q)]
    return [_write_filestorage(path, entries)]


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
        A rig (cameras ``"left"`` and ``"right"``, frame ``"left"``) for a stereo file.

    Raises
    ------
    InputFileError
        The file is missing.
    FormatError
        OpenCV cannot parse it, or a node is missing or of the wrong shape.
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

    if f.has("M1"):
        cams = [_camera(f, m, f.camera_matrix(m), f.dist(d, sizes=(4, 5, 8, 12, 14)), size(n))
                for m, d, n in (("M1", "D1", "_1"), ("M2", "D2", "_2"))]
        R, T = f.rotation("R"), f.array("T", (3,))
        return Rig((PosedCamera("left", cams[0], np.eye(3), np.zeros(3)),
                    PosedCamera("right", cams[1], R, T)), frame="left")
    if not f.has("camera_matrix"):
        f.fail("camera_matrix", "is missing (and so is M1 of a stereo file)")
    return _camera(f, "camera_matrix", f.camera_matrix("camera_matrix"),
                   f.dist("distortion_coefficients", sizes=(4, 5, 8, 12, 14)), size(""))


# --- ROS camera_info --------------------------------------------------------------------------

def _ros_matrix(a: np.ndarray) -> dict:
    a = np.atleast_2d(np.asarray(a, dtype=float))
    return {"rows": int(a.shape[0]), "cols": int(a.shape[1]), "data": _floats(a)}


def _ros_doc(name: str, cam: CameraModel, R_rect: np.ndarray, P: np.ndarray) -> dict:
    return {"image_width": int(cam.image_size[0]), "image_height": int(cam.image_size[1]),
            "camera_name": name, "camera_matrix": _ros_matrix(cam.K),
            "distortion_model": "plumb_bob", "distortion_coefficients": _ros_matrix(cam.dist),
            "rectification_matrix": _ros_matrix(R_rect), "projection_matrix": _ros_matrix(P)}


def _safe_file_name(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._") or "camera"


def _export_ros(posed: list[Posed], out_path: Path, result: CalibrationResult | None
                ) -> list[Path]:
    if len(posed) == 1:
        name, cam = posed[0][0], posed[0][1]
        newK, _ = cv2.getOptimalNewCameraMatrix(cam.K, cam.dist, cam.image_size, 0.0)
        P = np.column_stack([newK, np.zeros(3)])
        path = _target(out_path, f"{_safe_file_name(name)}.yaml")
        return [_dump_yaml(path, _ros_doc(name, cam, np.eye(3), P))]
    a, b = _pair(posed, "ros")
    R, T = _relative(a, b)
    R1, R2, P1, P2, _ = _stereo_rectify(a[1], b[1], R, T)
    out = Path(out_path)
    paths = []
    for (name, cam, _, _), R_rect, P in ((a, R1, P1), (b, R2, P2)):
        file_name = _safe_file_name(name)
        path = (out.with_name(f"{out.stem}_{file_name}{out.suffix}")
                if out.suffix and not out.is_dir() else out / f"{file_name}.yaml")
        paths.append(_dump_yaml(path, _ros_doc(name, cam, R_rect, P)))
    return paths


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
    doc = _load_yaml(path, "a ROS camera_info YAML file", hint)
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
    return _camera(f, "camera_matrix", f.check_camera_matrix("camera_matrix", K),
                   f.check_dist("distortion_coefficients", d, sizes=(4, 5, 8)), size)


# --- Kalibr camchain --------------------------------------------------------------------------

def _export_kalibr(posed: list[Posed], out_path: Path, result: CalibrationResult | None
                   ) -> list[Path]:
    path = _target(out_path, "camchain.yaml")
    doc: dict = {}
    for i, (name, cam, _, _) in enumerate(posed):
        _refuse_unsupported(cam, name, path, "Kalibr's radtan model")
        entry: dict = {}
        if i > 0:
            R_rel, t_rel = _relative(posed[i - 1], posed[i])
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = R_rel, t_rel
            entry["T_cn_cnm1"] = [_floats(row) for row in T]
        entry.update({
            "cam_overlaps": [j for j in range(len(posed)) if j != i],
            "camera_model": "pinhole",
            "intrinsics": [float(cam.fx), float(cam.fy), float(cam.cx), float(cam.cy)],
            "distortion_model": "radtan",
            "distortion_coeffs": _floats(cam.dist[:4]),
            "resolution": [int(cam.image_size[0]), int(cam.image_size[1])],
            "rostopic": f"/{_safe_file_name(name)}/image_raw",
        })
        doc[f"cam{i}"] = entry
    return [_dump_yaml(path, doc)]


def import_kalibr_yaml(path: str | os.PathLike) -> CameraModel | Rig:
    """Read a Kalibr camchain YAML file (``pinhole`` cameras, ``radtan`` or ``none``).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    CameraModel or Rig
        A camera for a one-camera chain; otherwise a rig in the frame of ``cam0``, each
        camera named after its ``rostopic`` (``/left/image_raw`` gives ``"left"``) or
        ``cam<i>``.

    Raises
    ------
    InputFileError
        The file is missing.
    FormatError
        It is not YAML, a camera is missing or malformed, or of an unsupported model.
    """
    hint = "check that it is a Kalibr camchain YAML file"
    doc = _load_yaml(path, "a Kalibr camchain YAML file", hint)
    f = Fields(doc, path, hint=hint, numeric_strings=True)
    n = sum(1 for k in doc if re.fullmatch(r"cam\d+", str(k)))
    if n == 0:
        f.fail("cam0", "is missing: a camchain names its cameras cam0, cam1 ...")
    cams, names, Rs, ts = [], [], [np.eye(3)], [np.zeros(3)]
    for i in range(n):
        c = f.sub(f"cam{i}")
        if c.string("camera_model") != "pinhole":
            c.fail("camera_model", f"is {c.raw('camera_model')!r}; courtside reads pinhole")
        fx, fy, cx, cy = c.array("intrinsics", (4,))
        model = c.string("distortion_model")
        if model == "radtan":
            d = np.concatenate([c.array("distortion_coeffs", (4,)), [0.0]])
        elif model == "none":
            d = np.zeros(5)
        else:
            c.fail("distortion_model", f"is {model!r}; courtside reads radtan (or none)")
        K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
        cams.append(_camera(c, "intrinsics", c.check_camera_matrix("intrinsics", K), d,
                            c.image_size("resolution")))
        topic = c.string("rostopic", optional=True) or ""
        names.append(topic.strip("/").split("/")[0] or f"cam{i}")
        if i > 0:
            T = c.array("T_cn_cnm1", (4, 4))
            if np.max(np.abs(T[3] - [0.0, 0.0, 0.0, 1.0])) > 1e-9:
                c.fail("T_cn_cnm1", f"must end with the row [0, 0, 0, 1], got {T[3].tolist()}")
            R_rel = c.check_rotation("T_cn_cnm1", T[:3, :3])
            Rs.append(R_rel @ Rs[-1])
            ts.append(R_rel @ ts[-1] + T[:3, 3])
    if n == 1:
        return cams[0]
    if len(set(names)) != n:
        names = [f"cam{i}" for i in range(n)]
    return Rig(tuple(PosedCamera(*x) for x in zip(names, cams, Rs, ts, strict=True)),
               frame=names[0])


# --- COLMAP cameras.txt ---------------------------------------------------------------------

def _export_colmap(posed: list[Posed], out_path: Path, result: CalibrationResult | None
                   ) -> list[Path]:
    path = _target(out_path, "cameras.txt")
    lines = [_COLMAP_HEADER, f"# Number of cameras: {len(posed)}\n"]
    for i, (name, cam, _, _) in enumerate(posed, start=1):
        _refuse_unsupported(cam, name, path, "COLMAP's OPENCV model",
                            " (COLMAP's FULL_OPENCV model, which has k3, is not supported)")
        params = [cam.fx, cam.fy, cam.cx + 0.5, cam.cy + 0.5, *cam.dist[:4]]
        w, h = cam.image_size
        lines.append(f"{i} OPENCV {w} {h} " + " ".join(repr(float(v)) for v in params) + "\n")
    return [write_text_atomic(path, "".join(lines))]


def import_colmap_cameras(path: str | os.PathLike) -> dict[int, CameraModel]:
    """Read a COLMAP ``cameras.txt`` (pinhole models: ``SIMPLE_PINHOLE``, ``PINHOLE``,
    ``SIMPLE_RADIAL``, ``RADIAL``, ``OPENCV``, ``FULL_OPENCV`` with zero k4-k6).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    dict of int to CameraModel
        By ``CAMERA_ID``, in file order. ``cameras.txt`` holds no poses (COLMAP keeps them
        in ``images.txt``), so a rig cannot be rebuilt from it.

    Raises
    ------
    InputFileError
        The file is missing.
    FormatError
        A line is malformed, a model unsupported, an id repeated, or there is no camera.
    """
    p = Path(path)
    text = read_text(p, "a COLMAP cameras.txt file")
    hint = "check that it is a COLMAP cameras.txt file"
    cameras: dict[int, CameraModel] = {}
    for number, line in enumerate(text.splitlines(), start=1):
        tokens = line.split()
        if not tokens or tokens[0].startswith("#"):
            continue

        def bad(problem: str, number: int = number) -> FormatError:
            return FormatError(f"{p}, line {number}: {problem}; {hint}")

        if len(tokens) < 4:
            raise bad("expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS...")
        model = tokens[1]
        if model not in _COLMAP_MODELS:
            raise bad(f"camera model {model} is not one courtside reads (pinhole with "
                      f"Brown-Conrady distortion: {', '.join(_COLMAP_MODELS)})")
        slots = _COLMAP_MODELS[model]
        if len(tokens) != 4 + len(slots):
            raise bad(f"the {model} model takes {len(slots)} parameters, got {len(tokens) - 4}")
        try:
            cam_id, w, h = int(tokens[0]), int(tokens[2]), int(tokens[3])
            params = [float(t) for t in tokens[4:]]
        except ValueError as exc:
            raise bad(f"not a number ({exc})") from exc
        if w <= 0 or h <= 0:
            raise bad(f"image size must be positive, got {w}x{h}")
        if not np.all(np.isfinite(params)):
            raise bad("a parameter is NaN or infinite")
        if cam_id in cameras:
            raise bad(f"CAMERA_ID {cam_id} appears twice")
        v = np.zeros(12)
        v[list(slots)] = params
        if model in ("SIMPLE_PINHOLE", "SIMPLE_RADIAL", "RADIAL"):
            v[1] = v[0]
        if v[0] <= 0 or v[1] <= 0:
            raise bad(f"focal lengths must be positive, got {v[0]:g}, {v[1]:g}")
        K = np.array([[v[0], 0.0, v[2] - 0.5], [0.0, v[1], v[3] - 0.5], [0.0, 0.0, 1.0]])
        try:
            cameras[cam_id] = CameraModel.from_matrix(K, v[4:], (w, h))
        except FormatError as exc:
            raise bad(str(exc)) from exc
    if not cameras:
        raise FormatError(f"{p} holds no camera line; {hint}")
    return cameras


# --- entry points -----------------------------------------------------------------------------

_EXPORTERS: dict[str, Callable[[list[Posed], Path, CalibrationResult | None], list[Path]]] = {
    "opencv": _export_opencv, "ros": _export_ros, "kalibr": _export_kalibr,
    "colmap": _export_colmap,
}


def _exporter(fmt: str) -> Callable[[list[Posed], Path, CalibrationResult | None], list[Path]]:
    try:
        return _EXPORTERS[fmt]
    except KeyError:
        raise CourtsideError(f"unknown export format {fmt!r}; choose one of "
                             f"{', '.join(EXPORT_FORMATS)}") from None


def export_rig(rig: Rig, fmt: str, out_path: str | os.PathLike) -> list[Path]:
    """Export a rig's cameras and their relative poses.

    Parameters
    ----------
    rig : Rig
    fmt : {"opencv", "ros", "kalibr", "colmap"}
        ``opencv`` and ``ros`` take exactly two cameras; ``colmap`` keeps no poses.
    out_path : str or path-like
        A file, or a folder (see the module notes for the names used).

    Returns
    -------
    list of Path
        The files written (two for ``ros``, one otherwise), each atomically.

    Raises
    ------
    CourtsideError
        Unknown format, or the wrong number of cameras for it.
    FormatError
        A camera has terms the format cannot hold (k3 or skew for kalibr and colmap).
    """
    exporter = _exporter(fmt)
    posed = [(c.name, c.camera, np.asarray(c.R_cam_world, float),
              np.asarray(c.t_cam_world, float).reshape(3)) for c in rig.cameras]
    return exporter(posed, Path(out_path), None)


def export_camera(result_or_camera: CalibrationResult | CameraModel | PosedCamera, fmt: str,
                  out_path: str | os.PathLike, *, name: str = "camera") -> list[Path]:
    """Export one camera's intrinsics.

    Parameters
    ----------
    result_or_camera : CalibrationResult, CameraModel or PosedCamera
        A calibration result also gives OpenCV's ``avg_reprojection_error`` and board size.
    fmt : {"opencv", "ros", "kalibr", "colmap"}
    out_path : str or path-like
        A file, or a folder (see the module notes for the names used).
    name : str
        The camera's name where the format keeps one (ROS ``camera_name``, Kalibr
        ``rostopic``); a PosedCamera's own name wins.

    Returns
    -------
    list of Path
        The one file written, atomically.

    Raises
    ------
    CourtsideError
        Unknown format.
    FormatError
        The camera has terms the format cannot hold (k3 or skew for kalibr and colmap).
    """
    exporter = _exporter(fmt)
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
    return exporter([(name, cam, np.eye(3), np.zeros(3))], Path(out_path), result)
