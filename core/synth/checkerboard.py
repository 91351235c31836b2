"""Rendered checkerboard photographs with exact ground truth, for calibration tests.

Each photograph is rendered the way a camera forms it: every sub-pixel's viewing ray
(through the lens distortion, :meth:`CameraModel.undistort_normalized`) is intersected with
the board plane and coloured by the board's squares; the sub-pixels of a pixel are averaged
(the pixel's area integral, i.e. anti-aliasing), then the optics blur the image, the
lighting is uneven and the sensor adds noise. The ground-truth corners are the camera
model's projections of the board's inner corners, so a detector that finds them to within
its accuracy proves itself, and a calibration that recovers the camera proves itself.

Pixel (0, 0) is the centre of the top-left pixel, as in OpenCV: pixel ``i`` covers
``[i - 0.5, i + 0.5)`` and its ``s`` sub-pixels sit at ``i + (k + 0.5) / s - 0.5``.
"""

from __future__ import annotations

import functools
import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from ..board.spec import BoardSpec
from ..errors import CourtsideError
from ..geometry.camera import CameraModel, distort
from ..geometry.rotations import rotation_angle, rotation_from_rvec

BLACK_LEVEL = 30.0
WHITE_LEVEL = 220.0
BACKGROUND_LEVEL = 120.0
_MAX_TRIES_PER_VIEW = 4000
_IMAGE_MARGIN_PX = 10.0
_CHUNK_SUBPIXELS = 1 << 18
_NODE_SPACING_PX = 2.0
_NEWTON_CHUNK = 1 << 14

Pose = tuple[np.ndarray, np.ndarray]


@dataclass(frozen=True)
class RenderedView:
    """One rendered photograph of the board and its ground truth.

    Attributes
    ----------
    image : ndarray, shape (H, W), uint8
        The grayscale photograph.
    corners : ndarray, shape (N, 2)
        True distorted pixel positions of the inner corners, in :class:`BoardSpec` order.
    R_cam_board : ndarray, shape (3, 3)
    t_cam_board : ndarray, shape (3,)
        The board's pose: ``x_cam = R_cam_board @ x_board + t_cam_board``.
    """

    image: np.ndarray
    corners: np.ndarray
    R_cam_board: np.ndarray
    t_cam_board: np.ndarray


@dataclass(frozen=True)
class SyntheticCapture:
    """Views of one board taken by one camera whose true intrinsics are known."""

    camera: CameraModel
    board: BoardSpec
    views: tuple[RenderedView, ...]


@dataclass(frozen=True)
class SyntheticStereoCapture:
    """Synchronized views from a stereo rig: ``x_right = R_right_left @ x_left + t_right_left``.

    ``bumped_pairs`` lists the (0-based) pairs in which the right camera was knocked; the
    rig above is the un-bumped one, and the right views hold the poses actually rendered.
    """

    left: SyntheticCapture
    right: SyntheticCapture
    R_right_left: np.ndarray
    t_right_left: np.ndarray
    bumped_pairs: tuple[int, ...] = ()


# --- cameras and boards of the seed paper and of the tests --------------------------------
def default_paper_camera() -> CameraModel:
    """The seed paper's camera (its Table 2), 640x480.

    The paper's principal point (375, 342) is implausible for a 640x480 sensor; a point near
    the centre is used instead.
    """
    return CameraModel(
        485.46, 483.79, 318.5, 243.2, 0.0,
        np.array([-0.02218, 0.02358, 0.00461, -0.00204, 0.0]), (640, 480),
    )


def default_wide_camera() -> CameraModel:
    """A 640x480 wide-angle camera (about 108 x 84 degrees) with strong barrel distortion.

    ``k3`` is chosen so that the distortion stays invertible beyond the image corners.
    """
    return CameraModel(
        330.0, 330.0, 321.7, 238.9, 0.0,
        np.array([-0.30, 0.09, 0.0008, -0.0005, -0.008]), (640, 480),
    )


def paper_board() -> BoardSpec:
    """The seed paper's board: 9x9 inner corners, 20 mm squares."""
    return BoardSpec(9, 9, 0.02)


# --- rendering ----------------------------------------------------------------------------
def _intrinsics_key(camera: CameraModel) -> tuple:
    return (camera.fx, camera.fy, camera.cx, camera.cy, camera.skew,
            tuple(float(d) for d in camera.dist), camera.image_size)


def _interpolation_matrix(positions: np.ndarray, start: float, step: float, n: int) -> np.ndarray:
    """Linear-interpolation weights, shape (len(positions), n), on the nodes start + k*step."""
    f = np.clip((positions - start) / step, 0.0, n - 1.000001)
    i0 = np.floor(f).astype(int)
    w = f - i0
    A = np.zeros((len(positions), n))
    rows = np.arange(len(positions))
    A[rows, i0] = 1.0 - w
    A[rows, i0 + 1] = w
    return A


def _polish_undistortion(x, y, xd, yd, dist) -> tuple[np.ndarray, np.ndarray]:
    """Two Newton steps on ``distort(x, y) = (xd, yd)``; NaN where they do not converge."""
    k1, k2, p1, p2, k3 = dist
    for polish in (True, True, False):
        xx, yy, xy = x * x, y * y, x * y
        r2 = xx + yy
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        ex = x * radial + (2.0 * p1) * xy + p2 * (r2 + 2.0 * xx) - xd
        ey = y * radial + p1 * (r2 + 2.0 * yy) + (2.0 * p2) * xy - yd
        if not polish:
            break
        d_radial2 = 2.0 * k1 + r2 * (4.0 * k2 + (6.0 * k3) * r2)  # 2 d(radial)/d(r2)
        j00 = radial + xx * d_radial2 + (2.0 * p1) * y + (6.0 * p2) * x
        j01 = xy * d_radial2 + (2.0 * p1) * x + (2.0 * p2) * y
        j11 = radial + yy * d_radial2 + (6.0 * p1) * y + (2.0 * p2) * x
        det = j00 * j11 - j01 * j01
        x = x - (j11 * ex - j01 * ey) / det
        y = y - (j00 * ey - j01 * ex) / det
    bad = ~(np.maximum(np.abs(ex), np.abs(ey)) < 1e-8)
    x[bad] = np.nan
    y[bad] = np.nan
    return x, y


@functools.lru_cache(maxsize=4)
def _undistorted_subpixel_grid(key: tuple, supersample: int) -> tuple[np.ndarray, np.ndarray]:
    """Undistorted normalized coordinates of every sub-pixel sample of a camera.

    Sample ``(j, i)`` of pixel ``(row, col)`` is stored at ``[row * s + j, col * s + i]`` and
    sits at pixel offset ``(i + (j + 0.5) / s) / s - 0.5`` across and
    ``(j + (i + 0.5) / s) / s - 0.5`` down: the regular grid ``(k + 0.5) / s - 0.5`` sheared
    by less than a sub-pixel so that the ``s * s`` samples have ``s * s`` distinct columns
    and rows (an "n-rooks" pattern). An edge near a pixel axis then moves the pixel's value
    in ``s * s`` steps, not ``s``, which quarters the aliasing error of the corners at
    ``s = 4``; the pattern is centred on the pixel centre and symmetric under a half turn,
    so it biases nothing.

    Expensive and independent of the board's pose, hence cached. The exact inverse
    (:meth:`CameraModel.undistort_normalized`) is taken on nodes every few pixels,
    interpolated, and polished by Newton steps on the distortion to ~1e-12. Samples where
    the distortion cannot be inverted are NaN (they see the background).

    Returns
    -------
    xn, yn : ndarray, shape (H * s, W * s), float32, read-only
    """
    fx, fy, cx, cy, skew, dist, (width, height) = key
    camera = CameraModel(fx, fy, cx, cy, skew, np.array(dist), (width, height))
    s = supersample
    offsets = (np.arange(s) + 0.5) / s - 0.5
    u = (np.arange(width)[:, None] + offsets[None, :]).ravel()
    v = (np.arange(height)[:, None] + offsets[None, :]).ravel()
    step = _NODE_SPACING_PX
    nu = int(np.ceil((width + 1) / step)) + 1
    nv = int(np.ceil((height + 1) / step)) + 1
    node_u, node_v = np.meshgrid(-1.0 + step * np.arange(nu), -1.0 + step * np.arange(nv))
    nodes = camera.undistort_normalized(np.column_stack([node_u.ravel(), node_v.ravel()]))
    nodes = np.nan_to_num(nodes)
    Au = _interpolation_matrix(u, -1.0, step, nu)
    Av = _interpolation_matrix(v, -1.0, step, nv)
    # The Newton targets: distorted normalized coordinates of the sheared samples. The
    # interpolation above starts from the regular grid, within a tenth of a pixel.
    shear = ((np.arange(s) + 0.5) / s - 0.5) / s
    u_sample = u[None, :] + np.tile(shear, height)[:, None]
    v_sample = v[:, None] + np.tile(shear, width)[None, :]
    yd = (v_sample - cy) / fy
    xd = (u_sample - cx - skew * yd) / fx
    out = [np.empty((len(v), len(u)), np.float32) for _ in range(2)]
    rows = max(1, _CHUNK_SUBPIXELS // len(u))
    for r0 in range(0, len(v), rows):
        sl = slice(r0, r0 + rows)
        x = (Av[sl] @ nodes[:, 0].reshape(nv, nu) @ Au.T).ravel()
        y = (Av[sl] @ nodes[:, 1].reshape(nv, nu) @ Au.T).ravel()
        xd_chunk, yd_chunk = xd[sl].ravel(), yd[sl].ravel()
        for i in range(0, len(x), _NEWTON_CHUNK):  # small slices stay in the CPU cache
            part = slice(i, i + _NEWTON_CHUNK)
            x[part], y[part] = _polish_undistortion(x[part], y[part], xd_chunk[part],
                                                    yd_chunk[part], dist)
        out[0][sl] = x.reshape(-1, len(u))
        out[1][sl] = y.reshape(-1, len(u))
    for a in out:
        a.setflags(write=False)
    return out[0], out[1]


def _background(width: int, height: int, rng: np.random.Generator) -> np.ndarray:
    """A smooth, blotchy mid-grey texture, shape (H, W), float32."""
    bg = np.full((height, width), BACKGROUND_LEVEL, np.float32)
    for cells, amplitude in ((6, 22.0), (24, 10.0), (96, 5.0)):
        coarse = rng.normal(0.0, 1.0, (max(2, cells * height // width), cells))
        bg += amplitude * cv2.resize(coarse.astype(np.float32), (width, height),
                                     interpolation=cv2.INTER_CUBIC)
    return bg


def _lighting_gain(width: int, height: int, lighting: float, rng: np.random.Generator):
    """Multiplicative gain, shape (H, W), from 1 - lighting/2 to 1 + lighting/2: half a
    linear gradient in a random direction, half a vignette around a random point."""
    u = (np.arange(width, dtype=np.float32) / width - 0.5)[None, :]
    v = (np.arange(height, dtype=np.float32) / width - 0.5 * height / width)[:, None]
    phi = rng.uniform(0.0, 2.0 * np.pi)
    lin = np.cos(phi) * u + np.sin(phi) * v
    lin = (lin - lin.min()) / max(float(lin.max() - lin.min()), 1e-12)
    c = rng.uniform(-0.15, 0.15, 2)
    r2 = (u - c[0]) ** 2 + (v - c[1]) ** 2
    vignette = 1.0 - r2 / r2.max()
    f = 0.5 * lin + 0.5 * vignette
    return (1.0 + lighting * (f - 0.5)).astype(np.float32)


def _board_pixel_box(
    camera: CameraModel, board: BoardSpec, margin_squares: float, R: np.ndarray, t: np.ndarray
) -> tuple[int, int, int, int]:
    """Pixel columns ``[c0, c1)`` and rows ``[r0, r1)`` that can see the board: the padded
    bounding box of its projected outline, or the whole image when the outline does not
    project cleanly (part of the board behind the camera or beyond the lens's field)."""
    width, height = camera.image_size
    X = _quiet_zone_outline(board, margin_squares, n=32) @ R.T + t
    if np.all(X[:, 2] > 1e-6):
        xn = X[:, :2] / X[:, 2:3]
        uv = camera.normalized_to_pixels(distort(xn, camera.dist))
        if np.abs(camera.undistort_normalized(uv) - xn).max() < 1e-6:
            lo = np.floor(uv.min(axis=0) - 2.0).astype(int)
            hi = np.ceil(uv.max(axis=0) + 3.0).astype(int)
            c0, r0 = max(lo[0], 0), max(lo[1], 0)
            c1, r1 = min(hi[0], width), min(hi[1], height)
            return (c0, max(c1, c0 + 1), r0, max(r1, r0 + 1))
    return 0, width, 0, height


def render_checkerboard(
    camera: CameraModel,
    board: BoardSpec,
    R_cam_board: np.ndarray,
    t_cam_board: np.ndarray,
    *,
    supersample: int = 4,
    blur_sigma_px: float = 0.6,
    noise_std: float = 2.0,
    lighting: float = 0.25,
    rng: np.random.Generator | int | None = None,
    margin_squares: float = 1.0,
) -> RenderedView:
    """Render a grayscale photograph of a checkerboard and its true corners.

    Parameters
    ----------
    camera : CameraModel
        The true camera; the image has its ``image_size``.
    board : BoardSpec
        Its ``(cols + 1) x (rows + 1)`` squares span ``x`` in ``[-s, cols * s]`` and ``y`` in
        ``[-s, rows * s]``, coloured by :meth:`BoardSpec.is_black` (black about 30, white
        about 220), inside a white quiet zone ``margin_squares`` squares wide. Outside it
        (and where a ray misses the plane) the camera sees a textured mid-grey background.
    R_cam_board : ndarray, shape (3, 3)
    t_cam_board : ndarray, shape (3,)
        The board's pose, ``x_cam = R_cam_board @ x_board + t_cam_board``.
    supersample : int
        Sub-pixels per pixel side; their mean is the pixel's area integral.
    blur_sigma_px : float
        Standard deviation of the Gaussian optical blur, pixels (0: none).
    noise_std : float
        Standard deviation of the Gaussian sensor noise, grey levels (0: none).
    lighting : float
        Peak-to-peak relative amplitude of the smooth lighting gain (0: uniform light).
    rng : numpy Generator, int or None
        Source of the background, lighting and noise (an int seeds a new one).

    Returns
    -------
    RenderedView
    """
    s = int(supersample)
    if s < 1 or s != supersample:
        raise CourtsideError(f"supersample must be a positive integer, got {supersample!r}")
    if not (blur_sigma_px >= 0 and noise_std >= 0 and 0 <= lighting < 1 and margin_squares >= 0):
        raise CourtsideError(
            "render options out of range: need blur_sigma_px >= 0, noise_std >= 0, "
            f"0 <= lighting < 1, margin_squares >= 0; got {blur_sigma_px}, {noise_std}, "
            f"{lighting}, {margin_squares}"
        )
    R = np.asarray(R_cam_board, float).reshape(3, 3)
    t = np.asarray(t_cam_board, float).reshape(3)
    rng = np.random.default_rng(rng)
    width, height = camera.image_size
    xs, ys = _undistorted_subpixel_grid(_intrinsics_key(camera), s)
    H = np.column_stack([R[:, 0], R[:, 1], t])
    if abs(np.linalg.det(H)) < 1e-12:
        raise CourtsideError("the board plane passes through the camera centre; change the pose")
    Hi = np.linalg.inv(H)
    # A ray (xn, yn, 1) meets the plane at depth 1 / w, w = Hi[2] @ (xn, yn, 1): in front of
    # the camera where w > 0. A positive scale keeps that and the float32 arithmetic tidy.
    Hi = (Hi / np.abs(Hi).max()).astype(np.float32)
    sq = board.square_m
    q = margin_squares * sq
    x0, x1 = -sq - q, board.cols * sq + q
    y0, y1 = -sq - q, board.rows * sq + q
    value = np.zeros((height, width), np.float32)
    coverage = np.zeros((height, width), np.float32)
    c0, c1, r_lo, r_hi = _board_pixel_box(camera, board, margin_squares, R, t)
    rows_per_chunk = max(1, _CHUNK_SUBPIXELS // ((c1 - c0) * s * s))
    with np.errstate(all="ignore"):
        for r0 in range(r_lo, r_hi, rows_per_chunk):
            r1 = min(r_hi, r0 + rows_per_chunk)
            x = xs[r0 * s : r1 * s, c0 * s : c1 * s]
            y = ys[r0 * s : r1 * s, c0 * s : c1 * s]
            w = Hi[2, 0] * x + Hi[2, 1] * y + Hi[2, 2]
            inv = 1.0 / w
            bx = (Hi[0, 0] * x + Hi[0, 1] * y + Hi[0, 2]) * inv
            by = (Hi[1, 0] * x + Hi[1, 1] * y + Hi[1, 2]) * inv
            on = (w > 0) & (bx >= x0) & (bx < x1) & (by >= y0) & (by < y1)
            squares = (bx >= -sq) & (bx < board.cols * sq) & (by >= -sq) & (by < board.rows * sq)
            black = on & squares & board.is_black(bx, by)
            sub = on.astype(np.float32) * WHITE_LEVEL
            sub -= black.astype(np.float32) * (WHITE_LEVEL - BLACK_LEVEL)
            size = (c1 - c0, r1 - r0)
            value[r0:r1, c0:c1] = cv2.resize(sub, size, interpolation=cv2.INTER_AREA)
            coverage[r0:r1, c0:c1] = cv2.resize(on.astype(np.float32), size,
                                                interpolation=cv2.INTER_AREA)
    image = value + (1.0 - coverage) * _background(width, height, rng)
    if blur_sigma_px > 0:
        image = cv2.GaussianBlur(image, (0, 0), blur_sigma_px, borderType=cv2.BORDER_REFLECT)
    if lighting > 0:
        image *= _lighting_gain(width, height, lighting, rng)
    if noise_std > 0:
        image += rng.normal(0.0, noise_std, image.shape).astype(np.float32)
    image_u8 = np.clip(np.rint(image), 0, 255).astype(np.uint8)
    corners = camera.project(board.object_points(), R, t)
    return RenderedView(image_u8, corners, R.copy(), t.copy())


# --- poses --------------------------------------------------------------------------------
def _quiet_zone_outline(board: BoardSpec, margin_squares: float, n: int = 16) -> np.ndarray:
    """Points along the outer edge of the board's quiet zone, shape (4 * n, 3)."""
    sq = board.square_m
    q = margin_squares * sq
    x0, x1 = -sq - q, board.cols * sq + q
    y0, y1 = -sq - q, board.rows * sq + q
    a = np.linspace(0.0, 1.0, n, endpoint=False)
    xs = np.concatenate([x0 + a * (x1 - x0), np.full(n, x1), x1 - a * (x1 - x0), np.full(n, x0)])
    ys = np.concatenate([np.full(n, y0), y0 + a * (y1 - y0), np.full(n, y1), y1 - a * (y1 - y0)])
    return np.column_stack([xs, ys, np.zeros(4 * n)])


def _board_fits(camera: CameraModel, outline: np.ndarray, R: np.ndarray, t: np.ndarray) -> bool:
    """Whether the whole board faces the camera, in front of it and inside the image with
    a margin, where the lens distortion is still invertible."""
    if R[:, 2] @ t <= 0:  # the camera would see the back of the board
        return False
    X = outline @ R.T + t
    if np.any(X[:, 2] <= 1e-3):
        return False
    xn = X[:, :2] / X[:, 2:3]
    uv = camera.normalized_to_pixels(distort(xn, camera.dist))
    width, height = camera.image_size
    m = _IMAGE_MARGIN_PX
    if not (np.all(uv >= m) and np.all(uv[:, 0] <= width - 1 - m)
            and np.all(uv[:, 1] <= height - 1 - m)):
        return False
    # A ray far outside the field of view can fold back into the image through the
    # distortion polynomial; the round trip catches it.
    return bool(np.abs(camera.undistort_normalized(uv) - xn).max() < 1e-6)


def _rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _sample_poses(
    camera: CameraModel,
    board: BoardSpec,
    n_views: int,
    rng: np.random.Generator,
    *,
    distance_range: tuple[float, float] | None,
    max_tilt_deg: float,
    fill: tuple[float, float],
    margin_squares: float,
    accept: Callable[[int, np.ndarray, np.ndarray], bool] | None = None,
) -> list[Pose]:
    """Rejection-sample one pose per view; ``accept(i, R, t)`` adds a caller's condition."""
    if n_views < 1:
        raise CourtsideError(f"need at least one view, got n_views={n_views}")
    if not (0 < fill[0] <= fill[1]):
        raise CourtsideError(f"fill must be (low, high) with 0 < low <= high, got {fill}")
    if distance_range is not None and not (0 < distance_range[0] <= distance_range[1]):
        raise CourtsideError(f"distance_range must be (near, far) metres, got {distance_range}")
    width, _ = camera.image_size
    outline = _quiet_zone_outline(board, margin_squares)
    sq = board.square_m
    longest_m = (max(board.cols, board.rows) + 1) * sq
    centre_board = np.array([(board.cols - 1) * sq / 2, (board.rows - 1) * sq / 2, 0.0])
    half_w_m = (board.cols + 1 + 2 * margin_squares) * sq / 2
    half_h_m = (board.rows + 1 + 2 * margin_squares) * sq / 2
    max_tilt = np.radians(max_tilt_deg)
    # The tilt directions are spread evenly around the circle so that no two views share
    # one plane orientation: Zhang's closed form needs that variety.
    psi0 = rng.uniform(0.0, 2.0 * np.pi)
    poses: list[Pose] = []
    for i in range(n_views):
        for _ in range(_MAX_TRIES_PER_VIEW):
            psi = psi0 + 2.0 * np.pi * (i + rng.uniform(-0.3, 0.3)) / n_views
            theta = max_tilt * rng.uniform(0.25, 1.0)
            gamma = np.radians(rng.uniform(-30.0, 30.0))
            axis = np.array([-np.sin(psi), np.cos(psi), 0.0])
            R = rotation_from_rvec(theta * axis) @ _rot_z(gamma)
            if distance_range is None:
                Z = camera.fx * longest_m / (rng.uniform(*fill) * width)
            else:
                Z = rng.uniform(*distance_range)
            hu = (abs(np.cos(gamma)) * half_w_m + abs(np.sin(gamma)) * half_h_m) * camera.fx / Z
            hv = (abs(np.sin(gamma)) * half_w_m + abs(np.cos(gamma)) * half_h_m) * camera.fy / Z
            uv_centre = [_uniform_or_middle(rng, hu, camera.image_size[0]),
                         _uniform_or_middle(rng, hv, camera.image_size[1])]
            xn = camera.undistort_normalized(np.array([uv_centre]))[0]
            t = Z * np.array([xn[0], xn[1], 1.0]) - R @ centre_board
            if _board_fits(camera, outline, R, t) and (accept is None or accept(i, R, t)):
                poses.append((R, t))
                break
        else:
            raise CourtsideError(
                f"could not place the board fully inside the image for view {i + 1} after "
                f"{_MAX_TRIES_PER_VIEW} tries; lower fill {fill}, max_tilt_deg {max_tilt_deg} "
                f"or margin_squares {margin_squares}, or check the distance range and the rig"
            )
    return poses


def _uniform_or_middle(rng: np.random.Generator, half: float, size: int) -> float:
    lo, hi = _IMAGE_MARGIN_PX + half, size - 1 - _IMAGE_MARGIN_PX - half
    return float(rng.uniform(lo, hi)) if hi > lo else (size - 1) / 2.0


def random_board_poses(
    camera: CameraModel,
    board: BoardSpec,
    n_views: int,
    rng: np.random.Generator,
    *,
    distance_range: tuple[float, float] | None = None,
    max_tilt_deg: float = 45.0,
    fill: tuple[float, float] = (0.25, 0.6),
    margin_squares: float = 1.0,
) -> list[Pose]:
    """Draw varied board poses in which the whole board is well inside the image.

    The board's x axis points roughly to the image right and its y axis down (in-plane
    rotation within +-30 degrees, so the orientation stays unambiguous); it is tilted by
    up to ``max_tilt_deg`` about an axis in its plane, the tilt directions spread evenly
    over the views, and its centre is put at a random image position.

    Parameters
    ----------
    camera : CameraModel
    board : BoardSpec
    n_views : int
    rng : numpy Generator
    distance_range : (float, float), optional
        Depth of the board centre in metres; by default it follows from ``fill``.
    max_tilt_deg : float
    fill : (float, float)
        Range of the board's longer side (its squares) as a fraction of the image width.
    margin_squares : float
        Width of the quiet zone that must be in the image too, in squares.

    Returns
    -------
    list of (R, t)
        ``R`` shape (3, 3), ``t`` shape (3,): ``x_cam = R @ x_board + t``. The board and its
        quiet zone lie in front of the camera, at least 10 px inside the image.

    Raises
    ------
    CourtsideError
        If no valid pose is found after many tries (board too big for the image).
    """
    return _sample_poses(camera, board, n_views, rng, distance_range=distance_range,
                         max_tilt_deg=max_tilt_deg, fill=fill, margin_squares=margin_squares)


# --- captures -----------------------------------------------------------------------------
def render_capture(
    camera: CameraModel,
    board: BoardSpec,
    n_views: int,
    *,
    seed: int,
    pose_options: Mapping | None = None,
    **render_kwargs,
) -> SyntheticCapture:
    """Render ``n_views`` photographs of ``board`` from random poses (reproducible by seed).

    ``pose_options`` go to :func:`random_board_poses` (``fill``, ``max_tilt_deg``,
    ``distance_range``); ``render_kwargs`` to :func:`render_checkerboard`.
    """
    rng = np.random.default_rng(seed)
    margin = render_kwargs.get("margin_squares", 1.0)
    poses = random_board_poses(camera, board, n_views, rng, margin_squares=margin,
                               **dict(pose_options or {}))
    views = tuple(render_checkerboard(camera, board, R, t, rng=rng, **render_kwargs)
                  for R, t in poses)
    return SyntheticCapture(camera, board, views)


def render_stereo_capture(
    left_camera: CameraModel,
    right_camera: CameraModel,
    R_right_left: np.ndarray,
    t_right_left: np.ndarray,
    board: BoardSpec,
    n_views: int,
    *,
    seed: int,
    bumped_pairs: Sequence[int] = (),
    bump_rotation_deg: float = 2.0,
    pose_options: Mapping | None = None,
    **render_kwargs,
) -> SyntheticStereoCapture:
    """Render synchronized pairs from a stereo rig, the board fully visible in both views.

    Parameters
    ----------
    left_camera, right_camera : CameraModel
    R_right_left : ndarray, shape (3, 3)
    t_right_left : ndarray, shape (3,)
        The true rig, ``x_right = R_right_left @ x_left + t_right_left``.
    board : BoardSpec
    n_views : int
    seed : int
    bumped_pairs : sequence of int
        0-based pairs in which the right camera was knocked: turned about its own centre by
        ``bump_rotation_deg`` about a random axis.
    pose_options, render_kwargs
        As for :func:`render_capture`; the fill is measured in the left image.

    Returns
    -------
    SyntheticStereoCapture
    """
    bumped = tuple(sorted({int(i) for i in bumped_pairs}))
    if any(not 0 <= i < n_views for i in bumped):
        raise CourtsideError(f"bumped pairs {bumped} must lie in 0..{n_views - 1}")
    rng = np.random.default_rng(seed)
    R_rl = np.asarray(R_right_left, float).reshape(3, 3)
    t_rl = np.asarray(t_right_left, float).reshape(3)
    bumps = {}
    for i in bumped:
        axis = rng.normal(size=3)
        bumps[i] = rotation_from_rvec(np.radians(bump_rotation_deg) * axis / np.linalg.norm(axis))
    margin = render_kwargs.get("margin_squares", 1.0)
    outline = _quiet_zone_outline(board, margin)

    def right_pose(i: int, R: np.ndarray, t: np.ndarray) -> Pose:
        R_r, t_r = R_rl @ R, R_rl @ t + t_rl
        if i in bumps:
            R_r, t_r = bumps[i] @ R_r, bumps[i] @ t_r
        return R_r, t_r

    def visible_right(i: int, R: np.ndarray, t: np.ndarray) -> bool:
        return _board_fits(right_camera, outline, *right_pose(i, R, t))

    options = {"distance_range": None, "max_tilt_deg": 45.0, "fill": (0.25, 0.6),
               **dict(pose_options or {})}
    poses = _sample_poses(left_camera, board, n_views, rng, margin_squares=margin,
                          accept=visible_right, **options)
    left_views, right_views = [], []
    for i, (R, t) in enumerate(poses):
        left_views.append(render_checkerboard(left_camera, board, R, t, rng=rng, **render_kwargs))
        right_views.append(render_checkerboard(right_camera, board, *right_pose(i, R, t),
                                               rng=rng, **render_kwargs))
    return SyntheticStereoCapture(
        SyntheticCapture(left_camera, board, tuple(left_views)),
        SyntheticCapture(right_camera, board, tuple(right_views)),
        R_rl.copy(), t_rl.copy(), bumped,
    )


def relative_pose_error_deg(stereo: SyntheticStereoCapture, pair: int) -> float:
    """Angle in degrees between the rig's rotation and the one rendered in ``pair``."""
    R_l = stereo.left.views[pair].R_cam_board
    R_r = stereo.right.views[pair].R_cam_board
    return float(np.degrees(rotation_angle(R_r @ R_l.T @ stereo.R_right_left.T)))


# --- files --------------------------------------------------------------------------------
def _capture_dict(capture: SyntheticCapture, names: Sequence[str]) -> dict:
    cam = capture.camera
    return {
        "image_size": list(cam.image_size),
        "camera_matrix": cam.K.tolist(),
        "dist_coeffs": cam.dist.tolist(),
        "views": [
            {"image": name, "R": v.R_cam_board.tolist(), "t": v.t_cam_board.tolist(),
             "corners": v.corners.tolist()}
            for name, v in zip(names, capture.views, strict=True)
        ],
    }


def _write_images(capture: SyntheticCapture, folder: Path, prefix: str) -> list[Path]:
    paths = []
    for i, view in enumerate(capture.views, start=1):
        path = folder / f"{prefix}{i:02d}.png"
        if not cv2.imwrite(str(path), view.image):
            raise CourtsideError(f"could not write {path}; check that the folder is writable")
        paths.append(path)
    return paths


def write_capture(
    capture: SyntheticCapture, folder: str | Path, prefix: str = "view"
) -> list[Path]:
    """Write the views as ``{prefix}01.png``, ``{prefix}02.png`` ... and
    ``ground_truth.json`` (format ``courtside.synthetic-capture/1``) into ``folder``.

    Returns
    -------
    list of Path
        The image files, in view order.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = _write_images(capture, folder, prefix)
    doc = {"format": "courtside.synthetic-capture/1", "board": capture.board.to_dict(),
           **_capture_dict(capture, [p.name for p in paths])}
    (folder / "ground_truth.json").write_text(json.dumps(doc, indent=1))
    return paths


def write_stereo_capture(
    stereo: SyntheticStereoCapture, folder: str | Path
) -> tuple[list[Path], list[Path]]:
    """Write ``left01.png`` ..., ``right01.png`` ... and ``ground_truth.json`` (format
    ``courtside.synthetic-stereo/1``, with the true rig and the bumped pairs, 0-based).

    Returns
    -------
    (list of Path, list of Path)
        The left and the right image files, in pair order.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    left = _write_images(stereo.left, folder, "left")
    right = _write_images(stereo.right, folder, "right")
    doc = {
        "format": "courtside.synthetic-stereo/1",
        "board": stereo.left.board.to_dict(),
        "R_right_left": stereo.R_right_left.tolist(),
        "t_right_left": stereo.t_right_left.tolist(),
        "bumped_pairs": list(stereo.bumped_pairs),
        "left": _capture_dict(stereo.left, [p.name for p in left]),
        "right": _capture_dict(stereo.right, [p.name for p in right]),
    }
    (folder / "ground_truth.json").write_text(json.dumps(doc, indent=1))
    return left, right
