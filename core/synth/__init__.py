"""Rendered scenes with exact ground truth: checkerboard photographs and stereo captures
for calibration tests and benchmarks."""

from .checkerboard import (
    RenderedView,
    SyntheticCapture,
    SyntheticStereoCapture,
    default_paper_camera,
    default_wide_camera,
    paper_board,
    random_board_poses,
    relative_pose_error_deg,
    render_capture,
    render_checkerboard,
    render_stereo_capture,
    write_capture,
    write_stereo_capture,
)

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
