"""What the player draws over the frames, in each camera's distorted pixels: the court lines
and the net as the registration sees them, the 3D track reprojected, the epipolar curve of a
clicked point, and the ball's speed along the track.

Straight lines in the world are curves in a distorted image, so every line here is sampled
densely in the world (or, for epipolar lines, in the undistorted image) and mapped through
the camera's distortion point by point.
"""

from __future__ import annotations

import numpy as np

from ..court.model import NET_HEIGHT_CENTRE_M, NET_HEIGHT_POSTS_M, NET_POST_Y_M, court_lines
from ..geometry.epipolar import epipolar_lines_in_left, epipolar_lines_in_right, fundamental_matrix
from ..geometry.rig import PosedCamera, Rig
from ..tracking.pipeline import Track

_MIN_DEPTH_M = 1e-3


def _sample_segment(a: np.ndarray, b: np.ndarray, step: float) -> np.ndarray:
    n = max(int(np.ceil(np.linalg.norm(b - a) / step)), 1)
    s = np.linspace(0.0, 1.0, n + 1)[:, None]
    return a[None, :] * (1 - s) + b[None, :] * s


def net_top_points(step_m: float = 0.05) -> np.ndarray:
    """The net's top cable between the posts, sagging to its centre height, shape (K, 3)."""
    n = max(int(np.ceil(2 * NET_POST_Y_M / step_m)), 2)
    y = np.linspace(-NET_POST_Y_M, NET_POST_Y_M, n + 1)
    z = NET_HEIGHT_CENTRE_M + (NET_HEIGHT_POSTS_M - NET_HEIGHT_CENTRE_M) * (
        y / NET_POST_Y_M) ** 2
    return np.column_stack([np.zeros_like(y), y, z])


def world_polylines(step_m: float = 0.05) -> list[np.ndarray]:
    """Every court line's four edges, the net's top cable and the two posts, as densely
    sampled 3D polylines in the court frame, each of shape (K, 3)."""
    out = []
    for line in court_lines():
        corners = np.column_stack([line.polygon(), np.zeros(4)])
        for k in range(4):
            out.append(_sample_segment(corners[k], corners[(k + 1) % 4], step_m))
    out.append(net_top_points(step_m))
    for sy in (-1.0, 1.0):
        out.append(_sample_segment(np.array([0.0, sy * NET_POST_Y_M, 0.0]),
                                   np.array([0.0, sy * NET_POST_Y_M, NET_HEIGHT_POSTS_M]),
                                   step_m))
    return out


def _project_valid(cam: PosedCamera, X: np.ndarray, margin_px: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Distorted pixels of ``X`` (N, 3) and a mask of those in front of the camera, within
    ``margin_px`` of the image, and in the part of the field where the distortion model
    holds (undistorted projection within one image size of the image)."""
    c = cam.camera
    Xc = X @ cam.R_cam_world.T + cam.t_cam_world
    front = Xc[:, 2] > _MIN_DEPTH_M
    z = np.where(front, Xc[:, 2], 1.0)
    xn = Xc[:, :2] / z[:, None]
    w, h = c.image_size
    und = c.normalized_to_pixels(xn)
    sane = (und[:, 0] > -w) & (und[:, 0] < 2 * w) & (und[:, 1] > -h) & (und[:, 1] < 2 * h)
    uv = c.project(X, cam.R_cam_world, cam.t_cam_world)
    inside = ((uv[:, 0] >= -0.5 - margin_px) & (uv[:, 0] <= w - 0.5 + margin_px)
              & (uv[:, 1] >= -0.5 - margin_px) & (uv[:, 1] <= h - 0.5 + margin_px))
    ok = front & sane & inside & np.all(np.isfinite(uv), axis=1)
    return uv, ok


def _runs(uv: np.ndarray, ok: np.ndarray) -> list[np.ndarray]:
    """The runs of consecutive valid points with at least two points."""
    out = []
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return out
    breaks = np.flatnonzero(np.diff(idx) > 1)
    for seg in np.split(idx, breaks + 1):
        if seg.size >= 2:
            out.append(uv[seg].copy())
    return out


def court_polylines_px(cam: PosedCamera, *, step_m: float = 0.05,
                       margin_px: float = 50) -> list[np.ndarray]:
    """The court lines and the net as the camera's registration puts them in its image.

    Parameters
    ----------
    cam : PosedCamera
        Posed in the court frame.
    step_m : float
        Spacing of the samples along each line, m (dense, so distortion curves them).
    margin_px : float
        Points more than this far outside the image are dropped.

    Returns
    -------
    list of ndarray, each of shape (K, 2), K >= 2
        Distorted pixel polylines: each edge of each painted line's rectangle, the net's
        top cable and its two posts, split where points fall behind the camera or outside
        the image.
    """
    if not step_m > 0:
        raise ValueError(f"step_m must be positive, got {step_m}")
    out = []
    for X in world_polylines(step_m):
        uv, ok = _project_valid(cam, X, margin_px)
        out += _runs(uv, ok)
    return out


def track_px(xyz: np.ndarray, cam: PosedCamera) -> np.ndarray:
    """Reproject 3D track points into a camera.

    Parameters
    ----------
    xyz : ndarray, shape (N, 3)
        Court frame, m.
    cam : PosedCamera

    Returns
    -------
    ndarray, shape (N, 2)
        Distorted pixels; NaN for points behind the camera.
    """
    X = np.asarray(xyz, dtype=float).reshape(-1, 3)
    if len(X) == 0:
        return np.zeros((0, 2))
    Xc = X @ cam.R_cam_world.T + cam.t_cam_world
    front = Xc[:, 2] > _MIN_DEPTH_M
    uv = np.full((len(X), 2), np.nan)
    if front.any():
        uv[front] = cam.camera.project(X[front], cam.R_cam_world, cam.t_cam_world)
    return uv


def _views(rig: Rig, view: int) -> tuple[PosedCamera, PosedCamera]:
    if view not in (0, 1):
        raise ValueError(f"view must be 0 (left) or 1 (right), got {view!r}")
    if len(rig.cameras) < 2:
        raise ValueError("epipolar lines need a rig of two cameras")
    return rig.cameras[view], rig.cameras[1 - view]


def _line_in_other(rig: Rig, view: int, uv: np.ndarray) -> np.ndarray:
    """The epipolar line ``(a, b, c)``, ``a^2 + b^2 = 1``, in the other view's undistorted
    pixels, of the distorted pixel ``uv`` of ``view``."""
    a, b = rig.cameras[0], rig.cameras[1]
    F = fundamental_matrix(a.camera, b.camera, rig.R_right_left, rig.t_right_left)
    src, _ = _views(rig, view)
    p = np.asarray(uv, dtype=float).reshape(1, 2)
    if not np.all(np.isfinite(p)):
        raise ValueError(f"uv must be finite, got {np.ravel(uv).tolist()}")
    pu = src.camera.undistort_pixels(p)
    lines = epipolar_lines_in_right(F, pu) if view == 0 else epipolar_lines_in_left(F, pu)
    return lines[0]


def _undistorted_extent(cam: PosedCamera) -> tuple[float, float, float, float]:
    """Bounding box of the image border in undistorted pixels: (u0, v0, u1, v1)."""
    w, h = cam.camera.image_size
    t = np.linspace(0.0, 1.0, 64)
    border = np.concatenate([
        np.column_stack([t * (w - 1), np.zeros_like(t)]),
        np.column_stack([t * (w - 1), np.full_like(t, h - 1)]),
        np.column_stack([np.zeros_like(t), t * (h - 1)]),
        np.column_stack([np.full_like(t, w - 1), t * (h - 1)])])
    u = cam.camera.undistort_pixels(border)
    pad = 0.02 * max(w, h)
    return (float(u[:, 0].min() - pad), float(u[:, 1].min() - pad),
            float(u[:, 0].max() + pad), float(u[:, 1].max() + pad))


def epipolar_curve(rig: Rig, view: int, uv, *, samples: int = 400,
                   margin_px: float = 2.0) -> np.ndarray:
    """The epipolar line of a pixel, drawn in the other camera's distorted image.

    The line is straight in undistorted pixels (``F`` of
    :mod:`courtside.core.geometry.epipolar`); it is sampled across the other image's
    undistorted extent and each sample distorted back, so it curves as the lens does.

    Parameters
    ----------
    rig : Rig
        The pair (its first two cameras: 0 left, 1 right).
    view : {0, 1}
        The camera where ``uv`` was clicked.
    uv : array-like, shape (2,)
        Distorted pixel in that camera.
    samples : int
        Samples along the line.
    margin_px : float
        Samples further than this outside the other image are dropped.

    Returns
    -------
    ndarray, shape (K, 2)
        Distorted pixels of the other camera, in order along the line; ``K`` is 0 when the
        line misses the image.
    """
    _, other = _views(rig, view)
    a, b, c = _line_in_other(rig, view, uv)
    u0, v0, u1, v1 = _undistorted_extent(other)
    # the segment of the line inside the box: parametrize p = p0 + s d
    d = np.array([-b, a])
    p0 = -c * np.array([a, b])       # the foot of the perpendicular from the origin
    lo, hi = -np.inf, np.inf
    for k, (mn, mx) in enumerate(((u0, u1), (v0, v1))):
        if abs(d[k]) < 1e-12:
            if not mn <= p0[k] <= mx:
                return np.zeros((0, 2))
            continue
        s1, s2 = sorted(((mn - p0[k]) / d[k], (mx - p0[k]) / d[k]))
        lo, hi = max(lo, s1), min(hi, s2)
    if not hi > lo:
        return np.zeros((0, 2))
    s = np.linspace(lo, hi, max(int(samples), 2))
    pu = p0[None, :] + s[:, None] * d[None, :]
    cam = other.camera
    h = np.column_stack([pu, np.ones(len(pu))]) @ np.linalg.inv(cam.K).T
    uvd = cam.normalized_to_pixels(cam.distort(h[:, :2] / h[:, 2:3]))
    w, hh = cam.image_size
    keep = ((uvd[:, 0] >= -0.5 - margin_px) & (uvd[:, 0] <= w - 0.5 + margin_px)
            & (uvd[:, 1] >= -0.5 - margin_px) & (uvd[:, 1] <= hh - 0.5 + margin_px))
    return uvd[keep]


def epipolar_distance_px(rig: Rig, view: int, uv, uv_other) -> float:
    """Distance of a pixel of the other view from the epipolar line of ``uv``.

    Parameters
    ----------
    rig : Rig
    view : {0, 1}
        The camera of ``uv``.
    uv : array-like, shape (2,)
        Distorted pixel in ``view``.
    uv_other : array-like, shape (2,)
        Distorted pixel in the other view (the matched ball, say).

    Returns
    -------
    float
        Pixels, measured in the other view's undistorted image (as
        :mod:`courtside.core.geometry.epipolar` measures every epipolar distance).
    """
    _, other = _views(rig, view)
    line = _line_in_other(rig, view, uv)
    q = np.asarray(uv_other, dtype=float).reshape(1, 2)
    if not np.all(np.isfinite(q)):
        raise ValueError(f"uv_other must be finite, got {np.ravel(uv_other).tolist()}")
    qu = other.camera.undistort_pixels(q)[0]
    return float(abs(line[0] * qu[0] + line[1] * qu[1] + line[2]))


def point_speeds(track: Track, *, max_step_frames: int = 3) -> np.ndarray:
    """The ball's speed at each track point.

    Central differences over time between each point's neighbours, one-sided where only
    one neighbour is close enough; neighbours more than ``max_step_frames`` frames away
    (across a gap) are not used.

    Parameters
    ----------
    track : Track
    max_step_frames : int
        The largest frame distance to a neighbour that is still used.

    Returns
    -------
    ndarray, shape (N,)
        m/s, one per ``track.points``; NaN for an isolated point.
    """
    n = len(track.points)
    out = np.full(n, np.nan)
    if n < 2:
        return out
    f = np.array([p.frame for p in track.points])
    t = np.array([p.t for p in track.points], dtype=float)
    x = np.array([p.xyz for p in track.points], dtype=float)
    df = np.diff(f)
    near = (df > 0) & (df <= max_step_frames) & (np.diff(t) > 0)   # (n-1,)
    prev_ok = np.concatenate([[False], near])
    next_ok = np.concatenate([near, [False]])
    i = np.arange(n)
    lo = np.where(prev_ok, i - 1, i)
    hi = np.where(next_ok, i + 1, i)
    ok = hi > lo
    dt = t[hi[ok]] - t[lo[ok]]
    out[ok] = np.linalg.norm(x[hi[ok]] - x[lo[ok]], axis=1) / dt
    return out
