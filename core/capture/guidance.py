"""Where to hold the board next: the image region and tilt that most reduce the
uncertainty of fx and cx.

The method is the linearized (Gauss-Newton) covariance the refinement reports
(:mod:`courtside.core.calibration.bundle_adjust`), evaluated before the view is taken. With
the current estimate of the camera and of every view's pose, the Jacobian ``J`` of the
reprojection residual is assembled analytically (each corner depends on the free intrinsics
and on the six pose terms of its own view; :mod:`.view_information`). The six pose terms of
every view are marginalized with a Schur complement, which leaves the information matrix of
the intrinsics alone,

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

Candidates (:mod:`.candidates`): the board centred in each cell of a 3 x 3 grid over the image,
flat or tilted by ``tilt_deg`` (30 degrees) to the left, right, up or down, its longer side about
``fill`` of the image width.

Before three views exist nothing can be predicted: the guidance is then a fixed
sequence (flat in the centre, then tilted in the corners), placed with the given camera or
a nominal one (focal length = image width, principal point at the centre).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from ..board.spec import BoardSpec
from ..calibration.bundle_adjust import intrinsic_names
from ..calibration.result import CalibrationResult
from ..errors import CourtsideError
from ..geometry.camera import CameraModel
from ..geometry.distortion import DEFAULT_MODEL, MODEL_TERMS
from ..geometry.rotations import rotation_from_rvec
from .candidates import REGION_NAMES, TILT_DIRECTIONS, Candidate, candidate_poses, make_candidates
from .view_information import covariances_from_information, reduced_information, view_jacobians

#: The fixed starting sequence: (region, tilt direction).
BOOTSTRAP_SEQUENCE = (("centre", "flat"), ("top left", "left"), ("bottom right", "down"),
                      ("top right", "right"), ("bottom left", "up"))
MIN_VIEWS = 3
DEFAULT_SIGMA_PX = 0.1
_MIN_CORNERS_PER_VIEW = 4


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
    r = np.linspace(0.0, 4.0 * reach, 2000)
    rd = np.linalg.norm(camera.distort(np.column_stack([r, np.zeros_like(r)])), axis=1)
    past = np.flatnonzero(rd >= reach)
    if len(past) and np.all(np.diff(rd[: past[0] + 1]) > 0):
        return camera, None
    return camera.with_dist(np.zeros_like(camera.dist)), (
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
        found, rvec, tvec = cv2.solvePnP(obj[ok], *camera.opencv_points(uv[ok]))
        if not found:
            raise CourtsideError("a view's board pose could not be estimated from its corners")
        Rs.append(rotation_from_rvec(rvec.ravel()))
        ts.append(tvec.ravel())
    return Rs, ts


def _bootstrap(camera: CameraModel | None, board: BoardSpec, image_size: tuple[int, int],
               n_views: int, tilt_deg: float, fill: float) -> Guidance:
    cam = camera if camera is not None else _nominal_camera(image_size)
    k = n_views % len(BOOTSTRAP_SEQUENCE)
    wanted = list(BOOTSTRAP_SEQUENCE[k:] + BOOTSTRAP_SEQUENCE[:k])
    placed = candidate_poses(cam, board, wanted, tilt_deg, fill)
    if not placed:
        raise CourtsideError(
            f"a {board.cols}x{board.rows} board does not fit whole in a {image_size[0]}x"
            f"{image_size[1]} image at any suggested size; check the board and image size")
    nan = float("nan")
    none = np.full(len(placed), nan)
    cands = make_candidates(cam, board, placed, range(len(placed)), tilt_deg, none, none, none)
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
    free: Sequence[str] | None = None,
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
        The intrinsics the calibration estimates, from the lens model's
        :func:`~courtside.core.calibration.bundle_adjust.intrinsic_names` (by default fx,
        fy, cx, cy and all the model's distortion terms).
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
    model = camera.model if camera is not None else DEFAULT_MODEL
    known = intrinsic_names(model)
    if free is None:
        free = ("fx", "fy", "cx", "cy", *MODEL_TERMS[model])
    unknown = set(free) - set(known)
    if unknown:
        raise CourtsideError(f"unknown intrinsic names {sorted(unknown)}; use {known}")
    if not (0.0 < fill <= 1.0 and 0.0 <= tilt_deg < 80.0):
        raise CourtsideError(f"need 0 < fill <= 1 and 0 <= tilt_deg < 80, got {fill}, {tilt_deg}")
    size = (int(image_size[0]), int(image_size[1]))
    n_views = len(R_cam_board) if R_cam_board is not None else len(corners)
    if camera is None or n_views < MIN_VIEWS:
        return _bootstrap(camera, board, size, n_views, tilt_deg, fill)
    if camera.image_size != size:
        camera = dataclasses.replace(camera, image_size=size)
    free_idx = np.array([i for i, n in enumerate(known) if n in free], int)
    names = [known[i] for i in free_idx]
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
    J_i, J_p = view_jacobians(camera, free_idx, R0[usable], t0[usable], obj)
    rows = np.repeat(masks[usable], 2, axis=1)[:, :, None]
    S0 = reduced_information(J_i * rows, J_p * rows).sum(axis=0)

    wanted = [(region, d) for row in REGION_NAMES for region in row for d in TILT_DIRECTIONS]
    planner, note = _planning_camera(camera)
    placed = candidate_poses(planner, board, wanted, tilt_deg, fill)
    if not placed:
        raise CourtsideError(f"the {board.cols}x{board.rows} board fits whole nowhere in the "
                             f"{size[0]}x{size[1]} image; use a smaller board")
    Rc = np.array([p[2] for p in placed])
    tc = np.array([p[3] for p in placed])
    Jc_i, Jc_p = view_jacobians(planner, free_idx, Rc, tc, obj)
    S = np.concatenate([S0[None], S0[None] + reduced_information(Jc_i, Jc_p)])
    cov = covariances_from_information(S)
    sigma = DEFAULT_SIGMA_PX if sigma_px is None or not np.isfinite(sigma_px) else float(sigma_px)
    var_fx = cov[:, i_fx, i_fx] * sigma**2 if "fx" in names else np.zeros(len(S))
    var_cx = cov[:, i_cx, i_cx] * sigma**2 if "cx" in names else np.zeros(len(S))
    score = w_fx * var_fx / camera.fx**2 + w_cx * var_cx / size[0] ** 2
    gain = np.clip(1.0 - score[1:] / score[0], 0.0, 1.0) if score[0] > 0 else np.zeros(
        len(placed))
    s3fx, s3cx = 3.0 * np.sqrt(np.maximum(var_fx, 0)), 3.0 * np.sqrt(np.maximum(var_cx, 0))
    order = np.argsort(-gain, kind="stable")
    cands = make_candidates(planner, board, placed, order, tilt_deg, s3fx[1:], s3cx[1:], gain)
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
