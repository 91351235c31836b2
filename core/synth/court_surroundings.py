"""What surrounds a rendered court at one instant: the venue, the light and a player.

A :class:`CourtScene` is shared by every camera of an installation (the same player, the same
shadows, seen from each camera); the camera's own effects (exposure, blur, noise) come from
each render's seed. :func:`~.court_scene.render_court_image` draws it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .court_layout import HALF_D, HALF_L
from .court_props import Player, random_player


@dataclass(frozen=True)
class Venue:
    """The walls round the court and the stands behind them.

    Attributes
    ----------
    wall_x_m, wall_y_m : float
        The walls stand at ``|x| = wall_x_m`` and ``|y| = wall_y_m``.
    wall_height_m : float
    stand_height_m : float
        How high the stands rise above the top of the walls.
    stand_slope_deg : float
    wall_bgr : tuple of float
        Windscreen colour.
    sky_bgr : tuple of float
        The sky (or the roof) just above the stands.
    seed : int
        Seed of the boards' and the crowd's textures.
    """

    wall_x_m: float = 20.0
    wall_y_m: float = 10.5
    wall_height_m: float = 2.0
    stand_height_m: float = 8.0
    stand_slope_deg: float = 32.0
    wall_bgr: tuple[float, float, float] = (40.0, 70.0, 35.0)
    sky_bgr: tuple[float, float, float] = (225.0, 200.0, 170.0)
    seed: int = 0


@dataclass(frozen=True)
class CourtScene:
    """The venue, the light and the player at one instant.

    Attributes
    ----------
    venue : Venue
    sun_direction : tuple of float
        Unit vector towards the sun (or the main floodlight), court frame, ``z > 0``.
    ambient : float
        Light left in full shadow, as a fraction of full light.
    shadow_edge : tuple of float or None
        ``(nx, ny, offset, penumbra_m)``: the shadow of a stand covers the ground where
        ``nx x + ny y > offset``, fading in over ``penumbra_m``. None: no such shadow.
    light_amplitude : float
        Peak relative variation of the smooth light over the ground (floodlight pools).
    light_seed : int
    player : Player or None
    """

    venue: Venue
    sun_direction: tuple[float, float, float] = (-0.3, 0.4, 0.866)
    ambient: float = 0.5
    shadow_edge: tuple[float, float, float, float] | None = None
    light_amplitude: float = 0.1
    light_seed: int = 0
    player: Player | None = None


def random_venue(rng: np.random.Generator) -> Venue:
    """Walls 5.5-8.5 m behind the baselines and 3.5-6 m beside the sidelines, 1-2.5 m high,
    in a random windscreen colour; stands behind them; an open sky or a roof."""
    walls = [(40, 70, 35), (95, 55, 25), (32, 32, 34), (60, 50, 120), (70, 90, 40)]
    skies = [(230, 205, 175), (215, 190, 160), (80, 80, 85), (60, 62, 66)]
    return Venue(
        float(HALF_L + rng.uniform(5.5, 8.5)), float(HALF_D + rng.uniform(3.5, 6.0)),
        float(rng.uniform(1.0, 2.5)), float(rng.uniform(5.0, 12.0)), float(rng.uniform(25, 38)),
        tuple(float(c) * rng.uniform(0.85, 1.15) for c in walls[rng.integers(len(walls))]),
        tuple(float(c) for c in skies[rng.integers(len(skies))]), int(rng.integers(2**31)),
    )


def random_scene(rng: np.random.Generator, *, player: bool = True) -> CourtScene:
    """A random instant: the sun 30-65 degrees high from any side, often a stand's soft
    shadow across part of the court, uneven floodlight, and (if ``player``) a player where
    players stand (:func:`random_player`)."""
    elevation = np.radians(rng.uniform(30.0, 65.0))
    azimuth = rng.uniform(0.0, 2.0 * np.pi)
    sun = (float(np.cos(elevation) * np.cos(azimuth)), float(np.cos(elevation) * np.sin(azimuth)),
           float(np.sin(elevation)))
    edge = None
    if rng.uniform() < 0.7:
        # The edge runs roughly along or across the court, somewhere over it.
        theta = rng.choice([0.0, np.pi / 2, np.pi, 3 * np.pi / 2]) + rng.normal(0.0, 0.25)
        n = (float(np.cos(theta)), float(np.sin(theta)))
        reach = HALF_L if abs(n[0]) > abs(n[1]) else HALF_D
        edge = (n[0], n[1], float(rng.uniform(0.2, 1.0) * reach), float(rng.uniform(0.3, 1.5)))
    return CourtScene(
        random_venue(rng), sun, float(rng.uniform(0.4, 0.65)), edge,
        float(rng.uniform(0.05, 0.18)), int(rng.integers(2**31)),
        random_player(rng) if player else None,
    )
