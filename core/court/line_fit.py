"""Refine a camera's court pose on the painted lines of one image, and measure their widths.

A start pose (from a few clicked keypoints, or from :mod:`courtside.core.court.court_finder`)
places the ITF model in the image to within some pixels. The fit then alternates, coarse to
fine:

1. sample the visible edges of the model's lines (:func:`line_edges.edge_samples`);
2. measure, along each sample's image normal, where the intensity step from the court to
   the paint really is (:func:`line_edges.measure_steps`; thin lines at their centre);
3. minimize, over the camera pose ``(R_cam_court, t_cam_court)``, the width of every line
   and optionally the lens distortion, the distance along the normal between each measured
   point and the projected model edge, in pixels, with a robust (soft L1) loss so that a
   player, a shadow or a worn patch does not pull the pose; Gaussian priors keep the line
   widths near the ITF values and the distortion near the checkerboard calibration's.

The search along the normals narrows at each stage (16, 8, 4, 3 then 2 px), so a start
several pixels off is pulled in without locking onto a neighbouring line; the last two
stages fit each profile across its whole line
(:func:`courtside.core.court.line_profile.fit_line_profiles`), which removes the bias the
blur of a thin line puts on its edges.

The pose covariance is the inverse information of the final fit, with the measurement noise
estimated from its own residuals (robustly) and each edge's weight reduced by the
correlation of its residuals along it (a variance inflation factor ``(1 + rho) / (1 - rho)``
from the lag-one autocorrelation ``rho``): neighbouring samples of one painted edge share
its paint's wobble and do not count as independent. The uncertainty of the intrinsics, when
given, is propagated into it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..errors import CourtsideError
from ..geometry.camera import CameraModel
from ..progress import Cancelled, Progress, check, report
from .edge_measurement import luminance, measure_steps
from .line_edges import EdgeSamples, edge_samples, fitted_geometry
from .line_problem import LineProblem, Observations, intrinsic_terms
from .model import court_lines

#: The coarse-to-fine stages: (search range along the normal, derivative smoothing), px.
STAGES: tuple[tuple[float, float], ...] = ((16.0, 2.0), (8.0, 1.2), (4.0, 0.8), (3.0, 0.5),
                                           (2.0, 0.5))
#: Prior on each line's width (mean, std), metres. ITF: baselines up to 10 cm, other lines
#: 5 cm (at least 2.5 cm).
BASELINE_WIDTH_PRIOR = (0.075, 0.02)
LINE_WIDTH_PRIOR = (0.05, 0.008)
#: Fewer measured edge points than this and the camera cannot be posed on the lines.
MIN_EDGE_POINTS = 60
#: At the end, at least this share of the model's visible edge points must be found, with a
#: robust scatter of at most MAX_NOISE_PX: otherwise what was fitted is not a court.
MIN_FOUND_SHARE = 0.3
MAX_NOISE_PX = 0.6
#: Line name -> its index in :func:`court_lines`.
COURT_INDEX = {ln.name: k for k, ln in enumerate(court_lines())}


class LineFitError(CourtsideError):
    """The lines could not be found, or do not pose the camera."""


@dataclass(frozen=True)
class LineReport:
    """One painted line as the fit saw it.

    Attributes
    ----------
    edge_points : int
        Measured points on its edges (or its centre) kept by the fit.
    rms_px : float
        Their rms distance to the fitted model, pixels (NaN without points).
    width_m : float
        Its fitted width.
    width_3sigma_m : float
        Three standard deviations of that width.
    width_measured : bool
        Whether both of its edges were measured. Otherwise the line was seen at its centre
        only (too thin in the image for two edges, or one edge hidden): its width then
        follows from where that centre lies given the pose and the ITF prior, and is not a
        measurement of the paint.
    """

    edge_points: int
    rms_px: float
    width_m: float
    width_3sigma_m: float
    width_measured: bool


@dataclass(frozen=True)
class FittedEdges:
    """The measured edge points of the final fit, for drawing.

    Attributes
    ----------
    uv : ndarray, shape (M, 2)
        Measured points, distorted pixels.
    residual_px : ndarray, shape (M,)
        Signed distance to the fitted model edge along its normal, pixels.
    line : ndarray of int, shape (M,)
        Index into :func:`courtside.core.court.model.court_lines`.
    inlier : ndarray of bool, shape (M,)
        Whether the robust fit kept the point (within 3 sigma).
    """

    uv: np.ndarray
    residual_px: np.ndarray
    line: np.ndarray
    inlier: np.ndarray


@dataclass(frozen=True)
class LineFit:
    """A camera posed on the court's painted lines.

    Attributes
    ----------
    camera : CameraModel
        The camera, its principal point and distortion refined when asked for.
    R_cam_court : ndarray, shape (3, 3)
    t_cam_court : ndarray, shape (3,)
    pose_cov : ndarray, shape (6, 6)
        Covariance of the pose: a small rotation ``r`` (radians) with
        ``R_cam_court = exp([r]x) @ R_hat``, then ``t_cam_court`` (metres).
    edge_rms_px : float
        RMS distance of the kept edge points to the fitted model.
    noise_px : float
        The robust std of the edge measurements.
    lines : dict of str to LineReport
        Every fitted line, seen or not (unseen ones have no points and the prior width).
    edges : FittedEdges
    camera_cov : ndarray or None
        Covariance of the refined intrinsics, in the order of ``refined``.
    refined : tuple of str
        The intrinsics refined (``"cx", "cy", "k1", "k2"``), none by default.
    pose_from_intrinsics : ndarray, shape (6, 4 + M), or None
        The pose's first-order response to one sigma of each intrinsic the fit held fixed
        (``fx, fy, cx, cy`` and the distortion terms; zero columns for the refined ones), when
        their sigmas were given: its product with its transpose is the part of
        :attr:`pose_cov` they contribute. The fit moves the pose to keep the court where the
        lines are seen, so an error of the intrinsics and the pose error it causes largely
        cancel on the court; whoever propagates both must move them together.
    intrinsics_sigma : ndarray, shape (4 + M,), or None
        The sigmas :attr:`pose_from_intrinsics` is per (zero for the refined terms).
    """

    camera: CameraModel
    R_cam_court: np.ndarray
    t_cam_court: np.ndarray
    pose_cov: np.ndarray
    edge_rms_px: float
    noise_px: float
    lines: dict[str, LineReport]
    edges: FittedEdges
    camera_cov: np.ndarray | None = None
    refined: tuple[str, ...] = ()
    pose_from_intrinsics: np.ndarray | None = None
    intrinsics_sigma: np.ndarray | None = None

    @property
    def position_m(self) -> np.ndarray:
        """The camera's centre in the court frame, shape (3,)."""
        return -self.R_cam_court.T @ self.t_cam_court

    def position_cov(self) -> np.ndarray:
        """Covariance of :attr:`position_m`, shape (3, 3), from :attr:`pose_cov`."""
        return position_covariance(self.R_cam_court, self.t_cam_court, self.pose_cov)


def position_covariance(R_cam_court: np.ndarray, t_cam_court: np.ndarray,
                        pose_cov: np.ndarray) -> np.ndarray:
    """Covariance of the camera centre ``c = -R^T t`` from the pose covariance, shape (3, 3).

    With ``R = exp([r]x) R_hat``, to first order ``dc = -R^T [t]x dr - R^T dt``: the
    Jacobian is ``[-R^T [t]x, -R^T]``.
    """
    t = np.asarray(t_cam_court, float)
    tx = np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]])
    J = np.hstack([-R_cam_court.T @ tx, -R_cam_court.T])
    return J @ pose_cov @ J.T


def width_prior(name: str) -> tuple[float, float]:
    """The (mean, std) prior of a line's width, metres."""
    return BASELINE_WIDTH_PRIOR if name.endswith("baseline") else LINE_WIDTH_PRIOR


def _robust_std(r: np.ndarray) -> float:
    """1.4826 times the median absolute deviation: the std of the Gaussian core."""
    return 1.4826 * float(np.median(np.abs(r - np.median(r))))


def _variance_inflation(residual: np.ndarray, edge: np.ndarray) -> np.ndarray:
    """Per sample, ``(1 + rho) / (1 - rho)`` of its edge's lag-one residual correlation."""
    vif = np.ones(residual.size)
    for e in np.unique(edge):
        idx = np.flatnonzero(edge == e)
        if idx.size < 8:
            continue
        r = residual[idx] - np.mean(residual[idx])
        den = float(np.dot(r, r))
        rho = float(np.dot(r[:-1], r[1:])) / den if den > 0 else 0.0
        rho = min(max(rho, 0.0), 0.95)
        vif[idx] = (1 + rho) / (1 - rho)
    return vif


def refine_on_lines(camera: CameraModel, image: np.ndarray, R_cam_court: np.ndarray,
                    t_cam_court: np.ndarray, *, refine_distortion: bool = False,
                    refine_principal_point: bool = False,
                    intrinsics_sigma: np.ndarray | None = None, court: str = "doubles",
                    progress: Progress | None = None,
                    cancelled: Cancelled | None = None) -> LineFit:
    """Refine a camera's court pose on the painted lines of an image.

    Parameters
    ----------
    camera : CameraModel
        The calibrated camera; ``image`` must have its ``image_size``.
    image : ndarray, shape (H, W, 3) or (H, W)
        A frame of the court, BGR or grayscale, uint8.
    R_cam_court : ndarray, shape (3, 3)
    t_cam_court : ndarray, shape (3,)
        The start pose, ``x_cam = R_cam_court @ x_court + t_cam_court``.
    refine_distortion : bool
        Also refine ``k1`` and ``k2``, with the calibration as their prior.
    refine_principal_point : bool
        Also refine ``cx`` and ``cy``, with the calibration as their prior: a plane seen in
        perspective fixes the principal point of a camera of known focal length (the
        constraints of Zhang's method, one view), and a principal point off by ``d`` px
        turns the camera by ``d / f`` rad.
    intrinsics_sigma : ndarray, shape (4 + M,), optional
        Std of ``fx, fy, cx, cy`` and the distortion terms from the calibration: the priors of the
        terms refined, and propagated into :attr:`LineFit.pose_cov` for the others. Without
        it the priors are 2 px for ``cx, cy`` and 0.02 for ``k1, k2``.
    court : {"doubles", "singles"}
        Which lines are painted (:func:`line_edges.fitted_geometry`).
    progress, cancelled : callables, optional

    Returns
    -------
    LineFit

    Raises
    ------
    LineFitError
        Too few line edges found near the start pose, or the lines seen do not fix the
        pose (the message says which lines the camera would need).
    CourtsideError
        An image whose size differs from the camera's.
    """
    img = np.asarray(image)
    h, w = img.shape[:2]
    if (w, h) != tuple(camera.image_size):
        raise CourtsideError(f"the court image is {w}x{h} but the camera was calibrated at "
                             f"{camera.image_size[0]}x{camera.image_size[1]}; use a frame "
                             "from this camera at its calibrated resolution")
    gray = luminance(img)
    geometry = fitted_geometry(court)
    terms = ((2, 3) if refine_principal_point else ()) + ((4, 5) if refine_distortion else ())
    sigma = np.asarray(intrinsics_sigma, float) if intrinsics_sigma is not None else \
        np.concatenate([[0.0, 0.0, 2.0, 2.0, 0.02, 0.02], np.zeros(len(camera.dist) - 2)])
    prior = np.array([width_prior(g.name) for g in geometry])
    problem = LineProblem(camera, np.asarray(R_cam_court, float), geometry, prior, terms,
                          np.maximum(sigma[list(terms)], 1e-9) if terms else None)
    p = problem.start(t_cam_court)
    obs = None
    for k, (search, smooth) in enumerate(STAGES):
        check(cancelled)
        report(progress, k / (len(STAGES) + 1), f"fitting the lines ({search:g} px search)")
        problem, p = problem.rebased(p)
        cam, R, t, widths = problem.unpack(p)
        cand = edge_samples(cam, R, t, widths, geometry=geometry)
        if len(cand) == 0:
            raise LineFitError("no court line is in view at the start pose; check the clicked "
                               "keypoints and their names")
        if k == 0:      # before anything moves: can what is in view pose the camera at all?
            _check_lines_seen(problem, cand, np.ones(len(cand), bool))
        uv, normal, width_px = problem.predict(p, cand)
        meas = measure_steps(gray, uv, normal, cand.kind, width_px, search_px=search,
                             smooth_px=smooth, profile_fit=k >= len(STAGES) - 2)
        if meas.found.sum() < MIN_EDGE_POINTS:
            raise LineFitError(
                f"the court's lines were not found near the start pose ({int(meas.found.sum())}"
                f" of {len(cand)} edge points); check that the image is a frame of this "
                "camera and the clicked keypoints are on the keypoints they are named for")
        f = meas.found
        obs = Observations(cand.subset(f), meas.uv[f], normal[f], np.ones(int(f.sum())))
        fit = least_squares(problem.residuals, p, jac=problem.jacobian, args=(obs,),
                            loss="soft_l1", f_scale=max(1.0, search / 4.0), x_scale="jac",
                            max_nfev=100, tr_solver="lsmr")
        p = fit.x
    report(progress, len(STAGES) / (len(STAGES) + 1), "estimating the uncertainty")
    return _finish(problem, p, obs, intrinsics_sigma, len(cand))


def _finish(problem: LineProblem, p: np.ndarray, obs: Observations,
            intrinsics_sigma: np.ndarray | None, candidates: int) -> LineFit:
    M = len(obs.samples)
    res = problem.residuals(p, obs)[:M]
    noise = max(_robust_std(res), 0.02)
    share = M / max(candidates, 1)
    if share < MIN_FOUND_SHARE or noise > MAX_NOISE_PX:
        raise LineFitError(
            f"the court's lines were not found near the start pose: {100 * share:.0f}% of the "
            f"model's edge points were found, scattered by {noise:.2f} px (a court's painted "
            f"edges give over {100 * MIN_FOUND_SHARE:.0f}% within {MAX_NOISE_PX:g} px); "
            "check that the image is a frame of this camera and the clicked keypoints are on "
            "the keypoints they are named for")
    # each edge's own noise (a thin, distant line is measured less well than a near one)
    edge_noise = np.full(M, noise)
    for e in np.unique(obs.samples.edge):
        on = obs.samples.edge == e
        if on.sum() >= 12:
            edge_noise[on] = max(_robust_std(res[on]), 0.5 * noise, 0.02)
    used = np.abs(res) <= 3.0 * edge_noise
    # a last fit on the inliers, weighted by their noise and the correlation along each edge
    keep = obs.samples.subset(used)
    vif = _variance_inflation(res[used], keep.edge)
    kept = Observations(keep, obs.uv[used], obs.normal[used],
                        1.0 / (edge_noise[used] * np.sqrt(vif)))
    fit = least_squares(problem.residuals, p, jac=problem.jacobian, args=(kept,),
                        method="lm", x_scale="jac")
    p = fit.x
    res = problem.residuals(p, obs)[:M]
    inlier = np.abs(res) <= 3.0 * edge_noise
    J = problem.jacobian(p, kept)
    try:
        cov = np.linalg.inv(J.T @ J)
    except np.linalg.LinAlgError:
        cov = np.full((J.shape[1], J.shape[1]), np.inf)
    cam, R, t, widths = problem.unpack(p)
    samples = obs.samples
    _check_posed(problem, samples, inlier, cov)
    pose_cov = cov[:6, :6]
    response = sigma_used = None
    if intrinsics_sigma is not None:
        response = _intrinsics_part(problem, p, kept, J, cov,
                                    np.asarray(intrinsics_sigma, float))
        pose_cov = pose_cov + response @ response.T
        sigma_used = np.where(np.any(response != 0, axis=0),
                              np.asarray(intrinsics_sigma, float), 0.0)
    lines: dict[str, LineReport] = {}
    for i, g in enumerate(problem.geometry):
        on = (samples.line == i) & inlier
        n = int(on.sum())
        edge_on = on & (samples.kind == 0)
        both = all(np.sum(edge_on & np.isclose(samples.offset, o)) >= 10 for o in g.offsets())
        sd = math.sqrt(max(cov[6 + i, 6 + i], 0.0))
        lines[g.name] = LineReport(n, float(np.sqrt(np.mean(res[on] ** 2))) if n else math.nan,
                                   float(widths[i]), 3.0 * sd, bool(both))
    to_court = np.array([COURT_INDEX[g.name] for g in problem.geometry])
    edges = FittedEdges(obs.uv, res, to_court[samples.line], inlier)
    camera_cov = cov[6 + problem.L:, 6 + problem.L:] if problem.camera_terms else None
    return LineFit(cam, R, t, 0.5 * (pose_cov + pose_cov.T),
                   float(np.sqrt(np.mean(res[inlier] ** 2))), noise, lines, edges, camera_cov,
                   tuple(intrinsic_terms(cam)[k] for k in problem.camera_terms), response,
                   sigma_used)


def _intrinsics_part(problem: LineProblem, p: np.ndarray, obs: Observations, J: np.ndarray,
                     cov: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """The pose's response to one sigma of each fixed intrinsic, shape (6, 4 + M) (zero
    columns for the refined and the exact ones); the covariance it adds is ``S S^T``.

    The solution moves by ``dp = -(J^T J)^-1 J^T J_k dk`` for a change ``dk`` of the fixed
    intrinsics; ``J_k`` is found by central differences.
    """
    cam0 = problem.camera
    base = cam0.intrinsics_vector()
    if sigma.shape != base.shape:
        raise ValueError(f"intrinsics_sigma must have {len(base)} terms (fx, fy, cx, cy and "
                         f"the {cam0.model} model's), got shape {sigma.shape}")
    free = [k for k in range(len(base)) if sigma[k] > 0 and k not in problem.camera_terms]
    cols = []
    for k in free:
        h = max(1e-3 * sigma[k], 1e-9)
        out = []
        for sgn in (1.0, -1.0):
            v = base.copy()
            v[k] += sgn * h
            cam = cam0.with_intrinsics(v)
            trial = LineProblem(cam, problem.R_ref, problem.geometry, problem.prior,
                                problem.camera_terms, problem.camera_sigma)
            trial.camera0 = problem.camera0
            out.append(trial.residuals(p, obs))
        cols.append((out[0] - out[1]) / (2 * h))
    out = np.zeros((6, len(base)))
    if cols:
        S = -cov @ (J.T @ np.column_stack(cols))                # (P, K)
        out[:, free] = S[:6] * sigma[free][None, :]
    return out


def _check_posed(problem: LineProblem, samples: EdgeSamples, inlier: np.ndarray,
                 cov: np.ndarray) -> None:
    """Refuse a pose the lines seen leave loose, naming the lines the camera would need."""
    block = cov[:6, :6]
    finite = bool(np.all(np.isfinite(block)))
    eig = np.linalg.eigvalsh(0.5 * (block + block.T)) if finite else np.full(6, np.inf)
    sd = np.sqrt(np.abs(np.diag(block))) if finite else np.full(6, np.inf)
    loose = not finite or eig.min() < -1e-9 * abs(eig.max()) or \
        sd[:3].max() > math.radians(0.5) or \
        sd[3:].max() > 0.5
    _check_lines_seen(problem, samples, inlier, loose)


def _check_lines_seen(problem: LineProblem, samples: EdgeSamples, keep: np.ndarray,
                      loose: bool = False) -> None:
    """Refuse when the lines seen cannot fix a pose (or the fit left it ``loose``): at least
    one line across the court (constant ``x``) and two along it (constant ``y``)."""
    seen = {int(i) for i in np.unique(samples.line[keep])
            if np.sum((samples.line == i) & keep) >= 15}
    across = sorted(problem.geometry[i].name for i in seen if problem.geometry[i].axis == "x")
    along = sorted(problem.geometry[i].name for i in seen if problem.geometry[i].axis == "y")
    if len(across) >= 1 and len(along) >= 2 and not loose:
        return
    seen_txt = ", ".join(sorted(across + along)) or "no line"
    raise LineFitError(
        f"the camera sees too little of the court to be posed on its lines (it sees "
        f"{seen_txt}); it needs at least one line across the court (a baseline or a service "
        "line) and two along it (sidelines or the centre service line), for instance the "
        "near baseline, both singles sidelines and the centre service line: aim the camera "
        "so that the near half of the court is in view")
