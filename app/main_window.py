"""The main window: workspaces down the side, menus, a status bar with progress and Cancel.

The window opens within the screen's available geometry and remembers its size, its place
and its splitters per user (:func:`~courtside.app.settings.user_settings`). Every
workspace fits a 1600x1000 screen; the smallest screen supported is
:data:`SMALLEST_SCREEN` (1366x768, less a task bar), where each workspace still shows
whole at its minimum size.
"""

from __future__ import annotations

import logging
from pathlib import Path

from PySide6.QtCore import QPoint, QRect, QSettings, QSize, Signal
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import (
    QApplication,
    QFileDialog,
    QHBoxLayout,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QMainWindow,
    QMessageBox,
    QProgressBar,
    QPushButton,
    QSplitter,
    QStackedWidget,
    QWidget,
)

from courtside.core import __version__

from .appearance import app_icon, apply_appearance
from .settings import APPLICATION, ORGANIZATION, user_settings
from .task_runner import TaskRunner
from .worker import Worker

MAX_RECENT = 8
DEFAULT_SIZE = QSize(1480, 900)   # bounded by the screen it opens on
SMALLEST_SCREEN = QSize(1366, 768)
# What a window manager adds around a window whose frame is not known yet (before it is
# shown): a title bar and thin borders.
FRAME_ALLOWANCE = QSize(12, 40)


class MainWindow(QMainWindow):
    """The application window. Workspaces register with :meth:`add_workspace`."""

    busyChanged = Signal(bool)

    def __init__(self, settings: QSettings | None = None) -> None:
        super().__init__()
        self.setWindowTitle("courtside")
        self.setWindowIcon(app_icon())
        self.settings = settings if settings is not None else user_settings()
        self.tasks = TaskRunner(self)
        self._worker: Worker | None = None
        central = QWidget()
        lay = QHBoxLayout(central)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(0)
        self.sidebar = QListWidget()
        self.sidebar.setFixedWidth(112)
        self.sidebar.setObjectName("workspaceList")
        self.stack = QStackedWidget()
        lay.addWidget(self.sidebar)
        lay.addWidget(self.stack, 1)
        self.setCentralWidget(central)
        self.sidebar.currentRowChanged.connect(self.stack.setCurrentIndex)
        self._build_status_bar()
        self._build_menus()
        self.workspaces: list[QWidget] = []
        geometry = self.settings.value("window/geometry")
        restored = geometry is not None and self.restoreGeometry(geometry)
        if not restored:
            self.resize(DEFAULT_SIZE)
            self.fit_to_screen(centre=True)
        else:     # as it was left, unless that was on a bigger screen, or one now gone
            self.fit_to_screen(allowance=self._saved_frame())

    # --- workspaces -----------------------------------------------------------------
    def add_workspace(self, name: str, widget: QWidget) -> None:
        self.workspaces.append(widget)
        self.stack.addWidget(widget)
        QListWidgetItem(name, self.sidebar)
        if self.sidebar.currentRow() < 0:
            self.sidebar.setCurrentRow(0)
        self._restore_splitters(widget)

    # --- size and place -------------------------------------------------------------
    def available_geometry(self) -> QRect:
        """The available geometry (less task bars and docks) of the window's screen."""
        screen = self.screen() or QApplication.primaryScreen()
        return screen.availableGeometry()

    def fit_to_screen(self, available: QRect | None = None, *, centre: bool = False,
                      allowance: QSize = FRAME_ALLOWANCE) -> None:
        """Keep the window, frame included, within ``available`` (the screen's available
        geometry by default): shrink it to fit (never below its minimum size) and move it
        inside; with ``centre``, centre it there. ``allowance`` stands for the frame while
        the window manager has not put one around the window yet."""
        area = available if available is not None else self.available_geometry()
        frame, inner = self.frameGeometry(), self.geometry()
        extra = QSize(frame.width() - inner.width(), frame.height() - inner.height())
        if extra.isNull() and not self.isVisible():
            extra = allowance
        room = QSize(max(area.width() - extra.width(), 1),
                     max(area.height() - extra.height(), 1))
        self.resize(self.size().boundedTo(room))
        outer = self.size() + extra
        if centre:
            x = area.x() + (area.width() - outer.width()) // 2
            y = area.y() + (area.height() - outer.height()) // 2
        elif area.contains(QRect(frame.topLeft(), outer)):
            return      # where it is (moving an unshown window would shift it by its frame)
        else:
            x, y = frame.x(), frame.y()
        x = max(area.x(), min(x, area.x() + area.width() - outer.width()))
        y = max(area.y(), min(y, area.y() + area.height() - outer.height()))
        self.move(QPoint(x, y))

    def _saved_frame(self) -> QSize:
        """The frame the window had when its geometry was saved (or a typical one)."""
        try:
            w, h = (int(v) for v in self.settings.value("window/frame"))
        except (TypeError, ValueError):
            return FRAME_ALLOWANCE
        return QSize(min(max(w, 0), 200), min(max(h, 0), 200))

    def splitters(self) -> dict[str, QSplitter]:
        """The named splitters of the workspaces (their state is remembered)."""
        return {s.objectName(): s for s in self.findChildren(QSplitter) if s.objectName()}

    def _restore_splitters(self, widget: QWidget) -> None:
        for splitter in widget.findChildren(QSplitter):
            name = splitter.objectName()
            state = self.settings.value(f"splitters/{name}") if name else None
            if state is not None:
                splitter.restoreState(state)

    def save_layout(self) -> None:
        """Remember the window's geometry and its splitters."""
        self.settings.setValue("window/geometry", self.saveGeometry())
        if self.isVisible():      # what the window manager adds around it, for next time
            extra = self.frameGeometry().size() - self.geometry().size()
            self.settings.setValue("window/frame", [extra.width(), extra.height()])
        for name, splitter in self.splitters().items():
            self.settings.setValue(f"splitters/{name}", splitter.saveState())
        self.settings.sync()

    # --- long work ------------------------------------------------------------------
    def _build_status_bar(self) -> None:
        sb = self.statusBar()
        self.progress = QProgressBar()
        self.progress.setRange(0, 1000)
        self.progress.setFixedWidth(260)
        self.progress.setVisible(False)
        self.cancel_button = QPushButton("Cancel")
        self.cancel_button.setVisible(False)
        self.cancel_button.clicked.connect(self.cancel_work)
        self.task_label = QLabel()
        sb.addPermanentWidget(self.task_label)
        sb.addPermanentWidget(self.progress)
        sb.addPermanentWidget(self.cancel_button)

    @property
    def busy(self) -> bool:
        return self._worker is not None

    def run_task(self, label: str, fn, *args, on_done=None, on_failed=None, on_cancelled=None,
                 **kwargs) -> Worker | None:
        """Run ``fn`` on the thread pool with the status bar's progress bar and Cancel."""
        if self._worker is not None:
            self.statusBar().showMessage("busy: wait for the running task or cancel it", 4000)
            return None
        w = Worker(fn, *args, **kwargs)
        self._worker = w
        self.task_label.setText(label)
        self.progress.setValue(0)
        for widget in (self.progress, self.cancel_button, self.task_label):
            widget.setVisible(True)
        self.cancel_button.setEnabled(True)
        w.signals.progress.connect(self._on_progress)

        def finish(kind: str, payload=None) -> None:
            self._worker = None
            for widget in (self.progress, self.cancel_button, self.task_label):
                widget.setVisible(False)
            self.busyChanged.emit(False)
            if kind == "done":
                self.statusBar().showMessage(f"{label}: done", 5000)
                if on_done:
                    on_done(payload)
            elif kind == "failed":
                self.statusBar().showMessage(f"{label}: failed", 8000)
                if on_failed:
                    on_failed(payload)
                else:
                    self.show_error(label, payload)
            else:
                self.statusBar().showMessage(f"{label}: cancelled; nothing was changed", 6000)
                if on_cancelled:
                    on_cancelled()

        w.signals.finished.connect(lambda r: finish("done", r))
        w.signals.failed.connect(lambda m: finish("failed", m))
        w.signals.cancelled.connect(lambda: finish("cancelled"))
        self.busyChanged.emit(True)
        return self.tasks.start(w, label=label)

    def _on_progress(self, fraction: float, message: str) -> None:
        self.progress.setValue(int(1000 * fraction))
        self.progress.setFormat(f"{int(100 * fraction)}%")
        self.statusBar().showMessage(message)

    def cancel_work(self) -> None:
        if self._worker is not None:
            self._worker.cancel()
            self.cancel_button.setEnabled(False)
            self.statusBar().showMessage("cancelling ...")

    def show_error(self, title: str, message: str) -> None:
        """A user error in a dialog (tests can replace this method)."""
        logging.getLogger("courtside").warning("%s: %s", title, message)
        box = QMessageBox(QMessageBox.Icon.Warning, title, message.splitlines()[0]
                          if message else title, parent=self)
        if "\n" in message:
            box.setDetailedText(message)
        box.open()

    # --- menus ----------------------------------------------------------------------
    def _build_menus(self) -> None:
        mb = self.menuBar()
        self.file_menu = mb.addMenu("&File")
        self.open_action = QAction("&Open image folder...", self)
        self.open_action.setShortcut(QKeySequence.StandardKey.Open)
        self.open_action.triggered.connect(self._open_dialog)
        self.file_menu.addAction(self.open_action)
        self.recent_menu = self.file_menu.addMenu("Open &recent")
        self.save_action = QAction("Save &calibration files...", self)
        self.file_menu.addAction(self.save_action)
        self.export_menu = self.file_menu.addMenu("&Export")
        self.file_menu.addSeparator()
        quit_action = QAction("&Quit", self)
        quit_action.setShortcut(QKeySequence.StandardKey.Quit)
        quit_action.triggered.connect(self.close)
        self.file_menu.addAction(quit_action)
        self.view_menu = mb.addMenu("&View")
        toggle = QAction("Show &workspace list", self, checkable=True, checked=True)
        toggle.toggled.connect(self.sidebar.setVisible)
        self.view_menu.addAction(toggle)
        full = QAction("&Full screen", self, checkable=True)
        full.setShortcut(QKeySequence.StandardKey.FullScreen)
        full.toggled.connect(lambda on: self.showFullScreen() if on else self.showNormal())
        self.view_menu.addAction(full)
        help_menu = mb.addMenu("&Help")
        about = QAction("&About courtside", self)
        about.triggered.connect(self.show_about)
        help_menu.addAction(about)
        keys = QAction("&Keyboard shortcuts", self)
        keys.setShortcut(QKeySequence.StandardKey.HelpContents)
        keys.triggered.connect(self.show_shortcuts)
        help_menu.addAction(keys)
        self._refresh_recent()

    openRequested = Signal(str)     # a folder of calibration images
    sessionRequested = Signal(str)  # a session file

    def _open_dialog(self) -> None:
        folder = QFileDialog.getExistingDirectory(self, "Open a folder of calibration images")
        if folder:
            self.open_path(folder)

    def open_path(self, path: str) -> None:
        if Path(path).is_file() and Path(path).suffix.lower() == ".json":
            self.sessionRequested.emit(path)
            return
        self.add_recent(path)
        self.openRequested.emit(path)

    def ask_recover(self, recovery) -> bool:
        """Whether to recover an autosave found at start-up (tests replace this method)."""
        from .session_manager import ask_recover

        return ask_recover(self, recovery)

    def locate_media(self, missing: Path) -> Path | None:
        """Ask where a medium of a session went (tests replace this method)."""
        answer = QMessageBox.question(
            self, "Media moved", f"{missing} is not where the session says. Locate it?")
        if answer != QMessageBox.StandardButton.Yes:
            return None
        if missing.suffix:
            path, _ = QFileDialog.getOpenFileName(self, f"Where is {missing.name}?")
        else:
            path = QFileDialog.getExistingDirectory(self, f"Where is {missing.name}?")
        return Path(path) if path else None

    def add_recent(self, path: str) -> None:
        items = [p for p in self.recent_files() if p != path]
        items.insert(0, path)
        self.settings.setValue("recent/files", items[:MAX_RECENT])
        self._refresh_recent()

    def recent_files(self) -> list[str]:
        value = self.settings.value("recent/files", [])
        if isinstance(value, str):
            value = [value]
        return [str(v) for v in (value or [])]

    def _refresh_recent(self) -> None:
        self.recent_menu.clear()
        files = self.recent_files()
        if not files:
            a = self.recent_menu.addAction("(none yet)")
            a.setEnabled(False)
        for p in files:
            a = self.recent_menu.addAction(p)
            a.setEnabled(Path(p).exists())
            a.triggered.connect(lambda _=False, p=p: self.open_path(p))

    def show_about(self) -> None:
        import cv2
        import numpy
        from PySide6 import __version__ as pyside_version
        from PySide6.QtCore import qVersion

        QMessageBox.about(self, "About courtside", (
            f"<b>courtside {__version__}</b><br>Electronic line calling on binocular "
            f"stereo vision.<br><br>Qt {qVersion()} (PySide6 {pyside_version}), OpenCV "
            f"{cv2.__version__}, numpy {numpy.__version__}"))

    def show_shortcuts(self) -> None:
        rows = [("Ctrl+O", "open a folder of calibration images"),
                ("Ctrl+Shift+O", "open a session"), ("Ctrl+S", "save the session"),
                ("Ctrl+Shift+S", "save the session as"), ("Ctrl+Q", "quit"), ("F1", "this list"),
                ("mouse wheel", "zoom an image"),
                ("drag", "pan an image"), ("0", "fit the image to the view"),
                ("Left / Right", "previous / next view in corner review")]
        html = "<table>" + "".join(f"<tr><td><b>{k}</b>&nbsp;&nbsp;</td><td>{v}</td></tr>"
                                   for k, v in rows) + "</table>"
        QMessageBox.information(self, "Keyboard shortcuts", html)

    def closeEvent(self, event) -> None:
        for ws in self.workspaces:      # a live session ends with the window
            shutdown = getattr(ws, "shutdown", None)
            if callable(shutdown):
                shutdown()
        self.save_layout()
        sessions = getattr(self, "sessions", None)
        if sessions is not None:
            sessions.close()
        self.tasks.shutdown(5.0)
        super().closeEvent(event)


def application() -> QApplication:
    """The QApplication, created once, with the courtside icon and style sheet."""
    app = QApplication.instance()
    if app is None:
        app = QApplication([])
        app.setApplicationName(APPLICATION)
        app.setOrganizationName(ORGANIZATION)
        apply_appearance(app)
    return app  # type: ignore[return-value]


