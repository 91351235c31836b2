"""The rendered checkerboards look to a detector exactly as their ground truth says."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from courtside.core.board.spec import BoardSpec
from courtside.core.errors import CourtsideError
from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.rotations import rotation_angle, rotation_from_rvec
from courtside.core.synth import (
    default_paper_camera,
    default_wide_camera,
    paper_board,
    random_board_poses,
    relative_pose_error_deg,
    render_capture,
    render_checkerboard,
    render_stereo_capture,
    write_capture,
    write_stereo_capture,
)

OPENCV_BOARD = BoardSpec(9, 6, 0.03)
SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-4)


def detect(image: np.ndarray, board: BoardSpec, truth: np.ndarray) -> np.ndarray:
    """SB-detected corners, shape (N, 2), turned to the truth's order when the detector
    reports the 180-degree-rotated one (a 9x9 board looks the same turned round)."""
    found, corners = cv2.findChessboardCornersSB(
        image, board.pattern_size, flags=cv2.CALIB_CB_NORMALIZE_IMAGE
    )
    assert found, "the detector did not find the rendered board"
    corners = corners.reshape(-1, 2).astype(float)
    if np.abs(corners[::-1] - truth).max() < np.abs(corners - truth).max():
        corners = corners[::-1]
    return corners


def refine(image: np.ndarray, start: np.ndarray) -> np.ndarray:
    pts = start.astype(np.float32).reshape(-1, 1, 2).copy()
    return cv2.cornerSubPix(image, pts, (5, 5), (-1, -1), SUBPIX_CRITERIA).reshape(-1, 2)


def inside(uv: np.ndarray, camera: CameraModel, margin: float) -> bool:
    w, h = camera.image_size
    return bool(np.all(uv >= margin) and np.all(uv[:, 0] <= w - 1 - margin)
                and np.all(uv[:, 1] <= h - 1 - margin))


@pytest.mark.parametrize(
    ("camera", "board"),
    [
        (default_paper_camera(), OPENCV_BOARD),
        (default_paper_camera(), paper_board()),
        (default_wide_camera(), OPENCV_BOARD),
    ],
    ids=["paper-9x6", "paper-9x9", "wide-9x6"],
)
def test_detector_finds_the_ground_truth_corners(camera, board):
    capture = render_capture(camera, board, 3, seed=11, noise_std=0.0)
    for view in capture.views:
        assert view.image.shape == (camera.image_size[1], camera.image_size[0])
        assert view.image.dtype == np.uint8
        sb = detect(view.image, board, view.corners)
        err = np.linalg.norm(sb - view.corners, axis=1)
        assert np.sqrt(np.mean(err**2)) < 0.3
        refined = np.linalg.norm(refine(view.image, sb) - view.corners, axis=1)
        assert np.sqrt(np.mean(refined**2)) < 0.1
        assert refined.max() < 0.3


def test_board_colours_follow_the_board_spec():
    camera, board = default_paper_camera(), OPENCV_BOARD
    R, t = np.eye(3), np.array([-0.12, -0.075, 0.9])
    view = render_checkerboard(camera, board, R, t, noise_std=0.0, lighting=0.0, rng=0)
    sq = board.square_m
    # Centres of the square diagonally outside corner 0 (black), of its neighbour (white),
    # and of a point in the quiet zone (white).
    probes = np.array([[-sq / 2, -sq / 2, 0], [sq / 2, -sq / 2, 0], [-1.5 * sq, 2 * sq, 0]])
    u, v = np.rint(camera.project(probes, R, t)).astype(int).T
    values = view.image[v, u]
    assert values[0] < 50 and values[1] > 200 and values[2] > 200


def test_render_is_reproducible_for_a_seed():
    camera, board = default_paper_camera(), OPENCV_BOARD
    a = render_capture(camera, board, 2, seed=3)
    b = render_capture(camera, board, 2, seed=3)
    c = render_capture(camera, board, 2, seed=4)
    for va, vb in zip(a.views, b.views, strict=True):
        np.testing.assert_array_equal(va.image, vb.image)
        np.testing.assert_array_equal(va.corners, vb.corners)
    assert not np.array_equal(a.views[0].image, c.views[0].image)


@pytest.mark.parametrize("camera", [default_paper_camera(), default_wide_camera()],
                         ids=["paper", "wide"])
@pytest.mark.parametrize("board", [OPENCV_BOARD, paper_board()], ids=["9x6", "9x9"])
def test_poses_keep_the_board_inside_the_image(camera, board):
    poses = random_board_poses(camera, board, 25, np.random.default_rng(7))
    sq = board.square_m
    quiet_zone_corners = np.array(
        [[-2 * sq, -2 * sq, 0], [(board.cols + 1) * sq, -2 * sq, 0],
         [(board.cols + 1) * sq, (board.rows + 1) * sq, 0], [-2 * sq, (board.rows + 1) * sq, 0]]
    )
    for R, t in poses:
        assert np.all((board.object_points() @ R.T + t)[:, 2] > 0)
        assert inside(camera.project(board.object_points(), R, t), camera, 10.0)
        assert inside(camera.project(quiet_zone_corners, R, t), camera, 10.0)
        # The board's x axis points to the image right, its y axis down.
        assert R[0, 0] > 0.5 and R[1, 1] > 0.5


def test_poses_have_varied_tilts():
    poses = random_board_poses(default_paper_camera(), OPENCV_BOARD, 8, np.random.default_rng(2))
    normals = np.array([R[:, 2] for R, _ in poses])
    angles = np.degrees(np.arccos(np.clip(normals @ normals.T, -1, 1)))
    assert angles.max() > 30.0
    tilts = np.degrees(np.arccos(normals[:, 2]))
    assert np.all(tilts <= 45.0 + 1e-9) and tilts.max() > 20.0


def test_impossible_poses_are_reported():
    with pytest.raises(CourtsideError, match="could not place the board"):
        random_board_poses(default_paper_camera(), OPENCV_BOARD, 2, np.random.default_rng(0),
                           fill=(2.0, 2.5))


def shift_tracking_error(supersample: int) -> tuple[float, float]:
    """Worst mean offset and the rms error, pixels, of measured against true corner shifts
    when the board slides by fractions of a pixel."""
    camera, board = default_paper_camera(), OPENCV_BOARD
    R = rotation_from_rvec([0.3, -0.2, 0.05])
    t = np.array([-0.12, -0.07, 0.8])
    options = {"supersample": supersample, "noise_std": 0.0, "rng": 0}
    base = render_checkerboard(camera, board, R, t, **options)
    measured_base = refine(base.image, base.corners)
    bias, errors = 0.0, []
    for shift_px in (0.125, 0.25, 0.375, 0.5, 0.625):
        dt = np.array([shift_px * t[2] / camera.fx, 0.0, 0.0])
        moved = render_checkerboard(camera, board, R, t + dt, **options)
        true_shift = moved.corners - base.corners
        assert true_shift[:, 0].mean() == pytest.approx(shift_px, rel=0.2)
        error = refine(moved.image, base.corners) - measured_base - true_shift
        bias = max(bias, float(np.abs(error.mean(axis=0)).max()))
        errors.append(error)
    return bias, float(np.sqrt(np.mean(np.square(errors))))


def test_subpixel_pose_shift_moves_the_measured_corners():
    bias, rms = shift_tracking_error(supersample=4)
    assert bias < 0.02
    assert rms < 0.06
    _, rms_aliased = shift_tracking_error(supersample=1)
    assert rms < 0.5 * rms_aliased


def stereo_rig() -> tuple[CameraModel, CameraModel, np.ndarray, np.ndarray]:
    left = default_paper_camera()
    right = CameraModel(490.0, 489.0, 322.0, 240.5, 0.0, np.array([-0.05, 0.04, 0, 0, 0]))
    R_rl = rotation_from_rvec([0.0, -np.radians(5.0), 0.0])
    centre_right_in_left = np.array([0.15, 0.0, 0.01])
    return left, right, R_rl, -R_rl @ centre_right_in_left


def test_stereo_corners_are_visible_in_both_views():
    left, right, R_rl, t_rl = stereo_rig()
    stereo = render_stereo_capture(left, right, R_rl, t_rl, OPENCV_BOARD, 4, seed=5)
    for lv, rv in zip(stereo.left.views, stereo.right.views, strict=True):
        assert inside(lv.corners, left, 10.0) and inside(rv.corners, right, 10.0)
        expected = right.project(OPENCV_BOARD.object_points(), R_rl @ lv.R_cam_board,
                                 R_rl @ lv.t_cam_board + t_rl)
        np.testing.assert_allclose(rv.corners, expected, atol=1e-9)
    lv, rv = stereo.left.views[0], stereo.right.views[0]
    assert np.sqrt(np.mean((detect(lv.image, OPENCV_BOARD, lv.corners) - lv.corners) ** 2)) < 0.3
    assert np.sqrt(np.mean((detect(rv.image, OPENCV_BOARD, rv.corners) - rv.corners) ** 2)) < 0.3


def test_bumped_pairs_have_a_different_relative_pose():
    left, right, R_rl, t_rl = stereo_rig()
    stereo = render_stereo_capture(left, right, R_rl, t_rl, OPENCV_BOARD, 5, seed=8,
                                   bumped_pairs=[3], bump_rotation_deg=2.0)
    assert stereo.bumped_pairs == (3,)
    np.testing.assert_allclose(stereo.R_right_left, R_rl)
    for i in range(5):
        lv, rv = stereo.left.views[i], stereo.right.views[i]
        R_rel = rv.R_cam_board @ lv.R_cam_board.T
        angle = np.degrees(rotation_angle(R_rel @ R_rl.T))
        assert angle == pytest.approx(relative_pose_error_deg(stereo, i))
        if i == 3:
            assert angle == pytest.approx(2.0, abs=1e-9)
            assert inside(rv.corners, right, 10.0)
        else:
            assert angle < 1e-9


def test_captures_are_written_with_their_ground_truth(tmp_path):
    capture = render_capture(default_paper_camera(), OPENCV_BOARD, 2, seed=1)
    paths = write_capture(capture, tmp_path / "mono", prefix="left")
    assert [p.name for p in paths] == ["left01.png", "left02.png"]
    np.testing.assert_array_equal(cv2.imread(str(paths[1]), cv2.IMREAD_GRAYSCALE),
                                  capture.views[1].image)
    truth = json.loads((tmp_path / "mono" / "ground_truth.json").read_text())
    assert truth["board"] == {"cols": 9, "rows": 6, "square_m": 0.03}
    np.testing.assert_allclose(truth["camera_matrix"], capture.camera.K)
    np.testing.assert_allclose(truth["views"][1]["corners"], capture.views[1].corners)

    left, right, R_rl, t_rl = stereo_rig()
    stereo = render_stereo_capture(left, right, R_rl, t_rl, OPENCV_BOARD, 2, seed=2)
    lpaths, rpaths = write_stereo_capture(stereo, tmp_path / "stereo")
    assert [p.name for p in lpaths + rpaths] == ["left01.png", "left02.png",
                                                  "right01.png", "right02.png"]
    truth = json.loads((tmp_path / "stereo" / "ground_truth.json").read_text())
    np.testing.assert_allclose(truth["t_right_left"], t_rl)
    assert truth["right"]["views"][0]["image"] == "right01.png"
