"""Rendered camera installations round a court, for the registration benchmark and tests.

An :class:`Installation` is a court (:class:`CourtTruth`) and two cameras posed where
courtside cameras stand (issue 13):

- ``"corner"``: behind the near baseline, at a corner, 3-8 m high;
- ``"centre"``: high behind the centre of the near baseline, 6-12 m high;
- ``"sideline"``: beside a sideline, off the court, 4-8 m high.

The cameras are named ``"cam1"`` and ``"cam2"`` (in that order; :attr:`TrueCamera.placement`
says where each stands). Each sees at least the whole near half of the court (the near
baseline, both doubles sidelines up to the net, the near service line and the centre service
line) inside its image with a 30 px margin: a camera whose lens is too long for its spot is
moved back along its view direction until the near half fits.

Helpers render each camera's court image (one shared scene: the same player and shadows in
both), its checkerboard calibration views (for ``courtside calibrate``), and the clicks a
technician makes (for POINTS.json).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from itertools import combinations
from pathlib import Path

import numpy as np

from ..board.spec import BoardSpec
from ..errors import CourtsideError
from ..geometry.camera import CameraModel
from ..geometry.rotations import look_at
from .capture_files import write_capture
from .captures import SyntheticCapture, render_capture
from .court_layout import (
    HALF_D,
    HALF_L,
    HALF_S,
    SERVICE_X,
    CourtTruth,
    keypoint_table,
    neighbouring_corners,
    random_court,
)
from .court_scene import RenderedCourt, render_court_image
from .court_surroundings import random_scene
from .lens import project_points

PLACEMENTS = ("corner", "centre", "sideline")
#: The spots a camera may take: a placement and a side (+1 left, -1 right, 0 the middle).
SPOTS = (("corner", 1), ("corner", -1), ("centre", 0), ("sideline", 1), ("sideline", -1))
MARGIN_PX = 30.0
CALIBRATION_BOARD = BoardSpec(9, 6, 0.08)
COURT_CAPTURE_VIEWS = 40
"""The calibration capture the technician's guide asks of a court camera (docs/technician.md,
"Calibrating a court camera"): 40 views, the board filling 50-90 % of the image width and
tilted up to 60 degrees (:data:`COURT_CAPTURE_POSES`, for :func:`render_calibration_views`)."""
COURT_CAPTURE_POSES = {"fill": (0.5, 0.9), "max_tilt_deg": 60.0}


@dataclass(frozen=True)
class TrueCamera:
    """One camera of an installation, with its true intrinsics and pose.

    ``x_cam = R_cam_court @ x_court + t_cam_court``; ``placement`` is one of
    :data:`PLACEMENTS`.
    """

    name: str
    camera: CameraModel
    R_cam_court: np.ndarray
    t_cam_court: np.ndarray
    placement: str

    @property
    def position(self) -> np.ndarray:
        """The camera centre in the court frame, shape (3,)."""
        return -self.R_cam_court.T @ self.t_cam_court


@dataclass(frozen=True)
class Installation:
    """Cameras round one court. ``seed`` fixes the scene and the renders."""

    cameras: tuple[TrueCamera, ...]
    court: CourtTruth
    seed: int


def near_half_outline(step_m: float = 0.25) -> np.ndarray:
    """Points along the lines of the near half, court frame, shape (N, 3): both edges of the
    near baseline, the doubles sidelines up to the net, the near service line and the
    centre service line up to the net."""
    L, D, S, V = HALF_L, HALF_D, HALF_S, SERVICE_X
    across = np.arange(-D, D + 1e-9, step_m)
    along = np.arange(-L, 1e-9, step_m)
    pts = [np.column_stack([np.full_like(across, -L), across]),
           np.column_stack([along, np.full_like(along, D)]),
           np.column_stack([along, np.full_like(along, -D)]),
           np.column_stack([np.full(across[np.abs(across) <= S].size, -V),
                            across[np.abs(across) <= S]]),
           np.column_stack([along[along >= -V], np.zeros(np.count_nonzero(along >= -V))])]
    xy = np.vstack(pts)
    return np.column_stack([xy, np.zeros(len(xy))])


def random_camera(rng: np.random.Generator, image_size: tuple[int, int]) -> CameraModel:
    """Intrinsics of a courtside camera: focal length 1200-2200 px (fx ~ fy), a principal
    point within ~15 px of the centre, k1 in [-0.15, 0], a small k2 and tangential terms."""
    width, height = image_size
    f = rng.uniform(1200.0, 2200.0) * width / 1280.0
    dist = [rng.uniform(-0.15, 0.0), rng.uniform(-0.02, 0.04), rng.normal(0.0, 3e-4),
            rng.normal(0.0, 3e-4), 0.0]
    return CameraModel(f, f * (1.0 + rng.normal(0.0, 0.002)),
                       (width - 1) / 2.0 + rng.uniform(-15.0, 15.0),
                       (height - 1) / 2.0 + rng.uniform(-12.0, 12.0), 0.0, dist, image_size)


def _spot_position(rng: np.random.Generator, placement: str, side: int) -> np.ndarray:
    if placement == "corner":
        return np.array([-HALF_L - rng.uniform(2.0, 6.0), side * (HALF_D + rng.uniform(-1.0, 3.0)),
                         rng.uniform(3.0, 8.0)])
    if placement == "centre":
        return np.array([-HALF_L - rng.uniform(4.0, 10.0), rng.uniform(-1.0, 1.0),
                         rng.uniform(6.0, 12.0)])
    return np.array([rng.uniform(-9.0, -3.0), side * (HALF_D + rng.uniform(2.0, 6.0)),
                     rng.uniform(4.0, 8.0)])


def _fit(camera: CameraModel, R: np.ndarray, t: np.ndarray, outline: np.ndarray):
    """Bounding box of the outline's projection ``(u0, v0, u1, v1)``, None if any point
    fails to project."""
    uv, valid = project_points(camera, R, t, outline)
    if not valid.all():
        return None
    return (*uv.min(axis=0), *uv.max(axis=0))


def aim_camera(camera: CameraModel, position: np.ndarray, rng: np.random.Generator, *,
               margin_px: float = MARGIN_PX, max_steps: int = 200):
    """Pose a camera at ``position`` so that the near half fits in its image.

    The camera looks at the near half (no roll), is turned until the near half's bounding
    box is centred, and moved back along its view direction while it does not fit; then
    it is turned at random within the slack left.

    Returns
    -------
    R_cam_court : ndarray, shape (3, 3)
    t_cam_court : ndarray, shape (3,)
    """
    width, height = camera.image_size
    outline = near_half_outline()
    target = np.array([-HALF_L / 2.0, 0.0, 0.0])
    centre = np.asarray(position, float).copy()
    goal = np.array([(width - 1) / 2.0, (height - 1) / 2.0])
    room = np.array([width - 1 - 2 * margin_px, height - 1 - 2 * margin_px])
    for _ in range(max_steps):
        for _ in range(10):                        # turn to centre the near half
            R, t = look_at(centre, target)
            box = _fit(camera, R, t, outline)
            if box is None or np.any(np.subtract(box[2:], box[:2]) > room):
                break                              # it cannot fit from here: move back
            mid = np.array([(box[0] + box[2]) / 2.0, (box[1] + box[3]) / 2.0])
            if np.abs(mid - goal).max() <= 1.0:
                pose = _jitter(camera, centre, target, outline, box, rng, margin_px)
                if pose is not None:
                    return pose
                break
            target = _retarget(camera, R, centre, target, 0.8 * (mid - goal))
        R = look_at(centre, target)[0]
        centre = centre - 0.06 * np.linalg.norm(target - centre) * R[2]
    raise CourtsideError(f"could not fit the near half of the court in a {width}x{height} "
                         f"image from {position}; use a shorter focal length")


def _retarget(camera, R, centre, target, offset_px) -> np.ndarray:
    """A new look-at target that moves the image by ``-offset_px``."""
    ray = np.array([offset_px[0] / camera.fx, offset_px[1] / camera.fy, 1.0])
    depth = np.linalg.norm(target - centre)
    aim = R.T @ (ray / np.linalg.norm(ray))
    new = centre + depth * aim
    return np.array([new[0], new[1], max(new[2], -5.0)])


def _jitter(camera, centre, target, outline, box, rng, margin_px):
    """Turn the camera at random within the slack around the centred near half; None if
    the near half does not fit even centred."""
    width, height = camera.image_size
    R0 = look_at(centre, target)[0]
    slack = np.array([(width - 1 - 2 * margin_px - (box[2] - box[0])) / 2.0,
                      (height - 1 - 2 * margin_px - (box[3] - box[1])) / 2.0])
    if np.any(slack < 0.0):
        return None
    for scale in (0.7, 0.35, 0.0):
        shift = rng.uniform(-1.0, 1.0, 2) * slack * scale
        R, t = look_at(centre, _retarget(camera, R0, centre, target, shift))
        b = _fit(camera, R, t, outline)
        if b is not None and b[0] >= margin_px and b[1] >= margin_px and \
                b[2] <= width - 1 - margin_px and b[3] <= height - 1 - margin_px:
            return R, t
    return None


def random_installation(rng: np.random.Generator, *,
                        image_size: tuple[int, int] = (1280, 720)) -> Installation:
    """A random court and two cameras at two different spots of :data:`SPOTS` (each
    placement equally likely: the centre spot is worth both corners' or both sidelines')."""
    court = random_court(rng)
    weights = np.array([2.0 if placement == "centre" else 1.0 for placement, _ in SPOTS])
    picks = rng.choice(len(SPOTS), size=2, replace=False, p=weights / weights.sum())
    cameras = []
    for k, pick in enumerate(picks, start=1):
        placement, side = SPOTS[int(pick)]
        camera = random_camera(rng, image_size)
        R, t = aim_camera(camera, _spot_position(rng, placement, side), rng)
        cameras.append(TrueCamera(f"cam{k}", camera, R, t, placement))
    return Installation(tuple(cameras), court, int(rng.integers(2**31)))


def render_installation_images(inst: Installation, *, supersample: int = 3,
                               player: bool = True, **render_kwargs) -> dict[str, RenderedCourt]:
    """One court image per camera, of one scene (the same player, light and shadows).

    ``render_kwargs`` go to :func:`render_court_image` (``blur_sigma_px``, ``noise_std``,
    ``progress``, ``cancelled``).
    """
    scene = random_scene(np.random.default_rng([inst.seed, 7]), player=player)
    return {cam.name: render_court_image(cam.camera, cam.R_cam_court, cam.t_cam_court,
                                         court=inst.court, seed=inst.seed + k,
                                         supersample=supersample, scene=scene, **render_kwargs)
            for k, cam in enumerate(inst.cameras)}


def render_calibration_views(inst: Installation, *, n_views: int = 15,
                             board: BoardSpec = CALIBRATION_BOARD,
                             pose_options: Mapping | None = None,
                             **render_kwargs) -> dict[str, SyntheticCapture]:
    """Checkerboard views for each camera (``courtside calibrate`` input), with the truth.

    The board (9x6 inner corners, 8 cm squares by default) fills 30-60 % of the image width
    at 1.5-4 m; ``pose_options`` and ``render_kwargs`` go to :func:`render_capture`.
    """
    options = {"fill": (0.3, 0.6), "max_tilt_deg": 40.0, **dict(pose_options or {})}
    return {cam.name: render_capture(cam.camera, board, n_views, seed=inst.seed + 100 + k,
                                     pose_options=options, **render_kwargs)
            for k, cam in enumerate(inst.cameras)}


def write_calibration_views(captures: Mapping[str, SyntheticCapture],
                            folder: str | Path) -> dict[str, list[Path]]:
    """Write each camera's views as PNG into ``folder/NAME/`` (with ``ground_truth.json``)."""
    return {name: write_capture(capture, Path(folder) / name)
            for name, capture in captures.items()}


# --- clicks --------------------------------------------------------------------------------
def smallest_triangle(uv: np.ndarray) -> float:
    """Smallest triangle area among points, shape (N, 2), px^2: 0 when three are collinear."""
    return min(abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])) / 2.0
               for a, b, c in combinations(uv, 3))


def clicked_points(rendered: RenderedCourt, rng: np.random.Generator, n: int = 4,
                   noise_px: float = 3.0, *, wrong_corner: bool = False
                   ) -> dict[str, tuple[float, float]]:
    """The clicks of a technician: ``n`` visible line corners spread over the image.

    The points are drawn among the sets of ``n`` whose smallest triangle is at least half
    the best one's (no three nearly collinear); each click is off by Gaussian noise of
    ``noise_px`` per axis. With ``wrong_corner``, one click is on a neighbouring corner of
    the same line intersection, one line width from the keypoint
    (:func:`neighbouring_corners`), as a technician may click the corner that shows best.

    Returns
    -------
    dict of str to (float, float)
        ``{keypoint: (u, v)}``, as POINTS.json holds it per camera.

    Raises
    ------
    CourtsideError
        When fewer than ``n`` ground keypoints are visible.
    """
    table = keypoint_table()
    ground = [k for k in rendered.keypoints_px
              if table[k][2] == 0.0 and not k.startswith("net_post")]
    if len(ground) < max(n, 3):
        raise CourtsideError(f"only {len(ground)} ground keypoints are visible; need {n}")
    uv = {k: np.array(rendered.keypoints_px[k]) for k in ground}
    sets = list(combinations(ground, n))
    if len(sets) > 3000:
        sets = [sets[i] for i in rng.choice(len(sets), 3000, replace=False)]
    scores = np.array([smallest_triangle(np.array([uv[k] for k in s])) for s in sets])
    good = np.flatnonzero(scores >= 0.5 * scores.max())
    chosen = sets[int(rng.choice(good))]
    clicks = {k: uv[k].copy() for k in chosen}
    if wrong_corner:
        name = chosen[int(rng.integers(n))]
        corners = neighbouring_corners(name, rendered.court)
        corner = np.array([corners[int(rng.integers(len(corners)))]])
        clicks[name] = project_points(rendered.camera, rendered.R_cam_court,
                                      rendered.t_cam_court, corner)[0][0]
    return {k: (float(p[0] + rng.normal(0.0, noise_px)), float(p[1] + rng.normal(0.0, noise_px)))
            for k, p in clicks.items()}


def all_visible_points(rendered: RenderedCourt, rng: np.random.Generator,
                       noise_px: float = 0.5) -> dict[str, tuple[float, float]]:
    """Every visible keypoint (ground and net), clicked with Gaussian noise of ``noise_px``
    per axis: ``{keypoint: (u, v)}``."""
    return {k: (float(u + rng.normal(0.0, noise_px)), float(v + rng.normal(0.0, noise_px)))
            for k, (u, v) in rendered.keypoints_px.items()}
