"""The Court page of the calibration wizard, driven as a technician would on rendered
installations: open a court image (or a frame of a video), click keypoints or find the
court, refine on the lines, save the registered rig, open it in Review, keep it in the
session. What the page shows must be what core computed."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from PySide6.QtCore import QPoint, QPointF, Qt

from courtside.app.calibration.court_display import court_px
from courtside.app.calibration.view_model import CalibrationOutcome
from courtside.core.board.spec import BoardSpec
from courtside.core.calibration.result import CalibrationResult, Intrinsics3Sigma
from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.rotations import look_at
from courtside.core.io import load_rig, rig_to_dict, save_camera
from courtside.core.synth.court_layout import standard_court
from courtside.core.synth.court_scene import render_court_image
from courtside.widgets.court_overlay import N_RESIDUAL_BINS, residual_bins
from tests.gui.test_court_widgets import hover, press_move_release

ROOT = Path(__file__).resolve().parents[2]
SHOTS = ROOT / "bench-out" / "screenshots" / "court-page"
SIZE = (480, 270)
CLICKED = ("near_baseline_singles_left", "near_baseline_singles_right",
           "near_service_line_singles_left", "near_service_line_singles_right")
#: What a technician clicks when a corner of CLICKED is hidden or out of the picture.
SPARE = ("near_baseline_doubles_left", "near_baseline_doubles_right",
         "near_service_line_centre", "far_service_line_singles_right",
         "far_service_line_singles_left")
#: Two cameras of one installation: behind the near baseline, left and right of centre.
POSES = {"north": ((-21.0, 2.0, 6.0), (-6.0, 0.0, 0.0)),
         "south": ((-20.0, -2.5, 6.5), (-6.0, 0.3, 0.0))}


def calibration(camera: CameraModel) -> CalibrationResult:
    """A camera as ``courtside calibrate`` would give it, with a small uncertainty."""
    sigma = Intrinsics3Sigma(0.6, 0.6, 0.5, 0.5, 0.0, np.array([0.002, 0.004, 0, 0, 0]))
    return CalibrationResult("refined", camera, sigma, 0.12, (0.08, 0.08), (),
                             BoardSpec(9, 6, 0.03))


@pytest.fixture(scope="module")
def installation(tmp_path_factory):
    """Each camera's true model and pose, its rendered court image (a PNG, and a short
    video whose frame 1 it is) and its camera file."""
    folder = tmp_path_factory.mktemp("court")
    out = {}
    for k, (name, (centre, target)) in enumerate(POSES.items()):
        cam = CameraModel(480.0, 480.0, 239.5, 134.5, 0.0,
                          np.array([-0.08, 0.02, 0.0, 0.0, 0.0]), SIZE)
        R, t = look_at(np.array(centre), np.array(target))
        shot = render_court_image(cam, R, t, court=standard_court(), seed=11 + k,
                                  supersample=1)
        png = folder / f"{name}.png"
        cv2.imwrite(str(png), shot.image)
        video = folder / f"{name}.avi"
        vw = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 25, SIZE)
        for f in range(3):
            vw.write(shot.image if f == 1 else np.zeros_like(shot.image))
        vw.release()
        cam_file = save_camera(folder / f"{name}.json", calibration(cam))
        out[name] = {"shot": shot, "png": png, "video": video, "camera_file": cam_file,
                     "centre": np.array(centre)}
    return out


def make_window(qtbot):
    from courtside.app.main import build_window

    w = build_window(demo=False)
    w.errors = []
    w.show_error = lambda title, msg: w.errors.append((title, msg))
    w.ask_recover = lambda rec: False
    w.locate_media = lambda p: pytest.fail(f"asked where {p} went")
    qtbot.addWidget(w)
    w.resize(1500, 940)
    w.show()
    w.calibration.go(6)
    return w


def idle(qtbot, w, timeout=120_000):
    qtbot.wait(20)
    qtbot.waitUntil(lambda: not w.busy, timeout=timeout)


def add_camera(qtbot, w, installation, name: str, *, video: bool = False):
    page = w.calibration.court_page
    page.add_camera_file(str(installation[name]["camera_file"]))
    if video:
        page.frame.setValue(1)
        page.open_court_image(str(installation[name]["video"]), 1)
    else:
        page.open_court_image(str(installation[name]["png"]))
    idle(qtbot, w)
    return page


def seen(installation, name: str, k: int = 4) -> tuple[str, ...]:
    """The first ``k`` keypoints of CLICKED, then SPARE, that the camera sees."""
    truth = installation[name]["shot"].keypoints_px
    return tuple([n for n in (*CLICKED, *SPARE) if n in truth][:k])


def click_keypoints(qtbot, page, installation, name: str, names=None, noise_px=1.5,
                    seed=0):
    """Choose each keypoint in the list and click it on the image, a little off."""
    rng = np.random.default_rng(seed)
    view = page.picker.view
    truth = installation[name]["shot"].keypoints_px
    names = names or seen(installation, name)
    for kp in names:
        page.picker.set_current(kp)
        u, v = np.array(truth[kp]) + rng.normal(0.0, noise_px, 2)
        qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton,
                         pos=view.mapFromScene(QPointF(u, v)))


def layer_segments(view, layer: str) -> int:
    """The straight segments a layer draws (its polylines are joined into subpaths)."""
    return sum(len(poly) - 1 for item in view.layer_items(layer)
               for poly in item.path().toSubpathPolygons())


# ------------------------------------------------------------------ one camera, by clicks
def test_four_clicks_pose_the_camera_and_the_lines_refine_it(qtbot, installation):
    w = make_window(qtbot)
    page = add_camera(qtbot, w, installation, "north")
    cam = page.current()
    assert cam.image.shape[:2] == (SIZE[1], SIZE[0])
    click_keypoints(qtbot, page, installation, "north")
    assert set(cam.clicks) == set(seen(installation, "north"))
    # the pose from the clicks alone: the court drawn dashed, each click's residual beside it
    assert cam.clicked is not None and page.view.overlay.has_court("before")
    assert not page.view.overlay.has_court("after")
    assert page.picker.view.residual_labels() == {
        k: f"{v:.1f}" for k, v in cam.clicked.click_residuals_px.items()}
    SHOTS.mkdir(parents=True, exist_ok=True)
    u, v = cam.clicks[next(iter(cam.clicks))]
    hover(page.picker.view, page.picker.view.mapFromScene(QPointF(u + 1.5, v - 1.0)))
    assert page.picker.view.loupe.isVisible()             # the loupe, over the first click
    page.grab().save(str(SHOTS / "court-page-before.png"))
    qtbot.mouseClick(page.refine, Qt.MouseButton.LeftButton)
    idle(qtbot, w)
    assert w.errors == []
    reg = cam.registration
    assert reg is not None and reg.start == "clicks"
    fit = reg.line_fit
    # what is shown is what core computed: edges by residual colour, lines, clicks, top view
    overlay = page.view.overlay
    assert overlay.has_court("after") and overlay.edge_count == len(fit.edges.uv)
    scale = page.view.scale_px
    assert overlay.bin_counts() == np.bincount(residual_bins(fit.edges.residual_px, scale),
                                               minlength=N_RESIDUAL_BINS).tolist()
    table = page.view.lines
    for line, rep in reg.lines.items():
        assert table.cell_text(line, "points") == str(rep.edge_points)
        if rep.edge_points:
            assert table.cell_text(line, "rms (px)") == f"{rep.rms_px:.2f}"
            assert table.cell_text(line, "width ± 3σ (mm)") == (
                f"{1000 * rep.width_m:.1f} ± {1000 * rep.width_3sigma_m:.1f}")
    assert page.picker.view.residual_labels() == {
        k: f"{v:.1f}" for k, v in reg.click_residuals_px.items()}
    (mark,) = page.view.top.cameras()
    assert np.allclose(mark.position_m, reg.position_m)
    assert np.allclose(mark.position_3sigma_m, reg.position_3sigma_m)
    # the after court is the refined pose's projection
    want = court_px(reg.camera, reg.R_cam_court, reg.t_cam_court)
    assert layer_segments(page.picker.view, overlay.layer("after")) == sum(
        len(p) - 1 for p in want)
    # and the camera stands where it was rendered from (core's accuracy, checked loosely)
    assert np.linalg.norm(reg.position_m - installation["north"]["centre"]) < 0.1
    page.grab().save(str(SHOTS / "court-page-after.png"))


def test_a_dragged_click_drops_the_stale_refinement(qtbot, installation):
    w = make_window(qtbot)
    page = add_camera(qtbot, w, installation, "north")
    click_keypoints(qtbot, page, installation, "north")
    page.principal.setChecked(True)          # the principal point refined too, not k1, k2
    page.refine_lines()
    idle(qtbot, w)
    cam = page.current()
    assert cam.registration is not None
    calibrated, refined = cam.calibration.camera, cam.registration.camera
    assert (refined.cx, refined.cy) != (calibrated.cx, calibrated.cy)
    assert np.array_equal(refined.dist, calibrated.dist) and refined.fx == calibrated.fx
    view = page.picker.view
    first = next(iter(cam.clicks))
    u, v = cam.clicks[first]
    view.zoom_by(5.0, QPointF(view.mapFromScene(QPointF(u, v))))   # zoomed in to adjust
    start = view.mapFromScene(QPointF(u, v))
    press_move_release(view, start, start + QPoint(12, -5))     # 2.5 image px
    moved = view.mapToScene(start + QPoint(12, -5))
    assert np.allclose(cam.clicks[first], (moved.x(), moved.y()), atol=1.0)
    assert cam.registration is None and not page.view.overlay.has_court("after")
    assert page.view.overlay.edge_count == 0 and cam.clicked is not None


# ------------------------------------------------------------------ no clicks
def test_the_court_is_found_in_a_video_frame_without_clicks(qtbot, installation):
    w = make_window(qtbot)
    page = add_camera(qtbot, w, installation, "south", video=True)
    cam = page.current()
    # frame 1 is the court (frames 0 and 2 are black), as MJPG keeps it
    diff = np.abs(cam.image.astype(int) - installation["south"]["shot"].image).mean()
    assert cam.frame == 1 and diff < 6
    qtbot.mouseClick(page.find, Qt.MouseButton.LeftButton)
    idle(qtbot, w)
    assert w.errors == []
    det = cam.found
    assert det is not None and page.view.overlay.has_court("before")
    want = court_px(cam.camera, det.R_cam_court, det.t_cam_court)
    assert layer_segments(page.picker.view, page.view.overlay.layer("before")) == sum(
        len(p) - 1 for p in want)
    assert f"score {det.score:.2f}" in page.message.text()
    found_at = -det.R_cam_court.T @ det.t_cam_court
    assert np.linalg.norm(found_at - installation["south"]["centre"]) < 0.5
    SHOTS.mkdir(parents=True, exist_ok=True)
    page.grab().save(str(SHOTS / "court-found.png"))


# ------------------------------------------------------------------ bad input
def test_a_court_image_of_another_size_is_refused_in_the_page(qtbot, installation, tmp_path):
    w = make_window(qtbot)
    page = add_camera(qtbot, w, installation, "north")
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), cv2.resize(installation["north"]["shot"].image, (320, 180)))
    page.open_court_image(str(small))
    idle(qtbot, w)
    page.refine_lines()          # no clicks yet: it says what to do first
    assert "click at least 4" in page.message.text()
    page.find_court()
    idle(qtbot, w)
    text = page.message.text()
    assert "320x180" in text and "480x270" in text
    assert page.message.styleSheet() == "color: #c00000;"
    assert page.current().found is None and w.errors[-1][0] == "Find the court"


def test_clicks_that_contradict_each_other_are_reported(qtbot, installation):
    w = make_window(qtbot)
    page = add_camera(qtbot, w, installation, "north")
    truth = installation["north"]["shot"].keypoints_px
    names = [*seen(installation, "north"), "near_service_line_centre"]
    click_keypoints(qtbot, page, installation, "north", names=names, noise_px=0.5)
    assert page.current().clicked is not None
    # the centre clicked on the left service line corner: named for the wrong keypoint
    view = page.picker.view
    page.picker.set_current("near_service_line_centre")
    qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton,
                     pos=view.mapFromScene(QPointF(*truth["far_service_line_centre"])))
    cam = page.current()
    assert cam.clicked is None and "contradict" in cam.error
    assert "contradict" in page.message.text() and "near_service_line_centre" in cam.error


def test_cancelling_the_search_changes_nothing(qtbot, installation):
    w = make_window(qtbot)
    page = add_camera(qtbot, w, installation, "south")
    page.find_court()
    assert w.busy
    w.cancel_work()
    idle(qtbot, w)
    assert page.current().found is None and "cancelled" in page.message.text()


# ------------------------------------------------------------------ the wizard's cameras
def test_one_camera_mode_adds_each_new_capture_as_a_camera(qtbot, installation):
    w = make_window(qtbot)
    model, page = w.calibration.model, w.calibration.court_page
    first = calibration(installation["north"]["shot"].camera)
    model.set_outcome(CalibrationOutcome({"left": {"refined": first}}, {}, None))
    assert page.court.names() == ["camera 1"]
    again = calibration(installation["north"]["shot"].camera)   # the same capture, again
    model.set_outcome(CalibrationOutcome({"left": {"refined": again}}, {}, None))
    assert page.court.names() == ["camera 1"] and page.court.cameras[0].calibration is again
    model.set_camera_count(1)                                   # a new capture: camera 2
    model.set_outcome(CalibrationOutcome({"left": {"refined": first}}, {}, None))
    assert page.court.names() == ["camera 1", "camera 2"]
    assert w.calibration.steps.item(6).text().endswith("Court")


# ------------------------------------------------------------------ the rig
def test_two_cameras_save_a_rig_that_opens_in_review_and_stays_in_the_session(
        qtbot, installation, tmp_path, monkeypatch):
    w = make_window(qtbot)
    page = add_camera(qtbot, w, installation, "north")
    click_keypoints(qtbot, page, installation, "north")
    add_camera(qtbot, w, installation, "south")
    click_keypoints(qtbot, page, installation, "south", seed=1)
    rig_path = tmp_path / "court-rig.json"
    page.save_rig(str(rig_path))
    idle(qtbot, w)
    assert w.errors == []
    rig = load_rig(rig_path)
    assert [c.name for c in rig.cameras] == ["north", "south"] and rig.frame == "court"
    assert rig.registration.method == "lines"
    for cam in page.court.cameras:
        entry = rig.registration.camera(cam.name)
        assert np.allclose(entry.position_m, cam.registration.position_m)
        assert np.allclose(rig.camera(cam.name).R_cam_world, cam.registration.R_cam_court)
    assert page.court.rig_path == rig_path and "wrote" in page.message.text()
    marks = page.view.top.cameras()
    assert [m.name for m in marks] == ["north", "south"]
    for m, cam in zip(marks, page.court.cameras, strict=True):
        assert np.allclose(m.position_m, cam.registration.position_m)
    page.view.top.resize(560, 330)
    SHOTS.mkdir(parents=True, exist_ok=True)
    page.view.top.grab().save(str(SHOTS / "court-page-top-view.png"))
    # the Review workspace's Open dialog comes up holding the registered rig
    assert page.open_in_review(ask=False)
    assert page.rig_actions.review_dialog.rig.text() == str(rig_path)
    assert w.stack.currentWidget() is w.review
    # the session keeps it all, and reopening recomputes nothing
    session = tmp_path / "session.json"
    assert w.sessions.save_as(str(session)) == session
    import courtside.app.calibration.court_tasks as court_tasks

    w2 = make_window(qtbot)
    for fn in ("register_camera", "register_installation"):
        monkeypatch.setattr(court_tasks, fn, lambda *a, **k: pytest.fail("recomputed"))
    assert w2.sessions.open(str(session))
    page2 = w2.calibration.court_page
    assert page2.court.names() == ["north", "south"]
    assert rig_to_dict(page2.court.rig) == rig_to_dict(page.court.rig)
    assert page2.court.rig_path == rig_path
    for a, b in zip(page.court.cameras, page2.court.cameras, strict=True):
        assert a.clicks == b.clicks and np.array_equal(a.image, b.image)
        assert np.array_equal(a.registration.line_fit.edges.residual_px,
                              b.registration.line_fit.edges.residual_px)
    page2.select_camera("south")
    assert page2.view.overlay.edge_count == len(
        page2.current().registration.line_fit.edges.uv)
    assert w2.errors == []
