"""Rendered scenes with exact ground truth: checkerboard photographs and stereo captures
for calibration tests and benchmarks."""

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
from .presets import default_paper_camera, default_wide_camera, paper_board

__all__ = [
    "RenderedView",
    "SyntheticCapture",
    "SyntheticStereoCapture",
    "default_paper_camera",
    "default_wide_camera",
    "paper_board",
    "random_board_poses",
    "relative_pose_error_deg",
    "render_capture",
    "render_checkerboard",
    "render_stereo_capture",
    "write_capture",
    "write_stereo_capture",
]
