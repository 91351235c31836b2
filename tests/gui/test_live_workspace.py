"""The Live workspace as an official uses it: start a session on two sources, see both
cameras and each call as it comes, stop, and challenge a call, which opens the Review
workspace at that bounce on the recording, with the same call."""

from __future__ import annotations

import time
from pathlib import Path

import cv2
import numpy as np
import pytest
from PySide6.QtCore import QSettings

from courtside.app.live.runner import LiveSettings
from courtside.app.live.workspace import LiveWorkspace, parse_offset_text
from courtside.app.main_window import MainWindow
from courtside.app.review.workspace import ReviewWorkspace
from courtside.core.errors import CourtsideError
from courtside.core.io import save_rig
from courtside.core.synth.rally import RallyRenderer, courtside_rig
from courtside.core.tracking.physics import simulate_shot
from tests.gui import helpers

SHOTS = Path(__file__).resolve().parents[2] / "bench-out" / "screenshots" / "live"
RIG = courtside_rig()


@pytest.fixture(scope="module")
def footage(tmp_path_factory):
    """A rendered rally around its bounce as two folders of frames, and the rig."""
    root = tmp_path_factory.mktemp("live-gui")
    shot = simulate_shot(np.array([10.0, 1.0, 1.0]), np.array([-30.0, -0.8, 3.2]),
                         np.array([0.0, -150.0, 0.0]), 0.9, n_bounces_max=1)
    for side in ("left", "right"):
        (root / side).mkdir()
    for f, t in RallyRenderer(RIG, shot, fps=340, seed=1).frames():
        if 100 <= t.frame < 280:
            for side in ("left", "right"):
                cv2.imwrite(str(root / side / f"{t.frame:05d}.png"), f[side],
                            [cv2.IMWRITE_PNG_COMPRESSION, 1])
    save_rig(root / "rig.json", RIG)
    return root


@pytest.fixture
def window(qtbot, tmp_path):
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    w = MainWindow(settings)
    errors: list[tuple[str, str]] = []
    w.show_error = lambda title, msg: errors.append((title, msg))
    w.errors = errors
    w.review = ReviewWorkspace(w)
    w.add_workspace("Review", w.review)
    w.live = LiveWorkspace(w)
    w.add_workspace("Live", w.live)
    w.sidebar.setCurrentRow(w.stack.indexOf(w.live))
    qtbot.addWidget(w)
    w.resize(1480, 900)
    w.show()
    yield w
    w.live.shutdown()
    w.review.model.close()


def settings_for(root: Path, tmp_path: Path, **kw) -> LiveSettings:
    base = dict(rig=str(root / "rig.json"), left=str(root / "left"),
                right=str(root / "right"), fps=340.0, offset=0.0, pace="asap",
                record=str(tmp_path / "rec"), calls=str(tmp_path / "calls.jsonl"))
    base.update(kw)
    return LiveSettings(**base)


def test_a_session_is_watched_called_and_challenged(qtbot, window, footage, tmp_path):
    live = window.live
    live.start(settings_for(footage, tmp_path))
    assert live.running and not live.start_button.isEnabled()
    qtbot.waitUntil(lambda: bool(live.calls), timeout=120_000)
    qtbot.waitUntil(lambda: live.views[0].image() is not None, timeout=20_000)
    helpers.shoot(window, SHOTS, "live-during-rally")
    qtbot.waitUntil(lambda: not live.running and live.summary is not None, timeout=120_000)
    assert not window.errors, window.errors
    # the strip holds one row per bounce, its last word; the banner the last call
    finals = [c for c in live.summary.calls if c.kind != "provisional"]
    assert len(finals) == 1 and finals[0].call is not None
    rows = live.recent.calls
    assert len(rows) == 1 and rows[0].status in ("final", "corrected")
    assert rows[0].call == finals[0].call.call
    assert live.banner.verdict.text() == finals[0].call.call
    assert finals[0].call.line.replace("_", " ") in live.banner.detail.text()
    assert live.health.labels["dropped"].text() == "0 / 0"
    assert live.health.labels["recording"].text().startswith("100%")
    assert (tmp_path / "rec" / "left" / "segment_000000.mkv").exists()
    assert (tmp_path / "calls.jsonl").read_text().count("\n") >= 1
    helpers.shoot(window, SHOTS, "live-after-rally")
    # Challenge: the Review workspace opens at the bounce, on the recorded frames
    button = live.recent.cellWidget(0, live.recent.columnCount() - 1)
    assert button.isEnabled()
    button.click()
    review = window.review
    qtbot.waitUntil(lambda: review.model.inputs is not None, timeout=180_000)
    qtbot.waitUntil(lambda: not window.busy, timeout=180_000)
    assert window.stack.currentWidget() is review
    assert "challenges" in str(review.model.inputs.left.path)
    (b,) = review.model.inputs.track.bounces
    assert (b.call.call, b.call.line) == (finals[0].call.call, finals[0].call.line)
    assert abs(b.call.margin_m - finals[0].call.margin_m) < 2e-3
    assert review.model.bounce_index == 0
    assert abs(review.model.frame - review.model.bounce_frames[0]) == 0
    time.sleep(0.5)
    qtbot.wait(300)
    helpers.shoot(window, SHOTS, "live-challenge-review")


def test_without_a_recording_challenge_is_disabled_and_says_why(qtbot, window, footage,
                                                                 tmp_path):
    live = window.live
    live.start(settings_for(footage, tmp_path, record=None, calls=None))
    qtbot.waitUntil(lambda: not live.running and live.summary is not None, timeout=120_000)
    button = live.recent.cellWidget(0, live.recent.columnCount() - 1)
    assert not button.isEnabled() and "record" in button.toolTip()
    assert live.health.labels["recording"].text() == "off"


def test_stop_finishes_the_session_without_freezing(qtbot, window, footage, tmp_path):
    live = window.live
    live.start(settings_for(footage, tmp_path, pace="realtime", record=None, calls=None))
    t0 = time.monotonic()
    live.stop()
    assert time.monotonic() - t0 < 0.5          # the window does not wait for it
    qtbot.waitUntil(lambda: not live.running, timeout=60_000)
    assert live.start_button.isEnabled() and not live.stop_button.isEnabled()
    assert not window.errors, window.errors


def test_bad_input_is_said_in_the_workspace(qtbot, window, footage, tmp_path):
    live = window.live
    live.start(settings_for(footage, tmp_path, rig=str(tmp_path / "missing.json")))
    assert not live.running and "cannot start" in live.message.text()
    live.start(settings_for(footage, tmp_path, left=str(tmp_path / "nothing")))
    qtbot.waitUntil(lambda: not live.running, timeout=60_000)
    assert window.errors and "left source" in window.errors[-1][1]
    with pytest.raises(CourtsideError, match="auto"):
        parse_offset_text("soon")
    assert parse_offset_text(" Auto ") is None and parse_offset_text("1.5") == 1.5
