"""Rendered photographs of a tennis court from a posed camera, with exact ground truth.

Each photograph is formed the way a camera forms it (issue 13: "the renders differ from the
model that is fitted"): the viewing ray of every sub-pixel is found through the lens by the
synth's own inverse distortion (:mod:`.lens`), followed into the court frame and intersected
with what it meets first: the ground ``z = 0`` (the court's painted lines decided exactly per
sub-pixel, each line with its own width, over a textured surface under uneven light and
soft shadows), the walls, the stands or the sky; then a player, the net posts and the net
(its white band opaque, its mesh semi-transparent) in front. The sub-pixels of a pixel are
averaged (its area integral), and the optics blur it and the sensor adds noise.

Nothing here uses :mod:`courtside.core.court.model` or the methods of
:class:`~courtside.core.geometry.camera.CameraModel`: the court, the lens and the ray
casting are this package's own (:mod:`.court_layout`, :mod:`.lens`, :mod:`.court_props`).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..errors import CourtsideError
from ..geometry.camera import CameraModel
from ..progress import Cancelled, Progress, check, report
from .court_layout import CourtTruth, keypoint_table
from .court_props import first_hit, net_hit, net_posts
from .court_shading import BandShader
from .court_surroundings import CourtScene, random_scene
from .lens import project_points
from .lens_grid import subpixel_ray_bands

_BAND_SAMPLES = 48000


@dataclass(frozen=True)
class RenderedCourt:
    """One rendered photograph of a court and its ground truth.

    Attributes
    ----------
    image : ndarray, shape (H, W, 3), uint8
        BGR, as ``cv2.imread`` gives.
    camera : CameraModel
        The true intrinsics.
    R_cam_court : ndarray, shape (3, 3)
    t_cam_court : ndarray, shape (3,)
        The true pose, ``x_cam = R_cam_court @ x_court + t_cam_court``.
    court : CourtTruth
        The true line widths and colours.
    scene : CourtScene
        The venue, the light and the player.
    keypoints_px : dict of str to (float, float)
        True distorted pixel of every keypoint (names of ``courtside.core.court.model``'s
        KEYPOINTS) that lies inside the image, at least 2 px from its border, and is not
        hidden: a line corner by the player, a post or the net's band (seen through the mesh
        it counts as visible), a net point by the player. Ground points are outside corners
        of line intersections.
    hidden : ndarray, shape (H, W), float32
        Fraction of each pixel in which the player, a post or the net's band hides the ground.
    line_hidden_fraction : dict of str to float
        For each line seen in the image: the fraction of its sub-pixel samples hidden so.
    seed : int
    """

    image: np.ndarray
    camera: CameraModel
    R_cam_court: np.ndarray
    t_cam_court: np.ndarray
    court: CourtTruth
    scene: CourtScene
    keypoints_px: dict[str, tuple[float, float]]
    hidden: np.ndarray
    line_hidden_fraction: dict[str, float]
    seed: int


def visible_keypoints(camera: CameraModel, R: np.ndarray, t: np.ndarray,
                      scene: CourtScene, *, margin_px: float = 2.0) -> dict[str, tuple]:
    """True pixels of the keypoints seen in the image (see :class:`RenderedCourt`)."""
    table = keypoint_table()
    names = list(table)
    X = np.array([table[n] for n in names])
    uv, valid = project_points(camera, R, t, X)
    width, height = camera.image_size
    inside = valid & np.all(uv >= margin_px, axis=1) & (uv[:, 0] <= width - 1 - margin_px) \
        & (uv[:, 1] <= height - 1 - margin_px)
    C = -np.asarray(R).T @ np.asarray(t)
    d = X - C                                    # the ray reaches the point at s = 1
    ray = (C[0], C[1], C[2], d[:, 0], d[:, 1], d[:, 2])
    parts = scene.player.body() if scene.player is not None else ()
    s_player, _ = first_hit(parts, *ray)
    s_post, _ = first_hit(net_posts(), *ray)
    s_net, kind, _ = net_hit(*ray)
    # A post's foot is inside the post: it is clicked on the post's silhouette, so only
    # the player can hide the net's points; the painted corners hide behind anything solid.
    ground = (X[:, 2] == 0.0) & np.array([not n.startswith("net_post") for n in names])
    before = 1.0 - 1e-6
    hidden = (s_player < before) | (ground & (s_post < before)) \
        | (ground & (kind == 2) & (s_net < before))
    return {n: (float(uv[i, 0]), float(uv[i, 1]))
            for i, n in enumerate(names) if inside[i] and not hidden[i]}


def _camera_effects(image: np.ndarray, rng: np.random.Generator, blur_sigma_px: float,
                    noise_std: float) -> np.ndarray:
    """Exposure and white balance, vignetting, optical blur and sensor noise; to uint8."""
    height, width = image.shape[:2]
    image *= (rng.uniform(0.92, 1.08) * rng.uniform(0.97, 1.03, 3)).astype(np.float32)
    u = (np.arange(width, dtype=np.float32) - width / 2.0) / (width / 2.0)
    v = (np.arange(height, dtype=np.float32) - height / 2.0) / (width / 2.0)
    r2 = u[None, :] ** 2 + v[:, None] ** 2
    image *= (1.0 - rng.uniform(0.04, 0.15) * r2)[..., None]
    if blur_sigma_px > 0:
        image = cv2.GaussianBlur(image, (0, 0), blur_sigma_px, borderType=cv2.BORDER_REFLECT)
    if noise_std > 0:
        shot = np.sqrt(np.clip(image, 0.0, None)) * np.float32(0.12)
        image += rng.standard_normal(image.shape, dtype=np.float32) * (noise_std + shot)
    return np.clip(np.rint(image), 0, 255).astype(np.uint8)


def render_court_image(
    camera: CameraModel,
    R_cam_court: np.ndarray,
    t_cam_court: np.ndarray,
    *,
    court: CourtTruth,
    seed: int,
    supersample: int = 3,
    scene: CourtScene | None = None,
    player: bool = True,
    blur_sigma_px: float | None = None,
    noise_std: float | None = None,
    progress: Progress | None = None,
    cancelled: Cancelled | None = None,
) -> RenderedCourt:
    """Render a photograph of a tennis court from a posed camera.

    Parameters
    ----------
    camera : CameraModel
        The true camera (OpenCV 5-term distortion); the image has its ``image_size``.
    R_cam_court : ndarray, shape (3, 3)
    t_cam_court : ndarray, shape (3,)
        The camera's pose, ``x_cam = R_cam_court @ x_court + t_cam_court``; the camera must
        be above the ground.
    court : CourtTruth
        Line widths, colours, surface and texture.
    seed : int
        Seeds the camera's exposure, blur and noise, and the scene when none is given.
    supersample : int
        Sub-pixels per pixel side; their mean is the pixel's area integral.
    scene : CourtScene, optional
        The venue, light and player (share one between the cameras of an installation);
        drawn from ``seed`` by :func:`random_scene` when omitted.
    player : bool
        Whether the scene drawn from ``seed`` has a player (ignored when ``scene`` is given).
    blur_sigma_px, noise_std : float, optional
        Optical blur (Gaussian sigma, px) and sensor read noise (grey levels); random in
        0.45-0.8 px and 1-2.5 levels by default.
    progress, cancelled : callables, optional
        ``progress(fraction, message)``; ``cancelled()`` stops the render
        (:class:`~courtside.core.errors.CancelledError`).

    Returns
    -------
    RenderedCourt

    Raises
    ------
    CourtsideError
        For a camera at or below the ground, a bad ``supersample``, or a lens whose
        distortion cannot be inverted somewhere in the image.
    """
    s = int(supersample)
    if s < 1 or s != supersample:
        raise CourtsideError(f"supersample must be a positive integer, got {supersample!r}")
    R = np.asarray(R_cam_court, float).reshape(3, 3)
    t = np.asarray(t_cam_court, float).reshape(3)
    centre = -R.T @ t
    if not centre[2] > 0.01:
        raise CourtsideError(
            f"the camera stands {centre[2]:.3f} m above the ground; it must be above it")
    if scene is None:
        scene = random_scene(np.random.default_rng([seed, 1]), player=player)
    rng = np.random.default_rng([seed, 2])
    blur = float(rng.uniform(0.45, 0.8)) if blur_sigma_px is None else float(blur_sigma_px)
    noise = float(rng.uniform(1.0, 2.5)) if noise_std is None else float(noise_std)
    width, height = camera.image_size
    shader = BandShader(camera, R, t, court, scene)
    colour = np.empty((height, width, 3), np.float32)
    hidden = np.empty((height, width), np.float32)
    rows_per_band = max(1, _BAND_SAMPLES // (width * s * s))
    for r0, r1, x, y, n_failed in subpixel_ray_bands(camera, s, rows_per_band):
        if n_failed:
            raise CourtsideError(
                f"the lens distortion {list(camera.dist)} cannot be inverted at {n_failed} "
                f"sub-pixels of rows {r0}-{r1 - 1}; render with a milder distortion")
        band = shader.shade(x, y, r0, r1)
        colour[r0:r1] = band.colour.mean(axis=0)
        hidden[r0:r1] = band.hidden.mean(axis=0)
        if r0 % 32 == 0:
            check(cancelled)
            report(progress, r1 / height, "rendering the court")
    image = _camera_effects(colour, rng, blur, noise)
    keypoints = visible_keypoints(camera, R, t, scene)
    report(progress, 1.0, "rendered the court")
    return RenderedCourt(image, camera, R.copy(), t.copy(), court, scene, keypoints, hidden,
                         shader.line_hidden_fractions(), int(seed))

