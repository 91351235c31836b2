"""Sessions in the application: save and reopen every workspace without recomputing, moved
media, newer files refused, autosave and recovery after ``kill -9``."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from courtside.core.synth import render_stereo_capture, write_stereo_capture
from tests.test_stereo import BOARD, LEFT, R_RL, RIGHT, T_RL

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def env(tmp_path, monkeypatch):
    monkeypatch.setenv("COURTSIDE_DATA_DIR", str(tmp_path / "data"))
    monkeypatch.setenv("COURTSIDE_AUTOSAVE_S", "0.3")
    return tmp_path


def make_window(qtbot, located=None):
    from courtside.app.main import build_window

    w = build_window(demo=False)
    w.errors = []
    w.show_error = lambda title, msg: w.errors.append((title, msg))
    w.ask_recover = lambda rec: True
    w.located = []
    w.locate_media = lambda p: (w.located.append(p), located)[1]
    qtbot.addWidget(w)
    w.resize(1400, 900)
    w.show()
    return w


def idle(qtbot, w, timeout=180_000):
    qtbot.wait(50)
    qtbot.waitUntil(lambda: not w.busy, timeout=timeout)


@pytest.fixture(scope="module")
def pairs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("media") / "pairs"
    write_stereo_capture(render_stereo_capture(LEFT, RIGHT, R_RL, T_RL, BOARD, 9, seed=5),
                         folder)
    return folder


def calibrated(qtbot, w, folder):
    cal = w.calibration
    cal.capture_page.pair.setChecked(True)
    cal.model.set_board(BOARD)
    cal.capture_page.add_folder_path(str(folder))
    idle(qtbot, w)
    cal.calibrate_page.start()
    idle(qtbot, w)
    assert cal.model.outcome is not None


def test_a_saved_session_reopens_every_workspace_without_recomputing(qtbot, env, pairs,
                                                                     monkeypatch):
    from courtside.core.demo.review import review_demo

    w = make_window(qtbot)
    calibrated(qtbot, w, pairs)
    demo = review_demo()
    w.review.open(str(demo.rig_path), str(demo.left_dir), str(demo.right_dir),
                  str(demo.track_path))
    idle(qtbot, w)
    w.review.model.set_frame(w.review.model.frame - 4)
    panel = w.beacons.panel
    panel.nodes.setValue(120)
    panel.values.setText("20, 30")
    panel.trials.setValue(2)
    panel.executor.setCurrentText("serial")
    w.beacons.start_sweep()
    idle(qtbot, w)
    means = [r.error[0] for r in w.beacons.model.summary.rows]
    path = w.sessions.save_as(str(env / "work" / "session.json"))
    assert path is not None and path.is_file() and not w.errors, w.errors
    doc = json.loads(path.read_text())
    assert doc["format"] == "courtside.session/1" and doc["schema"] == 1
    assert not Path(doc["workspaces"]["calibration"]["cameras"][0]["paths"][0]).is_absolute()
    fx = w.calibration.model.outcome.results["left"]["refined"].camera.fx
    frame = w.review.model.frame

    import courtside.app.calibration.view_model as calsession

    monkeypatch.setattr(calsession, "run_calibration",
                        lambda *a, **k: pytest.fail("reopening recalibrated"))
    w2 = make_window(qtbot)
    assert w2.sessions.open(str(path))
    assert w2.calibration.model.outcome is not None      # at once: nothing recomputed
    assert w2.calibration.model.outcome.results["left"]["refined"].camera.fx == fx
    idle(qtbot, w2)
    assert w2.review.model.frame == frame
    assert len(w2.review.model.inputs.track.points) == len(
        w.review.model.inputs.track.points)
    assert w2.beacons.panel.nodes.value() == 120
    assert [r.error[0] for r in w2.beacons.model.summary.rows] == means
    qtbot.waitUntil(lambda: not w2.sessions.modified, timeout=10_000)
    assert not w2.errors


def test_moved_media_is_asked_for_and_the_rest_kept(qtbot, env, pairs):
    media = env / "moved-media"
    shutil.copytree(pairs, media / "pairs")
    w = make_window(qtbot)
    cal = w.calibration
    cal.capture_page.pair.setChecked(True)
    cal.model.set_board(BOARD)
    cal.capture_page.add_folder_path(str(media / "pairs"))
    idle(qtbot, w)
    w.beacons.panel.nodes.setValue(150)
    path = w.sessions.save_as(str(env / "s" / "session.json"))
    n_views = len(cal.model.cameras[0])
    shutil.move(media / "pairs", env / "elsewhere")
    w2 = make_window(qtbot, located=env / "elsewhere")
    w2.sessions.open(str(path))
    assert w2.located and len(w2.calibration.model.cameras[0]) == n_views
    w3 = make_window(qtbot, located=None)            # the user does not know: drop them
    w3.sessions.open(str(path))
    assert len(w3.calibration.model.cameras[0]) == 0
    assert w3.beacons.panel.nodes.value() == 150     # everything else kept
    assert "could not be found" in w3.statusBar().currentMessage()


def test_a_session_from_a_newer_courtside_is_refused(qtbot, env):
    p = env / "new.json"
    p.write_text(json.dumps({"format": "courtside.session/1", "schema": 99,
                             "workspaces": {}}))
    w = make_window(qtbot)
    assert not w.sessions.open(str(p))
    assert w.errors and "newer courtside" in w.errors[-1][1]


CHILD = textwrap.dedent("""
    import os, sys, time
    sys.path.insert(0, {root!r})
    os.environ["QT_QPA_PLATFORM"] = "offscreen"
    from courtside.app.main_window import application
    app = application()
    from courtside.app.main import build_window
    w = build_window(demo=False)
    w.ask_recover = lambda rec: False
    w.show()
    app.processEvents()
    w.beacons.panel.nodes.setValue({nodes})
    print("changed", flush=True)
    while True:
        app.processEvents()
        time.sleep(0.01)
""")


def test_work_is_recovered_after_kill_9(qtbot, env):
    """The app is killed (SIGKILL) after its autosave; the next start recovers the work.
    Repeated to count the losses (target 0)."""
    side = env / "data" / "autosave" / "untitled.autosave.json"
    runs, lost = int(os.environ.get("COURTSIDE_RECOVERY_RUNS", "3")), 0
    for k in range(runs):
        nodes = 200 + k
        side.unlink(missing_ok=True)
        proc = subprocess.Popen([sys.executable, "-c", CHILD.format(root=str(ROOT),
                                                                    nodes=nodes)],
                                env=dict(os.environ), stdout=subprocess.PIPE, text=True)
        try:
            assert proc.stdout.readline().strip() == "changed"
            deadline = time.monotonic() + 60
            while not side.exists() and time.monotonic() < deadline:
                time.sleep(0.05)
            time.sleep(0.5)
        finally:
            proc.send_signal(signal.SIGKILL)
            proc.wait(10)
        w = make_window(qtbot)
        qtbot.wait(100)     # build_window offers the recovery on the first event-loop turn
        lost += w.beacons.panel.nodes.value() != nodes
        w.sessions.timer.stop()
        w.close()
    assert lost == 0, f"{lost} of {runs} kill -9 runs lost the work"
