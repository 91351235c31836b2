"""The fit of the intensity profile across a painted line (``core.court.line_profile``)."""

from __future__ import annotations

import numpy as np

from courtside.core.court import line_profile
from courtside.core.court.line_profile import fit_line_profiles

STEP = 0.25


def rendered_profiles(rng, n, *, width_px, blur_px, levels=(60.0, 200.0, 90.0), noise=1.0):
    """Profiles of a box of paint, rendered by supersampling and a discrete Gaussian
    convolution (not the fitted erf model), with the true near and far edges."""
    s = np.arange(-20.0, 20.0 + 1e-9, STEP)
    fine = np.arange(-30.0, 30.0, 0.01)
    kernel = np.exp(-0.5 * (np.arange(-600, 601) * 0.01 / blur_px) ** 2)
    kernel /= kernel.sum()
    b1, p, b2 = levels
    profs, e1s = [], []
    for _ in range(n):
        e1 = rng.uniform(-2.0, 2.0)
        box = np.where(fine < e1, b1, np.where(fine < e1 + width_px, p, b2))
        blurred = np.convolve(box, kernel, mode="same")
        profs.append(np.interp(s, fine, blurred) + rng.normal(0, noise, len(s)))
        e1s.append(e1)
    return np.array(profs), s, np.array(e1s)


def test_both_edges_of_a_blurred_line_are_found_to_hundredths_of_a_pixel():
    rng = np.random.default_rng(3)
    for width, blur in ((5.0, 1.0), (3.5, 1.0), (8.0, 0.8)):
        prof, s, e1 = rendered_profiles(rng, 200, width_px=width, blur_px=blur)
        start = e1 + rng.uniform(-0.6, 0.6, len(e1))      # an edge search's first guess
        near, far, ok = fit_line_profiles(prof, s, start, np.full(len(e1), width))
        assert ok.mean() > 0.98
        assert np.abs(near[ok] - e1[ok]).max() < 0.12, (width, blur)
        assert np.abs(far[ok] - (e1[ok] + width)).max() < 0.12, (width, blur)
        assert abs(np.median(near[ok] - e1[ok])) < 0.01


def test_a_line_thinner_than_twice_its_blur_is_located_by_its_centre():
    # its two edges trade against the paint's level; where it lies does not
    rng = np.random.default_rng(3)
    prof, s, e1 = rendered_profiles(rng, 200, width_px=2.5, blur_px=1.2)
    start = e1 + rng.uniform(-0.6, 0.6, len(e1))
    near, far, ok = fit_line_profiles(prof, s, start, np.full(len(e1), 2.5))
    err = 0.5 * (near + far)[ok] - (e1[ok] + 1.25)
    assert ok.mean() > 0.9
    assert abs(np.median(err)) < 0.02
    assert np.percentile(np.abs(err), 90) < 0.15


def test_a_step_with_no_paint_beyond_it_is_not_taken_for_a_line():
    rng = np.random.default_rng(4)
    prof, s, e1 = rendered_profiles(rng, 50, width_px=40.0, blur_px=1.0,
                                    levels=(60.0, 200.0, 200.0))
    _, _, ok = fit_line_profiles(prof, s, e1, np.full(len(e1), 5.0))
    assert not ok.any()


def test_the_jacobian_is_the_derivative_of_the_projected_residual():
    rng = np.random.default_rng(5)
    prof, s, e1 = rendered_profiles(rng, 4, width_px=4.0, blur_px=1.0)
    s2 = np.tile(s, (len(prof), 1))
    mask = np.ones_like(prof)
    theta = np.column_stack([e1 + 0.3, e1 + 3.5, np.full(len(e1), np.log(1.3))])
    J = line_profile._Profiles(prof, mask, s2, theta).jacobian(mask)
    for k in range(3):
        d = np.zeros(3)
        d[k] = 1e-6
        up = line_profile._Profiles(prof, mask, s2, theta + d).r
        down = line_profile._Profiles(prof, mask, s2, theta - d).r
        numeric = (up - down) / 2e-6
        assert np.allclose(J[..., k], numeric, atol=1e-4 * np.abs(numeric).max())
