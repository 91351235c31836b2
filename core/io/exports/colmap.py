"""COLMAP ``cameras.txt``: one line a camera, no poses (COLMAP keeps those in ``images.txt``).

==================  =================================================================
lens model          COLMAP model (parameters after fx, fy, cx, cy)
==================  =================================================================
pinhole-opencv5     ``OPENCV`` (k1, k2, p1, p2) when k3 = 0, else ``FULL_OPENCV``
pinhole-opencv8     ``FULL_OPENCV`` (k1, k2, p1, p2, k3, k4, k5, k6); ``OPENCV`` when
                    k3 to k6 are zero
pinhole-opencv12    ``FULL_OPENCV``, refit over the image when s1-s4 are not zero
                    (:mod:`.lens_refit`; the figure is a comment above the camera's
                    line and in :attr:`ExportResult.refits`)
fisheye-kb4         ``OPENCV_FISHEYE`` (k1, k2, k3, k4, as ``cv2.fisheye``)
==================  =================================================================

No COLMAP model has skew: a camera with skew is refused. COLMAP puts the centre of the
top-left pixel at (0.5, 0.5) where OpenCV and courtside put it at (0, 0): the principal point
is shifted by half a pixel on the way out and back on the way in. The file is
``cameras.txt`` in a folder.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ...errors import FormatError
from ...files.atomic import write_text_atomic
from ...files.reading import read_text
from ...geometry.camera import CameraModel
from ...geometry.distortion import MODEL_TERMS, is_fisheye
from .cameras import refuse_skew
from .destination import target_file
from .lens_refit import FormatLens, written_camera
from .request import ExportRequest, ExportResult

HEADER = ("# Camera list with one line of data per camera:\n"
          "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n")
# COLMAP models and where their parameters go in [fx, fy, cx, cy, *dist].
MODELS = {
    "SIMPLE_PINHOLE": (0, 2, 3), "PINHOLE": (0, 1, 2, 3),
    "SIMPLE_RADIAL": (0, 2, 3, 4), "RADIAL": (0, 2, 3, 4, 5),
    "OPENCV": (0, 1, 2, 3, 4, 5, 6, 7), "FULL_OPENCV": (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11),
    "OPENCV_FISHEYE": (0, 1, 2, 3, 4, 5, 6, 7),
}
OPENCV = FormatLens("COLMAP", "OPENCV", "pinhole-opencv5", ("k1", "k2", "p1", "p2"))
FULL_OPENCV = FormatLens("COLMAP", "FULL_OPENCV", "pinhole-opencv8",
                         MODEL_TERMS["pinhole-opencv8"])
OPENCV_FISHEYE = FormatLens("COLMAP", "OPENCV_FISHEYE", "fisheye-kb4",
                            MODEL_TERMS["fisheye-kb4"])


def colmap_lens(cam: CameraModel) -> FormatLens:
    """The COLMAP model a camera is written with: the smallest that holds it, or
    ``FULL_OPENCV`` (refit) for a 12-term camera with thin-prism terms.

    Parameters
    ----------
    cam : CameraModel

    Returns
    -------
    FormatLens
        ``OPENCV_FISHEYE`` for a fisheye; ``OPENCV`` for a pinhole camera without k3 to k6;
        ``FULL_OPENCV`` otherwise.
    """
    if is_fisheye(cam.model):
        return OPENCV_FISHEYE
    return OPENCV if OPENCV.holds(cam) else FULL_OPENCV


def colmap_line(camera_id: int, cam: CameraModel, lens: FormatLens) -> str:
    """One ``cameras.txt`` line.

    Parameters
    ----------
    camera_id : int
    cam : CameraModel
        Without skew, in ``lens.model`` with only ``lens.terms`` non-zero.
    lens : FormatLens
        The COLMAP model (:func:`colmap_lens`).

    Returns
    -------
    str
        The line, newline included; each value written in full (``repr``).
    """
    coeffs = dict(zip(cam.dist_names, cam.dist, strict=True))
    params = [cam.fx, cam.fy, cam.cx + 0.5, cam.cy + 0.5, *(coeffs[t] for t in lens.terms)]
    w, h = cam.image_size
    return f"{camera_id} {lens.name} {w} {h} " + " ".join(repr(float(v)) for v in params) + "\n"


def export_colmap(request: ExportRequest) -> ExportResult:
    """Write the cameras as a COLMAP ``cameras.txt``, ``CAMERA_ID`` 1, 2 ... in order.

    Parameters
    ----------
    request : ExportRequest
        Any number of cameras; their poses are not kept.

    Returns
    -------
    ExportResult
        The one file written, and a refit for each 12-term camera with thin-prism terms.

    Raises
    ------
    FormatError
        A camera has skew, or its refit differs by more than ``request.max_refit_px`` (no
        file is written then).
    """
    path = target_file(request.out_path, "cameras.txt")
    lines, refits = [], []
    for i, posed in enumerate(request.cameras, start=1):
        lens = colmap_lens(posed.camera)
        refuse_skew(posed.camera, posed.name, path, f"COLMAP's {lens.name} model")
        cam, refit = written_camera(posed.camera, lens, name=posed.name, path=path,
                                    max_refit_px=request.max_refit_px)
        if refit is not None:
            refits.append(refit)
            lines.append(f"# camera {i}, {refit.summary()}\n")
        lines.append(colmap_line(i, cam, lens))
    header = [HEADER, f"# Number of cameras: {len(request.cameras)}\n"]
    return ExportResult((write_text_atomic(path, "".join(header + lines)),), tuple(refits))


def import_colmap_cameras(path: str | os.PathLike) -> dict[int, CameraModel]:
    """Read a COLMAP ``cameras.txt`` (``SIMPLE_PINHOLE``, ``PINHOLE``, ``SIMPLE_RADIAL``,
    ``RADIAL``, ``OPENCV``, ``FULL_OPENCV`` and ``OPENCV_FISHEYE``).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    dict of int to CameraModel
        By ``CAMERA_ID``, in file order: ``OPENCV_FISHEYE`` gives a ``fisheye-kb4`` camera,
        the others the smallest pinhole model that holds their non-zero terms
        (``FULL_OPENCV`` with k4, k5 or k6 the 8-term one). ``cameras.txt`` holds no
        poses (COLMAP keeps them in ``images.txt``), so a rig cannot be rebuilt from it.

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
        if model not in MODELS:
            raise bad(f"camera model {model} is not one courtside reads ({', '.join(MODELS)})")
        slots = MODELS[model]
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
            cameras[cam_id] = (
                CameraModel.from_matrix(K, v[4:8], (w, h), OPENCV_FISHEYE.model)
                if model == "OPENCV_FISHEYE" else CameraModel.from_matrix(K, v[4:], (w, h)))
        except FormatError as exc:
            raise bad(str(exc)) from exc
    if not cameras:
        raise FormatError(f"{p} holds no camera line; {hint}")
    return cameras
