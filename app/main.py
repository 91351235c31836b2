"""``courtside gui``: the desktop application."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from PySide6.QtCore import QTimer

from .main_window import MainWindow, application


def build_window(session: str | None = None, *, demo: bool = True) -> MainWindow:
    """The main window with its workspaces. ``session`` is a session file or a folder of
    calibration images; without one, unsaved work from a crash is offered for recovery,
    else (with ``demo``) the built-in demo opens."""
    from .beacons.workspace import BeaconWorkspace
    from .calibration.workspace import CalibrationWorkspace
    from .live.workspace import LiveWorkspace
    from .review.workspace import ReviewWorkspace
    from .session_manager import SessionManager

    window = MainWindow()
    cal = CalibrationWorkspace(window)
    window.add_workspace("Calibration", cal)
    window.calibration = cal
    review = ReviewWorkspace(window)
    window.add_workspace("Review", review)
    window.review = review
    window.live = LiveWorkspace(window)
    window.add_workspace("Live", window.live)
    window.beacons = BeaconWorkspace(window)
    window.add_workspace("Beacons", window.beacons)
    window.openRequested.connect(lambda p: _open_folder(cal, p))
    window.sessions = SessionManager(window)
    if session is not None:
        QTimer.singleShot(0, lambda: window.open_path(str(session)))
    else:
        def start() -> None:
            if not window.sessions.offer_recovery() and demo:
                _open_review_demo_when_shown(window, review, window.stack.indexOf(review))
                open_demo(window, cal)
                window.sessions.mark_clean_when_idle()   # the demo itself is not unsaved work

        QTimer.singleShot(0, start)
    return window


def _open_review_demo_when_shown(window: MainWindow, review, index: int) -> None:
    """In the demo, the review workspace opens the demo rally the first time it is shown
    (once the window is free of other work)."""

    def shown(row: int) -> None:
        if row != index or review.demo_requested or review.model.inputs is not None:
            return
        if window.busy:
            def later(busy: bool) -> None:
                if not busy:
                    window.busyChanged.disconnect(later)
                    shown(window.sidebar.currentRow())
            window.busyChanged.connect(later)
            return
        review.open_demo()

    window.sidebar.currentRowChanged.connect(shown)


def _open_folder(cal, path: str) -> None:
    cal.capture_page.add_folder_path(path)
    cal.go(1)


def open_demo(window: MainWindow, cal) -> None:
    """Render (once, then from the cache) the demo's stereo capture and open it."""
    from courtside.core.demo.cache import demo_data
    from courtside.core.demo.scene import demo_scene

    scene = demo_scene()

    def loaded(result) -> None:
        folder, _cached = result
        cal.capture_page.pair.setChecked(True)
        cal.model.set_board(scene.board)
        cal.board_page.cols.setValue(scene.board.cols)
        cal.board_page.rows.setValue(scene.board.rows)
        cal.board_page.square.setValue(scene.board.square_m * 1000)
        cal.capture_page.add_folder_path(str(folder))
        cal.go(1)
        window.statusBar().showMessage(
            f"demo: a rendered stereo capture of {scene.n_pairs} pairs (pair "
            f"{scene.bumped_pairs[0]} bumped); go to Calibrate", 10000)

    window.run_task("preparing the demo capture", demo_data, scene, on_done=loaded)


def setup_logging() -> Path:
    """Log to ``courtside.log`` in the user's data folder (rotated at 1 MB, 3 kept)."""
    import logging
    from logging.handlers import RotatingFileHandler

    from .settings import data_dir

    folder = data_dir()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "courtside.log"
    root = logging.getLogger("courtside")
    if not any(isinstance(h, RotatingFileHandler) for h in root.handlers):
        handler = RotatingFileHandler(path, maxBytes=1_000_000, backupCount=3,
                                      encoding="utf-8")
        handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: "
                                               "%(message)s"))
        root.addHandler(handler)
        root.setLevel(logging.INFO)
    return path


def main(session: str | None = None) -> int:
    """Run the application; returns the exit code."""
    t0 = time.perf_counter()
    try:
        setup_logging()
    except OSError:
        pass  # no writable data folder: run without a log file
    app = application()
    window = build_window(session)
    window.show()
    window.startup_seconds = time.perf_counter() - t0
    return app.exec()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else None))
