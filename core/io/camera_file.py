"""``courtside.camera/1``: one calibrated camera, with its uncertainties and its views.

The layout is the one of docs/design.md, plus optional fields: ``"estimated_terms"`` (the
distortion terms the method estimated), ``"notes"`` (what it decided, in words), and in
``"board"`` the estimated bow, ``"warp_m"`` with ``"warp_3sigma_m"``, and
``"warp_shape_m"`` (the five coefficients) when the richer shape was chosen
(:mod:`courtside.core.calibration.board_warp`). Board poses, residuals and corners stay in
memory: a loaded result has them empty.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..board.spec import BoardSpec
from ..calibration.board_warp import BoardWarp, check_warp
from ..calibration.result import CalibrationResult, Intrinsics3Sigma, ViewReport
from ..errors import CourtsideError
from ..files.fields import Fields
from ..files.json_writing import write_json
from ..files.reading import format_tag, read_json
from ..geometry.camera import CameraModel

KIND = "camera"
_HINT = "fix the file or calibrate the camera again (courtside calibrate)"
_SAVE_HINT = "nothing was written: this result cannot be saved, calibrate the camera again"


def camera_to_dict(result: CalibrationResult) -> dict:
    """The ``courtside.camera/1`` document of a calibration result.

    Parameters
    ----------
    result : CalibrationResult

    Returns
    -------
    dict
        JSON data: plain lists, floats, strings and booleans.
    """
    cam, s3 = result.camera, result.sigma3
    views = []
    for v in result.views:
        entry: dict = {"image": v.image, "used": bool(v.used),
                       "rms_px": None if v.rms_px is None else float(v.rms_px)}
        if not v.used:
            entry["rejected_because"] = v.rejected_because
        views.append(entry)
    doc = {
        "format": format_tag(KIND),
        "method": result.method,
        "image_size": [int(cam.image_size[0]), int(cam.image_size[1])],
        "model": cam.model,
        "camera_matrix": cam.K.tolist(),
        "dist_coeffs": [float(d) for d in cam.dist],
        "uncertainty_3sigma": {
            "fx": float(s3.fx), "fy": float(s3.fy), "cx": float(s3.cx), "cy": float(s3.cy),
            "skew": float(s3.skew), "dist_coeffs": [float(d) for d in s3.dist],
        },
        "rms_px": float(result.rms_px),
        "err_px": [float(result.err_px[0]), float(result.err_px[1])],
        "views": views,
        "board": {"cols": int(result.board.cols), "rows": int(result.board.rows),
                  "square_m": float(result.board.square_m)},
    }
    if result.warp is not None:
        doc["board"]["warp_m"] = [float(w) for w in result.warp.warp_m]
        doc["board"]["warp_3sigma_m"] = [float(w) for w in result.warp_sigma3_m]
        if result.warp.rich:
            doc["board"]["warp_shape_m"] = [float(c) for c in result.warp.coefficients]
    if result.estimated:
        doc["estimated_terms"] = list(result.estimated)
    if result.notes:
        doc["notes"] = list(result.notes)
    return doc


def camera_from_dict(doc: dict, source: str | os.PathLike = "<camera>", *,
                     hint: str = _HINT) -> CalibrationResult:
    """Check a ``courtside.camera/1`` document and build the result it describes.

    Parameters
    ----------
    doc : dict
        The parsed document (its ``"format"`` already checked by :func:`read_json`).
    source : str or path-like
        The file, named in error messages.
    hint : str
        What the user can do, appended to error messages.

    Returns
    -------
    CalibrationResult
        Board poses, residuals and corners empty.

    Raises
    ------
    FormatError
        A field is missing, of the wrong type or shape, non-finite or out of range.
    """
    f = Fields(doc, source, hint=hint)
    method = f.string("method")
    size = f.image_size("image_size")
    K = f.camera_matrix("camera_matrix")
    model = f.lens_model()
    camera = CameraModel.from_matrix(K, f.model_dist(model), size, model)

    u = f.sub("uncertainty_3sigma")
    sigma3 = Intrinsics3Sigma(
        fx=u.number("fx", minimum=0.0), fy=u.number("fy", minimum=0.0),
        cx=u.number("cx", minimum=0.0), cy=u.number("cy", minimum=0.0),
        skew=u.number("skew", minimum=0.0), dist=u.model_dist(model),
    )
    if (sigma3.dist < 0).any():
        u.fail("dist_coeffs", "must hold non-negative uncertainties")

    rms = f.number("rms_px", minimum=0.0)
    err = f.array("err_px", (2,))
    if (err < 0).any():
        f.fail("err_px", f"must be two non-negative standard deviations, got {err.tolist()}")

    views = []
    for v in f.items("views"):
        used = v.boolean("used")
        views.append(ViewReport(
            image=v.string("image"), used=used,
            rms_px=v.number("rms_px", minimum=0.0, optional=True),
            rejected_because=v.string("rejected_because", optional=True),
        ))

    b = f.sub("board")
    board = BoardSpec(b.integer("cols", minimum=2), b.integer("rows", minimum=2),
                      b.number("square_m", positive=True))
    warp, warp_sigma3 = None, None
    if b.has("warp_m"):
        bow = b.array("warp_m", (2,))
        warp = BoardWarp.for_board(board, bow)
        if b.has("warp_shape_m"):
            warp = BoardWarp.for_board(board, b.array("warp_shape_m", (5,)))
            if not np.allclose(warp.warp_m, bow, rtol=1e-6, atol=1e-9):
                b.fail("warp_shape_m", f"gives a bow of {warp.warp_m.tolist()} m at the "
                       f"centre, but warp_m says {bow.tolist()}")
        try:
            check_warp(warp)
        except CourtsideError as e:
            b.fail("warp_m", str(e))
        if b.has("warp_3sigma_m"):
            warp_sigma3 = b.array("warp_3sigma_m", (2,))
            if (warp_sigma3 < 0).any():
                b.fail("warp_3sigma_m", "must hold two non-negative uncertainties")

    estimated = f.strings("estimated_terms")
    unknown = [t for t in estimated if t not in camera.dist_names]
    if unknown:
        f.fail("estimated_terms", f"names unknown terms {unknown}; expected some of "
               f"{list(camera.dist_names)}")
    return CalibrationResult(
        method=method, camera=camera, sigma3=sigma3, rms_px=rms,
        err_px=(float(err[0]), float(err[1])), views=tuple(views), board=board,
        estimated=estimated, notes=f.strings("notes"), warp=warp, warp_sigma3_m=warp_sigma3,
    )


def save_camera(path: str | os.PathLike, result: CalibrationResult) -> Path:
    """Write a calibration result as ``courtside.camera/1``, atomically.

    The document is checked as :func:`load_camera` would check it before anything is
    written, so a saved file always loads.

    Parameters
    ----------
    path : str or path-like
    result : CalibrationResult

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    FormatError
        The result holds a value the format cannot (NaN, a negative uncertainty ...).
    """
    doc = camera_to_dict(result)
    camera_from_dict(doc, Path(path), hint=_SAVE_HINT)
    return write_json(path, doc)


def load_camera(path: str | os.PathLike) -> CalibrationResult:
    """Read a ``courtside.camera/1`` file.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    CalibrationResult
        Views, uncertainties and board restored; board poses, residuals and corners empty.

    Raises
    ------
    InputFileError
        The file is missing or unreadable.
    FormatError
        It is not a valid ``courtside.camera/1`` file; the message names the field.
    """
    return camera_from_dict(read_json(path, KIND), Path(path))
