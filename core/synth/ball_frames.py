"""Rendered high-speed camera frames of a tennis ball crossing a court, with ground truth.

The scene is a static court-coloured background with white lines and a resting ball-coloured
object, a moving player-sized blob (dark body, skin-coloured head) and the ball itself. The
ball is drawn with sub-pixel accuracy: its coverage is computed on a 4x supersampled grid in
a small region of interest around it and averaged down, and motion blur averages several
sub-frame positions over the exposure. Only these regions are redrawn per frame, on a copy
of the shared background, so rendering is fast.

Pixel (0, 0) is the centre of the top-left pixel (OpenCV convention).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import cv2
import numpy as np

#: Optic yellow in BGR (OpenCV hue ~34 on its 0-180 scale, saturation ~200, value 230).
BALL_BGR = (50.0, 230.0, 210.0)
COURT_BGR = (60, 125, 55)          # hard-court green
LINE_BGR = (245, 245, 245)
BODY_BGR = (45, 35, 30)            # dark shirt
SKIN_BGR = (130, 165, 225)         # skin, hue ~12: outside the ball gate
SUPERSAMPLE = 4
BLUR_SUBFRAMES = 7
NOISE_BANK = 8

BallPath = Callable[[float], tuple[float, float, float]] | np.ndarray


@dataclass(frozen=True)
class BallFrameTruth:
    """Ground truth of a rendered sequence.

    Attributes
    ----------
    uv : ndarray, shape (n, 2)
        Ball centre per frame at the middle of the exposure, full-resolution pixels.
    radius_px : ndarray, shape (n,)
        Ball radius per frame.
    player_box : ndarray, shape (n, 4)
        Player blob bounding box ``(x0, y0, x1, y1)`` per frame.
    static_uv : tuple of float
        Centre of the resting ball-coloured object.
    """

    uv: np.ndarray
    radius_px: np.ndarray
    player_box: np.ndarray
    static_uv: tuple[float, float]


def default_ball_path(image_size: tuple[int, int] = (1280, 720), *, fps: float = 340.0,
                      speed_px_s: float = 1400.0) -> Callable[[float], tuple[float, float, float]]:
    """A ball flying left to right on a parabola across the frame, radius 4.5 to 6 px.

    Parameters
    ----------
    image_size : (width, height)
    fps : float
        Only used to keep the path inside the frame for a few hundred frames.
    speed_px_s : float
        Horizontal speed in pixels per second (1400 px/s is ~4 px per frame at 340 fps).

    Returns
    -------
    callable
        ``path(t_seconds) -> (u, v, radius_px)``.
    """
    w, h = image_size
    span = w - 160.0

    def path(t: float) -> tuple[float, float, float]:
        s = (speed_px_s * t) % (2.0 * span)
        u = 80.0 + (s if s <= span else 2.0 * span - s)   # bounce off the frame's sides
        x = (u - 80.0) / span
        v = 0.2 * h + 0.55 * h * (4.0 * (x - 0.5) ** 2) + 7.0 * np.sin(9.0 * t)
        r = 4.5 + 1.5 * x
        return float(u), float(v), float(r)

    del fps
    return path


def _background(image_size: tuple[int, int], static_uv: tuple[float, float],
                static_r: float) -> np.ndarray:
    w, h = image_size
    bg = np.empty((h, w, 3), np.uint8)
    bg[:] = COURT_BGR
    s = w / 1280.0
    for p, q in (((0.05, 0.85), (0.95, 0.85)), ((0.2, 0.3), (0.8, 0.3)),
                 ((0.05, 0.85), (0.2, 0.3)), ((0.95, 0.85), (0.8, 0.3)),
                 ((0.5, 0.3), (0.5, 0.6)), ((0.1, 0.6), (0.9, 0.6))):
        cv2.line(bg, (int(p[0] * w * 16), int(p[1] * h * 16)),
                 (int(q[0] * w * 16), int(q[1] * h * 16)), LINE_BGR,
                 max(2, round(5 * s)), cv2.LINE_AA, 4)
    cv2.circle(bg, (round(static_uv[0] * 16), round(static_uv[1] * 16)), round(static_r * 16),
               BALL_BGR, -1, cv2.LINE_AA, 4)
    return bg


def _ball_coverage(centres: np.ndarray, radius: float, x0: int, y0: int, rw: int,
                   rh: int) -> np.ndarray:
    """Mean coverage (0..1) of a disk at several sub-frame centres over an ROI's pixels."""
    s = SUPERSAMPLE
    xs = x0 + (np.arange(rw * s) + 0.5) / s - 0.5
    ys = y0 + (np.arange(rh * s) + 0.5) / s - 0.5
    acc = np.zeros((rh * s, rw * s), np.float32)
    r2 = radius * radius
    for cu, cv in centres:
        dx2 = (xs - cu) ** 2
        dy2 = (ys - cv) ** 2
        acc += (dy2[:, None] + dx2[None, :] <= r2)
    acc /= len(centres)
    return acc.reshape(rh, s, rw, s).mean(axis=(1, 3))


def _path_at(path: BallPath, frame: float, fps: float) -> tuple[float, float, float]:
    if callable(path):
        return path(frame / fps)
    arr = np.asarray(path, float)
    i = int(np.clip(np.floor(frame), 0, len(arr) - 1))
    j = min(i + 1, len(arr) - 1)
    a = float(np.clip(frame - i, 0.0, 1.0))
    u, v, r = (1 - a) * arr[i] + a * arr[j]
    return float(u), float(v), float(r)


def iter_ball_frames(n: int, *, image_size: tuple[int, int] = (1280, 720), seed: int = 0,
                     fps: float = 340.0, ball_path_px: BallPath | None = None,
                     blur: bool = True, exposure: float = 0.8, distractors: bool = True,
                     noise_std: float = 3.0
                     ) -> Iterator[tuple[np.ndarray, tuple[float, float], dict]]:
    """Yield rendered frames one at a time (constant memory).

    Yields ``(frame_bgr, (u, v), info)`` where ``info`` holds ``radius_px``, ``player_box``
    and ``static_uv``. See :func:`render_ball_frames` for the parameters.
    """
    w, h = image_size
    rng = np.random.default_rng(seed)
    path = ball_path_px if ball_path_px is not None else default_ball_path(image_size, fps=fps)
    static_uv = (0.86 * w + 0.37, 0.16 * h + 0.21)
    static_r = 5.5
    bg = _background(image_size, static_uv, static_r) if distractors else \
        _background(image_size, (-100.0, -100.0), 1.0)
    bank = []
    for _ in range(NOISE_BANK if noise_std > 0 else 0):
        nz = np.empty((h, w, 3), np.int16)
        cv2.randn(nz, 0.0, float(noise_std))
        bank.append(nz)
    cv2.setRNGSeed(int(seed))   # cv2.randn above uses OpenCV's RNG; reseed for the next call
    order = rng.integers(0, max(len(bank), 1), size=n)
    pw, ph = int(0.05 * w), int(0.22 * h)      # player size
    for i in range(n):
        frame = bg.copy()
        box = np.array([-1, -1, -1, -1], float)
        if distractors:
            # the player walks along the near baseline, away from the resting ball
            px = 0.15 * w + 0.45 * w * (0.5 - 0.5 * np.cos(2 * np.pi * i / 240.0))
            py = 0.62 * h + 0.04 * h * np.sin(2 * np.pi * i / 90.0)
            cx, cy = int(px * 16), int(py * 16)
            cv2.ellipse(frame, (cx, cy), (pw * 8, ph * 8), 0.0, 0.0, 360.0, BODY_BGR, -1,
                        cv2.LINE_AA, 4)
            cv2.circle(frame, (cx, cy - int(ph * 0.62 * 16)), int(pw * 0.45 * 16), SKIN_BGR,
                       -1, cv2.LINE_AA, 4)
            box = np.array([px - pw / 2, py - ph * 0.62 - pw * 0.45, px + pw / 2, py + ph / 2])
        u, v, r = _path_at(path, float(i), fps)
        if blur:
            offs = (np.arange(BLUR_SUBFRAMES) + 0.5) / BLUR_SUBFRAMES - 0.5
            centres = np.array([_path_at(path, i + exposure * o, fps)[:2] for o in offs])
        else:
            centres = np.array([[u, v]])
        m = r + 2.0
        x0 = max(int(np.floor(centres[:, 0].min() - m)), 0)
        y0 = max(int(np.floor(centres[:, 1].min() - m)), 0)
        x1 = min(int(np.ceil(centres[:, 0].max() + m)) + 1, w)
        y1 = min(int(np.ceil(centres[:, 1].max() + m)) + 1, h)
        if x1 > x0 and y1 > y0:
            cov = _ball_coverage(centres, r, x0, y0, x1 - x0, y1 - y0)[..., None]
            roi = frame[y0:y1, x0:x1].astype(np.float32)
            roi = roi * (1.0 - cov) + np.array(BALL_BGR, np.float32) * cov
            frame[y0:y1, x0:x1] = np.clip(roi + 0.5, 0, 255).astype(np.uint8)
        if bank:
            frame = cv2.add(frame, bank[order[i]], dtype=cv2.CV_8U)
        yield frame, (u, v), {"radius_px": r, "player_box": box, "static_uv": static_uv}


def render_ball_frames(n: int, *, image_size: tuple[int, int] = (1280, 720), seed: int = 0,
                       fps: float = 340.0, ball_path_px: BallPath | None = None,
                       blur: bool = True, exposure: float = 0.8, distractors: bool = True,
                       noise_std: float = 3.0) -> tuple[list[np.ndarray], BallFrameTruth]:
    """Render ``n`` frames of a ball moving along a 2D path, with ground truth.

    Parameters
    ----------
    n : int
        Number of frames (each 1280x720 frame is 2.8 MB: use :func:`iter_ball_frames` for
        long sequences).
    image_size : (width, height)
    seed : int
        Seeds the sensor noise.
    fps : float
        Frame rate; the path is evaluated at ``t = frame / fps`` seconds.
    ball_path_px : callable or ndarray, shape (n, 3), optional
        ``path(t_seconds) -> (u, v, radius_px)`` or per-frame rows ``(u, v, radius_px)``
        (linearly interpolated within the exposure). Default: :func:`default_ball_path`.
    blur : bool
        Average ``BLUR_SUBFRAMES`` positions over the exposure (motion blur).
    exposure : float
        Exposure as a fraction of the frame interval, centred on the frame time.
    distractors : bool
        Draw the moving player blob and the resting ball-coloured object.
    noise_std : float
        Gaussian sensor noise per channel, grey levels.

    Returns
    -------
    frames : list of ndarray, shape (height, width, 3), uint8, BGR
    truth : BallFrameTruth
    """
    frames, uv, rad, boxes = [], [], [], []
    static_uv = (0.0, 0.0)
    for frame, c, info in iter_ball_frames(
            n, image_size=image_size, seed=seed, fps=fps, ball_path_px=ball_path_px,
            blur=blur, exposure=exposure, distractors=distractors, noise_std=noise_std):
        frames.append(frame)
        uv.append(c)
        rad.append(info["radius_px"])
        boxes.append(info["player_box"])
        static_uv = info["static_uv"]
    truth = BallFrameTruth(uv=np.array(uv, float).reshape(-1, 2), radius_px=np.array(rad),
                           player_box=np.array(boxes).reshape(-1, 4), static_uv=static_uv)
    return frames, truth
