"""The cameras and the board that tests, benchmarks and the demo render with: the seed
paper's camera and board, and a wide-angle camera with strong distortion."""

from __future__ import annotations

import numpy as np

from ..board.spec import BoardSpec
from ..geometry.camera import CameraModel


def default_paper_camera() -> CameraModel:
    """The seed paper's camera (its Table 2), 640x480.

    The paper's principal point (375, 342) is implausible for a 640x480 sensor; a point near
    the centre is used instead.
    """
    return CameraModel(
        485.46, 483.79, 318.5, 243.2, 0.0,
        np.array([-0.02218, 0.02358, 0.00461, -0.00204, 0.0]), (640, 480),
    )


def default_wide_camera() -> CameraModel:
    """A 640x480 wide-angle camera (about 108 x 84 degrees) with strong barrel distortion.

    ``k3`` is chosen so that the distortion stays invertible beyond the image corners.
    """
    return CameraModel(
        330.0, 330.0, 321.7, 238.9, 0.0,
        np.array([-0.30, 0.09, 0.0008, -0.0005, -0.008]), (640, 480),
    )


def paper_board() -> BoardSpec:
    """The seed paper's board: 9x9 inner corners, 20 mm squares."""
    return BoardSpec(9, 9, 0.02)
