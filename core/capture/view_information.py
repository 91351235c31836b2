"""The information a board view gives about the intrinsics, its pose marginalized.

The Jacobian of the reprojection residual is assembled analytically (each corner depends on
the free intrinsics and on the six pose terms of its own view); the pose terms are
marginalized with a Schur complement, which leaves the information matrix of the
intrinsics alone (see :mod:`.guidance` for how the guidance uses it). The marginalized
information does not depend on how a pose is parametrized, so a small rotation on the left
of ``R_cam_board`` stands in for the refinement's Rodrigues vector.
"""

from __future__ import annotations

import numpy as np

from ..geometry.camera import (
    CameraModel,
    intrinsics_jacobian,
    perspective_jacobian,
)


def view_jacobians(camera: CameraModel, free_idx: np.ndarray, R: np.ndarray, t: np.ndarray,
                   X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Jacobian of the pixels of board points ``X`` (N, 3) seen from V poses.

    Returns
    -------
    J_intr : ndarray, shape (V, 2 N, F)
        With respect to the free intrinsics.
    J_pose : ndarray, shape (V, 2 N, 6)
        With respect to a small rotation on the left of each pose, then its translation.
    """
    V, N = len(R), len(X)
    Xc = (X @ np.swapaxes(R, 1, 2) + t[:, None, :]).reshape(-1, 3)
    Z = Xc[:, 2]
    xn = Xc[:, :2] / Z[:, None]
    fx, fy, s = camera.fx, camera.fy, camera.skew
    xd, d_xn, d_dist = camera.distort_jacobians(xn)
    A = np.array([[fx, s], [0.0, fy]])
    d_xc = perspective_jacobian(Xc)
    d_uv_xc = A @ (d_xn @ d_xc)
    # d(exp([w]) Xc) / dw at w = 0 is -[Xc]_x.
    x, y, z = Xc[:, 0], Xc[:, 1], Xc[:, 2]
    zero = np.zeros_like(x)
    neg_skew = np.stack([np.stack([zero, z, -y], -1), np.stack([-z, zero, x], -1),
                         np.stack([y, -x, zero], -1)], axis=1)
    d_uv_w = d_uv_xc @ neg_skew
    d_intr = intrinsics_jacobian(xd, d_dist, A)
    J_intr = d_intr[:, :, free_idx].reshape(V, 2 * N, len(free_idx))
    J_pose = np.concatenate([d_uv_w, d_uv_xc], axis=2).reshape(V, 2 * N, 6)
    return J_intr, J_pose


def reduced_information(J_intr: np.ndarray, J_pose: np.ndarray) -> np.ndarray:
    """Per view, the Schur complement of its pose block: shape (V, F, F)."""
    Jt = np.swapaxes(J_intr, 1, 2)
    H = Jt @ J_intr
    W = Jt @ J_pose
    P = np.swapaxes(J_pose, 1, 2) @ J_pose
    return H - W @ np.linalg.solve(P, np.swapaxes(W, 1, 2))


def covariances_from_information(S: np.ndarray) -> np.ndarray:
    """Inverses of information matrices (C, F, F), Jacobi-scaled and lightly regularized so
    an undetermined parameter gets a huge variance instead of an error."""
    d = np.sqrt(np.maximum(np.einsum("cii->ci", S), 1e-300))
    M = S / (d[:, :, None] * d[:, None, :])
    M = M + 1e-12 * np.eye(S.shape[1])
    return np.linalg.inv(M) / (d[:, :, None] * d[:, None, :])
