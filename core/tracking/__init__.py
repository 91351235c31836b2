"""Ball tracking: flight physics, trajectory fits and bounce location.

- :mod:`courtside.core.tracking.physics`: gravity, drag and Magnus flight, rigid-ball bounce, shots.
- :mod:`courtside.core.tracking.trajectory_fit`: least-squares fits of flight segments and the
bounce
  point where the incoming and outgoing flights meet the ground.
"""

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
from .trajectory_fit import (
    BounceEstimate,
    GroundContact,
    SegmentFit,
    bounce_point,
    fit_segment,
    propagate,
)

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
