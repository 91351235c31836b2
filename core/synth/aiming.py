"""Aiming a rendered shot: the launch direction that makes its first bounce land on a target.

A shooting method on the flight model (:func:`courtside.core.tracking.physics.simulate_shot`): the
azimuth and elevation of the launch velocity are solved by least squares so that the
first ground contact lies at the target, for a given launch point, speed and spin.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.optimize

from ..tracking.physics import Shot, simulate_shot


def aim(p0: np.ndarray, speed: float, spin: np.ndarray, target: np.ndarray, *,
        duration: float = 3.0, simulate: Callable[..., Any] | None = None
        ) -> tuple[Shot, float]:
    """Launch direction that puts the first bounce at ``target``.

    Parameters
    ----------
    p0 : ndarray, shape (3,)
        Launch point (ball centre), court frame, m.
    speed : float
        Launch speed, m/s.
    spin : ndarray, shape (3,)
        Spin vector, rad/s.
    target : ndarray, shape (2,)
        Where the ball centre should be at the first ground contact, court frame, m.
    duration : float
        Seconds simulated for each trial shot.
    simulate : callable, optional
        ``simulate(p0, v0, spin, duration)`` returning a shot with ``bounces`` (each with
        ``xy``): another flight model to aim with, such as the benchmarks' truth
        (:func:`courtside.core.synth.ball_truth.simulate_true_shot`). It starts from the
        direction aimed with the flight model.

    Returns
    -------
    shot : Shot
        The aimed shot (one bounce at most), from ``t = 0``.
    miss_m : float
        Distance of its first bounce from ``target``, m (10+ when no trial bounced).
    """
    p0 = np.asarray(p0, dtype=float).reshape(3)
    target = np.asarray(target, dtype=float).reshape(2)
    d = target - p0[:2]
    az0 = np.arctan2(d[1], d[0])

    def model(p, v, w, dur):
        return simulate_shot(p, v, w, dur, n_bounces_max=1)

    def first_bounce(x, sim):
        az, el = x
        v0 = speed * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        shot = sim(p0, v0, spin, duration)
        if not shot.bounces:
            return np.array([10.0, 10.0]), shot
        return shot.bounces[0].xy - target, shot

    x0 = np.array([az0, 0.05])
    for sim in (model,) if simulate is None else (model, simulate):
        sol = scipy.optimize.least_squares(lambda x, sim=sim: first_bounce(x, sim)[0], x0,
                                           bounds=([-np.pi, -0.6], [np.pi, 0.8]), xtol=1e-10)
        x0 = sol.x
    err, shot = first_bounce(x0, model if simulate is None else simulate)
    return shot, float(np.linalg.norm(err))
