"""Rotations and rigid transforms. Poses map world into camera: ``x_cam = R @ x_world + t``."""

from __future__ import annotations

import math

import cv2
import numpy as np


def rotation_from_rvec(rvec: np.ndarray) -> np.ndarray:
    """Rodrigues rotation vector, shape (3,), to a rotation matrix, shape (3, 3)."""
    R, _ = cv2.Rodrigues(np.asarray(rvec, dtype=float).reshape(3, 1))
    return R


def rotation_and_jacobian(rvec: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation matrix and ``dR / d rvec`` as an array of shape (3, 3, 3) indexed ``[i, k, j]``
    = ``d R[k, j] / d rvec[i]``."""
    R, jac = cv2.Rodrigues(np.asarray(rvec, dtype=float).reshape(3, 1))
    return R, jac.reshape(3, 3, 3)


def rvec_from_rotation(R: np.ndarray) -> np.ndarray:
    """Rotation matrix to a Rodrigues vector, shape (3,)."""
    rvec, _ = cv2.Rodrigues(np.asarray(R, dtype=float))
    return rvec.reshape(3)


def log_rotation(R: np.ndarray) -> np.ndarray:
    """The rotation vector of ``R``, shape (3,), accurate down to the smallest angles.

    ``cv2.Rodrigues`` returns zero below about 1e-5 rad; here the axis times the angle comes
    from the antisymmetric part, ``theta / sin(theta) * vee((R - R^T) / 2)``, which stays
    exact as the angle goes to zero (angles near 180 degrees go through ``cv2.Rodrigues``).
    """
    R = np.asarray(R, dtype=float)
    v = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    s = float(np.linalg.norm(v))
    c = 0.5 * (float(np.trace(R)) - 1.0)
    if c < -0.9:
        return rvec_from_rotation(R)
    theta = math.atan2(s, c)
    return v * (theta / s if s > 1e-12 else 1.0)


def nearest_rotation(M: np.ndarray) -> np.ndarray:
    """The rotation matrix closest to ``M`` in the Frobenius norm (via SVD)."""
    U, _, Vt = np.linalg.svd(M)
    R = U @ Vt
    if np.linalg.det(R) < 0:
        U[:, -1] *= -1
        R = U @ Vt
    return R


def rotation_angle(R: np.ndarray) -> float:
    """Angle of a rotation matrix in radians."""
    c = (np.trace(R) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def compose(R_a_b: np.ndarray, t_a_b: np.ndarray, R_b_c: np.ndarray, t_b_c: np.ndarray):
    """Compose two poses: ``(R_a_c, t_a_c)`` with ``x_a = R_a_b (R_b_c x_c + t_b_c) + t_a_b``."""
    return R_a_b @ R_b_c, R_a_b @ np.asarray(t_b_c).reshape(3) + np.asarray(t_a_b).reshape(3)


def invert(R_a_b: np.ndarray, t_a_b: np.ndarray):
    """Invert a pose: ``(R_b_a, t_b_a)``."""
    R_b_a = np.asarray(R_a_b).T
    return R_b_a, -R_b_a @ np.asarray(t_a_b).reshape(3)


def skew_matrix(v: np.ndarray) -> np.ndarray:
    """Cross-product matrix ``[v]_x``, shape (3, 3)."""
    x, y, z = np.asarray(v, dtype=float).reshape(3)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def look_at(centre: np.ndarray, target: np.ndarray, up=(0.0, 0.0, 1.0)):
    """Pose ``(R_cam_world, t_cam_world)`` of a camera at ``centre`` looking at ``target``
    (camera x right, y down, z forward, as OpenCV's), with ``up`` the world's up."""
    c, tg = np.asarray(centre, float), np.asarray(target, float)
    z = tg - c
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, float))
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.stack([x, y, z])
    return R, -R @ c
