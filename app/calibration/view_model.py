"""The view-model of the Calibration workspace: what has been captured, detected, accepted
and computed, with Qt signals. Every number it holds was computed by ``core``."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PySide6.QtCore import QObject, Signal

from courtside.core.board.detection import Detection, detect_corners
from courtside.core.board.spec import BoardSpec
from courtside.core.calibration.pipeline import METHODS, MIN_VIEWS, calibrate
from courtside.core.calibration.result import CalibrationResult
from courtside.core.calibration.split_halves import SplitHalvesReport, split_halves
from courtside.core.calibration.stereo import StereoCalibration, stereo_calibrate
from courtside.core.errors import CalibrationError, CourtsideError
from courtside.core.files.images import read_gray
from courtside.core.progress import Cancelled, Progress, check, sub_progress


@dataclass
class CameraCapture:
    """One camera's views: where they came from, their images, detections and acceptance."""

    name: str
    names: list[str] = field(default_factory=list)
    paths: list[Path | None] = field(default_factory=list)
    images: list[np.ndarray | None] = field(default_factory=list)
    detections: list[Detection | None] = field(default_factory=list)
    accepted: list[bool] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.names)

    def image(self, i: int) -> np.ndarray:
        img = self.images[i]
        if img is None:
            path = self.paths[i]
            assert path is not None
            img = read_gray(path)
            self.images[i] = img
        return img

    def image_safe(self, i: int) -> np.ndarray | None:
        """The image, or None when it cannot be read (its detection says why)."""
        try:
            return self.image(i)
        except CourtsideError:
            return None

    @property
    def size(self) -> tuple[int, int] | None:
        for i in range(len(self)):
            im = self.image_safe(i)
            if im is not None:
                return (im.shape[1], im.shape[0])
        return None

    def add(self, name: str, image: np.ndarray | None, path: Path | None = None) -> int:
        self.names.append(name)
        self.paths.append(path)
        self.images.append(image)
        self.detections.append(None)
        self.accepted.append(True)
        return len(self.names) - 1

    def usable(self) -> list[Detection]:
        """Detections of accepted views (a rejected view is passed as not found)."""
        out = []
        for nm, d, ok in zip(self.names, self.detections, self.accepted, strict=True):
            if d is None:
                out.append(Detection(nm, None, "not detected yet"))
            elif not ok:
                out.append(Detection(nm, None, "excluded by the user", d.detector))
            else:
                out.append(d)
        return out


@dataclass(frozen=True)
class CalibrationOutcome:
    """What one "Calibrate" run computed for the cameras (and the pair)."""

    results: dict[str, dict[str, CalibrationResult]]
    split: dict[str, SplitHalvesReport | str]
    stereo: dict[str, StereoCalibration] | None
    stereo_error: str | None = None


def run_calibration(board: BoardSpec, cameras: list[CameraCapture], *,
                    lens_model: str = "auto", fit_warp: bool | None = None,
                    progress: Progress | None = None,
                    cancelled: Cancelled | None = None) -> CalibrationOutcome:
    """Both methods for every camera, split halves, and the pair (on the worker thread).
    ``lens_model`` and ``fit_warp`` are :func:`calibrate`'s, for every solve."""
    options = {"lens_model": lens_model, "fit_warp": fit_warp}
    results: dict[str, dict[str, CalibrationResult]] = {}
    split: dict[str, SplitHalvesReport | str] = {}
    n = len(cameras)
    steps = 3 * n + (2 if n == 2 else 0)
    k = 0
    for cam in cameras:
        size = cam.size
        if size is None:
            raise CalibrationError(f"camera {cam.name} has no images")
        dets = cam.usable()
        images = [cam.image_safe(i) for i in range(len(cam))]
        results[cam.name] = {}
        for method in METHODS:
            check(cancelled)
            results[cam.name][method] = calibrate(
                dets, board, size, method=method, images=images, **options,
                progress=sub_progress(progress, k / steps, (k + 1) / steps),
                cancelled=cancelled)
            k += 1
        try:
            split[cam.name] = split_halves(dets, board, size, method="refined", images=images,
                                           **options,
                                           progress=sub_progress(progress, k / steps,
                                                                 (k + 1) / steps),
                                           cancelled=cancelled)
        except CalibrationError as exc:
            split[cam.name] = str(exc)
        k += 1
    stereo = None
    stereo_error = None
    if n == 2:
        a, b = cameras
        stereo = {}
        try:
            for method in METHODS:
                stereo[method] = stereo_calibrate(
                    a.usable(), b.usable(), board, a.size, b.size, method=method,
                    left_images=[a.image_safe(i) for i in range(len(a))],
                    right_images=[b.image_safe(i) for i in range(len(b))], **options,
                    progress=sub_progress(progress, k / steps, (k + 1) / steps),
                    cancelled=cancelled)
                k += 1
        except CalibrationError as exc:
            stereo, stereo_error = None, str(exc)
    return CalibrationOutcome(results, split, stereo, stereo_error)


def detect_all(board: BoardSpec, cameras: list[CameraCapture], *, detector: str = "auto",
               progress: Progress | None = None, cancelled: Cancelled | None = None
               ) -> list[list[Detection]]:
    """Detect the board in every view of every camera (on the worker thread)."""
    total = sum(len(c) for c in cameras) or 1
    done = 0
    out = []
    for cam in cameras:
        dets = []
        for i in range(len(cam)):
            check(cancelled)
            if progress:
                progress(done / total, f"detecting corners in {cam.name} {cam.names[i]}")
            try:
                dets.append(detect_corners(cam.image(i), board, detector=detector,
                                           name=cam.names[i]))
            except CourtsideError as exc:  # an unreadable file is a finding, not a crash
                dets.append(Detection(cam.names[i], None, str(exc)))
            done += 1
        out.append(dets)
    return out


class CalibrationModel(QObject):
    """State of the workspace, shared by its pages."""

    boardChanged = Signal()
    viewsChanged = Signal()        # views added, removed, detected or (un)accepted
    resultsChanged = Signal()
    messageChanged = Signal(str)

    def __init__(self) -> None:
        super().__init__()
        self.board = BoardSpec(9, 6, 0.03)
        self.cameras: list[CameraCapture] = [CameraCapture("left")]
        self.outcome: CalibrationOutcome | None = None
        self.stale = False

    # board
    def set_board(self, board: BoardSpec) -> None:
        if board != self.board:
            self.board = board
            for cam in self.cameras:
                cam.detections = [None] * len(cam)
            self.outcome = None
            self.boardChanged.emit()
            self.viewsChanged.emit()
            self.resultsChanged.emit()

    # views
    def set_camera_count(self, n: int) -> None:
        names = ["left", "right"][:n] if n == 2 else ["left"]
        self.cameras = [CameraCapture(nm) for nm in names]
        self.outcome = None
        self.viewsChanged.emit()
        self.resultsChanged.emit()

    def camera(self, name: str) -> CameraCapture:
        return next(c for c in self.cameras if c.name == name)

    def apply_detections(self, detections: list[list[Detection]]) -> None:
        for cam, dets in zip(self.cameras, detections, strict=True):
            cam.detections = list(dets)
        self.stale = True
        self.viewsChanged.emit()

    def set_detection(self, cam: str, i: int, det: Detection) -> None:
        self.camera(cam).detections[i] = det
        self.stale = True
        self.viewsChanged.emit()

    def set_accepted(self, cam: str, i: int, accepted: bool) -> None:
        c = self.camera(cam)
        if c.accepted[i] != accepted:
            c.accepted[i] = accepted
            self.stale = True
            self.viewsChanged.emit()

    def usable_count(self, cam: str) -> int:
        return sum(d.found for d in self.camera(cam).usable())

    def can_calibrate(self) -> tuple[bool, str]:
        for cam in self.cameras:
            n = self.usable_count(cam.name)
            if n < MIN_VIEWS:
                return False, (f"{cam.name}: {n} usable views with the board; at least "
                               f"{MIN_VIEWS} are needed (capture more, or accept excluded views)")
        return True, ""

    def set_outcome(self, outcome: CalibrationOutcome) -> None:
        self.outcome = outcome
        self.stale = False
        self.resultsChanged.emit()
