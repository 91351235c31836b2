"""A camera's court pose from clicked keypoints, its covariance, and the test that finds a
click that does not belong with the others.

The pose is ``cv2.solvePnP``'s: IPPE on the ground keypoints for the candidate poses of a
plane (both of its solutions), polished by the iterative (Levenberg-Marquardt) solver, the
one with the smallest reprojection error kept.

A click is tested against the pose by its reprojection error in units of the stated click
noise: with ``n`` clicks, a click is refused when its squared error in sigmas exceeds the
chi-square (2 degrees of freedom) quantile at ``1e-3 / n`` (Bonferroni over the clicks),
``-2 ln(1e-3 / n)``. When the pose was fitted to these very clicks, each residual is first
studentized by its own leverage, ``r_i^T (I - H_ii)^-1 r_i / sigma^2`` with ``H = J (J^T
J)^-1 J^T`` the hat matrix of the pose fit: a click that alone fixes a direction of the pose
keeps a small residual whatever its error. This replaces a fixed pixel limit: it is as
strict at 0.5 px of stated noise as at 3 px.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from ..errors import CourtsideError
from ..geometry.camera import CameraModel
from ..geometry.rotations import rotation_from_rvec
from .model import KEYPOINTS

MIN_POINTS = 4
_MIN_SPREAD_M = 0.25  # rms spread across the main direction below which points are "a line"
#: The false-alarm rate of the click test, over all the clicks of one camera.
CLICK_TEST_ALPHA = 1e-3


class ClickError(CourtsideError):
    """Clicked keypoints that are unknown, too few, on one line, or contradict each other."""


def valid_names() -> str:
    """Every keypoint name, comma separated, for messages."""
    return ", ".join(KEYPOINTS)


def check_camera_points(name: str, pts: dict[str, tuple[float, float]], *,
                        min_points: int = MIN_POINTS, court: str = "doubles"
                        ) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Check one camera's clicks; return their names, court points and pixels.

    On a ``"singles"`` court (no doubles sidelines painted) the ``*_doubles_*`` keypoints
    do not exist.

    Returns
    -------
    names : list of str
    X : ndarray, shape (N, 3)
    uv : ndarray, shape (N, 2)

    Raises
    ------
    ClickError
        An unknown name, fewer than ``min_points`` clicks, non-finite pixels, or clicks
        (nearly) on one line.
    """
    unknown = [k for k in pts if k not in KEYPOINTS]
    if unknown:
        raise ClickError(
            f"camera {name!r}: unknown keypoint name(s) {', '.join(map(repr, unknown))}; "
            f"valid names are: {valid_names()} (courtside register-court --list-keypoints)")
    if court == "singles":
        doubles = [k for k in pts if "_doubles_" in k]
        if doubles:
            raise ClickError(
                f"camera {name!r}: {', '.join(doubles)} lie on the doubles sidelines, which a "
                "singles court (--court singles) does not have; click the singles corners, "
                "or register with --court doubles")
    names = list(pts)
    if len(names) < min_points:
        known = ", ".join(names) if names else "none"
        raise ClickError(
            f"camera {name!r}: {len(names)} keypoint(s) given ({known}); at least "
            f"{min_points} are needed: click more court keypoints in this camera's image")
    X = np.array([KEYPOINTS[k] for k in names], dtype=float)
    uv = np.array([pts[k] for k in names], dtype=float).reshape(-1, 2)
    if not np.all(np.isfinite(uv)):
        raise ClickError(f"camera {name!r}: pixel coordinates must be finite numbers")
    s = np.linalg.svd(X - X.mean(axis=0), compute_uv=False)
    if s[1] / math.sqrt(len(X)) < _MIN_SPREAD_M:
        raise ClickError(
            f"camera {name!r}: the keypoints {', '.join(names)} lie (nearly) on one line, "
            "which cannot fix the camera's pose; add keypoints off that line (for example a "
            "service line corner and a baseline corner)")
    return names, X, uv


def click_errors(camera: CameraModel, R: np.ndarray, t: np.ndarray, X: np.ndarray,
                 uv: np.ndarray) -> np.ndarray:
    """Reprojection error of each click, pixels, shape (N,)."""
    return np.linalg.norm(camera.project(X, R, t) - uv, axis=1)


def pose_from_clicks(name: str, camera: CameraModel, X: np.ndarray, uv: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
    """The court pose ``(R_cam_court, t_cam_court)`` of one camera from its own clicks.

    Parameters
    ----------
    name : str
        The camera, for messages.
    camera : CameraModel
    X : ndarray, shape (N, 3)
        The keypoints in the court frame.
    uv : ndarray, shape (N, 2)
        Where they were clicked, distorted pixels.

    Raises
    ------
    ClickError
        No pose puts every keypoint in front of the camera.
    """
    uv_cv, K, dist = camera.opencv_points(uv)
    ground = np.abs(X[:, 2]) < 1e-9
    guesses: list[tuple[np.ndarray, np.ndarray]] = []
    if ground.sum() >= MIN_POINTS and np.linalg.svd(
            X[ground, :2] - X[ground, :2].mean(axis=0), compute_uv=False)[1] > 1e-6:
        n, rvecs, tvecs, _ = cv2.solvePnPGeneric(
            X[ground].reshape(-1, 1, 3), uv_cv[ground].reshape(-1, 1, 2), K, dist,
            flags=cv2.SOLVEPNP_IPPE)
        guesses += [(np.asarray(rvecs[i], float), np.asarray(tvecs[i], float))
                    for i in range(n)]
    if not guesses:
        ok, rvec, tvec = cv2.solvePnP(X.reshape(-1, 1, 3), uv_cv.reshape(-1, 1, 2), K, dist,
                                      flags=cv2.SOLVEPNP_SQPNP)
        if ok:
            guesses.append((rvec, tvec))
    best = None
    for rvec, tvec in guesses:
        ok, rvec, tvec = cv2.solvePnP(X.reshape(-1, 1, 3), uv_cv.reshape(-1, 1, 2), K, dist,
                                      rvec.copy(), tvec.copy(), useExtrinsicGuess=True,
                                      flags=cv2.SOLVEPNP_ITERATIVE)
        if not ok:
            continue
        R, t = rotation_from_rvec(rvec), np.asarray(tvec, float).reshape(3)
        if np.any((X @ R.T + t)[:, 2] <= 0):
            continue
        err = float(np.sqrt(np.mean(click_errors(camera, R, t, X, uv) ** 2)))
        if best is None or err < best[0]:
            best = (err, R, t)
    if best is None:
        raise ClickError(
            f"camera {name!r}: no camera pose puts all its keypoints in front of it; "
            "check that each click is on the keypoint it is named for")
    return best[1], best[2]


def click_limit_sigmas(n_clicks: int, *, alpha: float = CLICK_TEST_ALPHA) -> float:
    """The largest error, in click sigmas, a click may have (see the module docstring):
    for a pose fitted to the clicks, the limit of the studentized error
    (:func:`studentized_chi2`, :func:`studentized_from_fit`).

    Parameters
    ----------
    n_clicks : int
    alpha : float
        False-alarm rate over the ``n_clicks``.
    """
    # the chi-square quantile for 2 degrees of freedom has a closed form: -2 ln(p)
    return math.sqrt(-2.0 * math.log(alpha / max(n_clicks, 1)))


def contradicting_clicks(errors_px: dict[str, float], sigma_px: float, *,
                         studentized: dict[str, float] | None = None,
                         slack_px: dict[str, float] | None = None) -> list[tuple[str, float]]:
    """The clicks that fail the test, worst first, as ``(name, error_px)``.

    Parameters
    ----------
    errors_px : dict of str to float
        Each click's reprojection error, pixels.
    sigma_px : float
        The clicks' stated noise.
    studentized : dict of str to float, optional
        Each click's studentized squared error (:func:`studentized_chi2`), for a pose fitted
        to these clicks; otherwise the error is taken as it is, against a pose from
        elsewhere.
    slack_px : dict of str to float, optional
        A tolerance added to each click's limit, pixels (one line width: the corner a
        technician clicks may be the neighbouring one of the same line intersection).
    """
    q = click_limit_sigmas(len(errors_px))
    bad = []
    for k, e in errors_px.items():
        if studentized is not None:
            fails = studentized[k] > q * q
        else:
            fails = e > q * sigma_px + (slack_px or {}).get(k, 0.0)
        if fails:
            bad.append((k, e))
    return sorted(bad, key=lambda ke: -ke[1])


def studentized_chi2(camera: CameraModel, R: np.ndarray, t: np.ndarray, X: np.ndarray,
                     uv: np.ndarray, sigma_px: float) -> np.ndarray:
    """Each click's squared error in sigmas, studentized by its leverage in the pose fit.

    Returns
    -------
    ndarray, shape (N,)
        ``r_i^T (I - H_ii)^-1 r_i / sigma^2``, with ``(I - H_ii)`` floored at 0.05 so that a
        click of (almost) full leverage is not divided by zero.
    """
    r = (camera.project(X, R, t) - uv).ravel() / sigma_px
    J = _click_jacobian(camera, R, t, X) / sigma_px
    return studentized_from_fit(J, r, len(X))


def studentized_from_fit(jac: np.ndarray, residuals: np.ndarray, n_clicks: int) -> np.ndarray:
    """Each click's squared studentized residual in a whitened least-squares fit.

    Parameters
    ----------
    jac : ndarray, shape (M, P)
        The whitened Jacobian at the solution; its first ``2 n_clicks`` rows are the clicks'
        ``(u, v)`` in click order (the rows after them, priors or other cameras' data, count
        in the leverage but are not tested).
    residuals : ndarray, shape (M,)
        The whitened residuals, in the same order.
    n_clicks : int

    Returns
    -------
    ndarray, shape (n_clicks,)
        ``r_i^T (I - H_ii)^-1 r_i`` with ``H = J (J^T J)^+ J^T`` (the hat matrix; Cook and
        Weisberg 1982, "Residuals and Influence in Regression", ch. 2) and ``(I - H_ii)``
        floored at 0.05, so that a click of (almost) full leverage is not divided by zero.
    """
    J = np.asarray(jac, dtype=float)
    r = np.asarray(residuals, dtype=float)
    A = np.linalg.pinv(J.T @ J)
    out = np.empty(n_clicks)
    for i in range(n_clicks):
        Ji = J[2 * i:2 * i + 2]
        M = np.eye(2) - Ji @ A @ Ji.T
        w, V = np.linalg.eigh(0.5 * (M + M.T))
        Minv = (V / np.maximum(w, 0.05)) @ V.T
        ri = r[2 * i:2 * i + 2]
        out[i] = float(ri @ Minv @ ri)
    return out


def _click_jacobian(camera: CameraModel, R: np.ndarray, t: np.ndarray, X: np.ndarray
                    ) -> np.ndarray:
    """d (projections) / d [r, t], shape (2N, 6), by central differences."""
    def proj(p: np.ndarray) -> np.ndarray:
        return camera.project(X, rotation_from_rvec(p[:3]) @ R, t + p[3:]).ravel()

    cols = []
    for i in range(6):
        h = 1e-7 if i < 3 else 1e-6
        d = np.zeros(6)
        d[i] = h
        cols.append((proj(d) - proj(-d)) / (2 * h))
    return np.column_stack(cols)


def clicks_pose_covariance(camera: CameraModel, R: np.ndarray, t: np.ndarray, X: np.ndarray,
                           sigma_px: float) -> np.ndarray:
    """Covariance of a pose fitted to clicks of noise ``sigma_px``, shape (6, 6).

    Over ``[r, t]`` with ``r`` a small rotation on the left of ``R`` (as
    :class:`courtside.core.court.line_fit.LineFit` gives it); from the Jacobian of the
    reprojections by central differences.
    """
    J = _click_jacobian(camera, R, t, X) / sigma_px
    return np.linalg.pinv(J.T @ J)
