"""The Calibration workspace: the wizard's steps down the side, one page each."""

from __future__ import annotations

from PySide6.QtWidgets import QHBoxLayout, QListWidget, QStackedWidget, QWidget

from .steps import STEPS
from .view_model import CalibrationModel


class CalibrationWorkspace(QWidget):
    """Steps on the left (the user can go back to any of them), pages on the right."""

    def __init__(self, window, model: CalibrationModel | None = None) -> None:
        super().__init__()
        from .board_page import BoardPage
        from .capture_page import CapturePage
        from .court_page import CourtPage
        from .export_page import ExportPage
        from .results_page import CalibratePage, ResultsPage
        from .review_page import ReviewPage
        from .stereo_page import StereoPage

        self.window = window
        self.model = model or CalibrationModel()
        self.steps = QListWidget()
        self.steps.addItems(STEPS)
        self.steps.setFixedWidth(170)
        self.steps.setObjectName("wizardSteps")
        self.pages = QStackedWidget()
        self.board_page = BoardPage(self)
        self.capture_page = CapturePage(self)
        self.review_page = ReviewPage(self)
        self.calibrate_page = CalibratePage(self)
        self.results_page = ResultsPage(self)
        self.stereo_page = StereoPage(self)
        self.court_page = CourtPage(self)
        self.export_page = ExportPage(self)
        for p in (self.board_page, self.capture_page, self.review_page, self.calibrate_page,
                  self.results_page, self.stereo_page, self.court_page, self.export_page):
            self.pages.addWidget(p)
        lay = QHBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        lay.addWidget(self.steps)
        lay.addWidget(self.pages, 1)
        self.steps.currentRowChanged.connect(self.pages.setCurrentIndex)
        self.steps.setCurrentRow(0)
        self.model.viewsChanged.connect(self._update_steps)
        self.model.resultsChanged.connect(self._update_steps)
        self._update_steps()

    def go(self, step: int) -> None:
        self.steps.setCurrentRow(step)

    def _update_steps(self) -> None:
        s = self.model
        has_views = any(len(c) for c in s.cameras)
        has_results = s.outcome is not None
        stereo = len(s.cameras) == 2
        # the Court step also registers cameras calibrated elsewhere (camera files)
        enabled = [True, True, has_views, has_views, has_results, has_results and stereo,
                   True, has_results]
        for i, on in enumerate(enabled):
            item = self.steps.item(i)
            item.setHidden(i == 5 and not stereo)
            item.setToolTip("" if on else "not yet: complete the earlier steps first")
            flags = item.flags()
            from PySide6.QtCore import Qt

            item.setFlags(flags | Qt.ItemFlag.ItemIsEnabled if on
                          else flags & ~Qt.ItemFlag.ItemIsEnabled)
