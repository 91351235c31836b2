"""Where the paint really is, measured along the image normals of the model's edge samples.

:func:`measure_steps` looks along each sample's normal for the step from the court to the
bright paint: the peak of a smoothed derivative of the intensity profile, refined to a
fraction of a pixel by a parabola through its top. This is the "moving edges" measurement of
model-based trackers (Bouthemy 1989; Drummond and Cipolla, "Real-time visual tracking of
complex structures", PAMI 2002), on the known court model.

A painted line only a few pixels wide blurs its two edges into each other, and each
derivative peak is pushed away from the other edge (by a tenth of a pixel at 4 px wide and
a blur of 1 px). With ``profile_fit`` the peak is therefore refined by fitting the whole
profile across the line, :func:`courtside.core.court.line_profile.fit_line_profiles`: the
court, the paint and the far side's levels, both edges and the blur, jointly.

A line too thin for two edges (kind 1) is measured at its centre, as the centroid of its
brightness above the background (unbiased by a symmetric blur), or with ``profile_fit`` as
the midpoint of the fitted profile's edges: the court's colour often changes at a line, and
a centroid over one background level leans towards the brighter side.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .line_profile import fit_line_profiles

_STEP_PX = 0.25               # profile sampling step along the normal, pixels
_MAX_WIDTH_PX = 40.0


def luminance(image: np.ndarray) -> np.ndarray:
    """A float32 brightness image, shape (H, W), from BGR (or grayscale) uint8."""
    img = np.asarray(image)
    if img.ndim == 3:
        img = cv2.cvtColor(img[..., :3], cv2.COLOR_BGR2GRAY) if img.dtype == np.uint8 \
            else img[..., :3].mean(axis=2)
    return np.ascontiguousarray(img, dtype=np.float32)


@dataclass(frozen=True)
class StepMeasurements:
    """What :func:`measure_steps` found along each sample's normal.

    Attributes
    ----------
    uv : ndarray, shape (M, 2)
        The measured edge (or centre) point in distorted pixels; NaN where none was found.
    found : ndarray of bool, shape (M,)
    contrast : ndarray, shape (M,)
        The step's height (grey levels), for weighting and for reports.
    """

    uv: np.ndarray
    found: np.ndarray
    contrast: np.ndarray


def measure_steps(gray: np.ndarray, uv: np.ndarray, normal: np.ndarray, kind: np.ndarray,
                  width_px: np.ndarray, *, search_px: float, smooth_px: float = 0.8,
                  profile_fit: bool = False) -> StepMeasurements:
    """Find the court-to-paint step (kind 0) or the paint's centre (kind 1) near each sample.

    Parameters
    ----------
    gray : ndarray, shape (H, W)
        :func:`luminance` of the image.
    uv : ndarray, shape (M, 2)
        The predicted points, distorted pixels.
    normal : ndarray, shape (M, 2)
        Unit image normals, pointing from the court into the paint (for an edge) or across
        the line (for a centre).
    kind : ndarray of int, shape (M,)
    width_px : ndarray, shape (M,)
        The predicted width of the line in the image along the normal.
    search_px : float
        How far along the normal, each way, to look.
    smooth_px : float
        The std of the Gaussian derivative applied along the profile.
    profile_fit : bool
        Refine each edge by fitting the profile across its whole line (see the module's
        docstring).

    Returns
    -------
    StepMeasurements
    """
    M = len(uv)
    # a line wider than this in the image is measured at its edges alone: the profile of a
    # near line is not let to make every profile long
    width_px = np.clip(np.nan_to_num(width_px, nan=1.0, posinf=_MAX_WIDTH_PX), 0.0,
                       _MAX_WIDTH_PX)
    half = search_px + np.max(width_px, initial=0.0) + 4.0 * smooth_px + 2.0
    s = np.arange(-half, half + 1e-9, _STEP_PX)
    pts = uv[:, None, :] + s[None, :, None] * normal[:, None, :]
    prof = cv2.remap(gray, pts[..., 0].astype(np.float32), pts[..., 1].astype(np.float32),
                     cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)   # (M, S)
    sig = smooth_px / _STEP_PX
    rad = int(np.ceil(4 * sig))
    x = np.arange(-rad, rad + 1)
    g = np.exp(-0.5 * (x / sig) ** 2)
    g /= g.sum()
    smooth = cv2.filter2D(prof, -1, g[None, :], borderType=cv2.BORDER_REPLICATE)
    deriv = np.gradient(smooth, axis=1) / _STEP_PX
    window = np.abs(s) <= search_px
    out = np.full((M, 2), np.nan)
    found = np.zeros(M, bool)
    contrast = np.zeros(M)
    # a robust noise level of the derivative, from the whole set of profiles
    # (every fourth sample along the profiles: the smoothed samples are correlated anyway)
    sub = deriv[:, ::4]
    noise = 1.4826 * np.median(np.abs(sub - np.median(sub))) + 1e-6

    edge = kind == 0
    if np.any(edge):
        d = np.where(window[None, :], deriv[edge], -np.inf)
        j = np.argmax(d, axis=1)
        j = np.clip(j, 1, len(s) - 2)
        rows = np.arange(d.shape[0])
        y0, y1, y2 = deriv[edge][rows, j - 1], deriv[edge][rows, j], deriv[edge][rows, j + 1]
        denom = y0 - 2 * y1 + y2
        frac = np.where(denom < 0, 0.5 * (y0 - y2) / np.where(denom < 0, denom, -1), 0.0)
        pos = s[j] + np.clip(frac, -1, 1) * _STEP_PX
        # the step must be a real one: well above the noise, paint brighter than court
        lo = _sample(smooth[edge], s, pos - 1.5 - 2 * smooth_px)
        hi = _sample(smooth[edge], s, pos + np.minimum(1.5 + 2 * smooth_px,
                                                       np.maximum(width_px[edge] - 1, 0.5)))
        step = hi - lo
        ok = (y1 > 6 * noise) & (step > 12.0) & (np.abs(s[j]) < search_px)
        if profile_fit:     # and the profile must be a line: paint brighter than both sides
            pos, _, line_like = fit_line_profiles(prof[edge], s, pos, width_px[edge],
                                                  blur_px=max(smooth_px, 0.7))
            ok &= line_like
        idx = np.flatnonzero(edge)
        out[idx] = uv[idx] + pos[:, None] * normal[idx]
        found[idx] = ok
        contrast[idx] = step
    thin = ~edge
    if np.any(thin):
        idx = np.flatnonzero(thin)
        p = smooth[thin]
        w = np.maximum(width_px[thin], 1.0)
        inwin = window[None, :]
        peak = np.argmax(np.where(inwin, p, -np.inf), axis=1)
        centre = s[peak]
        reach = 0.5 * w + 2.0 * smooth_px + 1.0
        near = np.abs(s[None, :] - centre[:, None]) <= reach[:, None]
        ring = (np.abs(s[None, :] - centre[:, None]) > reach[:, None] + 1.0) & \
            (np.abs(s[None, :] - centre[:, None]) <= reach[:, None] + 4.0)
        bg = _row_medians(prof[thin], ring)
        mass = np.clip(prof[thin] - bg[:, None], 0, None) * near
        total = mass.sum(axis=1)
        pos = (mass * s[None, :]).sum(axis=1) / np.maximum(total, 1e-9)
        height = p[np.arange(len(idx)), peak] - bg
        ok = (height > 12.0) & (total * _STEP_PX > 6.0) & (np.abs(centre) < search_px)
        if profile_fit:     # two background levels: the centroid leans to the brighter side
            near_edge, far_edge, fitted = fit_line_profiles(
                prof[thin], s, pos - 0.5 * w, w, blur_px=max(smooth_px, 0.7))
            pos = np.where(fitted, 0.5 * (near_edge + far_edge), pos)
            ok &= fitted
        out[idx] = uv[idx] + pos[:, None] * normal[idx]
        found[idx] = ok
        contrast[idx] = height
    return StepMeasurements(out, found, contrast)


def _sample(rows: np.ndarray, s: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Each row of ``rows`` (sampled at ``s``) linearly interpolated at ``at[i]``."""
    f = (np.clip(at, s[0], s[-1]) - s[0]) / (s[1] - s[0])
    i = np.clip(np.floor(f).astype(int), 0, len(s) - 2)
    w = f - i
    r = np.arange(len(rows))
    return (1 - w) * rows[r, i] + w * rows[r, i + 1]


def _row_medians(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """The median of each row of ``values`` (M, S) over its ``mask``ed entries; NaN where
    a row has none. (``np.nanmedian`` along an axis, without its masked arrays.)"""
    k = mask.sum(axis=1)
    ordered = np.sort(np.where(mask, values, np.inf), axis=1)
    rows = np.arange(len(values))
    lo = ordered[rows, np.clip((k - 1) // 2, 0, None)]
    hi = ordered[rows, np.clip(k // 2, 0, values.shape[1] - 1)]
    return np.where(k > 0, 0.5 * (lo + hi), np.nan)
