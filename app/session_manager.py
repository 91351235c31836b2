"""Sessions in the application: File > Open, Save, Save As and Recent, an autosave every
30 s to a sidecar, and the offer to recover after a crash (:mod:`courtside.core.session_file`)."""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Callable
from pathlib import Path

from PySide6.QtCore import QObject, QTimer
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QFileDialog, QMessageBox

from courtside.core.errors import CourtsideError
from courtside.core.session_file import (
    SessionFile,
    clear_autosave,
    find_recovery,
    load_recovery,
    load_session,
    save_session,
    write_autosave,
)

from .saved_state import (
    beacons_state,
    calibration_state,
    restore_beacons,
    restore_calibration,
    restore_review,
    review_state,
)
from .settings import data_dir

log = logging.getLogger("courtside.session")
AUTOSAVE_S = 30.0


class SessionManager(QObject):
    """Collects every workspace's state into one session and puts it back.

    Parameters
    ----------
    window : MainWindow
        With ``calibration``, ``review`` and ``beacons`` workspaces as attributes (any
        that is missing is skipped).
    """

    def __init__(self, window) -> None:
        super().__init__(window)
        self.window = window
        self.file = SessionFile()
        self.data_dir = data_dir()
        self._saved = self._autosaved = ""
        self.parts: dict[str, tuple[object, Callable, Callable]] = {}
        for name, get, put in (("calibration", calibration_state, restore_calibration),
                               ("review", review_state, restore_review),
                               ("beacons", beacons_state, restore_beacons)):
            ws = getattr(window, name, None)
            if ws is not None:
                self.parts[name] = (ws, get, put)
        self._build_actions()
        self.timer = QTimer(self)
        seconds = float(os.environ.get("COURTSIDE_AUTOSAVE_S", AUTOSAVE_S))
        self.timer.setInterval(max(int(1000 * seconds), 200))
        self.timer.timeout.connect(self.autosave)
        self.timer.start()
        self._saved = self._state_text()

    # ------------------------------------------------------------------ menus
    def _build_actions(self) -> None:
        w = self.window
        menu = w.file_menu
        first = menu.actions()[0]
        self.open_action = QAction("Open &session...", w)
        self.open_action.setShortcut(QKeySequence("Ctrl+Shift+O"))
        self.open_action.triggered.connect(self.open_dialog)
        self.save_action = QAction("Sa&ve session", w)
        self.save_action.setShortcut(QKeySequence.StandardKey.Save)
        self.save_action.triggered.connect(self.save)
        self.save_as_action = QAction("Save session &as...", w)
        self.save_as_action.setShortcut(QKeySequence.StandardKey.SaveAs)
        self.save_as_action.triggered.connect(lambda: self.save_as())
        menu.insertAction(first, self.open_action)
        menu.insertAction(first, self.save_action)
        menu.insertAction(first, self.save_as_action)
        menu.insertSeparator(first)
        w.sessionRequested.connect(self.open)

    # ------------------------------------------------------------------ state
    def collect(self) -> dict[str, dict]:
        folder = self.file.folder
        out = {}
        for name, (ws, get, _put) in self.parts.items():
            state = get(ws, folder)
            if state is not None:
                out[name] = state
        return out

    def _state_text(self) -> str:
        try:
            return json.dumps(self.collect(), sort_keys=True)
        except CourtsideError:
            return ""

    @property
    def modified(self) -> bool:
        return self._state_text() != self._saved

    def restore(self, session: SessionFile) -> list[str]:
        """Put every stored workspace state back; returns notes (media not found ...)."""
        notes: list[str] = []
        self.file = SessionFile(dict(session.workspaces), session.path, session.saved_at)
        for name, (ws, _get, put) in self.parts.items():
            state = session.workspaces.get(name)
            if state:
                try:
                    notes += put(ws, state, session.folder, self.window.locate_media)
                except (CourtsideError, KeyError, TypeError, ValueError, AttributeError,
                        OverflowError, IndexError) as exc:
                    notes.append(f"the {name} part of the session could not be restored "
                                 f"({exc}); the rest was")
                    log.warning("restore %s: %s", name, exc)
        return notes

    # ------------------------------------------------------------------ files
    def open_dialog(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self.window, "Open a session", "",
                                              "courtside session (*.json)")
        if path:
            self.open(path)

    def open(self, path: str) -> bool:
        try:
            session = load_session(path)
        except CourtsideError as exc:
            self.window.show_error("Open session", str(exc))
            return False
        rec = find_recovery(session.path, self.data_dir)
        if rec is not None and self.window.ask_recover(rec):
            session = load_recovery(rec)
        notes = self.restore(session)
        if rec is None:
            self._mark_clean_when_idle()
        self.window.add_recent(str(path))
        self.window.setWindowTitle(f"courtside — {Path(path).name}")
        self.window.statusBar().showMessage(
            "; ".join(notes) if notes else f"opened {path}", 10000)
        log.info("opened session %s", path)
        return True

    def mark_clean_when_idle(self) -> None:
        """Count what is loaded once the window is idle as nothing to save (the built-in
        demo: it can always be made again)."""
        self._mark_clean_when_idle()

    def _mark_clean_when_idle(self) -> None:
        """Take the reopened state as the saved one once the restore's background work
        (a review reopening on the worker) is done."""
        def check() -> None:
            if self.window.busy:
                QTimer.singleShot(100, check)
                return
            self._saved = self._autosaved = self._state_text()

        QTimer.singleShot(0, check)

    def save(self) -> Path | None:
        if self.file.path is None:
            return self.save_as()
        return self._write(self.file.path)

    def save_as(self, path: str | None = None) -> Path | None:
        if path is None:
            path, _ = QFileDialog.getSaveFileName(self.window, "Save the session",
                                                  "session.json", "courtside session (*.json)")
            if not path:
                return None
        return self._write(Path(path))

    def _write(self, path: Path) -> Path | None:
        old = self.file.path
        self.file.path = path   # media paths become relative to the new folder
        try:
            self.file.workspaces = self.collect()
            save_session(path, self.file)
        except CourtsideError as exc:
            self.file.path = old
            self.window.show_error("Save session", str(exc))
            return None
        clear_autosave(path, self.data_dir)
        if old != path:
            clear_autosave(old, self.data_dir)
        self._saved = self._autosaved = json.dumps(self.file.workspaces, sort_keys=True)
        self.window.add_recent(str(path))
        self.window.setWindowTitle(f"courtside — {path.name}")
        self.window.statusBar().showMessage(f"saved {path}", 5000)
        log.info("saved session %s", path)
        return path

    # ------------------------------------------------------------------ autosave
    def autosave(self, *, at_exit: bool = False) -> Path | None:
        """Write the sidecar when the work changed since the last save or autosave."""
        text = self._state_text()
        if not text or text == self._saved or (text == self._autosaved and not at_exit):
            return None
        try:
            snap = SessionFile(json.loads(text), self.file.path)
            target = write_autosave(snap, self.data_dir, at_exit=at_exit)
        except CourtsideError as exc:
            log.warning("autosave failed: %s", exc)
            return None
        self._autosaved = text
        log.info("autosaved to %s", target)
        return target

    def offer_recovery(self) -> bool:
        """At start-up: offer to recover an unsaved session's autosave."""
        rec = find_recovery(None, self.data_dir)
        if rec is None:
            return False
        if not self.window.ask_recover(rec):
            clear_autosave(None, self.data_dir)
            return False
        notes = self.restore(load_recovery(rec))
        self.window.statusBar().showMessage(
            "recovered the unsaved work" + (f"; {'; '.join(notes)}" if notes else ""), 10000)
        log.info("recovered %s", rec.autosave)
        return True

    def close(self) -> None:
        """On a clean exit: keep an autosave of unsaved work, else remove it."""
        self.timer.stop()
        if self.modified:
            self.autosave(at_exit=True)
        else:
            clear_autosave(self.file.path, self.data_dir)


def ask_recover(parent, rec) -> bool:
    """Ask whether to recover an autosave (the dialog of :class:`MainWindow`)."""
    import time

    when = time.strftime("%H:%M on %d %b", time.localtime(rec.saved_at))
    what = f"the session {rec.session_path.name}" if rec.session_path else "a session"
    how = ("courtside was closed without saving" if rec.at_exit
           else "courtside stopped unexpectedly without saving")
    answer = QMessageBox.question(
        parent, "Recover unsaved work",
        f"{how} {what}. Recover the work kept at {when}?")
    return answer == QMessageBox.StandardButton.Yes
