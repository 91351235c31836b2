"""White court-line pixels and the straight line candidates they form.

The detector is Farin, Krabbe, de With and Effelsberg's ("Robust camera calibration for sport
videos using court models", SPIE 2004, section 3.1): a pixel belongs to a white line when it is
brighter, by ``min_contrast`` grey levels, than both pixels at distance ``tau`` on either side,
horizontally or vertically,

    l(u, v) - l(u - tau, v) > sigma_d   and   l(u, v) - l(u + tau, v) > sigma_d     (or in v),

with ``tau`` a little more than the line's width. Court lines are 1 to 10 pixels wide in a
1280x720 frame, thinner far away, so the test runs at several ``tau`` and a pixel passes when it
passes at any. Pixels in textured areas are then rejected with the structure tensor (both of
its eigenvalues large: no single dominant direction), as in the paper.

Each run of line pixels across a line (along a row for a steep line, along a column for a flat
one) gives one sub-pixel point of the line's centre: the luminance-weighted centroid of the run.
Those points are undistorted with the camera model, so that straight court lines are straight,
and a Hough transform with greedy peak removal (each peak's points are taken out of the
accumulator before the next peak is read, the paper's section 3.2) gives the candidate lines,
each refitted by total least squares to its points. :func:`group_by_direction` then splits them
into the court's two perpendicular ground directions, with the camera matrix known.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..errors import ImageError
from ..geometry.camera import CameraModel
from .edge_measurement import luminance

TAUS_PX = (2, 4, 7, 11)        # Farin's tau: a little more than the widths of the lines
MIN_CONTRAST = 20.0            # sigma_d, grey levels
#: A pixel whose structure tensor's smaller eigenvalue exceeds this fraction of the larger one
#: (and is not negligible) is in a textured area, not on a line (Farin et al. use ``4 l2 > l1``).
TEXTURE_RATIO = 0.25
MAX_RUN_PX = 24                # a wider run of bright pixels is an area, not a line
HOUGH_THETA_STEP_DEG = 1.0
HOUGH_RHO_STEP_PX = 1.5
FIT_BAND_PX = 2.0              # a candidate's points are within this of its refitted line
#: The centres of a painted line's crossings lie within a fraction of a pixel of its centre
#: line; pixels scattered at random over the fit band (a crowd, lettering, texture) fill it
#: evenly, RMS ``FIT_BAND_PX / sqrt(3)`` (1.15 px). Candidates scattered more than this are
#: dropped.
MAX_LINE_RMS_PX = 0.85


@dataclass(frozen=True)
class LinePixels:
    """The white line pixels of one image.

    Attributes
    ----------
    mask : ndarray, shape (H, W), bool
        Pixels that passed the brightness test and the texture test.
    centres_px : ndarray, shape (N, 2)
        Sub-pixel centres of the line crossings, distorted pixels ``(u, v)``.
    centres_undistorted_px : ndarray, shape (N, 2)
        The same points undistorted with the camera model (pixels of the same ``K``).
    """

    mask: np.ndarray
    centres_px: np.ndarray
    centres_undistorted_px: np.ndarray


@dataclass(frozen=True)
class LineCandidate:
    """A straight line found among the line pixels, in undistorted pixels.

    Attributes
    ----------
    line : ndarray, shape (3,)
        ``(a, b, c)`` with ``a u + b v + c = 0`` and ``a^2 + b^2 = 1``.
    support : int
        Number of line-centre points within :data:`FIT_BAND_PX` of it.
    endpoints_px : ndarray, shape (2, 2)
        The extreme supporting points projected onto the line.
    rms_px : float
        RMS distance of the supporting points to the line.
    """

    line: np.ndarray
    support: int
    endpoints_px: np.ndarray
    rms_px: float


def _brighter_than_both_sides(lum: np.ndarray, tau: int, axis: int, contrast: float) -> np.ndarray:
    """Farin's test along one axis at one distance ``tau``: shape (H, W), bool."""
    out = np.zeros(lum.shape, dtype=bool)
    if axis == 1:
        centre = lum[:, tau:-tau]
        out[:, tau:-tau] = ((centre - lum[:, :-2 * tau] > contrast)
                            & (centre - lum[:, 2 * tau:] > contrast))
    else:
        centre = lum[tau:-tau, :]
        out[tau:-tau, :] = ((centre - lum[:-2 * tau, :] > contrast)
                            & (centre - lum[2 * tau:, :] > contrast))
    return out


def textured(lum: np.ndarray, *, sigma_px: float = 1.0, floor: float = 4.0) -> np.ndarray:
    """Pixels whose neighbourhood has no single dominant direction.

    The structure tensor is computed on the image reduced by two (``cv2.pyrDown``): texture is
    a property of a neighbourhood, and this is four times cheaper.

    Parameters
    ----------
    lum : ndarray, shape (H, W), float32
    sigma_px : float
        Gaussian window of the structure tensor, in pixels of the reduced image.
    floor : float
        Gradient (grey levels per pixel) below which an eigenvalue counts as negligible.

    Returns
    -------
    ndarray, shape (H, W), bool
        ``l2 > TEXTURE_RATIO * l1`` and ``l2 > floor^2``, with ``l1 >= l2`` the eigenvalues of
        the smoothed tensor ``[[Iu^2, Iu Iv], [Iu Iv, Iv^2]]``.
    """
    small = cv2.pyrDown(lum)
    gu = cv2.Sobel(small, cv2.CV_32F, 1, 0, ksize=3, scale=0.125)
    gv = cv2.Sobel(small, cv2.CV_32F, 0, 1, ksize=3, scale=0.125)
    juu = cv2.GaussianBlur(gu * gu, (0, 0), sigma_px)
    jvv = cv2.GaussianBlur(gv * gv, (0, 0), sigma_px)
    juv = cv2.GaussianBlur(gu * gv, (0, 0), sigma_px)
    half_trace = 0.5 * (juu + jvv)
    root = np.sqrt(0.25 * (juu - jvv) ** 2 + juv * juv)
    busy = ((half_trace - root > TEXTURE_RATIO * (half_trace + root))
            & (half_trace - root > floor * floor)).astype(np.uint8)
    h, w = lum.shape
    return cv2.resize(busy, (w, h), interpolation=cv2.INTER_NEAREST).astype(bool)


def white_line_mask(
    lum: np.ndarray, *, taus_px: tuple[int, ...] = TAUS_PX, min_contrast: float = MIN_CONTRAST,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Farin's white-line pixel test, at several line widths, without textured pixels.

    Parameters
    ----------
    lum : ndarray, shape (H, W), float32
        The image's luminance (:func:`.edge_measurement.luminance`).
    taus_px : tuple of int
        Distances to the comparison pixels; a pixel passes when it passes at any of them.
    min_contrast : float
        ``sigma_d``: how much brighter than both comparison pixels, in grey levels.

    Returns
    -------
    mask : ndarray, shape (H, W), bool
        Line pixels (either direction).
    across_rows : ndarray, shape (H, W), bool
        Pixels that passed the horizontal test (a line crossed by a row), texture removed.
    across_columns : ndarray, shape (H, W), bool
        Pixels that passed the vertical test.
    """
    h, w = lum.shape
    rows = np.zeros((h, w), dtype=bool)
    cols = np.zeros((h, w), dtype=bool)
    for tau in taus_px:
        if 2 * tau < min(h, w):
            rows |= _brighter_than_both_sides(lum, int(tau), 1, min_contrast)
            cols |= _brighter_than_both_sides(lum, int(tau), 0, min_contrast)
    busy = textured(lum)
    rows &= ~busy
    cols &= ~busy
    return rows | cols, rows, cols


def _run_centres(run_mask: np.ndarray, lum: np.ndarray) -> np.ndarray:
    """Luminance-weighted centres of the horizontal runs of ``run_mask``, shape (K, 2) ``(u, v)``.

    Runs longer than :data:`MAX_RUN_PX` (broad white areas, not lines) are dropped.
    """
    v, u = np.nonzero(run_mask)                     # row-major: a run's pixels are consecutive
    if len(v) == 0:
        return np.zeros((0, 2))
    starts = np.ones(len(v), dtype=bool)
    starts[1:] = (v[1:] != v[:-1]) | (u[1:] != u[:-1] + 1)
    run = np.cumsum(starts) - 1
    weight = lum[v, u].astype(np.float64)
    length = np.bincount(run)
    total = np.bincount(run, weights=weight)
    centre_u = np.bincount(run, weights=weight * u) / np.maximum(total, 1e-9)
    row = v[starts].astype(float)
    keep = length <= MAX_RUN_PX
    return np.column_stack([centre_u[keep], row[keep]])


def detect_line_pixels(camera: CameraModel, image: np.ndarray, **mask_options) -> LinePixels:
    """White line pixels and their crossing centres, distorted and undistorted.

    Parameters
    ----------
    camera : CameraModel
        Its distortion straightens the lines; its image size must be the image's.
    image : ndarray, shape (H, W, 3) BGR or (H, W), uint8
    **mask_options
        Passed to :func:`white_line_mask`.

    Returns
    -------
    LinePixels

    Raises
    ------
    ImageError
        The image's size is not the camera's.
    """
    lum = luminance(image)
    h, w = lum.shape
    if (w, h) != tuple(camera.image_size):
        raise ImageError(f"the image is {w}x{h} but the camera was calibrated at "
                         f"{camera.image_size[0]}x{camera.image_size[1]}; use a frame from "
                         "this camera at its calibrated resolution")
    mask, rows, cols = white_line_mask(lum, **mask_options)
    in_rows = _run_centres(rows, lum)
    in_cols = _run_centres(cols.T, lum.T)[:, ::-1]
    centres = np.concatenate([in_rows, in_cols], axis=0)
    undistorted = (camera.undistort_pixels(centres) if len(centres)
                   else np.zeros((0, 2)))
    return LinePixels(mask, centres, undistorted)


def _hough_bins(points: np.ndarray, cos_t: np.ndarray, sin_t: np.ndarray, rho_max: float,
                n_rho: int) -> np.ndarray:
    """Flat accumulator indices of every point at every angle, shape (N, T)."""
    rho = points[:, :1] * cos_t[None, :] + points[:, 1:2] * sin_t[None, :]
    r = np.clip(np.rint((rho + rho_max) / HOUGH_RHO_STEP_PX), 0, n_rho - 1).astype(np.int64)
    return r + (np.arange(len(cos_t)) * n_rho)[None, :]


def fit_line(points: np.ndarray) -> np.ndarray:
    """Total least-squares line through points, shape (N, 2) -> ``(a, b, c)``, ``a^2+b^2=1``."""
    centroid = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centroid, full_matrices=False)
    normal = vt[1]
    return np.array([normal[0], normal[1], -normal @ centroid])


def line_candidates(
    pixels: LinePixels, *, max_lines: int = 30, min_support: int = 25,
) -> tuple[LineCandidate, ...]:
    """Straight lines among the line-centre points, strongest first (Farin et al. 2004, 3.2).

    Lines whose points scatter by more than :data:`MAX_LINE_RMS_PX` are not kept.

    The Hough accumulator (``rho = u cos(theta) + v sin(theta)``, about the points' centre) is
    read peak by peak: each peak's points within :data:`FIT_BAND_PX` of the line refitted to
    them by total least squares are removed from the accumulator before the next peak is read,
    so that a thick line does not give a fan of near-duplicates.

    Parameters
    ----------
    pixels : LinePixels
    max_lines : int
        At most this many candidates.
    min_support : int
        A peak with fewer points (about pixels of line length) ends the search.

    Returns
    -------
    tuple of LineCandidate
        In undistorted pixel coordinates.
    """
    pts = pixels.centres_undistorted_px
    if len(pts) < min_support:
        return ()
    origin = pts.mean(axis=0)
    local = pts - origin
    rho_max = float(np.max(np.linalg.norm(local, axis=1))) + 2.0
    n_rho = int(np.ceil(2.0 * rho_max / HOUGH_RHO_STEP_PX)) + 1
    theta = np.deg2rad(np.arange(0.0, 180.0, HOUGH_THETA_STEP_DEG))
    cos_t, sin_t = np.cos(theta), np.sin(theta)
    bins = _hough_bins(local, cos_t, sin_t, rho_max, n_rho)
    acc = np.bincount(bins.ravel(), minlength=len(theta) * n_rho).astype(np.int64)
    alive = np.ones(len(pts), dtype=bool)
    found: list[LineCandidate] = []
    for _ in range(4 * max_lines):
        if len(found) >= max_lines:
            break
        peak = int(np.argmax(acc))
        if acc[peak] < min_support:
            break
        k_theta, k_rho = divmod(peak, n_rho)
        rho = k_rho * HOUGH_RHO_STEP_PX - rho_max
        line = np.array([cos_t[k_theta], sin_t[k_theta], -rho])
        band = HOUGH_RHO_STEP_PX + FIT_BAND_PX
        inliers = np.zeros(0, dtype=np.int64)
        for _ in range(3):
            dist = np.abs(local @ line[:2] + line[2])
            inliers = np.nonzero(alive & (dist < band))[0]
            if len(inliers) < 2:
                break
            line = fit_line(local[inliers])
            band = FIT_BAND_PX
        if len(inliers) == 0:
            # The peak is made of removed points' rounding residue: clear its cell.
            acc[peak] = 0
            continue
        acc -= np.bincount(bins[inliers].ravel(), minlength=acc.size)
        alive[inliers] = False
        resid = local[inliers] @ line[:2] + line[2]
        rms = float(np.sqrt(np.mean(resid ** 2)))
        if len(inliers) < min_support or rms > MAX_LINE_RMS_PX:
            continue
        direction = np.array([-line[1], line[0]])
        along = local[inliers] @ direction
        foot = local[inliers] - resid[:, None] * line[None, :2]
        ends = foot[[int(np.argmin(along)), int(np.argmax(along))]] + origin
        world_line = np.array([line[0], line[1], line[2] - line[:2] @ origin])
        found.append(LineCandidate(world_line, len(inliers), ends, rms))
    found.sort(key=lambda c: -c.support)
    return tuple(found)


def group_by_direction(
    camera: CameraModel, candidates: tuple[LineCandidate, ...], *, tolerance_deg: float = 1.0,
) -> tuple[tuple[LineCandidate, ...], tuple[LineCandidate, ...]]:
    """Split line candidates into the two perpendicular ground directions they share.

    With the camera matrix ``K`` known, an undistorted image line ``l`` is the plane through
    the camera centre with unit normal ``n ~ K^T l``; lines of the ground direction ``d``
    (all parallel court lines, whose images meet at one vanishing point) are the planes with
    ``n . d = 0``. Every pair of candidates proposes ``d_a = n_i x n_j``; every other
    candidate ``k`` then proposes the perpendicular direction ``d_b = n_k x d_a``. The pair of
    directions gathering the most support (line-centre points) wins.

    Parameters
    ----------
    camera : CameraModel
    candidates : tuple of LineCandidate
        Undistorted lines, as :func:`line_candidates` gives.
    tolerance_deg : float
        A line belongs to a direction when its plane is within this angle of containing it.

    Returns
    -------
    first, second : tuple of LineCandidate
        The lines of each direction, strongest first (``first`` has the more support). Either
        is empty when no two perpendicular directions of two lines each exist.
    """
    if len(candidates) < 4:
        return (), ()
    normals = np.array([camera.K.T @ c.line for c in candidates])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    support = np.array([c.support for c in candidates], dtype=float)
    tol = np.sin(np.deg2rad(tolerance_deg))
    i, j = np.triu_indices(len(candidates), 1)
    d_a = np.cross(normals[i], normals[j])
    norm = np.linalg.norm(d_a, axis=1)
    ok = norm > 1e-6
    d_a = d_a[ok] / norm[ok, None]
    in_a = np.abs(d_a @ normals.T) < tol                           # (P, N)
    d_b = np.cross(normals[None, :, :], d_a[:, None, :])           # (P, N, 3)
    norm_b = np.linalg.norm(d_b, axis=2, keepdims=True)
    d_b = d_b / np.maximum(norm_b, 1e-12)
    in_b = np.abs(np.einsum("pkc,nc->pkn", d_b, normals)) < tol   # (P, K, N)
    in_b &= ~in_a[:, None, :]                                      # each line in one direction
    in_b &= (~in_a)[:, :, None]                                    # proposed by a line not in a
    count_a = in_a.sum(axis=1)
    count_b = in_b.sum(axis=2)
    total = (in_a @ support)[:, None] + in_b @ support
    total = np.where((count_a[:, None] >= 2) & (count_b >= 2), total, -1.0)
    p, k = np.unravel_index(int(np.argmax(total)), total.shape)
    if total[p, k] < 0:
        return (), ()
    first = tuple(c for c, keep in zip(candidates, in_a[p], strict=True) if keep)
    second = tuple(c for c, keep in zip(candidates, in_b[p, k], strict=True) if keep)
    if sum(c.support for c in second) > sum(c.support for c in first):
        first, second = second, first
    return first, second
