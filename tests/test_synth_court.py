"""The court simulator renders what its truth says: its own lens, its own court, its cameras."""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np
import pytest

from courtside.core.court.model import KEYPOINTS, court_lines
from courtside.core.errors import CourtsideError
from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.rotations import look_at
from courtside.core.synth import (
    CourtScene,
    Player,
    Venue,
    all_visible_points,
    clicked_points,
    random_installation,
    random_scene,
    render_calibration_views,
    render_court_image,
    render_installation_images,
    standard_court,
    write_calibration_views,
)
from courtside.core.synth.court_layout import (
    HALF_D,
    HALF_L,
    HALF_S,
    LINE_NAMES,
    keypoint_table,
    neighbouring_corners,
    painted_lines,
)
from courtside.core.synth.installation import (
    MARGIN_PX,
    SPOTS,
    near_half_outline,
    smallest_triangle,
)
from courtside.core.synth.lens import distort, pixel_rays, project_points, undistort
from courtside.core.synth.lens_grid import subpixel_offsets, subpixel_ray_bands

DIST = np.array([-0.15, 0.04, 4e-4, -3e-4, 0.01])
CALM = CourtScene(Venue(), shadow_edge=None, light_amplitude=0.0, player=None)


def small_camera(width=640, height=360, f=750.0, dist=DIST) -> CameraModel:
    return CameraModel(f, f * 1.001, (width - 1) / 2 + 3.0, (height - 1) / 2 - 2.0, 0.0, dist,
                       (width, height))


# --- the lens -------------------------------------------------------------------------------
def test_lens_inverse_round_trips_to_1e10():
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-0.6, 0.6, 20000), rng.uniform(-0.4, 0.4, 20000)
    xd, yd = distort(x, y, DIST)
    xu, yu, ok = undistort(xd, yd, DIST)
    assert ok.all()
    assert np.abs(xu - x).max() < 1e-10 and np.abs(yu - y).max() < 1e-10
    back = distort(xu, yu, DIST)
    assert max(np.abs(back[0] - xd).max(), np.abs(back[1] - yd).max()) < 1e-10


def test_lens_projection_agrees_with_opencv():
    camera = small_camera()
    rng = np.random.default_rng(1)
    X = np.column_stack([rng.uniform(-3, 3, 500), rng.uniform(-2, 2, 500), rng.uniform(4, 9, 500)])
    uv, valid = project_points(camera, np.eye(3), np.zeros(3), X)
    ref, _ = cv2.projectPoints(X, np.zeros(3), np.zeros(3), camera.K, camera.dist)
    assert valid.all()
    assert np.abs(uv - ref.reshape(-1, 2)).max() < 1e-8
    xy, ok = pixel_rays(camera, uv)
    assert ok.all()
    assert np.abs(xy - X[:, :2] / X[:, 2:]).max() < 1e-10


def test_lens_refuses_points_beyond_the_fold():
    dist = [-0.4, 0.0, 0.0, 0.0, 0.0]        # r (1 - 0.4 r^2) peaks at r_d = 0.61
    x, y, ok = undistort(np.array([0.3, 0.7]), np.array([0.0, 0.0]), dist)
    assert ok.tolist() == [True, False]
    assert np.isnan(x[1]) and abs(distort(x[:1], y[:1], dist)[0][0] - 0.3) < 1e-12


def test_a_lens_that_folds_inside_the_image_is_refused():
    # r (1 - 0.6 r^2) peaks at r_d = 0.5: the image corners (r_d = 0.83) have no ray.
    camera = CameraModel(60.0, 60.0, 39.5, 29.5, 0.0, [-0.6, 0.0, 0.0, 0.0, 0.0], (80, 60))
    R, t = look_at(np.array([-20.0, 0.0, 6.0]), np.array([-8.0, 0.0, 0.0]))
    with pytest.raises(CourtsideError, match="cannot be inverted"):
        render_court_image(camera, R, t, court=standard_court(), seed=0, scene=CALM)


def test_every_subpixel_ray_is_exact():
    camera = small_camera(160, 90, 190.0)
    across, down = (a.ravel() for a in subpixel_offsets(3))
    worst = 0.0
    for r0, r1, x, y, failed in subpixel_ray_bands(camera, 3, 2):
        assert failed == 0
        u = np.arange(160)[None, None, :] + across[:, None, None]
        v = np.arange(r0, r1)[None, :, None] + down[:, None, None]
        yd = (v - camera.cy) / camera.fy
        xd = (u - camera.cx) / camera.fx
        ex, ey = distort(x, y, camera.dist)
        worst = max(worst, np.abs(ex - xd).max(), np.abs(ey - yd).max())
    assert worst < 1e-10


# --- the court ------------------------------------------------------------------------------
def test_keypoint_table_is_the_court_models():
    ours = keypoint_table()
    assert set(ours) == set(KEYPOINTS)
    for name, xyz in KEYPOINTS.items():
        assert np.allclose(ours[name], xyz, atol=1e-12), name


def test_painted_lines_are_the_court_models_lines_at_equal_widths():
    for baseline in (0.05, 0.1):
        widths = {n: baseline if n.endswith("baseline") else 0.05 for n in LINE_NAMES}
        ours = painted_lines(widths)
        theirs = court_lines(baseline)
        assert [a.name for a in ours] == [b.name for b in theirs]
        for a, b in zip(ours, theirs, strict=True):
            assert np.allclose([a.x0, a.y0, a.x1, a.y1, a.width],
                               [b.x0, b.y0, b.x1, b.y1, b.width], atol=1e-12), a.name


def _half_level_crossings(image, camera, R, t, p_out, p_in, e_out, e_in):
    """Where a profile from ``p_out`` to ``p_in`` (ground points on either side of a line)
    crosses half the step from each side's background to the paint; and the projections
    of the line's two edges on the same profile. Distances along it, pixels."""
    uv, _ = project_points(camera, R, t, np.array([p_out, p_in, e_out, e_in]))
    a, b = uv[0], uv[1]
    length = np.linalg.norm(b - a)
    d = np.arange(0.0, length, 0.02)
    pts = (a[None] + (d / length)[:, None] * (b - a)[None]).astype(np.float32)
    prof = cv2.remap(image, pts[None, :, 0], pts[None, :, 1], cv2.INTER_CUBIC)[0].astype(float)
    lo, hi = np.linalg.norm(uv[2] - a), np.linalg.norm(uv[3] - a)
    paint = np.median(prof[(d > lo + 1.5) & (d < hi - 1.5)])
    crossings = []
    for edge, side in ((lo, -1.0), (hi, 1.0)):
        ring = (side * (d - edge) > 3.0) & (side * (d - edge) < 6.0)
        level = (np.median(prof[ring]) + paint) / 2.0
        near = np.flatnonzero(np.abs(d - edge) < 2.5)
        f = prof[near] - level
        k = np.flatnonzero(np.sign(f[:-1]) != np.sign(f[1:]))[0]
        i = near[k]
        crossings.append(d[i] + (d[i + 1] - d[i]) * (prof[i] - level) / (prof[i] - prof[i + 1]))
    return np.array(crossings), np.array([lo, hi])


@pytest.mark.parametrize("view", ["baseline", "sideline"])
def test_a_rendered_line_is_as_wide_as_its_truth(view):
    """Each line is painted with its own width: the edges found across a line in the image
    are the projections of its true edges (to a tenth of a pixel), and a line of another
    allowed width (a 10 cm baseline, a 5.5 cm sideline) would not match."""
    widths = {n: 0.05 for n in LINE_NAMES}
    widths["near_baseline"] = 0.083
    widths["left_singles_sideline"] = 0.046
    court = dataclasses.replace(standard_court("blue_hard"), line_widths_m=widths, wear=0.0)
    camera = small_camera()
    if view == "baseline":
        R, t = look_at(np.array([-17.0, 1.0, 4.0]), np.array([-11.0, 0.5, 0.0]))
        w = widths["near_baseline"]
        profiles = [([-HALF_L - 0.2, y, 0], [-HALF_L + w + 0.2, y, 0], [-HALF_L, y, 0],
                     [-HALF_L + w, y, 0]) for y in np.linspace(-1.2, 1.8, 13) if abs(y) > 0.2]
        nominal = 0.10
    else:
        R, t = look_at(np.array([-14.0, 0.5, 3.5]), np.array([-9.0, 4.1, 0.0]))
        w = widths["left_singles_sideline"]
        profiles = [([x, HALF_S + 0.2, 0], [x, HALF_S - w - 0.2, 0], [x, HALF_S, 0],
                     [x, HALF_S - w, 0]) for x in np.linspace(-10.8, -8.2, 12)]
        nominal = 0.055
    rendered = render_court_image(camera, R, t, court=court, seed=4, scene=CALM, noise_std=0.0)
    gray = rendered.image.astype(np.float32).mean(axis=2)
    found, truth = zip(*(_half_level_crossings(gray, camera, R, t, *p) for p in profiles),
                       strict=True)
    err = np.array(found) - np.array(truth)
    assert np.abs(np.median(err, axis=0)).max() < 0.1
    ratio = np.median(np.diff(found, axis=1) / np.diff(truth, axis=1))
    assert abs(ratio - 1.0) < 0.03
    assert abs(ratio * w / nominal - 1.0) > 0.1      # another width would not pass


# --- the player -----------------------------------------------------------------------------
def test_a_player_on_the_baseline_hides_part_of_it_and_a_keypoint_behind():
    camera = small_camera(320, 180, 375.0)
    centre, target = np.array([-20.0, 2.0, 5.0]), np.array([-10.0, 0.0, 0.0])
    R, t = look_at(centre, target)
    key = np.array(keypoint_table()["near_service_line_centre"])
    toward = centre[:2] - key[:2]
    toward /= np.linalg.norm(toward)
    # At this distance in front of the keypoint, its ray passes at chest height.
    reach = 1.25 * np.linalg.norm(centre[:2] - key[:2]) / centre[2]
    spot = key[:2] + reach * toward
    scene = dataclasses.replace(CALM, player=Player(-HALF_L + 0.03, 0.8, 0.0))
    on_line = render_court_image(camera, R, t, court=standard_court(), seed=2, scene=scene,
                                 supersample=2)
    assert on_line.line_hidden_fraction["near_baseline"] > 0.0
    assert on_line.hidden.max() == 1.0
    scene = dataclasses.replace(CALM, player=Player(float(spot[0]), float(spot[1]), 0.0))
    blocked = render_court_image(camera, R, t, court=standard_court(), seed=2, scene=scene,
                                 supersample=2)
    clear = render_court_image(camera, R, t, court=standard_court(), seed=2, scene=CALM,
                               supersample=2)
    assert "near_service_line_centre" in clear.keypoints_px
    assert "near_service_line_centre" not in blocked.keypoints_px
    assert clear.line_hidden_fraction["near_baseline"] == 0.0


def test_random_scenes_often_put_the_player_on_a_line():
    near_line = 0
    for seed in range(40):
        p = random_scene(np.random.default_rng(seed)).player
        near_line += abs(p.x + HALF_L) < 0.5 or min(abs(abs(p.y) - HALF_D),
                                                    abs(abs(p.y) - HALF_S)) < 0.4
    assert near_line >= 10


# --- installations --------------------------------------------------------------------------
def test_installations_see_the_near_half_from_their_spots():
    seen = set()
    for seed in range(8):
        inst = random_installation(np.random.default_rng(seed))
        assert [c.name for c in inst.cameras] == ["cam1", "cam2"]
        for cam in inst.cameras:
            uv, valid = project_points(cam.camera, cam.R_cam_court, cam.t_cam_court,
                                       near_half_outline())
            width, height = cam.camera.image_size
            assert valid.all()
            assert uv.min() >= MARGIN_PX - 0.5
            assert uv[:, 0].max() <= width - 1 - MARGIN_PX + 0.5
            assert uv[:, 1].max() <= height - 1 - MARGIN_PX + 0.5
            x, y, z = cam.position
            assert 1200 <= cam.camera.fx <= 2200 and -0.15 <= cam.camera.dist[0] <= 0.0
            if cam.placement == "corner":
                assert x < -HALF_L and abs(y) > HALF_D - 1.0 and z >= 3.0
            elif cam.placement == "centre":
                assert x < -HALF_L and z >= 6.0
            else:
                assert abs(y) > HALF_D + 1.9 and z >= 4.0
            seen.add(cam.placement)
        assert inst.cameras[0].placement != inst.cameras[1].placement or \
            np.sign(inst.cameras[0].position[1]) != np.sign(inst.cameras[1].position[1])
    assert seen == {spot for spot, _ in SPOTS}


@pytest.fixture(scope="module")
def small_installation():
    inst = random_installation(np.random.default_rng(11), image_size=(320, 180))
    return inst, render_installation_images(inst, supersample=2)


def test_renders_are_reproducible_by_seed(small_installation):
    inst, images = small_installation
    again = render_installation_images(inst, supersample=2)
    for name, rendered in images.items():
        assert rendered.image.shape == (180, 320, 3) and rendered.image.dtype == np.uint8
        assert np.array_equal(rendered.image, again[name].image)
        assert rendered.keypoints_px == again[name].keypoints_px
    other = dataclasses.replace(inst, seed=inst.seed + 1)
    changed = render_installation_images(other, supersample=2)
    assert not np.array_equal(changed["cam1"].image, images["cam1"].image)


def test_clicks_are_spread_keypoints_with_noise(small_installation):
    inst, images = small_installation
    rendered = images["cam1"]
    truth = rendered.keypoints_px
    exact = clicked_points(rendered, np.random.default_rng(0), noise_px=0.0)
    assert len(exact) == 4
    assert all(keypoint_table()[k][2] == 0.0 and exact[k] == truth[k] for k in exact)
    assert smallest_triangle(np.array(list(exact.values()))) > 0.005 * 320 * 180
    noisy = clicked_points(rendered, np.random.default_rng(0), noise_px=3.0)
    off = np.array([np.subtract(noisy[k], truth[k]) for k in noisy])
    assert 0.3 < np.abs(off).max() < 15.0
    wrong = clicked_points(rendered, np.random.default_rng(5), noise_px=0.0, wrong_corner=True)
    moved = [k for k in wrong if wrong[k] != truth[k]]
    assert len(moved) == 1
    corners = np.array(neighbouring_corners(moved[0], inst.court))
    options, _ = project_points(rendered.camera, rendered.R_cam_court, rendered.t_cam_court,
                                corners)
    assert np.abs(options - np.array(wrong[moved[0]])).sum(axis=1).min() < 1e-9
    every = all_visible_points(rendered, np.random.default_rng(1), noise_px=0.0)
    assert every == truth


def test_calibration_views_are_written_for_each_camera(small_installation, tmp_path):
    inst, _ = small_installation
    captures = render_calibration_views(inst, n_views=2, supersample=2)
    files = write_calibration_views(captures, tmp_path)
    for cam in inst.cameras:
        capture = captures[cam.name]
        assert capture.camera == cam.camera
        for view in capture.views:
            assert view.image.shape == (180, 320)
            assert view.corners.min() > 0 and view.corners[:, 0].max() < 319
        assert [p.name for p in files[cam.name]] == ["view01.png", "view02.png"]
        assert (tmp_path / cam.name / "ground_truth.json").is_file()
