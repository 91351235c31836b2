"""``courtside.rig/1``: cameras posed in one world frame, and the stereo report.

The layout is the one of docs/design.md. Besides the contract's stereo fields, ``"stereo"``
may hold the optional ``rotation_3sigma_rad``, ``translation_3sigma_m``, ``pairs_used`` and
``relative_pose_cov`` of :class:`~courtside.core.geometry.rig.StereoReport`. The last is the
6x6 covariance of the second camera's pose with respect to the first, over ``[rvec (rad), t
(m)]``, as a list of 6 rows; files without it load with ``None``.

A rig registered to the court also holds ``"registration"`` (docs/design.md): how each
camera was posed (:class:`~courtside.core.geometry.rig.RegistrationReport`), with its pose
covariance over ``[r (rad), t_cam_court (m)]``, ``r`` a small rotation applied on the left of
``R``. Each line entry may also hold ``width_3sigma_m``; ``edge_rms_px`` is null for a camera
posed on clicks alone.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..files.fields import Fields
from ..files.json_writing import write_json
from ..files.reading import format_tag, read_json
from ..geometry.camera import CameraModel
from ..geometry.rig import (
    CameraRegistration,
    FlaggedPair,
    LineWidth,
    PosedCamera,
    RegistrationReport,
    Rig,
    StereoReport,
)

KIND = "rig"
_HINT = "fix the file or calibrate the rig again (courtside stereo-calibrate)"
_SAVE_HINT = "nothing was written: this rig cannot be saved, calibrate it again"


def _floats(values) -> list[float]:
    return [float(v) for v in np.asarray(values, dtype=float).reshape(-1)]


def rig_to_dict(rig: Rig) -> dict:
    """The ``courtside.rig/1`` document of a rig.

    Parameters
    ----------
    rig : Rig

    Returns
    -------
    dict
        JSON data: plain lists, floats, strings and booleans. ``"stereo"`` is present only
        when ``rig.stereo`` is.
    """
    cameras = []
    for pc in rig.cameras:
        cam = pc.camera
        cameras.append({
            "name": pc.name,
            "image_size": [int(cam.image_size[0]), int(cam.image_size[1])],
            "model": cam.model,
            "camera_matrix": cam.K.tolist(),
            "dist_coeffs": _floats(cam.dist),
            "R": np.asarray(pc.R_cam_world, dtype=float).reshape(3, 3).tolist(),
            "t": _floats(pc.t_cam_world),
        })
    doc: dict = {"format": format_tag(KIND), "frame": rig.frame, "cameras": cameras}
    s = rig.stereo
    if s is not None:
        doc["stereo"] = {
            "rms_px": float(s.rms_px),
            "epipolar_px": float(s.epipolar_px),
            "baseline_m": float(s.baseline_m),
            "baseline_3sigma_m": float(s.baseline_3sigma_m),
            "rigid": bool(s.rigid),
            "flagged_pairs": [{"pair": int(p.pair), "left": p.left, "right": p.right,
                               "reason": p.reason} for p in s.flagged_pairs],
            "rotation_3sigma_rad": _floats(s.rotation_3sigma_rad),
            "translation_3sigma_m": _floats(s.translation_3sigma_m),
            "pairs_used": int(s.pairs_used),
        }
        if s.relative_pose_cov is not None:
            doc["stereo"]["relative_pose_cov"] = np.asarray(
                s.relative_pose_cov, dtype=float).tolist()
    if rig.registration is not None:
        doc["registration"] = registration_to_dict(rig.registration)
    return doc


def registration_to_dict(reg: RegistrationReport) -> dict:
    """The ``"registration"`` block of a rig file."""
    cameras = {}
    for c in reg.cameras:
        cameras[c.name] = {
            "position_m": _floats(c.position_m),
            "position_3sigma_m": _floats(c.position_3sigma_m),
            "rotation_3sigma_deg": float(c.rotation_3sigma_deg),
            "edge_rms_px": None if c.edge_rms_px is None else float(c.edge_rms_px),
            "lines": {ln.line: {"edge_points": int(ln.edge_points), "rms_px": float(ln.rms_px),
                                "width_m": float(ln.width_m),
                                "width_3sigma_m": float(ln.width_3sigma_m)}
                      for ln in c.lines},
        }
    out = {"method": reg.method, "cameras": cameras,
           "pose_cov": {c.name: np.asarray(c.pose_cov, dtype=float).tolist()
                        for c in reg.cameras}}
    response = {c.name: {"sigma": _floats(c.intrinsics_sigma),
                         "pose_per_sigma": np.asarray(c.pose_from_intrinsics,
                                                      dtype=float).tolist()}
                for c in reg.cameras
                if c.pose_from_intrinsics is not None and c.intrinsics_sigma is not None}
    if response:
        out["intrinsics_response"] = response
    return out


def _registration_from_fields(f: Fields, names: dict[str, int]) -> RegistrationReport:
    """The ``registration``; ``names`` maps each camera of the rig to its number of
    intrinsics (fx, fy, cx, cy and its distortion terms)."""
    method = f.string("method")
    if method not in ("lines", "points"):
        f.fail("method", f'must be "lines" or "points", got {method!r}')
    cams_f, covs_f = f.sub("cameras"), f.sub("pose_cov")
    resp_f = f.sub("intrinsics_response") if f.has("intrinsics_response") else None
    for name in resp_f.data if resp_f is not None else ():
        if name not in cams_f.data:
            resp_f.fail(name, "is the response of a camera the registration does not list "
                        "under \"cameras\"")
    for name in covs_f.data:
        if name not in cams_f.data:
            covs_f.fail(name, "is the covariance of a camera the registration does not list "
                        "under \"cameras\"")
    cameras = []
    for name in cams_f.data:
        if name not in names:
            cams_f.fail(name, f"names a camera the rig does not have (its cameras: "
                        f"{', '.join(sorted(names))})")
        c = cams_f.sub(name)
        lines = []
        for line in (c.sub("lines").data if c.has("lines") else {}):
            ln = c.sub("lines").sub(line)
            lines.append(LineWidth(line, ln.integer("edge_points", minimum=0),
                                   ln.number("rms_px", minimum=0.0),
                                   ln.number("width_m", positive=True),
                                   ln.number("width_3sigma_m", minimum=0.0, optional=True,
                                             default=0.0)))
        cov = _covariance(covs_f, name)
        if cov is None:
            covs_f.fail(name, "is missing: every registered camera needs its pose covariance")
        sigma3 = c.array("position_3sigma_m", (3,))
        if (sigma3 < 0).any():
            c.fail("position_3sigma_m", f"must be non-negative, got {sigma3.tolist()}")
        cameras.append(CameraRegistration(
            name, tuple(float(v) for v in c.array("position_m", (3,))),
            tuple(float(v) for v in sigma3),
            c.number("rotation_3sigma_deg", minimum=0.0),
            c.number("edge_rms_px", minimum=0.0, optional=True, default=None),
            tuple(lines), tuple(tuple(float(v) for v in row) for row in cov),
            *_response(resp_f, name, names[name])))
    return RegistrationReport(method, tuple(cameras))


def _response(f: Fields | None, name: str, n_intrinsics: int) -> tuple:
    """A camera's ``intrinsics_response`` as ``(pose_per_sigma (6 x K), sigma (K))``, or
    Nones when absent; ``K`` is 4 + the camera's number of distortion terms."""
    if f is None or not f.has(name):
        return None, None
    r = f.sub(name)
    a = r.array("pose_per_sigma", (6, n_intrinsics))
    sig = r.array("sigma", (n_intrinsics,))
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(sig))):
        r.fail("pose_per_sigma", "and sigma must hold finite numbers")
    if (sig < 0).any():
        r.fail("sigma", f"must be non-negative, got {sig.tolist()}")
    return (tuple(tuple(float(v) for v in row) for row in a),
            tuple(float(v) for v in sig))


def _non_negative_triple(f: Fields, key: str) -> tuple[float, float, float]:
    if not f.has(key):
        return (0.0, 0.0, 0.0)
    v = f.array(key, (3,))
    if (v < 0).any():
        f.fail(key, f"must hold non-negative uncertainties, got {v.tolist()}")
    return (float(v[0]), float(v[1]), float(v[2]))


def _covariance(f: Fields, key: str) -> np.ndarray | None:
    """An optional symmetric 6x6 covariance with a non-negative diagonal."""
    if not f.has(key):
        return None
    C = f.array(key, (6, 6))
    asym = float(np.max(np.abs(C - C.T)))
    if asym > 1e-9 * max(float(np.max(np.abs(C))), 1e-300):
        f.fail(key, f"must be a symmetric covariance matrix; it differs from its transpose "
               f"by {asym:.2g}")
    if (np.diag(C) < 0).any():
        f.fail(key, f"must have non-negative variances on its diagonal, got "
               f"{np.diag(C).tolist()}")
    return C


def _stereo_from_fields(s: Fields) -> StereoReport:
    flagged = tuple(
        FlaggedPair(pair=p.integer("pair", minimum=0), left=p.string("left"),
                    right=p.string("right"), reason=p.string("reason"))
        for p in (s.items("flagged_pairs") if s.has("flagged_pairs") else [])
    )
    return StereoReport(
        rms_px=s.number("rms_px", minimum=0.0),
        epipolar_px=s.number("epipolar_px", minimum=0.0),
        baseline_m=s.number("baseline_m", minimum=0.0),
        baseline_3sigma_m=s.number("baseline_3sigma_m", minimum=0.0),
        rigid=s.boolean("rigid"),
        flagged_pairs=flagged,
        rotation_3sigma_rad=_non_negative_triple(s, "rotation_3sigma_rad"),
        translation_3sigma_m=_non_negative_triple(s, "translation_3sigma_m"),
        pairs_used=s.integer("pairs_used", minimum=0, optional=True, default=0),
        relative_pose_cov=_covariance(s, "relative_pose_cov"),
    )


def rig_from_dict(doc: dict, source: str | os.PathLike = "<rig>", *,
                  hint: str = _HINT) -> Rig:
    """Check a ``courtside.rig/1`` document and build the rig it describes.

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
    Rig

    Raises
    ------
    FormatError
        A field is missing, of the wrong type or shape, or non-finite; a rotation is not
        one; fewer than two cameras; two cameras share a name.
    """
    f = Fields(doc, source, hint=hint)
    frame = f.string("frame")
    cameras = []
    seen: set[str] = set()
    for c in f.items("cameras", min_len=2):
        name = c.string("name")
        if name in seen:
            f.fail("cameras", f"names the camera {name!r} twice; camera names must be unique")
        seen.add(name)
        model = c.lens_model()
        camera = CameraModel.from_matrix(c.camera_matrix("camera_matrix"), c.model_dist(model),
                                         c.image_size("image_size"), model)
        cameras.append(PosedCamera(name, camera, c.rotation("R"), c.array("t", (3,))))
    stereo = _stereo_from_fields(f.sub("stereo")) if f.has("stereo") else None
    registration = None
    if f.has("registration"):
        sizes = {c.name: 4 + len(c.camera.dist) for c in cameras}
        registration = _registration_from_fields(f.sub("registration"), sizes)
    return Rig(cameras=tuple(cameras), frame=frame, stereo=stereo, registration=registration)


def save_rig(path: str | os.PathLike, rig: Rig) -> Path:
    """Write a rig as ``courtside.rig/1``, atomically.

    The document is checked as :func:`load_rig` would check it before anything is
    written, so a saved file always loads.

    Parameters
    ----------
    path : str or path-like
    rig : Rig

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    FormatError
        The rig holds something the format cannot (NaN, a non-rotation, one camera ...).
    """
    doc = rig_to_dict(rig)
    rig_from_dict(doc, Path(path), hint=_SAVE_HINT)
    return write_json(path, doc)


def load_rig(path: str | os.PathLike) -> Rig:
    """Read a ``courtside.rig/1`` file.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    Rig

    Raises
    ------
    InputFileError
        The file is missing or unreadable.
    FormatError
        It is not a valid ``courtside.rig/1`` file; the message names the field.
    """
    return rig_from_dict(read_json(path, KIND), Path(path))
