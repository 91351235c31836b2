"""Rejection of outlier corners and views, at stated thresholds.

A corner is an outlier when its reprojection error exceeds ``CORNER_SIGMAS`` robust
standard deviations (the scale from the median error, as for a Rayleigh distribution).
A view is rejected when more than ``VIEW_OUTLIER_SHARE`` of its corners are outliers, or
when its RMS exceeds ``VIEW_RMS_FACTOR`` times the median view RMS and ``VIEW_RMS_FLOOR_PX``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

CORNER_SIGMAS = 5.0
VIEW_OUTLIER_SHARE = 0.2
VIEW_RMS_FACTOR = 3.0
VIEW_RMS_FLOOR_PX = 0.3


@dataclass(frozen=True)
class OutlierDecision:
    masks: tuple[np.ndarray, ...]  # per view, True = corner used
    rejected_views: dict[int, str]  # view index -> reason
    threshold_px: float


def find_outliers(residuals: Sequence[np.ndarray], masks: Sequence[np.ndarray], *,
                  min_views: int = 3) -> OutlierDecision:
    """Decide which corners and views to leave out.

    Parameters
    ----------
    residuals : sequence of ndarray, shape (N_i, 2)
        Per view, reprojection residuals (NaN where a corner is already masked).
    masks : sequence of ndarray of bool, shape (N_i,)
    min_views : int
        Never reject views below this count.
    """
    err = [np.linalg.norm(r, axis=1) for r in residuals]
    pooled = np.concatenate([e[m & np.isfinite(e)] for e, m in zip(err, masks, strict=True)])
    sigma = np.median(pooled) / np.sqrt(2.0 * np.log(2.0)) if len(pooled) else 0.0
    thr = CORNER_SIGMAS * sigma
    new_masks = [m & np.isfinite(e) & (e <= thr) for e, m in zip(err, masks, strict=True)]
    view_rms = np.array([np.sqrt(np.mean(e[m] ** 2)) if m.any() else np.inf
                         for e, m in zip(err, masks, strict=True)])
    median_rms = float(np.median(view_rms[np.isfinite(view_rms)]))
    rejected: dict[int, str] = {}
    candidates = []
    for i, (m_old, m_new) in enumerate(zip(masks, new_masks, strict=True)):
        share = 1.0 - m_new.sum() / max(m_old.sum(), 1)
        if share > VIEW_OUTLIER_SHARE:
            candidates.append((share * 10, i, f"{share:.0%} of its corners are outliers "
                                              f"(> {thr:.2f} px)"))
        elif view_rms[i] > max(VIEW_RMS_FACTOR * median_rms, VIEW_RMS_FLOOR_PX):
            candidates.append((view_rms[i] / median_rms, i,
                               f"RMS {view_rms[i]:.2f} px is over {VIEW_RMS_FACTOR:g}x the "
                               f"median view ({median_rms:.2f} px)"))
    n_left = len(masks)
    for _, i, reason in sorted(candidates, reverse=True):
        if n_left - 1 < min_views:
            break
        rejected[i] = reason
        n_left -= 1
    return OutlierDecision(tuple(new_masks), rejected, float(thr))
