"""Ball tracking: flight physics, trajectory fits and bounce location.

- :mod:`courtside.core.tracking.physics`: gravity, drag and Magnus flight, rigid-ball bounce, shots.
- :mod:`courtside.core.tracking.propagation`: the batched RK4 flight the fits integrate.
- :mod:`courtside.core.tracking.trajectory_fit`: least-squares fits of flight segments.
- :mod:`courtside.core.tracking.bounce_location`: the bounce point where the incoming and
  outgoing flights meet the ground.
"""

from .bounce_location import BounceEstimate, bounce_point
from .physics import (
    BALL_MASS,
    BALL_RADIUS,
    DEFAULT_BALL,
    GRAVITY,
    BallParams,
    BounceEvent,
    Flight,
    Shot,
    acceleration,
    bounce,
    lift_coefficient,
    simulate_flight,
    simulate_shot,
)
from .propagation import propagate
from .trajectory_fit import GroundContact, SegmentFit, fit_segment

__all__ = [
    "BALL_MASS",
    "BALL_RADIUS",
    "DEFAULT_BALL",
    "GRAVITY",
    "BallParams",
    "BounceEstimate",
    "BounceEvent",
    "Flight",
    "GroundContact",
    "SegmentFit",
    "Shot",
    "acceleration",
    "bounce",
    "bounce_point",
    "fit_segment",
    "lift_coefficient",
    "propagate",
    "simulate_flight",
    "simulate_shot",
]
