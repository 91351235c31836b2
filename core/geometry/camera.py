"""Camera with skew and a lens model (:mod:`.distortion`), vectorized.

The model is OpenCV's (and the MATLAB calibration toolbox's, which the seed paper used):
a point ``X_cam`` is divided by its depth, ``x = X / Z``, distorted by the lens model
(``[k1, k2, p1, p2, k3]`` by default) and mapped to pixels by

    u = fx * xd + skew * yd + cx,        v = fy * yd + cy.

Pixel (0, 0) is the centre of the top-left pixel.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import FormatError
from . import distortion
from .distortion import DEFAULT_MODEL, MODEL_TERMS, check_model

DIST_NAMES = MODEL_TERMS[DEFAULT_MODEL]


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
    dist : ndarray, shape (M,)
        The lens model's coefficients in OpenCV's order (:data:`.distortion.MODEL_TERMS`):
        ``[k1, k2, p1, p2, k3]`` for the default model; shorter vectors of a pinhole model
        are padded with zeros.
    image_size : tuple of int
        ``(width, height)`` in pixels.
    model : str
        The lens model, one of :data:`.distortion.LENS_MODELS`.
    """

    fx: float
    fy: float
    cx: float
    cy: float
    skew: float = 0.0
    dist: np.ndarray = field(default_factory=lambda: np.zeros(5))
    image_size: tuple[int, int] = (640, 480)
    # Sessions written before the lens models store no model: it is omitted when default.
    model: str = field(default=DEFAULT_MODEL, metadata={"omit_if_default": True})

    def __post_init__(self) -> None:
        names = MODEL_TERMS[check_model(self.model)]
        dist = np.asarray(self.dist, dtype=float).reshape(-1)
        if dist.size < len(names) and not distortion.is_fisheye(self.model):
            dist = np.concatenate([dist, np.zeros(len(names) - dist.size)])
        if dist.size != len(names):
            raise FormatError(
                f"the {self.model} lens model has {len(names)} distortion terms "
                f"[{', '.join(names)}], got {dist.size}"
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

    @property
    def dist_names(self) -> tuple[str, ...]:
        """Names of the distortion coefficients, in the order of :attr:`dist`."""
        return MODEL_TERMS[self.model]

    @classmethod
    def from_matrix(
        cls, K: np.ndarray, dist: np.ndarray | None = None,
        image_size: tuple[int, int] = (640, 480), model: str | None = None,
    ) -> CameraModel:
        """Build from a 3x3 camera matrix and an OpenCV distortion vector.

        Without ``model``, a pinhole vector of 4, 5, 8, 12 or 14 terms (OpenCV's
        ``distCoeffs``) takes the smallest pinhole model that holds its non-zero terms.
        """
        K = np.asarray(K, dtype=float)
        if K.shape != (3, 3):
            raise FormatError(f"camera matrix must be 3x3, got shape {K.shape}")
        d = np.zeros(5) if dist is None else np.asarray(dist, dtype=float).reshape(-1)
        if model is None:
            if d.size > 12 and np.any(d[12:] != 0):
                raise FormatError("the tilted-sensor terms (tauX, tauY) of OpenCV's 14-term "
                                  "model are not supported; recalibrate without them")
            used = np.flatnonzero(d)
            last = int(used[-1]) + 1 if used.size else 0
            model = next(m for m in ("pinhole-opencv5", "pinhole-opencv8", "pinhole-opencv12")
                         if len(MODEL_TERMS[m]) >= last)
            d = d[: len(MODEL_TERMS[model])]
        return cls(K[0, 0], K[1, 1], K[0, 2], K[1, 2], K[0, 1], d, tuple(image_size), model)

    def with_dist(self, dist: np.ndarray, model: str | None = None) -> CameraModel:
        """This camera with other distortion coefficients (of ``model``, this one's by
        default)."""
        return CameraModel(self.fx, self.fy, self.cx, self.cy, self.skew, dist, self.image_size,
                           self.model if model is None else model)

    def intrinsics_vector(self) -> np.ndarray:
        """``[fx, fy, cx, cy, *dist]``, shape (4 + M,)."""
        return np.array([self.fx, self.fy, self.cx, self.cy, *self.dist], dtype=float)

    def with_intrinsics(self, v: np.ndarray) -> CameraModel:
        """This camera with the intrinsics ``v`` (:meth:`intrinsics_vector`'s order)."""
        return CameraModel(v[0], v[1], v[2], v[3], self.skew, np.asarray(v[4:], float),
                           self.image_size, self.model)

    # --- the lens ---------------------------------------------------------------------
    def distort(self, xn: np.ndarray) -> np.ndarray:
        """Undistorted normalized coordinates, shape (N, 2), to distorted ones."""
        return distortion.distort(xn, self.dist, self.model)

    def distort_jacobians(self, xn: np.ndarray, *, coefficients: bool = True):
        """:func:`.distortion.distort_jacobians` with this camera's lens."""
        return distortion.distort_jacobians(xn, self.dist, self.model,
                                            coefficients=coefficients)

    def undistort(self, xd: np.ndarray) -> np.ndarray:
        """Distorted normalized coordinates, shape (N, 2), to undistorted ones."""
        return distortion.undistort(xd, self.dist, self.model)

    def opencv_points(self, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Pixels, shape (N, 2), with the ``cameraMatrix`` and ``distCoeffs`` that OpenCV's
        pinhole functions (``solvePnP``, ``projectPoints``) take for them.

        OpenCV's pinhole functions hold the pinhole models themselves; for a fisheye lens the
        pixels are undistorted to this camera's K and no distortion is passed.
        """
        uv = np.asarray(uv, dtype=float).reshape(-1, 2)
        if distortion.is_fisheye(self.model):
            return self.undistort_pixels(uv), self.K, None
        return uv, self.K, self.dist.copy()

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
        return self.normalized_to_pixels(self.distort(xn))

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
        return self.undistort(self.pixels_to_normalized(uv))

    def undistort_pixels(self, uv: np.ndarray, K_new: np.ndarray | None = None) -> np.ndarray:
        """Pixels to undistorted pixels of ``K_new`` (this camera's K by default)."""
        return self.undistorted_pixels(self.undistort_normalized(uv), K_new)

    def undistorted_pixels(self, xn: np.ndarray, K_new: np.ndarray | None = None
                           ) -> np.ndarray:
        """Undistorted normalized coordinates, shape (N, 2), to undistorted pixels of
        ``K_new`` (this camera's K by default)."""
        K_new = self.K if K_new is None else np.asarray(K_new, float)
        h = np.column_stack([xn, np.ones(len(xn))]) @ K_new.T
        return h[:, :2] / h[:, 2:3]

    def rays(self, uv: np.ndarray) -> np.ndarray:
        """Unit viewing rays in the camera frame, shape (N, 3)."""
        xn = self.undistort_normalized(uv)
        r = np.column_stack([xn, np.ones(len(xn))])
        return r / np.linalg.norm(r, axis=1, keepdims=True)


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
    """``d (u, v) / d [fx, fy, cx, cy, skew, *dist]``, shape (N, 2, 5 + M).

    Parameters
    ----------
    xd : ndarray, shape (N, 2)
        Distorted normalized coordinates.
    d_dist : ndarray, shape (N, 2, M)
        Their derivatives with respect to the distortion
        (:func:`.distortion.distort_jacobians`).
    A : ndarray, shape (2, 2) or (N, 2, 2)
        ``[[fx, skew], [0, fy]]``.
    """
    J = np.zeros((len(xd), 2, 5 + d_dist.shape[2]))
    J[:, 0, 0] = xd[:, 0]
    J[:, 1, 1] = xd[:, 1]
    J[:, 0, 2] = 1.0
    J[:, 1, 3] = 1.0
    J[:, 0, 4] = xd[:, 1]
    J[:, :, 5:] = A @ d_dist
    return J


def undistortion_map(
    camera: CameraModel, R: np.ndarray | None = None, K_new: np.ndarray | None = None,
    size: tuple[int, int] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """``cv2.remap`` maps from an undistorted (and rotated) view to the camera's pixels.

    ``cv2.initUndistortRectifyMap`` for every lens model of :mod:`.distortion`: output pixel
    ``p`` of the camera matrix ``K_new`` sees the ray ``R^T K_new^-1 p``, which this camera
    images at the map's value.

    Parameters
    ----------
    camera : CameraModel
    R : ndarray, shape (3, 3), optional
        Rotation from the camera's frame to the output view's (identity by default).
    K_new : ndarray, shape (3, 3) or (3, 4), optional
        The output view's camera matrix (this camera's K by default).
    size : tuple of int, optional
        The output's ``(width, height)`` (the camera's by default).

    Returns
    -------
    map_x, map_y : ndarray, shape (H, W), float32
        Source pixel of every output pixel; -1 where the ray is behind the camera.
    """
    w, h = camera.image_size if size is None else size
    R = np.eye(3) if R is None else np.asarray(R, float)
    K_new = camera.K if K_new is None else np.asarray(K_new, float)[:, :3]
    u, v = np.meshgrid(np.arange(w, dtype=float), np.arange(h, dtype=float))
    p = np.stack([u.ravel(), v.ravel(), np.ones(u.size)], axis=1)
    rays = p @ np.linalg.inv(K_new).T @ R  # R^T applied to each row
    front = rays[:, 2] > 1e-12
    xn = rays[:, :2] / np.where(front, rays[:, 2], 1.0)[:, None]
    uv = camera.normalized_to_pixels(camera.distort(xn))
    uv[~front] = -1.0
    return (uv[:, 0].reshape(h, w).astype(np.float32),
            uv[:, 1].reshape(h, w).astype(np.float32))
