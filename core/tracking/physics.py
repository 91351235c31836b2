"""Tennis ball flight and bounce: gravity, aerodynamic drag, Magnus lift, rigid-ball bounce.

Court frame (see docs/design.md): x along the court, y across, z up, metres and seconds. The
ball's centre is at height ``z = radius`` when its bottom touches the ground.

Flight
------
The ball's acceleration is

    a = -g z_hat - (rho A C_D / 2m) |v| v + (rho A C_L / 2m) |v|^2 (w_hat x v_hat),

with ``A = pi r^2``. The lift coefficient follows the fit that Cross and Nathan report for
spinning sports balls (Nathan 2008, "The effect of spin on the flight of a baseball"; Cross,
"Physics of Baseball & Softball", ch. 7, also used for tennis balls by Goodwill, Chin & Haake
2004 for the range of spin parameters seen in play):

    C_L = 1 / (2 + v / (r |w|)) = S / (1 + 2 S),    S = r |w| / v,

which is linear in the spin parameter ``S`` for slow spin (``C_L ~ S``) and saturates at
1/2. We chose it over the linear ``C_L = 1.5 S`` because it stays bounded for heavily spun,
slow balls (a drop shot) and needs no constant beyond the ball's radius. Spin is held
constant during a flight (its decay, ~1 % per 0.1 s, is below what a line call can see).
Because the direction is ``w_hat x v_hat`` (a cross product of unit vectors, not itself
normalised), the lift scales with the sine of the angle between spin and velocity: spin about
the flight direction gives none.

Bounce
------
:func:`bounce` is the standard instantaneous rigid-ball impact with Coulomb friction
(Cross 2002, "Grip-slip behavior of a bouncing ball", Am. J. Phys. 70, 1093; Brody 1984).
See its docstring for the equations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import OdeSolution, solve_ivp

GRAVITY = 9.81
"""Gravitational acceleration, m/s^2."""
BALL_RADIUS = 0.0335
"""ITF ball radius, m (diameter 6.54-6.86 cm)."""
BALL_MASS = 0.0577
"""ITF ball mass, kg (56.0-59.4 g)."""
AIR_DENSITY = 1.21
"""Air density at 20 degC, sea level, kg/m^3."""
DRAG_CD = 0.55
"""Drag coefficient of a new tennis ball (Goodwill, Chin & Haake 2004: 0.5-0.6)."""
INERTIA_FACTOR = 0.55
"""``I = alpha m r^2`` of a tennis ball: a thick hollow shell (Cross 2002 uses 0.55)."""


@dataclass(frozen=True)
class BallParams:
    """Aerodynamic and mass properties of the ball.

    Attributes
    ----------
    drag_cd : float
        Drag coefficient C_D.
    lift_scale : float
        Multiplier of the Magnus lift coefficient model (1 = the Cross/Nathan fit).
    radius, mass, rho : float
        Ball radius (m), mass (kg), air density (kg/m^3).
    """

    drag_cd: float = DRAG_CD
    lift_scale: float = 1.0
    radius: float = BALL_RADIUS
    mass: float = BALL_MASS
    rho: float = AIR_DENSITY

    @property
    def k_aero(self) -> float:
        """``rho A / 2m``, 1/m: multiplies ``C |v|^2`` to give an acceleration."""
        return self.rho * np.pi * self.radius**2 / (2.0 * self.mass)


DEFAULT_BALL = BallParams()


def acceleration(
    v: np.ndarray,
    w: np.ndarray,
    params: BallParams = DEFAULT_BALL,
    *,
    drag_scale: np.ndarray | float = 1.0,
) -> np.ndarray:
    """Acceleration of a flying ball, vectorized over any leading dimensions.

    Parameters
    ----------
    v : ndarray, shape (..., 3)
        Velocity of the ball's centre, m/s.
    w : ndarray, shape (..., 3)
        Spin (angular velocity), rad/s; broadcast against ``v``.
    params : BallParams
    drag_scale : float or ndarray, shape (...)
        Multiplier of ``params.drag_cd`` (used by the trajectory fit).

    Returns
    -------
    ndarray, shape (..., 3)
        ``a = -g z_hat - k C_D |v| v + k C_L |v|^2 (w_hat x v_hat)``, ``k = rho A / 2m``.
    """
    v = np.asarray(v, dtype=float)
    w = np.asarray(w, dtype=float)
    if w.shape != v.shape:
        w = np.broadcast_to(w, v.shape)
    speed = _norm(v)
    spin = _norm(w)
    k = params.k_aero
    cd = params.drag_cd * np.asarray(drag_scale, dtype=float)[..., None]
    a = -k * cd * speed * v
    # k C_L |v|^2 (w x v) / (|w| |v|) with C_L = S / (1 + 2S), S = r|w|/|v|
    #   = k r |v| (w x v) / (|v| + 2 r |w|): finite as w -> 0 and as v -> 0.
    denom = np.maximum(speed + 2.0 * params.radius * spin, 1e-12)
    a = a + (k * params.lift_scale * params.radius) * _cross(w, v) * (speed / denom)
    a[..., 2] -= GRAVITY
    return a


# The trajectory fit integrates the flight over many small batches, so the two helpers
# below skip the generic overhead of np.linalg.norm and np.cross; they compute the same
# sums, products and differences in the same order, hence the same numbers.
def _norm(x: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis, kept: shape (..., 1)."""
    return np.sqrt(np.add.reduce(x * x, axis=-1, keepdims=True))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product over the last axis of two arrays of one shape (..., 3)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def lift_coefficient(speed: np.ndarray, spin: np.ndarray, radius: float = BALL_RADIUS):
    """Magnus lift coefficient ``C_L = 1 / (2 + v / (r |w|))``, zero without spin."""
    s = radius * np.asarray(spin, float) / np.maximum(np.asarray(speed, float), 1e-12)
    return s / (1.0 + 2.0 * s)


@dataclass(frozen=True)
class Flight:
    """One flight from ``t[0]`` until the sample times end or the ball reaches the ground.

    Attributes
    ----------
    t : ndarray, shape (N,)
        The requested sample times up to the contact (later ones are dropped).
    positions, velocities : ndarray, shape (N, 3)
        Ball centre position and velocity at ``t``.
    contact_time : float or None
        When the ball's bottom touched the ground (centre at ``z = radius``), if it did
        before the last requested time.
    contact_position, contact_velocity : ndarray, shape (3,), or None
        Centre position and velocity at the contact.
    """

    t: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    contact_time: float | None
    contact_position: np.ndarray | None
    contact_velocity: np.ndarray | None


def _rhs(params: BallParams, w: np.ndarray):
    def f(_t: float, y: np.ndarray) -> np.ndarray:
        return np.concatenate([y[3:], acceleration(y[3:], w, params)])

    return f


def _ground_event(radius: float):
    def hit(_t: float, y: np.ndarray) -> float:
        return y[2] - radius

    hit.terminal = True
    hit.direction = -1
    return hit


def _integrate(p0, v0, w0, t_start, t_stop, params, t_eval=None):
    y0 = np.concatenate([np.asarray(p0, float).reshape(3), np.asarray(v0, float).reshape(3)])
    return solve_ivp(
        _rhs(params, np.asarray(w0, float).reshape(3)), (t_start, t_stop), y0,
        method="RK45", rtol=1e-9, atol=1e-10, t_eval=t_eval, dense_output=True,
        events=_ground_event(params.radius),
    )


def simulate_flight(
    p0: np.ndarray,
    v0: np.ndarray,
    w0: np.ndarray,
    t: np.ndarray,
    params: BallParams = DEFAULT_BALL,
) -> Flight:
    """Integrate one flight (no bounce) with ``solve_ivp`` (RK45, rtol 1e-9).

    Parameters
    ----------
    p0, v0, w0 : ndarray, shape (3,)
        Centre position (m), velocity (m/s) and spin (rad/s) at ``t[0]``.
    t : ndarray, shape (N,)
        Increasing sample times, s.
    params : BallParams

    Returns
    -------
    Flight
        Samples up to the ground contact, and the contact event if there was one.
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    if t.size < 1 or np.any(np.diff(t) <= 0):
        raise ValueError("t must be a non-empty, strictly increasing array of times")
    if t.size == 1:
        y = np.concatenate([np.asarray(p0, float), np.asarray(v0, float)])
        return Flight(t, y[None, :3], y[None, 3:], None, None, None)
    sol = _integrate(p0, v0, w0, t[0], t[-1], params)
    t_end = sol.t[-1]
    hit = sol.t_events[0]
    keep = t[t <= t_end] if hit.size else t
    y = sol.sol(keep).T
    if hit.size:
        ye = sol.y_events[0][0]
        return Flight(keep, y[:, :3], y[:, 3:], float(hit[0]), ye[:3].copy(), ye[3:].copy())
    return Flight(keep, y[:, :3], y[:, 3:], None, None, None)


def bounce(
    v_in: np.ndarray,
    w_in: np.ndarray,
    *,
    e_z: float = 0.75,
    friction_mu: float = 0.6,
    radius: float = BALL_RADIUS,
    inertia_factor: float = INERTIA_FACTOR,
) -> tuple[np.ndarray, np.ndarray]:
    """Instantaneous bounce of a rigid ball on flat ground with Coulomb friction.

    The contact point is ``-r z_hat`` from the centre; its horizontal slip velocity is

        s = v_h + (w x (-r z_hat))_h = (v_x - r w_y, v_y + r w_x).

    The normal impulse (per unit mass) is ``J_n = (1 + e_z) |v_z|`` so ``v_z' = -e_z v_z``.
    A horizontal impulse ``J`` (per unit mass) at the contact changes the centre velocity by
    ``J`` and the spin by ``(r_c x J) / (alpha r^2)``, which changes the slip by
    ``J (1 + 1/alpha)`` (``I = alpha m r^2``). The ball *grips* (leaves rolling, ``s' = 0``)
    when the impulse that stops the slip, ``J_roll = -s alpha / (1 + alpha)``, is within the
    friction cone ``|J_roll| <= mu J_n``; otherwise it *slides* throughout and
    ``J = -mu J_n s / |s|`` (Cross 2002, Am. J. Phys. 70, 1093; Brody 1984). Spin about the
    vertical is unchanged (no torque about z for a point contact).

    Parameters
    ----------
    v_in, w_in : ndarray, shape (3,)
        Centre velocity (m/s, ``v_z < 0``) and spin (rad/s) just before the contact.
    e_z : float
        Vertical coefficient of restitution.
    friction_mu : float
        Coulomb friction coefficient of ball on court.
    radius : float
    inertia_factor : float
        ``alpha`` in ``I = alpha m r^2``.

    Returns
    -------
    v_out, w_out : ndarray, shape (3,)
    """
    v = np.asarray(v_in, dtype=float).reshape(3)
    w = np.asarray(w_in, dtype=float).reshape(3)
    if v[2] >= 0:
        raise ValueError(f"the ball must be moving down to bounce, got v_z = {v[2]:.3g} m/s")
    r, alpha = float(radius), float(inertia_factor)
    jn = (1.0 + e_z) * -v[2]
    slip = np.array([v[0] - r * w[1], v[1] + r * w[0]])
    j_roll = -slip * alpha / (1.0 + alpha)
    limit = friction_mu * jn
    norm_roll = float(np.linalg.norm(j_roll))
    j = j_roll if norm_roll <= limit else j_roll * (limit / norm_roll)
    v_out = np.array([v[0] + j[0], v[1] + j[1], -e_z * v[2]])
    # r_c x J with r_c = (0, 0, -r): (r J_y, -r J_x, 0); dw = that / (alpha r^2)
    w_out = w + np.array([j[1], -j[0], 0.0]) / (alpha * r)
    return v_out, w_out


@dataclass(frozen=True)
class BounceEvent:
    """One bounce of a simulated shot.

    Attributes
    ----------
    t : float
        Contact time, s.
    xy : ndarray, shape (2,)
        Ball centre x, y at the contact (the centre is then at ``z = radius``).
    v_in, v_out, w_in, w_out : ndarray, shape (3,)
        Velocity and spin just before and just after.
    """

    t: float
    xy: np.ndarray
    v_in: np.ndarray
    v_out: np.ndarray
    w_in: np.ndarray
    w_out: np.ndarray


@dataclass(frozen=True)
class Shot:
    """A simulated shot: flights joined by bounces, with dense output.

    Attributes
    ----------
    t_start, t_end : float
        Time span covered, s (``t_end`` is the duration's end, or the contact after the
        last allowed bounce).
    bounces : tuple of BounceEvent
    segments : tuple of (t_a, t_b, OdeSolution)
        Each flight's time span and its dense interpolant of ``[x, y, z, vx, vy, vz]``.
    spins : tuple of ndarray
        The (constant) spin of each flight.
    """

    t_start: float
    t_end: float
    bounces: tuple[BounceEvent, ...]
    segments: tuple[tuple[float, float, OdeSolution], ...]
    spins: tuple[np.ndarray, ...]

    def _states(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float).reshape(-1)
        if t.size and (t.min() < self.t_start - 1e-12 or t.max() > self.t_end + 1e-12):
            raise ValueError(
                f"times must lie in the shot's span [{self.t_start:.4f}, {self.t_end:.4f}] s"
            )
        starts = np.array([s[0] for s in self.segments])
        idx = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.segments) - 1)
        out = np.empty((t.size, 6))
        for i in np.unique(idx):
            m = idx == i
            out[m] = self.segments[i][2](t[m]).T
        return out

    def positions(self, t: np.ndarray) -> np.ndarray:
        """Ball centre positions at times ``t`` (N,), shape (N, 3)."""
        return self._states(t)[:, :3]

    def velocities(self, t: np.ndarray) -> np.ndarray:
        """Ball centre velocities at times ``t`` (N,), shape (N, 3)."""
        return self._states(t)[:, 3:]


def simulate_shot(
    p0: np.ndarray,
    v0: np.ndarray,
    w0: np.ndarray,
    duration: float,
    *,
    n_bounces_max: int = 2,
    params: BallParams = DEFAULT_BALL,
    e_z: float = 0.75,
    friction_mu: float = 0.6,
    t0: float = 0.0,
) -> Shot:
    """Simulate a shot from ``t0`` for ``duration`` seconds, bouncing up to ``n_bounces_max``.

    Parameters
    ----------
    p0, v0, w0 : ndarray, shape (3,)
        Centre position, velocity and spin at ``t0``.
    duration : float
        Seconds to simulate.
    n_bounces_max : int
        Bounces allowed; the shot ends at the ground contact after the last one.
    params : BallParams
    e_z, friction_mu : float
        Bounce model parameters, see :func:`bounce`.
    t0 : float
        Start time, s.

    Returns
    -------
    Shot
    """
    if duration <= 0:
        raise ValueError(f"duration must be positive, got {duration}")
    t_stop = t0 + float(duration)
    p = np.asarray(p0, float).reshape(3).copy()
    v = np.asarray(v0, float).reshape(3).copy()
    w = np.asarray(w0, float).reshape(3).copy()
    t_a = float(t0)
    segments: list[tuple[float, float, OdeSolution]] = []
    spins: list[np.ndarray] = []
    bounces: list[BounceEvent] = []
    while True:
        sol = _integrate(p, v, w, t_a, t_stop, params)
        t_b = float(sol.t[-1])
        segments.append((t_a, t_b, sol.sol))
        spins.append(w.copy())
        if not sol.t_events[0].size or len(bounces) >= n_bounces_max:
            break
        ye = sol.y_events[0][0]
        v_in = ye[3:].copy()
        if v_in[2] > -1e-3:  # the ball has stopped bouncing: it rolls; end here
            break
        v_out, w_out = bounce(v_in, w, e_z=e_z, friction_mu=friction_mu, radius=params.radius)
        bounces.append(BounceEvent(t_b, ye[:2].copy(), v_in, v_out, w.copy(), w_out))
        p = np.array([ye[0], ye[1], params.radius])
        v, w, t_a = v_out, w_out, t_b
        if t_a >= t_stop:
            break
    return Shot(float(t0), segments[-1][1], tuple(bounces), tuple(segments), tuple(spins))
