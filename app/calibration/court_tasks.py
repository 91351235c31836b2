"""The Court page's calls into core, each a plain function (the long ones run on the worker
with ``progress`` and ``cancelled``): reading a court image or a video frame, the pose from
the clicks alone, finding the court, refining on the lines, building and writing the
registered rig."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from courtside.core.calibration.result import CalibrationResult
from courtside.core.court import court_finder
from courtside.core.court.clicked_pose import MIN_POINTS
from courtside.core.court.court_finder import CourtDetection
from courtside.core.court.installation import (
    START_CLICK_SIGMA_PX,
    InstallationRegistration,
    RegisteredCamera,
    register_camera,
    register_installation,
)
from courtside.core.errors import CourtsideError
from courtside.core.files.court_frame import read_court_frame
from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.rig import Rig
from courtside.core.io import save_rig
from courtside.core.progress import Cancelled, Progress

from .court_model import CourtCamera

#: Clicked keypoints needed before a pose can be computed from them (core's).
MIN_CLICKS = MIN_POINTS
#: The clicks' noise the page starts with (core's, for clicks that start a line fit), px.
CLICK_SIGMA_PX = START_CLICK_SIGMA_PX
VIDEO_SUFFIXES = {".mp4", ".avi", ".mov", ".mkv", ".m4v", ".webm", ".mpg", ".mpeg"}


def read_court_image(path: str | Path, frame: int | None = None) -> np.ndarray:
    """A court image as BGR uint8: an image file, or frame ``frame`` of a video (a video
    without a frame number gives its first frame).

    Raises
    ------
    ImageError
        The file cannot be read, is not an image or a video, or has no such frame.
    """
    p = Path(path)
    if frame is None and p.suffix.lower() in VIDEO_SUFFIXES:
        frame = 0
    return read_court_frame(p, frame)


def found_pose(found: CourtDetection | None) -> tuple[np.ndarray, np.ndarray] | None:
    """The pose of a court found before, for a fit to start from without searching again."""
    return None if found is None else (found.R_cam_court, found.t_cam_court)


def start_clicks(clicks: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]] | None:
    """The clicks a fit starts from: all of them once there are enough, else None (the
    court is then found in the image)."""
    return dict(clicks) if len(clicks) >= MIN_CLICKS else None


def pose_from_clicks(cam: CourtCamera, *, point_sigma_px: float) -> RegisteredCamera:
    """The camera posed on its clicks alone (fast; the "before" of the refinement).

    Raises
    ------
    ClickError
        Unknown names, too few clicks, clicks on one line, or clicks that contradict each
        other at the stated noise.
    """
    return register_camera(cam.name, cam.camera, points=dict(cam.clicks),
                           point_sigma_px=point_sigma_px)


def find_court(camera: CameraModel, image: np.ndarray, *, progress: Progress | None = None,
               cancelled: Cancelled | None = None) -> CourtDetection:
    """Worker body: the court found in the image alone (core's Farin et al. search)."""
    return court_finder.find_court(camera, image, progress=progress, cancelled=cancelled)


def refine_camera(name: str, calibration: CalibrationResult, image: np.ndarray,
                  clicks: dict[str, tuple[float, float]], *, refine_distortion: bool,
                  point_sigma_px: float, refine_principal_point: bool = False,
                  found: CourtDetection | None = None,
                  progress: Progress | None = None,
                  cancelled: Cancelled | None = None) -> RegisteredCamera:
    """Worker body: one camera refined on the painted lines of its image, starting from
    its clicks (or, with fewer than :data:`MIN_CLICKS`, from the court ``found`` before, or
    found now)."""
    return register_camera(name, calibration.camera, image=image,
                           points=start_clicks(clicks), start_pose=found_pose(found),
                           point_sigma_px=point_sigma_px,
                           refine_distortion=refine_distortion,
                           refine_principal_point=refine_principal_point,
                           intrinsics_sigma=calibration.intrinsics_sigma(),
                           progress=progress, cancelled=cancelled)


@dataclass(frozen=True)
class InstallationRequest:
    """Everything "Save registered rig" registers, copied from the page's cameras so that
    the worker never reads what the user goes on editing."""

    cameras: tuple[tuple[str, CameraModel], ...]
    images: dict[str, np.ndarray]
    points: dict[str, dict[str, tuple[float, float]]]
    sigmas: dict[str, np.ndarray]
    stereo_rig: Rig | None
    previous: Rig | None
    left_out: tuple[str, ...]
    start_poses: dict[str, tuple[np.ndarray, np.ndarray]]


def installation_request(cameras: list[CourtCamera], *, stereo_rig: Rig | None,
                         previous: Rig | None) -> InstallationRequest:
    """The cameras that have a court image, in the page's order.

    Raises
    ------
    CourtsideError
        Fewer than two cameras with a court image.
    """
    chosen = [c for c in cameras if c.image is not None]
    left_out = tuple(c.name for c in cameras if c.image is None)
    if len(chosen) < 2:
        have = ", ".join(c.name for c in chosen) or "none"
        raise CourtsideError(f"a registered rig needs at least two cameras with a court image "
                             f"(cameras with one: {have}); open a court image for another "
                             "camera, or add a camera file")
    points = {c.name: p for c in chosen if (p := start_clicks(c.clicks)) is not None}
    starts = {c.name: pose for c in chosen
              if c.name not in points and (pose := found_pose(c.found)) is not None}
    return InstallationRequest(
        tuple((c.name, c.camera) for c in chosen), {c.name: c.image for c in chosen}, points,
        {c.name: c.calibration.intrinsics_sigma() for c in chosen}, stereo_rig, previous,
        left_out, starts)


def register_all(request: InstallationRequest, *, refine_distortion: bool,
                 point_sigma_px: float, refine_principal_point: bool = False,
                 progress: Progress | None = None,
                 cancelled: Cancelled | None = None) -> InstallationRegistration:
    """Worker body: every camera of the request posed on the court, as
    ``courtside register-court --camera ...`` does (with a stereo pair's relative pose as
    a prior, and the previous registration to report moved cameras)."""
    return register_installation(
        request.cameras, images=request.images, points=request.points,
        start_poses=request.start_poses, point_sigma_px=point_sigma_px,
        stereo_rig=request.stereo_rig, previous=request.previous,
        refine_distortion=refine_distortion, refine_principal_point=refine_principal_point,
        intrinsics_sigma=request.sigmas,
        progress=progress, cancelled=cancelled)


def write_rig(path: str | Path, rig: Rig) -> Path:
    """Write the registered rig as ``courtside.rig/1``, atomically."""
    return save_rig(path, rig)
