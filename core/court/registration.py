"""Register a calibrated stereo rig to the court from clicked court keypoints.

Each camera's clicked keypoints (named as in :data:`courtside.core.court.model.KEYPOINTS`)
first give that camera's court pose on its own (``cv2.solvePnP``: IPPE on the ground points
for a start, then iterative refinement); the best of them, carried to the first camera
through the rig, starts the fit.

The fit is refined jointly with the stereo calibration. Its parameters are the first
camera's court pose (6) and the pose of the second camera relative to the first (6); its
residuals are every keypoint's reprojection error in every camera divided by the clicked
points' noise ``point_sigma_px``, and a Gaussian prior that keeps the relative pose near the
stereo calibration's, whitened by that calibration's covariance
(:attr:`courtside.core.geometry.rig.StereoReport.relative_pose_cov`). This is the linearized
equivalent of one bundle adjustment over the stereo board views and the court keypoints
together: the board views enter through the Gaussian they left on the relative pose. Further
cameras keep their rig pose relative to the first.

A rig without that covariance (a file written before it was kept, or a rig without a stereo
report) has its relative poses held fixed, and the result says so. A relative pose that moves
by many of its sigmas means the rig changed between the stereo calibration and the
registration (a camera was bumped); the result warns about it.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from ..errors import CourtsideError, FormatError
from ..files.reading import read_json
from ..geometry.rig import PosedCamera, Rig
from ..geometry.rotations import (
    log_rotation,
    rotation_angle,
    rotation_from_rvec,
    rvec_from_rotation,
)
from .clicked_pose import (
    ClickError,
    check_camera_points,
    click_errors,
    click_limit_sigmas,
    pose_from_clicks,
    studentized_from_fit,
)
from .rig_fusion import BUMP_SIGMAS, whitener

POINT_SIGMA_PX = 1.0  # default noise (std, each axis) of a clicked keypoint, pixels
RELATIVE_POSE_JOINT = "refined jointly"
RELATIVE_POSE_FIXED = "held fixed (no stereo covariance in the rig)"


@dataclass(frozen=True)
class Registration:
    """A rig registered to the court.

    Attributes
    ----------
    rig : Rig
        The cameras posed in the court frame (``frame == "court"``), stereo report kept as
        the stereo calibration wrote it (its relative pose covariance included).
    per_point_px : dict of str to dict of str to float
        ``per_point_px[camera][keypoint]``: reprojection error in pixels after the fit.
    camera_positions : dict of str to ndarray, shape (3,)
        Each camera's optical centre in the court frame, metres.
    rms_px : float
        Root mean square reprojection error over every point of every camera.
    relative_pose : str
        :data:`RELATIVE_POSE_JOINT` (``"refined jointly"``) when the second camera's pose
        relative to the first was refined with the stereo covariance as its prior, or
        :data:`RELATIVE_POSE_FIXED` (``"held fixed (no stereo covariance in the rig)"``).
    relative_pose_moved_deg, relative_pose_moved_mm : float
        How far the refinement moved the relative pose from the stereo calibration's: the
        angle of the rotation change (degrees) and the length of the translation change
        (millimetres). 0 when held fixed.
    relative_pose_moved_sigmas : float or None
        That move as a Mahalanobis distance under the stereo covariance (floored at
        :data:`~courtside.core.court.rig_fusion.PRIOR_FLOOR_SIGMA`; 6 degrees of freedom);
        ``None`` when held fixed.
    warnings : tuple of str
        Things the user should know, such as a relative pose that moved by more than
        ``bump_sigmas`` (the rig was probably bumped after the stereo calibration).
    pose_cov : dict of str to ndarray, shape (6, 6)
        Each camera's pose covariance over ``[r, t]``, ``r`` a small rotation (radians) on
        the left of its ``R_cam_world``, from the clicks' noise and the stereo prior.
    """

    rig: Rig
    per_point_px: dict[str, dict[str, float]]
    camera_positions: dict[str, np.ndarray]
    rms_px: float
    relative_pose: str = RELATIVE_POSE_FIXED
    relative_pose_moved_deg: float = 0.0
    relative_pose_moved_mm: float = 0.0
    relative_pose_moved_sigmas: float | None = None
    warnings: tuple[str, ...] = ()
    pose_cov: dict[str, np.ndarray] = field(default_factory=dict)


def _relative_to_first(rig: Rig) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each camera's pose relative to the first camera, ``x_i = R_i0 x_0 + t_i0``."""
    c0 = rig.cameras[0]
    out = {}
    for c in rig.cameras:
        R_i0 = c.R_cam_world @ c0.R_cam_world.T
        out[c.name] = (R_i0, c.t_cam_world - R_i0 @ c0.t_cam_world)
    return out


def register_court(rig: Rig, points: dict[str, dict[str, tuple[float, float]]], *,
                   max_px: float | None = None, point_sigma_px: float = POINT_SIGMA_PX,
                   bump_sigmas: float = BUMP_SIGMAS, court: str = "doubles") -> Registration:
    """Pose a calibrated rig in the court frame from clicked court keypoints.

    Parameters
    ----------
    rig : Rig
        The calibrated cameras in any common frame (usually ``"left"``, from
        ``stereo-calibrate``). When ``rig.stereo.relative_pose_cov`` is known, the second
        camera's pose relative to the first is refined jointly with the court pose, with
        that covariance as its prior; otherwise all relative poses are kept exactly.
        Cameras after the second always keep their pose relative to the first.
    points : dict
        ``{camera_name: {keypoint_name: (u, v)}}``, distorted pixels, keypoint names from
        :data:`courtside.core.court.model.KEYPOINTS`. Every camera named must have at least
        4 keypoints, not all on one line. Rig cameras without points are posed through the
        rig.
    max_px : float, optional
        The largest reprojection error any point may keep after the fit. By default the
        limit is a test scaled to ``point_sigma_px``
        (:func:`courtside.core.court.clicked_pose.click_limit_sigmas`: the chi-square
        quantile at a 1e-3 false-alarm rate over all the clicks).
    point_sigma_px : float
        Noise (standard deviation in u and in v, pixels) of a clicked keypoint: it weighs
        the clicks against the stereo calibration. Default :data:`POINT_SIGMA_PX` (1 px).
    bump_sigmas : float
        A relative pose that moves by more than this Mahalanobis distance gives a warning
        that the rig was probably bumped. Default :data:`BUMP_SIGMAS` (about 5.3).
    court : {"doubles", "singles"}
        A singles court has no doubles sidelines: its keypoints on them do not exist.

    Returns
    -------
    Registration
        Poses, per-point errors, whether and how far the relative pose moved, warnings.

    Raises
    ------
    CourtsideError
        An unknown camera or keypoint name, fewer than 4 keypoints or collinear keypoints in
        a camera, no valid pose, or points that do not fit (the message names the worst of
        them). Also a ``point_sigma_px`` that is not a positive
        number.
    """
    if not (math.isfinite(point_sigma_px) and point_sigma_px > 0):
        raise CourtsideError(f"the clicked points' noise must be a positive number of "
                             f"pixels, got {point_sigma_px:g} (--point-sigma-px)")
    if not points:
        raise CourtsideError("no keypoints given; give clicked court keypoints for at least "
                             "one camera of the rig")
    rig_names = [c.name for c in rig.cameras]
    data: dict[str, tuple[PosedCamera, list[str], np.ndarray, np.ndarray]] = {}
    for cam_name, pts in points.items():
        if cam_name not in rig_names:
            raise CourtsideError(f"keypoints are given for camera {cam_name!r}, which is not "
                                 f"in the rig (its cameras: {', '.join(rig_names)})")
        cam = rig.camera(cam_name)
        names, X, uv = check_camera_points(cam_name, pts, court=court)
        data[cam_name] = (cam, names, X, uv)

    rel0 = _relative_to_first(rig)
    cov = rig.stereo.relative_pose_cov if rig.stereo is not None else None
    joint = cov is not None and len(rig.cameras) >= 2
    second = rig.cameras[1].name if len(rig.cameras) >= 2 else None
    if joint:
        W = whitener(np.asarray(cov, dtype=float))
        R_10, t_10 = rel0[second]
        prior = np.concatenate([rvec_from_rotation(R_10), t_10])

    # Parameters: the first camera's court pose [rvec, t], x_0 = R_0C x_C + t_0C, then (joint
    # only) the second camera's pose relative to the first [rvec, t]. Camera i in the court
    # frame: R_iC = R_i0 R_0C, t_iC = R_i0 t_0C + t_i0.
    def poses(params: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        R_0C, t_0C = rotation_from_rvec(params[:3]), params[3:6]
        rel = dict(rel0)
        if joint:
            rel[second] = (rotation_from_rvec(params[6:9]), params[9:12])
        return {n: (R_i0 @ R_0C, R_i0 @ t_0C + t_i0) for n, (R_i0, t_i0) in rel.items()}

    def residuals(params: np.ndarray) -> np.ndarray:
        ps = poses(params)
        parts = [(cam.camera.project(X, *ps[n]) - uv).ravel() / point_sigma_px
                 for n, (cam, _, X, uv) in data.items()]
        if joint:
            parts.append(W @ (params[6:12] - prior))
        return np.concatenate(parts)

    candidates = []
    for n, (cam, _, X, uv) in data.items():
        R_iC, t_iC = pose_from_clicks(cam.name, cam.camera, X, uv)
        R_i0, t_i0 = rel0[n]
        start = [rvec_from_rotation(R_i0.T @ R_iC), R_i0.T @ (t_iC - t_i0)]
        candidates.append(np.concatenate(start + ([prior] if joint else [])))
    x0 = min(candidates, key=lambda p: float(np.sum(residuals(p) ** 2)))
    fit = least_squares(residuals, x0, method="lm", x_scale="jac")
    final = poses(fit.x)

    per_point: dict[str, dict[str, float]] = {}
    all_err: list[float] = []
    for n, (cam, names, X, uv) in data.items():
        R, t = final[n]
        if np.any((X @ R.T + t)[:, 2] <= 0):
            raise CourtsideError(f"camera {n!r}: the fitted pose puts keypoints behind the "
                                 "camera; check the clicks and their names")
        err = click_errors(cam.camera, R, t, X, uv)
        per_point[n] = {k: float(e) for k, e in zip(names, err, strict=True)}
        all_err += [float(e) for e in err]
    rms = float(np.sqrt(np.mean(np.square(all_err))))

    if max_px is not None:
        bad = sorted(((e, n, k) for n, d in per_point.items() for k, e in d.items()
                      if e > max_px), reverse=True)
        limit = f"above {max_px:g} px"
    else:
        # each click studentized by its leverage in the joint fit (the prior rows count)
        order = [(n, k) for n, d in per_point.items() for k in d]
        q = click_limit_sigmas(len(order))
        chi2 = studentized_from_fit(fit.jac, fit.fun, len(order))
        bad = sorted(((per_point[n][k], n, k) for (n, k), c in zip(order, chi2, strict=True)
                      if c > q * q), reverse=True)
        limit = (f"more than clicks of {point_sigma_px:g} px noise allow, by a test "
                 "studentized by each click's leverage")
    if bad:
        listed = ", ".join(f"{n}/{k} {e:.1f} px" for e, n, k in bad[:5])
        more = f" and {len(bad) - 5} more" if len(bad) > 5 else ""
        raise ClickError(
            f"points that do not fit (reprojection error {limit} after the registration): "
            f"{listed}{more}; rms {rms:.1f} px. Check that these clicks are on the keypoints "
            "they are named for, or remove them; if the clicks are rougher, say so with "
            "--point-sigma-px")

    moved_deg = moved_mm = 0.0
    moved_sigmas = None
    warnings: list[str] = []
    if joint:
        R_10_new, t_10_new = rotation_from_rvec(fit.x[6:9]), fit.x[9:12]
        moved_deg = math.degrees(rotation_angle(R_10_new @ R_10.T))
        moved_mm = 1000.0 * float(np.linalg.norm(t_10_new - t_10))
        moved_sigmas = float(np.linalg.norm(W @ (fit.x[6:12] - prior)))
        if moved_sigmas > bump_sigmas:
            first = rig.cameras[0].name
            warnings.append(
                f"the registration moved camera {second!r} relative to camera {first!r} by "
                f"{moved_deg:.3f} degrees and {moved_mm:.1f} mm, {moved_sigmas:.1f} sigma of "
                f"the stereo calibration (more than {bump_sigmas:.1f}): a camera was probably "
                "bumped between the stereo calibration and the registration, or the clicks "
                f"are less precise than {point_sigma_px:g} px; calibrate the stereo pair again")

    pose_cov = _pose_covariances(poses, fit.x, fit.jac)
    cameras = tuple(PosedCamera(c.name, c.camera, final[c.name][0], final[c.name][1])
                    for c in rig.cameras)
    court_rig = replace(rig, cameras=cameras, frame="court")
    positions = {c.name: c.centre_world for c in cameras}
    return Registration(rig=court_rig, per_point_px=per_point, camera_positions=positions,
                        rms_px=rms,
                        relative_pose=RELATIVE_POSE_JOINT if joint else RELATIVE_POSE_FIXED,
                        relative_pose_moved_deg=moved_deg, relative_pose_moved_mm=moved_mm,
                        relative_pose_moved_sigmas=moved_sigmas, warnings=tuple(warnings),
                        pose_cov=pose_cov)


def _pose_covariances(poses, x: np.ndarray, jac: np.ndarray) -> dict[str, np.ndarray]:
    """Each camera's pose covariance over ``[r, t]`` (``r`` a small rotation on the left of
    its fitted rotation), from the fit's parameter covariance ``(J^T J)^-1`` (its
    residuals are whitened) through the Jacobian of the map from parameters to pose."""
    cov = np.linalg.pinv(jac.T @ jac)
    base = poses(x)
    cols: dict[str, list[np.ndarray]] = {n: [] for n in base}
    for i in range(len(x)):
        h = 1e-6
        dx = np.zeros_like(x)
        dx[i] = h
        plus, minus = poses(x + dx), poses(x - dx)
        for n, (R, _) in base.items():
            local = [np.concatenate([log_rotation(q[n][0] @ R.T), q[n][1]])
                     for q in (plus, minus)]
            cols[n].append((local[0] - local[1]) / (2 * h))
    out = {}
    for n, c in cols.items():
        G = np.column_stack(c)
        C = G @ cov @ G.T
        out[n] = 0.5 * (C + C.T)
    return out


def load_points(path: str | os.PathLike) -> dict[str, dict[str, tuple[float, float]]]:
    """Read clicked court keypoints (POINTS.json of docs/design.md).

    The file is ``{"left": {"KEYPOINT": [u, v], ...}, "right": {...}}`` in distorted pixels;
    an optional ``"format": "courtside.points/1"`` is accepted. It is parsed by
    :func:`courtside.core.files.reading.read_json`, as every courtside JSON file is.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    dict
        ``{camera: {keypoint: (u, v)}}``. Keypoint names are checked by
        :func:`register_court`, not here.

    Raises
    ------
    InputFileError
        The file is missing or unreadable.
    FormatError
        Not JSON, a repeated key, a ``"format"`` other than ``courtside.points/1``, not an
        object of objects, a value that is not two finite numbers.
    """
    p = Path(path)
    shape = '{"left": {"near_baseline_singles_left": [u, v], ...}, "right": {...}}'
    hint = f"expected {shape}"
    try:
        doc = read_json(p, "points", format_required=False)
    except FormatError as exc:
        raise FormatError(f"{exc} (a POINTS.json file is {shape})") from exc
    doc.pop("format", None)
    if not doc:
        raise FormatError(f"{p} holds no cameras; {hint}")
    out: dict[str, dict[str, tuple[float, float]]] = {}
    for cam, pts in doc.items():
        if not isinstance(pts, dict):
            raise FormatError(f"{p}: \"{cam}\" must be an object of keypoint: [u, v], got a "
                              f"JSON {type(pts).__name__}; {hint}")
        cam_pts: dict[str, tuple[float, float]] = {}
        for name, uv in pts.items():
            if (not isinstance(uv, list) or len(uv) != 2
                    or not all(isinstance(v, int | float) and not isinstance(v, bool)
                               for v in uv)):
                raise FormatError(f"{p}: \"{cam}\" / \"{name}\" must be [u, v], two numbers "
                                  f"(pixels), got {json.dumps(uv)[:60]}")
            try:
                u, v = float(uv[0]), float(uv[1])
            except OverflowError:  # an integer beyond the float range
                u = v = math.inf
            if not (math.isfinite(u) and math.isfinite(v)):
                raise FormatError(f"{p}: \"{cam}\" / \"{name}\" is not finite")
            cam_pts[name] = (u, v)
        out[cam] = cam_pts
    return out
