"""Rendered checkerboard photographs with exact ground truth, for calibration tests.

Each photograph is rendered the way a camera forms it: every sub-pixel's viewing ray
(through the synth's own lens, :mod:`.lens`, any of its models) is intersected with the
board plane and coloured by the board's squares; the sub-pixels of a pixel are averaged
(the pixel's area integral, i.e. anti-aliasing), then the optics blur the image, the
lighting is uneven and the sensor adds noise. The ground-truth corners are the same lens's
projections of the board's inner corners, so a detector that finds them to within its
accuracy proves itself, and a calibration that recovers the camera proves itself. Nothing
here calls the lens methods of :class:`CameraModel` (no "inverse crime": the truth does not
share code with what is fitted to it).

Pixel (0, 0) is the centre of the top-left pixel, as in OpenCV: pixel ``i`` covers
``[i - 0.5, i + 0.5)`` and its ``s`` sub-pixels sit at ``i + (k + 0.5) / s - 0.5``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import cv2
import numpy as np

from ..board.spec import BoardSpec
from ..errors import CourtsideError
from ..geometry.camera import CameraModel
from .board_shape import BentBoard
from .lens import project_camera_points, project_points
from .lens_grid import subpixel_ray_bands

BLACK_LEVEL = 30.0
WHITE_LEVEL = 220.0
BACKGROUND_LEVEL = 120.0
_CHUNK_SUBPIXELS = 1 << 18
_RAY_BAND_SUBPIXELS = 1 << 16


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


# --- rendering ----------------------------------------------------------------------------
def _intrinsics_key(camera: CameraModel) -> tuple:
    return (camera.fx, camera.fy, camera.cx, camera.cy, camera.skew,
            tuple(float(d) for d in camera.dist), camera.image_size, camera.model)


@functools.lru_cache(maxsize=4)
def _undistorted_subpixel_grid(key: tuple, supersample: int) -> tuple[np.ndarray, np.ndarray]:
    """Undistorted normalized coordinates of every sub-pixel sample of a camera.

    Sample ``(j, i)`` of pixel ``(row, col)`` is stored at ``[row * s + j, col * s + i]`` and
    sits at pixel offset ``(i + (j + 0.5) / s) / s - 0.5`` across and
    ``(j + (i + 0.5) / s) / s - 0.5`` down: the regular grid ``(k + 0.5) / s - 0.5`` sheared
    by less than a sub-pixel so that the ``s * s`` samples have ``s * s`` distinct columns
    and rows (an "n-rooks" pattern, :func:`.lens_grid.subpixel_offsets`). An edge near a
    pixel axis then moves the pixel's value in ``s * s`` steps, not ``s``, which quarters
    the aliasing error of the corners at ``s = 4``; the pattern is centred on the pixel
    centre and symmetric under a half turn, so it biases nothing.

    Expensive and independent of the board's pose, hence cached. The rays are the synth
    lens's (:func:`.lens_grid.subpixel_ray_bands`, exact to 1e-10 in normalized units);
    samples where the distortion cannot be inverted (outside the lens's field) are NaN, and
    see the background.

    Returns
    -------
    xn, yn : ndarray, shape (H * s, W * s), float32, read-only
        The ray of each sample is ``(xn, yn, 1)``.
    """
    fx, fy, cx, cy, skew, dist, (width, height), model = key
    camera = CameraModel(fx, fy, cx, cy, skew, np.array(dist), (width, height), model)
    s = supersample
    out = [np.empty((height * s, width * s), np.float32) for _ in range(2)]
    rows = max(1, _RAY_BAND_SUBPIXELS // (width * s * s))
    for r0, r1, x, y, _ in subpixel_ray_bands(camera, s, rows):
        # Phase-major (j * s + i, row, col) to the interleaved (row * s + j, col * s + i).
        for grid, a in zip(out, (x, y), strict=True):
            band = a.reshape(s, s, r1 - r0, width).transpose(2, 0, 3, 1)
            grid[r0 * s : r1 * s] = band.reshape((r1 - r0) * s, width * s)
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
    uv, valid = project_camera_points(camera, quiet_zone_outline(board, margin_squares, n=32)
                                      @ R.T + t)
    if valid.all():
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
    shape: BentBoard | None = None,
) -> RenderedView:
    """Render a grayscale photograph of a checkerboard and its true corners.

    Parameters
    ----------
    camera : CameraModel
        The true camera, any lens model; the image has its ``image_size``.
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
    shape : BentBoard, optional
        The board bent out of its plane (each ray meets the bent surface; the true corners
        are the bent corners' projections). Flat without it.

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
            if shape is None:
                w = Hi[2, 0] * x + Hi[2, 1] * y + Hi[2, 2]
                inv = 1.0 / w
                bx = (Hi[0, 0] * x + Hi[0, 1] * y + Hi[0, 2]) * inv
                by = (Hi[1, 0] * x + Hi[1, 1] * y + Hi[1, 2]) * inv
            else:   # the ray (x, y, 1) in the board frame, from the camera's centre there
                x64, y64 = x.astype(np.float64), y.astype(np.float64)
                d = [R[0, k] * x64 + R[1, k] * y64 + R[2, k] for k in range(3)]
                bx, by, w = shape.intersect(-R.T @ t, *d)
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
    corners, _ = project_points(camera, R, t,
                                board.object_points() if shape is None else shape.points())
    return RenderedView(image_u8, corners, R.copy(), t.copy())


# --- the board's outline -------------------------------------------------------------------
def quiet_zone_outline(board: BoardSpec, margin_squares: float, n: int = 16) -> np.ndarray:
    """Points along the outer edge of the board's quiet zone, shape (4 * n, 3)."""
    sq = board.square_m
    q = margin_squares * sq
    x0, x1 = -sq - q, board.cols * sq + q
    y0, y1 = -sq - q, board.rows * sq + q
    a = np.linspace(0.0, 1.0, n, endpoint=False)
    xs = np.concatenate([x0 + a * (x1 - x0), np.full(n, x1), x1 - a * (x1 - x0), np.full(n, x0)])
    ys = np.concatenate([np.full(n, y0), y0 + a * (y1 - y0), np.full(n, y1), y1 - a * (y1 - y0)])
    return np.column_stack([xs, ys, np.zeros(4 * n)])
