"""The flight of the truth simulator's tennis ball: gravity, drag that depends on the speed and
the spin, Magnus lift, spin that decays, and wind.

Part of the benchmark's truth (:mod:`.ball_truth`), written apart from the flight model the
tracker fits (:mod:`courtside.core.tracking.physics`: constant drag, constant spin). Court frame
as in docs/design.md: x along the court, y across, z up, metres, seconds, rad/s.

With ``u = v - wind(t)`` the air-relative velocity, ``U = |u|``, ``A = pi r^2``,
``k = rho A / 2m`` and ``S = r |w_perp| / U`` the spin parameter of the spin component across
the flow,

    dv/dt = -g z_hat - k C_D(Re, S) U u + k C_L(S) U (w x u) / |w_perp|,
    dw/dt = -(k c_M U / alpha) w.

- **Drag** ``C_D = C_D0(Re) + dC_D(S)``, ``Re = rho U 2r / mu``. Wind-tunnel measurements of new
  tennis balls find 0.55-0.7, falling as the speed rises (the fuzz; Mehta & Pallis 2001,
  "Sports ball aerodynamics: effects of velocity, spin and surface roughness"; Goodwill, Chin &
  Haake 2004, J. Wind Eng. Ind. Aerodyn. 92, 935; Mehta, Alam & Subic 2008, Sports Technology
  1, 7). We take a smooth step in ``log Re`` from ``drag_low_speed`` to ``drag_high_speed``,
  ``C_D0 = C_hi + (C_lo - C_hi) / (1 + (Re / Re_c)^n)`` (0.62 at 5 m/s, 0.55 at 30 m/s, 0.52 at
  70 m/s), and Stepanek's spin term (Stepanek 1988, "The aerodynamics of tennis balls - the
  topspin lob", Am. J. Phys. 56, 138): ``dC_D = (S^2.5 / (22.503 S^2.5 + 4.196))^0.4``, i.e.
  ``[1 / (22.503 + 4.196 S^-2.5)]^0.4``. (Free-flight measurements, Cross & Lindsey 2014,
  Sports Eng. 17, 89, find a lower 0.51 without a clear trend: real balls differ.)
- **Lift** Stepanek's fit ``C_L = 1 / (2.022 + 0.981 / S)``, of the spin across the flow only.
- **Spin decay** The air's torque on the spinning ball, ``T = -1/2 rho A r C_M U^2 w_hat`` with
  ``C_M = c_M S`` (``c_M = spin_torque_slope``), gives the decay rate ``k c_M U / alpha``
  (``I = alpha m r^2``): proportional to the speed, as measured for spinning sports balls. No
  tennis measurement of ``c_M`` could be found; ``c_M = 0.15`` is our assumption, a time
  constant of 3.5 s at 30 m/s (2.8 % of the spin lost per 0.1 s), 7 s at 15 m/s.
- **Wind** A steady wind plus an optional smooth gust, :class:`TrueWind`, the same over the
  court.
- **Gravity** Standard gravity 9.80665 m/s^2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

STANDARD_GRAVITY = 9.80665
"""m/s^2."""


def check_fields_finite_nonnegative(obj) -> None:
    """Raise ValueError unless every field of the dataclass ``obj`` is a finite number >= 0."""
    for f in fields(obj):
        value = getattr(obj, f.name)
        if not np.isfinite(value) or value < 0:
            raise ValueError(f"{type(obj).__name__}.{f.name} must be a finite number >= 0, "
                             f"got {value}")


@dataclass(frozen=True)
class TrueBall:
    """The true ball and the air it flies in.

    Attributes
    ----------
    radius, mass : float
        m and kg (ITF: diameter 6.54-6.86 cm, mass 56.0-59.4 g).
    inertia_factor : float
        ``alpha`` of ``I = alpha m r^2``: 0.58 for a thick shell, ``2/5 (1 - q^5) / (1 - q^3)``
        with inner-to-outer radius ``q = 0.85`` (rubber and felt).
    air_density, air_viscosity : float
        kg/m^3 and Pa s (dry air at 20 degC, 1013 hPa).
    drag_low_speed, drag_high_speed : float
        ``C_D0`` of a non-spinning ball well below and well above ``drag_transition_reynolds``.
    drag_transition_reynolds : float
        Reynolds number half-way between the two (1e5 is 22 m/s).
    drag_transition_width : float
        Exponent ``n`` of the step in ``Re``: larger is sharper.
    lift_scale : float
        Multiplier of Stepanek's lift coefficient (shot-to-shot variation of real balls).
    spin_torque_slope : float
        ``c_M`` of the aerodynamic torque coefficient ``C_M = c_M S``.
    """

    radius: float = 0.0335
    mass: float = 0.0577
    inertia_factor: float = 0.58
    air_density: float = 1.204
    air_viscosity: float = 1.81e-5
    drag_low_speed: float = 0.63
    drag_high_speed: float = 0.508
    drag_transition_reynolds: float = 1.0e5
    drag_transition_width: float = 2.0
    lift_scale: float = 1.0
    spin_torque_slope: float = 0.15

    def __post_init__(self) -> None:
        check_fields_finite_nonnegative(self)
        for name in ("radius", "mass", "inertia_factor", "air_viscosity",
                     "drag_transition_reynolds", "drag_transition_width"):
            if getattr(self, name) <= 0:
                raise ValueError(f"TrueBall.{name} must be positive")

    @property
    def k_aero(self) -> float:
        """``rho A / 2m``, 1/m."""
        return self.air_density * np.pi * self.radius**2 / (2.0 * self.mass)


DEFAULT_TRUE_BALL = TrueBall()


def as_finite_vector3(value, name: str) -> np.ndarray:
    """``value`` as a float array of shape (3,); ValueError naming ``name`` if it is not 3
    finite numbers."""
    a = np.asarray(value, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    return a


@dataclass(frozen=True)
class TrueWind:
    """A steady wind with an optional smooth gust, the same over the whole court.

    ``wind(t) = mean + gust sin(2 pi t / gust_period + gust_phase)``, m/s.

    Attributes
    ----------
    mean_mps, gust_mps : tuple of 3 floats
    gust_period_s : float
    gust_phase_rad : float
    """

    mean_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gust_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gust_period_s: float = 3.0
    gust_phase_rad: float = 0.0

    def __post_init__(self) -> None:
        for name in ("mean_mps", "gust_mps"):
            value = tuple(float(x) for x in as_finite_vector3(getattr(self, name), name))
            object.__setattr__(self, name, value)
        if not (np.isfinite(self.gust_period_s) and self.gust_period_s > 0):
            raise ValueError(f"gust_period_s must be positive, got {self.gust_period_s}")
        if not np.isfinite(self.gust_phase_rad):
            raise ValueError(f"gust_phase_rad must be finite, got {self.gust_phase_rad}")

    def velocity(self, t: float) -> np.ndarray:
        """Wind velocity at time ``t``, shape (3,)."""
        phase = 2.0 * np.pi * t / self.gust_period_s + self.gust_phase_rad
        return np.asarray(self.mean_mps) + np.asarray(self.gust_mps) * np.sin(phase)


def reynolds_number(speed, ball: TrueBall = DEFAULT_TRUE_BALL):
    """``Re = rho U 2r / mu`` for an air speed ``U`` (m/s, scalar or array)."""
    return ball.air_density * speed * 2.0 * ball.radius / ball.air_viscosity


def drag_coefficient(speed, spin_parameter=0.0, ball: TrueBall = DEFAULT_TRUE_BALL):
    """``C_D = C_D0(Re) + (S^2.5 / (22.503 S^2.5 + 4.196))^0.4`` (Stepanek 1988's spin term).

    Parameters
    ----------
    speed : float or ndarray
        Air speed ``U``, m/s.
    spin_parameter : float or ndarray
        ``S = r |w_perp| / U``; broadcast against ``speed``.
    ball : TrueBall
    """
    re = reynolds_number(speed, ball) / ball.drag_transition_reynolds
    cd0 = ball.drag_high_speed + (ball.drag_low_speed - ball.drag_high_speed) / (
        1.0 + re**ball.drag_transition_width)
    s25 = spin_parameter ** 2.5
    return cd0 + (s25 / (22.503 * s25 + 4.196)) ** 0.4


def lift_coefficient(spin_parameter, ball: TrueBall = DEFAULT_TRUE_BALL):
    """Stepanek's ``C_L = 1 / (2.022 + 0.981 / S) = S / (2.022 S + 0.981)``, times
    ``ball.lift_scale``."""
    return ball.lift_scale * spin_parameter / (2.022 * spin_parameter + 0.981)


def spin_decay_rate(speed, ball: TrueBall = DEFAULT_TRUE_BALL):
    """``(1/|w|) d|w|/dt`` in flight, 1/s: ``k c_M U / alpha`` for an air speed ``U`` (m/s)."""
    return ball.k_aero * ball.spin_torque_slope * speed / ball.inertia_factor


def air_accelerations(t: float, v: np.ndarray, w: np.ndarray, ball: TrueBall = DEFAULT_TRUE_BALL,
                      wind: TrueWind | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Accelerations of a ball in flight: gravity, drag, Magnus lift and the spin's decay.

    Parameters
    ----------
    t : float
        Time, s (for the wind's gust).
    v, w : ndarray, shape (3,)
        Centre velocity (m/s) and spin (rad/s).
    ball : TrueBall
    wind : TrueWind or None
        None is still air.

    Returns
    -------
    dv_dt, dw_dt : ndarray, shape (3,)
        m/s^2 and rad/s^2.
    """
    ux, uy, uz = (np.asarray(v, float) - wind.velocity(t)) if wind is not None else v
    wx, wy, wz = w
    # plain floats: this runs at every step of every integration, np.cross would triple its cost
    speed = math.sqrt(ux * ux + uy * uy + uz * uz)
    k = ball.k_aero
    w_dot = -float(spin_decay_rate(speed, ball)) * np.asarray(w, float)
    a = np.array([0.0, 0.0, -STANDARD_GRAVITY])
    if speed > 0.0:
        along = (wx * ux + wy * uy + wz * uz) / (speed * speed)
        px, py, pz = wx - along * ux, wy - along * uy, wz - along * uz  # w_perp
        s = ball.radius * math.sqrt(px * px + py * py + pz * pz) / speed
        drag = k * float(drag_coefficient(speed, s, ball)) * speed
        # k C_L U (w x u) / |w_perp| with C_L = S / (2.022 S + 0.981), S = r |w_perp| / U
        lift = k * ball.lift_scale * ball.radius / (2.022 * s + 0.981)
        a[0] += -drag * ux + lift * (wy * uz - wz * uy)
        a[1] += -drag * uy + lift * (wz * ux - wx * uz)
        a[2] += -drag * uz + lift * (wx * uy - wy * ux)
    return a, w_dot
