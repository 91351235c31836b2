"""The lens models in calibration and in the files: model selection across families, the
fisheye that is not needed, and camera and rig files of every model.

The corners are projected by OpenCV (``cv2.projectPoints``, ``cv2.fisheye.projectPoints``),
not by the model that is fitted, with Gaussian noise.
"""

import cv2
import numpy as np
import pytest

from courtside.core.board.detection import Detection, detect_views
from courtside.core.board.spec import BoardSpec
from courtside.core.calibration.bundle_adjust import bundle_adjust
from courtside.core.calibration.pipeline import calibrate
from courtside.core.errors import CalibrationError, FormatError
from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.distortion import MODEL_TERMS
from courtside.core.geometry.rig import PosedCamera, Rig
from courtside.core.io.camera_file import load_camera, save_camera
from courtside.core.io.rig_file import load_rig, save_rig
from courtside.core.synth import random_board_poses, render_checkerboard

BOARD = BoardSpec(10, 7, 0.035)
SIZE = (1280, 720)
WIDE12 = np.array([-0.28, 0.09, 0.0005, -0.0004, -0.012, 0.02, -0.01, 0.003, 0.0012, -0.0003,
                   -0.0009, 0.0002])
FISHEYE = np.array([0.02, -0.005, 0.001, -0.0002])


def _opencv_views(cam: CameraModel, n: int, seed: int, noise_px: float = 0.03):
    rng = np.random.default_rng(seed)
    probe = CameraModel(cam.fx, cam.fy, cam.cx, cam.cy, 0.0, np.zeros(5), SIZE)
    obj = BOARD.object_points()
    dets = []
    for i, (R, t) in enumerate(random_board_poses(probe, BOARD, n, rng)):
        rv = cv2.Rodrigues(R)[0]
        if cam.model == "fisheye-kb4":
            uv, _ = cv2.fisheye.projectPoints(obj.reshape(-1, 1, 3), rv, t, cam.K, cam.dist)
        else:
            uv, _ = cv2.projectPoints(obj, rv, t, cam.K, cam.dist)
        uv = uv.reshape(-1, 2) + rng.normal(0.0, noise_px, (len(obj), 2))
        dets.append(Detection(f"view{i:02d}", uv, None, "sb"))
    return dets


def _intrinsics_error(a: CameraModel, b: CameraModel) -> float:
    return float(np.mean(np.abs([a.fx - b.fx, a.fy - b.fy, a.cx - b.cx, a.cy - b.cy])))


@pytest.fixture(scope="module")
def wide_lens():
    cam = CameraModel(720.0, 721.0, 642.0, 357.0, 0.0, WIDE12, SIZE, "pinhole-opencv12")
    return cam, _opencv_views(cam, 16, seed=1)


def test_refined_chooses_a_rational_model_for_a_wide_lens(wide_lens):
    cam, dets = wide_lens
    five = calibrate(dets, BOARD, SIZE, method="default", fit_warp=False)
    auto = calibrate(dets, BOARD, SIZE, method="refined", fit_warp=False)
    assert five.camera.model == "pinhole-opencv5"
    assert auto.camera.model in ("pinhole-opencv8", "pinhole-opencv12")
    assert auto.estimated == MODEL_TERMS[auto.camera.model]
    assert len(auto.sigma3.dist) == len(auto.camera.dist)
    assert "lens model chosen by 5-fold cross-validation" in auto.notes[0]
    assert any(n.startswith(f"working lens model changed to {auto.camera.model}; outlier "
                            "corners judged again") for n in auto.notes)
    assert _intrinsics_error(auto.camera, cam) < 0.5 * _intrinsics_error(five.camera, cam)


def test_the_control_points_are_refined_through_the_lens_model_chosen():
    """Rendered views of a wide rational lens: the corners first refined through the 5-term
    model are refined again through the family chosen, which beats the 5-term model."""
    cam = CameraModel(720.0, 720.5, 642.0, 358.0, 0.0, WIDE12, SIZE, "pinhole-opencv12")
    board = BOARD
    size = SIZE
    rng = np.random.default_rng(8)
    poses = random_board_poses(cam, board, 14, rng)
    imgs = [render_checkerboard(cam, board, R, t, rng=rng, supersample=2).image
            for R, t in poses]
    dets = detect_views(imgs, board)
    five = calibrate(dets, board, size, method="refined", images=imgs,
                     lens_model="pinhole-opencv5")
    auto = calibrate(dets, board, size, method="refined", images=imgs)
    assert auto.camera.model != "pinhole-opencv5"
    assert any(n.startswith(f"working lens model changed to {auto.camera.model}; control "
                            "points refined") for n in auto.notes)
    assert _intrinsics_error(auto.camera, cam) < 0.5 * _intrinsics_error(five.camera, cam)


def test_a_pinhole_model_asked_for_is_fitted_with_all_its_terms(wide_lens):
    cam, dets = wide_lens
    res = calibrate(dets, BOARD, SIZE, method="default", fit_warp=False,
                    lens_model="pinhole-opencv12")
    five = calibrate(dets, BOARD, SIZE, method="default", fit_warp=False)
    assert res.camera.model == "pinhole-opencv12"
    assert res.estimated == MODEL_TERMS["pinhole-opencv12"]
    assert _intrinsics_error(res.camera, cam) < 0.5 * _intrinsics_error(five.camera, cam)


def test_a_fisheye_lens_is_calibrated_with_the_fisheye_model():
    cam = CameraModel(520.0, 520.5, 641.0, 359.0, 0.0, FISHEYE, SIZE, "fisheye-kb4")
    dets = _opencv_views(cam, 16, seed=2)
    res = calibrate(dets, BOARD, SIZE, method="default", fit_warp=False,
                    lens_model="fisheye-kb4")
    assert res.camera.model == "fisheye-kb4"
    assert _intrinsics_error(res.camera, cam) < 0.15
    assert np.allclose(res.camera.dist, FISHEYE, atol=3e-3)


@pytest.mark.parametrize("method", ["default", "refined"])
def test_a_fisheye_asked_for_on_a_narrow_lens_keeps_the_simpler_model(method):
    cam = CameraModel(1000.0, 1001.0, 642.0, 357.0, 0.0, [-0.1, 0.05, 0, 0, 0], SIZE)
    dets = _opencv_views(cam, 12, seed=3)
    res = calibrate(dets, BOARD, SIZE, method=method, fit_warp=False,
                    lens_model="fisheye-kb4")
    assert res.camera.model == "pinhole-opencv5"
    note = next(n for n in res.notes if "fisheye lens model was asked for" in n)
    assert "does not need one" in note and "degrees across the diagonal" in note


def test_an_unknown_lens_model_is_refused():
    with pytest.raises(CalibrationError, match="unknown lens model"):
        calibrate([], BOARD, SIZE, lens_model="fisheye-kb5")


def test_bundle_adjust_names_the_terms_of_the_model():
    cam = CameraModel(520.0, 520.5, 641.0, 359.0, 0.0, FISHEYE, SIZE, "fisheye-kb4")
    with pytest.raises(ValueError, match=r"p1.*fisheye-kb4"):
        bundle_adjust(cam, [np.eye(3)] * 3, [np.array([0, 0, 1.0])] * 3,
                      [BOARD.object_points()] * 3, [np.zeros((70, 2))] * 3,
                      free=("fx", "p1"))


@pytest.mark.parametrize("model", sorted(MODEL_TERMS))
def test_camera_and_rig_files_keep_the_lens_model(tmp_path, wide_lens, model):
    dets = wide_lens[1] if model != "fisheye-kb4" else _opencv_views(
        CameraModel(520.0, 520.5, 641.0, 359.0, 0.0, FISHEYE, SIZE, "fisheye-kb4"), 16, seed=2)
    res = calibrate(dets, BOARD, SIZE, method="default", fit_warp=False, lens_model=model)
    assert res.camera.model == model
    path = save_camera(tmp_path / "cam.json", res)
    back = load_camera(path)
    assert back.camera.model == res.camera.model
    assert np.array_equal(back.camera.dist, res.camera.dist)
    assert np.array_equal(back.sigma3.dist, res.sigma3.dist)
    other = CameraModel(700, 700, 640, 360, 0.0, np.zeros(5), SIZE)
    rig = Rig(cameras=(PosedCamera("left", res.camera, np.eye(3), np.zeros(3)),
                       PosedCamera("right", other, np.eye(3), np.array([0.5, 0, 0]))))
    rig_back = load_rig(save_rig(tmp_path / "rig.json", rig))
    assert rig_back.cameras[0].camera.model == res.camera.model
    assert np.array_equal(rig_back.cameras[0].camera.dist, res.camera.dist)


def test_a_camera_file_whose_coefficients_do_not_match_its_model_is_refused(tmp_path,
                                                                            wide_lens):
    import json

    _cam, dets = wide_lens
    res = calibrate(dets, BOARD, SIZE, method="default", fit_warp=False,
                    lens_model="pinhole-opencv8")
    path = save_camera(tmp_path / "cam.json", res)
    doc = json.loads(path.read_text())
    doc["model"] = "fisheye-kb4"
    path.write_text(json.dumps(doc))
    with pytest.raises(FormatError, match="holds 8 coefficients, but the 'fisheye-kb4'"):
        load_camera(path)
