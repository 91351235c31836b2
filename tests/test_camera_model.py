"""The camera model agrees with OpenCV's projection and undistortion."""

import cv2
import numpy as np
import pytest

from courtside.core.errors import FormatError
from courtside.core.geometry.camera import CameraModel, distort_jacobians
from courtside.core.geometry.rotations import rotation_from_rvec

LENSES = {
    "paper": [-0.02218, 0.02358, 0.00461, -0.00204, 0.0],
    "wide": [-0.30, 0.09, 0.001, -0.0015, -0.012],
    "none": [0, 0, 0, 0, 0],
}


def _points(rng, n=500):
    return np.column_stack([rng.uniform(-0.4, 0.4, n), rng.uniform(-0.3, 0.3, n),
                            rng.uniform(0.8, 2.0, n)])


@pytest.mark.parametrize("lens", LENSES)
def test_projection_matches_opencv(lens):
    rng = np.random.default_rng(1)
    cam = CameraModel(485.4, 483.8, 318.5, 243.2, 0.0, LENSES[lens], (640, 480))
    rvec, t = np.array([0.1, -0.2, 0.05]), np.array([0.02, -0.01, 0.1])
    X = _points(rng)
    ours = cam.project(X, rotation_from_rvec(rvec), t)
    cv, _ = cv2.projectPoints(X, rvec, t, cam.K, cam.dist)
    assert np.max(np.abs(ours - cv.reshape(-1, 2))) < 1e-9


@pytest.mark.parametrize("lens", LENSES)
def test_undistortion_matches_opencv(lens):
    rng = np.random.default_rng(2)
    cam = CameraModel(485.4, 483.8, 318.5, 243.2, 0.0, LENSES[lens], (640, 480))
    uv = np.column_stack([rng.uniform(0, 639, 400), rng.uniform(0, 479, 400)])
    ours = cam.undistort_pixels(uv)
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 200, 1e-15)
    cv = cv2.undistortPoints(uv.reshape(-1, 1, 2), cam.K, cam.dist, None, None, cam.K, crit)
    assert np.max(np.abs(ours - cv.reshape(-1, 2))) < 1e-6


def test_undistortion_inverts_projection_exactly():
    rng = np.random.default_rng(3)
    cam = CameraModel(330, 330, 320, 240, 0.0, LENSES["wide"], (640, 480))
    X = _points(rng)
    uv = cam.project(X)
    xn = cam.undistort_normalized(uv)
    assert np.max(np.abs(xn - X[:, :2] / X[:, 2:])) < 1e-12


def test_skew_enters_like_the_camera_matrix():
    cam = CameraModel(500, 500, 320, 240, 3.0, np.zeros(5), (640, 480))
    X = np.array([[0.1, 0.2, 1.0]])
    assert np.allclose(cam.project(X), [[500 * 0.1 + 3 * 0.2 + 320, 500 * 0.2 + 240]])
    assert np.allclose(cam.undistort_pixels(cam.project(X)), cam.project(X))


def test_distortion_jacobian_matches_finite_differences():
    rng = np.random.default_rng(4)
    xn = rng.uniform(-0.5, 0.5, (20, 2))
    d = np.array(LENSES["wide"])
    _, Jx, Jd = distort_jacobians(xn, d)
    h = 1e-7
    for k in range(2):
        e = np.zeros(2)
        e[k] = h
        num = (distort_jacobians(xn + e, d)[0] - distort_jacobians(xn - e, d)[0]) / (2 * h)
        assert np.allclose(Jx[:, :, k], num, atol=1e-7)
    for k in range(5):
        e = np.zeros(5)
        e[k] = h
        num = (distort_jacobians(xn, d + e)[0] - distort_jacobians(xn, d - e)[0]) / (2 * h)
        assert np.allclose(Jd[:, :, k], num, atol=1e-7)


def test_bad_intrinsics_are_refused():
    with pytest.raises(FormatError, match="NaN"):
        CameraModel(np.nan, 500, 320, 240)
    with pytest.raises(FormatError, match="positive"):
        CameraModel(-5, 500, 320, 240)
    with pytest.raises(FormatError, match="5 terms"):
        CameraModel(500, 500, 320, 240, 0.0, np.zeros(8))
