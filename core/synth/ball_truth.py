"""The benchmark's truth: a tennis ball's flight and bounce, by physics that the tracker does
not fit.

The tracker fits :mod:`courtside.core.tracking.physics` (constant drag, constant spin, an
instantaneous rigid-ball bounce). Judging it on rallies drawn from that same model would be the
"inverse crime": the model error would be zero by construction. The truth shares no code with
it and differs from it in each part:

- the flight (:mod:`.ball_air`): drag that depends on the Reynolds number and the spin,
  Stepanek's lift, spin that decays under the air's torque, wind, standard gravity;
- the bounce (:mod:`.ball_contact`): a finite contact with a Hertz-like normal force, during
  which the ball slides and grips (Cross 2002), its centre coming down as it is compressed;
- the integration: ``solve_ivp`` with DOP853 (8th order), ``rtol = 1e-10``, ``atol = 1e-12``
  and dense output; every flight ends on the ground-contact event, every bounce phase on its
  own events.

Court frame as in docs/design.md: x along the court, y across, z up, metres, seconds, rad/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .ball_air import (
    DEFAULT_TRUE_BALL,
    STANDARD_GRAVITY,
    TrueBall,
    TrueWind,
    air_accelerations,
    as_finite_vector3,
    drag_coefficient,
    lift_coefficient,
    reynolds_number,
    spin_decay_rate,
)
from .ball_contact import TrueCourt, TrueSegment, integrate_contact

__all__ = [
    "ATOL",
    "DEFAULT_TRUE_BALL",
    "DEFAULT_TRUE_COURT",
    "RTOL",
    "STANDARD_GRAVITY",
    "TrueBall",
    "TrueBounce",
    "TrueCourt",
    "TrueSegment",
    "TrueShot",
    "TrueWind",
    "air_accelerations",
    "drag_coefficient",
    "lift_coefficient",
    "reynolds_number",
    "simulate_true_shot",
    "spin_decay_rate",
    "true_footprint_margin",
]

RTOL, ATOL = 1e-10, 1e-12
"""The integration tolerances of the truth."""
DEFAULT_TRUE_COURT = TrueCourt()
"""An acrylic hard court."""


@dataclass(frozen=True)
class TrueBounce:
    """One true bounce, from first touch to lift-off.

    Attributes
    ----------
    t, t_end : float
        First touch (the centre at ``z = radius``, as ``physics.BounceEvent.t``) and lift-off
        (the normal force back to zero), s.
    xy, xy_mid, xy_end : ndarray, shape (2,)
        Ball centre x, y at the first touch (comparable to ``physics.BounceEvent.xy``), at the
        largest compression and at lift-off.
    t_mid : float
        Time of the largest compression, s.
    v_in, v_out, w_in, w_out : ndarray, shape (3,)
        Centre velocity and spin at the first touch and at lift-off.
    max_compression_m : float
        How far the centre came below ``radius``.
    skid_m : float
        Distance the ball's surface slid over the court.
    gripped : bool
        Whether the contact point came to rest on the court at some time.
    """

    t: float
    t_end: float
    xy: np.ndarray
    xy_mid: np.ndarray
    xy_end: np.ndarray
    t_mid: float
    v_in: np.ndarray
    v_out: np.ndarray
    w_in: np.ndarray
    w_out: np.ndarray
    max_compression_m: float
    skid_m: float
    gripped: bool

    @property
    def contact_time_s(self) -> float:
        return self.t_end - self.t

    @property
    def vertical_cor(self) -> float:
        """``-v_out_z / v_in_z``."""
        return float(-self.v_out[2] / self.v_in[2])


@dataclass(frozen=True)
class TrueShot:
    """A true shot: flights and bounces, with dense output over its whole span.

    Duck-type compatible with ``physics.Shot`` for ``t_start``, ``t_end``, ``bounces`` (``t``,
    ``xy``, ``v_in``, ``v_out``, ``w_in``, ``w_out``), ``spins``, ``positions`` and
    ``velocities``.

    Attributes
    ----------
    t_start, t_end : float
        Span covered, s: from the launch to the duration's end, to the first touch after the
        last allowed bounce, or to the lift-off of a bounce under way when the duration ended
        or too weak to leave the court again (the ball rolls from there).
    bounces : tuple of TrueBounce
    segments : tuple of TrueSegment
        The flights and the bounces' slide and grip phases, in time order.
    spins : tuple of ndarray, shape (3,)
        The spin at the start of each flight (``spins[0]`` is the launch spin); the spin
        decays during a flight, see :meth:`angular_velocities`.
    """

    t_start: float
    t_end: float
    bounces: tuple[TrueBounce, ...]
    segments: tuple[TrueSegment, ...]
    spins: tuple[np.ndarray, ...]

    def states(self, t) -> tuple[np.ndarray, np.ndarray]:
        """States ``[x, y, z, vx, vy, vz, wx, wy, wz]`` at times ``t`` (N,): shape (N, 9), and
        whether each time falls in a bounce, shape (N,)."""
        t = np.asarray(t, dtype=float).reshape(-1)
        if t.size and (not np.all(np.isfinite(t)) or t.min() < self.t_start - 1e-12
                       or t.max() > self.t_end + 1e-12):
            raise ValueError(
                f"times must lie in the shot's span [{self.t_start:.4f}, {self.t_end:.4f}] s")
        starts = np.array([s.t_start for s in self.segments])
        idx = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.segments) - 1)
        out = np.empty((t.size, 9))
        contact = np.zeros(t.size, dtype=bool)
        for i in np.unique(idx):
            m = idx == i
            seg = self.segments[i]
            out[m] = seg.solution(t[m])[:9].T
            contact[m] = seg.kind != "flight"
        return out, contact

    def positions(self, t) -> np.ndarray:
        """Ball centre at times ``t`` (N,), shape (N, 3); during a bounce the compressed
        ball's centre, ``z = radius - d``."""
        return self.states(t)[0][:, :3]

    def velocities(self, t) -> np.ndarray:
        """Ball centre velocity at times ``t`` (N,), shape (N, 3)."""
        return self.states(t)[0][:, 3:6]

    def angular_velocities(self, t) -> np.ndarray:
        """Spin (rad/s) at times ``t`` (N,), shape (N, 3)."""
        return self.states(t)[0][:, 6:9]

    def in_contact(self, t) -> np.ndarray:
        """Whether the ball touches the court at times ``t`` (N,), shape (N,)."""
        return self.states(t)[1]


def simulate_true_shot(
    p0,
    v0,
    w0,
    duration: float,
    *,
    ball: TrueBall = DEFAULT_TRUE_BALL,
    court: TrueCourt = DEFAULT_TRUE_COURT,
    wind_mps: TrueWind | tuple[float, float, float] | np.ndarray = (0.0, 0.0, 0.0),
    n_bounces_max: int = 2,
    t0: float = 0.0,
    rtol: float = RTOL,
    atol: float = ATOL,
) -> TrueShot:
    """Simulate a true shot from ``t0`` for ``duration`` seconds, bouncing up to
    ``n_bounces_max`` times.

    Parameters
    ----------
    p0, v0, w0 : array_like, shape (3,)
        Centre position (m, ``z >= radius``), velocity (m/s) and spin (rad/s) at ``t0``.
    duration : float
        Seconds to simulate, > 0.
    ball : TrueBall
    court : TrueCourt
    wind_mps : TrueWind or array_like, shape (3,)
        The wind; a vector is a steady wind.
    n_bounces_max : int
        Bounces allowed; the shot ends at the first touch after the last one.
    t0 : float
        Launch time, s.
    rtol, atol : float
        DOP853 tolerances.

    Returns
    -------
    TrueShot

    Raises
    ------
    ValueError
        A non-finite or mis-shaped input, a non-positive duration, a start below the court, or
        an impact too hard for the contact model.
    """
    p, v, w = (as_finite_vector3(a, name) for a, name in ((p0, "p0"), (v0, "v0"), (w0, "w0")))
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be a positive number of seconds, got {duration}")
    if not np.isfinite(t0):
        raise ValueError(f"t0 must be finite, got {t0}")
    if int(n_bounces_max) != n_bounces_max or n_bounces_max < 0:
        raise ValueError(f"n_bounces_max must be an integer >= 0, got {n_bounces_max}")
    if not (0 < rtol < 1e-3 and 0 < atol < 1e-3):
        raise ValueError(f"rtol and atol must lie in (0, 1e-3), got {rtol}, {atol}")
    wind = wind_mps if isinstance(wind_mps, TrueWind) else TrueWind(mean_mps=tuple(wind_mps))
    r = ball.radius
    if p[2] < r:
        raise ValueError(f"the ball starts below the court: z = {p[2]:.4f} m < radius {r} m")

    def free_motion(t, vel, spin):
        return air_accelerations(t, vel, spin, ball, wind)

    def flight_rhs(t, y):
        a, w_dot = free_motion(t, y[3:6], y[6:9])
        return np.concatenate([y[3:6], a, w_dot])

    def ground(_t, y):
        return y[2] - r

    ground.terminal, ground.direction = True, -1

    t_stop = float(t0) + float(duration)
    t, y = float(t0), np.concatenate([p, v, w])
    segments: list[TrueSegment] = []
    spins: list[np.ndarray] = []
    bounces: list[TrueBounce] = []
    while True:
        touching = y[2] - r <= 1e-12 and y[5] < 0
        if not touching:
            sol = solve_ivp(flight_rhs, (t, t_stop), y, method="DOP853", rtol=rtol, atol=atol,
                            dense_output=True, events=ground)
            if sol.status < 0:
                raise RuntimeError(f"the flight integration failed: {sol.message}")
            segments.append(TrueSegment(t, float(sol.t[-1]), "flight", sol.sol))
            spins.append(y[6:9].copy())
            if not sol.t_events[0].size:
                break
            t, y = float(sol.t_events[0][0]), sol.y_events[0][0].copy()
        if len(bounces) >= n_bounces_max or y[5] > -1e-2:  # the last bounce, or it rolls
            break
        c = integrate_contact(t, y[:3], y[3:6], y[6:9], mass=ball.mass, radius=r,
                              inertia_factor=ball.inertia_factor, court=court,
                              free_motion=free_motion, rtol=rtol, atol=atol)
        segments.extend(c.phases)
        bounces.append(TrueBounce(
            t=c.t_touch, t_end=c.t_lift, xy=y[:2].copy(), xy_mid=c.position_max_compression[:2],
            xy_end=c.position_lift[:2], t_mid=c.t_max_compression, v_in=y[3:6].copy(),
            v_out=c.velocity_lift, w_in=y[6:9].copy(), w_out=c.spin_lift,
            max_compression_m=float(r - c.position_max_compression[2]), skid_m=c.skid_m,
            gripped=c.gripped))
        t = c.t_lift
        y = np.concatenate([c.position_lift, c.velocity_lift, c.spin_lift])
        # The ball lifts off still compressed (z < r). One that would not rise 1 mm above
        # z = r again no longer bounces (nor touches again as a sphere): it rolls, and the
        # shot ends here.
        apex = y[2] + y[5] ** 2 / (2.0 * STANDARD_GRAVITY)
        if t >= t_stop or apex < r + 1e-3:
            break
    if not segments:  # started touching the court and allowed no bounce
        raise ValueError("the shot starts on the court moving down and allows no bounce")
    return TrueShot(float(t0), segments[-1].t_end, tuple(bounces), tuple(segments),
                    tuple(spins))


def true_footprint_margin(shot: TrueShot, bounce: int = 0, *, line_set: str = "singles",
                          serve_box: str | None = None, radius: float = DEFAULT_TRUE_BALL.radius,
                          samples: int = 400) -> tuple[float, str, float]:
    """The true call of a bounce: its footprint is every contact patch from the first touch
    to the lift-off, each the chord ``sqrt(2 R d - d^2)`` of the sphere pressed ``d`` into
    the court under the centre; the ball is IN when any patch touches the line, so the
    margin is the largest of the patches' margins (``signed_margin``, positive inside).

    Returns
    -------
    margin_m : float
    line : str
        The deciding line.
    largest_patch_m : float
        The radius of the largest patch.
    """
    from ..court.model import signed_margins

    b = shot.bounces[bounce]
    t = np.linspace(b.t, b.t_end, samples)
    st = shot.states(t)[0]
    d = np.clip(radius - st[:, 2], 0.0, radius)
    patch = np.sqrt(np.maximum(2.0 * radius * d - d * d, 0.0))
    margins, lines = signed_margins(st[:, :2], line_set, serve_box=serve_box,
                                    footprint_radius_m=patch)
    i = int(np.argmax(margins))
    return float(margins[i]), lines[i], float(patch.max())
