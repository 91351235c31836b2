"""The stereo review workspace: open a rig, two videos and a track (or track here), play
the two views, read the calls.

Loading runs on the worker (reading a video's timestamps, detecting the ball in every frame
for the candidates overlay, tracking when no track file is given); errors go to a dialog
and to the workspace's message line, never to a crash.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QComboBox,
    QFileDialog,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSplitter,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

from courtside.core.progress import sub_progress
from courtside.widgets.court_3d_view import Court3DView

from .bounce_panel import BouncePanel
from .open_dialog import OpenReviewDialog
from .player import PlayerPanel
from .view_model import ReviewModel


def load_review(rig, left, right, track=None, *, offset: int = 0, fps: float | None = None,
                line_set: str = "singles", serve_box: str | None = None, progress=None,
                cancelled=None):
    """Worker body: open the inputs; without a track, also find every frame's candidates
    and track the ball from them (the first bounce against ``serve_box`` when given, as
    ``courtside track --serve-box``).

    Returns
    -------
    (ReviewInputs, FrameCandidates or None)
        The candidates are None when a track was given (:func:`find_candidates` fills them
        in afterwards, while the official already reviews the first bounce).
    """
    from dataclasses import replace

    from courtside.core.review.detections import track_from_candidates
    from courtside.core.review.inputs import open_review

    inputs = open_review(rig, left, right, track, offset=offset,
                         progress=sub_progress(progress, 0.0, 0.1), cancelled=cancelled)
    if inputs.track is not None:
        return inputs, None
    fps = fps or inputs.left.fps or inputs.right.fps
    if not fps:
        from courtside.core.errors import CourtsideError

        raise CourtsideError("the frame rate is unknown (image folders carry none): "
                             "give it in the Open dialog, or open a track file")
    cands = find_candidates(inputs, progress=sub_progress(progress, 0.1, 0.9),
                            cancelled=cancelled)
    track = track_from_candidates(inputs.rig, cands, float(fps), line_set=line_set,
                                  serve_box=serve_box,
                                  progress=sub_progress(progress, 0.9, 1.0),
                                  cancelled=cancelled)
    return replace(inputs, track=track), cands


def find_candidates(inputs, *, progress=None, cancelled=None):
    """Worker body: every frame's ball candidates, read with readers of its own (so that
    the player's reads never make it seek)."""
    from courtside.core.review.detections import detect_all
    from courtside.core.review.frames import FrameReader

    with FrameReader(inputs.left.path, offset=inputs.left.offset) as left, \
            FrameReader(inputs.right.path, offset=inputs.right.offset) as right:
        return detect_all(left, right, progress=progress, cancelled=cancelled)


class ReviewWorkspace(QWidget):
    """Player, bounce review and 3D path of one review."""

    def __init__(self, window, model: ReviewModel | None = None) -> None:
        super().__init__()
        self.window = window
        self.model = model or ReviewModel(self, tasks=window.tasks)
        self.player = PlayerPanel(self.model)
        self.bounces = BouncePanel(self.model)
        self.scene3d = Court3DView()
        self.demo_requested = False
        self.source: tuple | None = None   # (rig path or None, left, right, offset) shown
        lay = QVBoxLayout(self)
        lay.setContentsMargins(6, 6, 6, 6)
        bar = QHBoxLayout()
        self.open_button = QPushButton("Open review…")
        self.open_button.setToolTip("a rig, two videos or frame folders, and a track file "
                                    "(or none: track here)")
        self.open_button.clicked.connect(self.open_dialog)
        bar.addWidget(self.open_button)
        self.demo_button = QPushButton("Open demo rally")
        self.demo_button.setToolTip("a rendered rally with a bounce a few mm from a line")
        self.demo_button.clicked.connect(self.open_demo)
        bar.addWidget(self.demo_button)
        self.png_button = QPushButton("Export review image…")
        self.png_button.clicked.connect(self.export_png)
        self.clip_button = QPushButton("Export replay clip…")
        self.clip_button.clicked.connect(self.export_clip)
        self.scene_button = QPushButton("Export 3D scene…")
        self.scene_button.clicked.connect(self.export_scene)
        for b in (self.png_button, self.clip_button, self.scene_button):
            b.setEnabled(False)
            bar.addWidget(b)
        bar.addStretch(1)
        self.message = QLabel("Open a review, or the demo rally.")
        self.message.setWordWrap(True)
        bar.addWidget(self.message, 2)
        lay.addLayout(bar)
        split = QSplitter(Qt.Orientation.Horizontal)
        split.setObjectName("reviewSplitter")     # its state is remembered per user
        split.setChildrenCollapsible(False)
        split.addWidget(self.player)
        self.tabs = QTabWidget()
        self.tabs.addTab(self.bounces, "Bounce review")
        holder = QWidget()
        hl = QVBoxLayout(holder)
        hl.setContentsMargins(0, 0, 0, 0)
        presets = QHBoxLayout()
        presets.addWidget(QLabel("view:"))
        self.preset = QComboBox()
        self.preset.addItems(["broadcast", "top", "side", "line"])
        self.preset.currentTextChanged.connect(self._preset)
        presets.addWidget(self.preset)
        presets.addStretch(1)
        hl.addLayout(presets)
        hl.addWidget(self.scene3d, 1)
        self.tabs.addTab(holder, "3D path")
        split.addWidget(self.tabs)
        split.setStretchFactor(0, 3)
        split.setStretchFactor(1, 2)
        split.setSizes([1000, 600])
        self.splitter = split
        lay.addWidget(split, 1)
        self.model.loaded.connect(self._on_loaded)
        self.model.frameChanged.connect(self._on_frame)
        self.model.bounceSelected.connect(lambda _: self._preset(self.preset.currentText()))

    # ------------------------------------------------------------------ opening
    def open_dialog(self) -> None:
        dlg = OpenReviewDialog(self)
        if dlg.exec():
            self.open(*dlg.values())

    def open(self, rig, left, right, track=None, offset: int = 0,
             fps: float | None = None, then=None, line_set: str = "singles",
             serve_box: str | None = None) -> None:
        """Load a review on the worker; the views update when it is ready (and ``then()``
        runs, if given). ``line_set`` is the court the ball is called on when it is tracked
        here (no track file), and ``serve_box`` the box its first bounce is called against
        (a challenged serve)."""
        self.message.setText("opening the review …")

        def done(result) -> None:
            inputs, cands = result
            self.source = (None if not isinstance(rig, str | Path) else str(rig), str(left),
                           str(right), int(offset))
            self.model.set_inputs(inputs, cands)
            if then is not None:
                then()
            note = "; ".join(inputs.warnings)
            self.message.setText(note or "ready")
            self.message.setStyleSheet("color: #b36b00;" if note else "")
            if cands is None:
                self.window.run_task("finding the ball candidates of every frame",
                                     find_candidates, inputs,
                                     on_done=lambda c, inp=inputs: (
                                         self.model.inputs is inp
                                         and self.model.set_candidates(c)),
                                     on_failed=lambda m: self.message.setText(
                                         f"candidates overlay unavailable: {m}"))

        def failed(msg: str) -> None:
            first = msg.splitlines()[0] if msg else "the review could not be opened"
            self.message.setText(f"could not open the review: {first}")
            self.message.setStyleSheet("color: #c00000;")
            self.window.show_error("Opening the review", msg)

        self.window.run_task("opening the review", load_review, rig, left, right, track,
                             offset=offset, fps=fps, line_set=line_set,
                             serve_box=serve_box, on_done=done,
                             on_failed=failed,
                             on_cancelled=lambda: self.message.setText("opening cancelled"))

    def open_demo(self) -> None:
        """The built-in demo: a rendered rally holding a bounce a few mm from a line."""
        from courtside.core.demo.review import review_demo

        self.demo_requested = True
        self.message.setText("preparing the demo rally …")

        def ready(demo) -> None:
            sessions = getattr(self.window, "sessions", None)
            self.open(demo.rig_path, demo.left_dir, demo.right_dir, demo.track_path,
                      then=sessions.mark_clean_when_idle if sessions is not None else None)

        self.window.run_task("preparing the demo rally", review_demo, on_done=ready)

    # ------------------------------------------------------------------ views
    def _on_loaded(self) -> None:
        from courtside.core.review.overlays import world_polylines

        s = self.model
        world = world_polylines(0.25)
        on_ground = [p for p in world if np.allclose(p[:, 2], 0.0)]
        net = [np.vstack([p, np.full((1, 3), np.nan)]) for p in world
               if not np.allclose(p[:, 2], 0.0)]
        rig = s.inputs.rig
        path = _break_at_gaps(s.xyz, s.point_frames)
        speeds = _break_at_gaps(s.speeds.reshape(-1, 1), s.point_frames)[:, 0]
        bounces = np.array([[*c.xy, 0.0] for c in s.closeups]).reshape(-1, 3)
        self.scene3d.set_scene(
            lines=on_ground, net=np.vstack(net) if net else None, path=path, speeds=speeds,
            bounces=bounces, bounce_in=np.array([c.call == "IN" for c in s.closeups], bool),
            cameras=[(cam.centre_world, np.asarray(cam.R_cam_world)) for cam in rig.cameras])
        self._preset(self.preset.currentText())
        for b in (self.png_button, self.clip_button, self.scene_button):
            b.setEnabled(True)
        self.png_button.setEnabled(bool(s.closeups))

    def _on_frame(self, frame: int) -> None:
        k = self.model.point_index(frame)
        self.scene3d.set_current(self.model.xyz[k] if k is not None else None)

    def _preset(self, name: str) -> None:
        s = self.model
        target = None
        if s.closeups and s.bounce_index >= 0:
            c = s.closeups[s.bounce_index]
            target = np.array([c.xy[0], c.xy[1], 0.0])
        self.scene3d.set_preset(name, target)

    # ------------------------------------------------------------------ exports
    def _ask(self, title: str, default: str, filters: str) -> str | None:
        path, _ = QFileDialog.getSaveFileName(self, title, default, filters)
        return path or None

    def export_png(self, path: str | None = None) -> Path | None:
        """Save the bounce close-up with its raw frames as PNG (atomically)."""
        path = path or self._ask("Export the review image", "review.png", "PNG (*.png)")
        if not path:
            return None
        self.tabs.setCurrentWidget(self.bounces)
        image = self.bounces.review.grab()
        target = Path(path)
        fd, tmp = tempfile.mkstemp(suffix=".png", dir=target.parent)
        os.close(fd)
        try:
            if not image.save(tmp, "PNG"):
                raise OSError(f"could not write {target}")
            os.replace(tmp, target)
        except OSError as exc:
            Path(tmp).unlink(missing_ok=True)
            self.window.show_error("Export the review image", str(exc))
            return None
        self.message.setText(f"wrote {target}")
        return target

    def export_clip(self, path: str | None = None) -> None:
        """A short replay around the selected bounce (or the current frame), as MP4."""
        from courtside.core.review.replay import write_replay_clip

        s = self.model
        path = path or self._ask("Export a replay clip", "replay.mp4", "MP4 video (*.mp4)")
        if not path or s.inputs is None:
            return
        centre = s.bounce_frames[s.bounce_index] if s.bounce_index >= 0 else s.frame
        first, last = max(centre - 40, 0), min(centre + 40, s.n_frames - 1)
        ball = {int(f): (s.views[0].track_px[k], s.views[1].track_px[k])
                for k, f in enumerate(s.point_frames.tolist()) if first <= f <= last}
        title = ""
        if s.bounce_index >= 0:
            c = s.closeups[s.bounce_index]
            title = f"{c.call} {c.margin_mm:+.1f} mm ({c.line.replace('_', ' ')})"
        self.window.run_task("writing the replay clip", write_replay_clip, path, s.inputs.left,
                             s.inputs.right, first, last, ball_uv=ball, title=title,
                             on_done=lambda p: self.message.setText(f"wrote {p}"))

    def export_scene(self, path: str | None = None) -> None:
        """The court, the path and the bounce marks as PLY or glTF (open3d)."""
        from courtside.core.review.scene_export import export_scene

        s = self.model
        path = path or self._ask("Export the 3D scene", "rally.gltf",
                                 "glTF (*.gltf *.glb);;PLY (*.ply)")
        if not path or s.inputs is None:
            return
        self.window.run_task("exporting the 3D scene", export_scene, path, s.inputs.track,
                             rig=s.inputs.rig, pass_callbacks=False,
                             on_done=lambda p: self.message.setText(f"wrote {p}"))


def _break_at_gaps(values: np.ndarray, frames: np.ndarray, max_step: int = 3) -> np.ndarray:
    """``values`` (N, D) with a NaN row inserted wherever the frames jump by more than
    ``max_step``, so that a drawn path does not bridge a gap."""
    if len(values) < 2:
        return np.asarray(values, float)
    cut = np.flatnonzero(np.diff(frames) > max_step) + 1
    return np.insert(np.asarray(values, float), cut, np.nan, axis=0)
