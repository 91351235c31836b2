"""The court model's centre lines against an image's white line pixels.

How much of the posed model lines the line pixels support, Farin's score (Farin, Krabbe, de
With and Effelsberg, "Robust camera calibration for sport videos using court models", SPIE
2004, section 4.2), and the pose that puts the model lines on the line pixels' centres best.

The model is each painted line's centre line: its outer edge (:mod:`.model`, where the ITF
measures to) moved inwards by half its width, with the baselines placed for a 7.5 cm line, the
middle of the widths the rules allow (an error of at most 1.25 cm for a start pose).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..geometry.camera import CameraModel
from ..geometry.rotations import rotation_from_rvec, rvec_from_rotation
from .model import court_lines

BASELINE_WIDTH_M = 0.075
PENALTY = 0.5                  # Farin's score: supported length minus this x unsupported
PROBE_OFFSET_PX = 14.0         # the ground probed beside each model line sample ...
PROBE_TOLERANCE_PX = 2.0       # ... must have no line pixel this close
MAX_SEGMENT_PX = 60.0          # image length credited to one sample, at most
POLISH_BANDS_PX = (16.0, 8.0, 4.0, 3.0)
POLISH_STEPS = 6               # Gauss-Newton steps per band, at most
EXTENT_MARGIN_M = 0.3          # line points this far beyond a line's ends still count


@dataclass(frozen=True)
class ModelLine:
    """The centre line of one painted court line, on the ground.

    Attributes
    ----------
    name : str
    across : bool
        ``True`` for a line of constant ``x`` (baselines, service lines), ``False`` for one of
        constant ``y`` (sidelines, the centre service line).
    offset : float
        Its ``x`` (across) or ``y`` (along), metres.
    start, stop : float
        Its extent along the other axis, metres.
    """

    name: str
    across: bool
    offset: float
    start: float
    stop: float

    def homogeneous(self) -> np.ndarray:
        """The ground line ``(a, b, c)``, ``a x + b y + c = 0``, shape (3,)."""
        return np.array([1.0, 0.0, -self.offset] if self.across else [0.0, 1.0, -self.offset])

    def samples(self, spacing_m: float) -> np.ndarray:
        """Evenly spaced ground points ``(x, y)`` from start to stop, shape (S, 2)."""
        s = np.linspace(self.start, self.stop, max(2, int(np.ceil((self.stop - self.start)
                                                                 / spacing_m)) + 1))
        c = np.full_like(s, self.offset)
        return np.column_stack([c, s] if self.across else [s, c])


def court_centre_lines() -> tuple[ModelLine, ...]:
    """The centre lines of the court's lines longer than a metre (no centre marks)."""
    out = []
    for line in court_lines(BASELINE_WIDTH_M):
        across = (line.x1 - line.x0) < (line.y1 - line.y0)
        if max(line.x1 - line.x0, line.y1 - line.y0) < 1.0:
            continue
        if across:
            out.append(ModelLine(line.name, True, 0.5 * (line.x0 + line.x1), line.y0, line.y1))
        else:
            out.append(ModelLine(line.name, False, 0.5 * (line.y0 + line.y1), line.x0, line.x1))
    return tuple(out)


@dataclass(frozen=True)
class LineSamples:
    """Points along the model lines.

    Attributes
    ----------
    points : ndarray, shape (S, 2)
        Ground points ``(x, y)``, line after line.
    line : ndarray, shape (S,), int
        The index of each point's line.
    has_next : ndarray, shape (S,), bool
        Whether the next point is on the same line.
    """

    points: np.ndarray
    line: np.ndarray
    has_next: np.ndarray


def sample_lines(lines: tuple[ModelLine, ...], spacing_m: float) -> LineSamples:
    """Evenly spaced points along each line, ends included, at most ``spacing_m`` apart."""
    pts = [ln.samples(spacing_m) for ln in lines]
    index = np.concatenate([np.full(len(p), k) for k, p in enumerate(pts)])
    has_next = np.concatenate([np.arange(len(p)) < len(p) - 1 for p in pts])
    return LineSamples(np.concatenate(pts), index, has_next)


def _lookup(distance: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``distance`` at the nearest pixel of each ``(u, v)``; infinite outside the image."""
    h, w = distance.shape
    ui, vi = np.rint(u), np.rint(v)
    inside = (ui >= 0) & (ui <= w - 1) & (vi >= 0) & (vi <= h - 1)
    out = distance[np.where(inside, vi, 0).astype(np.intp), np.where(inside, ui, 0).astype(np.intp)]
    return np.where(inside, out, np.inf)


@dataclass(frozen=True)
class LineEvidence:
    """One image's white line pixels as a distance map, for judging posed model lines.

    Attributes
    ----------
    camera : CameraModel
    distance : ndarray, shape (H, W), float32
        Distance of each pixel to the nearest line pixel.
    max_radius2 : float
        Squared undistorted normalized radius of the image corners, with a margin: beyond it
        the lens polynomial may fold back, and model points there are not in view.
    """

    camera: CameraModel
    distance: np.ndarray
    max_radius2: float

    @classmethod
    def from_mask(cls, camera: CameraModel, mask: np.ndarray) -> LineEvidence:
        """From the line-pixel mask, shape (H, W), bool."""
        distance = cv2.distanceTransform((~mask).astype(np.uint8), cv2.DIST_L2, 3)
        w, h = camera.image_size
        corners = np.array([[0, 0], [w - 1, 0], [0, h - 1], [w - 1, h - 1]], float)
        radius2 = float(np.max(np.sum(camera.undistort_normalized(corners) ** 2, axis=1)))
        return cls(camera, distance, 1.1 * radius2)

    def support(self, H: np.ndarray, samples: LineSamples,
                tolerance_px: float) -> tuple[np.ndarray, np.ndarray]:
        """Project model samples by homographies and look them up in the distance map.

        Parameters
        ----------
        H : ndarray, shape (N, 3, 3)
            Ground ``(x, y, 1)`` to undistorted pixels, scaled so that points in front of
            the camera have ``w > 0`` (``K [r1 r2 t]``).
        samples : LineSamples
        tolerance_px : float
            A sample this close to a line pixel is on white.

        Returns
        -------
        length : ndarray, shape (N, S)
            Image length (distorted pixels) credited to each sample; 0 when not in view.
        on_white : ndarray, shape (N, S), bool
            Within ``tolerance_px`` of a line pixel, with no line pixel beside the line:
            none within :data:`PROBE_TOLERANCE_PX` of the points :data:`PROBE_OFFSET_PX`
            to either side (textured or noisy areas are "white" everywhere).
        """
        camera, max_radius2 = self.camera, self.max_radius2
        g = np.vstack([samples.points.T, np.ones(len(samples.points))])          # (3, S)
        p = (np.linalg.inv(camera.K)[None] @ H) @ g                             # (N, 3, S)
        w = p[:, 2]
        front = w > 1e-9
        w = np.where(front, w, 1.0)
        xn, yn = p[:, 0] / w, p[:, 1] / w
        ok = front & (xn * xn + yn * yn < max_radius2)
        xn, yn = np.where(ok, xn, 0.0), np.where(ok, yn, 0.0)
        xd = camera.distort(np.stack([xn, yn], axis=-1).reshape(-1, 2))
        uv = camera.normalized_to_pixels(xd)
        u, v = uv[:, 0].reshape(xn.shape), uv[:, 1].reshape(xn.shape)
        width, height = camera.image_size
        inside = ok & (u >= 0) & (u <= width - 1) & (v >= 0) & (v <= height - 1)
        seg = np.zeros(u.shape)
        seg[:, :-1] = np.hypot(u[:, 1:] - u[:, :-1], v[:, 1:] - v[:, :-1])
        both = inside.copy()
        both[:, :-1] &= inside[:, 1:]
        length = np.where(both & samples.has_next[None, :], np.minimum(seg, MAX_SEGMENT_PX), 0.0)
        du = np.zeros(u.shape)
        dv = np.zeros(u.shape)
        du[:, :-1], dv[:, :-1] = u[:, 1:] - u[:, :-1], v[:, 1:] - v[:, :-1]
        last = ~samples.has_next
        du[:, last], dv[:, last] = du[:, np.nonzero(last)[0] - 1], dv[:, np.nonzero(last)[0] - 1]
        norm = np.maximum(np.hypot(du, dv), 1e-9)
        nu, nv = -dv / norm * PROBE_OFFSET_PX, du / norm * PROBE_OFFSET_PX
        on_white = inside & (_lookup(self.distance, u, v) <= tolerance_px)
        on_white &= _lookup(self.distance, u + nu, v + nv) > PROBE_TOLERANCE_PX
        on_white &= _lookup(self.distance, u - nu, v - nv) > PROBE_TOLERANCE_PX
        return length, on_white


def farin_score(length: np.ndarray, on_white: np.ndarray) -> np.ndarray:
    """Image length of model lines on white minus :data:`PENALTY` times the length off it,
    (N, S) -> (N,), as :meth:`LineEvidence.support` gives them."""
    supported = np.sum(length * on_white, axis=1)
    return supported - PENALTY * (np.sum(length, axis=1) - supported)


def homography(K: np.ndarray, R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Court ground to undistorted pixels of a posed camera: ``K [r1 r2 t]``, shape (3, 3)."""
    return K @ np.column_stack([R[:, 0], R[:, 1], t])


def fit_pose_to_line_points(
    camera: CameraModel, R: np.ndarray, t: np.ndarray, points: np.ndarray,
    model: tuple[ModelLine, ...],
) -> tuple[np.ndarray, np.ndarray]:
    """Polish a pose on the centre points of the image's white lines.

    Each point is assigned to the nearest projected model line within a band (points beyond
    the line's ends by more than :data:`EXTENT_MARGIN_M` are not); Gauss-Newton steps with
    Huber weights (1 px) then minimize the points' distances to their lines. The band narrows
    over :data:`POLISH_BANDS_PX`. Distances are measured in undistorted pixels, which are
    within the lens's few percent of scale of the image's own.

    Parameters
    ----------
    camera : CameraModel
    R, t : ndarray, shape (3, 3) and (3,)
        The starting pose, ``x_cam = R @ x_court + t``, within about 15 px of the truth.
    points : ndarray, shape (N, 2)
        Line-centre points, undistorted pixels
        (:attr:`~.line_pixels.LinePixels.centres_undistorted_px`).
    model : tuple of ModelLine

    Returns
    -------
    R_cam_court : ndarray, shape (3, 3)
    t_cam_court : ndarray, shape (3,)
    """
    K = camera.K
    ground_lines = np.array([m.homogeneous() for m in model])
    across = np.array([m.across for m in model])
    lo = np.array([m.start for m in model]) - EXTENT_MARGIN_M
    hi = np.array([m.stop for m in model]) + EXTENT_MARGIN_M
    ph = np.column_stack([points, np.ones(len(points))])
    x = np.concatenate([rvec_from_rotation(R), t])

    def image_lines(params: np.ndarray) -> np.ndarray:
        """The model lines in undistorted pixels, (L, 3) (l^T = m^T H^-1)."""
        return ground_lines @ np.linalg.inv(
            homography(K, rotation_from_rvec(params[:3]), params[3:]))

    for band in POLISH_BANDS_PX:
        H_inv = np.linalg.inv(homography(K, rotation_from_rvec(x[:3]), x[3:]))
        lines = ground_lines @ H_inv
        lines /= np.linalg.norm(lines[:, :2], axis=1, keepdims=True)
        g = ph @ H_inv.T
        front = g[:, 2] > 1e-12
        g = g[:, :2] / np.where(front, g[:, 2], 1.0)[:, None]
        along_coord = np.where(across[None, :], g[:, 1:2], g[:, 0:1])
        dist = np.abs(ph @ lines.T)
        dist[~(front[:, None] & (along_coord >= lo) & (along_coord <= hi))] = np.inf
        nearest = np.argmin(dist, axis=1)
        sel = dist[np.arange(len(ph)), nearest] < band
        if np.count_nonzero(sel) < 20:
            break
        which, pts = nearest[sel], ph[sel]
        for _ in range(POLISH_STEPS):
            L0 = image_lines(x)
            dL = np.stack([(image_lines(x + h) - image_lines(x - h)) / 2e-6
                           for h in np.eye(6) * 1e-6], axis=2)                # (L, 3, 6)
            lp = L0[which]
            s = np.sum(lp * pts, axis=1)
            norm = np.hypot(lp[:, 0], lp[:, 1])
            r = s / norm
            dr_dl = pts / norm[:, None]
            dr_dl[:, :2] -= (s / norm ** 3)[:, None] * lp[:, :2]
            J = (dr_dl[:, None, :] @ dL[which])[:, 0, :]
            w = np.minimum(1.0, 1.0 / np.maximum(np.abs(r), 1e-12))          # Huber, 1 px
            A = J.T @ (J * w[:, None])
            step = np.linalg.solve(A + 1e-9 * np.trace(A) * np.eye(6), -J.T @ (w * r))
            x = x + step
            if np.max(np.abs(step)) < 1e-7:
                break
    return rotation_from_rvec(x[:3]), x[3:].copy()
