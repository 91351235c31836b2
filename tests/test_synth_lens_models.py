"""The synth's own lens is OpenCV's, for every lens model, and the board renders through it."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from courtside.core.board.spec import BoardSpec
from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.rotations import rotation_from_rvec
from courtside.core.synth import render_checkerboard
from courtside.core.synth.lens import (
    distort,
    fisheye_field_limit,
    pixel_rays,
    project_camera_points,
    undistort,
)

WIDE_PINHOLE = np.array([-0.28, 0.09, 0.0005, -0.0004, -0.012, 0.02, -0.01, 0.003,
                         0.0012, -0.0003, -0.0009, 0.0002])
FISHEYE = np.array([0.02, -0.005, 0.001, -0.0002])
MODELS = ["pinhole-opencv5", "pinhole-opencv8", "pinhole-opencv12", "fisheye-kb4"]
BOARD = BoardSpec(9, 6, 0.03)


def camera_for(model: str) -> CameraModel:
    """A wide 1280x720 camera with the given lens model (fx 700, or 500 for the fisheye)."""
    if model == "fisheye-kb4":
        return CameraModel(500.0, 500.4, 641.3, 358.6, 0.0, FISHEYE, (1280, 720), model)
    n = int(model.removeprefix("pinhole-opencv"))
    return CameraModel(700.0, 700.6, 641.3, 358.6, 0.0, WIDE_PINHOLE[:n], (1280, 720), model)


def opencv_projection(camera: CameraModel, X: np.ndarray, rvec=(0.0, 0.0, 0.0),
                      tvec=(0.0, 0.0, 0.0)) -> np.ndarray:
    """OpenCV's projection of points, shape (N, 3) -> (N, 2)."""
    rvec, tvec = np.asarray(rvec, float), np.asarray(tvec, float)
    if camera.model == "fisheye-kb4":
        uv, _ = cv2.fisheye.projectPoints(X.reshape(-1, 1, 3), rvec, tvec, camera.K,
                                          camera.dist)
    else:
        uv, _ = cv2.projectPoints(X, rvec, tvec, camera.K, camera.dist)
    return uv.reshape(-1, 2)


def wide_field_points(model: str, n: int = 4000) -> np.ndarray:
    """Camera-frame points, shape (n, 3), over the lens's field: out to the image corners of
    a pinhole camera, to 80 degrees off the axis of the fisheye."""
    rng = np.random.default_rng(5)
    depth = rng.uniform(0.5, 20.0, n)
    if model == "fisheye-kb4":
        theta = np.radians(rng.uniform(0.0, 80.0, n))
        phi = rng.uniform(-np.pi, np.pi, n)
        ray = np.column_stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi),
                               np.cos(theta)])
        return ray * depth[:, None]
    xy = np.column_stack([rng.uniform(-1.0, 1.0, n), rng.uniform(-0.6, 0.6, n)])
    return np.column_stack([xy * depth[:, None], depth])


# --- the lens -------------------------------------------------------------------------------
@pytest.mark.parametrize("model", MODELS)
def test_forward_map_is_opencvs(model):
    camera = camera_for(model)
    X = wide_field_points(model)
    uv, valid = project_camera_points(camera, X)
    assert valid.all()
    assert np.abs(uv - opencv_projection(camera, X)).max() < 1e-9


@pytest.mark.parametrize("model", MODELS)
def test_inverse_round_trips(model):
    camera = camera_for(model)
    X = wide_field_points(model)
    x, y = X[:, 0] / X[:, 2], X[:, 1] / X[:, 2]
    xd, yd = distort(x, y, camera.dist, model)
    xu, yu, ok = undistort(xd, yd, camera.dist, model)
    assert ok.all()
    assert max(np.abs(xu - x).max(), np.abs(yu - y).max()) < 1e-9
    # Every pixel of the image, out to its corners, has a ray that projects back onto it.
    u, v = np.meshgrid(np.linspace(-0.5, 1279.5, 65), np.linspace(-0.5, 719.5, 37))
    uv = np.column_stack([u.ravel(), v.ravel()])
    rays, ok = pixel_rays(camera, uv)
    assert ok.all()
    back, valid = project_camera_points(camera, np.column_stack([rays, np.ones(len(rays))]))
    assert valid.all()
    assert np.abs(back - uv).max() < 1e-9


def test_fisheye_refuses_rays_beyond_its_field():
    folding = (-0.3, 0.0, 0.0, 0.0)   # theta (1 - 0.3 theta^2) peaks at theta = 1 / sqrt(0.9)
    assert fisheye_field_limit(folding) == pytest.approx(1.0 / np.sqrt(0.9), abs=1e-12)
    x, _, ok = undistort(np.array([0.5, 0.75]), np.zeros(2), folding, "fisheye-kb4")
    assert ok.tolist() == [True, False] and np.isnan(x[1])
    # An ideal fisheye sees 1.5 rad off the axis; 1.6 rad is behind the plane Z = 0.
    x, _, ok = undistort(np.array([1.5, 1.6]), np.zeros(2), np.zeros(4), "fisheye-kb4")
    assert ok.tolist() == [True, False]
    assert x[0] == pytest.approx(np.tan(1.5), rel=1e-12)


def test_thin_prism_lens_refuses_points_beyond_the_fold():
    dist = np.zeros(12)
    dist[0], dist[8] = -0.4, 1e-4     # r (1 - 0.4 r^2) peaks at r_d = 0.61
    x, _, ok = undistort(np.array([0.3, 0.7]), np.zeros(2), dist, "pinhole-opencv12")
    assert ok.tolist() == [True, False] and np.isnan(x[1])


# --- the rendered board ---------------------------------------------------------------------
@pytest.mark.parametrize(
    ("model", "rvec", "tvec"),
    [("pinhole-opencv12", [0.25, -0.35, 0.1], [0.12, 0.04, 0.45]),
     ("fisheye-kb4", [0.3, 0.45, -0.05], [-0.3, -0.08, 0.35])],
    ids=["rational-thin-prism", "fisheye"],
)
def test_rendered_board_corners_are_where_opencv_projects_them(model, rvec, tvec):
    camera = camera_for(model)
    R, t = rotation_from_rvec(rvec), np.asarray(tvec, float)
    view = render_checkerboard(camera, BOARD, R, t, supersample=2, noise_std=0.0, rng=0)
    expected = opencv_projection(camera, BOARD.object_points(), cv2.Rodrigues(R)[0], t)
    assert np.abs(view.corners - expected).max() < 1e-9
    # The board is seen off the axis, where the lens bends its lines.
    straight = camera.K @ (BOARD.object_points() @ R.T + t).T
    assert np.abs(straight[:2].T / straight[2:].T - view.corners).max() > 20.0
    found, sb = cv2.findChessboardCornersSB(view.image, BOARD.pattern_size,
                                            flags=cv2.CALIB_CB_NORMALIZE_IMAGE)
    assert found
    sb = sb.reshape(-1, 2).astype(float)
    if np.abs(sb[::-1] - view.corners).max() < np.abs(sb - view.corners).max():
        sb = sb[::-1]
    err = np.linalg.norm(sb - view.corners, axis=1)
    assert np.sqrt(np.mean(err**2)) < 0.3
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-4)
    refined = cv2.cornerSubPix(view.image, sb.astype(np.float32).reshape(-1, 1, 2), (5, 5),
                               (-1, -1), criteria).reshape(-1, 2)
    assert np.linalg.norm(refined - view.corners, axis=1).max() < 0.3


@pytest.mark.parametrize("model", ["pinhole-opencv12", "fisheye-kb4"])
def test_the_renderers_subpixel_rays_land_where_opencv_projects_them(model):
    """The rays the renderer traces, through OpenCV's own projection, back on their samples."""
    from courtside.core.synth.lens_grid import subpixel_offsets, subpixel_ray_bands

    if model == "fisheye-kb4":
        d = np.array([0.02, -0.005, 0.001, -0.0002])
        cam = CameraModel(90.0, 90.5, 81.0, 59.0, 0.0, d, (160, 120), model)
    else:
        d = np.array([-0.28, 0.09, 0.0005, -0.0004, -0.012, 0.02, -0.01, 0.003, 0.0012,
                      -0.0003, -0.0009, 0.0002])
        cam = CameraModel(110.0, 110.5, 81.0, 59.0, 0.0, d, (160, 120), model)
    s = 2
    across, down = subpixel_offsets(s)
    worst = 0.0
    for r0, r1, x, y, _failed in subpixel_ray_bands(cam, s, rows_per_band=30):
        rows, cols = np.meshgrid(np.arange(r0, r1), np.arange(160), indexing="ij")
        for j in range(s):
            for i in range(s):
                k = j * s + i
                ok = np.isfinite(x[k])
                X = np.column_stack([x[k][ok], y[k][ok], np.ones(int(ok.sum()))])
                if model == "fisheye-kb4":
                    uv, _ = cv2.fisheye.projectPoints(X.reshape(-1, 1, 3), np.zeros(3),
                                                      np.zeros(3), cam.K, d)
                else:
                    uv, _ = cv2.projectPoints(X, np.zeros(3), np.zeros(3), cam.K, d)
                want = np.column_stack([cols[ok] + across[j, i], rows[ok] + down[j, i]])
                worst = max(worst, float(np.abs(uv.reshape(-1, 2) - want).max()))
    assert worst < 1e-6
