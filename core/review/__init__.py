"""The headless engine of the stereo review workspace.

- :mod:`.frames`: :class:`FrameReader`, random access to one camera's frames by slot.
- :mod:`.inputs`: :func:`open_review`, the rig, both cameras' frames and a track, checked
  against each other.
- :mod:`.overlays`: court lines, the reprojected track and epipolar curves in distorted
  pixels; the ball's speed along the track.
- :mod:`.closeup`: :func:`bounce_closeup`, the footprint, the 95% ellipse and the margin.
- :mod:`.health`: per-frame tracking health and its stretches, for the health strip.
- :mod:`.scene_export`: the 3D scene as PLY or glTF (open3d).
- :mod:`.replay`: a side-by-side MP4 replay clip.

The review demo (a rendered rally with a close call) is :mod:`courtside.core.demo.review`.
"""

from .closeup import BounceCloseup, bounce_closeup, uncertainty_ellipse
from .frames import FrameReader
from .health import (
    DROPPED,
    HIGH_REPROJ,
    NO_BALL,
    ONE_CAMERA,
    TRACKED,
    HealthStretch,
    frame_status,
    health_stretches,
)
from .inputs import ReviewInputs, open_review
from .overlays import (
    court_polylines_px,
    epipolar_curve,
    epipolar_distance_px,
    point_speeds,
    track_px,
)
from .replay import write_replay_clip
from .scene_export import export_scene

__all__ = [
    "DROPPED",
    "HIGH_REPROJ",
    "NO_BALL",
    "ONE_CAMERA",
    "TRACKED",
    "BounceCloseup",
    "FrameReader",
    "HealthStretch",
    "ReviewInputs",
    "bounce_closeup",
    "court_polylines_px",
    "epipolar_curve",
    "epipolar_distance_px",
    "export_scene",
    "frame_status",
    "health_stretches",
    "open_review",
    "point_speeds",
    "track_px",
    "uncertainty_ellipse",
    "write_replay_clip",
]
