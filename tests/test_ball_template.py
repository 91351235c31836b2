"""The fitted motion-blurred disc (courtside.core.tracking.ball_template) against the
coverage centroid, on coverage maps rendered by other code: a disc supersampled in space
and in time along its path, blurred by a Gaussian lens, with noise."""

import cv2
import numpy as np
import pytest

from courtside.core.tracking.ball_template import fit_ball_centre

SS = 8       # spatial supersampling
STEPS = 24   # positions of the ball during the exposure


def _coverage(centre, radius, streak, angle, blur, size=17):
    """Coverage of a ``size`` x ``size`` window by a ball whose mid-exposure centre is
    ``centre`` (window pixels, (0, 0) the top-left pixel's centre)."""
    ys, xs = np.mgrid[0:size * SS, 0:size * SS]
    xs = (xs + 0.5) / SS - 0.5
    ys = (ys + 0.5) / SS - 0.5
    acc = np.zeros(xs.shape)
    for s in (np.arange(STEPS) + 0.5) / STEPS - 0.5:
        cx = centre[0] + s * streak * np.cos(angle)
        cy = centre[1] + s * streak * np.sin(angle)
        acc += (xs - cx) ** 2 + (ys - cy) ** 2 <= radius * radius
    cov = (acc / STEPS).reshape(size, SS, size, SS).mean(axis=(1, 3))
    return cv2.GaussianBlur(cov, (0, 0), blur) if blur > 0 else cov


def _centroid(a, mask):
    ys, xs = np.nonzero(mask)
    w = a[mask]
    return float(w @ xs / w.sum()), float(w @ ys / w.sum())


@pytest.mark.parametrize(("radius", "streak", "blur"),
                         [(2.5, 0.0, 0.4), (3.0, 2.5, 0.6), (2.2, 6.0, 0.5), (4.0, 1.0, 0.8)])
def test_the_fit_is_unbiased_and_beats_the_centroid(radius, streak, blur):
    rng = np.random.default_rng(7)
    err_fit, err_cen = [], []
    for _ in range(40):
        true = (8.0 + rng.uniform(-0.5, 0.5), 8.0 + rng.uniform(-0.5, 0.5))
        cov = _coverage(true, radius, streak, rng.uniform(0, np.pi), blur)
        mask = cv2.dilate((cov > 0.05).astype(np.uint8), np.ones((3, 3), np.uint8),
                          iterations=2).astype(bool)
        a = (cov + rng.normal(0.0, 0.04, cov.shape)) * mask
        start = _centroid(a, mask)
        fit = fit_ball_centre(a, mask, start)
        err_fit.append(np.subtract(fit, true))
        err_cen.append(np.subtract(start, true))
    ef, ec = np.array(err_fit), np.array(err_cen)
    rms_fit = np.sqrt(np.mean(ef ** 2))
    rms_cen = np.sqrt(np.mean(ec ** 2))
    assert np.abs(ef.mean(axis=0)).max() < 0.02
    assert rms_fit < 0.6 * rms_cen
    assert rms_fit < 0.06


def test_a_noiseless_streak_is_found_to_a_hundredth_of_a_pixel():
    cov = _coverage((8.31, 7.77), 2.6, 4.0, 0.6, 0.5)
    mask = cv2.dilate((cov > 0.05).astype(np.uint8), np.ones((3, 3), np.uint8),
                      iterations=2).astype(bool)
    u, v = fit_ball_centre(cov * mask, mask, _centroid(cov * mask, mask))
    assert abs(u - 8.31) < 0.01 and abs(v - 7.77) < 0.01


def test_too_few_pixels_no_coverage_or_a_wild_fit_keep_the_centroid():
    mask = np.zeros((9, 9), bool)
    mask[4, 3:6] = True
    a = np.where(mask, 1.0, 0.0)
    assert fit_ball_centre(a, mask, (4.0, 4.0)) == (4.0, 4.0)
    big = np.ones((9, 9), bool)
    assert fit_ball_centre(np.zeros((9, 9)), big, (4.2, 3.9)) == (4.2, 3.9)
    nan = np.full((9, 9), np.nan)
    assert fit_ball_centre(nan, big, (4.2, 3.9)) == (4.2, 3.9)
    # a fit that leaves its start by more than 1.5 px is not believed (here the start is 2 px
    # off the ball, and the fit finds the ball; from 1 px off, it is believed)
    ball = _coverage((8.0, 8.0), 3.0, 0.0, 0.0, 0.4)
    whole = np.ones_like(ball, bool)
    assert fit_ball_centre(ball, whole, (10.0, 8.0)) == (10.0, 8.0)
    u, v = fit_ball_centre(ball, whole, (9.0, 8.0))
    assert abs(u - 8.0) < 0.01 and abs(v - 8.0) < 0.01


def test_a_long_streak_is_fitted_in_bounded_time():
    cov = _coverage((8.4, 8.1), 2.5, 10.0, 0.2, 0.5, size=25)
    mask = cv2.dilate((cov > 0.05).astype(np.uint8), np.ones((3, 3), np.uint8),
                      iterations=2).astype(bool)
    u, v = fit_ball_centre(cov * mask, mask, _centroid(cov * mask, mask))
    assert abs(u - 8.4) < 0.02 and abs(v - 8.1) < 0.02
