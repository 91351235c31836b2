"""Results of calibration, as frozen dataclasses (what ``courtside.camera/1`` stores)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..board.spec import BoardSpec
from ..geometry.camera import CameraModel
from .board_warp import BoardWarp
from .residual_structure import ModelCheck


@dataclass(frozen=True)
class Intrinsics3Sigma:
    """Three-sigma uncertainties, the paper's Table 2 convention. Fixed parameters are 0."""

    fx: float
    fy: float
    cx: float
    cy: float
    skew: float
    dist: np.ndarray  # shape (5,)

    def to_dict(self) -> dict:
        return {"fx": self.fx, "fy": self.fy, "cx": self.cx, "cy": self.cy,
                "skew": self.skew, "dist_coeffs": [float(v) for v in self.dist]}


@dataclass(frozen=True)
class ViewReport:
    """What happened to one image."""

    image: str
    used: bool
    rms_px: float | None = None
    rejected_because: str | None = None
    outlier_corners: int = 0


@dataclass(frozen=True)
class CalibrationResult:
    """One calibrated camera.

    Attributes
    ----------
    method : {"default", "refined"}
    camera : CameraModel
    sigma3 : Intrinsics3Sigma
    rms_px : float
        RMS of all reprojection residuals of the used corners.
    err_px : tuple of float
        Standard deviation of the residual in x and in y (the paper's ``err``).
    views : tuple of ViewReport
        One per input image, in input order.
    board : BoardSpec
    R_cam_board, t_cam_board : tuple of ndarray
        Board pose of each used view, shape (3, 3) and (3,), in the order of used views.
    estimated : tuple of str
        Names of the estimated distortion terms (``"k1"`` ...).
    residuals : tuple of ndarray
        Per used view, reprojection residual ``detected - projected``, shape (N, 2); NaN
        rows for corners rejected as outliers.
    corners : tuple of ndarray
        Per used view, the corners the final solution was fitted to, shape (N, 2).
    notes : tuple of str
        What the method decided, in words (model chosen, corners refined, views dropped).
    warp : BoardWarp or None
        The board's estimated bow; None when the board was held flat.
    warp_sigma3_m : ndarray, shape (2,), or None
        The three-sigma uncertainty of its bow at the centre (:attr:`BoardWarp.warp_m`),
        metres; None when the board was held flat (zeros for a bow given without one).
    model_check : ModelCheck or None
        Whether the residuals carry structure the model cannot explain (None for a loaded
        file: its residuals are not stored).
    """

    method: str
    camera: CameraModel
    sigma3: Intrinsics3Sigma
    rms_px: float
    err_px: tuple[float, float]
    views: tuple[ViewReport, ...]
    board: BoardSpec
    R_cam_board: tuple[np.ndarray, ...] = ()
    t_cam_board: tuple[np.ndarray, ...] = ()
    estimated: tuple[str, ...] = ()
    residuals: tuple[np.ndarray, ...] = ()
    corners: tuple[np.ndarray, ...] = ()
    notes: tuple[str, ...] = field(default=())
    # Stored in session files only when set, so results saved before them read back alike.
    warp: BoardWarp | None = field(default=None, metadata={"omit_if_default": True})
    warp_sigma3_m: np.ndarray | None = field(default=None, metadata={"omit_if_default": True})
    model_check: ModelCheck | None = field(default=None, metadata={"omit_if_default": True})

    def __post_init__(self) -> None:
        if self.warp is not None and self.warp_sigma3_m is None:   # a bow of unknown sigma
            object.__setattr__(self, "warp_sigma3_m", np.zeros(2))

    def intrinsics_sigma(self) -> np.ndarray:
        """One standard deviation of ``fx, fy, cx, cy`` and the distortion terms, shape (4 + M,):
        what court registration propagates into a camera's pose covariance."""
        s = self.sigma3
        return np.array([s.fx, s.fy, s.cx, s.cy, *np.asarray(s.dist, float)]) / 3.0

    @property
    def used_images(self) -> tuple[str, ...]:
        return tuple(v.image for v in self.views if v.used)
