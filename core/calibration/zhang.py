"""Zhang's closed-form calibration from plane homographies (the seed paper, eqs. 3-8).

Each view of the planar board (Z = 0) gives a homography ``I = theta * V [m1 m2 T]``
(eqs. 6-7). Because ``m1`` and ``m2`` are orthonormal, every homography puts two linear
constraints on the conic ``B = V^-T V^-1`` (eq. 8); stacking them over the views and taking
the null vector gives B, from which V (the camera matrix) follows in closed form, and then
each view's rotation and translation. Z. Zhang, "A flexible new technique for camera
calibration", IEEE TPAMI 22(11), 2000, Sec. 3.1 and Appendix B.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import CalibrationError
from ..geometry.rotations import nearest_rotation


@dataclass(frozen=True)
class ZhangSolution:
    """Camera matrix and per-view board poses of the closed form (no distortion)."""

    K: np.ndarray  # shape (3, 3)
    R_cam_board: tuple[np.ndarray, ...]
    t_cam_board: tuple[np.ndarray, ...]
    conditioning: float  # smallest over second-smallest singular value of the stacked system


def _normalizer(points: np.ndarray) -> np.ndarray:
    """Hartley's similarity that centres points and scales their mean norm to sqrt(2)."""
    c = points.mean(axis=0)
    d = np.sqrt(((points - c) ** 2).sum(axis=1)).mean()
    s = np.sqrt(2.0) / max(d, 1e-12)
    return np.array([[s, 0.0, -s * c[0]], [0.0, s, -s * c[1]], [0.0, 0.0, 1.0]])


def board_homography(board_xy: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Homography from board coordinates, shape (N, 2), to pixels, shape (N, 2).

    Normalized DLT (Hartley and Zisserman, Algorithm 4.2): exact on noise-free points, and
    the algebraic estimate that Zhang's method starts from.
    """
    Ta, Tb = _normalizer(board_xy), _normalizer(uv)
    a = np.column_stack([board_xy, np.ones(len(board_xy))]) @ Ta.T
    b = np.column_stack([uv, np.ones(len(uv))]) @ Tb.T
    n = len(a)
    M = np.zeros((2 * n, 9))
    M[0::2, 0:3] = a
    M[0::2, 6:9] = -b[:, 0:1] * a
    M[1::2, 3:6] = a
    M[1::2, 6:9] = -b[:, 1:2] * a
    _, _, Vt = np.linalg.svd(M, full_matrices=False)
    Hn = Vt[-1].reshape(3, 3)
    H = np.linalg.inv(Tb) @ Hn @ Ta
    if not np.all(np.isfinite(H)) or abs(H[2, 2]) < 1e-300:
        raise CalibrationError("a view's board homography could not be estimated")
    return H / H[2, 2]


def _v(H: np.ndarray, i: int, j: int) -> np.ndarray:
    hi, hj = H[:, i], H[:, j]
    return np.array([
        hi[0] * hj[0],
        hi[0] * hj[1] + hi[1] * hj[0],
        hi[1] * hj[1],
        hi[2] * hj[0] + hi[0] * hj[2],
        hi[2] * hj[1] + hi[1] * hj[2],
        hi[2] * hj[2],
    ])


def intrinsics_from_homographies(Hs: Sequence[np.ndarray], *, zero_skew: bool = True
                                 ) -> tuple[np.ndarray, float]:
    """Solve eq. (8) for ``B = V^-T V^-1`` and read off the camera matrix.

    Parameters
    ----------
    Hs : sequence of ndarray, shape (3, 3)
        Board-to-image homographies (in well-conditioned coordinates).
    zero_skew : bool
        Add the constraint ``B12 = 0`` (a camera without skew); two views then suffice.

    Returns
    -------
    K : ndarray, shape (3, 3)
    conditioning : float
        ``s[-1] / s[-2]`` of the stacked system: near 1 means the views do not pin B down.
    """
    rows = []
    for H in Hs:
        rows.append(_v(H, 0, 1))
        rows.append(_v(H, 0, 0) - _v(H, 1, 1))
    if zero_skew:
        rows.append(np.array([0.0, 1.0, 0.0, 0.0, 0.0, 0.0]) * np.linalg.norm(rows, axis=1).mean())
    Vm = np.asarray(rows)
    _, s, Vt = np.linalg.svd(Vm)
    b = Vt[-1]
    conditioning = float(s[-1] / s[-2]) if s[-2] > 0 else 1.0
    B11, B12, B22, B13, B23, B33 = b
    if B11 < 0:
        B11, B12, B22, B13, B23, B33 = -b
    den = B11 * B22 - B12 * B12
    if B11 <= 0 or den <= 0:
        raise CalibrationError(PARALLEL_VIEWS_MESSAGE)
    v0 = (B12 * B13 - B11 * B23) / den
    lam = B33 - (B13 * B13 + v0 * (B12 * B13 - B11 * B23)) / B11
    if lam / B11 <= 0:
        raise CalibrationError(PARALLEL_VIEWS_MESSAGE)
    alpha = np.sqrt(lam / B11)
    beta = np.sqrt(lam * B11 / den)
    gamma = -B12 * alpha * alpha * beta / lam
    u0 = gamma * v0 / beta - B13 * alpha * alpha / lam
    K = np.array([[alpha, gamma, u0], [0.0, beta, v0], [0.0, 0.0, 1.0]])
    return K, conditioning


PARALLEL_VIEWS_MESSAGE = (
    "the board views are too close to parallel to solve the focal length and principal "
    "point; capture the board tilted by 20-45 degrees in different directions"
)


def pose_from_homography(K: np.ndarray, H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Extrinsics of one view: ``m1 = l V^-1 I1``, ``m2 = l V^-1 I2``, ``T = l V^-1 I3``."""
    Kinv = np.linalg.inv(K)
    a = Kinv @ H
    lam = 1.0 / np.linalg.norm(a[:, 0])
    if a[2, 2] * lam < 0:  # the board must lie in front of the camera
        lam = -lam
    r1, r2, t = lam * a[:, 0], lam * a[:, 1], lam * a[:, 2]
    R = nearest_rotation(np.column_stack([r1, r2, np.cross(r1, r2)]))
    return R, t


def zhang_calibrate(board_xy: Sequence[np.ndarray], uv: Sequence[np.ndarray], *,
                    zero_skew: bool = True) -> ZhangSolution:
    """Closed-form calibration from several views of a planar board.

    Parameters
    ----------
    board_xy : sequence of ndarray, shape (N_i, 2)
        Board coordinates of the corners seen in each view, metres.
    uv : sequence of ndarray, shape (N_i, 2)
        Their pixel positions.
    zero_skew : bool
        Assume a camera without skew (needs 2 views instead of 3).

    Returns
    -------
    ZhangSolution

    Raises
    ------
    CalibrationError
        Too few views, or views too close to parallel to determine the intrinsics.
    """
    need = 2 if zero_skew else 3
    if len(uv) < need:
        raise CalibrationError(f"Zhang's method needs at least {need} views, got {len(uv)}")
    all_uv = np.concatenate(list(uv))
    T = _normalizer(all_uv)
    Hs_pix = [board_homography(np.asarray(xy, float), np.asarray(p, float))
              for xy, p in zip(board_xy, uv, strict=True)]
    Hs_n = [T @ H for H in Hs_pix]
    Hs_n = [H / np.linalg.norm(H[:, :2]) for H in Hs_n]
    K_n, cond = intrinsics_from_homographies(Hs_n, zero_skew=zero_skew)
    K = np.linalg.inv(T) @ K_n
    K = K / K[2, 2]
    if zero_skew:
        K[0, 1] = 0.0
    if not np.all(np.isfinite(K)) or K[0, 0] <= 0 or K[1, 1] <= 0:
        raise CalibrationError(PARALLEL_VIEWS_MESSAGE)
    poses = [pose_from_homography(K, H) for H in Hs_pix]
    return ZhangSolution(K, tuple(p[0] for p in poses), tuple(p[1] for p in poses), cond)
