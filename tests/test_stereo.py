"""Stereo calibration and the rig-consistency check, on rendered and real pairs."""

import numpy as np
import pytest

from courtside.core.board.detection import detect_views
from courtside.core.board.spec import BoardSpec
from courtside.core.calibration.stereo import stereo_calibrate
from courtside.core.files.images import read_images
from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.rotations import rotation_angle, rotation_from_rvec
from courtside.core.synth import render_stereo_capture

from .conftest import real_set

BOARD = BoardSpec(9, 6, 0.03)
LEFT = CameraModel(485.0, 484.0, 318.5, 243.2, 0.0, [-0.022, 0.024, 0.0046, -0.002, 0.0],
                   (640, 480))
RIGHT = CameraModel(488.0, 487.0, 322.0, 238.5, 0.0, [-0.03, 0.03, 0.001, 0.002, 0.0],
                    (640, 480))
R_RL = rotation_from_rvec([0.0, -0.08, 0.0])
T_RL = np.array([-0.13, 0.002, 0.01])


def calibrate_pair(bumped=()):
    cap = render_stereo_capture(LEFT, RIGHT, R_RL, T_RL, BOARD, 12, seed=11,
                                bumped_pairs=bumped)
    li = [v.image for v in cap.left.views]
    ri = [v.image for v in cap.right.views]
    ld = detect_views(li, BOARD, [f"left{i:02d}.png" for i in range(12)])
    rd = detect_views(ri, BOARD, [f"right{i:02d}.png" for i in range(12)])
    return stereo_calibrate(ld, rd, BOARD, (640, 480), (640, 480), method="refined",
                            left_images=li, right_images=ri)


@pytest.fixture(scope="module")
def rigid():
    return calibrate_pair()


def test_a_rigid_rig_is_recovered_and_reported_rigid(rigid):
    st = rigid
    assert st.rig.stereo.rigid and st.rig.stereo.flagged_pairs == ()
    angle = rotation_angle(st.R_right_left @ R_RL.T)
    assert np.degrees(angle) < 0.04
    assert angle < 5 * np.linalg.norm(st.rig.stereo.rotation_3sigma_rad)
    assert np.linalg.norm(st.t_right_left - T_RL) < 5e-4
    # The reported 3-sigma bounds are of the size of the actual error. (They come out 1-3x
    # too small here: corner errors are treated as independent, which they are not quite.)
    err = np.abs(st.t_right_left - T_RL)
    assert np.all(err < 5 * np.array(st.rig.stereo.translation_3sigma_m))
    assert abs(st.rig.stereo.baseline_m - np.linalg.norm(T_RL)) < 3 * max(
        st.rig.stereo.baseline_3sigma_m, 1e-4)
    assert st.rig.stereo.epipolar_px < 0.05


def test_the_relative_pose_covariance_is_kept_in_the_stereo_report(rigid):
    cov = rigid.rig.stereo.relative_pose_cov
    assert cov is not None and cov.shape == (6, 6)
    np.testing.assert_allclose(cov, rigid.covariance, rtol=1e-9, atol=0)
    np.testing.assert_array_equal(cov, cov.T)
    assert np.all(np.linalg.eigvalsh(cov) > 0)
    sigma3 = 3 * np.sqrt(np.diag(cov))
    np.testing.assert_allclose(sigma3[:3], rigid.rig.stereo.rotation_3sigma_rad, rtol=1e-6)
    np.testing.assert_allclose(sigma3[3:], rigid.rig.stereo.translation_3sigma_m, rtol=1e-6)


def test_the_rig_file_frame_is_the_left_camera(rigid):
    left, right = rigid.rig.cameras
    assert rigid.rig.frame == "left" and np.allclose(left.R_cam_world, np.eye(3))
    assert np.allclose(right.R_cam_world, rigid.R_right_left)


def test_bumped_camera_is_reported():
    st = calibrate_pair(bumped=(7,))
    assert not st.rig.stereo.rigid
    assert [f.pair for f in st.rig.stereo.flagged_pairs] == [7]
    assert "moved" in st.rig.stereo.flagged_pairs[0].reason
    # The bump is left out, so the rig itself is still right.
    assert np.degrees(rotation_angle(st.R_right_left @ R_RL.T)) < 0.04


def test_real_wide_pair_is_solved_and_its_moved_camera_found():
    d = real_set("stereo-wide")
    lp, rp = sorted(d.glob("left*.jpg")), sorted(d.glob("right*.jpg"))
    board = BoardSpec(9, 6, 0.024)
    ld = detect_views(read_images(lp), board, [p.name for p in lp])
    rd = detect_views(read_images(rp), board, [p.name for p in rp])
    st = stereo_calibrate(ld, rd, board, (720, 480), (720, 480), method="default")
    rep = st.rig.stereo
    assert 0.8 < rep.baseline_m < 1.1  # "about a metre apart"
    # The first three pairs were shot before the right camera moved by about 3 degrees.
    assert {0, 1, 2} <= {f.pair for f in rep.flagged_pairs}
    assert rep.epipolar_px < 1.0


def test_a_bowed_board_gives_the_rig_of_a_flat_one_when_its_bow_is_estimated():
    from courtside.core.synth.board_shape import BentBoard

    bow = (1.5e-3, 0.8e-3)
    cap = render_stereo_capture(LEFT, RIGHT, R_RL, T_RL, BOARD, 12, seed=11,
                                shape=BentBoard(BOARD, bow, (0.2, 0.0)))
    li = [v.image for v in cap.left.views]
    ri = [v.image for v in cap.right.views]
    ld = detect_views(li, BOARD, [f"left{i:02d}.png" for i in range(12)])
    rd = detect_views(ri, BOARD, [f"right{i:02d}.png" for i in range(12)])
    out = {}
    for fit_warp in (False, True):
        st = stereo_calibrate(ld, rd, BOARD, (640, 480), (640, 480), method="refined",
                              left_images=li, right_images=ri, fit_warp=fit_warp)
        out[fit_warp] = (np.degrees(rotation_angle(st.R_right_left @ R_RL.T)),
                         float(np.linalg.norm(st.t_right_left - T_RL)), st)
    _, _, bowed = out[True]
    for cal in (bowed.left, bowed.right):
        assert np.max(np.abs(cal.warp.warp_m - bow)) < 0.1e-3
    # With its bow the rig is recovered about as well as from a flat board (0.008 deg and
    # 0.5 mm here); held flat, the bow turns it by some 2 degrees and moves it by 4 mm.
    assert out[True][0] < 0.04 and out[True][1] < 1e-3
    assert out[False][0] > 10 * out[True][0] and out[False][1] > 3 * out[True][1]
    assert bowed.rig.stereo.epipolar_px < 0.05
