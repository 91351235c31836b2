"""Find the court in one image of a calibrated camera, with no clicks.

The method is Farin, Krabbe, de With and Effelsberg's ("Robust camera calibration for sport
videos using court models", SPIE 2004; Farin et al., "Fast camera calibration for the analysis
of sport sequences", ICME 2005), made use of the known intrinsics:

1. white line pixels and straight line candidates (:mod:`.line_pixels`), in undistorted pixels;
2. the candidates split into the court's two directions: with ``K`` known, an image line ``l``
   is the plane through the camera centre with normal ``K^T l``, and the lines of one ground
   direction ``d`` are the planes that contain ``d``. The two directions found are those that
   gather the most line support and are perpendicular (paper: horizontal and vertical lines);
3. for every 2 candidates of one direction and 2 of the other, and every assignment of them to
   2 model lines across the court (baselines, service lines: constant ``x``) and 2 along it
   (sidelines, centre service line: constant ``y``), the homography of the four intersections
   (model ground -> undistorted pixels, paper section 4.1). A homography is dropped when it
   does not decompose with the known ``K`` into a rotation (``H ~ K [r1 r2 t]`` with
   ``|r1| = |r2|``, ``r1 . r2 = 0``) or puts the camera below 0.5 m or beyond reason;
4. each remaining hypothesis is scored by the image length of the projected model lines that
   lie on white line pixels minus half the length that does not (paper section 4.2), through
   the lens model (:mod:`.line_support`);
5. the best few are decomposed into a pose (rotation orthonormalized by SVD) and polished by a
   robust least-squares fit of the line-centre points to the projected model lines; the best
   polished pose is the result.

Matching uses each painted line's centre line (:func:`.line_support.court_centre_lines`).

The court is symmetric under a half turn about the vertical axis through its centre, so every
image of it has two poses. :func:`find_court` returns the one whose camera sees more of the near
half (``x < 0``): the image length of the visible model lines is centred on the near half. For
a camera behind the near baseline, or along a sideline looking at the near half, this is the
camera on the near side; a camera that mainly sees the far half must be registered by clicks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import CourtsideError, ImageError
from ..geometry.camera import CameraModel
from ..geometry.rotations import nearest_rotation, rotation_angle
from ..progress import Cancelled, Progress, check, report
from .line_pixels import detect_line_pixels, group_by_direction, line_candidates
from .line_support import (
    LineEvidence,
    ModelLine,
    court_centre_lines,
    farin_score,
    fit_pose_to_line_points,
    homography,
    sample_lines,
)

MIN_SCORE = 0.5                # a court's lines are at least this much on white pixels
MAX_PER_DIRECTION = 10         # strongest candidates of each direction that are matched
SPARSE_SPACING_M = 1.0         # model line samples while scoring every hypothesis
COARSE_SPACING_M = 0.25        # ... when rescoring the best RESCORED of them
FINE_SPACING_M = 0.1           # ... and when polishing and judging the result
COARSE_TOLERANCE_PX = 4.0      # a sample within this of a line pixel is on white
FINE_TOLERANCE_PX = 2.0
MAX_LOG_ASPECT = 0.25          # |log(|r1| / |r2|)| of K^-1 H for a real rotation
MAX_COS_R1_R2 = 0.25           # |cos| of the angle between r1 and r2
MIN_HEIGHT_M = 0.5
MAX_DISTANCE_M = 150.0
RESCORED = 300
TOP_HYPOTHESES = 6             # distinct hypotheses polished
CHUNK = 2000                   # hypotheses scored at once
#: The court's symmetry: a half turn about its vertical axis, ``R @ HALF_TURN`` is the other pose.
HALF_TURN = np.diag([-1.0, -1.0, 1.0])


class CourtNotFoundError(CourtsideError):
    """The court's lines were not found in an image."""


@dataclass(frozen=True)
class CourtDetection:
    """A court found in an image with no clicks.

    Attributes
    ----------
    R_cam_court : ndarray, shape (3, 3)
    t_cam_court : ndarray, shape (3,)
        ``x_cam = R_cam_court @ x_court + t_cam_court``.
    homography : ndarray, shape (3, 3)
        Court ground ``(x, y, 1)`` to undistorted pixels ``(u, v, 1)``: ``K [r1 r2 t]``.
    score : float
        Fraction of the image length of the visible model lines that lies on white line
        pixels (0 to 1).
    visible_lines : tuple of str
        The model lines in view and found on white pixels, by :func:`~.model.court_lines` name.
    candidates : int
        Straight line candidates found in the image.
    """

    R_cam_court: np.ndarray
    t_cam_court: np.ndarray
    homography: np.ndarray
    score: float
    visible_lines: tuple[str, ...]
    candidates: int


def _square_to_quads(p00, p10, p11, p01) -> np.ndarray:
    """Homographies of the unit square onto quadrilaterals (Heckbert 1989), each (N, 2) ->
    (N, 3, 3), mapping ``(0,0), (1,0), (1,1), (0,1)`` to ``p00, p10, p11, p01``."""
    (x0, y0), (x1, y1), (x2, y2), (x3, y3) = (q.T for q in (p00, p10, p11, p01))
    sx, sy = x0 - x1 + x2 - x3, y0 - y1 + y2 - y3
    dx1, dx2, dy1, dy2 = x1 - x2, x3 - x2, y1 - y2, y3 - y2
    den = dx1 * dy2 - dx2 * dy1
    den = np.where(np.abs(den) < 1e-12, 1e-12, den)
    g = (sx * dy2 - dx2 * sy) / den
    h = (dx1 * sy - sx * dy1) / den
    H = np.empty((len(x0), 3, 3))
    H[:, 0] = np.stack([x1 - x0 + g * x1, x3 - x0 + h * x3, x0], axis=1)
    H[:, 1] = np.stack([y1 - y0 + g * y1, y3 - y0 + h * y3, y0], axis=1)
    H[:, 2] = np.stack([g, h, np.ones_like(g)], axis=1)
    return H


def _rectangles_to_square(across: np.ndarray, along: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each pair of across offsets (A, 2) and along offsets (B, 2): the affine map of the
    model rectangle onto the unit square, (A*B, 3, 3), and the rectangle's centre, (A*B, 2)."""
    a = np.repeat(across, len(along), axis=0)
    b = np.tile(along, (len(across), 1))
    M = np.zeros((len(a), 3, 3))
    M[:, 0, 0] = 1.0 / (a[:, 1] - a[:, 0])
    M[:, 0, 2] = -a[:, 0] / (a[:, 1] - a[:, 0])
    M[:, 1, 1] = 1.0 / (b[:, 1] - b[:, 0])
    M[:, 1, 2] = -b[:, 0] / (b[:, 1] - b[:, 0])
    M[:, 2, 2] = 1.0
    return M, np.column_stack([a.mean(axis=1), b.mean(axis=1)])


def _plausible(K_inv: np.ndarray, H: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Keep the homographies ``H ~ K [r1 r2 t]`` of a real camera above the ground.

    Returns the kept homographies scaled to ``K [r1 r2 t]`` with unit-mean ``|r1|, |r2|``
    (points in front then have ``w > 0``), shape (M, 3, 3).
    """
    M = K_inv[None] @ H
    m1, m2, m3 = M[:, :, 0], M[:, :, 1], M[:, :, 2]
    n1, n2 = np.linalg.norm(m1, axis=1), np.linalg.norm(m2, axis=1)
    ok = (np.abs(np.log(np.maximum(n1, 1e-300) / np.maximum(n2, 1e-300))) < MAX_LOG_ASPECT) & \
        (np.abs(np.sum(m1 * m2, axis=1)) < MAX_COS_R1_R2 * n1 * n2)
    depth = M[:, 2, 0] * centre[:, 0] + M[:, 2, 1] * centre[:, 1] + M[:, 2, 2]
    lam = np.sign(depth) / np.sqrt(np.maximum(n1 * n2, 1e-300))
    r1, r2, t = m1 * lam[:, None], m2 * lam[:, None], m3 * lam[:, None]
    r3 = np.cross(r1, r2)
    height = -np.sum(r3 * t, axis=1)
    dist = np.linalg.norm(t, axis=1)
    ok &= (height > MIN_HEIGHT_M) & (dist < MAX_DISTANCE_M) & (depth != 0)
    return H[ok] * lam[ok, None, None]


def _hypotheses(camera: CameraModel, across_lines: np.ndarray, along_lines: np.ndarray,
                model: tuple[ModelLine, ...], cancelled: Cancelled | None) -> np.ndarray:
    """Every plausible homography from 2 + 2 image lines matched to 2 + 2 model lines.

    Parameters
    ----------
    across_lines, along_lines : ndarray, shape (A, 3), (B, 3)
        Undistorted image lines taken as constant-``x`` and constant-``y`` court lines.

    Returns
    -------
    ndarray, shape (M, 3, 3)
    """
    K_inv = np.linalg.inv(camera.K)
    cross = np.cross(across_lines[:, None, :], along_lines[None, :, :])     # (A, B, 3)
    finite = np.abs(cross[..., 2]) > 1e-9
    pts = cross[..., :2] / np.where(finite, cross[..., 2], 1.0)[..., None]
    xs = np.array([m.offset for m in model if m.across])
    ys = np.array([m.offset for m in model if not m.across])
    pairs_x = np.array([(xs[a], xs[b]) for a in range(len(xs)) for b in range(a + 1, len(xs))])
    pairs_y = np.array([(ys[c], ys[d]) for c in range(len(ys)) for d in range(c + 1, len(ys))])
    to_square, centres = _rectangles_to_square(pairs_x, pairs_y)
    # Of each hypothesis and its half turn (both model pairs negated, which the enumeration
    # reaches with the image pairs swapped), keep one: the one whose across pair sums below 0,
    # or, for across pairs symmetric about the net, whose along pair does; for pairs symmetric
    # about both axes the one with the image lines in index order.
    sx = np.repeat(np.round(pairs_x.sum(axis=1), 9), len(pairs_y))
    sy = np.tile(np.round(pairs_y.sum(axis=1), 9), len(pairs_x))
    one_of_twins = (sx < 0) | ((sx == 0) & (sy < 0))
    both_symmetric = (sx == 0) & (sy == 0)
    k, l = (q.ravel() for q in np.meshgrid(range(len(along_lines)), range(len(along_lines))))
    k, l = k[k != l], l[k != l]
    found = []
    for i in range(len(across_lines)):
        check(cancelled)
        for j in range(len(across_lines)):
            ok = finite[i, k] & finite[j, k] & finite[j, l] & finite[i, l]
            if i == j or not np.any(ok):
                continue
            kk, ll = k[ok], l[ok]
            models = one_of_twins | (both_symmetric & (i < j))
            square = _square_to_quads(pts[i, kk], pts[j, kk], pts[j, ll], pts[i, ll])
            H = (square[:, None] @ to_square[models][None]).reshape(-1, 3, 3)
            found.append(_plausible(K_inv, H, np.tile(centres[models], (len(kk), 1))))
    return np.concatenate(found) if found else np.zeros((0, 3, 3))


def _pose_from_homography(K_inv: np.ndarray, H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``H ~ K [r1 r2 t]`` (scaled as :func:`_plausible` leaves it) to ``(R, t)``, with the
    rotation orthonormalized by SVD (Zhang 2000, appendix C)."""
    M = K_inv @ H
    scale = 0.5 * (np.linalg.norm(M[:, 0]) + np.linalg.norm(M[:, 1]))
    M = M / scale
    R = nearest_rotation(np.column_stack([M[:, 0], M[:, 1], np.cross(M[:, 0], M[:, 1])]))
    return R, M[:, 2].copy()


def _best_distinct_poses(
    camera: CameraModel, H: np.ndarray, evidence: LineEvidence, model: tuple[ModelLine, ...],
    cancelled: Cancelled | None,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """The poses of the :data:`TOP_HYPOTHESES` best-scoring distinct homographies.

    Every hypothesis is scored on model samples :data:`SPARSE_SPACING_M` apart, the best
    :data:`RESCORED` again on samples :data:`COARSE_SPACING_M` apart. Each pose is the one of
    its symmetric pair that sees the near half; poses within 2 degrees and 0.5 m of a better
    one are dropped.
    """
    scores = np.empty(len(H))
    sparse = sample_lines(model, SPARSE_SPACING_M)
    for start in range(0, len(H), CHUNK):
        check(cancelled)
        scores[start:start + CHUNK] = farin_score(*evidence.support(
            H[start:start + CHUNK], sparse, COARSE_TOLERANCE_PX))
    H = H[np.argsort(-scores)[:RESCORED]]
    coarse = sample_lines(model, COARSE_SPACING_M)
    length, on_white = evidence.support(H, coarse, COARSE_TOLERANCE_PX)
    scores = farin_score(length, on_white)
    near = length @ coarse.points[:, 0] <= 0.0
    K_inv = np.linalg.inv(camera.K)
    poses: list[tuple[np.ndarray, np.ndarray]] = []
    for index in np.argsort(-scores):
        if len(poses) >= TOP_HYPOTHESES or scores[index] <= 0:
            break
        R, t = _pose_from_homography(K_inv, H[index])
        R = R if near[index] else R @ HALF_TURN
        if all(rotation_angle(R.T @ R2) > np.deg2rad(2.0)
               or np.linalg.norm(R.T @ t - R2.T @ t2) > 0.5 for R2, t2 in poses):
            poses.append((R, t))
    return poses


def _not_found(why: str) -> CourtNotFoundError:
    return CourtNotFoundError(
        f"the court was not found in the image: {why}. Check that the image is from this "
        "camera and that it sees at least the near half of the court (the near baseline, the "
        "near service line and the sidelines), or give 4 or more clicked keypoints with "
        "--points")


def find_court(camera: CameraModel, image: np.ndarray, *, progress: Progress | None = None,
               cancelled: Cancelled | None = None) -> CourtDetection:
    """Find the court's pose in one image of a calibrated camera, without clicks.

    Parameters
    ----------
    camera : CameraModel
        The calibrated intrinsics, distortion included.
    image : ndarray, shape (H, W, 3) BGR or (H, W), uint8
        A frame of the court from this camera; players and the ball may be in it.
    progress : callable(fraction, message), optional
    cancelled : callable() -> bool, optional

    Returns
    -------
    CourtDetection
        The pose a line fit starts from (a few pixels from the truth), of the two symmetric
        ones the one that sees the near half (module docstring).

    Raises
    ------
    CourtNotFoundError
        Fewer than 2 lines in either court direction, or no match covering at least
        :data:`MIN_SCORE` of the court lines it should see.
    ImageError
        The image's size is not the camera's.
    CancelledError
    """
    image = np.asarray(image)
    if image.ndim < 2 or (image.shape[1], image.shape[0]) != tuple(camera.image_size):
        raise ImageError(f"the court image is {image.shape[1]}x{image.shape[0]} but the camera "
                         f"was calibrated at {camera.image_size[0]}x{camera.image_size[1]}; use "
                         "a frame from this camera at its calibrated resolution")
    report(progress, 0.0, "finding the white lines")
    pixels = detect_line_pixels(camera, image)
    candidates = line_candidates(pixels)
    first, second = group_by_direction(camera, candidates)
    check(cancelled)
    if len(first) < 2 or len(second) < 2:
        raise _not_found(f"{len(candidates)} straight white lines were found, but not 2 or more "
                         "in each of two perpendicular directions on the ground")
    report(progress, 0.2, "matching the court model")
    model = court_centre_lines()
    lines_a = np.array([c.line for c in first[:MAX_PER_DIRECTION]])
    lines_b = np.array([c.line for c in second[:MAX_PER_DIRECTION]])
    H = np.concatenate([_hypotheses(camera, lines_a, lines_b, model, cancelled),
                        _hypotheses(camera, lines_b, lines_a, model, cancelled)])
    if len(H) == 0:
        raise _not_found("no combination of the lines found fits a court seen by this camera")
    report(progress, 0.5, f"scoring {len(H)} court hypotheses")
    evidence = LineEvidence.from_mask(camera, pixels.mask)
    starts = _best_distinct_poses(camera, H, evidence, model, cancelled)
    fine = sample_lines(model, FINE_SPACING_M)
    best = None
    for k, (R0, t0) in enumerate(starts):
        check(cancelled)
        R, t = fit_pose_to_line_points(camera, R0, t0, pixels.centres_undistorted_px, model)
        length, on_white = evidence.support(homography(camera.K, R, t)[None], fine,
                                            FINE_TOLERANCE_PX)
        if length[0] @ fine.points[:, 0] > 0.0:          # sees the far half: the other pose
            R = R @ HALF_TURN
            length, on_white = evidence.support(homography(camera.K, R, t)[None], fine,
                                                FINE_TOLERANCE_PX)
        farin = float(farin_score(length, on_white)[0])
        if best is None or farin > best[0]:
            best = (farin, R, t, length[0], on_white[0])
        report(progress, 0.75 + 0.25 * (k + 1) / len(starts), "polishing the best matches")
    if best is None:
        raise _not_found("no combination of the lines found fits a court seen by this camera")
    _, R, t, length, on_white = best
    seen = float(np.sum(length))
    score = float(np.sum(length * on_white)) / seen if seen > 0 else 0.0
    if score < MIN_SCORE:
        raise _not_found(f"the best match puts only {100 * score:.0f}% of the court lines it "
                         f"should see on white lines (at least {100 * MIN_SCORE:.0f}% needed)")
    found = [k for k in range(len(model)) if np.sum(length[fine.line == k]) > 20.0
             and np.sum((length * on_white)[fine.line == k])
             > MIN_SCORE * np.sum(length[fine.line == k])]
    n_across = sum(model[k].across for k in found)
    if n_across < 2 or len(found) - n_across < 2:
        raise _not_found(f"the best match rests on only {n_across} line(s) across the court and "
                         f"{len(found) - n_across} along it (2 of each are needed)")
    visible = tuple(model[k].name for k in found)
    report(progress, 1.0, "court found")
    return CourtDetection(R, t.copy(), homography(camera.K, R, t), score, visible,
                          len(candidates))
