"""The main window: it opens within the screen and every workspace fits a 1600x1000 one;
it remembers its size and splitters per user; it wears the courtside icon and style
sheet; and one task runner owns every background thread and stops them at exit.

The screen-size tests run the application in a child process on an offscreen screen of
1600x1000 (Qt's offscreen platform reads its screens from a JSON file), with its data and
settings in a temporary folder: they never touch the user's own. Screenshots of each
workspace go to ``bench-out/screenshots/app/``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest
from PySide6.QtCore import QRect, QSettings, QSize
from PySide6.QtGui import QImage

from courtside.app.appearance import ICON_SIZES, app_icon, render_svg, resource_bytes
from courtside.app.main_window import SMALLEST_SCREEN, MainWindow
from courtside.app.task_runner import TaskRunner
from courtside.app.worker import Worker
from courtside.core.errors import CancelledError

ROOT = Path(__file__).resolve().parents[2]
SHOTS = ROOT / "bench-out" / "screenshots" / "app"
TASK_BAR_PX = 48


def run_on_screen(tmp_path: Path, script: str, *args: str, size=(1600, 1000),
                  timeout: int = 600) -> dict:
    """Run ``script`` in a child process whose only screen is ``size``; its data and
    settings live in ``tmp_path``. Returns the JSON report of its last line."""
    config = tmp_path / "screen.json"
    config.write_text(json.dumps({"screens": [{
        "name": "test", "x": 0, "y": 0, "width": size[0], "height": size[1],
        "logicalDpi": 96, "logicalBaseDpi": 96, "dpr": 1}]}))
    env = {**os.environ, "QT_QPA_PLATFORM": f"offscreen:configfile={config}",
           "COURTSIDE_DATA_DIR": str(tmp_path / "data"),
           "XDG_CONFIG_HOME": str(tmp_path / "xdg-config"),
           "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    run = subprocess.run([sys.executable, "-c", script, *args], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=timeout)
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads(run.stdout.strip().splitlines()[-1])


PRELUDE = textwrap.dedent("""
    import json, sys, time
    from courtside.app.main_window import application
    app = application()
    from courtside.app.main import build_window

    def spin(ready, timeout=300.0):
        t0 = time.monotonic()
        while not ready() and time.monotonic() - t0 < timeout:
            app.processEvents()
            time.sleep(0.005)
        for _ in range(20):
            app.processEvents()
            time.sleep(0.005)
        return ready()

    def rect(r):
        return [r.x(), r.y(), r.width(), r.height()]

    def outer_minimum(w):
        m = w.minimumSizeHint() + (w.frameGeometry().size() - w.geometry().size())
        return [m.width(), m.height()]
""")

EVERY_WORKSPACE = PRELUDE + textwrap.dedent("""
    from courtside.app.appearance import style_sheet
    shots = sys.argv[1]
    w = build_window()          # as `courtside gui` opens: the demo capture and rally
    w.ask_recover = lambda rec: False
    w.show()
    cal, review, live, beacons = w.calibration, w.review, w.live, w.beacons
    index = w.stack.indexOf
    states = (
        ("calibration", index(cal), lambda: len(cal.model.cameras[0]) > 0 and not w.busy
         and not cal.capture_page.guidance_runner.running),
        ("review", index(review), lambda: review.model.inputs is not None and not w.busy),
        ("live", index(live), lambda: not w.busy),
        ("beacons", index(beacons), lambda: beacons.model.bundle is not None and not w.busy))
    spin(lambda: False, 0.2)
    screen = w.screen().availableGeometry()
    report = {"screen": rect(screen), "opened": rect(w.frameGeometry()),
              "style_sheet": app.styleSheet() == style_sheet(),
              "app_icon": not app.windowIcon().isNull(),
              "window_icon": not w.windowIcon().isNull(),
              "desktop_file": app.desktopFileName(), "workspaces": {}}
    w.resize(screen.size() - (w.frameGeometry().size() - w.geometry().size()))
    w.move(screen.topLeft())                    # the whole screen, for the screenshots
    for name, row, ready in states:
        w.sidebar.setCurrentRow(row)
        ok = spin(ready)
        w.grab().save(f"{shots}/{name}.png")
        report["workspaces"][name] = {"ready": ok, "frame": rect(w.frameGeometry()),
                                      "minimum": outer_minimum(w)}
    w.close()
    print(json.dumps(report))
""")


def distinct_colours(path: Path) -> int:
    img = QImage(str(path))
    return len({img.pixel(x, y) for x in range(0, img.width(), 9)
                for y in range(0, img.height(), 9)})


@pytest.mark.slow
def test_every_workspace_opens_within_a_1600x1000_screen(tmp_path):
    """The window as `courtside gui` opens it: within the screen's available geometry;
    then, filling the screen, with the demo loaded in each workspace, still within it
    (none grows the window), and no workspace asks for more room than the smallest
    screen supported has."""
    SHOTS.mkdir(parents=True, exist_ok=True)
    report = run_on_screen(tmp_path, EVERY_WORKSPACE, str(SHOTS))
    screen = QRect(*report["screen"])
    assert screen == QRect(0, 0, 1600, 1000)
    assert screen.contains(QRect(*report["opened"])), report["opened"]
    for name, ws in report["workspaces"].items():
        assert ws["ready"], f"the {name} workspace did not finish loading the demo"
        assert screen.contains(QRect(*ws["frame"])), (name, ws["frame"])
        width, height = ws["minimum"]
        assert width <= SMALLEST_SCREEN.width(), (name, ws["minimum"])
        assert height <= SMALLEST_SCREEN.height() - TASK_BAR_PX, (name, ws["minimum"])
        assert distinct_colours(SHOTS / f"{name}.png") > 50, f"{name}.png is blank"
    assert report["style_sheet"] and report["app_icon"] and report["window_icon"]
    assert report["desktop_file"] == "courtside"
    assert not (tmp_path / "xdg-config" / "courtside").exists()   # user settings untouched


REMEMBER = PRELUDE + textwrap.dedent("""
    phase = sys.argv[1]
    w = build_window(demo=False)
    w.show()
    spin(lambda: False, 0.2)
    sizes = {}
    if phase == "first":
        w.resize(1500, 880)
        w.move(30, 40)
        for ws, want in ((w.review, [820, 600]), (w.beacons, [600, 760])):
            w.sidebar.setCurrentRow(w.stack.indexOf(ws))
            spin(lambda: not w.busy, 30)
            ws.splitter.setSizes(want)
            spin(lambda: False, 0.1)
    for ws in (w.review, w.beacons):
        w.sidebar.setCurrentRow(w.stack.indexOf(ws))
        spin(lambda: not w.busy, 30)
        sizes[ws.splitter.objectName()] = ws.splitter.sizes()
    report = {"size": [w.width(), w.height()], "frame": rect(w.frameGeometry()),
              "splitters": sizes, "settings": w.settings.fileName()}
    w.close()
    print(json.dumps(report))
""")


def test_the_window_remembers_its_size_and_splitters(tmp_path):
    first = run_on_screen(tmp_path, REMEMBER, "first")
    assert first["size"] == [1500, 880]
    again = run_on_screen(tmp_path, REMEMBER, "again")
    assert again["size"] == first["size"]
    assert again["frame"] == first["frame"]
    assert again["splitters"] == first["splitters"]
    assert set(first["splitters"]) == {"reviewSplitter", "beaconsSplitter"}
    # per user, in the folder the tests gave: never the user's own settings
    assert Path(first["settings"]) == tmp_path / "data" / "courtside" / "courtside.ini"
    assert not (tmp_path / "xdg-config" / "courtside").exists()


def test_a_window_left_on_a_bigger_screen_opens_within_this_one(qtbot, tmp_path):
    settings = QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat)
    big = MainWindow(settings)
    qtbot.addWidget(big)
    big.show()
    qtbot.waitExposed(big)
    big.resize(2600, 1700)
    big.move(2200, 1400)
    qtbot.wait(20)
    big.save_layout()
    big.hide()
    w = MainWindow(settings)
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w)
    available = w.screen().availableGeometry()
    assert available.contains(w.frameGeometry()), (available, w.frameGeometry())


def test_fit_to_screen_shrinks_and_moves_the_window_inside(qtbot, tmp_path):
    w = MainWindow(QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat))
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w)
    screen = QRect(100, 50, 1600, 1000)          # a second monitor, with an offset
    w.resize(1900, 1200)
    w.move(-300, 2000)
    w.fit_to_screen(screen)
    assert screen.contains(w.frameGeometry()), w.frameGeometry()
    w.fit_to_screen(screen, centre=True)
    assert abs(w.frameGeometry().center().x() - screen.center().x()) <= 1


def test_the_window_wears_the_courtside_icon(qtbot, tmp_path):
    w = MainWindow(QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat))
    qtbot.addWidget(w)
    icon = w.windowIcon()
    assert not icon.isNull()
    assert {s.width() for s in icon.availableSizes()} == set(ICON_SIZES)
    drawn = icon.pixmap(QSize(64, 64)).toImage()
    want = render_svg(resource_bytes("courtside.svg"), 64)
    assert drawn.pixel(32, 30) == want.pixel(32, 30)       # the ball
    assert drawn.pixelColor(32, 30).green() > 200           # which is optic yellow
    assert not app_icon().isNull()


# ------------------------------------------------------------------ the task runner
def until_cancelled(started: threading.Event):
    """A long task that says it started and runs until it is cancelled."""
    def slow(*, progress, cancelled):
        started.set()
        while not cancelled():
            time.sleep(0.005)
        raise CancelledError("stopped")

    return slow


def test_the_task_runner_knows_what_runs_and_stops_it_all(qtbot):
    runner = TaskRunner()
    started = threading.Event()
    slow = until_cancelled(started)

    worker = Worker(slow)
    ends: list[str] = []
    worker.signals.cancelled.connect(lambda: ends.append("cancelled"))
    runner.start(worker, label="calibrating")
    assert started.wait(10)
    assert [(t.lane, t.label) for t in runner.running()] == [("tasks", "calibrating")]
    reads: list[int] = []
    for k in range(6):
        runner.submit(lambda k=k: (time.sleep(0.1), reads.append(k)), lane="prefetch",
                      label=f"read {k}")
    qtbot.waitUntil(lambda: len(runner.running("prefetch")) == 2, timeout=5000)
    assert runner.queued("prefetch") == 4       # two threads on the read-ahead lane
    t0 = time.monotonic()
    assert runner.shutdown(5.0)
    assert time.monotonic() - t0 < 2.0
    qtbot.waitUntil(lambda: ends == ["cancelled"], timeout=5000)
    assert runner.running() == [] and runner.queued() == 0
    assert len(reads) == 2                      # the queued reads were dropped
    late = Worker(lambda **_: 1)
    late.signals.cancelled.connect(lambda: ends.append("late"))
    runner.start(late)                          # nothing starts after a shutdown
    assert ends[-1] == "late"
    assert not runner.submit(lambda: None, lane="prefetch")


def test_a_failing_background_job_is_logged_not_lost(qtbot, caplog):
    runner = TaskRunner()

    def broken():
        raise ValueError("a bad frame")

    with caplog.at_level("WARNING", logger="courtside.tasks"):
        runner.submit(broken, lane="prefetch", label="read ahead")
        assert runner.pool("prefetch").waitForDone(5000)
    assert "read ahead" in caplog.text and "a bad frame" in caplog.text
    assert runner.shutdown(1.0)


def test_one_runner_owns_the_tasks_the_read_ahead_and_the_thumbnails(qtbot, tmp_path):
    from courtside.app.calibration.workspace import CalibrationWorkspace
    from courtside.app.review.workspace import ReviewWorkspace

    w = MainWindow(QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat))
    qtbot.addWidget(w)
    cal, review = CalibrationWorkspace(w), ReviewWorkspace(w)
    w.add_workspace("Calibration", cal)
    w.add_workspace("Review", review)
    assert review.model.tasks is w.tasks
    assert cal.review_page.strip.model().wait_for_done(100)
    assert cal.review_page.strip.model()._pool is w.tasks.pool("thumbnails")
    started = threading.Event()
    slow = until_cancelled(started)

    w.run_task("a long task", slow)
    assert started.wait(10)
    assert [t.label for t in w.tasks.running("tasks")] == ["a long task"]
    t0 = time.monotonic()
    w.close()                                   # at exit: cancelled and waited for
    assert time.monotonic() - t0 < 3.0
    assert w.tasks.closed and w.tasks.running() == []


def test_no_other_module_of_the_application_makes_a_thread_pool():
    offenders = [str(p.relative_to(ROOT)) for p in (ROOT / "app").rglob("*.py")
                 if p.name != "task_runner.py"
                 and any(name in p.read_text(encoding="utf-8")
                         for name in ("QThreadPool(", "ThreadPoolExecutor(", "globalInstance"))]
    assert offenders == []
