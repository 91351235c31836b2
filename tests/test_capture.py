"""Capturing calibration views: coverage, guidance, auto-capture, frame sources, boards."""

from __future__ import annotations

import re
import time

import cv2
import numpy as np
import pytest

from courtside.core.board.detection import detect_corners
from courtside.core.board.spec import BoardSpec
from courtside.core.calibration.pipeline import calibrate
from courtside.core.capture import (
    AutoCapture,
    AutoCaptureConfig,
    CameraSource,
    FolderSource,
    FrameSource,
    VideoFileSource,
    board_image,
    coverage_map,
    guidance_from_calibration,
    list_cameras,
    sample_frames,
    save_board_pdf,
    save_board_png,
    suggest_next_view,
    tilt_coverage,
)
from courtside.core.errors import CourtsideError, ImageError
from courtside.core.geometry.rotations import rotation_from_rvec
from courtside.core.synth import default_paper_camera, random_board_poses, render_checkerboard

BOARD = BoardSpec(9, 6, 0.03)
SIZE = (640, 480)


# --- coverage -------------------------------------------------------------------------------
def test_coverage_counts_corners_per_cell_and_ignores_missing_ones():
    view1 = np.array([[10.0, 10.0], [170.0, 10.0], [170.0, 20.0], [np.nan, np.nan]])
    view2 = np.array([[639.0, 479.0], [-5.0, 3.0], [175.0, 15.0]])
    cov = coverage_map([view1, view2], SIZE, grid=(4, 3))  # cells of 160 x 160 px
    want = np.zeros((3, 4), int)
    want[0, 0], want[0, 1], want[2, 3] = 1, 3, 1
    assert np.array_equal(cov.counts, want)
    assert cov.views[0, 1] == 2 and cov.views[0, 0] == 1
    assert cov.fraction_covered == pytest.approx(3 / 12)
    assert len(cov.empty_cells) == 9


def test_a_centred_board_leaves_the_image_edges_uncovered():
    cam = default_paper_camera()
    R, t = np.eye(3), np.array([-0.12, -0.075, 0.8])
    cov = coverage_map([cam.project(BOARD.object_points(), R, t)], SIZE)
    assert cov.counts.shape == (12, 16) and cov.counts.sum() == BOARD.n_corners
    assert 0.05 < cov.fraction_covered < 0.5
    assert cov.counts[0].sum() == 0 and cov.counts[:, 0].sum() == 0


def test_tilt_coverage_names_the_directions_and_the_missing_ones():
    th = np.radians
    views = [rotation_from_rvec([0.0, th(30), 0.0]),          # left edge away
             rotation_from_rvec([th(-20), 0.0, 0.0]),         # top edge away
             rotation_from_rvec([th(3), th(-2), 0.0]),        # flat
             rotation_from_rvec([0.0, th(40), 0.0]) @ rotation_from_rvec([0, 0, th(25)])]
    tc = tilt_coverage(views)
    assert tc.directions == (("left",), ("up",), ("flat",), ("left",))
    assert tc.counts == {"flat": 1, "left": 2, "right": 0, "up": 1, "down": 0}
    assert tc.missing == ("right", "down")
    # A turn within the board's plane does not change its tilt.
    assert tc.max_angle_deg["left"] == pytest.approx(40.0)
    assert tc.about_y_deg[0] == pytest.approx(30.0) and tc.about_x_deg[1] == pytest.approx(-20)
    assert tc.histogram_y.sum() == 4 and tc.tilt_deg[3] == pytest.approx(40.0)


# --- guidance -------------------------------------------------------------------------------
def _centred_flatish_poses(cam, n, tilt_deg, rng):
    """Boards in the middle of the image, tilted a little in spread directions."""
    centre = np.array([4 * BOARD.square_m, 2.5 * BOARD.square_m, 0.0])
    Z = cam.fx * 10 * BOARD.square_m / (0.45 * SIZE[0])
    poses = []
    for i in range(n):
        psi = 2 * np.pi * i / n + rng.uniform(0, 1)
        R = rotation_from_rvec(np.radians(tilt_deg) * np.array([np.cos(psi), np.sin(psi), 0]))
        t = np.array([rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02), Z]) - R @ centre
        poses.append((R, t))
    return poses


@pytest.fixture(scope="module")
def centred_capture():
    """Five rendered views, all centred and tilted by 12 degrees at most, calibrated."""
    cam = default_paper_camera()
    rng = np.random.default_rng(2)
    views = [render_checkerboard(cam, BOARD, R, t, rng=rng)
             for R, t in _centred_flatish_poses(cam, 5, 12.0, rng)]
    dets = [detect_corners(v.image, BOARD, name=f"view{i}") for i, v in enumerate(views)]
    assert all(d.found for d in dets)
    result = calibrate(dets, BOARD, SIZE, method="default")
    return cam, dets, result, guidance_from_calibration(result)


@pytest.fixture(scope="module")
def added_views(centred_capture):
    """The capture recalibrated with the best and with the worst candidate added."""
    cam, dets, _, guidance = centred_capture
    rng = np.random.default_rng(11)
    out = {}
    for key, cand in (("best", guidance.candidates[0]), ("worst", guidance.candidates[-1])):
        view = render_checkerboard(cam, BOARD, cand.R_cam_board, cand.t_cam_board, rng=rng)
        det = detect_corners(view.image, BOARD, name=key)
        assert det.found, cand.label
        out[key] = (cand, calibrate([*dets, det], BOARD, SIZE, method="default"))
    return out


def test_guidance_reports_the_calibrations_own_uncertainty(centred_capture):
    _, _, result, guidance = centred_capture
    assert guidance.sigma3_fx == pytest.approx(result.sigma3.fx, rel=1e-6)
    assert guidance.sigma3_cx == pytest.approx(result.sigma3.cx, rel=1e-6)
    assert not guidance.bootstrap and guidance.n_views == 5


def test_after_centred_flat_views_the_board_should_be_tilted_or_moved(centred_capture):
    _, _, _, guidance = centred_capture
    best = guidance.best
    assert best.direction != "flat" or best.region != "centre"
    assert best.improvement > 0.3
    gains = [c.improvement for c in guidance.candidates]
    assert gains == sorted(gains, reverse=True)
    assert guidance.advice.startswith("Hold the board")
    assert f"fx ±{guidance.sigma3_fx:.2f} → ±{best.sigma3_fx:.2f} px" in guidance.advice


def test_adding_the_recommended_view_helps_more_than_the_worst_one(added_views):
    (_, best), (_, worst) = added_views["best"], added_views["worst"]
    assert best.sigma3.fx < 0.8 * worst.sigma3.fx


def test_predicted_uncertainty_is_close_to_the_one_obtained(added_views):
    for cand, result in added_views.values():
        assert cand.sigma3_fx == pytest.approx(result.sigma3.fx, rel=0.3), cand.label
        assert cand.sigma3_cx == pytest.approx(result.sigma3.cx, rel=0.3), cand.label


def test_every_candidate_shows_the_whole_board(centred_capture):
    _, _, _, guidance = centred_capture
    assert len(guidance.candidates) >= 30
    regions = {c.region for c in guidance.candidates}
    assert {"top left", "centre", "bottom right"} <= regions
    for c in guidance.candidates:
        assert c.outline.shape == (4, 2) and c.corners.shape == (BOARD.n_corners, 2)
        assert np.all(c.outline >= 0) and np.all(c.outline < np.array(SIZE))


def test_guidance_from_corners_alone_estimates_the_poses(centred_capture):
    _, _, result, guidance = centred_capture
    g = suggest_next_view(BOARD, SIZE, camera=result.camera, corners=list(result.corners),
                          free=("fx", "fy", "cx", "cy", *result.estimated),
                          sigma_px=guidance.sigma_px)
    assert g.sigma3_fx == pytest.approx(guidance.sigma3_fx, rel=0.02)
    assert g.best.label == guidance.best.label


def test_guidance_is_fast_for_twenty_views():
    cam = default_paper_camera()
    poses = random_board_poses(cam, BOARD, 20, np.random.default_rng(3))
    corners = [cam.project(BOARD.object_points(), R, t) for R, t in poses]
    kwargs = dict(camera=cam, corners=corners, R_cam_board=[p[0] for p in poses],
                  t_cam_board=[p[1] for p in poses], sigma_px=0.1)
    suggest_next_view(BOARD, SIZE, **kwargs)
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        g = suggest_next_view(BOARD, SIZE, **kwargs)
        best = min(best, time.perf_counter() - t0)
    assert best < 0.5
    assert 0 <= g.best.improvement <= 1 and g.best.sigma3_fx <= g.sigma3_fx


def test_before_three_views_the_guidance_is_a_fixed_starting_sequence():
    g = suggest_next_view(BOARD, SIZE)
    assert g.bootstrap and np.isnan(g.sigma3_fx)
    assert [c.label for c in g.candidates[:3]] == [
        "centre, flat", "top left, tilted left 30°", "bottom right, tilted down 30°"]
    assert g.advice.startswith("View 1: hold the board in the centre of the image, flat")
    cam = default_paper_camera()
    two = [cam.project(BOARD.object_points(), c.R_cam_board, c.t_cam_board)
           for c in g.candidates[:2]]
    g2 = suggest_next_view(BOARD, SIZE, camera=cam, corners=two)
    assert g2.bootstrap and g2.best.label == "bottom right, tilted down 30°"
    assert "tilted 30° down (bottom edge away from the camera)" in g2.advice


def test_guidance_refuses_when_nothing_is_estimated():
    cam = default_paper_camera()
    poses = random_board_poses(cam, BOARD, 4, np.random.default_rng(1))
    with pytest.raises(CourtsideError, match="neither fx nor cx"):
        suggest_next_view(BOARD, SIZE, camera=cam, R_cam_board=[p[0] for p in poses],
                          t_cam_board=[p[1] for p in poses], free=("fy", "cy"))


# --- auto-capture ---------------------------------------------------------------------------
def _board_corners(centre_uv, tilt=(0.0, 0.0)):
    cam = default_paper_camera()
    R = rotation_from_rvec([np.radians(tilt[0]), np.radians(tilt[1]), 0.0])
    xn = cam.undistort_normalized(np.array([centre_uv], float))[0]
    centre = np.array([4 * BOARD.square_m, 2.5 * BOARD.square_m, 0.0])
    t = 0.9 * np.array([xn[0], xn[1], 1.0]) - R @ centre
    return cam.project(BOARD.object_points(), R, t)


def _hold(auto, t0, corners, seconds, fps=30.0, jitter=0.3, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for k in range(round(seconds * fps)):
        out.append(auto.feed(t0 + k / fps, corners + rng.normal(0, jitter, corners.shape)))
    return out


def test_auto_capture_waits_for_a_steady_new_pose():
    auto = AutoCapture(BOARD, SIZE)
    assert auto.feed(0.0, None).reason == "no board in view"
    moving = [auto.feed(0.5 + k / 30, _board_corners((250 + 6 * k, 240))) for k in range(20)]
    assert not any(d.capture for d in moving)
    assert all(d.reason.startswith("hold still") for d in moving)
    held = _hold(auto, 2.0, _board_corners((320, 240)), 1.0)
    taken = [k for k, d in enumerate(held) if d.capture]
    assert len(taken) == 1 and 0.4 <= taken[0] / 30 <= 0.5
    assert held[taken[0]].reason == "steady and new: capturing"
    assert held[-1].reason == "move to a new pose: too close to capture 1"
    # A new place is captured; going back to the first is refused.
    held = _hold(auto, 4.0, _board_corners((200, 150)), 0.6, seed=1)
    assert sum(d.capture for d in held) == 1 and held[-1].n_captured == 2
    held = _hold(auto, 6.0, _board_corners((324, 238)), 0.6, seed=2)
    assert not any(d.capture for d in held)
    assert held[-1].reason == "move to a new pose: too close to capture 1"
    assert held[-1].nearest_capture == 1


def test_auto_capture_counts_a_new_tilt_as_a_new_pose():
    auto = AutoCapture(BOARD, SIZE, AutoCaptureConfig(steady_s=0.2))
    assert sum(d.capture for d in _hold(auto, 0.0, _board_corners((320, 240)), 0.5)) == 1
    tilted = _board_corners((320, 240), tilt=(0.0, 20.0))
    assert np.mean(np.linalg.norm(tilted - auto.captures[0], axis=1)) < 0.1 * 800
    assert sum(d.capture for d in _hold(auto, 1.0, tilted, 0.5)) == 1


def test_auto_capture_config_is_checked_and_frozen():
    with pytest.raises(CourtsideError):
        AutoCaptureConfig(steady_px=0)
    with pytest.raises(AttributeError):
        AutoCaptureConfig().steady_s = 1.0  # type: ignore[misc]


# --- frame sources --------------------------------------------------------------------------
def _write_video(path, n=20, size=(160, 120)):
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 10.0, size)
    assert writer.isOpened()
    for i in range(n):
        writer.write(np.full((size[1], size[0], 3), 10 * i, np.uint8))
    writer.release()
    return path


def _drain(source: FrameSource) -> list[np.ndarray]:
    frames = []
    while (f := source.read()) is not None:
        frames.append(f)
    return frames


def test_folder_source_reads_images_in_order_as_gray(tmp_path):
    for i in range(3):
        img = np.full((48, 64, 3), 40 * (i + 1), np.uint8)
        assert cv2.imwrite(str(tmp_path / f"img{i}.png"), img)
    with FolderSource(tmp_path) as src:
        assert isinstance(src, FrameSource) and src.size == (64, 48) and len(src) == 3
        frames = _drain(src)
    assert [int(f[0, 0]) for f in frames] == [40, 80, 120]
    assert all(f.dtype == np.uint8 and f.shape == (48, 64) for f in frames)


def test_video_file_is_read_back_skipped_and_sampled(tmp_path):
    path = _write_video(tmp_path / "board.avi")
    with VideoFileSource(path) as src:
        assert isinstance(src, FrameSource) and src.size == (160, 120)
        values = [int(f[60, 80]) for f in _drain(src)]
    assert len(values) == 20 and np.allclose(values, 10 * np.arange(20), atol=3)
    with VideoFileSource(path, every_n=5, max_frames=3) as src:
        assert np.allclose([int(f[0, 0]) for f in _drain(src)], [0, 50, 100], atol=3)
    frames = sample_frames(path, 5)
    assert np.allclose([int(f[0, 0]) for f in frames], [0, 50, 100, 140, 190], atol=3)


def test_a_truncated_video_just_ends_early(tmp_path):
    data = _write_video(tmp_path / "full.avi").read_bytes()
    cut = tmp_path / "cut.avi"
    cut.write_bytes(data[: len(data) * 6 // 10])
    with VideoFileSource(cut) as src:
        n = len(_drain(src))
    assert 3 <= n < 20
    frames = sample_frames(cut, 4)
    assert len(frames) == 4 and int(frames[-1][0, 0]) == pytest.approx(10 * (n - 1), abs=3)


@pytest.mark.parametrize("content", [b"", b"RIFF\x00\x00", "random"])
def test_a_corrupt_video_is_refused_with_a_clear_message(tmp_path, content):
    path = tmp_path / "bad.avi"
    path.write_bytes(np.random.default_rng(0).bytes(5000) if content == "random" else content)
    with pytest.raises(ImageError, match=r"bad\.avi"):
        VideoFileSource(path)
    with pytest.raises(ImageError, match="does not exist"):
        VideoFileSource(tmp_path / "missing.avi")


def test_cameras_are_listed_quickly():
    t0 = time.perf_counter()
    found = list_cameras()
    assert isinstance(found, list) and all(isinstance(i, int) for i in found)
    assert time.perf_counter() - t0 < 3.0


def test_a_missing_camera_is_reported():
    with pytest.raises(CourtsideError, match="camera 99 could not be opened"):
        CameraSource(99)


# --- printable board ------------------------------------------------------------------------
def _runs(line: np.ndarray) -> list[int]:
    """Lengths of the black runs along a row of pixels."""
    black = np.concatenate([[False], line < 128, [False]])
    edges = np.flatnonzero(np.diff(black.astype(int)))
    return list(edges[1::2] - edges[0::2])


def test_printed_png_has_true_size_squares_that_detect(tmp_path):
    board, dpi = BoardSpec(9, 6, 0.02), 100
    path = save_board_png(tmp_path / "board.png", board, dpi, "A4")
    from PIL import Image

    with Image.open(path) as im:
        assert im.info["dpi"][0] == pytest.approx(dpi, abs=0.01)
        page = np.asarray(im.convert("L"))
    assert page.shape == (round(210 / 25.4 * dpi), round(297 / 25.4 * dpi))  # landscape
    square_px = board.square_m * dpi / 0.0254
    det = detect_corners(page, board)
    assert det.found
    grid = det.corners.reshape(board.rows, board.cols, 2)
    assert np.diff(grid[..., 0], axis=1).mean() == pytest.approx(square_px, abs=1.0)
    assert np.diff(grid[..., 1], axis=0).mean() == pytest.approx(square_px, abs=1.0)
    # Corner 0 is the top-left one: its outside diagonal square is black.
    assert np.all(det.corners[0] <= det.corners.min(axis=0) + 1.0)
    row = page[int(grid[0, 0, 1] - square_px / 2)]
    assert all(abs(r - square_px) <= 1.0 for r in _runs(row))
    assert np.array_equal(page, board_image(board, dpi=dpi, paper="A4"))


def test_printed_pdf_is_one_true_size_page(tmp_path):
    path = save_board_pdf(tmp_path / "board.pdf", BoardSpec(9, 6, 0.02), "A4")
    data = path.read_bytes()
    assert data.startswith(b"%PDF")
    box = [float(v) for v in re.search(rb"/MediaBox \[\s*([\d.\s]+)\]", data).group(1).split()]
    assert box[2:] == pytest.approx([297 / 25.4 * 72, 210 / 25.4 * 72], abs=0.01)


def test_a_board_too_large_for_the_paper_is_refused(tmp_path):
    with pytest.raises(CourtsideError, match=r"largest square that fits is 23\.3 mm"):
        board_image(BoardSpec(9, 6, 0.03), paper="A4")
    with pytest.raises(CourtsideError, match="does not fit on A3"):
        save_board_pdf(tmp_path / "big.pdf", BoardSpec(9, 6, 0.05), "A3")
    assert not (tmp_path / "big.pdf").exists()
    assert board_image(BoardSpec(9, 6, 0.03), paper="A3", dpi=50).shape == (585, 827)
