"""Does the calibration's model fit, or do its residuals carry structure it cannot explain?

A model that fits leaves the detector's noise: residuals with no pattern. A board that is
not flat, or a lens model too simple for the lens, leaves smooth residual fields instead,
which the fit's RMS alone does not tell apart from noise. Three figures, from the final
fit's residuals:

* **the corners' noise**, from second differences of the residuals along each row and
  column of the board within one view, ``r[k-1] - 2 r[k] + r[k+1]`` (variance ``6 sigma^2``
  for white noise, and blind to any field that is smooth across three corners): the
  detector's noise level, measured on the data themselves;
* **a field fixed to the board**: the height off the board's plane at each corner that best
  explains its residuals in every view at once (the residual projected on ``d uv / d z``,
  the image direction in which a height moves that corner in that view), tested against
  the noise with a chi-square over the corners (less the 3 heights of a plane, which the
  board poses absorb);
* **a field fixed to the image**: the mean residual vector in bins of the image
  (:data:`IMAGE_BINS`), tested the same way.

A field is reported as structure when it is both significant (``p <`` :data:`P_VALUE`) and
large enough to matter: its RMS per coordinate at least :data:`STRUCTURE_RATIO` times the
noise's (so the residual RMS is at least sqrt(2) times the noise) and at least
:data:`MIN_STRUCTURE_PX` (a pattern of a few hundredths of a pixel is real but harmless: it
moves no court measurement).
The board field points to a board that is not flat, the image field to a lens model too
simple; corners much noisier than a sharp board gives (:data:`NOISY_PX`) to blurred views.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2

from ..board.spec import BoardSpec
from ..geometry.camera import CameraModel
from .board_warp import BoardWarp

IMAGE_BINS = (8, 6)
P_VALUE = 1e-6
STRUCTURE_RATIO = 1.0
MIN_STRUCTURE_PX = 0.035
NOISY_PX = 0.2
MIN_BIN_CORNERS = 5
_DZ = 1e-4  # metres: the step of the numerical d uv / d z


@dataclass(frozen=True)
class ResidualField:
    """A binned mean residual field and its test against the noise.

    Attributes
    ----------
    centres : ndarray, shape (B, 2)
        Bin centres: pixels for the image field, board metres for the board field.
    mean_px : ndarray, shape (B, 2)
        Mean residual (``detected - projected``) per bin, pixels; for the board field, the
        magnitude of the image displacement of the fitted height along u and v, averaged
        over views.
    count : ndarray, shape (B,)
        Residuals per bin.
    height_m : ndarray, shape (B,) or None
        The board field's height off the plane at each corner, metres (None for the image).
    rms_px : float
        RMS per coordinate, over the residuals, of the part this field explains, less what
        the noise alone would explain (the unit of :attr:`ModelCheck.noise_px`).
    p_value : float
        Probability of so large a chi-square from noise alone.
    """

    centres: np.ndarray
    mean_px: np.ndarray
    count: np.ndarray
    height_m: np.ndarray | None
    rms_px: float
    p_value: float


@dataclass(frozen=True)
class ModelCheck:
    """What the residuals say of the model.

    Attributes
    ----------
    noise_px : float
        The corners' noise per coordinate, from second differences.
    rms_px : float
        The fit's residual RMS per coordinate.
    board : ResidualField
    image : ResidualField
    likely : {"board", "lens", "blur"} or None
        The likely cause when the model looks wrong; None when it fits.
    bow_fitted : bool
        Whether the fit estimated the board's bow (the advice differs).
    """

    noise_px: float
    rms_px: float
    board: ResidualField
    image: ResidualField
    likely: str | None
    bow_fitted: bool = False

    @property
    def warning(self) -> str | None:
        """The warning for the user, or None when the residuals look like noise."""
        if self.likely == "board":
            fix = ("the board is bent in a shape that its estimated bow does not describe "
                   "(twisted, creased), or its print is not true to scale; mount an accurate "
                   "print on something flat and rigid"
                   if self.bow_fitted else "the board is likely not flat. Estimate its bow "
                   "(--board-shape bowed) or mount the print on something flat and rigid")
            return (f"the model is wrong: the residuals hold a pattern fixed to the board "
                    f"({self.board.rms_px:.3f} px RMS against {self.noise_px:.3f} px of corner "
                    f"noise): {fix}")
        if self.likely == "lens":
            return (f"the model is wrong: the residuals hold a pattern fixed in the image "
                    f"({self.image.rms_px:.3f} px RMS against {self.noise_px:.3f} px of corner "
                    "noise): the lens model is likely too simple for this lens")
        if self.likely == "blur":
            return (f"the corners are noisy ({self.noise_px:.3f} px, where a sharp board gives "
                    f"under {NOISY_PX} px): the views are likely blurred (focus, motion) or too "
                    "far; capture sharper views")
        return None


def _structured(field: ResidualField, noise_px: float) -> bool:
    """A significant field, as large as the noise and as :data:`MIN_STRUCTURE_PX`."""
    return (field.p_value < P_VALUE and field.rms_px >= MIN_STRUCTURE_PX
            and field.rms_px >= STRUCTURE_RATIO * noise_px)


def _noise(residuals: Sequence[np.ndarray], board: BoardSpec) -> float:
    diffs = []
    for r in residuals:
        g = np.asarray(r, float).reshape(board.rows, board.cols, 2)
        diffs.append((g[:, :-2] - 2 * g[:, 1:-1] + g[:, 2:]).reshape(-1, 2))
        diffs.append((g[:-2] - 2 * g[1:-1] + g[2:]).reshape(-1, 2))
    d = np.concatenate(diffs).ravel()
    d = d[np.isfinite(d)]
    if len(d) < 10:
        return float("nan")
    return float(1.4826 * np.median(np.abs(d - np.median(d))) / np.sqrt(6.0))


def _board_field(camera: CameraModel, R_cam_board, t_cam_board, residuals, board: BoardSpec,
                 warp: BoardWarp | None, fitted_terms: int, sigma: float,
                 n_total: int) -> ResidualField:
    obj = board.object_points() if warp is None else warp.apply(board.object_points())
    up = obj + [0.0, 0.0, _DZ]
    num = np.zeros(len(obj))
    den = np.zeros(len(obj))
    disp = np.zeros((len(obj), 2))
    views = np.zeros(len(obj))
    Js = []
    for R, t, r in zip(R_cam_board, t_cam_board, residuals, strict=True):
        J = (camera.project(up, R, t) - camera.project(obj, R, t)) / _DZ  # (K, 2) px / m
        ok = np.all(np.isfinite(r), axis=1)
        num[ok] += np.sum(J[ok] * r[ok], axis=1)
        den[ok] += np.sum(J[ok] * J[ok], axis=1)
        Js.append((J, ok))
    seen = den > 0
    h = np.where(seen, num / np.where(seen, den, 1.0), 0.0)
    for J, ok in Js:
        disp[ok] += np.abs(J[ok] * h[ok, None])
        views[ok] += 1
    stat = float(np.sum(num[seen] ** 2 / den[seen]) / sigma**2)
    dof = max(int(seen.sum()) - 3 - fitted_terms, 1)   # a plane, and the fitted bow's terms
    rms = float(np.sqrt(max(0.0, stat - dof) * sigma**2 / max(2 * n_total, 1)))
    mean = disp / np.maximum(views, 1)[:, None]
    return ResidualField(obj[:, :2], mean, views.astype(int), h, rms, float(chi2.sf(stat, dof)))


def _image_field(corners, residuals, image_size, sigma: float, n_total: int) -> ResidualField:
    w, h = image_size
    nx, ny = IMAGE_BINS
    uv = np.concatenate([np.asarray(c, float) for c in corners])
    r = np.concatenate([np.asarray(x, float) for x in residuals])
    ok = np.all(np.isfinite(r), axis=1) & np.all(np.isfinite(uv), axis=1)
    uv, r = uv[ok], r[ok]
    bx = np.clip((uv[:, 0] + 0.5) * nx / w, 0, nx - 1).astype(int)
    by = np.clip((uv[:, 1] + 0.5) * ny / h, 0, ny - 1).astype(int)
    b = by * nx + bx
    count = np.bincount(b, minlength=nx * ny)
    sums = np.stack([np.bincount(b, r[:, k], minlength=nx * ny) for k in range(2)], axis=1)
    use = count >= MIN_BIN_CORNERS
    mean = np.where(use[:, None], sums / np.maximum(count, 1)[:, None], 0.0)
    stat = float(np.sum(count[use, None] * mean[use] ** 2) / sigma**2)
    dof = max(2 * int(use.sum()), 1)
    rms = float(np.sqrt(max(0.0, stat - dof) * sigma**2 / max(2 * n_total, 1)))
    gx, gy = np.meshgrid((np.arange(nx) + 0.5) * w / nx - 0.5, (np.arange(ny) + 0.5) * h / ny - 0.5)
    centres = np.column_stack([gx.ravel(), gy.ravel()])
    return ResidualField(centres, mean, count, None, rms, float(chi2.sf(stat, dof)))


def check_model(camera: CameraModel, R_cam_board: Sequence[np.ndarray],
                t_cam_board: Sequence[np.ndarray], corners: Sequence[np.ndarray],
                residuals: Sequence[np.ndarray], board: BoardSpec,
                warp: BoardWarp | None = None) -> ModelCheck:
    """Test a calibration's residuals for structure its model cannot explain.

    Parameters
    ----------
    camera : CameraModel
        The calibrated camera.
    R_cam_board, t_cam_board : sequence of ndarray, shape (3, 3) and (3,)
        The fitted pose of each view.
    corners : sequence of ndarray, shape (cols * rows, 2)
        The corners fitted, per view, in :class:`BoardSpec` order.
    residuals : sequence of ndarray, shape (cols * rows, 2)
        ``detected - projected`` per view; NaN rows for corners left out.
    board : BoardSpec
    warp : BoardWarp, optional
        The board's estimated bow, when the fit had one.

    Returns
    -------
    ModelCheck
    """
    r_all = np.concatenate([np.asarray(r, float) for r in residuals])
    r_all = r_all[np.all(np.isfinite(r_all), axis=1)]
    n = len(r_all)
    rms = float(np.sqrt(np.mean(r_all**2))) if n else float("nan")
    sigma = _noise(residuals, board)
    if not np.isfinite(sigma) or sigma <= 0:
        sigma = max(rms, 1e-6)
    terms = 0 if warp is None else (5 if warp.rich else 2)
    bf = _board_field(camera, R_cam_board, t_cam_board, residuals, board, warp, terms, sigma, n)
    imf = _image_field(corners, residuals, camera.image_size, sigma, n)
    board_share = bf.rms_px if _structured(bf, sigma) else 0.0
    image_share = imf.rms_px if _structured(imf, sigma) else 0.0
    likely = None
    if board_share or image_share:
        likely = "board" if board_share >= image_share else "lens"
    elif sigma > NOISY_PX:
        likely = "blur"
    return ModelCheck(sigma, rms, bf, imf, likely, warp is not None)
