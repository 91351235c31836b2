"""The synchronized two-view player: frames, overlays, transport, health and the epipolar
tool.

Overlays are layers of :class:`~courtside.widgets.layered_image_view.LayeredImageView`: the court
lines and the reprojected track are set once per review, only the ball markers change
from frame to frame, so a step costs two pixmaps and two small layers.

The two views stand side by side or one above the other, whichever shows more of the
footage in the pane they share (:func:`~.view_arrangement.stack_views`): wide 16:9 footage in a pane
narrower than 16:9 is stacked, so that each view is not mostly black.
"""

from __future__ import annotations

import cv2
import numpy as np
from PySide6.QtCore import QEvent, Qt, QTimer, Signal
from PySide6.QtWidgets import (
    QBoxLayout,
    QCheckBox,
    QComboBox,
    QHBoxLayout,
    QLabel,
    QSlider,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

from courtside.core.review.overlays import epipolar_curve, epipolar_distance_px
from courtside.widgets.health_strip import HealthStrip
from courtside.widgets.layered_image_view import LayeredImageView, LayerStyle

from .view_arrangement import stack_views
from .view_model import ReviewModel

OVERLAYS = (("candidates", "Candidates"), ("ball", "Chosen ball"), ("track", "3D track"),
            ("court", "Court lines"), ("epipolar", "Epipolar"))
STYLES = {
    "court": LayerStyle("#ff4fd8", 1.2),
    "track": LayerStyle("#00e5ff", 1.5),
    "candidates": LayerStyle("#ff9f1a", 1.5, marker="x", size=7.0),
    "ball": LayerStyle("#7CFC00", 2.0, marker="ring", size=11.0),
    "epipolar": LayerStyle("#ffe600", 1.5, dashed=True),
    "click": LayerStyle("#ffe600", 2.0, marker="+", size=9.0),
}
SPEEDS = (("1x", 1.0), ("1/4x", 0.25), ("1/16x", 1.0 / 16.0))
DISPLAY_HZ = 30.0


class PlayerPanel(QWidget):
    """Two synchronized views with overlays, transport controls and the health strip.

    Signals
    -------
    epipolarMeasured(str)
        The epipolar tool's readout after a click.
    """

    epipolarMeasured = Signal(str)

    def __init__(self, model: ReviewModel, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.model = model
        self.views = (LayeredImageView(), LayeredImageView())
        self.titles = (QLabel("left"), QLabel("right"))
        self.toggles: dict[str, QCheckBox] = {}
        self.rectified = QCheckBox("Rectified pair")
        self._rect = None
        self._rect_maps = None
        self._click: tuple[int, np.ndarray] | None = None
        self._play_acc = 0.0
        self.timer = QTimer(self)
        self.timer.setInterval(int(1000 / DISPLAY_HZ))
        self.timer.timeout.connect(self._tick)
        self._build()
        model.loaded.connect(self._on_loaded)
        model.frameChanged.connect(self._show_frame)
        model.candidatesChanged.connect(lambda: self._show_frame(model.frame))

    # ------------------------------------------------------------------ layout
    def _build(self) -> None:
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        bar = QHBoxLayout()
        for key, label in OVERLAYS:
            box = QCheckBox(label)
            box.setChecked(True)
            box.setToolTip(f"show or hide: {label.lower()}")
            box.toggled.connect(lambda on, k=key: self._toggle(k, on))
            self.toggles[key] = box
            bar.addWidget(box)
        self.rectified.setToolTip("show the rectified pair: corresponding points share a row")
        self.rectified.toggled.connect(lambda _: self._show_frame(self.model.frame))
        bar.addWidget(self.rectified)
        bar.addStretch(1)
        lay.addLayout(bar)
        self.pair = QWidget()      # the pane the two views share
        self.pair_layout = QBoxLayout(QBoxLayout.Direction.LeftToRight, self.pair)
        self.pair_layout.setContentsMargins(0, 0, 0, 0)
        for title, view in zip(self.titles, self.views, strict=True):
            col = QVBoxLayout()
            title.setStyleSheet("font-weight: bold;")
            col.addWidget(title)
            col.addWidget(view, 1)
            self.pair_layout.addLayout(col, 1)
        self.pair.installEventFilter(self)
        lay.addWidget(self.pair, 1)
        self.banner = QLabel()
        self.banner.setStyleSheet("QLabel { background: #ffb000; color: black; padding: 3px 8px;"
                                  " font-weight: bold; border-radius: 3px; }")
        self.banner.setVisible(False)
        lay.addWidget(self.banner)
        self.readout = QLabel("Click a point in either view to see its epipolar line in "
                              "the other.")
        self.readout.setWordWrap(True)
        lay.addWidget(self.readout)
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.setRange(0, 0)
        self.slider.valueChanged.connect(self.model.set_frame)
        lay.addWidget(self.slider)
        self.health = HealthStrip()
        self.health.frameClicked.connect(self.model.set_frame)
        lay.addWidget(self.health)
        tr = QHBoxLayout()

        def button(text: str, tip: str, slot) -> QToolButton:
            b = QToolButton()
            b.setText(text)
            b.setToolTip(tip)
            b.clicked.connect(slot)
            tr.addWidget(b)
            return b

        self.prev_bounce = button("|◀ bounce", "previous bounce (PgUp)",
                                  lambda: self.model.jump_bounce(-1))
        self.back = button("◀", "one frame back (Left)", lambda: self.model.step(-1))
        self.play_button = button("▶ play", "play or pause (Space)", self.toggle_play)
        self.fwd = button("▶", "one frame forward (Right)", lambda: self.model.step(1))
        self.next_bounce = button("bounce ▶|", "next bounce (PgDown)",
                                  lambda: self.model.jump_bounce(1))
        self.speed = QComboBox()
        for text, _ in SPEEDS:
            self.speed.addItem(text)
        self.speed.setToolTip("playback speed (1x = real time)")
        tr.addWidget(self.speed)
        self.frame_label = QLabel()
        tr.addWidget(self.frame_label, 1)
        lay.addLayout(tr)
        for view, k in zip(self.views, (0, 1), strict=True):
            view.pointClicked.connect(lambda u, v, k=k: self.click(k, u, v))
        self._keys = {Qt.Key.Key_Space: self.toggle_play,
                      Qt.Key.Key_Left: lambda: self.model.step(-1),
                      Qt.Key.Key_Right: lambda: self.model.step(1),
                      Qt.Key.Key_PageUp: lambda: self.model.jump_bounce(-1),
                      Qt.Key.Key_PageDown: lambda: self.model.jump_bounce(1)}
        self.setFocusPolicy(Qt.FocusPolicy.StrongFocus)
        for w in (*self.views, self.slider, self.health):
            w.installEventFilter(self)

    def eventFilter(self, obj, event) -> bool:
        """The transport keys work wherever the focus is in the player (an image view
        would otherwise scroll on the arrow keys); a resized pane may re-arrange the
        views."""
        if obj is self.pair and event.type() == QEvent.Type.Resize:
            self.arrange_views()
            return False
        if event.type() == QEvent.Type.KeyPress and event.key() in self._keys:
            self._keys[event.key()]()
            return True
        return super().eventFilter(obj, event)

    def keyPressEvent(self, event) -> None:
        if event.key() in self._keys:
            self._keys[event.key()]()
        else:
            super().keyPressEvent(event)

    # ------------------------------------------------------------------ arrangement
    @property
    def stacked(self) -> bool:
        """Whether the views stand one above the other."""
        return self.pair_layout.direction() == QBoxLayout.Direction.TopToBottom

    def footage_size(self) -> tuple[int, int] | None:
        """``(width, height)`` of the left camera's frames, once a review is open."""
        inputs = self.model.inputs
        return None if inputs is None else tuple(inputs.left.size)

    def arrange_views(self) -> None:
        """Side by side or one above the other, whichever shows more of the footage."""
        footage = self.footage_size()
        if footage is None:
            return
        pane = self.pair.size()
        stacked = stack_views((pane.width(), pane.height()), footage, stacked=self.stacked,
                              title_px=self.titles[0].sizeHint().height(),
                              spacing_px=self.pair_layout.spacing())
        if stacked != self.stacked:
            self.pair_layout.setDirection(QBoxLayout.Direction.TopToBottom if stacked
                                          else QBoxLayout.Direction.LeftToRight)

    # ------------------------------------------------------------------ review
    def _on_loaded(self) -> None:
        s = self.model
        self.arrange_views()
        self._rect = self._rect_maps = None
        self._click = None
        for view, cam in zip(self.views, s.views, strict=True):
            view.set_layer("court", polylines=list(cam.court_px), style=STYLES["court"])
            view.set_layer("track", polylines=[cam.track_px] if len(cam.track_px) else [],
                           style=STYLES["track"])
            for name in ("candidates", "ball", "epipolar", "click"):
                view.clear_layer(name)
        for title, cam in zip(self.titles, s.views, strict=True):
            title.setText(f"{cam.name} camera")
        self.slider.blockSignals(True)
        self.slider.setRange(0, max(s.n_frames - 1, 0))
        self.slider.blockSignals(False)
        self.health.set_status(s.status, list(s.bounce_frames))
        for key, box in self.toggles.items():
            self._toggle(key, box.isChecked())
        self.readout.setText("Click a point in either view to see its epipolar line in the "
                             "other.")

    def _toggle(self, key: str, on: bool) -> None:
        for view in self.views:
            view.set_layer_visible(key, on and not self.rectified.isChecked())
            if key == "epipolar":
                view.set_layer_visible("click", on and not self.rectified.isChecked())

    def _show_frame(self, frame: int) -> None:
        s = self.model
        if s.inputs is None or frame < 0:
            return
        rect = self.rectified.isChecked()
        images = s.images(frame)
        if rect and all(im is not None for im in images):
            images = self._rectified(images)
        for view, img in zip(self.views, images, strict=True):
            if img is None:
                view.set_image(None)
                view.set_message("this camera dropped the frame")
            else:
                view.set_message(None)
                view.set_image(cv2.cvtColor(img, cv2.COLOR_BGR2RGB))
        for key, box in self.toggles.items():
            for view in self.views:
                view.set_layer_visible(key, box.isChecked() and not rect)
                if key == "epipolar":
                    view.set_layer_visible("click", box.isChecked() and not rect)
        self._draw_markers(frame)
        if rect:
            self._mark_rows()
        else:
            for view in self.views:
                view.set_hlines(None)
        self.slider.blockSignals(True)
        self.slider.setValue(frame)
        self.slider.blockSignals(False)
        self.health.set_current(frame)
        fps = s.fps
        t = f" · t = {frame / fps:.4f} s" if fps else ""
        k = s.point_index(frame)
        speed = ""
        if k is not None and np.isfinite(s.speeds[k]):
            speed = f" · ball {s.speeds[k] * 3.6:.0f} km/h"
        self.frame_label.setText(f"frame {frame} of {s.n_frames - 1}{t}{speed}")
        text = s.status_text(frame)
        self.banner.setText(f"⚠ frame {frame}: {text}" if text else "")
        self.banner.setVisible(bool(text))

    def _draw_markers(self, frame: int) -> None:
        s = self.model
        k = s.point_index(frame)
        cands = s.candidates.at(frame) if s.candidates is not None else ((), ())
        for c, view in enumerate(self.views):
            pts = np.array([[d.u, d.v] for d in cands[c]]).reshape(-1, 2)
            view.set_layer("candidates", points=pts, style=STYLES["candidates"])
            ball = s.views[c].track_px[k:k + 1] if k is not None else None
            view.set_layer("ball", points=ball, style=STYLES["ball"])

    # ------------------------------------------------------------------ rectified
    def _rectified(self, images):
        from courtside.core.calibration.rectify import rectify

        if self._rect is None:
            self._rect = rectify(self.model.inputs.rig, alpha=1.0)
            self._rect_maps = self._rect.maps()
        (lx, ly), (rx, ry) = self._rect_maps
        return (cv2.remap(images[0], lx, ly, cv2.INTER_LINEAR),
                cv2.remap(images[1], rx, ry, cv2.INTER_LINEAR))

    def _mark_rows(self) -> None:
        """Mark the row of the last click (or of the ball) in both rectified views."""
        s = self.model
        if self._rect is None:
            return
        if self._click is not None:
            view, uv = self._click
        else:
            k = s.point_index()
            if k is None:
                for v in self.views:
                    v.set_hlines(None)
                return
            view, uv = 0, s.views[0].track_px[k]
        row = self._rect.rectify_points(uv.reshape(1, 2), ("left", "right")[view])[0, 1]
        for v in self.views:
            v.set_hlines([row])

    # ------------------------------------------------------------------ epipolar
    def click(self, view: int, u: float, v: float) -> None:
        """The epipolar tool: the clicked pixel's epipolar line in the other view, and the
        distance from the ball matched there to that line."""
        s = self.model
        if s.inputs is None or self.rectified.isChecked():
            return
        uv = np.array([u, v], float)
        self._click = (view, uv)
        other = 1 - view
        curve = epipolar_curve(s.inputs.rig, view, uv)
        self.views[other].set_layer("epipolar", polylines=[curve], style=STYLES["epipolar"])
        self.views[view].clear_layer("epipolar")
        self.views[view].set_layer("click", points=uv.reshape(1, 2), style=STYLES["click"])
        self.views[other].clear_layer("click")
        name = (s.views[view].name, s.views[other].name)
        text = (f"clicked ({u:.1f}, {v:.1f}) in the {name[0]} view: its epipolar line is "
                f"drawn in the {name[1]} view")
        k = s.point_index()
        if k is not None:
            ball = s.views[other].track_px[k]
            d = epipolar_distance_px(s.inputs.rig, view, uv, ball)
            text += f"; the ball matched there lies {d:.2f} px from it"
        self.readout.setText(text)
        self.epipolarMeasured.emit(text)
        if not self.toggles["epipolar"].isChecked():
            self.toggles["epipolar"].setChecked(True)

    # ------------------------------------------------------------------ playback
    def toggle_play(self) -> None:
        if self.timer.isActive():
            self.timer.stop()
            self.play_button.setText("▶ play")
        else:
            self._play_acc = 0.0
            self.timer.start()
            self.play_button.setText("❚❚ pause")

    def _tick(self) -> None:
        s = self.model
        rate = SPEEDS[self.speed.currentIndex()][1] * (s.fps or DISPLAY_HZ)
        self._play_acc += rate / DISPLAY_HZ
        step = int(self._play_acc)
        if step < 1:
            return
        self._play_acc -= step
        if s.frame + step >= s.n_frames:
            self.toggle_play()
            return
        s.step(step)
