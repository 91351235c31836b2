"""Fit the physics model to one flight segment of triangulated ball positions.

A segment is the stretch of a track between two ground contacts (or a racket hit). The
model is :func:`courtside.core.tracking.physics.acceleration` integrated from ``(p0, v0)`` at
the segment's first sample time (:func:`courtside.core.tracking.propagation.propagate`); the
unknowns are ``p0``, ``v0`` and optionally the spin ``w0`` and a drag scale
(``C_D = drag_scale * params.drag_cd``). We minimise the whitened residual
``L_i^-1 (x(t_i) - x_i)`` (``C_i = L_i L_i^T``) with ``scipy.optimize.least_squares``; the
propagation is batched over parameter vectors, so the finite-difference Jacobian costs one
batched integration. The parameter covariance is ``(J^T J)^-1`` of the whitened problem
(the measurement covariance is taken as known, not rescaled by the residual).

Spin about the flight direction makes no Magnus force, so a segment cannot see it: a fitted
spin is constrained perpendicular to the starting velocity (two coordinates in a fixed
basis ``spin_basis``), which removes that null direction from the problem.

A fitted flight reaches the ground where its centre is at ``z = radius``
(:meth:`SegmentFit.ground_contact`); :mod:`courtside.core.tracking.bounce_location` merges
the incoming and the outgoing flight's contacts into one bounce.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from .physics import DEFAULT_BALL, BallParams, acceleration
from .propagation import propagate

MAX_SPIN = 1000.0
"""Bound on each fitted spin coordinate, rad/s (a heavy topspin forehand: ~500 rad/s)."""


# --- results ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class GroundContact:
    """Where a fitted flight's centre reaches ``z = radius``.

    Attributes
    ----------
    t : float
        Contact time, s.
    xy : ndarray, shape (2,)
        Ball centre x, y at the contact, m.
    cov_xy : ndarray, shape (2, 2)
        Covariance of ``xy`` propagated from the fit's parameter covariance, m^2.
    var_t : float
        Variance of ``t``, s^2.
    """

    t: float
    xy: np.ndarray
    cov_xy: np.ndarray
    var_t: float


@dataclass(frozen=True)
class SegmentFit:
    """A fitted flight segment.

    Attributes
    ----------
    p0, v0, w0 : ndarray, shape (3,)
        Position, velocity and spin at ``t0`` (``w0`` is zero unless the spin was fitted).
    cov : ndarray, shape (k, k)
        Covariance of the fitted parameters, in the order ``p0, v0, [spin], [drag_scale]``
        where ``spin`` are the 2 coordinates of ``w0`` in ``spin_basis``.
    rms_m : float
        RMS of the 3D position residual, m.
    t0 : float
        Time of the first sample (``p0`` is the position then), s.
    model : str
        ``"drag"``, ``"drag+spin"``, ``"drag+cd"`` or ``"drag+spin+cd"``: what was fitted.
    t_end : float
        Time of the last sample, s.
    drag_scale : float
        Fitted (or fixed, 1.0) multiplier of ``params.drag_cd``.
    params : BallParams
    n_points : int
    spin_basis : ndarray, shape (2, 3), or None
        Orthonormal rows perpendicular to the starting velocity; ``w0 = c @ spin_basis``.
    """

    p0: np.ndarray
    v0: np.ndarray
    w0: np.ndarray
    cov: np.ndarray
    rms_m: float
    t0: float
    model: str
    t_end: float = 0.0
    drag_scale: float = 1.0
    params: BallParams = DEFAULT_BALL
    n_points: int = 0
    spin_basis: np.ndarray | None = None

    @property
    def theta(self) -> np.ndarray:
        """The fitted parameter vector, shape (k,)."""
        parts = [self.p0, self.v0]
        if "spin" in self.model:
            parts.append(self.spin_basis @ self.w0)
        if "cd" in self.model:
            parts.append([self.drag_scale])
        return np.concatenate(parts)

    def _states_for(self, thetas: np.ndarray, t: np.ndarray) -> np.ndarray:
        p0, v0, w0, cd = _unpack(thetas, self.model, self.w0, self.drag_scale,
                                 self.spin_basis)
        return propagate(p0, v0, w0, self.t0, t, self.params, drag_scale=cd)

    def position(self, t: np.ndarray | float) -> np.ndarray:
        """Fitted ball centre at times ``t``: shape (N, 3), or (3,) for a scalar time."""
        scalar = np.ndim(t) == 0
        pos = self._states_for(self.theta[None], np.atleast_1d(t))[0, :, :3]
        return pos[0] if scalar else pos

    def velocity(self, t: np.ndarray | float) -> np.ndarray:
        """Fitted ball velocity at times ``t``: shape (N, 3), or (3,) for a scalar time."""
        scalar = np.ndim(t) == 0
        vel = self._states_for(self.theta[None], np.atleast_1d(t))[0, :, 3:]
        return vel[0] if scalar else vel

    def ground_contact(
        self, radius: float | None = None, *, side: str = "auto", horizon_s: float = 1.0,
    ) -> GroundContact | None:
        """When and where the fitted ball's bottom reaches the ground (centre at ``radius``).

        Parameters
        ----------
        radius : float, optional
            Ball radius, m; ``params.radius`` by default.
        side : {"auto", "after", "before"}
            Search forward from the last sample (an incoming flight), backward from the
            first (an outgoing flight), or pick by the sign of the vertical velocity there.
        horizon_s : float
            How far to search, s.

        Returns
        -------
        GroundContact or None
            None when the fitted flight does not reach the ground within the horizon.
        """
        r = self.params.radius if radius is None else float(radius)
        if side == "auto":
            side = "after" if self.velocity(self.t_end)[2] < 0 else "before"
        if side not in ("after", "before"):
            raise ValueError(f"side must be 'auto', 'after' or 'before', got {side!r}")
        start = self.t_end if side == "after" else self.t0
        sign = 1.0 if side == "after" else -1.0
        t_c = self._crossing(start, sign * horizon_s, r)
        if t_c is None:
            return None
        if t_c == start:
            # The data already reach the ground at the end searched from: look inwards.
            t_c = self._crossing(start, -sign * (self.t_end - self.t0), r, upward=True)
            if t_c is None or t_c == start:
                return None
        return self._contact_uncertainty(t_c)

    def _crossing(self, start: float, span: float, r: float, *, upward: bool = False,
                  step: float = 5e-3) -> float | None:
        """The first time from ``start`` towards ``start + span`` at which the centre comes
        down to height ``r`` (with ``upward``: rises above it); ``start`` itself when it is
        already there; None when it never gets there. One integration over a grid of
        ``step``, then the root of the cubic Hermite interpolant of the bracketing step
        (exact ``z`` and ``vz`` at its ends), polished by a Newton step on the integrated
        flight."""
        y0 = self._states_for(self.theta[None], np.array([start]))[0, 0]
        n = max(int(np.ceil(abs(span) / step)), 1)
        grid = np.linspace(0.0, span, n + 1)
        st = propagate(y0[:3], y0[3:], self.w0, 0.0, grid, self.params,
                       drag_scale=self.drag_scale)[0]
        z = st[:, 2] - r
        below = np.flatnonzero(z > 0 if upward else z <= 0)
        if below.size == 0:
            return None
        i = int(below[0])
        if i == 0:
            return start
        h = grid[i] - grid[i - 1]
        z0, z1 = z[i - 1], z[i]
        d0, d1 = st[i - 1, 5] * h, st[i, 5] * h
        # Hermite cubic in s in [0, 1]: coefficients of s^3, s^2, s, 1.
        coef = [2 * z0 - 2 * z1 + d0 + d1, -3 * z0 + 3 * z1 - 2 * d0 - d1, d0, z0]
        roots = np.roots(coef)
        real = np.sort(roots[np.abs(roots.imag) < 1e-9].real)
        inside = real[(real >= -1e-9) & (real <= 1 + 1e-9)]
        s = float(inside[0]) if inside.size else float(z0 / (z0 - z1))
        t_c = start + grid[i - 1] + s * h
        y = self._states_for(self.theta[None], np.array([t_c]))[0, 0]
        if abs(y[5]) > 1e-6:
            t_c -= (y[2] - r) / y[5]
        return float(t_c)

    def _contact_uncertainty(self, t_c: float) -> GroundContact:
        theta = self.theta
        k = theta.size
        steps = _fd_steps(theta)
        thetas = np.vstack([theta, theta + np.diag(steps)])
        states = self._states_for(thetas, np.array([t_c]))[:, 0]  # (k+1, 6)
        pos, vel = states[0, :3], states[0, 3:]
        d_pos = (states[1:, :3] - pos) / steps[:, None]  # (k, 3): d x(t_c) / d theta
        # The contact time moves with the parameters: z(t_c(theta), theta) = r.
        dt_dtheta = -d_pos[:, 2] / vel[2]
        d_xy = d_pos[:, :2] + dt_dtheta[:, None] * vel[None, :2]  # (k, 2)
        cov_xy = d_xy.T @ self.cov[:k, :k] @ d_xy
        var_t = float(dt_dtheta @ self.cov[:k, :k] @ dt_dtheta)
        return GroundContact(float(t_c), pos[:2].copy(), cov_xy, var_t)


# --- fitting ---------------------------------------------------------------------------------
def _unpack(thetas, model, w_fixed, cd_fixed, basis):
    thetas = np.atleast_2d(thetas)
    p0, v0 = thetas[:, 0:3], thetas[:, 3:6]
    j = 6
    if "spin" in model:
        w0 = thetas[:, j:j + 2] @ basis
        j += 2
    else:
        w0 = np.broadcast_to(np.asarray(w_fixed, float), (thetas.shape[0], 3))
    cd = thetas[:, j] if "cd" in model else np.full(thetas.shape[0], float(cd_fixed))
    return p0, v0, w0, cd


def _fd_steps(theta: np.ndarray) -> np.ndarray:
    return 1e-6 * np.maximum(np.abs(theta), 1.0)


def perpendicular_basis(v: np.ndarray) -> np.ndarray:
    """Two orthonormal rows perpendicular to ``v``, shape (2, 3)."""
    u = np.asarray(v, float) / max(float(np.linalg.norm(v)), 1e-12)
    helper = np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(u, helper)
    e1 /= np.linalg.norm(e1)
    return np.vstack([e1, np.cross(u, e1)])


def _spin_guess(coef: np.ndarray, s: np.ndarray, params: BallParams) -> np.ndarray:
    """Spin that explains a parabola's non-gravity, non-drag acceleration by Magnus lift.

    ``w x v`` points along the lift ``a_M`` (perpendicular to ``v``), so ``w`` is along
    ``v x a_M``; its size inverts ``|a_M| = k C_L |v|^2`` with ``C_L = S / (1 + 2S)``.
    """
    v = coef[1] + coef[2] * 0.5 * (s[0] + s[-1])
    speed = float(np.linalg.norm(v))
    if speed < 1e-3:
        return np.zeros(3)
    # What the model without spin (gravity and drag) leaves of the parabola's acceleration.
    a_m = coef[2] - acceleration(v, np.zeros(3), params)
    a_m = a_m - (a_m @ v) * v / speed**2
    axis = np.cross(v, a_m)
    if np.linalg.norm(axis) < 1e-12:
        return np.zeros(3)
    c_l = min(float(np.linalg.norm(a_m)) / (params.k_aero * params.lift_scale * speed**2), 0.45)
    spin = min(c_l / (1.0 - 2.0 * c_l) * speed / params.radius, 0.9 * MAX_SPIN)
    return spin * axis / np.linalg.norm(axis)


def _whiteners(n: int, sigma: float | None, cov: np.ndarray | None) -> np.ndarray:
    if cov is None:
        if sigma is None or not sigma > 0:
            raise ValueError(f"give a positive sigma or per-point covariances, got sigma={sigma}")
        return np.broadcast_to(np.eye(3) / float(sigma), (n, 3, 3))
    cov = np.asarray(cov, dtype=float)
    if cov.shape == (3, 3):
        cov = np.broadcast_to(cov, (n, 3, 3))
    if cov.shape != (n, 3, 3):
        raise ValueError(f"point covariances must have shape ({n}, 3, 3), got {cov.shape}")
    L = np.linalg.cholesky(cov)
    return np.linalg.inv(L)


def fit_segment(
    t: np.ndarray,
    points: np.ndarray,
    *,
    sigma: float | None = 0.005,
    point_cov: np.ndarray | None = None,
    fit_spin: bool = False,
    fit_drag: bool = False,
    params: BallParams = DEFAULT_BALL,
    w0: np.ndarray | None = None,
) -> SegmentFit:
    """Fit a flight (gravity, drag, optional Magnus spin) to 3D ball positions.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Sample times, s, increasing.
    points : ndarray, shape (N, 3)
        Triangulated ball centres, m.
    sigma : float, optional
        Isotropic position noise, m; used when ``point_cov`` is not given.
    point_cov : ndarray, shape (N, 3, 3) or (3, 3), optional
        Per-point position covariance, m^2 (triangulation noise is larger along depth).
    fit_spin : bool
        Also estimate the spin ``w0``, perpendicular to the starting velocity (otherwise it
        is fixed at ``w0`` or zero).
    fit_drag : bool
        Also estimate a multiplier of ``params.drag_cd``.
    params : BallParams
    w0 : ndarray, shape (3,), optional
        Fixed spin when ``fit_spin`` is False, or the start when True.

    Returns
    -------
    SegmentFit
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    x = np.asarray(points, dtype=float)
    if x.shape != (t.size, 3):
        raise ValueError(f"points must have shape ({t.size}, 3), got {x.shape}")
    k = 6 + 2 * fit_spin + fit_drag
    if t.size * 3 < k + 1:
        raise ValueError(f"a {k}-parameter flight needs at least {(k + 3) // 3} points, "
                         f"got {t.size}")
    if np.any(np.diff(t) <= 0):
        raise ValueError("sample times must be strictly increasing")
    W = _whiteners(t.size, sigma, point_cov)
    model = "drag" + ("+spin" if fit_spin else "") + ("+cd" if fit_drag else "")
    w_start = np.zeros(3) if w0 is None else np.asarray(w0, float).reshape(3)
    t0 = float(t[0])

    # Start: a parabola through the points (least squares, per axis).
    s = t - t0
    A = np.column_stack([np.ones_like(s), s, 0.5 * s * s])
    coef, *_ = np.linalg.lstsq(A, x, rcond=None)
    start = [coef[0], coef[1]]
    basis = None
    lower, upper = [np.full(6, -np.inf)], [np.full(6, np.inf)]
    if fit_spin:
        basis = perpendicular_basis(coef[1])
        w_guess = w_start if w0 is not None else _spin_guess(coef, s, params)
        start.append(basis @ w_guess)
        lower.append(np.full(2, -MAX_SPIN))
        upper.append(np.full(2, MAX_SPIN))
    if fit_drag:
        start.append([1.0])
        lower.append([0.2])
        upper.append([3.0])
    theta0 = np.concatenate(start)
    bounds = (np.concatenate(lower), np.concatenate(upper))

    def residuals_batch(thetas):
        p0, v0, w, cd = _unpack(thetas, model, w_start, 1.0, basis)
        pos = propagate(p0, v0, w, t0, t, params, drag_scale=cd)[:, :, :3]
        d = pos - x[None]
        return np.einsum("nij,bnj->bni", W, d).reshape(thetas.shape[0], -1)

    def fun(theta):
        return residuals_batch(theta[None])[0]

    def jac(theta):
        steps = _fd_steps(theta)
        thetas = np.vstack([theta, theta + np.diag(steps)])
        r = residuals_batch(thetas)
        return ((r[1:] - r[0]) / steps[:, None]).T

    if fit_spin or fit_drag:
        sol = least_squares(fun, theta0, jac=jac, method="trf", bounds=bounds, x_scale="jac",
                            xtol=1e-10, ftol=1e-10)
    else:
        sol = least_squares(fun, theta0, jac=jac, method="lm", xtol=1e-10, ftol=1e-10)
    theta = sol.x
    J = jac(theta)
    cov = np.linalg.pinv(J.T @ J)
    p0, v0, w, cd = _unpack(theta, model, w_start, 1.0, basis)
    pos = propagate(p0, v0, w, t0, t, params, drag_scale=cd)[0, :, :3]
    rms = float(np.sqrt(np.mean(np.sum((pos - x) ** 2, axis=1))))
    return SegmentFit(
        p0=p0[0].copy(), v0=v0[0].copy(), w0=np.array(w[0]), cov=cov, rms_m=rms, t0=t0,
        model=model, t_end=float(t[-1]), drag_scale=float(cd[0]), params=params,
        n_points=int(t.size), spin_basis=basis,
    )


def fit_segments(t: np.ndarray, points: np.ndarray, segments, *, sigma: float = 0.01,
                 min_points: int = 6) -> list[SegmentFit | None]:
    """:func:`fit_segment` with spin on each index range ``[a, b)`` of ``segments``; None for
    a range shorter than ``min_points`` or that cannot be fitted."""
    fits: list[SegmentFit | None] = []
    for a, b in segments:
        if b - a < min_points:
            fits.append(None)
            continue
        try:
            fits.append(fit_segment(t[a:b], points[a:b], sigma=sigma, fit_spin=True))
        except (ValueError, np.linalg.LinAlgError):
            fits.append(None)
    return fits
