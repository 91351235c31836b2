"""Gaussian pose arithmetic for court registration: whitening a covariance, the size of a
pose change in sigmas, and the fusion of two cameras' line fits with a stereo calibration.

Poses are perturbed as in :mod:`courtside.core.court.line_fit`: ``R = exp([r]x) @ R_hat``
with ``r`` in radians, then ``t`` in metres. The stereo calibration's covariance
(:attr:`courtside.core.geometry.rig.StereoReport.relative_pose_cov`) is over the Rodrigues
vector of the relative rotation and the relative translation, and its prior is written in
those terms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..calibration.stereo import FLAG_CHI2
from ..geometry.rig import Rig
from ..geometry.rotations import (
    log_rotation,
    rotation_angle,
    rotation_from_rvec,
)

#: A pose that moves by more than this many sigmas (a Mahalanobis distance) is reported as
#: bumped: the chi-square threshold stereo-calibrate flags a moved pair with (6 degrees of
#: freedom, p = 1e-4), about 5.3.
BUMP_SIGMAS = math.sqrt(FLAG_CHI2)
#: A prior is never tighter than this std (radians, metres): it keeps a singular or zero
#: covariance invertible, 0.1 microradian / 0.1 micrometre.
PRIOR_FLOOR_SIGMA = 1e-7


def whitener(cov: np.ndarray) -> np.ndarray:
    """``W``, shape (n, n), with ``W.T @ W`` the inverse of ``cov`` (floored): ``W @ d`` is a
    change ``d`` in sigmas.

    ``cov`` is symmetrized and ``PRIOR_FLOOR_SIGMA ** 2`` added to its diagonal, so a
    singular (even zero) covariance still gives a finite, very stiff prior.
    """
    cov = np.asarray(cov, dtype=float)
    n = cov.shape[0]
    C = 0.5 * (cov + cov.T) + PRIOR_FLOOR_SIGMA**2 * np.eye(n)
    try:
        L = np.linalg.cholesky(C)
    except np.linalg.LinAlgError:  # indefinite: clip its eigenvalues to the floor
        w, V = np.linalg.eigh(C)
        L = np.linalg.cholesky((V * np.maximum(w, PRIOR_FLOOR_SIGMA**2)) @ V.T)
    return np.linalg.inv(L)


@dataclass(frozen=True)
class PoseChange:
    """How far a pose moved: its rotation (degrees), its camera centre (mm), and the
    Mahalanobis distance of the change under the covariance it was measured with."""

    degrees: float
    mm: float
    sigmas: float


def pose_change_sigmas(R_old: np.ndarray, t_old: np.ndarray, R_new: np.ndarray,
                       t_new: np.ndarray, cov: np.ndarray) -> PoseChange:
    """The change from one camera pose to another, in the sigmas of ``cov`` (6, 6) over
    ``[r, t]``."""
    d = np.concatenate([log_rotation(R_new @ R_old.T), t_new - t_old])
    moved_mm = 1000.0 * float(np.linalg.norm(R_new.T @ t_new - R_old.T @ t_old))
    return PoseChange(math.degrees(rotation_angle(R_new @ R_old.T)), moved_mm,
                      float(np.linalg.norm(whitener(cov) @ d)))


def fuse_with_stereo(first, second, stereo_rig: Rig, relative_pose_cov: np.ndarray | None = None
                     ) -> tuple[list[tuple[np.ndarray, np.ndarray, np.ndarray]], PoseChange]:
    """Combine two cameras' own court poses with the stereo calibration's relative pose.

    Parameters
    ----------
    first, second : RegisteredCamera
        The first two cameras of the rig, each posed on its own (``R_cam_court``,
        ``t_cam_court``, ``pose_cov``).
    stereo_rig : Rig
        The calibrated pair, with ``stereo.relative_pose_cov``.
    relative_pose_cov : ndarray, shape (6, 6), optional
        The prior's covariance instead of the rig's (a zero one holds the relative pose
        fixed, to :data:`PRIOR_FLOOR_SIGMA`).

    Returns
    -------
    poses : list of (R, t, cov)
        Both cameras' fused poses and covariances (6, 6).
    moved : PoseChange
        How far the fused relative pose is from the stereo calibration's, in its sigmas.
    """
    a, b = stereo_rig.cameras[0], stereo_rig.cameras[1]
    R_ba = b.R_cam_world @ a.R_cam_world.T
    t_ba = b.t_cam_world - R_ba @ a.t_cam_world
    prior = np.concatenate([log_rotation(R_ba), t_ba])
    Ws = whitener(stereo_rig.stereo.relative_pose_cov if relative_pose_cov is None
                  else relative_pose_cov)
    W = [whitener(first.pose_cov), whitener(second.pose_cov)]
    hat = [(first.R_cam_court, first.t_cam_court), (second.R_cam_court, second.t_cam_court)]

    def poses(q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        return [(rotation_from_rvec(q[6 * i:6 * i + 3]) @ hat[i][0], q[6 * i + 3:6 * i + 6])
                for i in range(2)]

    def relative(q: np.ndarray) -> np.ndarray:
        (R0, t0), (R1, t1) = poses(q)
        R10 = R1 @ R0.T
        return np.concatenate([log_rotation(R10), t1 - R10 @ t0])

    def residuals(q: np.ndarray) -> np.ndarray:
        own = [W[i] @ np.concatenate([q[6 * i:6 * i + 3], q[6 * i + 3:6 * i + 6] - hat[i][1]])
               for i in range(2)]
        return np.concatenate(own + [Ws @ (relative(q) - prior)])

    q0 = np.concatenate([np.zeros(3), hat[0][1], np.zeros(3), hat[1][1]])
    fit = least_squares(residuals, q0, method="lm", x_scale="jac")
    cov = np.linalg.pinv(fit.jac.T @ fit.jac)
    out = [(R, t, cov[6 * i:6 * i + 6, 6 * i:6 * i + 6]) for i, (R, t) in enumerate(poses(fit.x))]
    rel = relative(fit.x)
    moved = PoseChange(math.degrees(rotation_angle(rotation_from_rvec(rel[:3]) @ R_ba.T)),
                       1000.0 * float(np.linalg.norm(rel[3:] - t_ba)),
                       float(np.linalg.norm(Ws @ (rel - prior))))
    return out, moved
