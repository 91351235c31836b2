"""Cameras posed in one world frame, the stereo report and the court registration report
(``courtside.rig/1``)."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from .camera import CameraModel


@dataclass(frozen=True)
class PosedCamera:
    """A camera and its pose: ``x_cam = R_cam_world @ x_world + t_cam_world``."""

    name: str
    camera: CameraModel
    R_cam_world: np.ndarray  # shape (3, 3)
    t_cam_world: np.ndarray  # shape (3,)

    @property
    def centre_world(self) -> np.ndarray:
        """The optical centre in the world frame, shape (3,)."""
        return -self.R_cam_world.T @ self.t_cam_world

    @property
    def P(self) -> np.ndarray:
        """The 3x4 projection matrix of the undistorted camera."""
        return self.camera.K @ np.column_stack([self.R_cam_world, self.t_cam_world])


@dataclass(frozen=True)
class FlaggedPair:
    """A stereo pair whose relative pose disagrees with the rig."""

    pair: int
    left: str
    right: str
    reason: str


@dataclass(frozen=True)
class StereoReport:
    """How well the pair was solved and how rigid the rig stayed during capture.

    Attributes
    ----------
    rms_px, epipolar_px : float
        Reprojection rms and mean symmetric epipolar distance over the pairs used, pixels.
    baseline_m, baseline_3sigma_m : float
        Length of the relative translation and its 3-sigma uncertainty, metres.
    rigid : bool
        False when some pairs disagreed with the rig (``flagged_pairs``).
    flagged_pairs : tuple of FlaggedPair
    rotation_3sigma_rad, translation_3sigma_m : tuple of 3 float
        3-sigma uncertainty of each component of the relative pose's rotation vector
        (radians) and translation (metres).
    pairs_used : int
    relative_pose_cov : ndarray, shape (6, 6), or None
        Covariance of the relative pose of the second camera with respect to the first,
        ``x_right = R x_left + t``, over the parameters ``[r1, r2, r3, tx, ty, tz]``: the
        Rodrigues vector of ``R`` (radians) then ``t`` (metres), so the blocks are rad^2,
        rad m and m^2. ``None`` when unknown (rigs written before it was kept). Stored
        read-only; two reports compare equal when their covariances are equal.
    """

    rms_px: float
    epipolar_px: float
    baseline_m: float
    baseline_3sigma_m: float
    rigid: bool
    flagged_pairs: tuple[FlaggedPair, ...] = ()
    rotation_3sigma_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)
    translation_3sigma_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pairs_used: int = 0
    relative_pose_cov: np.ndarray | None = field(default=None)

    def __post_init__(self) -> None:
        if self.relative_pose_cov is not None:
            cov = np.array(self.relative_pose_cov, dtype=float)
            if cov.shape != (6, 6):
                raise ValueError(f"relative_pose_cov must have shape (6, 6), got {cov.shape}")
            cov.setflags(write=False)
            object.__setattr__(self, "relative_pose_cov", cov)

    def _plain_fields(self) -> tuple:
        return tuple(getattr(self, f.name) for f in fields(self)
                     if f.name != "relative_pose_cov")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, StereoReport):
            return NotImplemented
        a, b = self.relative_pose_cov, other.relative_pose_cov
        same_cov = (a is None and b is None) or (
            a is not None and b is not None and np.array_equal(a, b))
        return same_cov and self._plain_fields() == other._plain_fields()

    def __hash__(self) -> int:
        return hash(self._plain_fields())


@dataclass(frozen=True)
class LineWidth:
    """One painted line as the registration measured it in one camera's image.

    Attributes
    ----------
    line : str
        Its name in :func:`courtside.core.court.model.court_lines`.
    edge_points : int
        Edge points measured on it and kept by the fit.
    rms_px : float
        Their rms distance to the fitted court model, pixels.
    width_m, width_3sigma_m : float
        The line's fitted width and three standard deviations of it, metres.
    """

    line: str
    edge_points: int
    rms_px: float
    width_m: float
    width_3sigma_m: float = 0.0


@dataclass(frozen=True)
class CameraRegistration:
    """How one camera was posed on the court.

    Attributes
    ----------
    name : str
    position_m, position_3sigma_m : tuple of 3 float
        The optical centre in the court frame and three standard deviations of each of its
        coordinates, metres.
    rotation_3sigma_deg : float
        Three standard deviations of the rotation, about its least certain axis, degrees.
    edge_rms_px : float or None
        RMS of the edge residuals of the line fit (None when posed on clicks only).
    lines : tuple of LineWidth
        The lines the fit saw, in :func:`court_lines` order.
    pose_cov : tuple of 6 tuples of 6 float
        Covariance of the pose over ``[r (3), t_cam_court (3)]``: a small rotation ``r``
        (radians) applied on the left, ``R_cam_court = exp([r]x) @ R``, then the
        translation (metres).
    pose_from_intrinsics : tuple of 6 tuples of 4 + M float, or None
        The pose's first-order response (over the same ``[r, t]``) to one sigma of each of
        the camera's intrinsics ``fx, fy, cx, cy`` and its M distortion terms (its calibration's),
        whose product with its transpose :attr:`pose_cov` includes: the line fit moves the
        pose to keep the court where the lines are seen, so an intrinsics error and the pose
        error it causes cancel on the court. None when not known (posed on clicks, fused
        with a stereo calibration, a camera file without sigmas, or an older rig file).
    intrinsics_sigma : tuple of 4 + M float, or None
        The sigmas of the intrinsics :attr:`pose_from_intrinsics` is per (zero for terms
        the line fit refined, whose uncertainty it does not carry).
    """

    name: str
    position_m: tuple[float, float, float]
    position_3sigma_m: tuple[float, float, float]
    rotation_3sigma_deg: float
    edge_rms_px: float | None
    lines: tuple[LineWidth, ...]
    pose_cov: tuple[tuple[float, ...], ...]
    pose_from_intrinsics: tuple[tuple[float, ...], ...] | None = None
    intrinsics_sigma: tuple[float, ...] | None = None

    def pose_covariance(self) -> np.ndarray:
        """:attr:`pose_cov` as an array, shape (6, 6)."""
        return np.array(self.pose_cov, dtype=float)

    def intrinsics_response(self) -> tuple[np.ndarray, np.ndarray] | None:
        """:attr:`pose_from_intrinsics` (6, 4 + M) and :attr:`intrinsics_sigma` (4 + M,) as arrays,
        or None."""
        if self.pose_from_intrinsics is None or self.intrinsics_sigma is None:
            return None
        return (np.array(self.pose_from_intrinsics, dtype=float),
                np.array(self.intrinsics_sigma, dtype=float))


@dataclass(frozen=True)
class RegistrationReport:
    """How the rig was registered to the court (``"registration"`` of ``courtside.rig/1``).

    Attributes
    ----------
    method : {"lines", "points"}
        ``"lines"`` when the poses were refined on the painted lines, ``"points"`` when they
        rest on clicked keypoints alone.
    cameras : tuple of CameraRegistration
    """

    method: str
    cameras: tuple[CameraRegistration, ...]

    def camera(self, name: str) -> CameraRegistration:
        for c in self.cameras:
            if c.name == name:
                return c
        raise KeyError(name)


@dataclass(frozen=True)
class Rig:
    """Two or more cameras in one world frame: ``"left"`` (left camera at the origin) or
    ``"court"`` once registered.

    ``registration`` is added by court registration; a session stores it only when present
    (``omit_if_default``), so sessions written before it existed read and write back
    unchanged.
    """

    cameras: tuple[PosedCamera, ...]
    frame: str = "left"
    stereo: StereoReport | None = None
    registration: RegistrationReport | None = field(default=None,
                                                     metadata={"omit_if_default": True})

    def camera(self, name: str) -> PosedCamera:
        for c in self.cameras:
            if c.name == name:
                return c
        raise KeyError(name)

    @property
    def R_right_left(self) -> np.ndarray:
        """Rotation from the first camera's frame into the second's."""
        a, b = self.cameras[0], self.cameras[1]
        return b.R_cam_world @ a.R_cam_world.T

    @property
    def t_right_left(self) -> np.ndarray:
        a, b = self.cameras[0], self.cameras[1]
        return b.t_cam_world - self.R_right_left @ a.t_cam_world
