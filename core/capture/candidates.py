"""Candidate places to hold the board next, and where the board lands in the image there.

Candidates: the board centred in each cell of a 3 x 3 grid over the image (:data:`REGION_NAMES`),
flat or tilted by ``tilt_deg`` to the left, right, up or down (:data:`TILT_DIRECTIONS`; see
:mod:`.coverage` for the convention), its longer side about ``fill`` of the image width; a board
that does not fit whole, with a one-square white border, is moved towards the image centre
(staying in its cell) or shrunk, and dropped if it still does not fit. What each candidate
would do to the uncertainty is :mod:`.guidance`'s.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..board.spec import BoardSpec
from ..geometry.camera import CameraModel
from ..geometry.rotations import rotation_from_rvec

REGION_NAMES = (("top left", "top", "top right"),
                ("left", "centre", "right"),
                ("bottom left", "bottom", "bottom right"))
TILT_DIRECTIONS = ("flat", "left", "right", "up", "down")
#: (sign about the camera x axis, sign about its y axis) of each tilt direction.
_TILT_SIGNS = {"flat": (0, 0), "left": (0, 1), "right": (0, -1), "up": (-1, 0), "down": (1, 0)}
_SHRINK = (1.0, 0.8, 0.64)
_IMAGE_MARGIN_PX = 10.0
_QUIET_SQUARES = 1.0
_OUTLINE_POINTS_PER_SIDE = 12


@dataclass(frozen=True)
class Candidate:
    """One place to hold the board next, and what it would do to the uncertainty.

    Attributes
    ----------
    region : str
        Where the board's centre is, in a 3 x 3 grid: ``"top left"``, ``"centre"`` ...
    tilt : str
        ``"flat"`` or ``"tilted left 30°"``, ``"tilted up 30°"`` ...
    direction : str
        The tilt's direction alone: one of :data:`TILT_DIRECTIONS`.
    tilt_deg : float
        The tilt's angle, degrees (0 for flat).
    R_cam_board : ndarray, shape (3, 3)
    t_cam_board : ndarray, shape (3,)
        The pose, in the frame of the camera estimate the guidance was computed with.
    outline : ndarray, shape (4, 2)
        Predicted pixels of the outer corners of the checkered area (board corners
        ``(-s, -s)``, ``(cols s, -s)``, ``(cols s, rows s)``, ``(-s, rows s)``), for
        drawing the target.
    corners : ndarray, shape (N, 2)
        Predicted pixels of the inner corners.
    sigma3_fx, sigma3_cx : float
        Predicted 3-sigma uncertainty of fx and cx once this view is added, pixels (NaN
        before three views exist; 0 for a term held fixed).
    improvement : float
        ``1 - score_after / score_now`` (see :mod:`.guidance`), in [0, 1]; NaN before three
        views exist.
    """

    region: str
    tilt: str
    direction: str
    tilt_deg: float
    R_cam_board: np.ndarray
    t_cam_board: np.ndarray
    outline: np.ndarray
    corners: np.ndarray
    sigma3_fx: float
    sigma3_cx: float
    improvement: float

    @property
    def improvement_pct(self) -> float:
        return 100.0 * self.improvement

    @property
    def label(self) -> str:
        """``"top left, tilted left 30°"``."""
        return f"{self.region}, {self.tilt}"


# --- geometry of the candidates -------------------------------------------------------------
def _tilt_label(direction: str, tilt_deg: float) -> str:
    return "flat" if direction == "flat" else f"tilted {direction} {tilt_deg:.0f}°"


def _outline_points(board: BoardSpec, margin_squares: float) -> np.ndarray:
    """Points along the edge of the board's white border, shape (4 n, 3)."""
    s = board.square_m
    q = margin_squares * s
    x0, x1, y0, y1 = -s - q, board.cols * s + q, -s - q, board.rows * s + q
    a = np.linspace(0.0, 1.0, _OUTLINE_POINTS_PER_SIDE, endpoint=False)
    n = len(a)
    xs = np.concatenate([x0 + a * (x1 - x0), np.full(n, x1), x1 - a * (x1 - x0), np.full(n, x0)])
    ys = np.concatenate([np.full(n, y0), y0 + a * (y1 - y0), np.full(n, y1), y1 - a * (y1 - y0)])
    return np.column_stack([xs, ys, np.zeros(4 * n)])


def _outer_corners(board: BoardSpec) -> np.ndarray:
    s = board.square_m
    return np.array([[-s, -s, 0.0], [board.cols * s, -s, 0.0],
                     [board.cols * s, board.rows * s, 0.0], [-s, board.rows * s, 0.0]])


def _project_many(camera: CameraModel, X: np.ndarray, R: np.ndarray, t: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Project points ``X`` (P, 3) with C poses: pixels (C, P, 2), normalized (C, P, 2) and
    depth (C, P)."""
    Xc = X @ np.swapaxes(R, 1, 2) + t[:, None, :]
    Z = Xc[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        xn = Xc[..., :2] / Z[..., None]
    flat = xn.reshape(-1, 2)
    uv = camera.normalized_to_pixels(camera.distort(np.nan_to_num(flat)))
    return uv.reshape(xn.shape), xn, Z


def _place(camera: CameraModel, board: BoardSpec, R: np.ndarray, target: np.ndarray,
           Z: np.ndarray, cell_lo: np.ndarray, cell_hi: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray]:
    """Translate each board so its centre projects near ``target`` (C, 2), inside the image.

    Returns
    -------
    t : ndarray, shape (C, 3)
    ok : ndarray of bool, shape (C,)
        The whole board and its border are in view, inside the usable field of the lens, and
        the board's centre is still in its cell.
    """
    width, height = camera.image_size
    m = _IMAGE_MARGIN_PX
    sq = board.square_m
    centre = np.array([(board.cols - 1) * sq / 2, (board.rows - 1) * sq / 2, 0.0])
    outline = _outline_points(board, _QUIET_SQUARES)
    target = target.astype(float).copy()
    for _ in range(4):
        xn = camera.undistort_normalized(target)
        t = Z[:, None] * np.column_stack([xn, np.ones(len(xn))]) - R @ centre
        uv, _, depth = _project_many(camera, outline, R, t)
        lo, hi = uv.min(axis=1), uv.max(axis=1)
        shift = np.maximum(m - lo, 0.0) - np.maximum(hi - (np.array([width, height]) - 1 - m), 0.0)
        if np.all(np.abs(shift) < 0.25):
            break
        target = np.clip(target + shift, cell_lo, cell_hi)
    xn = camera.undistort_normalized(target)
    t = Z[:, None] * np.column_stack([xn, np.ones(len(xn))]) - R @ centre
    uv, xn_out, depth = _project_many(camera, outline, R, t)
    size = np.array([width, height]) - 1 - m
    inside = np.all((uv >= m) & (uv <= size), axis=(1, 2)) & np.all(depth > 1e-3, axis=1)
    # The round trip through the distortion catches rays that fold back into the image.
    back = camera.undistort_normalized(uv.reshape(-1, 2)).reshape(uv.shape)
    invertible = np.max(np.abs(back - xn_out), axis=(1, 2)) < 1e-6
    c_uv = _project_many(camera, centre[None], R, t)[0][:, 0]
    in_cell = np.all((c_uv >= cell_lo - 1.0) & (c_uv <= cell_hi + 1.0), axis=1)
    return t, inside & invertible & in_cell


def candidate_poses(camera: CameraModel, board: BoardSpec, wanted: Sequence[tuple[str, str]],
                    tilt_deg: float, fill: float) -> list[tuple[str, str, np.ndarray, np.ndarray]]:
    """Place each wanted (region, direction), at the largest size of ``fill * _SHRINK`` that
    fits; those that fit at no size are left out."""
    width, height = camera.image_size
    cells = {name: (r, c) for r, row in enumerate(REGION_NAMES) for c, name in enumerate(row)}
    theta = np.radians(tilt_deg)
    longest_m = (max(board.cols, board.rows) + 1) * board.square_m
    n = len(wanted)
    R = np.empty((n, 3, 3))
    lo = np.empty((n, 2))
    hi = np.empty((n, 2))
    for k, (region, direction) in enumerate(wanted):
        sx, sy = _TILT_SIGNS[direction]
        R[k] = rotation_from_rvec(np.array([sx * theta, sy * theta, 0.0]))
        r, c = cells[region]
        lo[k] = (c * width / 3.0 - 0.5, r * height / 3.0 - 0.5)
        hi[k] = ((c + 1) * width / 3.0 - 0.5, (r + 1) * height / 3.0 - 0.5)
    target = 0.5 * (lo + hi)
    # Every size at once: rows [k * n, (k + 1) * n) hold size _SHRINK[k].
    m = len(_SHRINK)
    Z = np.repeat(camera.fx * longest_m / (fill * np.array(_SHRINK) * width), n)
    t, ok = _place(camera, board, np.tile(R, (m, 1, 1)), np.tile(target, (m, 1)), Z,
                   np.tile(lo, (m, 1)), np.tile(hi, (m, 1)))
    t, ok = t.reshape(m, n, 3), ok.reshape(m, n)
    first = np.argmax(ok, axis=0)  # the largest size that fits
    chosen_t = np.where(ok.any(axis=0)[:, None], t[first, np.arange(n)], np.nan)
    return [(region, direction, R[k], chosen_t[k])
            for k, (region, direction) in enumerate(wanted) if np.isfinite(chosen_t[k, 0])]


def make_candidates(camera: CameraModel, board: BoardSpec, placed, order, tilt_deg: float,
                    s3fx: np.ndarray, s3cx: np.ndarray, gain: np.ndarray
                    ) -> tuple[Candidate, ...]:
    """Candidates ``placed[k]`` for ``k`` in ``order``, their outlines and corners projected
    together."""
    R = np.array([p[2] for p in placed])
    t = np.array([p[3] for p in placed])
    outline = _project_many(camera, _outer_corners(board), R, t)[0]
    corners = _project_many(camera, board.object_points(), R, t)[0]
    out = []
    for k in order:
        region, direction = placed[k][0], placed[k][1]
        angle = 0.0 if direction == "flat" else float(tilt_deg)
        out.append(Candidate(region, _tilt_label(direction, tilt_deg), direction, angle,
                             R[k], t[k], outline[k], corners[k], float(s3fx[k]),
                             float(s3cx[k]), float(gain[k])))
    return tuple(out)
