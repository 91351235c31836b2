"""Random board poses for rendered captures: varied, and the whole board inside the image.

The tilt directions are spread evenly over the views (Zhang's closed form needs planes of
different orientations); each pose is drawn by rejection until the board and its quiet zone
lie in front of the camera, inside the image with a margin, where the lens distortion is
still invertible (:func:`board_fits`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..board.spec import BoardSpec
from ..errors import CourtsideError
from ..geometry.camera import CameraModel
from ..geometry.rotations import rotation_from_rvec
from .checkerboard import quiet_zone_outline

_MAX_TRIES_PER_VIEW = 4000
_IMAGE_MARGIN_PX = 10.0

Pose = tuple[np.ndarray, np.ndarray]
"""A board pose ``(R, t)``, ``x_cam = R @ x_board + t``: shapes (3, 3) and (3,)."""


def board_fits(camera: CameraModel, outline: np.ndarray, R: np.ndarray, t: np.ndarray) -> bool:
    """Whether the whole board faces the camera, in front of it and inside the image with
    a margin, where the lens distortion is still invertible."""
    if R[:, 2] @ t <= 0:  # the camera would see the back of the board
        return False
    X = outline @ R.T + t
    if np.any(X[:, 2] <= 1e-3):
        return False
    xn = X[:, :2] / X[:, 2:3]
    uv = camera.normalized_to_pixels(camera.distort(xn))
    width, height = camera.image_size
    m = _IMAGE_MARGIN_PX
    if not (np.all(uv >= m) and np.all(uv[:, 0] <= width - 1 - m)
            and np.all(uv[:, 1] <= height - 1 - m)):
        return False
    # A ray far outside the field of view can fold back into the image through the
    # distortion polynomial; the round trip catches it.
    return bool(np.abs(camera.undistort_normalized(uv) - xn).max() < 1e-6)


def _rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _uniform_or_middle(rng: np.random.Generator, half: float, size: int) -> float:
    lo, hi = _IMAGE_MARGIN_PX + half, size - 1 - _IMAGE_MARGIN_PX - half
    return float(rng.uniform(lo, hi)) if hi > lo else (size - 1) / 2.0


def random_board_poses(
    camera: CameraModel,
    board: BoardSpec,
    n_views: int,
    rng: np.random.Generator,
    *,
    distance_range: tuple[float, float] | None = None,
    max_tilt_deg: float = 45.0,
    fill: tuple[float, float] = (0.25, 0.6),
    margin_squares: float = 1.0,
    accept: Callable[[int, np.ndarray, np.ndarray], bool] | None = None,
) -> list[Pose]:
    """Draw varied board poses in which the whole board is well inside the image.

    The board's x axis points roughly to the image right and its y axis down (in-plane
    rotation within +-30 degrees, so the orientation stays unambiguous); it is tilted by
    up to ``max_tilt_deg`` about an axis in its plane, the tilt directions spread evenly
    over the views, and its centre is put at a random image position.

    Parameters
    ----------
    camera : CameraModel
    board : BoardSpec
    n_views : int
    rng : numpy Generator
    distance_range : (float, float), optional
        Depth of the board centre in metres; by default it follows from ``fill``.
    max_tilt_deg : float
    fill : (float, float)
        Range of the board's longer side (its squares) as a fraction of the image width.
    margin_squares : float
        Width of the quiet zone that must be in the image too, in squares.
    accept : callable, optional
        ``accept(i, R, t)``, a caller's further condition on the pose of view ``i`` (a
        stereo capture's: the board is whole in the other camera too); a pose it refuses is
        drawn again.

    Returns
    -------
    list of (R, t)
        ``R`` shape (3, 3), ``t`` shape (3,): ``x_cam = R @ x_board + t``. The board and its
        quiet zone lie in front of the camera, at least 10 px inside the image.

    Raises
    ------
    CourtsideError
        If no valid pose is found after many tries (board too big for the image).
    """
    if n_views < 1:
        raise CourtsideError(f"need at least one view, got n_views={n_views}")
    if not (0 < fill[0] <= fill[1]):
        raise CourtsideError(f"fill must be (low, high) with 0 < low <= high, got {fill}")
    if distance_range is not None and not (0 < distance_range[0] <= distance_range[1]):
        raise CourtsideError(f"distance_range must be (near, far) metres, got {distance_range}")
    width, _ = camera.image_size
    outline = quiet_zone_outline(board, margin_squares)
    sq = board.square_m
    longest_m = (max(board.cols, board.rows) + 1) * sq
    centre_board = np.array([(board.cols - 1) * sq / 2, (board.rows - 1) * sq / 2, 0.0])
    half_w_m = (board.cols + 1 + 2 * margin_squares) * sq / 2
    half_h_m = (board.rows + 1 + 2 * margin_squares) * sq / 2
    max_tilt = np.radians(max_tilt_deg)
    # The tilt directions are spread evenly around the circle so that no two views share
    # one plane orientation: Zhang's closed form needs that variety.
    psi0 = rng.uniform(0.0, 2.0 * np.pi)
    poses: list[Pose] = []
    for i in range(n_views):
        for _ in range(_MAX_TRIES_PER_VIEW):
            psi = psi0 + 2.0 * np.pi * (i + rng.uniform(-0.3, 0.3)) / n_views
            theta = max_tilt * rng.uniform(0.25, 1.0)
            gamma = np.radians(rng.uniform(-30.0, 30.0))
            axis = np.array([-np.sin(psi), np.cos(psi), 0.0])
            R = rotation_from_rvec(theta * axis) @ _rot_z(gamma)
            if distance_range is None:
                Z = camera.fx * longest_m / (rng.uniform(*fill) * width)
            else:
                Z = rng.uniform(*distance_range)
            hu = (abs(np.cos(gamma)) * half_w_m + abs(np.sin(gamma)) * half_h_m) * camera.fx / Z
            hv = (abs(np.sin(gamma)) * half_w_m + abs(np.cos(gamma)) * half_h_m) * camera.fy / Z
            uv_centre = [_uniform_or_middle(rng, hu, camera.image_size[0]),
                         _uniform_or_middle(rng, hv, camera.image_size[1])]
            xn = camera.undistort_normalized(np.array([uv_centre]))[0]
            t = Z * np.array([xn[0], xn[1], 1.0]) - R @ centre_board
            if board_fits(camera, outline, R, t) and (accept is None or accept(i, R, t)):
                poses.append((R, t))
                break
        else:
            raise CourtsideError(
                f"could not place the board fully inside the image for view {i + 1} after "
                f"{_MAX_TRIES_PER_VIEW} tries; lower fill {fill}, max_tilt_deg {max_tilt_deg} "
                f"or margin_squares {margin_squares}, or check the distance range and the rig"
            )
    return poses
