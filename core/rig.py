"""Cameras posed in one world frame, and the stereo report (``courtside.rig/1``)."""

from __future__ import annotations

from dataclasses import dataclass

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
    """How well the pair was solved and how rigid the rig stayed during capture."""

    rms_px: float
    epipolar_px: float
    baseline_m: float
    baseline_3sigma_m: float
    rigid: bool
    flagged_pairs: tuple[FlaggedPair, ...] = ()
    rotation_3sigma_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)
    translation_3sigma_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pairs_used: int = 0


@dataclass(frozen=True)
class Rig:
    """Two or more cameras in one world frame: ``"left"`` (left camera at the origin) or
    ``"court"`` once registered."""

    cameras: tuple[PosedCamera, ...]
    frame: str = "left"
    stereo: StereoReport | None = None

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
