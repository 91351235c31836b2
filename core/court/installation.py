"""Register the cameras of an installation to the court, each on its own or as a stereo rig.

Each camera is posed by :func:`register_camera`: from its clicked keypoints
(:mod:`courtside.core.court.clicked_pose`) or, without clicks, from the court found in its
image (:mod:`courtside.core.court.court_finder`); then, with an image, refined on the
painted lines (:mod:`courtside.core.court.line_fit`). Clicks are then tested against the
refined pose: one that the lines contradict is reported, not silently outvoted.

:func:`register_installation` poses every camera and builds the rig. Cameras calibrated
one by one stand anywhere around the court and are posed independently. When the cameras
come from a stereo rig, its relative pose enters as a Gaussian prior (whitened by the stereo
calibration's covariance) and the two line fits are fused with it, each weighted by its
own covariance; a relative pose that moves by many of its sigmas means a bumped camera.
A camera whose new pose disagrees with the previous registration of the installation is
reported the same way: it was bumped or moved since.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import CourtsideError
from ..geometry.camera import CameraModel
from ..geometry.rig import (
    CameraRegistration,
    LineWidth,
    PosedCamera,
    RegistrationReport,
    Rig,
)
from ..progress import Cancelled, Progress, check, report, sub_progress
from .clicked_pose import (
    ClickError,
    check_camera_points,
    click_errors,
    clicks_pose_covariance,
    contradicting_clicks,
    pose_from_clicks,
    studentized_chi2,
)
from .court_finder import find_court
from .line_fit import LineFit, LineReport, position_covariance, refine_on_lines
from .rig_fusion import BUMP_SIGMAS, fuse_with_stereo, pose_change_sigmas

#: The default noise of a clicked keypoint when the clicks only start a line fit, pixels.
START_CLICK_SIGMA_PX = 3.0


@dataclass(frozen=True)
class RegisteredCamera:
    """One camera posed on the court.

    Attributes
    ----------
    name : str
    camera : CameraModel
        Its intrinsics (the distortion refined on the lines when asked for).
    R_cam_court : ndarray, shape (3, 3)
    t_cam_court : ndarray, shape (3,)
    pose_cov : ndarray, shape (6, 6)
        Over ``[r, t]``, ``r`` a small rotation on the left of ``R_cam_court`` (radians).
    position_m, position_3sigma_m : ndarray, shape (3,)
    rotation_3sigma_deg : float
    edge_rms_px : float or None
        None when posed on clicks alone.
    lines : dict of str to LineReport
        Empty when posed on clicks alone.
    click_residuals_px : dict of str to float
        Each click's distance to where the final pose puts its keypoint.
    start : {"clicks", "found"}
        Where the fit started: the clicks, or the court found in the image.
    line_fit : LineFit or None
    fused : bool
        The pose was fused with a stereo calibration after the line fit (its covariance is
        then no longer the line fit's, nor its response to the intrinsics).
    """

    name: str
    camera: CameraModel
    R_cam_court: np.ndarray
    t_cam_court: np.ndarray
    pose_cov: np.ndarray
    position_m: np.ndarray
    position_3sigma_m: np.ndarray
    rotation_3sigma_deg: float
    edge_rms_px: float | None
    lines: dict[str, LineReport]
    click_residuals_px: dict[str, float]
    start: str
    line_fit: LineFit | None = None
    fused: bool = False

    def report(self) -> CameraRegistration:
        """The camera's entry in the rig file's ``"registration"``."""
        lines = tuple(LineWidth(n, r.edge_points, r.rms_px, r.width_m, r.width_3sigma_m)
                      for n, r in self.lines.items() if r.edge_points > 0)
        return CameraRegistration(
            self.name, tuple(float(v) for v in self.position_m),
            tuple(float(v) for v in self.position_3sigma_m), float(self.rotation_3sigma_deg),
            None if self.edge_rms_px is None else float(self.edge_rms_px), lines,
            tuple(tuple(float(v) for v in row) for row in self.pose_cov),
            *_intrinsics_response(None if self.fused else self.line_fit))


def _intrinsics_response(fit: LineFit | None) -> tuple:
    """``(pose_from_intrinsics, intrinsics_sigma)`` of a line fit for the report, or Nones."""
    if fit is None or fit.pose_from_intrinsics is None or fit.intrinsics_sigma is None:
        return None, None
    return (tuple(tuple(float(v) for v in row) for row in fit.pose_from_intrinsics),
            tuple(float(v) for v in fit.intrinsics_sigma))


def _summarize(name: str, camera: CameraModel, R: np.ndarray, t: np.ndarray,
               cov: np.ndarray, **rest) -> RegisteredCamera:
    cov = 0.5 * (cov + cov.T)
    pos_cov = position_covariance(R, t, cov)
    rot_sd = math.sqrt(max(float(np.linalg.eigvalsh(cov[:3, :3]).max()), 0.0))
    return RegisteredCamera(name, camera, R, t, cov, -R.T @ t,
                            3.0 * np.sqrt(np.clip(np.diag(pos_cov), 0, None)),
                            3.0 * math.degrees(rot_sd), **rest)


def register_camera(name: str, camera: CameraModel, *, image: np.ndarray | None = None,
                    points: Mapping[str, tuple[float, float]] | None = None,
                    start_pose: tuple[np.ndarray, np.ndarray] | None = None,
                    point_sigma_px: float = START_CLICK_SIGMA_PX,
                    refine_distortion: bool = False, refine_principal_point: bool = False,
                    intrinsics_sigma: np.ndarray | None = None, court: str = "doubles",
                    progress: Progress | None = None,
                    cancelled: Cancelled | None = None) -> RegisteredCamera:
    """Pose one calibrated camera on the court.

    Parameters
    ----------
    name : str
    camera : CameraModel
    image : ndarray, shape (H, W, 3) or (H, W), optional
        A frame of the court from this camera (BGR uint8): the pose is refined on its lines.
    points : mapping of str to (u, v), optional
        Clicked keypoints (names of :data:`courtside.core.court.model.KEYPOINTS`, distorted
        pixels); at least 4, not on one line. Without them the fit starts at
        ``start_pose``, or the court is found in ``image``.
    start_pose : (R_cam_court, t_cam_court), optional
        Where a fit without clicks starts (a court found before, by
        :func:`~courtside.core.court.court_finder.find_court`); the result's ``start`` is
        then ``"found"``.
    point_sigma_px : float
        The clicks' noise (std per axis, pixels): it scales the test that refuses a click
        the rest contradict, and weighs a clicks-only pose.
    refine_distortion, refine_principal_point : bool
        Refine ``k1, k2`` / ``cx, cy`` on the lines too, with the calibration as the prior
        (:func:`~courtside.core.court.line_fit.refine_on_lines`).
    intrinsics_sigma : ndarray, shape (4 + M,), optional
        Std of ``fx, fy, cx, cy`` and the distortion terms, propagated into the pose covariance.
    court : {"doubles", "singles"}
        A singles court has no doubles sidelines: its keypoints on them do not exist.
    progress, cancelled : callables, optional

    Returns
    -------
    RegisteredCamera

    Raises
    ------
    ClickError
        Unknown keypoint names, too few clicks, clicks on one line, or clicks that
        contradict each other (or the lines).
    CourtsideError
        Neither clicks nor an image; an image of another size than the camera's; no court
        in the image (:class:`~courtside.core.court.court_finder.CourtNotFoundError`); lines
        not found near the clicked pose, or too few of them to pose the camera
        (:class:`~courtside.core.court.line_fit.LineFitError`).
    """
    if not (math.isfinite(point_sigma_px) and point_sigma_px > 0):
        raise CourtsideError(f"the clicked points' noise must be a positive number of "
                             f"pixels, got {point_sigma_px:g} (--point-sigma-px)")
    if image is None and not points:
        raise CourtsideError(f"camera {name!r}: give clicked keypoints (--points) or a frame "
                             "of the court (--court-image) for it")
    if image is None and start_pose is not None:
        raise CourtsideError(f"camera {name!r}: a start pose is refined on a court image; "
                             "give one")
    if image is not None:
        h, w = np.asarray(image).shape[:2]
        if (w, h) != tuple(camera.image_size):
            raise CourtsideError(
                f"camera {name!r}: the court image is {w}x{h} but the camera was calibrated "
                f"at {camera.image_size[0]}x{camera.image_size[1]}; use a frame from this "
                "camera at its calibrated resolution")
    check(cancelled)
    names, X, uv = ([], np.zeros((0, 3)), np.zeros((0, 2)))
    if points:
        names, X, uv = check_camera_points(name, dict(points), court=court)
        R, t = pose_from_clicks(name, camera, X, uv)
        start = "clicks"
        errs = dict(zip(names, click_errors(camera, R, t, X, uv), strict=True))
        if image is None:   # with an image the clicks only start the fit: the lines judge them
            chi2 = dict(zip(names, studentized_chi2(camera, R, t, X, uv, point_sigma_px),
                            strict=True))
            _refuse_contradictions(name, errs, point_sigma_px, studentized=chi2)
    elif start_pose is not None:
        R, t = (np.asarray(v, dtype=float) for v in start_pose)
        start = "found"
    else:
        found = find_court(camera, image, progress=sub_progress(progress, 0.0, 0.5),
                           cancelled=cancelled)
        R, t = found.R_cam_court, found.t_cam_court
        start = "found"
    if image is None:
        cov = clicks_pose_covariance(camera, R, t, X, point_sigma_px)
        report(progress, 1.0, f"camera {name} posed on its clicks")
        return _summarize(name, camera, R, t, cov, edge_rms_px=None, lines={},
                          click_residuals_px=errs, start=start)
    fit = refine_on_lines(camera, image, R, t, refine_distortion=refine_distortion,
                          refine_principal_point=refine_principal_point,
                          intrinsics_sigma=intrinsics_sigma, court=court,
                          progress=sub_progress(progress, 0.5 if start == "found" else 0.0,
                                                1.0),
                          cancelled=cancelled)
    errs = {}
    if names:
        errs = dict(zip(names, click_errors(fit.camera, fit.R_cam_court, fit.t_cam_court,
                                            X, uv), strict=True))
        slack = dict(zip(names, line_width_px(fit.camera, fit.R_cam_court, fit.t_cam_court,
                                              X), strict=True))
        _refuse_contradictions(name, errs, point_sigma_px, slack=slack, against="lines")
    return _summarize(name, fit.camera, fit.R_cam_court, fit.t_cam_court, fit.pose_cov,
                      edge_rms_px=fit.edge_rms_px, lines=dict(fit.lines),
                      click_residuals_px=errs, start=start, line_fit=fit)


def line_width_px(camera: CameraModel, R: np.ndarray, t: np.ndarray, X: np.ndarray
                  ) -> np.ndarray:
    """How many pixels the widest ITF line (a 10 cm baseline) spans at each keypoint, shape
    (N,): the slack a click on the neighbouring corner of the intersection needs."""
    uv = camera.project(X, R, t)
    steps = [camera.project(X + d, R, t) for d in (np.array([0.1, 0.0, 0.0]),
                                                   np.array([0.0, 0.1, 0.0]))]
    return np.max([np.linalg.norm(s - uv, axis=1) for s in steps], axis=0)


def _refuse_contradictions(name: str, errs: dict[str, float], sigma: float, *,
                           studentized: dict[str, float] | None = None,
                           slack: dict[str, float] | None = None,
                           against: str = "clicks") -> None:
    bad = contradicting_clicks(errs, sigma, studentized=studentized, slack_px=slack)
    if not bad:
        return
    listed = ", ".join(f"{k} {e:.1f} px" for k, e in bad[:5])
    what = ("the other clicks" if against == "clicks"
            else "the painted lines the pose was refined on")
    raise ClickError(
        f"camera {name!r}: clicks that contradict {what} (errors beyond what clicks of "
        f"{sigma:g} px noise allow): {listed}. Check that each is on the keypoint it is named "
        "for, or remove it; if the clicks are rougher than that, say so with --point-sigma-px")


@dataclass(frozen=True)
class InstallationRegistration:
    """Every camera of an installation posed on the court.

    Attributes
    ----------
    rig : Rig
        The cameras in the court frame, in the order given, with the ``registration``
        report (and the stereo report of a stereo rig, unchanged).
    cameras : tuple of RegisteredCamera
        Each camera's own registration (after the fusion with the stereo prior, if any).
    warnings : tuple of str
        A bumped stereo pair; a camera that moved since the previous registration.
    """

    rig: Rig
    cameras: tuple[RegisteredCamera, ...]
    warnings: tuple[str, ...] = ()


def register_installation(cameras: Sequence[tuple[str, CameraModel]], *,
                          images: Mapping[str, np.ndarray] | None = None,
                          points: Mapping[str, Mapping[str, tuple[float, float]]] | None = None,
                          start_poses: Mapping[str, tuple[np.ndarray, np.ndarray]] | None = None,
                          point_sigma_px: float = START_CLICK_SIGMA_PX,
                          stereo_rig: Rig | None = None, previous: Rig | None = None,
                          refine_distortion: bool = False, refine_principal_point: bool = False,
                          intrinsics_sigma: Mapping[str, np.ndarray] | None = None,
                          bump_sigmas: float = BUMP_SIGMAS, court: str = "doubles",
                          progress: Progress | None = None,
                          cancelled: Cancelled | None = None) -> InstallationRegistration:
    """Pose two or more calibrated cameras on the court.

    Parameters
    ----------
    cameras : sequence of (name, CameraModel)
        In the rig's order (``track --left/--right`` reads the first two).
    images : mapping of str to ndarray, optional
        A court frame per camera (any subset).
    points : mapping of str to mapping, optional
        Clicked keypoints per camera (``POINTS.json``).
    start_poses : mapping of str to (R, t), optional
        Start poses of cameras without clicks (courts found before); the others are found.
    point_sigma_px : float
    stereo_rig : Rig, optional
        When the cameras are a calibrated stereo pair: the rig, whose relative pose (with
        its covariance) is a prior on the first two cameras.
    previous : Rig, optional
        The installation's previous registration: a camera that moved since is reported.
    refine_distortion, refine_principal_point : bool
    intrinsics_sigma : mapping of str to ndarray, shape (4 + M,), optional
    bump_sigmas : float
        The Mahalanobis distance beyond which a pose change is reported.
    court : {"doubles", "singles"}
    progress, cancelled : callables, optional

    Returns
    -------
    InstallationRegistration

    Raises
    ------
    CourtsideError
        Fewer than two cameras, repeated names, images or points for a camera that is not
        given, and everything :func:`register_camera` raises.
    """
    names = [n for n, _ in cameras]
    if len(names) < 2:
        raise CourtsideError(f"register-court needs at least two cameras, got {len(names)}; "
                             "give one --camera NAME=CAMERA.json per camera")
    if len(set(names)) != len(names):
        raise CourtsideError(f"camera names must be unique, got {', '.join(names)}")
    images = dict(images or {})
    points = {k: dict(v) for k, v in (points or {}).items()}
    for what, keyed in (("a court image", images), ("keypoints", points)):
        extra = sorted(set(keyed) - set(names))
        if extra:
            raise ClickError(f"{what} is given for camera(s) {', '.join(extra)}, which are "
                             f"not registered here (the cameras: {', '.join(names)})")
    sig = dict(intrinsics_sigma or {})
    done: list[RegisteredCamera] = []
    for k, (name, cam) in enumerate(cameras):
        check(cancelled)
        done.append(register_camera(
            name, cam, image=images.get(name), points=points.get(name),
            start_pose=(start_poses or {}).get(name), point_sigma_px=point_sigma_px,
            refine_distortion=refine_distortion, refine_principal_point=refine_principal_point,
            intrinsics_sigma=sig.get(name), court=court, cancelled=cancelled,
            progress=sub_progress(progress, k / len(cameras), (k + 1) / len(cameras))))
    warnings: list[str] = []
    if stereo_rig is not None:
        pair = [c.name for c in stereo_rig.cameras[:2]]
        if names[:2] != pair:
            raise CourtsideError(f"the stereo rig's first two cameras are {', '.join(pair)}, "
                                 f"but the first two registered are {', '.join(names[:2])}")
        cov = None
        if stereo_rig.stereo is None or stereo_rig.stereo.relative_pose_cov is None:
            cov = np.zeros((6, 6))
            warnings.append(
                f"the stereo rig holds no covariance of its relative pose (a file written "
                f"before it was kept): camera {names[1]!r} keeps its pose relative to "
                f"{names[0]!r} exactly; calibrate the pair again to weigh the two")
        fused, moved = fuse_with_stereo(done[0], done[1], stereo_rig, cov)
        done[0], done[1] = (_summarize(c.name, c.camera, R, t, cov,
                                       edge_rms_px=c.edge_rms_px, lines=c.lines,
                                       click_residuals_px=c.click_residuals_px,
                                       start=c.start, line_fit=c.line_fit, fused=True)
                            for c, (R, t, cov) in zip(done[:2], fused, strict=True))
        if cov is None and moved.sigmas > bump_sigmas:
            warnings.append(
                f"the registration moved camera {names[1]!r} relative to camera {names[0]!r} "
                f"by {moved.degrees:.3f} degrees and {moved.mm:.1f} mm, {moved.sigmas:.1f} "
                f"sigma of the stereo calibration (more than {bump_sigmas:.1f}): a camera was "
                "probably bumped since the stereo calibration; calibrate the pair again")
    if previous is not None:
        warnings += moved_since(done, previous, bump_sigmas)
    method = "lines" if all(c.line_fit is not None for c in done) else "points"
    posed = tuple(PosedCamera(c.name, c.camera, c.R_cam_court, c.t_cam_court) for c in done)
    rig = Rig(posed, "court", stereo_rig.stereo if stereo_rig is not None else None,
              RegistrationReport(method, tuple(c.report() for c in done)))
    return InstallationRegistration(rig, tuple(done), tuple(warnings))


def moved_since(cameras: Sequence[RegisteredCamera], previous: Rig,
                bump_sigmas: float = BUMP_SIGMAS) -> list[str]:
    """Warnings for the cameras whose pose disagrees with a previous registration
    (:func:`pose_moves` of their poses and covariances)."""
    return pose_moves([(c.name, c.R_cam_court, c.t_cam_court, c.pose_cov) for c in cameras],
                      previous, bump_sigmas)


def pose_moves(poses: Sequence[tuple[str, np.ndarray, np.ndarray, np.ndarray]],
               previous: Rig, bump_sigmas: float = BUMP_SIGMAS) -> list[str]:
    """Warnings for the cameras whose pose disagrees with a previous registration.

    Parameters
    ----------
    poses : sequence of (name, R_cam_court, t_cam_court, pose_cov)
    previous : Rig
        The previous registration. The change is measured in the sigmas of both
        registrations' pose covariances (the previous one's when its file holds it); a
        camera the previous rig does not have is skipped.
    bump_sigmas : float
    """
    out = []
    prev_names = {c.name for c in previous.cameras}
    prev_covs = {} if previous.registration is None else {
        c.name: c.pose_covariance() for c in previous.registration.cameras}
    for name, R, t, cov in poses:
        if name not in prev_names:
            continue
        old = previous.camera(name)
        cov = cov + prev_covs.get(name, np.zeros((6, 6)))
        change = pose_change_sigmas(old.R_cam_world, old.t_cam_world, R, t, cov)
        if change.sigmas > bump_sigmas:
            out.append(
                f"camera {name!r} moved since the previous registration: by "
                f"{change.degrees:.3f} degrees and {change.mm:.1f} mm ({change.sigmas:.1f} "
                f"sigma, more than {bump_sigmas:.1f}); it was bumped or moved, so calls "
                "before and after are not comparable")
    return out
