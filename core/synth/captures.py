"""Rendered captures: views of one board from one camera, or synchronized pairs from a
stereo rig, with the true camera, rig and poses (:func:`render_checkerboard` per view)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..board.spec import BoardSpec
from ..errors import CourtsideError
from ..geometry.camera import CameraModel
from ..geometry.rotations import rotation_angle, rotation_from_rvec
from .board_poses import Pose, board_fits, random_board_poses
from .checkerboard import RenderedView, quiet_zone_outline, render_checkerboard


@dataclass(frozen=True)
class SyntheticCapture:
    """Views of one board taken by one camera whose true intrinsics are known."""

    camera: CameraModel
    board: BoardSpec
    views: tuple[RenderedView, ...]


@dataclass(frozen=True)
class SyntheticStereoCapture:
    """Synchronized views from a stereo rig: ``x_right = R_right_left @ x_left + t_right_left``.

    ``bumped_pairs`` lists the (0-based) pairs in which the right camera was knocked; the
    rig above is the un-bumped one, and the right views hold the poses actually rendered.
    """

    left: SyntheticCapture
    right: SyntheticCapture
    R_right_left: np.ndarray
    t_right_left: np.ndarray
    bumped_pairs: tuple[int, ...] = ()


def render_capture(
    camera: CameraModel,
    board: BoardSpec,
    n_views: int,
    *,
    seed: int,
    pose_options: Mapping | None = None,
    **render_kwargs,
) -> SyntheticCapture:
    """Render ``n_views`` photographs of ``board`` from random poses (reproducible by seed).

    ``pose_options`` go to :func:`random_board_poses` (``fill``, ``max_tilt_deg``,
    ``distance_range``); ``render_kwargs`` to :func:`render_checkerboard`.
    """
    rng = np.random.default_rng(seed)
    margin = render_kwargs.get("margin_squares", 1.0)
    poses = random_board_poses(camera, board, n_views, rng, margin_squares=margin,
                               **dict(pose_options or {}))
    views = tuple(render_checkerboard(camera, board, R, t, rng=rng, **render_kwargs)
                  for R, t in poses)
    return SyntheticCapture(camera, board, views)


def render_stereo_capture(
    left_camera: CameraModel,
    right_camera: CameraModel,
    R_right_left: np.ndarray,
    t_right_left: np.ndarray,
    board: BoardSpec,
    n_views: int,
    *,
    seed: int,
    bumped_pairs: Sequence[int] = (),
    bump_rotation_deg: float = 2.0,
    pose_options: Mapping | None = None,
    **render_kwargs,
) -> SyntheticStereoCapture:
    """Render synchronized pairs from a stereo rig, the board fully visible in both views.

    Parameters
    ----------
    left_camera, right_camera : CameraModel
    R_right_left : ndarray, shape (3, 3)
    t_right_left : ndarray, shape (3,)
        The true rig, ``x_right = R_right_left @ x_left + t_right_left``.
    board : BoardSpec
    n_views : int
    seed : int
    bumped_pairs : sequence of int
        0-based pairs in which the right camera was knocked: turned about its own centre by
        ``bump_rotation_deg`` about a random axis.
    pose_options, render_kwargs
        As for :func:`render_capture`; the fill is measured in the left image.

    Returns
    -------
    SyntheticStereoCapture
    """
    bumped = tuple(sorted({int(i) for i in bumped_pairs}))
    if any(not 0 <= i < n_views for i in bumped):
        raise CourtsideError(f"bumped pairs {bumped} must lie in 0..{n_views - 1}")
    rng = np.random.default_rng(seed)
    R_rl = np.asarray(R_right_left, float).reshape(3, 3)
    t_rl = np.asarray(t_right_left, float).reshape(3)
    bumps = {}
    for i in bumped:
        axis = rng.normal(size=3)
        bumps[i] = rotation_from_rvec(np.radians(bump_rotation_deg) * axis / np.linalg.norm(axis))
    margin = render_kwargs.get("margin_squares", 1.0)
    outline = quiet_zone_outline(board, margin)

    def right_pose(i: int, R: np.ndarray, t: np.ndarray) -> Pose:
        R_r, t_r = R_rl @ R, R_rl @ t + t_rl
        if i in bumps:
            R_r, t_r = bumps[i] @ R_r, bumps[i] @ t_r
        return R_r, t_r

    def visible_right(i: int, R: np.ndarray, t: np.ndarray) -> bool:
        return board_fits(right_camera, outline, *right_pose(i, R, t))

    poses = random_board_poses(left_camera, board, n_views, rng, margin_squares=margin,
                               accept=visible_right, **dict(pose_options or {}))
    left_views, right_views = [], []
    for i, (R, t) in enumerate(poses):
        left_views.append(render_checkerboard(left_camera, board, R, t, rng=rng, **render_kwargs))
        right_views.append(render_checkerboard(right_camera, board, *right_pose(i, R, t),
                                               rng=rng, **render_kwargs))
    return SyntheticStereoCapture(
        SyntheticCapture(left_camera, board, tuple(left_views)),
        SyntheticCapture(right_camera, board, tuple(right_views)),
        R_rl.copy(), t_rl.copy(), bumped,
    )


def relative_pose_error_deg(stereo: SyntheticStereoCapture, pair: int) -> float:
    """Angle in degrees between the rig's rotation and the one rendered in ``pair``."""
    R_l = stereo.left.views[pair].R_cam_board
    R_r = stereo.right.views[pair].R_cam_board
    return float(np.degrees(rotation_angle(R_r @ R_l.T @ stereo.R_right_left.T)))
