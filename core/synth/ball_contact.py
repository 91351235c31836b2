"""The bounce of the truth simulator: a finite contact, integrated through time.

This is the ground truth the tracking benchmarks judge the tracker on. It is deliberately not
the instantaneous rigid-ball bounce that :mod:`courtside.core.tracking.physics` fits; no code is
shared with it.

Court frame: x, y on the ground, z up, metres and seconds. While the ball touches the ground it
is compressed by ``d = r - z`` (its centre comes down to ``z = r - d``); its contact point is
straight below the centre, at the lever arm ``z`` (Cross 2005, "Bounce of a spinning ball near
normal incidence", Am. J. Phys. 73, 914, uses the same reduced radius).

Normal force
------------
A Hertz-like spring with damping of the Hunt & Crossley kind (Hunt & Crossley 1975,
"Coefficient of restitution interpreted as damping in vibroimpact", J. Appl. Mech. 42, 440):

    N = sqrt(d) (k d + c d_dot),    d_dot = -v_z,    N >= 0.

With the elastic term ``k d^1.5`` and damping ``c d^q d_dot``, the restitution depends on the
impact speed only through ``v^(1 + 2 (q - 1.5) / 2.5)``; ``q = 1/2`` makes it fall slowly with
speed (as ``v^0.2``), as measured for tennis balls. The defaults give a vertical coefficient of
restitution of 0.77 at 5 m/s, 0.757 at 7.06 m/s (the ITF drop test from 2.54 m asks
0.73-0.76 off concrete), 0.74 at 10 m/s and 0.71 at 20 m/s, a contact of 4.9 ms to 3.7 ms
(Brody, Cross & Lindsey 2002, "The Physics and Technology of Tennis": 4-5 ms) and a largest
compression of 8 mm to 23 mm. Normal impacts beyond about 27 m/s (never seen on a court) would
flatten the ball past the model's validity and are refused. The ball leaves the ground when ``N``
returns to zero, a few millimetres before it has regained its shape.

Friction: slide, then grip
--------------------------
The contact point's slip velocity is
``s = v_h + (w x (-z z_hat))_h = (v_x - z w_y, v_y + z w_x)``.

- *Slide*: Coulomb friction ``F = -mu N s / |s|``.
- *Grip*: when the slip stops (falls to 1e-4 of its value at the touch, at least 0.1 mm/s: a
  slip that turns, from spin about the flight direction, spirals into zero), the bottom
  of the ball holds on to the court and the contact region deforms tangentially. We model that
  deformation ``xi`` (m) as a spring and a damper starting unstrained, ``F = -k_t xi - c_t s``
  with ``d xi / dt = s``: the ball then vibrates horizontally and the friction force reverses
  during the bounce, as Cross measured (Cross 2002, "Grip-slip behavior of a bouncing ball",
  Am. J. Phys. 70, 1093). When ``|F|`` reaches ``mu N`` the ball slides again. A slide whose
  slip turns by 30 degrees is restarted in the new direction.

The friction acts at the contact point: it changes the centre's velocity by ``F / m`` and the
spin by ``(-z z_hat) x F / I``. Spin about the vertical is left to the air (a point contact
exerts no torque about z). The air's forces and torques and gravity act throughout, through
``free_motion``. Each phase is integrated with DOP853 and ends on an event; the caller's
tolerances apply.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import OdeSolution, solve_ivp

from .ball_air import check_fields_finite_nonnegative

FreeMotion = Callable[[float, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
"""``free_motion(t, v, w) -> (dv/dt, dw/dt)``: gravity and the air, without the ground."""

MAX_CONTACT_S = 0.05
"""No contact lasts this long; reaching it means the contact model went wrong."""
DEEPEST_COMPRESSION = 0.9
"""Compression, as a fraction of the radius, beyond which the contact model is not valid."""
MAX_PHASES = 64
"""Slide and grip phases allowed in one bounce; past that the ball stays gripped to the end."""


@dataclass(frozen=True)
class TrueCourt:
    """How a ball bounces on one court: its normal law and its friction.

    Attributes
    ----------
    friction_mu : float
        Coefficient of sliding friction of ball on court (0.5-0.8 from fast to slow courts;
        0.6 for an acrylic hard court).
    normal_stiffness : float
        ``k`` of ``N = sqrt(d) (k d + c d_dot)``, N/m^1.5: the ball and the court in series.
    normal_damping : float
        ``c``, N s/m^1.5.
    tangential_stiffness : float
        ``k_t`` of the gripped contact region, N/m (its horizontal vibration then has a
        half-period of about 3.7 ms).
    tangential_damping : float
        ``c_t``, N s/m (about a tenth of critical damping).
    """

    friction_mu: float = 0.6
    normal_stiffness: float = 2.5e5
    normal_damping: float = 95.0
    tangential_stiffness: float = 1.5e4
    tangential_damping: float = 3.5

    def __post_init__(self) -> None:
        check_fields_finite_nonnegative(self)
        if self.normal_stiffness <= 0 or self.tangential_stiffness <= 0:
            raise ValueError("TrueCourt stiffnesses must be positive")

    def normal_force(self, compression: float, compression_rate: float) -> float:
        """``N = sqrt(d) (k d + c d_dot)`` (N), zero when the ball does not press the court."""
        d = max(float(compression), 0.0)
        return max(math.sqrt(d) * (self.normal_stiffness * d
                                   + self.normal_damping * float(compression_rate)), 0.0)


@dataclass(frozen=True)
class TrueSegment:
    """A stretch of the true motion: one flight, or one slide or grip phase of a bounce.

    Attributes
    ----------
    t_start, t_end : float
        Its time span, s.
    kind : {"flight", "slide", "grip"}
    solution : OdeSolution
        Dense interpolant of the state; its first 9 components are the centre position,
        velocity and spin ``[x, y, z, vx, vy, vz, wx, wy, wz]`` (a bounce's phases carry
        ``[xi_x, xi_y, skid]`` after them).
    """

    t_start: float
    t_end: float
    kind: str
    solution: OdeSolution


@dataclass(frozen=True)
class ContactResult:
    """One integrated bounce.

    Attributes
    ----------
    phases : tuple of TrueSegment
        The slide and grip phases in order.
    t_touch, t_lift : float
        First touch and lift-off (the normal force back to zero), s.
    position_lift, velocity_lift, spin_lift : ndarray, shape (3,)
        Centre position, velocity and spin at lift-off.
    t_max_compression : float
        When the compression was largest (the centre's vertical velocity crossed zero), s.
    position_max_compression : ndarray, shape (3,)
        The centre then.
    skid_m : float
        Distance the ball's surface slid over the court, ``integral of |s|`` over the slides.
    gripped : bool
        Whether the ball gripped at some time during the bounce.
    """

    phases: tuple[TrueSegment, ...]
    t_touch: float
    t_lift: float
    position_lift: np.ndarray
    velocity_lift: np.ndarray
    spin_lift: np.ndarray
    t_max_compression: float
    position_max_compression: np.ndarray
    skid_m: float
    gripped: bool


class _Contact:
    """The contact equations of motion for one ball on one court."""

    def __init__(self, mass: float, radius: float, inertia_factor: float, court: TrueCourt,
                 free_motion: FreeMotion) -> None:
        self.m, self.r = float(mass), float(radius)
        self.inertia = float(inertia_factor) * self.m * self.r**2
        self.court, self.free_motion = court, free_motion
        self.slip_floor = 0.0  # slip speed (m/s) below which a slide has stopped: see below

    @staticmethod
    def slip(y: np.ndarray) -> np.ndarray:
        """Horizontal velocity of the ball's surface at the contact point, shape (2,)."""
        z = y[2]
        return np.array([y[3] - z * y[7], y[4] + z * y[6]])

    def normal(self, y: np.ndarray) -> float:
        return self.court.normal_force(self.r - y[2], -y[5])

    def liftoff_sign(self, y: np.ndarray) -> float:
        """``k d + c d_dot``: the sign of the normal force while ``d > 0``."""
        return self.court.normal_stiffness * (self.r - y[2]) - self.court.normal_damping * y[5]

    def forces(self, y: np.ndarray, kind: str, direction: np.ndarray):
        """``(s_x, s_y, N, F_x, F_y)``: the slip (m/s), the normal force and the friction (N),
        as floats (this runs at every step of the integration)."""
        z = y[2]
        sx, sy = y[3] - z * y[7], y[4] + z * y[6]
        n = self.normal(y)
        c = self.court
        if kind == "grip":
            return (sx, sy, n, -c.tangential_stiffness * y[9] - c.tangential_damping * sx,
                    -c.tangential_stiffness * y[10] - c.tangential_damping * sy)
        # Coulomb along the slip; past the slip's zero (only in trial steps beyond the event
        # that ends the slide) the direction of the slide's start continues it smoothly.
        speed = math.hypot(sx, sy)
        if sx * direction[0] + sy * direction[1] > 0 and speed > 0:
            ux, uy = sx / speed, sy / speed
        else:
            ux, uy = direction
        return sx, sy, n, -c.friction_mu * n * ux, -c.friction_mu * n * uy

    def friction(self, y: np.ndarray, kind: str, direction: np.ndarray) -> np.ndarray:
        """Friction force on the ball, N, shape (2,)."""
        return np.array(self.forces(y, kind, direction)[3:])

    def rhs(self, kind: str, direction: np.ndarray):
        grip = kind == "grip"

        def f(t: float, y: np.ndarray) -> np.ndarray:
            v, w = y[3:6], y[6:9]
            a, w_dot = self.free_motion(t, v, w)
            sx, sy, n, fx, fy = self.forces(y, kind, direction)
            z = y[2]
            out = np.empty(12)
            out[0:3] = v
            out[3] = a[0] + fx / self.m
            out[4] = a[1] + fy / self.m
            out[5] = a[2] + n / self.m
            # (-z z_hat) x (F_x, F_y, 0) = (z F_y, -z F_x, 0)
            out[6] = w_dot[0] + z * fy / self.inertia
            out[7] = w_dot[1] - z * fx / self.inertia
            out[8] = w_dot[2]
            if grip:
                out[9], out[10], out[11] = sx, sy, 0.0
            else:
                out[9], out[10], out[11] = 0.0, 0.0, math.hypot(sx, sy)
            return out

        return f

    def events(self, kind: str, direction: np.ndarray) -> list:
        def lift_off(_t, y):
            return self.liftoff_sign(y)

        def too_deep(_t, y):
            return DEEPEST_COMPRESSION * self.r - (self.r - y[2])

        def deepest(_t, y):
            return y[5]

        lift_off.terminal, lift_off.direction = True, -1
        too_deep.terminal, too_deep.direction = True, -1
        deepest.terminal, deepest.direction = False, 1
        out = [lift_off, too_deep, deepest]
        if kind == "slide":
            def slip_stops(_t, y):
                return float(self.slip(y) @ direction) - self.slip_floor

            def slip_turns(_t, y):
                s = self.slip(y)
                return float(s @ direction) - np.cos(np.radians(30.0)) * np.hypot(s[0], s[1])

            slip_stops.terminal, slip_stops.direction = True, -1
            slip_turns.terminal, slip_turns.direction = True, -1
            out += [slip_stops, slip_turns]
        elif kind == "grip":
            def friction_limit(_t, y):
                fr = self.friction(y, "grip", direction)
                return (self.court.friction_mu * self.normal(y)) ** 2 - float(fr @ fr)

            friction_limit.terminal, friction_limit.direction = True, -1
            out.append(friction_limit)
        return out


def _unit(s: np.ndarray) -> np.ndarray:
    n = float(np.hypot(s[0], s[1]))
    return s / n if n > 0 else np.array([1.0, 0.0])


def integrate_contact(
    t_touch: float,
    position: np.ndarray,
    velocity: np.ndarray,
    spin: np.ndarray,
    *,
    mass: float,
    radius: float,
    inertia_factor: float,
    court: TrueCourt,
    free_motion: FreeMotion,
    rtol: float,
    atol: float,
) -> ContactResult:
    """Integrate one bounce from the first touch to the lift-off.

    Parameters
    ----------
    t_touch : float
        Time of the first touch (the centre at ``z = radius``, moving down), s.
    position, velocity, spin : ndarray, shape (3,)
        Centre position (m), velocity (m/s, ``v_z < 0``) and spin (rad/s) then.
    mass, radius, inertia_factor : float
        The ball: kg, m, and ``alpha`` of ``I = alpha m r^2``.
    court : TrueCourt
    free_motion : callable
        ``free_motion(t, v, w) -> (dv/dt, dw/dt)``, gravity and the air.
    rtol, atol : float
        DOP853 tolerances.

    Returns
    -------
    ContactResult

    Raises
    ------
    ValueError
        The ball would be flattened beyond ``DEEPEST_COMPRESSION`` of its radius.
    """
    dyn = _Contact(mass, radius, inertia_factor, court, free_motion)
    y = np.concatenate([np.asarray(position, float), np.asarray(velocity, float),
                        np.asarray(spin, float), np.zeros(3)])
    if y[5] >= 0:
        raise ValueError(f"the ball must be moving down to bounce, got v_z = {y[5]:.3g} m/s")
    # A slide ends (the ball grips) when its slip speed falls to 1e-4 of the slip at the touch
    # (1 mm/s at 10 m/s), not at exactly zero: with a slip that turns (spin about the flight
    # direction) the slip spirals into zero rather than crossing it.
    s0 = dyn.slip(y)
    dyn.slip_floor = 1e-4 * max(float(np.hypot(s0[0], s0[1])), 1.0)
    kind = "slide" if np.hypot(s0[0], s0[1]) > dyn.slip_floor else "grip"
    gripped = kind == "grip"
    t = float(t_touch)
    phases: list[TrueSegment] = []
    t_mid, p_mid = None, None
    fresh = True  # a grip starts unstrained, except when it goes on from a grip
    for n_phase in range(MAX_PHASES + 1):
        # Past MAX_PHASES (a chatter of slide and grip as the normal force fades), or when a
        # grip reaches the friction limit with the contact point at rest, the ball stays
        # gripped, without the friction limit, until it lifts off.
        final = n_phase == MAX_PHASES
        direction = np.zeros(2)
        if kind == "slide":
            s = dyn.slip(y)
            if np.hypot(s[0], s[1]) > dyn.slip_floor:
                direction = _unit(s)
            else:
                final = final or not fresh
                kind, gripped = "grip", True
        if final:
            kind, gripped = "grip", True
        if kind == "grip" and fresh:
            y[9:11] = 0.0
        events = dyn.events("final" if final else kind, direction)
        sol = solve_ivp(dyn.rhs(kind, direction), (t, t + MAX_CONTACT_S), y, method="DOP853",
                        rtol=rtol, atol=atol, dense_output=True, events=events)
        if sol.status < 0:
            raise RuntimeError(f"the contact integration failed: {sol.message}")
        t_end = float(sol.t[-1])
        if t_end > t:
            phases.append(TrueSegment(t, t_end, kind, sol.sol))
        if t_mid is None and sol.t_events[2].size:
            t_mid, p_mid = float(sol.t_events[2][0]), sol.y_events[2][0][:3].copy()
        y = sol.y[:, -1].copy()
        t = t_end
        if sol.t_events[0].size:
            break
        if sol.t_events[1].size:
            raise ValueError(
                f"an impact at {-velocity[2]:.1f} m/s would flatten the ball by more than "
                f"{DEEPEST_COMPRESSION:.0%} of its radius: the contact model does not hold there")
        if sol.status == 0:
            raise RuntimeError(f"the bounce did not end within {MAX_CONTACT_S} s")
        if kind == "slide":
            fresh = True
            if sol.t_events[3].size:
                kind, gripped = "grip", True
        else:
            kind, fresh = "slide", False
    if t_mid is None:  # lift-off before the centre turned: cannot happen with N > 0, kept safe
        t_mid, p_mid = t, y[:3].copy()
    return ContactResult(tuple(phases), float(t_touch), t, y[:3].copy(), y[3:6].copy(),
                         y[6:9].copy(), t_mid, p_mid, float(y[11]), gripped)
