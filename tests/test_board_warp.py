"""The board's bow: estimated with the calibration, stored, refused when implausible, and
the residual test that says when a model (a flat board, a lens model) is wrong."""

import json
import re

import numpy as np
import pytest

from courtside.core.board.detection import detect_views
from courtside.core.board.spec import BoardSpec
from courtside.core.calibration.board_warp import BoardWarp, check_warp
from courtside.core.calibration.bundle_adjust import bundle_adjust
from courtside.core.calibration.pipeline import calibrate
from courtside.core.calibration.residual_structure import NOISY_PX, check_model
from courtside.core.errors import CalibrationError, FormatError
from courtside.core.geometry.camera import CameraModel
from courtside.core.io.camera_file import load_camera, save_camera
from courtside.core.synth import random_board_poses, render_checkerboard
from courtside.core.synth.board_shape import BentBoard

CAMERA = CameraModel(700.0, 699.0, 322.4, 238.1, 0.0, [-0.1, 0.04, 0, 0, 0], (640, 480))
BOARD = BoardSpec(10, 7, 0.03)  # 0.33 m wide
BOW = (1.5e-3, -0.8e-3)


def _capture(shape, n=14, seed=11):
    rng = np.random.default_rng(seed)
    poses = random_board_poses(CAMERA, BOARD, n, rng)
    imgs = [render_checkerboard(CAMERA, BOARD, R, t, rng=rng, shape=shape).image
            for R, t in poses]
    return imgs, detect_views(imgs, BOARD)


@pytest.fixture(scope="module")
def bent():
    return _capture(BentBoard(BOARD, BOW, (0.0, 0.3)))


@pytest.fixture(scope="module")
def flat():
    return _capture(None, seed=12)


def _pp_error(cam):
    return max(abs(cam.cx - CAMERA.cx), abs(cam.cy - CAMERA.cy), abs(cam.fx - CAMERA.fx))


def test_a_bent_board_is_measured_and_the_camera_recovered(bent):
    imgs, dets = bent
    res = calibrate(dets, BOARD, CAMERA.image_size, images=imgs)
    assert res.warp is not None
    assert np.max(np.abs(res.warp.warp_m - BOW)) < 0.05e-3
    assert np.all(res.warp_sigma3_m > 0) and np.all(res.warp_sigma3_m < 0.05e-3)
    assert _pp_error(res.camera) < 0.2
    assert res.model_check.likely is None
    assert any(n.startswith("board bowed") for n in res.notes)


def test_a_bent_board_held_flat_bends_the_camera_and_is_flagged(bent):
    imgs, dets = bent
    res = calibrate(dets, BOARD, CAMERA.image_size, images=imgs, fit_warp=False)
    assert res.warp is None
    assert _pp_error(res.camera) > 1.0
    assert res.model_check.likely == "board"
    assert "not flat" in res.model_check.warning
    assert any(n.startswith("warning: the model is wrong") for n in res.notes)


def test_a_flat_board_is_found_flat_and_not_flagged(flat):
    imgs, dets = flat
    res = calibrate(dets, BOARD, CAMERA.image_size, images=imgs)
    assert np.max(np.abs(res.warp.warp_m)) < 0.03e-3
    assert res.model_check.likely is None and res.model_check.warning is None
    assert _pp_error(res.camera) < 0.2
    held = calibrate(dets, BOARD, CAMERA.image_size, images=imgs, fit_warp=False)
    assert held.model_check.likely is None


def test_the_default_method_holds_the_board_flat_unless_asked(bent):
    _imgs, dets = bent
    assert calibrate(dets, BOARD, CAMERA.image_size, method="default").warp is None
    res = calibrate(dets, BOARD, CAMERA.image_size, method="default", fit_warp=True)
    assert np.max(np.abs(res.warp.warp_m - BOW)) < 0.1e-3


def test_the_bow_is_stored_in_the_camera_file_and_read_back(bent, tmp_path):
    imgs, dets = bent
    res = calibrate(dets, BOARD, CAMERA.image_size, images=imgs)
    path = save_camera(tmp_path / "cam.json", res)
    doc = json.loads(path.read_text())
    assert np.allclose(doc["board"]["warp_m"], res.warp.warp_m)
    assert np.allclose(doc["board"]["warp_3sigma_m"], res.warp_sigma3_m)
    back = load_camera(path)
    assert np.allclose(back.warp.warp_m, res.warp.warp_m)
    assert back.warp.extent == res.warp.extent
    doc["board"]["warp_m"] = [0.02, 0.0]       # 20 mm on a 0.33 m board: not a printed plane
    (tmp_path / "bad.json").write_text(json.dumps(doc))
    with pytest.raises(FormatError, match=r"warp_m.*not a printed plane"):
        load_camera(tmp_path / "bad.json")


def test_a_sagging_board_takes_the_richer_shape_and_keeps_it_in_the_file(tmp_path):
    bow = (2.5e-3, 1.5e-3)
    imgs, dets = _capture(BentBoard(BOARD, bow, (1.0, 1.0)), seed=13)
    res = calibrate(dets, BOARD, CAMERA.image_size, images=imgs)
    assert res.warp.rich and any("5-term sag" in n for n in res.notes)
    assert np.max(np.abs(res.warp.warp_m - bow)) < 0.05e-3
    assert _pp_error(res.camera) < 0.2
    back = load_camera(save_camera(tmp_path / "cam.json", res))
    assert np.allclose(back.warp.coefficients, res.warp.coefficients)


def test_a_bow_over_two_percent_of_the_board_is_refused():
    check_warp(BoardWarp.for_board(BOARD, [5e-3, -5e-3]))
    with pytest.raises(CalibrationError, match="not a printed plane"):
        check_warp(BoardWarp.for_board(BOARD, [7e-3, 0.0]))


def test_the_bow_is_exact_on_noise_free_corners_of_the_fitted_shape():
    rng = np.random.default_rng(5)
    poses = random_board_poses(CAMERA, BOARD, 8, rng)
    warp = BoardWarp.for_board(BOARD, [1.2e-3, 0.7e-3])
    obj = warp.apply(BOARD.object_points())
    uv = [CAMERA.project(obj, R, t) for R, t in poses]
    start = CameraModel(CAMERA.fx * 1.01, CAMERA.fy * 0.99, 320, 240, 0, np.zeros(5),
                        CAMERA.image_size)
    fit = bundle_adjust(start, [R for R, _ in poses], [t for _, t in poses],
                        [BOARD.object_points()] * len(uv), uv,
                        free=("fx", "fy", "cx", "cy", "k1", "k2", "warp_x", "warp_y"))
    assert np.allclose(fit.warp.warp_m, warp.warp_m, atol=1e-9)
    assert abs(fit.camera.cx - CAMERA.cx) < 1e-5 and fit.rms_px < 1e-7


# --- the residual test, on residuals made to order ------------------------------------------
def _views(n=12, seed=3):
    rng = np.random.default_rng(seed)
    poses = random_board_poses(CAMERA, BOARD, n, rng)
    obj = BOARD.object_points()
    return poses, [CAMERA.project(obj, R, t) for R, t in poses]


def _check(poses, corners, residuals):
    return check_model(CAMERA, [R for R, _ in poses], [t for _, t in poses], corners,
                       residuals, BOARD)


def test_noise_alone_is_no_structure():
    poses, uv = _views()
    rng = np.random.default_rng(0)
    res = [rng.normal(0, 0.03, u.shape) for u in uv]
    mc = _check(poses, uv, res)
    assert mc.likely is None and mc.warning is None
    assert mc.noise_px == pytest.approx(0.03, rel=0.15)


def test_a_field_fixed_in_the_image_points_to_the_lens():
    poses, uv = _views()
    rng = np.random.default_rng(1)
    w, h = CAMERA.image_size

    def field(u):     # a smooth radial misfit, zero at the centre, 3 px at the corners
        d = (u - [w / 2, h / 2]) / np.hypot(w / 2, h / 2)
        return 3.0 * d * np.sum(d * d, axis=1, keepdims=True)

    res = [field(u) + rng.normal(0, 0.02, u.shape) for u in uv]
    mc = _check(poses, uv, res)
    assert mc.likely == "lens" and "lens model" in mc.warning


def test_a_field_fixed_to_the_board_points_to_the_board():
    poses, uv = _views()
    rng = np.random.default_rng(2)
    bumped = BoardWarp.for_board(BOARD, [0.6e-3, 0.0]).apply(BOARD.object_points())
    res = [CAMERA.project(bumped, R, t) - u + rng.normal(0, 0.02, u.shape)
           for (R, t), u in zip(poses, uv, strict=True)]
    mc = _check(poses, uv, res)
    assert mc.likely == "board" and "not flat" in mc.warning


def test_noisy_corners_point_to_blur():
    poses, uv = _views()
    rng = np.random.default_rng(4)
    res = [rng.normal(0, 2 * NOISY_PX, u.shape) for u in uv]
    mc = _check(poses, uv, res)
    assert mc.likely == "blur" and "blurred" in mc.warning


@pytest.mark.parametrize(("model", "dist", "message"), [
    ("pinhole-opencv7", [0.0] * 5, "unknown lens model 'pinhole-opencv7'"),
    ("pinhole-opencv8", [0.0] * 5, "holds 5 coefficients, but the 'pinhole-opencv8' model has 8"),
    ("fisheye-kb4", [0.1, 0.0, 0.0, 0.0, 0.0], "holds 5 coefficients, but the 'fisheye-kb4'"),
])
def test_a_camera_file_names_its_lens_model_and_a_wrong_one_is_refused(flat, tmp_path, model,
                                                                        dist, message):
    _imgs, dets = flat
    path = save_camera(tmp_path / "cam.json", calibrate(dets, BOARD, CAMERA.image_size,
                                                       method="default"))
    doc = json.loads(path.read_text())
    assert doc["model"] == "pinhole-opencv5"
    del doc["model"]                              # absent: the 5-term model, as before
    (tmp_path / "old.json").write_text(json.dumps(doc))
    load_camera(tmp_path / "old.json")
    doc["model"], doc["dist_coeffs"] = model, dist
    (tmp_path / "bad.json").write_text(json.dumps(doc))
    with pytest.raises(FormatError, match=re.escape(message)):
        load_camera(tmp_path / "bad.json")
