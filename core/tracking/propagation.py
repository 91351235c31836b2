"""Flight propagation for the trajectory fit: a fixed-step RK4 batched over many balls.

The model is :func:`courtside.core.tracking.physics.acceleration` (gravity, drag and Magnus
lift, the spin held constant) integrated from ``(p0, v0)`` at ``t0``. The integrator steps
over an even grid in one pass, forwards and backwards from ``t0``, reads the requested times
off it by cubic Hermite interpolation, and is vectorized over a batch of parameter vectors,
so the finite-difference Jacobian of a fit (:mod:`courtside.core.tracking.trajectory_fit`)
costs one batched integration.
"""

from __future__ import annotations

import numpy as np

from .physics import DEFAULT_BALL, BallParams, acceleration

RK4_STEP = 8.0e-3
"""Largest RK4 step, s. Drag changes the velocity on a ~2 s scale: over 0.8 s of a 50 m/s
ball spinning at 600 rad/s, the positions stay within 0.3 micrometre of a 0.2 ms
integration (4 ms: 0.01 micrometre, at twice the cost)."""


def _rate(y: np.ndarray, w: np.ndarray, cd: np.ndarray, params: BallParams) -> np.ndarray:
    """d/dt of states ``y`` (B, 6), ``[position, velocity]``, with spins ``w`` (B, 3) and
    drag scales ``cd`` (B,): the velocity and :func:`physics.acceleration`."""
    v = y[:, 3:]
    return np.concatenate([v, acceleration(v, w, params, drag_scale=cd)], axis=1)


def _rk4_grid(y0, w, cd, n, h, params):
    """RK4 from y0 (B, 6) over ``n`` steps of ``h`` (either sign): the states and their
    rates at the n + 1 nodes, each (B, n + 1, 6)."""
    ys = np.empty((y0.shape[0], n + 1, 6))
    rates = np.empty_like(ys)
    y = np.array(y0, dtype=float)
    for j in range(n):
        k1 = _rate(y, w, cd, params)
        k2 = _rate(y + 0.5 * h * k1, w, cd, params)
        k3 = _rate(y + 0.5 * h * k2, w, cd, params)
        k4 = _rate(y + h * k3, w, cd, params)
        ys[:, j], rates[:, j] = y, k1
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    ys[:, n], rates[:, n] = y, _rate(y, w, cd, params)
    return ys, rates


def _rk4_one_way(y0, w, cd, times, params, h_max):
    """Propagate states y0 (B, 6) from time 0 to the offsets ``times`` (M,), all of one
    sign, and return (B, M, 6).

    One RK4 pass over a grid of equal steps no longer than ``h_max`` that reaches the
    farthest time; each requested time is read off the grid by cubic Hermite interpolation
    of the states and their rates (velocity and acceleration) at the two nodes around it.
    Its error, ``h^4 / 384`` times the fourth derivative, is far below RK4's own (1e-9 m at
    4 ms), and the cost no longer grows with the number of times asked for (two cameras
    at staggered instants).
    """
    far = float(times[np.argmax(np.abs(times))]) if times.size else 0.0
    n = int(np.ceil(abs(far) / h_max - 1e-9))
    if n == 0:
        return np.broadcast_to(y0[:, None], (y0.shape[0], times.size, 6)).copy()
    h = far / n
    ys, rates = _rk4_grid(y0, w, cd, n, h, params)
    u = times / h                                   # position on the grid, in steps
    j = np.clip(np.floor(u).astype(int), 0, n - 1)
    s = (u - j)[None, :, None]
    h00 = 2 * s**3 - 3 * s**2 + 1
    h10 = s**3 - 2 * s**2 + s
    h01 = -2 * s**3 + 3 * s**2
    h11 = s**3 - s**2
    return (h00 * ys[:, j] + h10 * h * rates[:, j] + h01 * ys[:, j + 1]
            + h11 * h * rates[:, j + 1])


def propagate(
    p0: np.ndarray,
    v0: np.ndarray,
    w0: np.ndarray,
    t0: float,
    t: np.ndarray,
    params: BallParams = DEFAULT_BALL,
    *,
    drag_scale: np.ndarray | float = 1.0,
    h_max: float = RK4_STEP,
) -> np.ndarray:
    """Fixed-step RK4 flight from ``t0`` to every time in ``t``, batched over B balls.

    Parameters
    ----------
    p0, v0, w0 : ndarray, shape (B, 3) or (3,)
        Position, velocity and spin at ``t0``.
    t0 : float
    t : ndarray, shape (M,)
        Times, any order, before or after ``t0``.
    params : BallParams
    drag_scale : float or ndarray, shape (B,)
    h_max : float
        Largest step, s.

    Returns
    -------
    ndarray, shape (B, M, 6)
        ``[x, y, z, vx, vy, vz]`` at each time (no ground contact is applied).
    """
    p0 = np.atleast_2d(np.asarray(p0, float))
    v0 = np.atleast_2d(np.asarray(v0, float))
    b = max(p0.shape[0], v0.shape[0])
    y0 = np.concatenate([np.broadcast_to(p0, (b, 3)), np.broadcast_to(v0, (b, 3))], axis=1)
    w = np.broadcast_to(np.atleast_2d(np.asarray(w0, float)), (b, 3))
    cd = np.broadcast_to(np.asarray(drag_scale, float), (b,))
    dt = np.asarray(t, float).reshape(-1) - float(t0)
    out = np.empty((b, dt.size, 6))
    for sign in (1.0, -1.0):
        sel = np.flatnonzero(dt >= 0) if sign > 0 else np.flatnonzero(dt < 0)
        if sel.size:
            order = sel[np.argsort(sign * dt[sel])]
            out[:, order] = _rk4_one_way(y0, w, cd, dt[order], params, h_max)
    return out
