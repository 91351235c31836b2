"""Kalibr camchain YAML: ``cam0``, ``cam1`` ..., each ``camera_model: pinhole`` with its
``distortion_model``, and ``T_cn_cnm1`` (the camera from the one before it) for ``cam1`` on.
The file is ``camchain.yaml`` in a folder.

==================  ==============================================================
lens model          ``distortion_model`` (``distortion_coeffs``)
==================  ==============================================================
pinhole-opencv5     ``radtan`` (k1, k2, p1, p2), refit when k3 is not zero
pinhole-opencv8     ``radtan``, refit when k3 to k6 are not all zero
pinhole-opencv12    ``radtan``, refit when k3 to s4 are not all zero
fisheye-kb4         ``equidistant`` (k1, k2, k3, k4: Kalibr's ``pinhole-equi``)
==================  ==============================================================

A refit (:mod:`.lens_refit`) fits k1, k2, p1, p2 again over the camera's whole image and is
refused when it moves a pixel by more than the request's ``max_refit_px``; its figures are
written as comments at the top of the file and returned in :attr:`ExportResult.refits`.
``pinhole`` has no skew: a camera with skew is refused.
"""

from __future__ import annotations

import os
import re

import numpy as np

from ...files.fields import Fields
from ...geometry.camera import CameraModel
from ...geometry.distortion import MODEL_TERMS, is_fisheye
from ...geometry.rig import PosedCamera, Rig
from .cameras import checked_camera, refuse_skew
from .destination import safe_file_name, target_file
from .lens_refit import FormatLens, LensRefit, refit_lens, written_camera
from .request import ExportRequest, ExportResult
from .stereo import relative_pose
from .yaml_text import dump_yaml, float_list, load_yaml

RADTAN = FormatLens("Kalibr", "radtan", "pinhole-opencv5", ("k1", "k2", "p1", "p2"))
EQUIDISTANT = FormatLens("Kalibr", "equidistant", "fisheye-kb4", MODEL_TERMS["fisheye-kb4"])


def kalibr_lens(cam: CameraModel) -> FormatLens:
    """Kalibr's distortion model for a camera: ``equidistant`` for a fisheye, ``radtan``
    (refit when the camera has k3 or higher terms) for a pinhole camera.

    Parameters
    ----------
    cam : CameraModel

    Returns
    -------
    FormatLens
    """
    return EQUIDISTANT if is_fisheye(cam.model) else RADTAN


def refit_radtan(camera: CameraModel, name: str = "camera") -> LensRefit:
    """:func:`.lens_refit.refit_lens` into Kalibr's ``radtan`` (k1, k2, p1, p2).

    Parameters
    ----------
    camera : CameraModel
        A pinhole camera; with only k1, k2, p1, p2 non-zero the refit gives back its own
        coefficients.
    name : str
        The camera's name, kept in the result for messages.

    Returns
    -------
    LensRefit
    """
    return refit_lens(camera, RADTAN, name)


def export_kalibr(request: ExportRequest) -> ExportResult:
    """Write the cameras as a Kalibr camchain, each camera posed from the one before it.

    Parameters
    ----------
    request : ExportRequest
        Any number of cameras; pinhole cameras with k3 or higher terms are refit (see the
        module notes).

    Returns
    -------
    ExportResult
        The one file written, and a refit for each camera refit.

    Raises
    ------
    FormatError
        A camera has skew, or its refit differs by more than ``request.max_refit_px``
        (no file is written then).
    """
    path = target_file(request.out_path, "camchain.yaml")
    cameras = request.cameras
    doc: dict = {}
    refits: list[LensRefit] = []
    comments: list[str] = []
    for i, posed in enumerate(cameras):
        lens = kalibr_lens(posed.camera)
        refuse_skew(posed.camera, posed.name, path, "Kalibr's pinhole model")
        cam, refit = written_camera(posed.camera, lens, name=posed.name, path=path,
                                    max_refit_px=request.max_refit_px)
        if refit is not None:
            refits.append(refit)
            comments.append(f"cam{i}, {refit.summary()}")
        coeffs = dict(zip(cam.dist_names, cam.dist, strict=True))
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
            "distortion_model": lens.name,
            "distortion_coeffs": float_list([coeffs[t] for t in lens.terms]),
            "resolution": [int(cam.image_size[0]), int(cam.image_size[1])],
            "rostopic": f"/{safe_file_name(posed.name)}/image_raw",
        })
        doc[f"cam{i}"] = entry
    return ExportResult((dump_yaml(path, doc, comments=tuple(comments)),), tuple(refits))


def import_kalibr_yaml(path: str | os.PathLike) -> CameraModel | Rig:
    """Read a Kalibr camchain YAML file (``pinhole`` cameras: ``radtan``, ``equidistant`` or
    ``none``).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    CameraModel or Rig
        A camera for a one-camera chain; otherwise a rig in the frame of ``cam0``, each
        camera named after its ``rostopic`` (``/left/image_raw`` gives ``"left"``) or
        ``cam<i>``. ``radtan`` and ``none`` give the 5-term pinhole model (k3 = 0),
        ``equidistant`` the Kannala-Brandt fisheye (``fisheye-kb4``).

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
        if model in (RADTAN.name, EQUIDISTANT.name):
            lens = RADTAN if model == RADTAN.name else EQUIDISTANT
            d = c.array("distortion_coeffs", (len(lens.terms),))
        elif model == "none":
            lens, d = RADTAN, np.zeros(4)
        else:
            c.fail("distortion_model", f"is {model!r}; courtside reads radtan, equidistant "
                   "(or none)")
        K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
        cams.append(checked_camera(c, "intrinsics", c.check_camera_matrix("intrinsics", K), d,
                                   c.image_size("resolution"), lens.model))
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
