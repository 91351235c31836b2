"""The view-model of the Court page: the cameras to register, each with its court image,
its clicked keypoints, its start pose and its registration, with Qt signals.

The cameras are the ones the wizard calibrated: the stereo pair, or cameras calibrated one
at a time in "One camera" mode, one after the other (each new capture adds a camera; a
recalibration of the same capture replaces its camera), plus any camera file added by
hand. Their order is the registered rig's camera order (``track --left/--right`` reads the
first two). Every pose and number held here was computed by ``core``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PySide6.QtCore import QObject, Signal

from courtside.core.calibration.result import CalibrationResult
from courtside.core.geometry.camera import CameraModel

#: The wizard's method whose cameras are registered.
METHOD = "refined"


@dataclass
class CourtCamera:
    """One camera on the Court page.

    Attributes
    ----------
    name : str
        Its name in the registered rig.
    calibration : CalibrationResult
        Its intrinsics and their uncertainty.
    capture : object or None
        The wizard's :class:`~.view_model.CameraCapture` it was calibrated from (None for
        a camera file added by hand, or one calibrated in an earlier session).
    origin : str
        Where the calibration came from, in words.
    image_path : Path or None
        The court image, or the video its frame comes from.
    frame : int or None
        The frame of ``image_path`` (a video), or None for an image file.
    image : ndarray or None
        The court image, BGR, as read.
    clicks : dict of str to (float, float)
        Clicked keypoints, distorted pixels.
    clicked : object or None
        The pose from the clicks alone (core's registration without the lines).
    found : object or None
        The court found in the image (core's ``CourtDetection``).
    registration : object or None
        The camera refined on the painted lines (core's ``RegisteredCamera``, its
        ``line_fit`` holding the edge points and their residuals).
    error : str
        What went wrong last for this camera, in core's words ("" when nothing did).
    """

    name: str
    calibration: CalibrationResult
    capture: object | None = None
    origin: str = ""
    image_path: Path | None = None
    frame: int | None = None
    image: np.ndarray | None = None
    clicks: dict[str, tuple[float, float]] = field(default_factory=dict)
    clicked: object | None = None
    found: object | None = None
    registration: object | None = None
    error: str = ""

    @property
    def camera(self) -> CameraModel:
        return self.calibration.camera

    def forget_poses(self) -> None:
        """Drop what was computed from the image or the clicks (they changed)."""
        self.clicked = self.found = self.registration = None
        self.error = ""


class CourtModel(QObject):
    """The cameras of the Court page and what was computed for each.

    Signals
    -------
    camerasChanged()
        Cameras added, removed, renamed or reordered.
    cameraChanged(int)
        The image, clicks, poses or error of camera ``i`` changed.
    rigChanged()
        The registered rig was built or saved, or dropped.
    """

    camerasChanged = Signal()
    cameraChanged = Signal(int)
    rigChanged = Signal()

    def __init__(self) -> None:
        super().__init__()
        self.cameras: list[CourtCamera] = []
        self.rig = None               # the registered rig (core's Rig), once saved
        self.rig_path: Path | None = None
        self.previous_rig = None      # the last rig saved: a camera moved since is reported
        self.warnings: tuple[str, ...] = ()

    # ------------------------------------------------------------------ cameras
    def names(self) -> list[str]:
        return [c.name for c in self.cameras]

    def index(self, name: str) -> int:
        return self.names().index(name)

    def unique_name(self, wanted: str) -> str:
        names = set(self.names())
        if wanted not in names:
            return wanted
        k = 2
        while f"{wanted} {k}" in names:
            k += 1
        return f"{wanted} {k}"

    def sync_calibration(self, outcome, captures) -> None:
        """Take the cameras of a calibration outcome (the wizard's current one).

        A capture already listed has its camera replaced (a recalibration: its poses go);
        a new capture adds a camera: ``left``/``right`` for a stereo pair, ``camera N`` in
        "One camera" mode.
        """
        if outcome is None:
            return
        changed = False
        pair = len(captures) == 2
        for cap in captures:
            methods = outcome.results.get(cap.name)
            if not methods or METHOD not in methods:
                continue
            result = methods[METHOD]
            known = next((c for c in self.cameras if c.capture is cap), None)
            if known is not None:
                if known.calibration is not result:
                    known.calibration = result
                    known.forget_poses()
                    self._drop_rig()
                    self.cameraChanged.emit(self.cameras.index(known))
                continue
            name = self.unique_name(cap.name if pair else f"camera {len(self.cameras) + 1}")
            self.cameras.append(CourtCamera(name, result, cap,
                                            f"calibrated in this wizard ({cap.name})"))
            changed = True
        if changed:
            self._drop_rig()
            self.camerasChanged.emit()

    def add_camera(self, name: str, calibration: CalibrationResult, origin: str) -> int:
        self.cameras.append(CourtCamera(self.unique_name(name), calibration, None, origin))
        self._drop_rig()
        self.camerasChanged.emit()
        return len(self.cameras) - 1

    def remove_camera(self, i: int) -> None:
        del self.cameras[i]
        self._drop_rig()
        self.camerasChanged.emit()

    def rename(self, i: int, name: str) -> bool:
        name = name.strip()
        if not name or name in [c.name for k, c in enumerate(self.cameras) if k != i]:
            return False
        self.cameras[i].name = name
        self._drop_rig()
        self.camerasChanged.emit()
        return True

    def move(self, i: int, j: int) -> None:
        if 0 <= j < len(self.cameras) and i != j:
            self.cameras.insert(j, self.cameras.pop(i))
            self._drop_rig()
            self.camerasChanged.emit()

    # ------------------------------------------------------------------ per camera
    def set_image(self, i: int, image: np.ndarray, path: Path | None,
                  frame: int | None = None) -> None:
        cam = self.cameras[i]
        cam.image, cam.image_path, cam.frame = image, path, frame
        cam.forget_poses()
        self._drop_rig()
        self.cameraChanged.emit(i)

    def set_click(self, i: int, keypoint: str, u: float, v: float) -> None:
        self.cameras[i].clicks[keypoint] = (float(u), float(v))
        self._clicks_changed(i)

    def remove_click(self, i: int, keypoint: str) -> None:
        if self.cameras[i].clicks.pop(keypoint, None) is not None:
            self._clicks_changed(i)

    def set_clicks(self, i: int, clicks: dict[str, tuple[float, float]]) -> None:
        self.cameras[i].clicks = {k: (float(u), float(v)) for k, (u, v) in clicks.items()}
        self._clicks_changed(i)

    def _clicks_changed(self, i: int) -> None:
        cam = self.cameras[i]
        cam.clicked = cam.registration = None
        cam.error = ""
        self._drop_rig()
        self.cameraChanged.emit(i)

    def set_clicked_pose(self, i: int, pose) -> None:
        self.cameras[i].clicked = pose
        self.cameras[i].error = ""
        self.cameraChanged.emit(i)

    def set_found(self, i: int, detection) -> None:
        cam = self.cameras[i]
        cam.found, cam.registration, cam.error = detection, None, ""
        self._drop_rig()
        self.cameraChanged.emit(i)

    def set_registration(self, i: int, registration) -> None:
        cam = self.cameras[i]
        cam.registration, cam.error = registration, ""
        self._drop_rig()
        self.cameraChanged.emit(i)

    def set_error(self, i: int, message: str) -> None:
        self.cameras[i].error = message
        self.cameraChanged.emit(i)

    # ------------------------------------------------------------------ the rig
    def registered(self) -> list[CourtCamera]:
        return [c for c in self.cameras if c.registration is not None]

    def set_rig(self, rig, path: Path | None, warnings: tuple[str, ...] = ()) -> None:
        self.rig, self.rig_path, self.warnings = rig, path, tuple(warnings)
        if rig is not None:
            self.previous_rig = rig
        self.rigChanged.emit()

    def restore(self, cameras: list[CourtCamera], rig, rig_path: Path | None, previous,
                warnings: tuple[str, ...]) -> None:
        """Everything at once, as a session stored it."""
        self.cameras = list(cameras)
        self.rig, self.rig_path, self.previous_rig = rig, rig_path, previous
        self.warnings = tuple(warnings)
        self.camerasChanged.emit()
        self.rigChanged.emit()

    def _drop_rig(self) -> None:
        if self.rig is not None:
            self.rig = None
            self.rig_path = None
            self.warnings = ()
            self.rigChanged.emit()


__all__ = ["METHOD", "CourtCamera", "CourtModel"]
