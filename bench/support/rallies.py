"""The rallies the tracking benchmarks render: a serve or a groundstroke aimed (by a shooting
method on the flight model) to bounce within 10 cm of a line of the near half."""

from __future__ import annotations

import numpy as np

from courtside.core.court.model import HALF_LENGTH_M, HALF_SINGLES_M, SERVICE_LINE_FROM_NET_M
from courtside.core.synth.aiming import aim


def aimed_shot(rng: np.random.Generator, k: int, *, serve_speed=(40.0, 60.0),
               stroke_speed=(20.0, 38.0), spin=(80.0, 300.0), simulate=None):
    """Shot ``k``: every third a serve at the service line, the others a groundstroke at the
    baseline or a singles sideline, with topspin or slice; aimed with ``simulate`` when
    given (see :func:`courtside.core.synth.aiming.aim`).

    Returns
    -------
    shot : Shot
    miss : float
        How far the aimed bounce is from its target, metres.
    line : {"service", "baseline", "sideline"}
    top : bool
        Topspin (else slice).
    speed : float
        Launch speed, m/s.
    """
    serve = k % 3 == 0
    line = "service" if serve else ("baseline" if k % 3 == 1 else "sideline")
    offset = rng.uniform(-0.1, 0.1)
    if line == "baseline":
        target = np.array([-HALF_LENGTH_M + 0.03 + offset, rng.uniform(-3, 3)])
    elif line == "sideline":
        side = rng.choice([-1, 1])
        target = np.array([rng.uniform(-11, -6.5), side * (HALF_SINGLES_M - 0.03 + offset)])
    else:
        target = np.array([-SERVICE_LINE_FROM_NET_M + 0.03 + offset, rng.uniform(0.3, 3.8)])
    if serve:
        p0 = np.array([11.9, rng.uniform(-1.5, -0.3), 2.7])
        speed = rng.uniform(*serve_speed)
    else:
        p0 = np.array([rng.uniform(9, 12), rng.uniform(-3, 3), rng.uniform(0.6, 1.2)])
        speed = rng.uniform(*stroke_speed)
    top = rng.choice([True, False])
    mag = rng.uniform(*spin)
    d = target - p0[:2]
    horiz = np.array([d[0], d[1], 0.0]) / np.linalg.norm(d)
    axis = np.cross([0, 0, 1.0], horiz)  # topspin axis: w x v points down
    shot, miss = aim(p0, speed, (1 if top else -1) * mag * axis, target, simulate=simulate)
    return shot, miss, line, bool(top), speed
