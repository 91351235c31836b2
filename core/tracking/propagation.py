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

from .physics import DEFAULT_BALL, GRAVITY, BallParams

RK4_STEP = 16.0e-3
"""Largest RK4 step, s. Drag changes the velocity on a ~2 s scale: over 0.8 s of a 50 m/s
ball spinning at 600 rad/s, the positions read off the grid stay within 0.05 micrometre of
an adaptive integration at 1e-12 tolerance (8 ms: 0.003, 32 ms: 0.9 micrometre). All rows
of a batch share one grid, so a finite-difference Jacobian never sees the step change."""


class _Rates:
    """d/dt of states ``y`` (B, 6), ``[position, velocity]``, for fixed spins ``w`` (B, 3)
    and drag scales ``cd`` (B,): the velocity and :func:`physics.acceleration`.

    The same terms as :func:`physics.acceleration`, with everything that does not change
    along the flight (the drag factor, the spin's cross-product matrix and its lift term)
    worked out once: the integrator calls it four times a step over small batches, where
    numpy's per-call overhead is the cost.
    """

    def __init__(self, w: np.ndarray, cd: np.ndarray, params: BallParams) -> None:
        k = params.k_aero
        w = np.asarray(w, float)
        self.drag = (k * params.drag_cd * np.asarray(cd, float))[:, None]     # (B, 1)
        self.lift = k * params.lift_scale * params.radius
        self.spin_r2 = 2.0 * params.radius * np.sqrt(np.sum(w * w, axis=1))[:, None]
        skew = np.zeros((w.shape[0], 3, 3))     # skew @ v = w x v
        skew[:, 0, 1], skew[:, 0, 2] = -w[:, 2], w[:, 1]
        skew[:, 1, 0], skew[:, 1, 2] = w[:, 2], -w[:, 0]
        skew[:, 2, 0], skew[:, 2, 1] = -w[:, 1], w[:, 0]
        self.skew = skew

    def __call__(self, y: np.ndarray) -> np.ndarray:
        out = np.empty_like(y)
        v = y[:, 3:]
        out[:, :3] = v
        speed = np.sqrt(np.einsum("ij,ij->i", v, v))[:, None]
        lift = (self.lift * speed) / np.maximum(speed + self.spin_r2, 1e-12)
        a = out[:, 3:]
        np.multiply(np.matmul(self.skew, v[:, :, None])[:, :, 0], lift, out=a)
        a -= (self.drag * speed) * v
        a[:, 2] -= GRAVITY
        return out


def _rk4_grid(y0, w, cd, n, h, params):
    """RK4 from y0 (B, 6) over ``n`` steps of ``h`` (either sign): the states and their
    rates at the n + 1 nodes, each (B, n + 1, 6)."""
    rate = _Rates(w, cd, params)
    ys = np.empty((y0.shape[0], n + 1, 6))
    rates = np.empty_like(ys)
    y = np.array(y0, dtype=float)
    h2, h6 = 0.5 * h, h / 6.0
    for j in range(n):
        k1 = rate(y)
        k2 = rate(y + h2 * k1)
        k3 = rate(y + h2 * k2)
        k4 = rate(y + h * k3)
        ys[:, j], rates[:, j] = y, k1
        y = y + h6 * (k1 + 2.0 * (k2 + k3) + k4)
    ys[:, n], rates[:, n] = y, rate(y)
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
