"""The camera model agrees with OpenCV's projection and undistortion."""

import cv2
import numpy as np
import pytest

from courtside.core.errors import FormatError
from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.distortion import MODEL_TERMS, distort_jacobians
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


WIDE12 = np.array([-0.28, 0.09, 0.0005, -0.0004, -0.012, 0.02, -0.01, 0.003, 0.0012, -0.0003,
                   -0.0009, 0.0002])
FISHEYE = np.array([0.02, -0.005, 0.001, -0.0002])
LENS_CASES = [("pinhole-opencv5", np.array(LENSES["wide"])), ("pinhole-opencv8", WIDE12[:8]),
              ("pinhole-opencv12", WIDE12), ("fisheye-kb4", FISHEYE)]


@pytest.mark.parametrize(("model", "d"), LENS_CASES)
def test_distortion_jacobian_matches_finite_differences(model, d):
    rng = np.random.default_rng(4)
    xn = rng.uniform(-0.5, 0.5, (20, 2))
    xn[0] = 0.0
    _, Jx, Jd = distort_jacobians(xn, d, model)
    h = 1e-7
    for k in range(2):
        e = np.zeros(2)
        e[k] = h
        num = (distort_jacobians(xn + e, d, model)[0]
               - distort_jacobians(xn - e, d, model)[0]) / (2 * h)
        assert np.allclose(Jx[:, :, k], num, atol=1e-7)
    for k in range(len(d)):
        e = np.zeros(len(d))
        e[k] = h
        num = (distort_jacobians(xn, d + e, model)[0]
               - distort_jacobians(xn, d - e, model)[0]) / (2 * h)
        assert np.allclose(Jd[:, :, k], num, atol=1e-7)


@pytest.mark.parametrize(("model", "d"), LENS_CASES)
def test_every_lens_model_projects_as_opencv_and_inverts(model, d):
    cam = CameraModel(700.0, 702.0, 641.0, 358.0, 0.0, d, (1280, 720), model)
    rng = np.random.default_rng(5)
    reach = 1.5 if model == "fisheye-kb4" else 0.9
    X = np.column_stack([rng.uniform(-reach, reach, (300, 2)), np.ones(300)]) * 3.0
    uv = cam.project(X)
    if model == "fisheye-kb4":
        ref, _ = cv2.fisheye.projectPoints(X.reshape(-1, 1, 3), np.zeros(3), np.zeros(3),
                                           cam.K, d)
    else:
        ref, _ = cv2.projectPoints(X, np.zeros(3), np.zeros(3), cam.K, d)
    assert np.abs(uv - ref.reshape(-1, 2)).max() < 1e-9
    back = cam.undistort_normalized(uv)
    assert np.abs(back - X[:, :2] / X[:, 2:]).max() < 1e-12
    assert cam.dist_names == MODEL_TERMS[model]


def test_lens_model_and_coefficients_must_agree():
    with pytest.raises(FormatError, match="fisheye-kb4 lens model has 4"):
        CameraModel(500, 500, 320, 240, 0.0, np.zeros(5), (640, 480), "fisheye-kb4")
    with pytest.raises(FormatError, match="unknown lens model"):
        CameraModel(500, 500, 320, 240, 0.0, np.zeros(5), (640, 480), "pinhole-opencv6")
    cam = CameraModel.from_matrix(np.diag([500.0, 500.0, 1.0]), WIDE12[:8], (640, 480))
    assert cam.model == "pinhole-opencv8"
    cam = CameraModel.from_matrix(np.diag([500.0, 500.0, 1.0]), [0.1, 0, 0, 0, 0, 0, 0, 0],
                                  (640, 480))
    assert cam.model == "pinhole-opencv5"


def test_bad_intrinsics_are_refused():
    with pytest.raises(FormatError, match="NaN"):
        CameraModel(np.nan, 500, 320, 240)
    with pytest.raises(FormatError, match="positive"):
        CameraModel(-5, 500, 320, 240)
    with pytest.raises(FormatError, match="has 5 distortion terms"):
        CameraModel(500, 500, 320, 240, 0.0, np.zeros(8))


@pytest.mark.parametrize(("model", "d"), LENS_CASES)
def test_undistortion_maps_match_opencv(model, d):
    from courtside.core.geometry.camera import undistortion_map

    cam = CameraModel(700.0, 702.0, 321.0, 238.0, 0.0, d, (640, 480), model)
    R = cv2.Rodrigues(np.array([0.01, -0.02, 0.005]))[0]
    P = np.array([[650.0, 0, 330.0, 0], [0, 650.0, 240.0, 0], [0, 0, 1.0, 0]])
    mx, my = undistortion_map(cam, R, P)
    if model == "fisheye-kb4":
        rx, ry = cv2.fisheye.initUndistortRectifyMap(cam.K, d, R, P[:, :3], (640, 480),
                                                     cv2.CV_32FC1)
    else:
        rx, ry = cv2.initUndistortRectifyMap(cam.K, d, R, P, (640, 480), cv2.CV_32FC1)
    assert mx.shape == (480, 640) and mx.dtype == np.float32
    assert np.abs(mx - rx).max() < 1e-2 and np.abs(my - ry).max() < 1e-2


@pytest.mark.parametrize(("model", "d"), LENS_CASES)
def test_distortion_without_the_coefficients_jacobian_is_the_same(model, d):
    xn = np.random.default_rng(6).uniform(-0.5, 0.5, (20, 2))
    xd, Jx, _ = distort_jacobians(xn, d, model)
    xd2, Jx2, none = distort_jacobians(xn, d, model, coefficients=False)
    assert none is None
    assert np.array_equal(xd, xd2) and np.array_equal(Jx, Jx2)


@pytest.mark.parametrize(("model", "d"), LENS_CASES)
def test_optimal_triangulation_is_the_reprojection_optimum(model, d):
    """Noisy pixels triangulate to the point where the squared reprojection error, measured
    by each camera's own projection, is stationary: for every lens model, with skew, two
    different lenses (the triangulation projects two pinhole cameras in one pass)."""
    from courtside.core.geometry.rig import PosedCamera, Rig
    from courtside.core.geometry.triangulate import triangulate

    rng = np.random.default_rng(7)
    cams = []
    for k, (skew, scale) in enumerate(((0.0, 1.0), (30.0, 0.6))):
        cam = CameraModel(1500.0 + 40 * k, 1490.0, 641.0, 358.0, skew, d * scale,
                          (1280, 720), model)
        R = rotation_from_rvec(np.array([0.02, -0.3 + 0.6 * k, 0.01]))
        cams.append(PosedCamera(f"c{k}", cam, R, np.array([1.2 - 2.4 * k, 0.1, 4.0])))
    rig = Rig((cams[0], cams[1]))
    X = rng.uniform(-0.8, 0.8, (30, 3))
    uv = [c.camera.project(X, c.R_cam_world, c.t_cam_world) + rng.normal(0, 0.7, (30, 2))
          for c in cams]
    P = triangulate(uv[0], uv[1], rig).points

    def cost(Q):
        return sum(np.sum((c.camera.project(Q, c.R_cam_world, c.t_cam_world) - o) ** 2,
                          axis=1) for c, o in zip(cams, uv, strict=True))

    h = 1e-6
    grad = np.stack([(cost(P + h * e) - cost(P - h * e)) / (2 * h) for e in np.eye(3)], 1)
    assert np.abs(grad).max() < 1e-3       # px^2 per m, against ~1e4 a millimetre away
    assert np.all(cost(P) <= cost(P + rng.normal(0, 1e-4, P.shape)))


@pytest.mark.parametrize(("left", "right"), [(LENS_CASES[0], LENS_CASES[2]),
                                             (LENS_CASES[1], LENS_CASES[3])])
def test_two_different_lens_models_triangulate_to_the_optimum(left, right):
    """A pinhole and a rational lens (one pass), a pinhole and a fisheye (each alone), and
    the normalized coordinates handed over give the same point as computed here."""
    from courtside.core.geometry.rig import PosedCamera, Rig
    from courtside.core.geometry.triangulate import triangulate

    rng = np.random.default_rng(8)
    cams = []
    for k, (model, d) in enumerate((left, right)):
        cam = CameraModel(900.0, 905.0, 641.0, 358.0, 0.0, d, (1280, 720), model)
        R = rotation_from_rvec(np.array([0.0, -0.3 + 0.6 * k, 0.0]))
        cams.append(PosedCamera(f"c{k}", cam, R, np.array([1.2 - 2.4 * k, 0.0, 4.0])))
    rig = Rig((cams[0], cams[1]))
    X = rng.uniform(-0.8, 0.8, (20, 3))
    uv = [c.camera.project(X, c.R_cam_world, c.t_cam_world) for c in cams]
    res = triangulate(uv[0], uv[1], rig)
    assert np.abs(res.points - X).max() < 1e-9
    noisy = [u + rng.normal(0, 0.5, u.shape) for u in uv]
    a = triangulate(noisy[0], noisy[1], rig)
    b = triangulate(noisy[0], noisy[1], rig, normalized=tuple(
        c.camera.undistort_normalized(u) for c, u in zip(cams, noisy, strict=True)))
    assert np.array_equal(a.points, b.points)
    with pytest.raises(ValueError, match="one point per pixel"):
        triangulate(noisy[0], noisy[1], rig, normalized=(np.zeros((3, 2)), np.zeros((3, 2))))
