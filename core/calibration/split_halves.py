"""Cross-validation by split halves: is the calibration backed by enough views?

The views are dealt into two halves (alternately, so both span the capture), each half is
calibrated on its own, and the two models are compared across the image, as mrcal's
``mrcal-show-projection-diff`` does: every pixel of a grid is unprojected by one model,
turned by the rotation that best aligns the two models' camera frames (their frames are only
defined up to such a rotation by the board poses), and projected by the other. Where the
two halves disagree by more than the residual noise, the data do not pin the model down:
more views are needed there.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..board.detection import Detection
from ..board.spec import BoardSpec
from ..errors import CalibrationError
from ..geometry.camera import CameraModel
from ..progress import Cancelled, Progress, sub_progress
from .pipeline import MIN_VIEWS, calibrate

ENOUGH_PX = 0.5  # the 90th percentile difference below which the views are enough


@dataclass(frozen=True)
class SplitHalvesReport:
    """Differences between the two halves' projections.

    Attributes
    ----------
    u, v : ndarray, shape (gx,), (gy,)
        Pixel coordinates of the grid columns and rows.
    difference_px : ndarray, shape (gy, gx)
        Projection difference at each grid point.
    p90_px, max_px : float
    worst_region : str
        Where the difference is largest ("top left", "centre", ...).
    enough_views : bool
        ``p90_px <= ENOUGH_PX``.
    halves : tuple of CameraModel
    """

    u: np.ndarray
    v: np.ndarray
    difference_px: np.ndarray
    p90_px: float
    max_px: float
    worst_region: str
    enough_views: bool
    halves: tuple[CameraModel, CameraModel]

    @property
    def verdict(self) -> str:
        if self.enough_views:
            return (f"enough views: the two halves agree to {self.p90_px:.2f} px "
                    f"(90th percentile) across the image")
        return (f"capture more views, especially with the board in the {self.worst_region} "
                f"of the image: the halves differ by up to {self.max_px:.2f} px there")


def _kabsch(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation R minimizing sum |R a_i - b_i|^2 for unit vectors, shape (N, 3)."""
    H = a.T @ b
    U, _, Vt = np.linalg.svd(H)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    return Vt.T @ D @ U.T


def projection_difference(a: CameraModel, b: CameraModel, *, grid: tuple[int, int] = (16, 12),
                          fit_rotation: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Projection difference between two models of one camera over a pixel grid.

    Returns
    -------
    u : ndarray, shape (gx,)
    v : ndarray, shape (gy,)
    difference_px : ndarray, shape (gy, gx)
    """
    w, h = a.image_size
    u = np.linspace(0.5, w - 1.5, grid[0])
    v = np.linspace(0.5, h - 1.5, grid[1])
    uu, vv = np.meshgrid(u, v)
    pix = np.column_stack([uu.ravel(), vv.ravel()])
    ra = a.rays(pix)
    R = _kabsch(ra, b.rays(pix)) if fit_rotation else np.eye(3)
    moved = ra @ R.T
    proj = b.project(moved)
    diff = np.linalg.norm(proj - pix, axis=1).reshape(len(v), len(u))
    return u, v, diff


def _region(u: float, v: float, w: int, h: int) -> str:
    col = ("left", "centre", "right")[min(int(3 * u / w), 2)]
    row = ("top", "middle", "bottom")[min(int(3 * v / h), 2)]
    if row == "middle" and col == "centre":
        return "centre"
    return f"{row} {col}" if row != "middle" else f"{col} edge"


def split_halves(
    detections: Sequence[Detection], board: BoardSpec, image_size: tuple[int, int], *,
    method: str = "refined", images: Sequence[np.ndarray] | None = None,
    grid: tuple[int, int] = (16, 12), fit_warp: bool | None = None,
    lens_model: str = "auto", progress: Progress | None = None,
    cancelled: Cancelled | None = None,
) -> SplitHalvesReport:
    """Calibrate two halves of the views separately and compare their projections.

    ``method``, ``fit_warp`` and ``lens_model`` are :func:`.pipeline.calibrate`'s. The halves
    may choose different lens models; they are compared by their projections.

    Raises
    ------
    CalibrationError
        When a half would have fewer than 3 views with the board.
    """
    found = [i for i, d in enumerate(detections) if d.found]
    if len(found) < 2 * MIN_VIEWS:
        raise CalibrationError(
            f"split-halves validation needs at least {2 * MIN_VIEWS} views with the board, "
            f"got {len(found)}")
    halves = (found[0::2], found[1::2])
    models = []
    for k, idx in enumerate(halves):
        res = calibrate([detections[i] for i in idx], board, image_size, method=method,
                        images=None if images is None else [images[i] for i in idx],
                        fit_warp=fit_warp, lens_model=lens_model,
                        progress=sub_progress(progress, 0.5 * k, 0.5 * k + 0.5),
                        cancelled=cancelled)
        models.append(res.camera)
    u, v, diff = projection_difference(models[0], models[1], grid=grid)
    j, i = np.unravel_index(int(np.argmax(diff)), diff.shape)
    p90 = float(np.percentile(diff, 90))
    return SplitHalvesReport(u, v, diff, p90, float(diff.max()),
                             _region(u[i], v[j], *image_size), p90 <= ENOUGH_PX,
                             (models[0], models[1]))
