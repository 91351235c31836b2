"""The Review workspace, as an official uses it: open a rally, step, click for an epipolar
line, read the bounce. Every number shown must be core's."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import QPoint, QRect, QSettings, Qt
from PySide6.QtGui import QImage

from courtside.app.main_window import SMALLEST_SCREEN, MainWindow
from courtside.app.review.view_arrangement import stack_views
from courtside.app.review.workspace import ReviewWorkspace
from courtside.core.geometry.rig import Rig
from courtside.core.io import save_rig
from courtside.core.io.track_file import save_track
from courtside.core.synth.rally import RallyRenderer, courtside_rig
from courtside.core.tracking.frames import FrameStream
from courtside.core.tracking.physics import simulate_shot
from courtside.core.tracking.pipeline import track_frames
from tests.gui import helpers

SHOTS = Path(__file__).resolve().parents[2] / "bench-out" / "screenshots" / "review"
RIG = courtside_rig()


def shoot(widget, name: str) -> QImage:
    return helpers.shoot(widget, SHOTS, name)


@pytest.fixture(scope="module")
def rally(tmp_path_factory):
    """A short rendered rally around one bounce: frame folders, rig and track files."""
    root = tmp_path_factory.mktemp("rally")
    shot = simulate_shot(np.array([-4.0, 1.0, 0.9]), np.array([-22.0, 0.6, -2.0]),
                         np.array([0.0, -120.0, 0.0]), 0.42, n_bounces_max=1)
    RallyRenderer(RIG, shot, fps=340, seed=7).write(root)
    save_rig(root / "rig.json", RIG)
    track = track_frames(RIG, iter(FrameStream(root / "left")),
                         iter(FrameStream(root / "right")), 340.0)
    assert track.bounces, "the test rally must hold a bounce"
    save_track(root / "track.json", track)
    return root, track


@pytest.fixture
def window(qtbot, tmp_path):
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    w = MainWindow(settings)
    errors: list[tuple[str, str]] = []
    w.show_error = lambda title, msg: errors.append((title, msg))
    w.errors = errors
    ws = ReviewWorkspace(w)
    w.add_workspace("Review", ws)
    w.ws = ws
    qtbot.addWidget(w)
    w.resize(1600, 900)
    w.show()
    yield w
    ws.model.close()


def open_rally(qtbot, window, root, track="track.json", rig="rig.json", fps=None):
    window.ws.open(str(root / rig), str(root / "left"), str(root / "right"),
                   str(root / track) if track else None, fps=fps)
    qtbot.waitUntil(lambda: not window.busy, timeout=120_000)


def test_the_bounce_list_matches_the_track_file(qtbot, window, rally):
    root, _ = rally
    open_rally(qtbot, window, root)
    doc = json.loads((root / "track.json").read_text())
    table = window.ws.bounces.list
    assert table.rowCount() == len(doc["bounces"]) >= 1
    for r, b in enumerate(doc["bounces"]):
        assert table.item(r, 1).text() == b["call"]
        assert table.item(r, 3).text() == f"{1000 * b['margin_m']:+.1f}"
        assert table.item(r, 0).text() == f"{b['t']:.4f}"
    # the session opens on the first bounce, its close-up shown
    s = window.ws.model
    assert s.bounce_index == 0 and s.frame == s.bounce_frames[0]
    assert not window.errors


def test_a_click_draws_the_epipolar_line_core_computes(qtbot, window, rally):
    root, _ = rally
    open_rally(qtbot, window, root)
    player = window.ws.player
    X = np.array([[-6.0, 2.0, 0.8]])
    uv = [cam.camera.project(X, cam.R_cam_world, cam.t_cam_world)[0] for cam in RIG.cameras]
    left = player.views[0]
    left.fit()
    pos = left.mapFromScene(float(uv[0][0]), float(uv[0][1]))
    qtbot.mouseClick(left.viewport(), Qt.MouseButton.LeftButton, pos=QPoint(pos.x(), pos.y()))
    items = player.views[1].layer_items("epipolar")
    assert items, "no epipolar line drawn in the right view"
    path = items[0].path()
    pts = np.array([[path.elementAt(i).x, path.elementAt(i).y]
                    for i in range(path.elementCount())])
    # the click lands on a whole screen pixel: take the clicked scene point, as core would
    clicked = left.mapToScene(pos)
    from courtside.core.review.overlays import epipolar_curve

    want = epipolar_curve(RIG, 0, np.array([clicked.x(), clicked.y()]))
    d = np.min(np.linalg.norm(pts[:, None, :] - want[None, ::7, :], axis=2), axis=0)
    assert np.max(d) < 0.5
    # exactly at the projection of X, the line passes through X's pixel in the other view
    left.pointClicked.emit(float(uv[0][0]), float(uv[0][1]))
    segments = player.views[1].layer_items("epipolar")[0].segments()
    seg_a, seg_b = segments[:, :2], segments[:, 2:]
    t = np.clip(np.einsum("ij,ij->i", uv[1] - seg_a, seg_b - seg_a)
                / np.maximum(np.einsum("ij,ij->i", seg_b - seg_a, seg_b - seg_a), 1e-12), 0, 1)
    miss = np.min(np.linalg.norm(seg_a + t[:, None] * (seg_b - seg_a) - uv[1], axis=1))
    assert miss < 0.5
    assert "epipolar line" in player.readout.text()
    shoot(window, "epipolar_tool")


def test_every_panel_renders(qtbot, window, rally):
    root, _ = rally
    open_rally(qtbot, window, root)
    ws = window.ws
    s = ws.model
    assert s.candidates is not None and any(s.candidates.left.values())
    s.set_frame(s.bounce_frames[0] - 2)
    shoot(ws.player, "player")
    shoot(ws.bounces, "bounce_review")
    ws.tabs.setCurrentIndex(1)
    for preset in ("broadcast", "top", "side", "line"):
        ws.preset.setCurrentText(preset)
        shoot(ws.scene3d, f"scene3d_{preset}")
    ws.player.rectified.setChecked(True)
    shoot(ws.player, "rectified")
    ws.player.rectified.setChecked(False)
    out = ws.export_png(str(SHOTS / "review_export.png"))
    assert out is not None and QImage(str(out)).width() > 300


def test_stepping_and_bounce_jumps(qtbot, window, rally):
    root, _track = rally
    open_rally(qtbot, window, root)
    s = window.ws.model
    b = s.bounce_frames[0]
    s.step(-5)
    assert s.frame == b - 5
    s.jump_bounce(1)
    assert s.frame == b
    qtbot.keyClick(window.ws.player, Qt.Key.Key_Right)
    assert s.frame == b + 1
    window.ws.player.speed.setCurrentIndex(2)   # 1/16x
    window.ws.player.toggle_play()
    qtbot.wait(400)
    window.ws.player.toggle_play()
    assert s.frame > b + 1


def test_tracking_runs_here_without_a_track_file(qtbot, window, rally):
    root, track = rally
    open_rally(qtbot, window, root, track=None)
    # image folders carry no frame rate: tracking here needs it
    assert window.errors and "frame rate" in window.ws.message.text()
    window.errors.clear()
    open_rally(qtbot, window, root, track=None, fps=340.0)
    s = window.ws.model
    assert not window.errors
    assert len(s.inputs.track.points) == len(track.points)
    assert len(s.inputs.track.bounces) == len(track.bounces)
    assert np.allclose(s.inputs.track.bounces[0].xy, track.bounces[0].xy, atol=1e-9)


@pytest.mark.parametrize("case", ["fps", "rig", "corrupt", "missing", "no_bounce"])
def test_bad_input_gets_a_message_not_a_crash(qtbot, window, rally, case, tmp_path):
    root, _track = rally
    rig, left, right, tr = root / "rig.json", root / "left", root / "right", root / "track.json"
    if case == "fps":
        doc = json.loads(tr.read_text())
        doc["fps"] = 120
        for p in doc["points"]:
            p["frame"] += 100000
        tr = tmp_path / "t.json"
        tr.write_text(json.dumps(doc))
    elif case == "rig":
        rig = tmp_path / "rig.json"
        save_rig(rig, Rig(RIG.cameras, "left"))
    elif case == "corrupt":
        left = tmp_path / "left.mp4"
        left.write_bytes(b"\x00\x00\x00\x18ftypmp42 not really a video")
    elif case == "missing":
        right = tmp_path / "nowhere"
    else:
        doc = json.loads(tr.read_text())
        doc["bounces"] = []
        tr = tmp_path / "t.json"
        tr.write_text(json.dumps(doc))
    window.ws.open(str(rig), str(left), str(right), str(tr))
    qtbot.waitUntil(lambda: not window.busy, timeout=120_000)
    text = window.ws.message.text()
    if case == "no_bounce":
        assert "no bounce" in text.lower() and not window.errors
        assert window.ws.bounces.list.rowCount() == 0
    else:
        assert window.errors and text.startswith("could not open the review")
        assert window.ws.model.inputs is None


def test_the_demo_opens_a_close_call(qtbot, window):
    """The demo rally: a bounce a few mm from a line, shown as an official sees it."""
    ws = window.ws
    ws.open_demo()
    qtbot.waitUntil(lambda: ws.model.inputs is not None and not window.busy,
                    timeout=180_000)
    s = ws.model
    c = s.closeups[0]
    assert abs(c.margin_mm) < 10.0 and c.line.endswith("baseline")
    from courtside.core.demo.review import review_demo

    truth = json.loads(review_demo().truth_path.read_text())["bounce"]
    assert np.linalg.norm(np.asarray(c.xy) - np.asarray(truth["xy"])) < 0.005
    s.set_frame(s.bounce_frames[0])
    shoot(window, "demo_window")
    shoot(ws.bounces.closeup, "demo_closeup")
    shoot(ws.player, "demo_player")
    ws.tabs.setCurrentIndex(1)
    ws.preset.setCurrentText("line")
    shoot(ws.scene3d, "demo_scene3d_line")


def test_a_gap_is_never_shown_as_a_clean_track(qtbot, window, rally, tmp_path):
    root, _ = rally
    doc = json.loads((root / "track.json").read_text())
    frames = [p["frame"] for p in doc["points"]]
    lo, hi = frames[20], frames[30]
    doc["points"] = [p for p in doc["points"] if not lo <= p["frame"] <= hi]
    doc["gaps"] = [{"first_frame": lo, "last_frame": hi,
                    "reason": "the ball was seen by the left camera only"}]
    (tmp_path / "t.json").write_text(json.dumps(doc))
    window.ws.open(str(root / "rig.json"), str(root / "left"), str(root / "right"),
                   str(tmp_path / "t.json"))
    qtbot.waitUntil(lambda: not window.busy, timeout=120_000)
    s, player = window.ws.model, window.ws.player
    s.set_frame(lo + 3)
    assert player.banner.isVisible() and "left camera only" in player.banner.text()
    assert player.views[0].layer_items("ball") == []     # no chosen ball drawn in the gap
    s.set_frame(frames[5])
    assert not player.banner.isVisible()
    shoot(player, "gap_banner")


def test_replay_clip_and_3d_scene_exports(qtbot, window, rally, tmp_path):
    import cv2
    import open3d as o3d

    root, _ = rally
    open_rally(qtbot, window, root)
    ws = window.ws
    ws.export_clip(str(tmp_path / "replay.mp4"))
    qtbot.waitUntil(lambda: not window.busy, timeout=120_000)
    cap = cv2.VideoCapture(str(tmp_path / "replay.mp4"))
    assert cap.isOpened() and int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) > 20
    cap.release()
    for name in ("scene.ply", "scene.gltf"):
        ws.export_scene(str(tmp_path / name))
        qtbot.waitUntil(lambda: not window.busy, timeout=60_000)
        mesh = o3d.io.read_triangle_mesh(str(tmp_path / name))
        assert len(mesh.vertices) > 100
    assert not window.errors


TASK_BAR_PX = 48     # what a desktop's panel takes from the smallest supported screen


def frame_margins(window):
    return window.frameGeometry().size() - window.geometry().size()


def test_a_review_fits_a_1600x1000_screen_and_the_smallest_supported(qtbot, window, rally):
    root, _ = rally
    open_rally(qtbot, window, root)
    ws = window.ws
    qtbot.wait(50)
    need = window.minimumSizeHint() + frame_margins(window)
    assert need.width() <= 1600 and need.height() <= 1000, need
    assert need.width() <= SMALLEST_SCREEN.width(), need
    assert need.height() <= SMALLEST_SCREEN.height() - TASK_BAR_PX, need
    window.resize(2400, 1500)                 # as a bigger monitor left it
    screen = QRect(0, 0, 1600, 1000)
    window.fit_to_screen(screen)
    qtbot.wait(50)
    assert screen.contains(window.frameGeometry()), window.frameGeometry()
    for size in (window.size(), window.minimumSizeHint()):   # roomy, and at its smallest
        window.resize(size)
        qtbot.wait(50)
        table = ws.bounces.list
        assert table.horizontalScrollBar().maximum() == 0, "the bounce table is cut off"
        raw = ws.bounces.raw
        panel = ws.bounces.rect()
        assert raw.cells and raw.height() > 0
        for cell in raw.cells:                 # every raw frame whole, inside the panel
            box = QRect(cell.mapTo(ws.bounces, cell.square().topLeft()), cell.square().size())
            assert box.width() >= 56 and panel.contains(box), box
    shoot(window, "window_at_its_minimum_size")


def shown_px(view) -> float:
    """Screen pixels of a view that show the image."""
    rect = view.mapFromScene(view.image_rect()).boundingRect()
    return float(rect.intersected(view.viewport().rect()).size().width()
                 * rect.intersected(view.viewport().rect()).size().height())


def test_16_9_views_stack_when_side_by_side_would_leave_each_pane_mostly_black(qtbot, window,
                                                                               rally):
    from PySide6.QtWidgets import QBoxLayout

    root, _ = rally
    open_rally(qtbot, window, root)
    player = window.ws.player
    assert player.footage_size() == (1280, 720)
    window.resize(1600, 1000)
    qtbot.wait(100)
    pane = player.pair.size()
    assert pane.width() / pane.height() < 1280 / 720      # the pane is narrower than 16:9
    assert player.stacked
    stacked = [shown_px(v) / (v.viewport().width() * v.viewport().height())
               for v in player.views]
    stacked_px = sum(shown_px(v) for v in player.views)
    shoot(player, "player_16x9_stacked")
    player.pair_layout.setDirection(QBoxLayout.Direction.LeftToRight)   # as it was before
    qtbot.wait(100)
    side = [shown_px(v) / (v.viewport().width() * v.viewport().height()) for v in player.views]
    side_px = sum(shown_px(v) for v in player.views)
    shoot(player, "player_16x9_side_by_side_before")
    assert max(side) < 0.5 < min(stacked)       # side by side, most of each view is black
    assert stacked_px > 1.3 * side_px
    player.arrange_views()
    assert player.stacked
    # a wide, low pane: side by side shows more, so the views go back beside each other
    window.ws.tabs.hide()
    window.resize(1600, window.minimumSizeHint().height())
    qtbot.wait(100)
    pane = player.pair.size()
    assert pane.width() / pane.height() > 1280 / 720
    assert not player.stacked
    shoot(player, "player_16x9_wide_pane")


def test_the_arrangement_follows_the_panes_aspect_against_the_footages():
    hd, vga = (1280, 720), (640, 480)
    assert stack_views((900, 600), hd, stacked=False)           # 1.5 < 16:9: stack
    assert not stack_views((1600, 500), hd, stacked=True)       # 3.2 > 16:9: side by side
    assert not stack_views((900, 600), vga, stacked=True)       # 1.5 > 4:3: side by side
    for stacked in (True, False):                               # at the crossover, and
        assert stack_views((1280, 720), hd, stacked=stacked) is stacked   # near it, the
        assert stack_views((1250, 720), hd, stacked=stacked) is stacked   # layout stays
        assert stack_views((1310, 720), hd, stacked=stacked) is stacked
    # titles above the views take height from both arrangements, more when stacked
    assert not stack_views((1200, 720), hd, stacked=False, title_px=40)
