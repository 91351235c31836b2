"""Where to hold the board next: the image region and tilt that most reduce the
uncertainty of fx and cx.

The method is the linearized (Gauss-Newton) covariance the refinement reports
(:mod:`courtside.core.calibration.bundle_adjust`), evaluated before the view is taken. With the
current
estimate of the camera and of every view's pose, the Jacobian ``J`` of the reprojection
residual is assembled analytically (each corner depends on the free intrinsics and on the
six pose terms of its own view). The six pose terms of every view are marginalized with a
Schur complement, which leaves the information matrix of the intrinsics alone,

    S = J_i^T J_i - sum_v  W_v  V_v^-1  W_v^T,    W_v = J_i,v^T J_p,v,   V_v = J_p,v^T J_p,v.

A candidate next view, its corners predicted by projecting the board at the candidate
pose, adds its own Schur term (its pose is one more unknown, marginalized the same way),
so its predicted covariance is ``sigma^2 (S + S_new)^-1``, ``sigma`` being the standard
deviation of the current residual (0.1 px when not known). This is what the calibration
will report after the view is added, to first order, if the view is detected as well as
the others. The marginalized information does not depend on how a pose is parametrized,
so a small rotation on the left of ``R_cam_board`` stands in for the refinement's
Rodrigues vector.

Score (smaller is better):

    score = w_fx * var(fx) / fx^2 + w_cx * var(cx) / width^2,

the relative variances of the focal length and of the principal point (as a fraction of
the image width). Candidates are ranked by ``improvement = 1 - score_after / score_now``.

Candidates: the board centred in each cell of a 3 x 3 grid over the image, flat or tilted
by ``tilt_deg`` (30 degrees) to the left, right, up or down (see :mod:`.coverage` for the
convention), its longer side about ``fill`` of the image width; a board that does not fit
whole, with a one-square white border, is moved towards the image centre (staying in its
cell) or shrunk, and dropped if it still does not fit.

Before three views exist nothing can be predicted: the guidance is then a fixed
sequence (flat in the centre, then tilted in the corners), placed with the given camera or
a nominal one (focal length = image width, principal point at the centre).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from ..board.spec import BoardSpec
from ..calibration.bundle_adjust import FULL_MODEL, INTRINSIC_NAMES
from ..calibration.result import CalibrationResult
from ..errors import CourtsideError
from ..geometry.camera import (
    CameraModel,
    distort,
    distort_jacobians,
    intrinsics_jacobian,
    perspective_jacobian,
)
from ..geometry.rotations import rotation_from_rvec

REGION_NAMES = (("top left", "top", "top right"),
                ("left", "centre", "right"),
                ("bottom left", "bottom", "bottom right"))
TILT_DIRECTIONS = ("flat", "left", "right", "up", "down")
#: (sign about the camera x axis, sign about its y axis) of each tilt direction.
_TILT_SIGNS = {"flat": (0, 0), "left": (0, 1), "right": (0, -1), "up": (-1, 0), "down": (1, 0)}
#: The fixed starting sequence: (region, tilt direction).
BOOTSTRAP_SEQUENCE = (("centre", "flat"), ("top left", "left"), ("bottom right", "down"),
                      ("top right", "right"), ("bottom left", "up"))
MIN_VIEWS = 3
DEFAULT_SIGMA_PX = 0.1
_SHRINK = (1.0, 0.8, 0.64)
_IMAGE_MARGIN_PX = 10.0
_QUIET_SQUARES = 1.0
_OUTLINE_POINTS_PER_SIDE = 12
_MIN_CORNERS_PER_VIEW = 4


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
        ``1 - score_after / score_now`` (see the module notes), in [0, 1]; NaN before three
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


@dataclass(frozen=True)
class Guidance:
    """Where to hold the board next.

    Attributes
    ----------
    candidates : tuple of Candidate
        Best first. Before three views exist: the starting sequence from the next view on
        (then from its start again), in order.
    advice : str
        The best candidate in plain English, with the predicted gain.
    n_views : int
        Views the guidance was computed from.
    sigma3_fx, sigma3_cx : float
        Current 3-sigma uncertainty of fx and cx, pixels (NaN before three views exist).
    sigma_px : float
        Residual standard deviation the uncertainties are scaled by.
    bootstrap : bool
        True when the candidates are the fixed starting sequence, not a prediction.
    notes : tuple of str
        Caveats, in words (a distortion estimate too uncertain to place the candidates).
    """

    candidates: tuple[Candidate, ...]
    advice: str
    n_views: int
    sigma3_fx: float
    sigma3_cx: float
    sigma_px: float
    bootstrap: bool
    notes: tuple[str, ...] = ()

    @property
    def best(self) -> Candidate | None:
        return self.candidates[0] if self.candidates else None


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
    uv = camera.normalized_to_pixels(distort(np.nan_to_num(flat), camera.dist))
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


def _candidate_poses(camera: CameraModel, board: BoardSpec, wanted: Sequence[tuple[str, str]],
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


# --- the information of views ---------------------------------------------------------------
def _jacobians(camera: CameraModel, free_idx: np.ndarray, R: np.ndarray, t: np.ndarray,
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
    xd, d_xn, d_dist = distort_jacobians(xn, camera.dist)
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


def _reduced_information(J_intr: np.ndarray, J_pose: np.ndarray) -> np.ndarray:
    """Per view, the Schur complement of its pose block: shape (V, F, F)."""
    Jt = np.swapaxes(J_intr, 1, 2)
    H = Jt @ J_intr
    W = Jt @ J_pose
    P = np.swapaxes(J_pose, 1, 2) @ J_pose
    return H - W @ np.linalg.solve(P, np.swapaxes(W, 1, 2))


def _covariances(S: np.ndarray) -> np.ndarray:
    """Inverses of information matrices (C, F, F), Jacobi-scaled and lightly regularized so
    an undetermined parameter gets a huge variance instead of an error."""
    d = np.sqrt(np.maximum(np.einsum("cii->ci", S), 1e-300))
    M = S / (d[:, :, None] * d[:, None, :])
    M = M + 1e-12 * np.eye(S.shape[1])
    return np.linalg.inv(M) / (d[:, :, None] * d[:, None, :])


# --- the guidance ---------------------------------------------------------------------------
_WHERE = {"centre": "in the centre of the image", "top": "at the top of the image",
          "bottom": "at the bottom of the image", "left": "on the left of the image",
          "right": "on the right of the image"}
_EDGE_AWAY = {"left": "left edge", "right": "right edge", "up": "top edge", "down": "bottom edge"}


def _where(region: str) -> str:
    return _WHERE.get(region, f"in the {region} of the image")


def _how(direction: str, tilt_deg: float) -> str:
    if direction == "flat":
        return "flat, facing the camera"
    towards = {"left": "to the left", "right": "to the right", "up": "up", "down": "down"}
    return (f"tilted {tilt_deg:.0f}° {towards[direction]} "
            f"({_EDGE_AWAY[direction]} away from the camera)")


def _px(value: float) -> str:
    """Two significant figures below 10 px, one decimal above."""
    return f"{value:.2f}" if value < 10 else f"{value:.1f}"


def _planning_camera(camera: CameraModel) -> tuple[CameraModel, str | None]:
    """The camera to place candidates with, and why it is not the estimate.

    A distortion estimated from views that cover only part of the image may fold back
    beyond them (the radial polynomial turns over before the image corners): projecting
    candidates with it gives nonsense. Then the candidates are placed, and their
    Jacobians evaluated, with the distortion left out; the views taken so far keep it.
    """
    w, h = camera.image_size
    edge = camera.pixels_to_normalized(np.array([[-0.5, -0.5], [w - 0.5, -0.5],
                                                 [-0.5, h - 0.5], [w - 0.5, h - 0.5]]))
    reach = float(np.max(np.linalg.norm(edge, axis=1))) * 1.05
    k1, k2, _, _, k3 = camera.dist
    r = np.linspace(0.0, 4.0 * reach, 2000)
    r2 = r * r
    rd = r * (1.0 + r2 * (k1 + r2 * (k2 + r2 * k3)))
    past = np.flatnonzero(rd >= reach)
    if len(past) and np.all(np.diff(rd[: past[0] + 1]) > 0):
        return camera, None
    return camera.with_dist(np.zeros(5)), (
        "the distortion estimated so far folds back before the image corners (the views do "
        "not reach them yet); the candidates were placed without it")


def _nominal_camera(image_size: tuple[int, int]) -> CameraModel:
    w, h = image_size
    return CameraModel(float(w), float(w), (w - 1) / 2.0, (h - 1) / 2.0, 0.0, np.zeros(5),
                       (w, h))


def _poses_from_corners(camera: CameraModel, board: BoardSpec, corners: Sequence[np.ndarray]
                        ) -> tuple[list[np.ndarray], list[np.ndarray]]:
    obj = board.object_points()
    Rs, ts = [], []
    for uv in corners:
        uv = np.asarray(uv, float).reshape(-1, 2)
        ok = np.all(np.isfinite(uv), axis=1)
        if ok.sum() < _MIN_CORNERS_PER_VIEW:
            raise CourtsideError("a view has fewer than 4 corners; leave it out of the guidance")
        found, rvec, tvec = cv2.solvePnP(obj[ok], uv[ok], camera.K, camera.dist)
        if not found:
            raise CourtsideError("a view's board pose could not be estimated from its corners")
        Rs.append(rotation_from_rvec(rvec.ravel()))
        ts.append(tvec.ravel())
    return Rs, ts


def _make_candidates(camera: CameraModel, board: BoardSpec, placed, order, tilt_deg: float,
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


def _bootstrap(camera: CameraModel | None, board: BoardSpec, image_size: tuple[int, int],
               n_views: int, tilt_deg: float, fill: float) -> Guidance:
    cam = camera if camera is not None else _nominal_camera(image_size)
    k = n_views % len(BOOTSTRAP_SEQUENCE)
    wanted = list(BOOTSTRAP_SEQUENCE[k:] + BOOTSTRAP_SEQUENCE[:k])
    placed = _candidate_poses(cam, board, wanted, tilt_deg, fill)
    if not placed:
        raise CourtsideError(
            f"a {board.cols}x{board.rows} board does not fit whole in a {image_size[0]}x"
            f"{image_size[1]} image at any suggested size; check the board and image size")
    nan = float("nan")
    none = np.full(len(placed), nan)
    cands = _make_candidates(cam, board, placed, range(len(placed)), tilt_deg, none, none, none)
    first = cands[0]
    advice = (f"View {n_views + 1}: hold the board {_where(first.region)}, "
              f"{_how(first.direction, tilt_deg)}. At least {MIN_VIEWS} views are needed "
              "before the calibration can tell which view helps most.")
    return Guidance(cands, advice, n_views, nan, nan, nan, True)


def suggest_next_view(
    board: BoardSpec,
    image_size: tuple[int, int],
    *,
    camera: CameraModel | None = None,
    corners: Sequence[np.ndarray] = (),
    R_cam_board: Sequence[np.ndarray] | None = None,
    t_cam_board: Sequence[np.ndarray] | None = None,
    free: Sequence[str] = ("fx", "fy", "cx", "cy", *FULL_MODEL),
    sigma_px: float | None = None,
    weights: tuple[float, float] = (1.0, 1.0),
    tilt_deg: float = 30.0,
    fill: float = 0.4,
) -> Guidance:
    """Rank candidate next views by how much they would reduce the uncertainty of fx and cx.

    Parameters
    ----------
    board : BoardSpec
    image_size : tuple of int
        ``(width, height)``.
    camera : CameraModel, optional
        The current estimate; without it (or with fewer than 3 views) the fixed starting
        sequence is returned.
    corners : sequence of ndarray, shape (N, 2)
        The corners of each existing view, in :class:`BoardSpec` order; NaN rows (corners
        left out) do not count. Used to estimate the poses when they are not given.
    R_cam_board, t_cam_board : sequence of ndarray, shape (3, 3) and (3,), optional
        The current pose estimate of each view (a calibration's own).
    free : sequence of str
        The intrinsics the calibration estimates, from ``INTRINSIC_NAMES``.
    sigma_px : float, optional
        Standard deviation of the current reprojection residual (x and y together); 0.1 px
        when not given.
    weights : tuple of float
        ``(w_fx, w_cx)`` of the score (see the module notes).
    tilt_deg : float
        Tilt of the tilted candidates, degrees (25-35 works well).
    fill : float
        The board's longer side as a fraction of the image width, at most.

    Returns
    -------
    Guidance

    Raises
    ------
    CourtsideError
        Neither fx nor cx is estimated, or the board cannot be placed in the image.
    """
    unknown = set(free) - set(INTRINSIC_NAMES)
    if unknown:
        raise CourtsideError(f"unknown intrinsic names {sorted(unknown)}; use {INTRINSIC_NAMES}")
    if not (0.0 < fill <= 1.0 and 0.0 <= tilt_deg < 80.0):
        raise CourtsideError(f"need 0 < fill <= 1 and 0 <= tilt_deg < 80, got {fill}, {tilt_deg}")
    size = (int(image_size[0]), int(image_size[1]))
    n_views = len(R_cam_board) if R_cam_board is not None else len(corners)
    if camera is None or n_views < MIN_VIEWS:
        return _bootstrap(camera, board, size, n_views, tilt_deg, fill)
    if camera.image_size != size:
        camera = CameraModel(camera.fx, camera.fy, camera.cx, camera.cy, camera.skew,
                             camera.dist, size)
    free_idx = np.array([i for i, n in enumerate(INTRINSIC_NAMES) if n in free], int)
    names = [INTRINSIC_NAMES[i] for i in free_idx]
    w_fx = weights[0] if "fx" in names else 0.0
    w_cx = weights[1] if "cx" in names else 0.0
    if w_fx <= 0 and w_cx <= 0:
        raise CourtsideError("neither fx nor cx is estimated (or both weights are 0): "
                             "there is no uncertainty to reduce")
    i_fx = names.index("fx") if "fx" in names else 0
    i_cx = names.index("cx") if "cx" in names else 0
    if R_cam_board is None or t_cam_board is None:
        R_cam_board, t_cam_board = _poses_from_corners(camera, board, corners)
    R0 = np.asarray(R_cam_board, float).reshape(-1, 3, 3)
    t0 = np.asarray(t_cam_board, float).reshape(-1, 3)
    obj = board.object_points()
    if len(corners):
        masks = np.array([np.all(np.isfinite(np.asarray(c, float).reshape(-1, 2)), axis=1)
                          for c in corners], bool)
        if masks.shape != (len(R0), board.n_corners):
            raise CourtsideError(f"{len(corners)} corner sets for {len(R0)} poses, or not "
                                 f"{board.n_corners} corners each; give one per view")
    else:
        masks = np.ones((len(R0), board.n_corners), bool)
    usable = masks.sum(axis=1) >= _MIN_CORNERS_PER_VIEW
    J_i, J_p = _jacobians(camera, free_idx, R0[usable], t0[usable], obj)
    rows = np.repeat(masks[usable], 2, axis=1)[:, :, None]
    S0 = _reduced_information(J_i * rows, J_p * rows).sum(axis=0)

    wanted = [(region, d) for row in REGION_NAMES for region in row for d in TILT_DIRECTIONS]
    planner, note = _planning_camera(camera)
    placed = _candidate_poses(planner, board, wanted, tilt_deg, fill)
    if not placed:
        raise CourtsideError(f"the {board.cols}x{board.rows} board fits whole nowhere in the "
                             f"{size[0]}x{size[1]} image; use a smaller board")
    Rc = np.array([p[2] for p in placed])
    tc = np.array([p[3] for p in placed])
    Jc_i, Jc_p = _jacobians(planner, free_idx, Rc, tc, obj)
    S = np.concatenate([S0[None], S0[None] + _reduced_information(Jc_i, Jc_p)])
    cov = _covariances(S)
    sigma = DEFAULT_SIGMA_PX if sigma_px is None or not np.isfinite(sigma_px) else float(sigma_px)
    var_fx = cov[:, i_fx, i_fx] * sigma**2 if "fx" in names else np.zeros(len(S))
    var_cx = cov[:, i_cx, i_cx] * sigma**2 if "cx" in names else np.zeros(len(S))
    score = w_fx * var_fx / camera.fx**2 + w_cx * var_cx / size[0] ** 2
    gain = np.clip(1.0 - score[1:] / score[0], 0.0, 1.0) if score[0] > 0 else np.zeros(
        len(placed))
    s3fx, s3cx = 3.0 * np.sqrt(np.maximum(var_fx, 0)), 3.0 * np.sqrt(np.maximum(var_cx, 0))
    order = np.argsort(-gain, kind="stable")
    cands = _make_candidates(planner, board, placed, order, tilt_deg, s3fx[1:], s3cx[1:], gain)
    best = cands[0]
    advice = (f"Hold the board {_where(best.region)}, {_how(best.direction, tilt_deg)}: "
              f"fx ±{_px(s3fx[0])} → ±{_px(best.sigma3_fx)} px, "
              f"cx ±{_px(s3cx[0])} → ±{_px(best.sigma3_cx)} px (3 sigma)")
    if best.improvement < 0.05:
        advice += "; the calibration is already well constrained, more views help little"
    return Guidance(cands, advice, n_views, float(s3fx[0]), float(s3cx[0]), sigma, False,
                    (note,) if note else ())


def guidance_from_calibration(result: CalibrationResult, *, weights: tuple[float, float] = (
        1.0, 1.0), tilt_deg: float = 30.0, fill: float = 0.4) -> Guidance:
    """:func:`suggest_next_view` for the state of a finished calibration.

    The camera, the poses, the corners used (outliers left out), the estimated terms and
    the residual's standard deviation are taken from ``result``.
    """
    masks = [np.all(np.isfinite(r), axis=1) for r in result.residuals]
    corners = [np.where(m[:, None], c, np.nan) for c, m in zip(result.corners, masks,
                                                                strict=True)]
    res = np.concatenate([r[m] for r, m in zip(result.residuals, masks, strict=True)])
    sigma = float(np.std(res.ravel())) if res.size else None
    free = ("fx", "fy", "cx", "cy", *(("skew",) if result.sigma3.skew > 0 else ()),
            *result.estimated)
    return suggest_next_view(result.board, result.camera.image_size, camera=result.camera,
                             corners=corners, R_cam_board=result.R_cam_board,
                             t_cam_board=result.t_cam_board, free=free, sigma_px=sigma,
                             weights=weights, tilt_deg=tilt_deg, fill=fill)
