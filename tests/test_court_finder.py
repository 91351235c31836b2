"""Finding the court in a camera's image with no clicks (issue 13, "No clicks")."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from courtside.core.board.spec import BoardSpec
from courtside.core.court.court_finder import CourtNotFoundError, find_court
from courtside.core.court.line_pixels import detect_line_pixels, line_candidates
from courtside.core.court.model import KEYPOINTS
from courtside.core.errors import CancelledError, CourtsideError, ImageError
from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.rotations import rotation_angle
from courtside.core.synth.board_poses import random_board_poses
from courtside.core.synth.checkerboard import render_checkerboard
from courtside.core.synth.court_scene import render_court_image
from courtside.core.synth.installation import random_installation

# The first camera of each kind among seeded random installations (core.synth.installation);
# the sideline one stands beyond the net's line (x > 0) and looks at the near half.
WANTED = {
    "corner": lambda cam: cam.placement == "corner",
    "centre": lambda cam: cam.placement == "centre",
    "sideline": lambda cam: cam.placement == "sideline" and cam.position[0] > 0.0,
}


def _render(kind: str):
    for seed in range(100):
        inst = random_installation(np.random.default_rng(seed))
        for index, truth in enumerate(inst.cameras):
            if WANTED[kind](truth):
                return render_court_image(truth.camera, truth.R_cam_court, truth.t_cam_court,
                                          court=inst.court, seed=inst.seed + index,
                                          supersample=1)
    raise AssertionError(f"no {kind} camera among 100 random installations")


@pytest.fixture(scope="module")
def scenes():
    """``scenes(kind)``: the rendered court and what :func:`find_court` found in it."""
    cache = {}

    def get(kind: str):
        if kind not in cache:
            rendered = _render(kind)
            cache[kind] = rendered, find_court(rendered.camera, rendered.image)
        return cache[kind]

    return get


def _keypoint_error_px(rendered, R, t) -> float:
    """Largest distance between the true and the found pixels of the visible keypoints."""
    names = sorted(rendered.keypoints_px)
    truth = np.array([rendered.keypoints_px[n] for n in names])
    from_model = rendered.camera.project(
        np.array([KEYPOINTS[n] for n in names]), R, t)
    return float(np.max(np.linalg.norm(from_model - truth, axis=1)))


@pytest.mark.parametrize("placement", ["corner", "centre", "sideline"])
def test_the_court_is_found_within_a_few_pixels(scenes, placement):
    rendered, found = scenes(placement)
    rotation_deg = np.degrees(rotation_angle(found.R_cam_court.T @ rendered.R_cam_court))
    centre = -found.R_cam_court.T @ found.t_cam_court
    true_centre = -rendered.R_cam_court.T @ rendered.t_cam_court
    assert rotation_deg < 0.2
    assert np.linalg.norm(centre - true_centre) < 0.15
    assert _keypoint_error_px(rendered, found.R_cam_court, found.t_cam_court) < 3.0
    assert found.score > 0.7
    assert {"near_baseline", "near_service_line"} <= set(found.visible_lines)
    assert np.allclose(found.homography, rendered.camera.K @ np.column_stack(
        [found.R_cam_court[:, :2], found.t_cam_court]))


def test_a_player_hiding_part_of_a_line_does_not_break_it(scenes):
    rendered, found = scenes("centre")
    assert max(rendered.line_hidden_fraction.values()) > 0.03   # the player is on a line
    assert _keypoint_error_px(rendered, found.R_cam_court, found.t_cam_court) < 3.0


def test_of_the_two_symmetric_poses_the_one_seeing_the_near_half_is_returned(scenes):
    """The court looks the same turned half round; the camera beyond the net's line (x > 0)
    looking at the near half is returned there, not on the far side of the court."""
    rendered, found = scenes("sideline")
    true_centre = -rendered.R_cam_court.T @ rendered.t_cam_court
    assert true_centre[0] > 0.0
    centre = -found.R_cam_court.T @ found.t_cam_court
    assert np.linalg.norm(centre - true_centre) < 0.15
    assert "near_baseline" in found.visible_lines and "far_baseline" not in found.visible_lines


def _a_camera() -> CameraModel:
    return random_installation(np.random.default_rng(2)).cameras[0].camera


def _checkerboard_view(camera: CameraModel) -> np.ndarray:
    board = BoardSpec(9, 6, 0.08)
    R, t = random_board_poses(camera, board, 1, np.random.default_rng(5))[0]
    return render_checkerboard(camera, board, R, t, supersample=1, rng=5).image


def _textured_noise(camera: CameraModel) -> np.ndarray:
    width, height = camera.image_size
    rng = np.random.default_rng(11)
    noise = cv2.GaussianBlur(rng.normal(128.0, 45.0, (height, width, 3)), (0, 0), 1.0)
    return np.clip(noise, 0, 255).astype(np.uint8)


@pytest.mark.parametrize("make_image", [_checkerboard_view, _textured_noise],
                         ids=["checkerboard", "noise"])
def test_an_image_with_no_court_says_so(make_image):
    camera = _a_camera()
    with pytest.raises(CourtNotFoundError) as error:
        find_court(camera, make_image(camera))
    message = str(error.value)
    assert message.startswith("the court was not found in the image")
    assert "--points" in message and "near half" in message
    assert isinstance(error.value, CourtsideError)


def test_an_image_of_another_size_is_refused():
    camera = _a_camera()
    with pytest.raises(ImageError, match="1280x720"):
        find_court(camera, np.zeros((480, 640, 3), np.uint8))


def test_progress_is_reported_and_cancel_stops(scenes):
    rendered, _ = scenes("corner")
    reports = []
    find_court(rendered.camera, rendered.image, progress=lambda f, m: reports.append((f, m)))
    fractions = [f for f, _ in reports]
    assert fractions[0] == 0.0 and fractions[-1] == 1.0
    assert fractions == sorted(fractions)
    calls = []

    def cancel_on_third_check() -> bool:
        calls.append(1)
        return len(calls) >= 3

    with pytest.raises(CancelledError):
        find_court(rendered.camera, rendered.image, cancelled=cancel_on_third_check)


# --- line pixels ---------------------------------------------------------------------------

def _drawn_lines(camera: CameraModel):
    """White lines of 1 to 9 px drawn straight on a grey, lightly textured ground."""
    width, height = camera.image_size
    rng = np.random.default_rng(3)
    image = np.full((height, width), 90.0) + cv2.GaussianBlur(
        rng.normal(0.0, 6.0, (height, width)), (0, 0), 2.0)
    lines = [((100, 80), (1180, 200), 1), ((200, 650), (1100, 600), 5),
             ((300, 100), (420, 690), 3), ((900, 60), (1200, 700), 9)]
    canvas = np.zeros((height * 8, width * 8), np.uint8)
    for (u0, v0), (u1, v1), w in lines:          # drawn 8x finer, then averaged: anti-aliased
        cv2.line(canvas, (u0 * 8 + 4, v0 * 8 + 4), (u1 * 8 + 4, v1 * 8 + 4), 255, w * 8)
    cover = canvas.reshape(height, 8, width, 8).mean(axis=(1, 3)) / 255.0
    image = image * (1 - cover) + 230.0 * cover
    return np.clip(image, 0, 255).astype(np.uint8), lines


def test_line_candidates_lie_on_the_drawn_lines_to_a_fraction_of_a_pixel():
    camera = CameraModel(1500.0, 1500.0, 639.5, 359.5, image_size=(1280, 720))
    image, lines = _drawn_lines(camera)
    candidates = line_candidates(detect_line_pixels(camera, image))
    assert len(candidates) == len(lines)
    for (u0, v0), (u1, v1), _ in lines:
        ends = np.array([[u0, v0, 1.0], [u1, v1, 1.0]])
        best = min(np.max(np.abs(ends @ c.line)) for c in candidates)
        assert best < 0.5


def test_lines_are_straightened_by_the_lens_model():
    """A line drawn straight in undistorted pixels and bent by the lens is found straight."""
    plain = CameraModel(1500.0, 1500.0, 639.5, 359.5, image_size=(1280, 720))
    lens = plain.with_dist(np.array([-0.15, 0.02, 0.0, 0.0, 0.0]))
    width, height = plain.image_size
    # Where each distorted pixel looks in undistorted pixels, computed every 4 px (at the
    # centres 4 k + 1.5 that cv2.resize puts its source pixels at) and interpolated.
    v, u = np.mgrid[0:height // 4, 0:width // 4] * 4.0 + 1.5
    und = lens.undistort_pixels(np.column_stack([u.ravel(), v.ravel()])).astype(np.float32)
    map_u, map_v = (cv2.resize(und[:, k].reshape(u.shape), (width, height)) for k in (0, 1))
    image, lines = _drawn_lines(plain)
    bent = cv2.remap(image, map_u, map_v, cv2.INTER_LINEAR)
    candidates = line_candidates(detect_line_pixels(lens, bent))
    assert len(candidates) == len(lines)
    for (u0, v0), (u1, v1), _ in lines:        # bent by up to 8 px; found straight to 0.3 px
        ends = np.array([[u0, v0, 1.0], [u1, v1, 1.0]])
        assert min(np.max(np.abs(ends @ c.line)) for c in candidates) < 0.3
