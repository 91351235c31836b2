"""Capturing calibration views: coverage of the image and of the tilt directions, guidance
on where to hold the board next, automatic capture of steady new poses, frame sources
(folders, video files, cameras) and printable boards."""

from .auto_capture import AutoCapture, AutoCaptureConfig, CaptureDecision
from .candidates import REGION_NAMES, TILT_DIRECTIONS, Candidate
from .coverage import TILT_BINS, CoverageMap, TiltCoverage, coverage_map, tilt_angles, tilt_coverage
from .guidance import Guidance, guidance_from_calibration, suggest_next_view
from .printable_board import PAPER_SIZES_MM, board_image, save_board_pdf, save_board_png
from .sources import (
    CameraSource,
    FolderSource,
    FrameSource,
    VideoFileSource,
    list_cameras,
    sample_frames,
)

__all__ = [
    "PAPER_SIZES_MM",
    "REGION_NAMES",
    "TILT_BINS",
    "TILT_DIRECTIONS",
    "AutoCapture",
    "AutoCaptureConfig",
    "CameraSource",
    "Candidate",
    "CaptureDecision",
    "CoverageMap",
    "FolderSource",
    "FrameSource",
    "Guidance",
    "TiltCoverage",
    "VideoFileSource",
    "board_image",
    "coverage_map",
    "guidance_from_calibration",
    "list_cameras",
    "sample_frames",
    "save_board_pdf",
    "save_board_png",
    "suggest_next_view",
    "tilt_angles",
    "tilt_coverage",
]
