"""Corner order across views and cameras, rectification, and split-halves validation."""

import numpy as np
import pytest

from courtside.core.board.detection import detect_corners, detect_views
from courtside.core.board.spec import BoardSpec
from courtside.core.calibration.rectify import rectify
from courtside.core.calibration.split_halves import projection_difference, split_halves
from courtside.core.errors import CalibrationError, CourtsideError
from courtside.core.geometry.rotations import rotation_from_rvec
from courtside.core.synth import default_paper_camera, render_capture, render_checkerboard
from tests.test_stereo import BOARD, calibrate_pair


@pytest.mark.parametrize("turn_deg", [0, 90, 180, 270])
def test_corner_zero_is_the_same_physical_corner_however_the_board_is_turned(turn_deg):
    cam = default_paper_camera()
    # Turn the board in its own plane about its centre, facing the camera.
    c = np.array([4 * 0.03, 2.5 * 0.03, 0.0])
    Rz = rotation_from_rvec([0, 0, np.radians(turn_deg)])
    R = rotation_from_rvec([0.25, -0.2, 0.0]) @ Rz
    t = np.array([0.0, 0.0, 0.55]) - R @ c
    view = render_checkerboard(cam, BOARD, R, t, rng=1)
    det = detect_corners(view.image, BOARD)
    assert det.found, det.reason
    assert np.max(np.linalg.norm(det.corners - view.corners, axis=1)) < 1.0


def test_symmetric_board_turned_sideways_is_rejected_with_a_reason():
    board = BoardSpec(7, 5, 0.03)  # cols + rows even: a half turn looks the same
    cam = default_paper_camera()
    R = rotation_from_rvec([0, 0, np.radians(90)]) @ np.eye(3)
    R = rotation_from_rvec([0.1, 0.1, 0]) @ R
    t = np.array([0.0, 0.0, 0.5]) - R @ np.array([3 * 0.03, 2 * 0.03, 0])
    view = render_checkerboard(cam, board, R, t, rng=2)
    det = detect_corners(view.image, board)
    assert not det.found and "colour-symmetric" in det.reason


def test_board_spec_refuses_nonsense():
    with pytest.raises(CourtsideError, match="COLSxROWS"):
        BoardSpec.parse("9 by 6", 0.03)
    with pytest.raises(CourtsideError, match="at least 2x2"):
        BoardSpec(1, 6, 0.03)
    with pytest.raises(CourtsideError, match="positive"):
        BoardSpec(9, 6, float("nan"))


@pytest.fixture(scope="module")
def rigid():
    return calibrate_pair()


def test_rectified_corners_share_their_rows(rigid):
    rect = rectify(rigid.rig)
    cap_l = rigid.left.corners[0]
    cap_r = rigid.right.corners[0]
    yl = rect.rectify_points(cap_l, "left")[:, 1]
    yr = rect.rectify_points(cap_r, "right")[:, 1]
    assert np.max(np.abs(yl - yr)) < 0.1
    (mx, _my), _ = rect.maps()
    assert mx.shape == (480, 640)


def test_rectification_needs_one_image_size(rigid):
    from dataclasses import replace

    from courtside.core.geometry.camera import CameraModel
    from courtside.core.geometry.rig import Rig

    right = rigid.rig.cameras[1]
    other = CameraModel(right.camera.fx, right.camera.fy, 400, 300, 0, right.camera.dist,
                        (800, 600))
    rig = Rig((rigid.rig.cameras[0], replace(right, camera=other)))
    with pytest.raises(CalibrationError, match="image size"):
        rectify(rig)


def test_identical_models_have_no_projection_difference():
    cam = default_paper_camera()
    _, _, diff = projection_difference(cam, cam)
    assert np.max(diff) < 1e-9


def test_split_halves_say_enough_views_for_a_good_capture():
    cam = default_paper_camera()
    cap = render_capture(cam, BOARD, 14, seed=21)
    imgs = [v.image for v in cap.views]
    dets = detect_views(imgs, BOARD)
    rep = split_halves(dets, BOARD, cam.image_size, method="refined", images=imgs)
    assert rep.enough_views, rep.verdict
    assert rep.difference_px.shape == (12, 16)


def test_split_halves_ask_for_more_views_when_there_are_few():
    cam = default_paper_camera()
    cap = render_capture(cam, BOARD, 6, seed=22, pose_options={"fill": (0.2, 0.3)})
    dets = detect_views([v.image for v in cap.views], BOARD)
    rep = split_halves(dets, BOARD, cam.image_size, method="default")
    assert not rep.enough_views
    assert "capture more views" in rep.verdict


def test_split_halves_need_six_views():
    cam = default_paper_camera()
    cap = render_capture(cam, BOARD, 4, seed=23)
    dets = detect_views([v.image for v in cap.views], BOARD)
    with pytest.raises(CalibrationError, match="at least 6"):
        split_halves(dets, BOARD, cam.image_size)


