"""The Calibration workspace, driven as a technician would: board, capture, review,
calibrate, results, stereo, export. Every number shown must be core's."""

from __future__ import annotations

import time
from pathlib import Path

import cv2
import numpy as np
import pytest
from PySide6.QtCore import QSettings, QTimer
from PySide6.QtGui import QImage

from courtside.app.calibration.results_page import comparison_rows
from courtside.app.calibration.workspace import CalibrationWorkspace
from courtside.app.main_window import MainWindow
from courtside.core.board.spec import BoardSpec
from courtside.core.geometry.camera import CameraModel
from courtside.core.io import load_rig
from courtside.core.synth import (
    random_board_poses,
    render_checkerboard,
    render_stereo_capture,
    write_stereo_capture,
)
from courtside.core.synth.board_shape import BentBoard
from tests.conftest import real_set
from tests.gui import helpers
from tests.test_stereo import BOARD, LEFT, R_RL, RIGHT, T_RL

SHOTS = Path(__file__).resolve().parents[2] / "bench-out" / "screenshots" / "calibration"


def shoot(widget, name: str) -> QImage:
    return helpers.shoot(widget, SHOTS, name)


@pytest.fixture
def window(qtbot, tmp_path):
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    w = MainWindow(settings)
    errors = []
    w.show_error = lambda title, msg: errors.append((title, msg))
    w.errors = errors
    cal = CalibrationWorkspace(w)
    w.add_workspace("Calibration", cal)
    w.cal = cal
    qtbot.addWidget(w)
    w.resize(1400, 900)
    w.show()
    return w


@pytest.fixture(scope="module")
def pair_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("pairs")
    cap = render_stereo_capture(LEFT, RIGHT, R_RL, T_RL, BOARD, 10, seed=5)
    write_stereo_capture(cap, folder)
    return folder


def wait_idle(qtbot, window, timeout=120_000):
    qtbot.waitUntil(lambda: not window.busy, timeout=timeout)


def test_wizard_end_to_end_on_a_rendered_stereo_pair(qtbot, window, pair_folder, tmp_path):
    cal = window.cal
    shoot(window, "1-board")
    cal.go(1)
    cal.capture_page.pair.setChecked(True)
    assert cal.capture_page.add_folder_path(str(pair_folder)) == 20
    wait_idle(qtbot, window)
    assert all(d.found for c in cal.model.cameras for d in c.detections)
    shoot(window, "2-capture")
    cal.go(2)
    cal.review_page.strip.model().wait_for_done()
    qtbot.wait(200)
    shoot(window, "3-review")
    cal.go(3)
    ticks = []
    timer = QTimer()
    timer.timeout.connect(lambda: ticks.append(time.perf_counter()))
    timer.start(20)
    cal.calibrate_page.start()
    assert window.busy
    wait_idle(qtbot, window)
    timer.stop()
    assert window.errors == []
    assert len(ticks) > 10  # the event loop kept running during the calibration
    gaps = np.diff(ticks)
    assert gaps.max() < 1.0
    out = cal.model.outcome
    assert out is not None and out.stereo is not None
    shoot(window, "4-calibrate")
    # The tables show core's numbers.
    page = cal.results_page
    page.camera.setCurrentText("left")
    _headers, rows, _ = comparison_rows(out.results["left"]["default"],
                                       out.results["left"]["refined"])
    shown = [[page.table.item(r, c).text() for c in range(page.table.columnCount())]
             for r in range(page.table.rowCount())]
    assert shown == [list(r) for r in rows]
    assert f"{out.results['left']['refined'].camera.fx:.5f}" in shown[0][2]
    cal.go(4)
    for k in range(page.tabs.count()):
        page.tabs.setCurrentIndex(k)
        qtbot.wait(50)
        shoot(window, f"5-results-{k}")
    cal.go(5)
    qtbot.wait(50)
    shoot(window, "6-stereo")
    st = out.stereo["refined"]
    sp = cal.stereo_page
    sp.view_kind.setCurrentIndex(1)
    line = sp.epipolar_line("left", 300.0, 200.0)
    from courtside.core.geometry.epipolar import epipolar_lines_in_right

    want = epipolar_lines_in_right(st.F, st.rig.cameras[0].camera.undistort_pixels(
        np.array([[300.0, 200.0]])))[0]
    assert np.allclose(line, want)
    sp.epipolar("left", 300.0, 200.0)
    shoot(window, "6-stereo-epipolar")
    cal.go(7)
    ep = cal.export_page
    ep.what.setCurrentText("stereo rig")
    written = ep.export_to("courtside", str(tmp_path / "rig.json"))
    assert written and load_rig(written[0]).stereo.baseline_m == pytest.approx(
        st.rig.stereo.baseline_m)
    for fmt in ("opencv", "ros", "kalibr", "colmap"):
        ep.export_to(fmt, str(tmp_path / f"out-{fmt}"))
    shoot(window, "7-export")


def test_wizard_on_opencvs_sample_photographs(qtbot, window):
    cal = window.cal
    assert cal.capture_page.add_folder_path(str(real_set("opencv-left"))) == 13
    wait_idle(qtbot, window)
    cal.calibrate_page.start()
    wait_idle(qtbot, window)
    res = cal.model.outcome.results["left"]["refined"]
    assert abs(res.camera.fx - 532.8) / 532.8 < 0.005
    cal.go(4)
    shoot(window, "real-results")


def test_the_lens_model_and_board_shape_chosen_reach_every_solve(qtbot, window):
    cal = window.cal
    assert cal.capture_page.add_folder_path(str(real_set("opencv-left"))) == 13
    wait_idle(qtbot, window)
    cal.go(3)
    page = cal.calibrate_page
    page.lens.setCurrentText("pinhole-opencv8")
    page.shape.setCurrentText("flat")
    shoot(window, "calibrate-options")
    page.start()
    wait_idle(qtbot, window)
    assert window.errors == []
    for method in ("default", "refined"):
        res = cal.model.outcome.results["left"][method]
        assert res.camera.model == "pinhole-opencv8" and len(res.camera.dist) == 8
        assert res.warp is None
    cal.go(4)
    table = cal.results_page.table
    names = [table.item(r, 0).text() for r in range(table.rowCount())]
    assert "lens model" in names and "k6" in names
    shoot(window, "results-opencv8")


def test_cancel_keeps_the_earlier_results(qtbot, window, pair_folder):
    cal = window.cal
    cal.capture_page.add_folder_path(str(pair_folder), camera="left")
    wait_idle(qtbot, window)
    cal.calibrate_page.start()
    qtbot.wait(100)
    window.cancel_work()
    wait_idle(qtbot, window)
    assert cal.model.outcome is None
    assert window.errors == []


def test_excluding_views_until_fewer_than_three_is_refused(qtbot, window):
    cal = window.cal
    cal.capture_page.add_folder_path(str(real_set("opencv-left")))
    wait_idle(qtbot, window)
    cam = cal.model.camera("left")
    for i in range(len(cam) - 2):
        cal.model.set_accepted("left", i, False)
    ok, why = cal.model.can_calibrate()
    assert not ok and "at least 3" in why
    cal.calibrate_page.start()
    assert window.errors and "at least 3" in window.errors[-1][1]


def test_a_folder_with_non_images_and_corrupt_files_gets_a_message(qtbot, window, tmp_path):
    (tmp_path / "notes.txt").write_text("not an image")
    (tmp_path / "broken.png").write_bytes(b"\x89PNG\r\n\x1a\n broken")
    cal = window.cal
    cal.capture_page.add_folder_path(str(tmp_path))
    wait_idle(qtbot, window)
    det = cal.model.camera("left").detections[0]
    assert not det.found and "broken.png" in det.reason and "PNG" in det.reason


def test_no_camera_device_is_said_plainly(qtbot, window):
    found = window.cal.capture_page.find_cameras()
    if found:
        pytest.skip("this machine has a camera")
    assert not window.cal.capture_page.live_button.isEnabled()
    assert "no camera" in window.cal.capture_page.devices.currentText()


def test_printable_board_export(qtbot, window, tmp_path):
    page = window.cal.board_page
    page.square.setValue(30.0)
    page.paper.setCurrentText("A4")  # 9x6 of 30 mm with its margin is too big for A4
    assert not page.export_to(str(tmp_path / "a4.pdf"), "pdf")
    assert "largest square" in window.errors[-1][1] and not (tmp_path / "a4.pdf").exists()
    page.paper.setCurrentText("A3")
    assert page.export_to(str(tmp_path / "board.pdf"), "pdf")
    assert (tmp_path / "board.pdf").read_bytes()[:4] == b"%PDF"
    assert page.export_to(str(tmp_path / "board.png"), "png")


def _board_video(path: Path, poses: int = 3, frames_each: int = 25) -> None:
    import cv2

    from courtside.core.geometry.rotations import rotation_from_rvec
    from courtside.core.synth import render_checkerboard

    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30, (640, 480))
    for k in range(poses):
        R = rotation_from_rvec([0.35 * (k - 1), 0.3 * (-1) ** k, 0.05 * k])
        t = np.array([-0.12 + 0.03 * k, -0.08, 0.6])
        img = render_checkerboard(LEFT, BOARD, R, t, rng=k, supersample=2).image
        for _ in range(frames_each):  # the board held still for almost a second
            vw.write(cv2.cvtColor(img, cv2.COLOR_GRAY2BGR))
    vw.release()


def test_live_preview_captures_steady_new_poses_from_a_video(qtbot, window, tmp_path):
    from courtside.core.capture.sources import VideoFileSource

    video = tmp_path / "board.avi"
    _board_video(video)
    page = window.cal.capture_page
    window.cal.go(1)
    live = page.start_live(VideoFileSource(str(video)))
    # waits, not speed claims: a loaded machine may take a while to get through the video
    qtbot.waitUntil(lambda: live.detections_done > 30, timeout=120_000)
    shoot(window, "2-capture-live")
    qtbot.waitUntil(lambda: page.live is None, timeout=120_000)  # the video ends by itself
    cam = window.cal.model.camera("left")
    assert 2 <= len(cam) <= 3  # one capture per steady pose, none twice
    assert live.detections_done > 0 and live.frames_shown >= 60
    wait_idle(qtbot, window)  # captured views are detected again with the full detector
    assert all(d is not None and d.found and d.detector != "fast" for d in cam.detections)


def test_a_video_that_cannot_be_read_is_refused(qtbot, window, tmp_path):
    bad = tmp_path / "broken.avi"
    bad.write_bytes(b"RIFF not really a video")
    assert window.cal.capture_page.add_video_frames(str(bad), 5) == 0
    assert window.errors and "video" in window.errors[-1][1].lower()


@pytest.fixture(scope="module")
def left_views(pair_folder):
    """The left camera's rendered views of the stereo capture, each with its detection."""
    from courtside.core.board.detection import detect_corners
    from courtside.core.files.images import read_gray

    out = []
    for path in sorted(pair_folder.glob("left*.png")):
        image = read_gray(path)
        out.append((image, detect_corners(image, BOARD, name=path.name)))
    assert len(out) == 10 and all(d.found for _, d in out)
    return out


def guidance_as_before(board, size, found):
    """What the capture page computed on the GUI thread before the guidance moved to the
    worker: a quick default calibration, then core's ranking of the next views."""
    from courtside.core.calibration.pipeline import calibrate
    from courtside.core.capture.guidance import suggest_next_view

    res = calibrate(found, board, size, method="default")
    return suggest_next_view(board, size, camera=res.camera, corners=list(res.corners),
                             R_cam_board=list(res.R_cam_board),
                             t_cam_board=list(res.t_cam_board),
                             sigma_px=float(np.std(np.concatenate(res.residuals))))


def test_the_guidance_after_a_capture_runs_on_the_worker(qtbot, window, left_views):
    page = window.cal.capture_page
    window.cal.model.set_board(BOARD)
    cam = window.cal.model.camera("left")
    for image, det in left_views[:-1]:
        cam.detections[cam.add(det.image, image)] = det
    window.cal.model.viewsChanged.emit()
    with qtbot.waitSignal(page.guidance_runner.ready, timeout=60_000):
        page.update_guidance()
    runs = page.guidance_runner.runs
    ticks: list[float] = []
    timer = QTimer()
    timer.timeout.connect(lambda: ticks.append(time.perf_counter()))
    timer.start(10)
    image, det = left_views[-1]
    t0 = time.perf_counter()
    with qtbot.waitSignal(page.guidance_runner.ready, timeout=60_000):
        page._captured(image, det.corners)     # as the live preview's auto-capture does
        returned = time.perf_counter() - t0
        assert page.guidance_runner.running     # the recalibration runs on the worker ...
    took = time.perf_counter() - t0
    timer.stop()
    during = [t for t in ticks if t0 <= t <= t0 + took]
    # (a fast recalibration takes tens of ms: the capture's own work then counts for more
    # than a quarter of it, and the worker still running above is what shows it was apart)
    assert returned < max(0.25 * took, 0.05), \
        f"the capture waited {returned:.2f} s of {took:.2f} s"
    # ... while the event loop keeps turning (a 10 ms timer: most of its ticks arrive)
    assert len(during) >= max(2, 0.3 * took / 0.010)
    assert np.diff([t0, *during]).max() < max(1.0, 0.3 * took)
    assert page.guidance_runner.runs == runs + 1
    # the advice is what the GUI thread computed before
    found = [d for d in cam.detections if d is not None and d.found]
    assert len(found) == 10
    want = guidance_as_before(BOARD, cam.size, found)
    assert page.guidance.advice == want.advice
    assert np.allclose(page.guidance.best.outline, want.best.outline)
    assert page.panel.advice.text() == want.advice
    assert "Tilts" in page.panel.tilts.text() and "known once" not in page.panel.tilts.text()


def test_captures_during_a_recalibration_are_coalesced_into_one_more(qtbot, window,
                                                                    left_views):
    page = window.cal.capture_page
    window.cal.model.set_board(BOARD)
    cam = window.cal.model.camera("left")
    for image, det in left_views[:5]:
        cam.detections[cam.add(det.image, image)] = det
    qtbot.waitUntil(lambda: not page.guidance_runner.running, timeout=60_000)
    runs = page.guidance_runner.runs
    shown = []
    page.guidance_runner.ready.connect(shown.append)
    for image, det in left_views[5:9]:        # four captures in quick succession
        page._captured(image, det.corners)
    qtbot.waitUntil(lambda: not page.guidance_runner.running and bool(shown), timeout=60_000)
    assert page.guidance_runner.runs == runs + 2     # the first, then one with the latest
    assert len(shown) == 1
    found = [d for d in cam.detections if d is not None and d.found]
    assert len(found) == 9
    assert page.guidance.advice == guidance_as_before(BOARD, cam.size, found).advice


BOWED_CAMERA = CameraModel(700.0, 699.0, 322.4, 238.1, 0.0, [-0.1, 0.04, 0, 0, 0], (640, 480))
BOWED_BOARD = BoardSpec(9, 6, 0.03)


@pytest.fixture(scope="module")
def bowed_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("bowed")
    rng = np.random.default_rng(21)
    shape = BentBoard(BOWED_BOARD, (1.6e-3, 0.6e-3), (0.3, 0.0))
    for k, (R, t) in enumerate(random_board_poses(BOWED_CAMERA, BOWED_BOARD, 12, rng)):
        view = render_checkerboard(BOWED_CAMERA, BOWED_BOARD, R, t, rng=rng, shape=shape)
        cv2.imwrite(str(folder / f"view{k + 1:02d}.png"), view.image)
    return folder


def test_the_model_check_tells_a_bowed_board_fitted_flat(qtbot, window, bowed_folder):
    cal = window.cal
    cal.model.set_board(BOWED_BOARD)
    assert cal.capture_page.add_folder_path(str(bowed_folder)) == 12
    qtbot.waitUntil(lambda: not window.busy, timeout=120_000)
    cal.calibrate_page.start()
    qtbot.waitUntil(lambda: not window.busy, timeout=300_000)
    assert window.errors == []
    res = cal.model.outcome.results[cal.model.cameras[0].name]
    assert res["default"].model_check.likely == "board"
    assert res["refined"].model_check.likely is None
    assert np.allclose(res["refined"].warp.warp_m, (1.6e-3, 0.6e-3), atol=0.1e-3)
    cal.go(4)
    page = cal.results_page
    page.tabs.setCurrentIndex(page.tabs.count() - 1)
    qtbot.wait(100)
    assert "not flat" in page.field_default.verdict.text()
    assert "the model fits" in page.field_refined.verdict.text()
    shown = page.field_default._heights.image
    assert shown is not None and np.nanmax(np.abs(shown)) > 100    # a dome of over 0.1 mm
    shoot(window, "5-results-model-check")
