"""Rendered scenes with exact ground truth: checkerboard photographs and stereo captures
for calibration tests and benchmarks, and court images of camera installations for court
registration."""

from .board_poses import random_board_poses
from .capture_files import write_capture, write_stereo_capture
from .captures import (
    SyntheticCapture,
    SyntheticStereoCapture,
    relative_pose_error_deg,
    render_capture,
    render_stereo_capture,
)
from .checkerboard import RenderedView, render_checkerboard
from .court_layout import CourtTruth, random_court, standard_court
from .court_props import Player
from .court_scene import RenderedCourt, render_court_image
from .court_surroundings import CourtScene, Venue, random_scene
from .installation import (
    Installation,
    TrueCamera,
    all_visible_points,
    clicked_points,
    random_installation,
    render_calibration_views,
    render_installation_images,
    write_calibration_views,
)
from .presets import default_paper_camera, default_wide_camera, paper_board

__all__ = [
    "CourtScene",
    "CourtTruth",
    "Installation",
    "Player",
    "RenderedCourt",
    "RenderedView",
    "SyntheticCapture",
    "SyntheticStereoCapture",
    "TrueCamera",
    "Venue",
    "all_visible_points",
    "clicked_points",
    "default_paper_camera",
    "default_wide_camera",
    "paper_board",
    "random_board_poses",
    "random_court",
    "random_installation",
    "random_scene",
    "relative_pose_error_deg",
    "render_calibration_views",
    "render_capture",
    "render_checkerboard",
    "render_court_image",
    "render_installation_images",
    "render_stereo_capture",
    "standard_court",
    "write_calibration_views",
    "write_capture",
    "write_stereo_capture",
]
