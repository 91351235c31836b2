"""Triangulate matched pixels of a calibrated stereo pair.

Both methods start from the pixels' undistorted normalized coordinates ``(X/Z, Y/Z)`` in
each camera (computed here, or handed over by a caller that has them). ``"dlt"`` is the
homogeneous linear solve (Hartley & Zisserman, *Multiple View Geometry*, 2nd ed., sec.
12.2), batched over points with one ``np.linalg.svd`` call.
``"optimal"`` refines each DLT point by Levenberg-Marquardt on the reprojection error in
*distorted pixels* of both cameras (the maximum-likelihood point under isotropic Gaussian
pixel noise, the same optimum Hartley-Sturm's polynomial method reaches for an undistorted
pair; H&Z sec. 12.5), vectorized over points: each point is a 3-parameter problem, solved by
a few damped Gauss-Newton steps with its own damping.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .distortion import is_fisheye, pinhole_with_jacobian
from .rig import PosedCamera, Rig

STEP_TOL = 1e-7
"""The refinement stops once no point moves by more than this (in the world's units, m:
a tenth of a micron) in a step. Against a test at 1e-12, the points moved by 2-8 nm on
noisy pixels, for an iteration or two less."""


@dataclass(frozen=True)
class TriangulationResult:
    """Triangulated points.

    Attributes
    ----------
    points : ndarray, shape (N, 3)
        Points in the rig's world frame, m (NaN where the rays do not meet in front of both
        cameras).
    reprojection_px : ndarray, shape (N, 2)
        Reprojection error of each point in the left and right camera: the Euclidean
        distance, in distorted pixels, between the observed and the reprojected pixel.
    method : str
    """

    points: np.ndarray
    reprojection_px: np.ndarray
    method: str


def _dlt(xn_left: np.ndarray, xn_right: np.ndarray, cams: tuple[PosedCamera, ...]) -> np.ndarray:
    rows = []
    for xn, cam in zip((xn_left, xn_right), cams, strict=True):
        P = np.column_stack([cam.R_cam_world, cam.t_cam_world])  # normalized camera
        rows.append(xn[:, 0:1] * P[2] - P[0])
        rows.append(xn[:, 1:2] * P[2] - P[1])
    A = np.stack(rows, axis=1)  # (N, 4, 4)
    # Equilibrate rows so each constraint weighs alike.
    A = A / np.linalg.norm(A, axis=2, keepdims=True)
    _, _, Vt = np.linalg.svd(A)
    h = Vt[:, -1, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        X = h[:, :3] / h[:, 3:4]
    return X


def _project_with_jacobian(X: np.ndarray, cam: PosedCamera) -> tuple[np.ndarray, np.ndarray]:
    """Distorted pixels (N, 2) of world points X (N, 3) and d uv / d X, shape (N, 2, 3)."""
    R = np.asarray(cam.R_cam_world, float)
    Xc = X @ R.T + np.asarray(cam.t_cam_world, float).reshape(3)
    z = Xc[:, 2]
    xn = Xc[:, :2] / z[:, None]
    xd, d_xn, _ = cam.camera.distort_jacobians(xn, coefficients=False)
    c = cam.camera
    uv = c.normalized_to_pixels(xd)
    K2 = np.array([[c.fx, c.skew], [0.0, c.fy]])
    # d xn / d Xc = [[1/z, 0, -x/z], [0, 1/z, -y/z]]
    d_proj = np.zeros((len(X), 2, 3))
    d_proj[:, 0, 0] = 1.0 / z
    d_proj[:, 1, 1] = 1.0 / z
    d_proj[:, :, 2] = -xn / z[:, None]
    J = np.einsum("ij,njk,nkl,lm->nim", K2, d_xn, d_proj, R)
    return uv, J


class _PinholePair:
    """Both cameras' projection and its Jacobian in one pass, for two pinhole lenses.

    :func:`_project_with_jacobian`'s arithmetic on both cameras' points at once, each point
    with its own camera's constants (:func:`~.distortion.pinhole_with_jacobian` takes them
    per point): on the few points of a frame pair the cost is the number of numpy
    operations, not their size, and this halves it.
    """

    def __init__(self, cams) -> None:
        self.R = np.stack([np.asarray(c.R_cam_world, float) for c in cams])     # (2, 3, 3)
        self.t = np.stack([np.asarray(c.t_cam_world, float).reshape(3) for c in cams])
        self.coef = np.stack([np.concatenate([np.asarray(c.camera.dist, float).reshape(-1),
                                              np.zeros(12)])[:12] for c in cams])  # (2, 12)
        self.fx, self.fy, self.cx, self.cy, self.skew = (
            np.array([[float(getattr(c.camera, a))] for c in cams])
            for a in ("fx", "fy", "cx", "cy", "skew"))                         # (2, 1)

    def __call__(self, X: np.ndarray, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Residuals (N, 4) (left u, v, right u, v) of points X (N, 3) against ``obs``
        (N, 4), and their Jacobian (N, 4, 3)."""
        n = len(X)
        Xc = np.einsum("cij,nj->cni", self.R, X) + self.t[:, None, :]    # (2, N, 3)
        iz = 1.0 / Xc[..., 2]
        x, y = Xc[..., 0] * iz, Xc[..., 1] * iz
        xd, d_xn, _ = pinhole_with_jacobian(np.column_stack([x.ravel(), y.ravel()]),
                                            np.repeat(self.coef.T, n, axis=1))
        xd, d_xn = xd.reshape(2, n, 2), d_xn.reshape(2, n, 2, 2)
        fx, fy, skew = self.fx, self.fy, self.skew
        a, b, c, d = d_xn[..., 0, 0], d_xn[..., 0, 1], d_xn[..., 1, 0], d_xn[..., 1, 1]
        # d uv / d xn = K2 d_xn, then d xn / d Xc = [[1/z, 0, -x/z], [0, 1/z, -y/z]]
        m00, m01 = fx * a + skew * c, fx * b + skew * d
        m10, m11 = fy * c, fy * d
        M = np.stack([np.stack([m00 * iz, m01 * iz, -(m00 * x + m01 * y) * iz], axis=-1),
                      np.stack([m10 * iz, m11 * iz, -(m10 * x + m11 * y) * iz], axis=-1)],
                     axis=2)                                              # (2, N, 2, 3)
        J = M @ self.R[:, None]                                           # (2, N, 2, 3)
        u = fx * xd[..., 0] + skew * xd[..., 1] + self.cx
        v = fy * xd[..., 1] + self.cy
        res = np.stack([u[0], v[0], u[1], v[1]], axis=1) - obs
        return res, np.concatenate([J[0], J[1]], axis=1)


def _refine(X: np.ndarray, uv: tuple[np.ndarray, np.ndarray], cams, iterations: int):
    """Per-point Levenberg-Marquardt on the stacked 4-vector of pixel residuals."""
    X = X.copy()
    lam = np.full(len(X), 1e-3)
    if not any(is_fisheye(c.camera.model) for c in cams):
        pair, obs = _PinholePair(cams), np.concatenate(uv, axis=1)

        def residual_and_jac(P):
            return pair(P, obs)
    else:
        def residual_and_jac(P):
            res, jac = [], []
            for o, cam in zip(uv, cams, strict=True):
                pred, J = _project_with_jacobian(P, cam)
                res.append(pred - o)
                jac.append(J)
            return np.concatenate(res, axis=1), np.concatenate(jac, axis=1)  # (N,4), (N,4,3)

    r, J = residual_and_jac(X)
    cost = np.sum(r * r, axis=1)
    eye = np.eye(3)
    for _ in range(iterations):
        JtJ = np.einsum("nki,nkj->nij", J, J)
        Jtr = np.einsum("nki,nk->ni", J, r)
        damp = lam[:, None, None] * (JtJ * eye + 1e-12 * eye)
        step = np.linalg.solve(JtJ + damp, -Jtr[..., None])[..., 0]
        X_try = X + step
        r_try, J_try = residual_and_jac(X_try)
        cost_try = np.sum(r_try * r_try, axis=1)
        better = np.isfinite(cost_try) & (cost_try <= cost)
        X[better], r[better], J[better], cost[better] = (
            X_try[better], r_try[better], J_try[better], cost_try[better])
        lam = np.where(better, lam * 0.1, lam * 10.0)
        if np.all(np.abs(step) < STEP_TOL + 1e-10 * np.abs(X)):
            break
    return X, r


def triangulate(
    uv_left: np.ndarray,
    uv_right: np.ndarray,
    rig: Rig,
    *,
    method: str = "optimal",
    iterations: int = 10,
    normalized: tuple[np.ndarray, np.ndarray] | None = None,
) -> TriangulationResult:
    """Triangulate matched pixels of a calibrated stereo pair.

    Parameters
    ----------
    uv_left, uv_right : ndarray, shape (N, 2)
        Distorted pixel coordinates of the same N points in the rig's first and second
        camera.
    rig : Rig
        Both cameras, posed in one world frame.
    method : {"dlt", "optimal"}
        ``"dlt"``: the linear homogeneous solve on undistorted normalized coordinates.
        ``"optimal"``: the DLT point refined by per-point Levenberg-Marquardt on the
        reprojection error in distorted pixels of both cameras.
    iterations : int
        Most LM iterations for ``"optimal"`` (it converges in 2-4).
    normalized : (ndarray, ndarray), shapes (N, 2), optional
        The pixels' undistorted normalized coordinates in each camera
        (``undistort_normalized``), when the caller has them already: undistorting is
        most of the cost on a few points.

    Returns
    -------
    TriangulationResult
        ``points`` (N, 3) in the rig's world frame and ``reprojection_px`` (N, 2).
    """
    if method not in ("dlt", "optimal"):
        raise ValueError(f"method must be 'dlt' or 'optimal', got {method!r}")
    uv_l = np.asarray(uv_left, dtype=float).reshape(-1, 2)
    uv_r = np.asarray(uv_right, dtype=float).reshape(-1, 2)
    if uv_l.shape != uv_r.shape:
        raise ValueError(
            f"uv_left and uv_right must hold the same number of points, got "
            f"{len(uv_l)} and {len(uv_r)}")
    if len(rig.cameras) < 2:
        raise ValueError(f"triangulation needs two cameras, the rig has {len(rig.cameras)}")
    cams = (rig.cameras[0], rig.cameras[1])
    if len(uv_l) == 0:
        return TriangulationResult(np.empty((0, 3)), np.empty((0, 2)), method)
    if normalized is None:
        xn_l = cams[0].camera.undistort_normalized(uv_l)
        xn_r = cams[1].camera.undistort_normalized(uv_r)
    else:
        xn_l, xn_r = (np.asarray(x, dtype=float).reshape(-1, 2) for x in normalized)
        if xn_l.shape != uv_l.shape or xn_r.shape != uv_r.shape:
            raise ValueError("normalized must hold one point per pixel of each camera")
    X = _dlt(xn_l, xn_r, cams)
    ok = np.all(np.isfinite(X), axis=1)
    for cam in cams:
        depth = X @ cam.R_cam_world[2] + cam.t_cam_world[2]
        ok &= np.where(np.isfinite(depth), depth, -1.0) > 0
    X[~ok] = np.nan
    reproj = np.full((len(X), 2), np.nan)
    if np.any(ok):
        if method == "optimal":
            X_ok, r = _refine(X[ok], (uv_l[ok], uv_r[ok]), cams, iterations)
            X[ok] = X_ok
        else:
            r = np.concatenate(
                [cam.camera.project(X[ok], cam.R_cam_world, cam.t_cam_world) - obs
                 for cam, obs in zip(cams, (uv_l[ok], uv_r[ok]), strict=True)], axis=1)
        reproj[ok] = np.stack([np.hypot(r[:, 0], r[:, 1]), np.hypot(r[:, 2], r[:, 3])], axis=1)
    return TriangulationResult(X, reproj, method)
