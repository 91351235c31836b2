"""Calibration on rendered captures with known ground truth."""

import numpy as np
import pytest

from courtside.core.board.detection import Detection, detect_corners, detect_views
from courtside.core.board.spec import BoardSpec
from courtside.core.calibration.bundle_adjust import bundle_adjust
from courtside.core.calibration.pipeline import calibrate
from courtside.core.calibration.zhang import zhang_calibrate
from courtside.core.errors import CalibrationError
from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.rotations import rotation_from_rvec
from courtside.core.synth import (
    default_paper_camera,
    paper_board,
    random_board_poses,
    render_capture,
    render_checkerboard,
)

BOARD = BoardSpec(9, 6, 0.03)


def _exact_views(camera, board, n, seed):
    rng = np.random.default_rng(seed)
    poses = random_board_poses(camera, board, n, rng)
    obj = board.object_points()
    return poses, [camera.project(obj, R, t) for R, t in poses]


def test_zhang_is_exact_on_noise_free_corners():
    cam = CameraModel(485.46, 483.79, 318.5, 243.2, 0.0, np.zeros(5), (640, 480))
    poses, uv = _exact_views(cam, BOARD, 8, seed=3)
    xy = BOARD.object_points()[:, :2]
    z = zhang_calibrate([xy] * len(uv), uv)
    assert np.allclose(z.K, cam.K, rtol=1e-6, atol=1e-6 * cam.fx)
    for (R, t), R_est, t_est in zip(poses, z.R_cam_board, z.t_cam_board, strict=True):
        assert np.allclose(R_est, R, atol=1e-6) and np.allclose(t_est, t, rtol=1e-6)


def test_zhang_with_skew_recovers_it():
    cam = CameraModel(500.0, 490.0, 320.0, 240.0, 4.0, np.zeros(5), (640, 480))
    _, uv = _exact_views(cam, BOARD, 8, seed=4)
    z = zhang_calibrate([BOARD.object_points()[:, :2]] * len(uv), uv, zero_skew=False)
    assert np.allclose(z.K, cam.K, rtol=1e-6, atol=1e-6 * cam.fx)


def test_lm_recovers_distortion_from_noise_free_corners():
    cam = default_paper_camera()
    poses, uv = _exact_views(cam, BOARD, 10, seed=5)
    start = CameraModel(cam.fx * 1.02, cam.fy * 0.98, cam.cx + 5, cam.cy - 4, 0, np.zeros(5),
                        cam.image_size)
    Rs = [R @ rotation_from_rvec([0.01, -0.01, 0.005]) for R, _ in poses]
    fit = bundle_adjust(start, Rs, [t * 1.01 for _, t in poses], [BOARD.object_points()] * 10, uv)
    got = np.array([fit.camera.fx, fit.camera.fy, fit.camera.cx, fit.camera.cy, *fit.camera.dist])
    want = np.array([cam.fx, cam.fy, cam.cx, cam.cy, *cam.dist])
    assert np.max(np.abs(got - want)) < 1e-6
    assert fit.rms_px < 1e-8


@pytest.fixture(scope="module")
def paper_capture():
    cap = render_capture(default_paper_camera(), paper_board(), 12, seed=7)
    imgs = [v.image for v in cap.views]
    return cap, imgs, detect_views(imgs, paper_board())


def test_refined_is_closer_to_the_truth_than_default(paper_capture):
    cap, imgs, dets = paper_capture
    true = cap.camera
    d = calibrate(dets, paper_board(), true.image_size, method="default")
    r = calibrate(dets, paper_board(), true.image_size, method="refined", images=imgs)
    assert abs(r.camera.fx - true.fx) < abs(d.camera.fx - true.fx)
    assert abs(r.camera.fx - true.fx) < 0.3 and abs(r.camera.cx - true.cx) < 0.3
    # k3 is zero in the true lens: the refined model leaves it out.
    assert "k3" not in r.estimated
    # The truth lies within the reported 3-sigma bounds.
    assert abs(r.camera.fx - true.fx) < r.sigma3.fx
    assert abs(r.camera.cy - true.cy) < r.sigma3.cy


def test_control_points_converge_near_the_true_corners(paper_capture):
    cap, imgs, dets = paper_capture
    r = calibrate(dets, paper_board(), cap.camera.image_size, method="refined", images=imgs)
    used = [i for i, v in enumerate(r.views) if v.used]
    err = np.concatenate([r.corners[k] - cap.views[i].corners for k, i in enumerate(used)
                          if np.max(np.abs(dets[i].corners - cap.views[i].corners)) < 2])
    err = err[np.all(np.isfinite(err), axis=1)]
    raw = np.concatenate([dets[i].corners - cap.views[i].corners for i in used
                          if np.max(np.abs(dets[i].corners - cap.views[i].corners)) < 2])
    assert np.sqrt(np.mean(np.sum(err ** 2, 1))) < 0.5 * np.sqrt(np.mean(np.sum(raw ** 2, 1)))


def test_near_parallel_views_are_refused_with_a_reason():
    cam = default_paper_camera()
    obj = BOARD.object_points()
    dets = []
    for k in range(5):
        R = rotation_from_rvec([0.002 * k, -0.001 * k, 0.0])
        t = np.array([-0.12 + 0.01 * k, -0.07, 0.45])
        view = render_checkerboard(cam, BOARD, R, t, rng=k)
        det = detect_corners(view.image, BOARD, name=f"v{k}")
        assert det.found
        dets.append(det)
    assert obj.shape[0] == 54
    with pytest.raises(CalibrationError, match="parallel"):
        calibrate(dets, BOARD, cam.image_size, method="default")


def test_views_without_the_board_are_listed_and_skipped(paper_capture):
    cap, _imgs, dets = paper_capture
    blank = Detection("blank.png", None, "no 9x9 board found")
    r = calibrate([*dets, blank], paper_board(), cap.camera.image_size, method="default")
    assert r.views[-1].image == "blank.png" and not r.views[-1].used
    assert r.views[-1].rejected_because == "no 9x9 board found"
