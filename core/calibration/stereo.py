"""Stereo calibration with a rig-consistency check.

Each camera is calibrated on its own first (:func:`~.pipeline.calibrate`). Then every pair
in which both cameras saw the board gives its own estimate of the relative pose
``x_r = R_i x_l + t_i``, with a covariance propagated from the two board poses. A rigid rig
gives the same pose in every pair, within that uncertainty; a camera knocked between shots,
an unsynchronized pair or a mismatched corner order does not. Pairs whose Mahalanobis
distance from the consensus exceeds the chi-square threshold ``FLAG_CHI2`` (6 degrees of
freedom, p = 1e-4) are flagged with the reason and left out of the final joint solve, which
refines ``R, t`` and the left board poses over the corners of both cameras with each
camera's own intrinsics, and gives ``R, t`` and the baseline with 3-sigma uncertainties that
include those of the intrinsics (from the joint problem's Jacobian with them free).

Because per-view covariances only know the corner noise, not model error, the distances are
first divided by a robust scale (their median over the chi-square median, when above 1), and
a flag also needs a deviation that matters: more than ``MIN_ROTATION_DEG`` of rotation or
``MIN_TRANSLATION_OF_BASELINE`` of the baseline in translation, and more than
``SPREAD_FACTOR`` times the median deviation over all pairs, so that a camera that moved
stands out against the scatter that every pair shows.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..board.detection import Detection
from ..board.spec import BoardSpec
from ..errors import CalibrationError, CourtsideError
from ..geometry.camera import CameraModel
from ..geometry.epipolar import essential_matrix, fundamental_matrix, symmetric_epipolar_distance
from ..geometry.rig import FlaggedPair, PosedCamera, Rig, StereoReport
from ..geometry.rotations import rotation_from_rvec, rvec_from_rotation
from ..progress import Cancelled, Progress, check, report, sub_progress
from . import lm
from .bundle_adjust import bundle_adjust, intrinsic_names
from .pipeline import calibrate
from .result import CalibrationResult

FLAG_CHI2 = 27.86  # chi-square, 6 dof, p = 1e-4
CHI2_6_MEDIAN = 5.348
# A flag also needs a deviation that matters: corner-detector bias (not in the covariance)
# makes tiny deviations "significant" on its own.
MIN_ROTATION_DEG = 0.2
MIN_TRANSLATION_OF_BASELINE = 0.03
SPREAD_FACTOR = 3.0


@dataclass(frozen=True)
class PairConsistency:
    """How one pair's own relative pose compares with the rig's."""

    pair: int
    rotation_deg: float
    translation_m: float
    mahalanobis: float  # sqrt of the (scaled) chi-square distance
    flagged: bool
    reason: str | None


@dataclass(frozen=True)
class StereoCalibration:
    """A calibrated pair: the rig, both cameras' calibrations and the consistency report."""

    rig: Rig
    left: CalibrationResult
    right: CalibrationResult
    pairs: tuple[PairConsistency, ...]
    R_right_left: np.ndarray
    t_right_left: np.ndarray
    covariance: np.ndarray  # (6, 6) of [rvec, t] of the relative pose
    E: np.ndarray
    F: np.ndarray


def _relative(rl, tl, rr, tr):
    Rl, Rr = rotation_from_rvec(rl), rotation_from_rvec(rr)
    R = Rr @ Rl.T
    return rvec_from_rotation(R), tr - R @ tl


def _relative_covariance(rl, tl, rr, tr, C_l, C_r) -> np.ndarray:
    """Propagate the two board-pose covariances to the relative pose (numeric Jacobian)."""
    x0 = np.concatenate([rl, tl, rr, tr])

    def f(x):
        rv, t = _relative(x[0:3], x[3:6], x[6:9], x[9:12])
        return np.concatenate([rv, t])

    y0 = f(x0)
    J = np.zeros((6, 12))
    for k in range(12):
        h = 1e-7 * max(1.0, abs(x0[k]))
        x = x0.copy()
        x[k] += h
        J[:, k] = (f(x) - y0) / h
    C = np.zeros((12, 12))
    C[:6, :6], C[6:, 6:] = C_l, C_r
    return J @ C @ J.T


def _pose_delta(rv_a, t_a, rv_b, t_b) -> np.ndarray:
    dR = rotation_from_rvec(rv_a) @ rotation_from_rvec(rv_b).T
    return np.concatenate([rvec_from_rotation(dR), t_a - t_b])


def _with(camera: CameraModel, names: Sequence[str], values: np.ndarray) -> CameraModel:
    vec = np.array([camera.fx, camera.fy, camera.cx, camera.cy, camera.skew, *camera.dist])
    order = intrinsic_names(camera.model)
    for n, v in zip(names, values, strict=True):
        vec[order.index(n)] = v
    return CameraModel(vec[0], vec[1], vec[2], vec[3], vec[4], vec[5:], camera.image_size,
                       camera.model)


def _get(camera: CameraModel, names: Sequence[str]) -> np.ndarray:
    vec = np.array([camera.fx, camera.fy, camera.cx, camera.cy, camera.skew, *camera.dist])
    order = intrinsic_names(camera.model)
    return np.array([vec[order.index(n)] for n in names])


def _solve_pairs(left, right, free_l, free_r, obj, uv_l, uv_r, m_l, m_r, use, consensus,
                 poses, max_iterations=100):
    """:func:`_joint_solve` over the pairs ``use``, started at ``consensus``."""
    return _joint_solve(left, right, free_l, free_r, obj, [uv_l[j] for j in use],
                        [uv_r[j] for j in use], [m_l[j] for j in use], [m_r[j] for j in use],
                        rotation_from_rvec(consensus[0]), consensus[1],
                        [(poses.R_cam_board[j], poses.t_cam_board[j]) for j in use],
                        max_iterations)


def _joint_solve(left: CameraModel, right: CameraModel, free_l, free_r, obj, uv_l, uv_r,
                 m_l, m_r, R0, t0, poses_l, max_iterations=100):
    """LM over ``[rvec_rl, t_rl]``, the left board poses and both cameras' free intrinsics
    (none, or those each camera's calibration estimated). ``max_iterations=0`` only
    evaluates the covariance at the start.

    Returns the solution vector (relative pose first), both cameras, the residuals (px) and
    the covariance of the parameters.
    """
    n = len(uv_l)
    nl, nr = len(free_l), len(free_r)
    o_l = 6 + 6 * n
    o_r = o_l + nl
    obs_l = [uv_l[i][m_l[i]] for i in range(n)]
    obs_r = [uv_r[i][m_r[i]] for i in range(n)]
    pts_l = [obj[m_l[i]] for i in range(n)]
    pts_r = [obj[m_r[i]] for i in range(n)]

    def cameras(x):
        return _with(left, free_l, x[o_l:o_r]), _with(right, free_r, x[o_r : o_r + nr])

    def residuals(x):
        cl, cr = cameras(x)
        Rrl = rotation_from_rvec(x[:3])
        trl = x[3:6]
        out = []
        for i in range(n):
            Rl = rotation_from_rvec(x[6 + 6 * i : 9 + 6 * i])
            tv = x[9 + 6 * i : 12 + 6 * i]
            out.append((cl.project(pts_l[i], Rl, tv) - obs_l[i]).ravel())
            out.append((cr.project(pts_r[i], Rrl @ Rl, Rrl @ tv + trl) - obs_r[i]).ravel())
        return np.concatenate(out)

    x0 = np.concatenate([rvec_from_rotation(R0), t0] + [np.concatenate(
        [rvec_from_rotation(R), t]) for R, t in poses_l] + [_get(left, free_l),
                                                            _get(right, free_r)])
    counts = [2 * len(a) + 2 * len(b) for a, b in zip(obs_l, obs_r, strict=True)]
    starts = np.concatenate([[0], np.cumsum(counts)])
    m = int(starts[-1])
    all_rows = np.arange(m)
    left_rows = np.concatenate([np.arange(starts[i], starts[i] + 2 * len(obs_l[i]))
                                for i in range(n)])
    right_rows = np.concatenate([np.arange(starts[i] + 2 * len(obs_l[i]), starts[i + 1])
                                 for i in range(n)])
    rows_of = ([all_rows] * 6 + [np.arange(starts[i], starts[i + 1]) for i in range(n)
                                 for _ in range(6)] + [left_rows] * nl + [right_rows] * nr)
    groups = ([np.array([k]) for k in range(6)] + [6 + 6 * np.arange(n) + k for k in range(6)]
              + [np.array([o_l + k]) for k in range(nl + nr)])

    def evaluate(x, want_jac):
        try:
            r = residuals(x)
        except CourtsideError:  # a step to non-physical intrinsics
            return None, None
        if not want_jac:
            return r, None
        return r, lm.grouped_jacobian(residuals, x, r, groups, rows_of)

    sol = lm.solve(evaluate, x0, tolerance=1e-12, max_iterations=max_iterations)
    if sol is None:
        raise CalibrationError("the stereo solve failed to start; check the pairs")
    sigma = float(np.std(sol.residuals))
    cl, cr = cameras(sol.x)
    return sol.x, cl, cr, sol.residuals, lm.covariance(sol.normal_matrix) * sigma**2


def _board_points(board: BoardSpec, *cals: CalibrationResult) -> np.ndarray:
    """The board's corners, shape (N, 3), bowed as the cameras' calibrations estimated it:
    one board, so one bow, the inverse-variance mean of the cameras' estimates."""
    obj = board.object_points()
    bows = [c for c in cals if c.warp is not None]
    if not bows:
        return obj
    # Weights from the centre bows' uncertainty (mean over the two axes) per camera.
    wt = np.array([1.0 / max(float(np.mean((c.warp_sigma3_m / 3.0) ** 2)), 1e-18)
                   for c in bows])
    coef = np.sum([w * c.warp.coefficients for w, c in zip(wt, bows, strict=True)], axis=0)
    return bows[0].warp.with_warp(coef / wt.sum()).apply(obj)


def stereo_calibrate(
    left_detections: Sequence[Detection],
    right_detections: Sequence[Detection],
    board: BoardSpec,
    left_size: tuple[int, int],
    right_size: tuple[int, int],
    *,
    method: str = "refined",
    left_images: Sequence[np.ndarray] | None = None,
    right_images: Sequence[np.ndarray] | None = None,
    fit_warp: bool | None = None,
    lens_model: str = "auto",
    progress: Progress | None = None,
    cancelled: Cancelled | None = None,
) -> StereoCalibration:
    """Calibrate both cameras, then the pair, and check that the rig stayed rigid.

    Parameters
    ----------
    left_detections, right_detections : sequence of Detection
        Pair ``i`` is ``(left_detections[i], right_detections[i])``, shot at one moment.
    board : BoardSpec
    left_size, right_size : tuple of int
        Image sizes ``(width, height)``.
    method : {"default", "refined"}
        The single-camera method for each camera.
    left_images, right_images : sequence of ndarray, optional
        Grayscale images, for the refined method's control-point refinement.
    fit_warp : bool, optional
        Estimate the board's bow (see :func:`calibrate`); the pair is then solved on the
        bowed corners, one bow for both cameras.
    lens_model : str
        Each camera's lens model (see :func:`calibrate`).

    Returns
    -------
    StereoCalibration

    Raises
    ------
    CalibrationError
        Different numbers of left and right images, or fewer than 3 pairs usable by both.
    """
    if len(left_detections) != len(right_detections):
        raise CalibrationError(
            f"{len(left_detections)} left images but {len(right_detections)} right images; "
            "stereo calibration needs the images in pairs shot at the same moment")
    report(progress, 0.0, "calibrating the left camera")
    cal_l = calibrate(left_detections, board, left_size, method=method, images=left_images,
                      fit_warp=fit_warp, lens_model=lens_model,
                      progress=sub_progress(progress, 0.0, 0.4),
                      cancelled=cancelled)
    cal_r = calibrate(right_detections, board, right_size, method=method, images=right_images,
                      fit_warp=fit_warp, lens_model=lens_model,
                      progress=sub_progress(progress, 0.4, 0.8),
                      cancelled=cancelled)
    check(cancelled)
    report(progress, 0.8, "solving the pair")
    obj = _board_points(board, cal_l, cal_r)
    idx_l = {v.image: k for k, v in enumerate(v for v in cal_l.views if v.used)}
    idx_r = {v.image: k for k, v in enumerate(v for v in cal_r.views if v.used)}
    pairs = [i for i in range(len(left_detections))
             if left_detections[i].image in idx_l and right_detections[i].image in idx_r]
    if len(pairs) < 3:
        raise CalibrationError(
            f"only {len(pairs)} pairs show the board in both cameras; at least 3 are needed")
    kl = [idx_l[left_detections[i].image] for i in pairs]
    kr = [idx_r[right_detections[i].image] for i in pairs]
    uv_l = [cal_l.corners[k] for k in kl]
    uv_r = [cal_r.corners[k] for k in kr]
    m_l = [np.all(np.isfinite(cal_l.residuals[k]), axis=1) for k in kl]
    m_r = [np.all(np.isfinite(cal_r.residuals[k]), axis=1) for k in kr]
    # Per-view pose covariances with the intrinsics held (poses-only LM).
    pl = bundle_adjust(cal_l.camera, [cal_l.R_cam_board[k] for k in kl],
                [cal_l.t_cam_board[k] for k in kl], [obj] * len(pairs), uv_l, free=(),
                masks=m_l)
    pr = bundle_adjust(cal_r.camera, [cal_r.R_cam_board[k] for k in kr],
                [cal_r.t_cam_board[k] for k in kr], [obj] * len(pairs), uv_r, free=(),
                masks=m_r)
    rel, covs = [], []
    for j in range(len(pairs)):
        rl, tl = rvec_from_rotation(pl.R_cam_board[j]), pl.t_cam_board[j]
        rr, tr = rvec_from_rotation(pr.R_cam_board[j]), pr.t_cam_board[j]
        rel.append(_relative(rl, tl, rr, tr))
        covs.append(_relative_covariance(rl, tl, rr, tr, pl.pose_covariance(j),
                                         pr.pose_covariance(j)))
    flagged = np.zeros(len(pairs), bool)
    consensus = _robust_consensus(rel)
    for _round in range(3):
        d2 = np.array([_mahalanobis2(rel[j], consensus, covs[j]) for j in range(len(pairs))])
        scale = max(1.0, float(np.median(d2)) / CHI2_6_MEDIAN)
        new_flag = _flags(rel, consensus, d2, scale)
        if new_flag.sum() > len(pairs) - 3:
            order = np.argsort(d2)
            new_flag = np.ones(len(pairs), bool)
            new_flag[order[:3]] = False
        if np.array_equal(new_flag, flagged) and _round > 0:
            break
        flagged = new_flag
        consensus = _weighted_consensus([rel[j] for j in range(len(pairs)) if not flagged[j]],
                                        [covs[j] for j in range(len(pairs)) if not flagged[j]])
    check(cancelled)
    report(progress, 0.9, "joint refinement of the pair")
    # The verdicts stand; deviations are reported against a joint solve over the rigid pairs
    # with the intrinsics held, as the per-pair poses were made. (Re-judging the pairs against
    # that solve would let an included outlier drag the rig towards the others and unmask
    # them one by one.)
    use = [j for j in range(len(pairs)) if not flagged[j]]
    x, cam_l, cam_r, r, _ = _solve_pairs(cal_l.camera, cal_r.camera, (), (), obj, uv_l, uv_r,
                                         m_l, m_r, use, consensus, pl)
    consensus = (x[:3], x[3:6])
    d2 = np.array([_mahalanobis2(rel[j], consensus, covs[j]) for j in range(len(pairs))])
    scale = max(1.0, float(np.median(d2[use])) / CHI2_6_MEDIAN)
    # The uncertainty of R and t includes the intrinsics': the covariance of the joint problem
    # with both cameras' estimated intrinsics free, at this solution. (Iterating that problem
    # too would let weakly determined terms trade against R on narrow captures.)
    check(cancelled)
    _, _, _, _, cov = _solve_pairs(
        cal_l.camera, cal_r.camera, ("fx", "fy", "cx", "cy", *cal_l.estimated),
        ("fx", "fy", "cx", "cy", *cal_r.estimated), obj, uv_l, uv_r, m_l, m_r, use,
        consensus, pl, max_iterations=0)
    R_rl, t_rl = rotation_from_rvec(x[:3]), x[3:6]
    cov_rel = cov[:6, :6]
    # Deviations are measured in the frame the per-pair poses were made in (intrinsics held).
    reports, flagged_pairs = [], []
    for j, i in enumerate(pairs):
        d = _pose_delta(rel[j][0], rel[j][1], consensus[0], consensus[1])
        ang = float(np.degrees(np.linalg.norm(d[:3])))
        dist = float(np.linalg.norm(d[3:]))
        maha = float(np.sqrt(d2[j] / scale))
        reason = None
        if flagged[j]:
            reason = _reason(ang, dist, maha)
            flagged_pairs.append(FlaggedPair(i, left_detections[i].image,
                                             right_detections[i].image, reason))
        reports.append(PairConsistency(i, ang, dist, maha, bool(flagged[j]), reason))
    # Quality figures over the pairs used.
    F = fundamental_matrix(cam_l, cam_r, R_rl, t_rl)
    epi = []
    for j in use:
        both = m_l[j] & m_r[j]
        ul = cam_l.undistort_pixels(uv_l[j][both])
        ur = cam_r.undistort_pixels(uv_r[j][both])
        epi.append(symmetric_epipolar_distance(F, ul, ur))
    rr = r.reshape(-1, 2)
    baseline = float(np.linalg.norm(t_rl))
    u = t_rl / baseline
    b3 = float(3.0 * np.sqrt(max(u @ cov_rel[3:, 3:] @ u, 0.0)))
    stereo = StereoReport(
        rms_px=float(np.sqrt(np.mean(np.sum(rr * rr, axis=1)))),
        epipolar_px=float(np.mean(np.concatenate(epi))),
        baseline_m=baseline, baseline_3sigma_m=b3, rigid=not flagged.any(),
        flagged_pairs=tuple(flagged_pairs),
        rotation_3sigma_rad=tuple(float(3 * np.sqrt(max(cov_rel[k, k], 0))) for k in range(3)),
        translation_3sigma_m=tuple(float(3 * np.sqrt(max(cov_rel[k, k], 0)))
                                   for k in range(3, 6)),
        pairs_used=len(use), relative_pose_cov=0.5 * (cov_rel + cov_rel.T))
    rig = Rig((PosedCamera("left", cam_l, np.eye(3), np.zeros(3)),
               PosedCamera("right", cam_r, R_rl, t_rl.copy())), "left", stereo)
    report(progress, 1.0, "stereo calibrated")
    return StereoCalibration(rig, cal_l, cal_r, tuple(reports), R_rl, t_rl.copy(), cov_rel,
                             essential_matrix(R_rl, t_rl), F)


def _flags(rel, ref, d2, scale) -> np.ndarray:
    """Pairs that deviate significantly *and* by a size that matters: more than the floors
    ``MIN_ROTATION_DEG`` / ``MIN_TRANSLATION_OF_BASELINE`` and more than ``SPREAD_FACTOR``
    times the median deviation of all pairs (the rig's own pair-to-pair scatter)."""
    base = max(float(np.linalg.norm(ref[1])), 1e-9)
    deltas = np.array([_pose_delta(r[0], r[1], ref[0], ref[1]) for r in rel])
    rot = np.degrees(np.linalg.norm(deltas[:, :3], axis=1))
    trans = np.linalg.norm(deltas[:, 3:], axis=1)
    rot_floor = max(MIN_ROTATION_DEG, SPREAD_FACTOR * float(np.median(rot)))
    trans_floor = max(MIN_TRANSLATION_OF_BASELINE * base, SPREAD_FACTOR * float(np.median(trans)))
    big = (rot > rot_floor) | (trans > trans_floor)
    return (np.asarray(d2) / scale > FLAG_CHI2) & big


def _mahalanobis2(rel, ref, cov) -> float:
    d = _pose_delta(rel[0], rel[1], ref[0], ref[1])
    try:
        return float(d @ np.linalg.solve(cov, d))
    except np.linalg.LinAlgError:
        return float(d @ np.linalg.pinv(cov) @ d)


def _robust_consensus(rel):
    """Element-wise median start (robust to a minority of bad pairs)."""
    rv = np.median(np.array([r[0] for r in rel]), axis=0)
    t = np.median(np.array([r[1] for r in rel]), axis=0)
    return rv, t


def _weighted_consensus(rel, covs):
    """Information-weighted mean of the pose estimates (linearized about their median)."""
    ref = _robust_consensus(rel)
    W = np.zeros((6, 6))
    b = np.zeros(6)
    for r, C in zip(rel, covs, strict=True):
        Ci = np.linalg.pinv(C)
        W += Ci
        b += Ci @ _pose_delta(r[0], r[1], ref[0], ref[1])
    d = np.linalg.solve(W, b)
    R = rotation_from_rvec(d[:3]) @ rotation_from_rvec(ref[0])
    return rvec_from_rotation(R), ref[1] + d[3:]


def _reason(ang: float, dist: float, maha: float) -> str:
    if ang > 90.0:
        return (f"relative pose turned by {ang:.0f} degrees: the corner order differs between "
                "the cameras (a symmetric board seen upside down?)")
    return (f"relative pose differs from the rig by {ang:.2f} degrees and {1000 * dist:.1f} mm "
            f"({maha:.1f} sigma): a camera moved, or the pair was not shot at one moment")
