"""Pinhole camera with skew and Brown-Conrady distortion, vectorized.

The model is OpenCV's (and the MATLAB calibration toolbox's, which the seed paper used):
a point ``X_cam`` is divided by its depth, ``x = X / Z``, distorted with
``[k1, k2, p1, p2, k3]`` and mapped to pixels by

    u = fx * xd + skew * yd + cx,        v = fy * yd + cy.

Pixel (0, 0) is the centre of the top-left pixel.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import FormatError

DIST_NAMES = ("k1", "k2", "p1", "p2", "k3")


@dataclass(frozen=True)
class CameraModel:
    """Intrinsics of one camera.

    Attributes
    ----------
    fx, fy : float
        Focal lengths in pixels.
    cx, cy : float
        Principal point in pixels.
    skew : float
        ``alpha_c * fx`` in the MATLAB toolbox's notation: the (0, 1) entry of K.
    dist : ndarray, shape (5,)
        ``[k1, k2, p1, p2, k3]``.
    image_size : tuple of int
        ``(width, height)`` in pixels.
    """

    fx: float
    fy: float
    cx: float
    cy: float
    skew: float = 0.0
    dist: np.ndarray = field(default_factory=lambda: np.zeros(5))
    image_size: tuple[int, int] = (640, 480)

    def __post_init__(self) -> None:
        dist = np.asarray(self.dist, dtype=float).reshape(-1)
        if dist.size < 5:
            dist = np.concatenate([dist, np.zeros(5 - dist.size)])
        if dist.size != 5:
            raise FormatError(
                f"distortion must have 5 terms [k1, k2, p1, p2, k3], got {dist.size}"
            )
        values = [self.fx, self.fy, self.cx, self.cy, self.skew, *dist]
        if not np.all(np.isfinite(values)):
            raise FormatError("camera intrinsics contain NaN or infinity; recalibrate the camera")
        if self.fx <= 0 or self.fy <= 0:
            raise FormatError(f"focal lengths must be positive, got fx={self.fx}, fy={self.fy}")
        dist.setflags(write=False)
        object.__setattr__(self, "dist", dist)
        for name in ("fx", "fy", "cx", "cy", "skew"):
            object.__setattr__(self, name, float(getattr(self, name)))
        object.__setattr__(self, "image_size", (int(self.image_size[0]), int(self.image_size[1])))

    @property
    def K(self) -> np.ndarray:
        """The 3x3 camera matrix."""
        return np.array(
            [[self.fx, self.skew, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]]
        )

    @classmethod
    def from_matrix(
        cls, K: np.ndarray, dist: np.ndarray | None = None, image_size: tuple[int, int] = (640, 480)
    ) -> CameraModel:
        """Build from a 3x3 camera matrix and an OpenCV distortion vector."""
        K = np.asarray(K, dtype=float)
        if K.shape != (3, 3):
            raise FormatError(f"camera matrix must be 3x3, got shape {K.shape}")
        d = np.zeros(5) if dist is None else np.asarray(dist, dtype=float).reshape(-1)
        if d.size > 5:
            if np.any(d[5:] != 0):
                raise FormatError(
                    f"only the 5-term distortion model [k1, k2, p1, p2, k3] is supported, "
                    f"got {d.size} non-zero terms"
                )
            d = d[:5]
        return cls(K[0, 0], K[1, 1], K[0, 2], K[1, 2], K[0, 1], d, tuple(image_size))

    def with_dist(self, dist: np.ndarray) -> CameraModel:
        return CameraModel(self.fx, self.fy, self.cx, self.cy, self.skew, dist, self.image_size)

    def intrinsics_vector(self) -> np.ndarray:
        """``[fx, fy, cx, cy, k1, k2, p1, p2, k3]``, shape (9,)."""
        return np.array([self.fx, self.fy, self.cx, self.cy, *self.dist], dtype=float)

    def with_intrinsics(self, v: np.ndarray) -> CameraModel:
        """This camera with the intrinsics ``v`` (:meth:`intrinsics_vector`'s order)."""
        return CameraModel(v[0], v[1], v[2], v[3], self.skew, np.asarray(v[4:], float),
                           self.image_size)

    # --- projection -------------------------------------------------------------------
    def project(
        self, points: np.ndarray, R_cam_world: np.ndarray | None = None,
        t_cam_world: np.ndarray | None = None,
    ) -> np.ndarray:
        """Project 3D points to distorted pixels.

        Parameters
        ----------
        points : ndarray, shape (N, 3)
            Points in the world frame (or the camera frame when no pose is given).
        R_cam_world : ndarray, shape (3, 3), optional
        t_cam_world : ndarray, shape (3,), optional

        Returns
        -------
        ndarray, shape (N, 2)
        """
        X = np.asarray(points, dtype=float).reshape(-1, 3)
        if R_cam_world is not None:
            X = X @ np.asarray(R_cam_world, float).T + np.asarray(t_cam_world, float).reshape(3)
        xn = X[:, :2] / X[:, 2:3]
        return self.normalized_to_pixels(distort(xn, self.dist))

    def normalized_to_pixels(self, xd: np.ndarray) -> np.ndarray:
        """Map distorted normalized coordinates, shape (N, 2), to pixels."""
        u = self.fx * xd[:, 0] + self.skew * xd[:, 1] + self.cx
        v = self.fy * xd[:, 1] + self.cy
        return np.stack([u, v], axis=1)

    def pixels_to_normalized(self, uv: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`normalized_to_pixels`: distorted normalized coordinates."""
        uv = np.asarray(uv, dtype=float).reshape(-1, 2)
        yd = (uv[:, 1] - self.cy) / self.fy
        xd = (uv[:, 0] - self.cx - self.skew * yd) / self.fx
        return np.stack([xd, yd], axis=1)

    def undistort_normalized(self, uv: np.ndarray) -> np.ndarray:
        """Pixels, shape (N, 2), to undistorted normalized coordinates ``(X/Z, Y/Z)``."""
        return undistort(self.pixels_to_normalized(uv), self.dist)

    def undistort_pixels(self, uv: np.ndarray, K_new: np.ndarray | None = None) -> np.ndarray:
        """Pixels to undistorted pixels of ``K_new`` (this camera's K by default)."""
        xn = self.undistort_normalized(uv)
        K_new = self.K if K_new is None else np.asarray(K_new, float)
        h = np.column_stack([xn, np.ones(len(xn))]) @ K_new.T
        return h[:, :2] / h[:, 2:3]

    def rays(self, uv: np.ndarray) -> np.ndarray:
        """Unit viewing rays in the camera frame, shape (N, 3)."""
        xn = self.undistort_normalized(uv)
        r = np.column_stack([xn, np.ones(len(xn))])
        return r / np.linalg.norm(r, axis=1, keepdims=True)


def distort(xn: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """Apply Brown-Conrady distortion to normalized coordinates.

    Parameters
    ----------
    xn : ndarray, shape (N, 2)
        Undistorted normalized coordinates.
    dist : ndarray, shape (5,)
        ``[k1, k2, p1, p2, k3]``.

    Returns
    -------
    ndarray, shape (N, 2)
    """
    k1, k2, p1, p2, k3 = np.asarray(dist, dtype=float)[:5]
    x, y = xn[:, 0], xn[:, 1]
    r2 = x * x + y * y
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
    yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
    return np.stack([xd, yd], axis=1)


def distort_jacobians(
    xn: np.ndarray, dist: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distortion and its derivatives.

    Returns
    -------
    xd : ndarray, shape (N, 2)
        Distorted normalized coordinates.
    d_xn : ndarray, shape (N, 2, 2)
        ``d xd / d xn``.
    d_dist : ndarray, shape (N, 2, 5)
        ``d xd / d [k1, k2, p1, p2, k3]``.
    """
    k1, k2, p1, p2, k3 = np.asarray(dist, dtype=float)[:5]
    x, y = xn[:, 0], xn[:, 1]
    r2 = x * x + y * y
    r4 = r2 * r2
    radial = 1.0 + k1 * r2 + k2 * r4 + k3 * r4 * r2
    d_radial = k1 + 2.0 * k2 * r2 + 3.0 * k3 * r4
    xy = x * y
    xd = x * radial + 2.0 * p1 * xy + p2 * (r2 + 2.0 * x * x)
    yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * xy
    n = len(x)
    d_xn = np.empty((n, 2, 2))
    d_xn[:, 0, 0] = radial + 2.0 * x * x * d_radial + 2.0 * p1 * y + 6.0 * p2 * x
    d_xn[:, 0, 1] = 2.0 * xy * d_radial + 2.0 * p1 * x + 2.0 * p2 * y
    d_xn[:, 1, 0] = d_xn[:, 0, 1]
    d_xn[:, 1, 1] = radial + 2.0 * y * y * d_radial + 6.0 * p1 * y + 2.0 * p2 * x
    d_dist = np.empty((n, 2, 5))
    d_dist[:, 0, 0] = x * r2
    d_dist[:, 0, 1] = x * r4
    d_dist[:, 0, 2] = 2.0 * xy
    d_dist[:, 0, 3] = r2 + 2.0 * x * x
    d_dist[:, 0, 4] = x * r4 * r2
    d_dist[:, 1, 0] = y * r2
    d_dist[:, 1, 1] = y * r4
    d_dist[:, 1, 2] = r2 + 2.0 * y * y
    d_dist[:, 1, 3] = 2.0 * xy
    d_dist[:, 1, 4] = y * r4 * r2
    return np.stack([xd, yd], axis=1), d_xn, d_dist


def perspective_jacobian(Xc: np.ndarray) -> np.ndarray:
    """``d (X/Z, Y/Z) / d (X, Y, Z)`` of camera-frame points, shape (N, 3) -> (N, 2, 3)."""
    iz = 1.0 / Xc[:, 2]
    J = np.zeros((len(Xc), 2, 3))
    J[:, 0, 0] = iz
    J[:, 1, 1] = iz
    J[:, 0, 2] = -Xc[:, 0] * iz * iz
    J[:, 1, 2] = -Xc[:, 1] * iz * iz
    return J


def intrinsics_jacobian(xd: np.ndarray, d_dist: np.ndarray, A: np.ndarray) -> np.ndarray:
    """``d (u, v) / d [fx, fy, cx, cy, skew, k1, k2, p1, p2, k3]``, shape (N, 2, 10).

    Parameters
    ----------
    xd : ndarray, shape (N, 2)
        Distorted normalized coordinates.
    d_dist : ndarray, shape (N, 2, 5)
        Their derivatives with respect to the distortion (:func:`distort_jacobians`).
    A : ndarray, shape (2, 2) or (N, 2, 2)
        ``[[fx, skew], [0, fy]]``.
    """
    J = np.zeros((len(xd), 2, 10))
    J[:, 0, 0] = xd[:, 0]
    J[:, 1, 1] = xd[:, 1]
    J[:, 0, 2] = 1.0
    J[:, 1, 3] = 1.0
    J[:, 0, 4] = xd[:, 1]
    J[:, :, 5:10] = A @ d_dist
    return J


def undistort(xd: np.ndarray, dist: np.ndarray, *, iterations: int = 20) -> np.ndarray:
    """Invert :func:`distort` by Newton's method, vectorized over points.

    Parameters
    ----------
    xd : ndarray, shape (N, 2)
        Distorted normalized coordinates.
    dist : ndarray, shape (5,)

    Returns
    -------
    ndarray, shape (N, 2)
        Undistorted normalized coordinates; converged to ~1e-14 wherever the distortion is
        invertible (inside the lens's usable field).
    """
    xd = np.asarray(xd, dtype=float).reshape(-1, 2)
    dist = np.asarray(dist, dtype=float)
    if not np.any(dist):
        return xd.copy()
    # A few fixed-point steps give Newton a start inside its basin even for strong lenses.
    xn = xd.copy()
    for _ in range(3):
        k1, k2, p1, p2, k3 = dist
        x, y = xn[:, 0], xn[:, 1]
        r2 = x * x + y * y
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        dx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
        dy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
        xn = np.stack([(xd[:, 0] - dx) / radial, (xd[:, 1] - dy) / radial], axis=1)
    for _ in range(iterations):
        f, J, _ = distort_jacobians(xn, dist)
        r = f - xd
        det = J[:, 0, 0] * J[:, 1, 1] - J[:, 0, 1] * J[:, 1, 0]
        det = np.where(np.abs(det) < 1e-12, 1e-12, det)
        step_x = (J[:, 1, 1] * r[:, 0] - J[:, 0, 1] * r[:, 1]) / det
        step_y = (-J[:, 1, 0] * r[:, 0] + J[:, 0, 0] * r[:, 1]) / det
        xn = xn - np.stack([step_x, step_y], axis=1)
        if np.max(np.abs(r)) < 1e-15:
            break
    return xn
