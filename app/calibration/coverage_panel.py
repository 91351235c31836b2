"""The capture step's right-hand column: how much of the image the captured corners cover,
which tilts the views have, where to hold the board next, and the live preview's rates.
Every figure is ``core``'s (:mod:`courtside.core.capture.coverage`)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from PySide6.QtWidgets import QLabel, QVBoxLayout, QWidget

from courtside.core.capture.coverage import TILT_BINS, coverage_map, tilt_coverage
from courtside.widgets.heatmap import HeatmapView

ADVICE_STYLE = "font-size: 13px; padding: 4px; background: #eef5ff;"


class CoveragePanel(QWidget):
    """Coverage map, tilt summary, next-pose advice and preview rates."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.coverage = HeatmapView()
        self.tilts = QLabel()
        self.tilts.setWordWrap(True)
        self.advice = QLabel()
        self.advice.setWordWrap(True)
        self.advice.setStyleSheet(ADVICE_STYLE)
        self.rate = QLabel()
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(QLabel("<b>Coverage</b>: corners captured per image cell"))
        lay.addWidget(self.coverage, 1)
        lay.addWidget(self.tilts)
        lay.addWidget(QLabel("<b>Where to hold the board next</b>"))
        lay.addWidget(self.advice)
        lay.addWidget(self.rate)

    def show_coverage(self, corners: Sequence[np.ndarray], image_size: tuple[int, int]) -> None:
        """Map the corners found so far over an image of ``image_size`` (width, height)."""
        cov = coverage_map(corners, image_size)
        w, h = image_size
        gx, gy = cov.grid
        u = (np.arange(gx) + 0.5) * w / gx
        v = (np.arange(gy) + 0.5) * h / gy
        self.coverage.set_mask(cov.counts, f"{100 * cov.fraction_covered:.0f}% of the image "
                               "covered", u=u, v=v, label="corners", units="count",
                               image_size=image_size)

    def show_tilts(self, R_cam_board: Sequence[np.ndarray] | None) -> None:
        """Which tilt directions the views cover, from the engine's poses."""
        if not R_cam_board:
            self.tilts.setText("<b>Tilts</b>: known once 3 views are calibrated")
            return
        tc = tilt_coverage(list(R_cam_board))
        parts = [f"{b} {tc.counts[b]}" + (f" (up to {tc.max_angle_deg[b]:.0f}°)"
                                          if b != "flat" and tc.counts[b] else "")
                 for b in TILT_BINS]
        missing = (f"; <span style='color:#b00'>missing: {', '.join(tc.missing)}</span>"
                   if tc.missing else "")
        self.tilts.setText("<b>Tilts</b>: " + ", ".join(parts) + missing)
