"""Whether a camera's frames carry their colour at full resolution.

Video as cameras stream it (MJPG, H.264: 4:2:0 or 4:2:2) keeps its colour at half the
resolution of its brightness, in one direction or both, and a Bayer sensor's demosaicing does
much the same. Where the colour is
coarser than the pixels, a ball's centre read from its colour keeps a bias of a tenth of a
pixel or more beside a line, the same way frame after frame (the colour under the ball mixes
with the line's): the pixel fit then allows for a persistent centring bias
(:data:`~.pixel_fit.BIAS_SCALE`). Frames with full-resolution colour (lossless renders,
three-sensor cameras) lack it, and their fit may believe its pixels more.

The test is self-referenced, so that it depends little on what the scene holds: the colour
planes' detail at the pixel scale (second differences, along the rows and along the columns
apart, the smaller of the two), over their detail at twice that scale (the same differences
of the planes halved by area averaging). Colour upsampled from half resolution has little
detail at the pixel scale. Measured: 0.61-0.68 on this project's MJPG and H.264 files
(4:2:0), 0.42-0.50 for JPEG at 4:2:0 and 4:2:2, 0.78-0.83 at 4:4:4 (its quantization
smooths the colour too), 0.60-0.68 on real colour photographs (JPEG from a Bayer sensor),
against 1.04-1.10 for rendered rallies written losslessly.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

FULL_COLOUR_ABOVE = 0.85
"""Detail ratio above which a frame's colour counts as full resolution (between 0.68, the
most of the 4:2:0 files measured, and 1.04, the least of the lossless renders)."""
CROP = 256
"""Side of the central square the ratio is measured on, px."""

_SECOND_DIFF = np.array([[-0.5, 1.0, -0.5]], np.float32)


def _detail(plane: np.ndarray, kernel: np.ndarray) -> float:
    return float(np.sqrt(np.mean(cv2.filter2D(plane, -1, kernel)[1:-1, 1:-1] ** 2)))


def chroma_detail(frame_bgr: np.ndarray) -> float:
    """The colour planes' detail at the pixel scale over that at twice the scale.

    Measured along the rows and along the columns apart (second differences), the smaller
    of the two: 4:2:2 video halves the colour along the rows only.

    Parameters
    ----------
    frame_bgr : ndarray, shape (H, W, 3), uint8
        A frame; its central :data:`CROP` x :data:`CROP` square is measured (all of it
        when smaller).

    Returns
    -------
    ratio : float
        About 0.4-0.7 for colour upsampled from half resolution, above 1 for full-resolution
        colour with sensor noise; NaN for a frame without colour detail at all (grey).
    """
    h, w = frame_bgr.shape[:2]
    y0, x0 = max((h - CROP) // 2, 0), max((w - CROP) // 2, 0)
    crop = frame_bgr[y0:y0 + CROP, x0:x0 + CROP]
    crop = crop[: crop.shape[0] // 2 * 2, : crop.shape[1] // 2 * 2]
    if crop.shape[0] < 8 or crop.shape[1] < 8:
        return float("nan")
    ycc = cv2.cvtColor(crop, cv2.COLOR_BGR2YCrCb).astype(np.float32)
    ratios = []
    for kernel in (_SECOND_DIFF, _SECOND_DIFF.T):
        fine = coarse = 0.0
        for c in (1, 2):
            plane = np.ascontiguousarray(ycc[..., c])
            half = cv2.resize(plane, (plane.shape[1] // 2, plane.shape[0] // 2),
                              interpolation=cv2.INTER_AREA)
            fine += _detail(plane, kernel)
            coarse += _detail(half, kernel)
        ratios.append(fine / coarse if coarse > 1e-6 else float("nan"))
    return float(np.min(ratios)) if np.all(np.isfinite(ratios)) else float("nan")


def full_colour(ratios) -> bool | None:
    """Whether frames carry full-resolution colour, from their :func:`chroma_detail`.

    Parameters
    ----------
    ratios : iterable of float
        The ratios measured on some of the frames (NaN for grey ones).

    Returns
    -------
    full : bool or None
        The median ratio above :data:`FULL_COLOUR_ABOVE`; None when no ratio is finite.
    """
    r = np.asarray([x for x in ratios if np.isfinite(x)], float)
    return None if r.size == 0 else bool(np.median(r) > FULL_COLOUR_ABOVE)


def both_full_colour(full: Sequence[bool | None]) -> bool:
    """Whether both cameras' frames are known to carry full-resolution colour (each
    camera's :func:`full_colour`, None when unknown)."""
    return len(full) >= 2 and all(x is True for x in full[:2])
