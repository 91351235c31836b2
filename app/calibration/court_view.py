"""The Court page's view of one camera's registration: the keypoint picker over its court
image with the court model drawn before and after the refinement and the edge residuals,
the legend, the pose summary, the line table and the top view of every camera."""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QCheckBox, QHBoxLayout, QLabel, QSplitter, QVBoxLayout, QWidget

from courtside.core.court.model import KEYPOINTS
from courtside.widgets.court_overlay import CourtOverlay, CourtOverlayLegend, nice_scale_px
from courtside.widgets.court_top_view import CourtTopView
from courtside.widgets.keypoint_picker import KeypointPicker
from courtside.widgets.line_residuals import LineResidualTable
from courtside.widgets.parameter_table import ParameterTable

from . import court_display as show
from .court_model import CourtCamera


class CourtRegistrationView(QWidget):
    """The image with its overlays on the left; the tables and the top view on the right."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.picker = KeypointPicker()
        self.picker.set_keypoints(list(KEYPOINTS))
        self.overlay = CourtOverlay(self.picker.view)
        self.legend = CourtOverlayLegend()
        self.show_before = QCheckBox("court before")
        self.show_after = QCheckBox("court after")
        self.show_edges = QCheckBox("edge residuals")
        self.pose_table = ParameterTable()
        self.lines = LineResidualTable()
        self.top = CourtTopView()
        self.top.set_court(show.court_rectangles(), net=show.net_ends())
        self.scale_px: float | None = None
        image_side = QWidget()
        il = QVBoxLayout(image_side)
        il.setContentsMargins(0, 0, 0, 0)
        il.addWidget(self.picker, 1)
        il.addWidget(self.legend)
        key = QHBoxLayout()
        key.addStretch(1)
        key.addWidget(QLabel("show"))
        for box, what in ((self.show_before, "before"), (self.show_after, "after"),
                          (self.show_edges, "edges")):
            box.setChecked(True)
            box.toggled.connect(lambda on, w=what: self.overlay.set_visible(w, on))
            key.addWidget(box)
        il.addLayout(key)
        right = QSplitter(Qt.Orientation.Vertical)
        right.setObjectName("courtRightSplitter")
        right.setChildrenCollapsible(False)
        right.addWidget(self.pose_table)
        right.addWidget(self.lines)
        right.addWidget(self.top)
        right.setSizes([200, 270, 300])
        split = QSplitter(Qt.Orientation.Horizontal)
        split.setObjectName("courtSplitter")
        split.setChildrenCollapsible(False)
        split.addWidget(image_side)
        split.addWidget(right)
        split.setStretchFactor(0, 3)
        split.setStretchFactor(1, 2)
        split.setSizes([860, 560])
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(split)

    def show_nothing(self, why: str) -> None:
        self.picker.set_image(None)
        self.picker.set_clicks({})
        self.overlay.clear()
        self.legend.set_entries(before=False, after=False, scale_px=None)
        self.pose_table.set_rows(["", ""], [("camera", why)])
        self.lines.set_lines([], scale_px=1.0)
        self.picker.view.set_message(why)

    def show_camera(self, cam: CourtCamera) -> None:
        """The camera's image, clicks, the court before and after, edges and tables."""
        image = cam.image
        if image is not None and image.ndim == 3:
            image = np.ascontiguousarray(image[:, :, ::-1])     # BGR as read -> RGB shown
        self.picker.set_image(image)
        self.picker.view.set_message(None if image is not None else
                                     "Open a court image or a frame of a video")
        self.picker.set_clicks(cam.clicks)
        start = show.start_pose(cam)
        self.overlay.set_court("before", None if start is None else
                               show.court_px(cam.camera, start[1], start[2]))
        reg = cam.registration
        self.overlay.set_court("after", None if reg is None else
                               show.court_px(reg.camera, reg.R_cam_court, reg.t_cam_court))
        edges = show.edge_samples(cam)
        self.scale_px = None
        if edges is not None:
            uv, residual = edges
            self.scale_px = nice_scale_px(residual)
            self.overlay.set_edges(uv, residual, self.scale_px)
        else:
            self.overlay.set_edges(None)
        self.picker.set_residuals(show.click_residuals(cam))
        self.legend.set_entries(before=start is not None, after=reg is not None,
                                scale_px=self.scale_px, clicks=bool(cam.clicks))
        self.pose_table.set_rows(*show.pose_rows(cam))
        if reg is not None:
            self.lines.set_lines(show.line_rows(reg), scale_px=self.scale_px or 1.0)
        else:
            self.lines.set_lines([], scale_px=1.0,
                                 message="refine on the lines to see each line's fit")

    def show_cameras(self, cameras: list[CourtCamera]) -> None:
        """Every posed camera on the top view."""
        self.top.set_cameras([m for m in (show.top_view_mark(c) for c in cameras) if m])


__all__ = ["CourtRegistrationView"]
