"""Kalibr camchain YAML: ``cam0``, ``cam1`` ..., each ``pinhole`` / ``radtan``, with
``T_cn_cnm1`` (the camera from the one before it) for ``cam1`` on. The file is
``camchain.yaml`` in a folder.

``radtan`` has no k3: a camera with k3 is written with k1, k2, p1, p2 refit over its image
(:mod:`.radtan_refit`), and refused when the refit moves a pixel by more than the request's
``max_refit_px``. The refit's figures are written as comments at the top of the file and
returned in :attr:`ExportResult.refits`. ``pinhole`` has no skew: a camera with skew is
refused.
"""

from __future__ import annotations

import math
import os
import re

import numpy as np

from ...errors import FormatError
from ...files.fields import Fields
from ...geometry.camera import CameraModel
from ...geometry.rig import PosedCamera, Rig
from .cameras import checked_camera, refuse_skew
from .destination import safe_file_name, target_file
from .radtan_refit import RadtanRefit, refit_radtan
from .request import ExportRequest, ExportResult
from .stereo import relative_pose
from .yaml_text import dump_yaml, float_list, load_yaml


def _refuse_refit(refit: RadtanRefit, path: os.PathLike, max_refit_px: float) -> None:
    w, h = refit.camera.image_size
    how = (f"its distortion does not invert over the whole {w}x{h} image, so no radtan "
           "refit reproduces it" if math.isinf(refit.max_px) else
           f"its refit into radtan (k1, k2, p1, p2) moves pixels by up to "
           f"{refit.max_px:.4f} px over the {w}x{h} image, more than the "
           f"{max_refit_px:g} px allowed")
    raise FormatError(
        f"{path}: Kalibr's radtan model has no k3, and camera '{refit.name}' has "
        f"k3 = {refit.k3:.6g}; {how}; calibrate it with k3 fixed at zero, export to opencv "
        f"or ros (which keep k3), or allow a larger difference (courtside export "
        f"--max-refit-px)")


def export_kalibr(request: ExportRequest) -> ExportResult:
    """Write the cameras as a Kalibr camchain, each camera posed from the one before it.

    Parameters
    ----------
    request : ExportRequest
        Any number of cameras; those with k3 are refit (see the module notes).

    Returns
    -------
    ExportResult
        The one file written, and a refit for each camera that had k3.

    Raises
    ------
    FormatError
        A camera has skew, or its refit differs by more than ``request.max_refit_px``
        (no file is written then).
    """
    path = target_file(request.out_path, "camchain.yaml")
    cameras = request.cameras
    doc: dict = {}
    refits: list[RadtanRefit] = []
    comments: list[str] = []
    for i, posed in enumerate(cameras):
        cam = posed.camera
        refuse_skew(cam, posed.name, path, "Kalibr's pinhole model")
        radtan = cam.dist[:4]
        if cam.dist[4] != 0:
            refit = refit_radtan(cam, posed.name)
            if not refit.max_px <= request.max_refit_px:
                _refuse_refit(refit, path, request.max_refit_px)
            refits.append(refit)
            comments.append(f"cam{i}, {refit.summary()}")
            radtan = refit.camera.dist[:4]
        entry: dict = {}
        if i > 0:
            R_rel, t_rel = relative_pose(cameras[i - 1], posed)
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = R_rel, t_rel
            entry["T_cn_cnm1"] = [float_list(row) for row in T]
        entry.update({
            "cam_overlaps": [j for j in range(len(cameras)) if j != i],
            "camera_model": "pinhole",
            "intrinsics": [float(cam.fx), float(cam.fy), float(cam.cx), float(cam.cy)],
            "distortion_model": "radtan",
            "distortion_coeffs": float_list(radtan),
            "resolution": [int(cam.image_size[0]), int(cam.image_size[1])],
            "rostopic": f"/{safe_file_name(posed.name)}/image_raw",
        })
        doc[f"cam{i}"] = entry
    return ExportResult((dump_yaml(path, doc, comments=tuple(comments)),), tuple(refits))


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
    doc = load_yaml(path, "a Kalibr camchain YAML file", hint)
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
        cams.append(checked_camera(c, "intrinsics", c.check_camera_matrix("intrinsics", K), d,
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
