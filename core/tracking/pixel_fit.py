"""The rally fitted to the pixels: every flight's physics model fitted jointly to both
cameras' 2D ball centres, each at its own camera's timestamp, with the bounces shared by
the flights that meet there and, optionally, the cameras' time offset.

Why in pixels (issue 14): triangulating a left and a right centre that were exposed at
different instants puts the ball where it never was; a fit of the continuous-time flight to
each observation at its own time handles any offset exactly, keeps the frames one camera
missed, and yields a covariance in pixels, where the noise is.

Model
-----
A rally is a chain of flights (:mod:`.segments`), each integrated by
:func:`~.propagation.propagate` (gravity, drag with a fitted scale, Magnus lift from a
spin perpendicular to the flight). A flight is anchored in one of three ways:

``"contact"``
    It ends in a bounce (or starts at one whose incoming flight was not seen): its
    parameters are the ball's state at the first touch, ``x1, y1, t1`` and the velocity
    ``v1`` (the centre at ``z = radius``), so the bounce's place and time are parameters of
    the fit and their covariance comes straight out of it.
``"bounce"``
    It leaves a bounce whose incoming flight is anchored there: it starts at lift-off,
    ``t2 = t1 + tau``, from ``p2 = p1 + (v1_h + v2_h) / 2 * tau + e`` (the centre moves with
    its mean horizontal velocity while the ball is on the court, ``e`` what that misses),
    with the lift-off velocity ``v2`` a parameter. The contact time ``tau`` and ``e`` carry
    priors from the footprint model (:data:`CONTACT_TIME_S`): one contact point and time
    shared by both flights, not two extrapolations averaged.
``"free"``
    Otherwise (after a hit, or the first flight): position and velocity at its first
    observation.

Each has 2 spin coordinates and a drag scale (prior ``1 +- 0.5``). A camera's observation of
frame slot ``j`` is at ``t = (j + shift) / fps``, with ``shift = 0`` for the first camera and
``-offset`` for the second (the right camera's frame ``i + offset`` shows the instant of the
left camera's frame ``i``, docs/design.md); the offset (in frames, beyond the whole frames
the pairing already removed) is a parameter when estimated.

Residuals are reprojection errors whitened by each camera's pixel noise, estimated from the
residuals themselves (a robust scale); observations beyond :data:`OUTLIER_SIGMAS` are
dropped and the fit repeated. The parameter covariance is ``(J^T J)^-1`` of the whitened
problem. The Jacobian is by forward differences over a batched integration; a change of a
start time or of the offset is applied to first order, ``x(t + dt) = x(t) + dt v(t)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import least_squares

from ..geometry.rig import PosedCamera
from .colour_resolution import both_full_colour
from .physics import DEFAULT_BALL, BallParams
from .propagation import propagate
from .trajectory_fit import MAX_SPIN, SegmentFit, perpendicular_basis

CONTACT_TIME_S = 4.5e-3
"""Prior contact time of a bounce, s: a linear-spring ball of 57.7 g and ~30 kN/m is on the
court for ``pi sqrt(m / k)`` = 4.4 ms; measured tennis-ball contacts are 4-5 ms (Cross 2002)."""
CONTACT_TIME_SIGMA_S = 1.5e-3
DRAG_SCALE_SIGMA = 0.5
"""Prior sigma of a flight's drag scale around 1 (new and worn balls, spin drag: C_D 0.5-0.8)."""
CONTACT_GUARD_S = 1.0e-3
"""Observations this close to a bounce's contact are left out: their exposure may reach
into it (1 ms is half of a long exposure)."""
BIAS_SCALE = 1.0
"""Starting prior sigma of a camera's centring bias over one flight, in units of its pixel
noise: a ball crossing a line, or a codec's halved colour resolution, can shift its centres
alike over the frames near a bounce by about as much as they scatter from frame to frame. The
bias is fitted (it is confounded with the flight, so it mostly widens the covariance), and the
scale is then re-estimated from the rally itself (:func:`bias_scale`)."""
BIAS_SCALE_RANGE = (0.25, 3.0)
"""The range of the re-estimated scale: the data see only the bias's parts that no flight
can absorb (a shift the two cameras disagree on), so a rally whose biases hide in the
flights must not be believed free of them."""
BIAS_SCALE_LOG_SIGMA = 1.0
"""Prior sigma of the scale's natural log around :data:`BIAS_SCALE`."""
OUTLIER_SIGMAS = 4.0
START_GATE_PX = 20.0
"""Observations this far from the starting flights are left out of the first fit: a centre
given to the wrong flight (a hit found a frame or two off, another ball) would otherwise pull
it far from the start. Half a frame of a 30 m/s ball seen from 10 m with a 2200 px lens is
10 px, so a fractional offset not yet fitted stays well inside."""
MAX_ROUNDS = 2
"""Fits before the last (each re-estimates the pixel noise and the outliers; the last adds
the frame-to-frame correlation): the noise estimate settles within 10 % by the second."""
MIN_PIXEL_SIGMA = 0.01
"""Floor of an estimated pixel noise, px (a perfect fit must not claim infinite precision).
The detector's fitted disc finds a rendered ball to 0.009-0.012 px RMS on lossless frames
(:mod:`~.ball_template`); a floor above that made their sigmas three times the error."""
N_FLIGHT = 9  # parameters per flight


@dataclass(frozen=True)
class Observations:
    """Ball centres seen by the cameras, assigned to flights.

    Attributes
    ----------
    camera : ndarray of int, shape (N,)
        0 for the first camera, 1 for the second.
    slot : ndarray, shape (N,)
        The observing camera's frame slot (after the pairing's whole-frame shift).
    uv : ndarray, shape (N, 2)
        Distorted pixel centre.
    flight : ndarray of int, shape (N,)
        Index of the flight the observation belongs to.
    """

    camera: np.ndarray
    slot: np.ndarray
    uv: np.ndarray
    flight: np.ndarray

    def subset(self, keep: np.ndarray) -> Observations:
        return Observations(self.camera[keep], self.slot[keep], self.uv[keep],
                            self.flight[keep])


@dataclass(frozen=True)
class FlightSpec:
    """How one flight is anchored (see the module) and its starting values.

    ``start`` is a :class:`~.trajectory_fit.SegmentFit` of the flight's triangulated
    points; ``link`` the index of the incoming flight for a ``"bounce"`` flight;
    ``contact_side`` for a ``"contact"`` flight: ``"end"`` (it ends in the bounce) or
    ``"start"`` (it leaves a bounce whose incoming flight is missing).
    """

    kind: str
    start: SegmentFit
    link: int = -1
    contact_side: str = "end"


@dataclass(frozen=True)
class FittedBounce:
    """A bounce located by the pixel fit.

    Attributes
    ----------
    t : float
        First touch, s (left camera's clock).
    xy : ndarray, shape (2,)
        Ball centre at the first touch, m.
    xy_end : ndarray, shape (2,)
        Ball centre at lift-off, m (equal to ``xy`` when the outgoing flight is not fitted).
    cov : ndarray, shape (4, 4)
        Covariance of ``(xy, xy_end)``, m^2.
    contact_time_s : float
    v_in, v_out : ndarray, shape (3,)
        Velocity at the first touch and at lift-off (``v_out`` NaN when not fitted).
    incoming, outgoing : int
        Flight indices (-1 when not fitted).
    """

    t: float
    xy: np.ndarray
    xy_end: np.ndarray
    cov: np.ndarray
    contact_time_s: float
    v_in: np.ndarray
    v_out: np.ndarray
    incoming: int
    outgoing: int

    @property
    def cov_xy(self) -> np.ndarray:
        return self.cov[:2, :2]


@dataclass(frozen=True)
class PixelFit:
    """The rally fitted to the pixels.

    Attributes
    ----------
    theta : ndarray, shape (P,)
    cov : ndarray, shape (P, P)
    offset_frames : float
        The fitted (or given) offset beyond the pairing's whole frames.
    offset_sigma_frames : float
        Its standard deviation (0 when given), the rig's uncertainty included when
        ``pose_covs`` were given (a camera's pose error along the ball's image motion passes
        for a time offset).
    sigma_px : ndarray, shape (2,)
        Each camera's estimated pixel noise.
    rms_px : ndarray, shape (2,)
        RMS reprojection residual per camera, px.
    bounces : tuple of FittedBounce
    n_obs : ndarray of int, shape (2,)
        Observations used per camera.
    n_outliers : int
    rate : (float, float) or None
        The offset's fitted drift and its sigma, frames per 1000 frames (with ``fit_rate``).
    rate_ref_slot : float
        The frame slot at which the offset is ``offset_frames`` when it drifts.
    offset_noise_sigma_frames : float
        The offset's standard deviation from the pixel noise alone (what a later fit of the
        same pixels, with the same rig, may take as its prior).
    rig_factor : ndarray, shape (P, K), or None
        The parameters' response to one sigma of each of the rig's error sources
        (:func:`rig_factor`), when ``pose_covs`` were given: ``cov`` less
        ``rig_factor @ rig_factor.T`` is the pixel noise's share.
    """

    theta: np.ndarray
    cov: np.ndarray
    offset_frames: float
    offset_sigma_frames: float
    sigma_px: np.ndarray
    rms_px: np.ndarray
    bounces: tuple[FittedBounce, ...]
    n_obs: np.ndarray
    n_outliers: int
    model: _RallyModel = field(repr=False)
    rate: tuple[float, float] | None = None
    rate_ref_slot: float = 0.0
    offset_noise_sigma_frames: float = 0.0
    rig_factor: np.ndarray | None = field(default=None, repr=False)

    @property
    def offset_rig_factor(self) -> np.ndarray | None:
        """The offset's row of :attr:`rig_factor` (shape (K,)), when the offset was fitted
        and ``pose_covs`` were given: its square sum is the rig's share of the offset's
        variance."""
        if self.rig_factor is None or self.model.i_offset < 0:
            return None
        return self.rig_factor[self.model.i_offset]

    def positions(self, flight: int, t: np.ndarray) -> np.ndarray:
        """Fitted ball centres of one flight at times ``t`` (left clock), shape (M, 3)."""
        return self.model.states(self.theta[None], flight, np.asarray(t, float))[0, :, :3]


# --- the model -------------------------------------------------------------------------------
class _RallyModel:
    """Parameter layout and batched evaluation of the chain of flights."""

    def __init__(self, cameras: Sequence[PosedCamera], specs: Sequence[FlightSpec],
                 obs: Observations, fps: float, offset0: float, fit_offset: bool,
                 params: BallParams, t_ref: float, fit_rate: bool = False,
                 fit_bias: bool = True) -> None:
        self.cameras, self.specs, self.obs = list(cameras), list(specs), obs
        self.fps, self.params, self.fit_offset = float(fps), params, bool(fit_offset)
        self.offset0 = float(offset0)
        self.t_ref = float(t_ref)  # times are kept relative to this (numerics)
        self.r = params.radius
        n = len(specs)
        self.fit_rate = bool(fit_rate and fit_offset)
        self.i_offset = N_FLIGHT * n if fit_offset else -1
        self.i_rate = N_FLIGHT * n + 1 if self.fit_rate else -1
        # each flight's centring bias per camera (u, v), after the offset and the rate
        self.i_bias = N_FLIGHT * n + (1 if fit_offset else 0) + (1 if self.fit_rate else 0)
        self.fit_bias = bool(fit_bias)
        self.n_params = self.i_bias + (4 * n if self.fit_bias else 0)
        self.bias_sigma = np.ones(2)
        self.bias_scale = BIAS_SCALE   # the prior's scale the last solve used
        self.bases = []
        self.t_nominal = np.zeros(n)   # anchor time of each flight (updated with theta)
        theta0 = []
        for k, s in enumerate(specs):
            sf = s.start
            if s.kind == "contact":
                gc = sf.ground_contact(side="after" if s.contact_side == "end" else "before")
                if gc is None:
                    raise ValueError(f"flight {k} does not reach the ground")
                v1 = sf.velocity(gc.t)
                basis = perpendicular_basis(v1)
                theta0.append(np.r_[gc.xy, gc.t - self.t_ref, v1, basis @ sf.w0,
                                    sf.drag_scale])
            elif s.kind == "bounce":
                prev = specs[s.link].start
                gc_in = prev.ground_contact(side="after")
                gc_out = sf.ground_contact(side="before")
                if gc_out is None or gc_in is None:
                    raise ValueError(f"flight {k} does not reach the ground")
                v2 = sf.velocity(gc_out.t)
                basis = perpendicular_basis(v2)
                tau = float(np.clip(gc_out.t - gc_in.t, 1e-3, 10e-3))
                theta0.append(np.r_[v2, basis @ sf.w0, sf.drag_scale, tau, 0.0, 0.0])
            elif s.kind == "free":
                basis = perpendicular_basis(sf.v0)
                theta0.append(np.r_[sf.p0, sf.v0, basis @ sf.w0, sf.drag_scale])
            else:
                raise ValueError(f"unknown flight kind {s.kind!r}")
            self.bases.append(basis)
        if fit_offset:
            theta0.append([self.offset0])
        if self.fit_rate:
            theta0.append([0.0])
        if self.fit_bias:
            theta0.append(np.zeros(4 * n))
        self.theta0 = np.concatenate(theta0)
        # Each flight's parameter columns (its own, its incoming flight's, the offset).
        self.columns = []
        for k, s in enumerate(specs):
            cols = list(range(N_FLIGHT * k, N_FLIGHT * (k + 1)))
            if s.kind == "bounce":
                cols = list(range(N_FLIGHT * s.link, N_FLIGHT * (s.link + 1))) + cols
            if fit_offset:
                cols.append(self.i_offset)
            if self.fit_rate:
                cols.append(self.i_rate)
            self.columns.append(np.array(cols))
        self.lower, self.upper = self._bounds()
        self.skid_sigma = np.array([self._skid_sigma(k) for k in range(n)])
        # Each observation's predecessor: the same camera's, one frame earlier, same flight.
        key = {(int(c), float(sl), int(f)): i for i, (c, sl, f) in
               enumerate(zip(obs.camera, obs.slot, obs.flight, strict=True))}
        self.prev = np.array([key.get((int(c), float(sl) - 1.0, int(f)), -1) for c, sl, f in
                              zip(obs.camera, obs.slot, obs.flight, strict=True)], int)
        self.rho = np.zeros((2, 2))   # (camera, axis) frame-to-frame error correlation
        self.offset_prior: tuple[float, float] | None = None
        self.rate0 = 0.0                       # a drift applied, not fitted
        self.rate_ref_slot = self.t_ref * self.fps

    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.full(self.n_params, -np.inf)
        hi = np.full(self.n_params, np.inf)
        for k, s in enumerate(self.specs):
            j = N_FLIGHT * k
            spin = j + (6 if s.kind != "bounce" else 3)
            lo[spin:spin + 2], hi[spin:spin + 2] = -MAX_SPIN, MAX_SPIN
            lo[spin + 2], hi[spin + 2] = 0.2, 3.0
            if s.kind == "bounce":
                lo[j + 6], hi[j + 6] = 0.5e-3, 15e-3
        return lo, hi

    def _skid_sigma(self, k: int) -> float:
        s = self.specs[k]
        if s.kind != "bounce":
            return 1.0
        v1 = self.theta0[N_FLIGHT * s.link + 3:N_FLIGHT * s.link + 5]
        v2 = self.theta0[N_FLIGHT * k:N_FLIGHT * k + 2]
        # The mean velocity over the contact is not the mean of the two ends: friction
        # acts unevenly while the ball slides, then grips.
        return max(0.25 * float(np.linalg.norm(v2 - v1)) * CONTACT_TIME_S, 2e-3)

    def in_flight(self, theta: np.ndarray) -> np.ndarray:
        """Which observations the flights explain, shape (N,): not those of a ball on the
        court, between a bounce's first touch and its lift-off (widened by
        :data:`CONTACT_GUARD_S` for the exposure)."""
        t = self.obs_times(self._offsets(theta[None]), np.arange(self.obs.slot.size))[0]
        ok = np.ones(t.size, bool)
        for k, s in enumerate(self.specs):
            mine = self.obs.flight == k
            if s.kind == "free":
                continue
            t_anchor = float(self.anchor(theta[None], k)[4][0])
            if s.kind == "contact" and s.contact_side == "end":
                ok &= ~mine | (t <= t_anchor - CONTACT_GUARD_S)
            else:
                ok &= ~mine | (t >= t_anchor + CONTACT_GUARD_S)
        return ok

    # --- evaluation --------------------------------------------------------------------------
    def obs_times(self, offsets: np.ndarray, sel: np.ndarray) -> np.ndarray:
        """Times (relative to t_ref) of the observations ``sel`` for offsets and drift
        rates (B, 2), :meth:`_offsets`: (B, M). The second camera's offset at its frame
        slot ``j`` is ``offset + rate (j - rate_ref_slot) / 1000``."""
        cam = self.obs.camera[sel]
        slot = self.obs.slot[sel]
        drift = offsets[:, 1:2] * (slot[None] - self.rate_ref_slot) / 1000.0
        shift = np.where(cam[None] == 1, -(offsets[:, :1] + drift), 0.0)
        return (slot[None] + shift) / self.fps - self.t_ref

    def _offsets(self, thetas: np.ndarray) -> np.ndarray:
        """The offset (frames) and its drift rate (frames per 1000 frames) of each
        parameter vector, (B, 2)."""
        out = np.zeros((thetas.shape[0], 2))
        out[:, 0] = thetas[:, self.i_offset] if self.fit_offset else self.offset0
        out[:, 1] = thetas[:, self.i_rate] if self.fit_rate else self.rate0
        return out

    def anchor(self, thetas: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                           np.ndarray, np.ndarray]:
        """Start state of flight ``k`` for each parameter vector: position (B, 3), velocity
        (B, 3), spin (B, 3), drag scale (B,), start time (B,) relative to t_ref."""
        s = self.specs[k]
        th = thetas[:, N_FLIGHT * k:N_FLIGHT * (k + 1)]
        b = thetas.shape[0]
        if s.kind == "contact":
            p = np.column_stack([th[:, 0], th[:, 1], np.full(b, self.r)])
            return p, th[:, 3:6], th[:, 6:8] @ self.bases[k], th[:, 8], th[:, 2]
        if s.kind == "free":
            t0 = np.full(b, s.start.t0 - self.t_ref)
            return th[:, 0:3], th[:, 3:6], th[:, 6:8] @ self.bases[k], th[:, 8], t0
        pin = thetas[:, N_FLIGHT * s.link:N_FLIGHT * (s.link + 1)]
        v1 = pin[:, 3:6]
        v2 = th[:, 0:3]
        tau = th[:, 6]
        p = np.column_stack([pin[:, 0], pin[:, 1], np.full(b, self.r)])
        p[:, :2] += 0.5 * (v1[:, :2] + v2[:, :2]) * tau[:, None] + th[:, 7:9]
        return p, v2, th[:, 3:5] @ self.bases[k], th[:, 5], pin[:, 2] + tau

    def states(self, thetas: np.ndarray, k: int, t: np.ndarray,
               time_shift: np.ndarray | None = None) -> np.ndarray:
        """States (B, M, 6) of flight ``k`` at absolute times ``t`` (M,) for each parameter
        vector; ``time_shift`` (B, M) is added to the times to first order."""
        p, v, w, cd, t0 = self.anchor(thetas, k)
        # One integration from the batch's first start time; the others' start times
        # differ by tiny finite-difference steps, applied to first order.
        base = float(t0[0])
        st = propagate(p, v, w, base, np.asarray(t, float) - self.t_ref, self.params,
                       drag_scale=cd)
        dt = -(t0 - base)[:, None] * np.ones((1, st.shape[1]))
        if time_shift is not None:
            dt = dt + time_shift
        st = st.copy()
        st[:, :, :3] += dt[:, :, None] * st[:, :, 3:]
        return st

    def flight_residuals(self, thetas: np.ndarray, k: int, sel: np.ndarray,
                         sigma_px: np.ndarray, whiten_time: bool = True) -> np.ndarray:
        """Whitened reprojection residuals (B, 2 M) of flight ``k``'s observations ``sel``
        (divided by each camera's pixel noise and, with ``whiten_time``, decorrelated from
        frame to frame, :meth:`decorrelate`)."""
        offsets = self._offsets(thetas)
        t = self.obs_times(offsets[:1], sel)[0] + self.t_ref
        shift = self.obs_times(offsets, sel) - self.obs_times(offsets[:1], sel)
        st = self.states(thetas, k, t, shift)
        out = np.empty((thetas.shape[0], sel.size, 2))
        cam = self.obs.camera[sel]
        for c, pc in enumerate(self.cameras[:2]):
            m = cam == c
            if not m.any():
                continue
            X = st[:, m, :3].reshape(-1, 3)
            uv = pc.camera.project(X, pc.R_cam_world, pc.t_cam_world).reshape(
                thetas.shape[0], -1, 2)
            if self.fit_bias:
                uv = uv + thetas[:, self.bias_index(k, c)][:, None, :]
            out[:, m] = (uv - self.obs.uv[sel][m][None]) / sigma_px[c]
        if whiten_time:
            out = self.decorrelate(out, sel)
        return out.reshape(thetas.shape[0], -1)

    def bias_index(self, k: int, c: int) -> slice:
        """The columns of flight ``k``'s centring bias in camera ``c`` (u, v)."""
        j = self.i_bias + 4 * k + 2 * c
        return slice(j, j + 2)

    def bias_jacobian(self, k: int, sel: np.ndarray, sigma_px: np.ndarray) -> np.ndarray:
        """d residuals / d bias of flight ``k`` (2 M, 4), exact: each camera's bias moves its
        own centres by itself."""
        cam = self.obs.camera[sel]
        out = np.zeros((4, sel.size, 2))
        for c in (0, 1):
            m = cam == c
            out[2 * c, m, 0] = 1.0 / sigma_px[c]
            out[2 * c + 1, m, 1] = 1.0 / sigma_px[c]
        return self.decorrelate(out, sel).reshape(4, -1).T

    def decorrelate(self, r: np.ndarray, sel: np.ndarray) -> np.ndarray:
        """Prais-Winsten whitening of residuals ``r`` (B, M, 2) of the observations ``sel``
        for the AR(1) correlation :attr:`rho` of each camera's errors from one frame to the
        next: ``(r_i - rho r_{i-1}) / sqrt(1 - rho^2)`` where the previous frame's
        observation of the same camera is in ``sel``, ``r_i`` where it is not."""
        if not np.any(self.rho):
            return r
        pos = np.full(self.obs.slot.size, -1)
        pos[sel] = np.arange(sel.size)
        prev = self.prev[sel]
        p = np.where(prev >= 0, pos[np.maximum(prev, 0)], -1)
        has = np.flatnonzero(p >= 0)
        rho = self.rho[self.obs.camera[sel][has]]            # (H, 2)
        out = r.copy()
        out[:, has] = (r[:, has] - rho[None] * r[:, p[has]]) / np.sqrt(1.0 - rho ** 2)[None]
        return out

    def priors(self, thetas: np.ndarray) -> np.ndarray:
        """Prior residuals (B, n_priors): drag scales, contact times and skid misses."""
        rows = []
        for k, s in enumerate(self.specs):
            j = N_FLIGHT * k
            cd = j + (5 if s.kind == "bounce" else 8)
            rows.append((thetas[:, cd] - 1.0) / DRAG_SCALE_SIGMA)
            if s.kind == "bounce":
                rows.append((thetas[:, j + 6] - CONTACT_TIME_S) / CONTACT_TIME_SIGMA_S)
                rows.append(thetas[:, j + 7] / self.skid_sigma[k])
                rows.append(thetas[:, j + 8] / self.skid_sigma[k])
        if self.fit_offset and self.offset_prior is not None:
            mean, sd = self.offset_prior
            rows.append((thetas[:, self.i_offset] - mean) / sd)
        for k in range(len(self.specs) if self.fit_bias else 0):
            for c in (0, 1):
                rows.extend((thetas[:, self.bias_index(k, c)] / self.bias_sigma[c]).T)
        return np.column_stack(rows)


def _steps(theta: np.ndarray) -> np.ndarray:
    return 1e-6 * np.maximum(np.abs(theta), 1.0)


def _solve(model: _RallyModel, theta0: np.ndarray, sigma_px: np.ndarray, keep: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray]:
    """Least squares over all flights; returns the solution and the final Jacobian."""
    n_fl = len(model.specs)
    sels = [np.flatnonzero(keep & (model.obs.flight == k)) for k in range(n_fl)]

    def fun(theta):
        th = theta[None]
        parts = [model.flight_residuals(th, k, sels[k], sigma_px)[0] for k in range(n_fl)]
        parts.append(model.priors(th)[0])
        return np.concatenate(parts)

    def jac(theta):
        rows = []
        for k in range(n_fl):
            cols = model.columns[k]
            h = _steps(theta[cols])
            thetas = np.repeat(theta[None], cols.size + 1, axis=0)
            thetas[np.arange(1, cols.size + 1), cols] += h
            r = model.flight_residuals(thetas, k, sels[k], sigma_px)
            block = np.zeros((r.shape[1], theta.size))
            block[:, cols] = ((r[1:] - r[0]) / h[:, None]).T
            if model.fit_bias:
                j = model.i_bias + 4 * k
                block[:, j:j + 4] = model.bias_jacobian(k, sels[k], sigma_px)
            rows.append(block)
        h = _steps(theta)
        thetas = np.vstack([theta, theta + np.diag(h)])
        r = model.priors(thetas)
        rows.append(((r[1:] - r[0]) / h[:, None]).T)
        return np.vstack(rows)

    x0 = np.clip(theta0, model.lower + 1e-9, model.upper - 1e-9)
    sol = least_squares(fun, x0, jac=jac, method="trf", bounds=(model.lower, model.upper),
                        x_scale="jac", xtol=1e-8, ftol=1e-8, max_nfev=30)
    return sol.x, jac(sol.x)


def _raw_residuals(model: _RallyModel, theta: np.ndarray) -> np.ndarray:
    """Unwhitened reprojection residuals of every observation, (N, 2) px."""
    out = np.zeros((model.obs.camera.size, 2))
    one = np.ones(2)
    for k in range(len(model.specs)):
        sel = np.flatnonzero(model.obs.flight == k)
        if sel.size:
            out[sel] = model.flight_residuals(theta[None], k, sel, one,
                                              whiten_time=False)[0].reshape(-1, 2)
    return out


def _lag_correlation(model: _RallyModel, res: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """Each camera's frame-to-frame correlation of the residuals, per axis, shape (2, 2):
    the share of the centre errors that persists (a blur or compression artefact that moves
    slowly over the image), which the noise estimate alone would count as independent.
    Clipped to [0, 0.9]."""
    rho = np.zeros((2, 2))
    ok = keep & (model.prev >= 0)
    ok &= keep[np.maximum(model.prev, 0)]
    for c in (0, 1):
        m = np.flatnonzero(ok & (model.obs.camera == c))
        if m.size < 10:
            continue
        a, b = res[m], res[model.prev[m]]
        a = a - a.mean(axis=0)
        b = b - b.mean(axis=0)
        den = np.sqrt(np.sum(a * a, axis=0) * np.sum(b * b, axis=0))
        rho[c] = np.clip(np.sum(a * b, axis=0) / np.maximum(den, 1e-300), 0.0, 0.9)
    return rho


def _robust_sigma(res: np.ndarray, cam: np.ndarray, keep: np.ndarray) -> np.ndarray:
    sig = np.ones(2)
    for c in (0, 1):
        r = res[keep & (cam == c)].ravel()
        if r.size >= 4:
            sig[c] = max(1.4826 * float(np.median(np.abs(r - np.median(r)))), MIN_PIXEL_SIGMA)
    return sig


def fit_rally(cameras: Sequence[PosedCamera], specs: Sequence[FlightSpec], obs: Observations,
              fps: float, *, offset_frames: float = 0.0, fit_offset: bool = False,
              params: BallParams = DEFAULT_BALL, sigma_px: Sequence[float] = (0.5, 0.5),
              pose_covs: Sequence[np.ndarray | None] = (None, None),
              intrinsics: Sequence[tuple[np.ndarray, np.ndarray] | None] = (None, None),
              offset_prior: tuple[float, float] | None = None, fit_rate: bool = False,
              drift: tuple[float, float] | None = None, fit_bias: bool = True,
              rescale_bias: bool = True,
              full_colour: Sequence[bool | None] = (None, None)) -> PixelFit:
    """Fit the rally's flights to the ball centres in the pixels (see the module).

    Parameters
    ----------
    cameras : sequence of PosedCamera
        The rig's first two cameras, posed in the court frame.
    specs : sequence of FlightSpec
        The flights in time order, each with its anchoring and a 3D fit to start from.
    obs : Observations
    fps : float
    offset_frames : float
        The second camera's offset beyond the pairing's whole frames (the start when
        ``fit_offset``).
    fit_offset : bool
        Estimate the offset too.
    params : BallParams
    sigma_px : pair of float
        Starting pixel noise per camera; re-estimated from the residuals.
    pose_covs : pair of (ndarray, shape (6, 6)) or None
        Each camera's pose covariance from the court registration (over a small rotation
        applied on the left and ``t_cam_court``, :class:`~..geometry.rig.CameraRegistration`),
        propagated into the covariance (:func:`rig_factor`): one error of the rig
        shifts every observation of the rally alike.
    intrinsics : pair of (ndarray (6, 4 + M), ndarray (4 + M,)) or None
        Each camera's pose response to one sigma of its intrinsics and those sigmas
        (:meth:`~..geometry.rig.CameraRegistration.intrinsics_response`): the intrinsics'
        errors are then propagated with the pose errors they cause.
    offset_prior : (float, float), optional
        Mean and sigma of the offset from an earlier fit (of the whole flights), when the
        offset is fitted again here.
    fit_rate : bool
        With ``fit_offset``, also fit a drift of the offset over the rally (cameras whose
        clocks run at different rates), :attr:`PixelFit.rate`.
    drift : (float, float), optional
        A drift to apply instead, frames per 1000 frames, and the frame slot where the
        offset is ``offset_frames`` (the rate and :attr:`PixelFit.rate_ref_slot` of an
        earlier fit).
    fit_bias : bool
        Fit each flight's centring bias per camera under its prior (:data:`BIAS_SCALE`),
        whose scale is then re-estimated from the rally (:func:`bias_scale`) unless
        ``rescale_bias`` is False.
    rescale_bias : bool
        With ``fit_bias``, re-estimate the prior's scale; without, keep
        :data:`BIAS_SCALE`. A fit of whole flights keeps it: there the flight model's own
        drift from a real ball leaves persistent residuals (a frame-to-frame correlation of
        0.7-0.8 on lossless rallies) that the estimate would read as a bias.
    full_colour : pair of (bool or None)
        Whether each camera's frames carry full-resolution colour
        (:mod:`~.colour_resolution`). Only when both do may the bias prior's scale fall
        below :data:`BIAS_SCALE` (to ``BIAS_SCALE_RANGE[0]``): colour at half resolution
        biases the centres beside a line, and the rally's own data see only part of such a
        bias.

    Returns
    -------
    PixelFit
    """
    if not specs:
        raise ValueError("no flight to fit")
    t_ref = float(np.median(obs.slot)) / fps
    model = _RallyModel(cameras, specs, obs, fps, offset_frames, fit_offset, params, t_ref,
                        fit_rate=fit_rate, fit_bias=fit_bias)
    if drift is not None:
        model.rate0, model.rate_ref_slot = float(drift[0]), float(drift[1])
    if offset_prior is not None:
        if not (np.isfinite(offset_prior[0]) and offset_prior[1] > 0):
            raise ValueError(f"an offset prior needs a finite mean and a positive sigma, "
                             f"got {offset_prior}")
        model.offset_prior = (float(offset_prior[0]), float(offset_prior[1]))
    sig = np.asarray(sigma_px, float).copy()
    theta = model.theta0
    keep = model.in_flight(theta)
    keep &= np.hypot(*_raw_residuals(model, theta).T) <= START_GATE_PX
    n_out = 0
    for _ in range(MAX_ROUNDS):
        model.bias_sigma = BIAS_SCALE * sig
        theta, J = _solve(model, theta, sig, keep)
        res = _raw_residuals(model, theta)
        valid = model.in_flight(theta)
        new_sig = _robust_sigma(res, obs.camera, keep & valid)
        bad = np.max(np.abs(res) / new_sig[obs.camera][:, None], axis=1) > OUTLIER_SIGMAS
        new_keep = valid & ~bad
        settled = np.array_equal(new_keep, keep) and np.allclose(new_sig, sig, rtol=0.1)
        sig, keep = new_sig, new_keep
        n_out = int(np.count_nonzero(valid & bad))
        if settled:
            break
    model.rho = _lag_correlation(model, res, keep)
    model.bias_sigma = BIAS_SCALE * sig
    theta, J = _solve(model, theta, sig, keep)
    cov = np.linalg.pinv(J.T @ J)
    if model.fit_bias and rescale_bias:
        floor = BIAS_SCALE_RANGE[0] if both_full_colour(full_colour) else BIAS_SCALE
        scale = bias_scale(model, theta, cov, sig, BIAS_SCALE, floor)
        if abs(np.log(scale / BIAS_SCALE)) > 0.2:
            model.bias_sigma = scale * sig
            model.bias_scale = scale
            theta, J = _solve(model, theta, sig, keep)
            cov = np.linalg.pinv(J.T @ J)
    res = _raw_residuals(model, theta)
    noise_sd = float(np.sqrt(max(cov[model.i_offset, model.i_offset], 0.0))) if fit_offset \
        else 0.0
    L = None
    if any(c is not None for c in pose_covs):
        L = rig_factor(model, theta, J, cov, sig, keep, pose_covs, intrinsics)
        cov = cov + L @ L.T
    rms = np.array([float(np.sqrt(np.mean(res[keep & (obs.camera == c)] ** 2)))
                    if np.any(keep & (obs.camera == c)) else np.nan for c in (0, 1)])
    off = float(theta[model.i_offset]) if fit_offset else float(offset_frames)
    off_sd = float(np.sqrt(max(cov[model.i_offset, model.i_offset], 0.0))) if fit_offset \
        else 0.0
    n_obs = np.array([int(np.count_nonzero(keep & (obs.camera == c))) for c in (0, 1)])
    rate = (float(theta[model.i_rate]), float(np.sqrt(max(cov[model.i_rate, model.i_rate],
                                                          0.0)))) if model.fit_rate else None
    fit = PixelFit(theta, cov, off, off_sd, sig, rms, (), n_obs, n_out, model, rate,
                   model.rate_ref_slot, noise_sd, L)
    return replace(fit, bounces=tuple(_bounces(fit)))


def bias_scale(model: _RallyModel, theta: np.ndarray, cov: np.ndarray,
               sigma_px: np.ndarray, scale0: float, floor: float = BIAS_SCALE_RANGE[0]
               ) -> float:
    """The centring bias prior's scale that best explains the rally's own fitted biases.

    Empirical Bayes on the linearized fit (a variance component by marginal likelihood, as
    REML estimates one): with the biases in units of each camera's pixel noise and a prior
    ``N(0, s0^2 I)``, the posterior ``N(b, P)`` gives the data's own information on the
    biases, ``I_d = P^-1 - I / s0^2`` (the flights' parameters already integrated out), and
    their data-only estimate, ``I_d^-1 P^-1 b``. Along each eigenvector of ``I_d``
    (eigenvalue ``l_i``) its component ``z_i`` is ``N(0, s^2 + 1 / l_i)`` under the prior of
    scale ``s``; ``s`` maximizes that likelihood times a log-normal prior around ``s0``
    (:data:`BIAS_SCALE_LOG_SIGMA`), between ``floor`` and the top of
    :data:`BIAS_SCALE_RANGE`. Directions the flights absorb (``l_i`` near 0) say nothing
    either way.

    Parameters
    ----------
    model : _RallyModel
        The fitted rally (its bias columns: ``i_bias + 4 k + 2 c`` for flight ``k``, camera
        ``c``, u then v).
    theta : ndarray, shape (P,)
        The solution under the prior of scale ``scale0``.
    cov : ndarray, shape (P, P)
        Its posterior covariance.
    sigma_px : ndarray, shape (2,)
        Each camera's pixel noise, the unit of the scale.
    scale0 : float
        The scale of the prior the solution was found under, and the centre of the scale's
        own prior.
    floor : float
        The least scale allowed.

    Returns
    -------
    scale : float
        The prior sigma of the bias, in units of the pixel noise.
    """
    n = len(model.specs)
    idx = model.i_bias + np.arange(4 * n)
    noise = np.tile(np.repeat(np.asarray(sigma_px, float), 2), n)   # each column's noise
    b = theta[idx] / noise
    P = cov[np.ix_(idx, idx)] / np.outer(noise, noise)
    info = np.linalg.pinv(P)
    info_d = 0.5 * (info + info.T) - np.eye(idx.size) / scale0 ** 2
    lam, V = np.linalg.eigh(info_d)
    ok = lam > 1e-6 * max(float(lam.max()), 1e-12)
    if not np.any(ok):
        return float(max(scale0, floor))
    z = (V[:, ok].T @ (info @ b)) / lam[ok]
    grid = np.exp(np.linspace(np.log(floor), np.log(BIAS_SCALE_RANGE[1]), 120))
    var = grid[:, None] ** 2 + 1.0 / lam[ok][None]
    cost = np.sum(np.log(var) + z[None] ** 2 / var, axis=1) \
        + (np.log(grid / scale0) / BIAS_SCALE_LOG_SIGMA) ** 2
    return float(grid[int(np.argmin(cost))])


def rig_factor(model: _RallyModel, theta: np.ndarray, J: np.ndarray, cov: np.ndarray,
               sigma_px: np.ndarray, keep: np.ndarray,
               pose_covs: Sequence[np.ndarray | None],
               intrinsics: Sequence[tuple[np.ndarray, np.ndarray] | None] = (None, None)
               ) -> np.ndarray:
    """The share of the parameter covariance due to the cameras' errors, as a factor ``L``
    (P, K): the share is ``L L^T``, column ``k`` the parameters' response to one sigma of the
    rig's error source ``k``.

    The fit ``theta`` solves ``J^T r(theta, rho) = 0`` for the rig parameters ``rho``; to
    first order a rig error ``d rho`` moves it by ``-A d rho``, ``A = (J^T J)^-1 J^T J_rho``,
    so the covariance it adds is ``A C_rho A^T``, and ``L = -A C_rho^(1/2)``. ``J_rho`` (the
    whitened residuals' derivative in each camera's 6 pose parameters) is by central
    differences of the projections of the fitted flights, which do not move.

    Where the registration gives the pose's response ``S`` (6, 4 + M) to one sigma of each
    intrinsic (``intrinsics``: ``(S, sigma)`` per camera), each intrinsic's error is
    propagated together with the pose error it causes (the line fit turns the camera to
    keep the court where its lines are seen, so the two largely cancel on the court), and
    only the rest of the pose covariance, ``C - S S^T``, alone.

    The sources: each camera's pose covariance by its eigenpairs ``(w_k, v_k)``, in
    :func:`numpy.linalg.eigh`'s order (the pose error ``sqrt(w_k) v_k``: a rotation vector
    applied on the left of ``R_cam_world``, then a shift of ``t_cam_world``), then its
    intrinsics, one sigma each with its pose response. They depend on the rig alone, so
    the factors of two fits with the same rig (two flights of a rally fitted apart) share
    their columns: ``L_1 L_2^T`` is the covariance between them.
    """
    from ..geometry.camera import CameraModel
    from ..geometry.rotations import rotation_from_rvec

    n_fl = len(model.specs)
    sels = [np.flatnonzero(keep & (model.obs.flight == k)) for k in range(n_fl)]
    offsets = model._offsets(theta[None])
    X = [model.states(theta[None], k, model.obs_times(offsets, sel)[0] + model.t_ref)[0, :, :3]
         for k, sel in enumerate(sels)]
    n_res = J.shape[0]
    n_obs = sum(2 * s.size for s in sels)

    def residuals(c: int, camera: CameraModel, d: np.ndarray) -> np.ndarray:
        pc = model.cameras[c]
        R = rotation_from_rvec(d[:3]) @ pc.R_cam_world
        t = pc.t_cam_world + d[3:]
        parts = []
        for k, sel in enumerate(sels):
            m = model.obs.camera[sel] == c
            r = np.zeros((sel.size, 2))
            if m.any():
                r[m] = camera.project(X[k][m], R, t) / sigma_px[c]
            parts.append(model.decorrelate(r[None], sel)[0].reshape(-1))
        return np.concatenate(parts)

    out = [np.zeros((cov.shape[0], 0))]
    for c, pc in enumerate(model.cameras[:2]):
        C = pose_covs[c] if c < len(pose_covs) else None
        if C is None:
            continue
        C = np.asarray(C, float)
        resp = intrinsics[c] if c < len(intrinsics) else None
        if resp is not None:
            S, sig = (np.asarray(v, float) for v in resp)
            C = C - S @ S.T
        w, V = np.linalg.eigh(0.5 * (C + C.T))
        root = V * np.sqrt(np.clip(w, 0.0, None))      # C = root root^T
        Jr = np.zeros((n_res, 6))
        for j in range(6):
            h = 1e-6 if j < 3 else 1e-5
            d = np.zeros(6)
            d[j] = h
            Jr[:n_obs, j] = (residuals(c, pc.camera, d) - residuals(c, pc.camera, -d)) / (2 * h)
        out.append(-cov @ J.T @ Jr @ root)
        if resp is None:
            continue
        cam = pc.camera
        base = cam.intrinsics_vector()
        cols = []
        for k in np.flatnonzero(sig > 0):
            h = 1e-3     # of a sigma: the response is linear well beyond
            col = []
            for sgn in (1.0, -1.0):
                v = base.copy()
                v[k] += sgn * h * sig[k]
                col.append(residuals(c, cam.with_intrinsics(v), sgn * h * S[:, k]))
            jq = np.zeros(n_res)
            jq[:n_obs] = (col[0] - col[1]) / (2 * h)
            cols.append(jq)
        if cols:
            out.append(-cov @ J.T @ np.column_stack(cols))
    return np.hstack(out)


def _bounce_quantities(model: _RallyModel, thetas: np.ndarray, k_in: int, k_out: int
                       ) -> np.ndarray:
    """(B, 4) first-touch and lift-off ``x, y`` of the bounce at the end of ``k_in`` (or
    the start of ``k_out`` when ``k_in`` < 0)."""
    if k_in >= 0:
        p1 = thetas[:, N_FLIGHT * k_in:N_FLIGHT * k_in + 2]
        if k_out >= 0:
            p2 = model.anchor(thetas, k_out)[0][:, :2]
        else:
            p2 = p1
        return np.column_stack([p1, p2])
    th = thetas[:, N_FLIGHT * k_out:N_FLIGHT * (k_out + 1)]
    # Only the lift-off was seen: the first touch lies a prior contact time back along the
    # outgoing velocity.
    p2 = th[:, 0:2]
    p1 = p2 - th[:, 3:5] * CONTACT_TIME_S
    return np.column_stack([p1, p2])


def _bounces(fit: PixelFit) -> list[FittedBounce]:
    m, th, cov = fit.model, fit.theta, fit.cov
    out = []
    for k, s in enumerate(m.specs):
        if s.kind != "contact":
            continue
        if s.contact_side == "end":
            k_in = k
            k_out = next((j for j, o in enumerate(m.specs)
                          if o.kind == "bounce" and o.link == k), -1)
        else:
            k_in, k_out = -1, k
        h = _steps(th)
        thetas = np.vstack([th, th + np.diag(h)])
        q = _bounce_quantities(m, thetas, k_in, k_out)
        D = (q[1:] - q[0]) / h[:, None]          # (P, 4)
        # The prior contact time's own spread, for a bounce seen only leaving.
        c4 = D.T @ cov @ D
        j = N_FLIGHT * k
        if k_in < 0:
            vh = th[j + 3:j + 5]
            c4[:2, :2] += np.outer(vh, vh) * CONTACT_TIME_SIGMA_S ** 2
            t1 = th[j + 2] + m.t_ref - CONTACT_TIME_S
            v_in, v_out = np.full(3, np.nan), th[j + 3:j + 6].copy()
            tau = CONTACT_TIME_S
        else:
            t1 = th[j + 2] + m.t_ref
            v_in = th[j + 3:j + 6].copy()
            if k_out >= 0:
                jo = N_FLIGHT * k_out
                v_out, tau = th[jo:jo + 3].copy(), float(th[jo + 6])
            else:
                v_out, tau = np.full(3, np.nan), CONTACT_TIME_S
        out.append(FittedBounce(float(t1), q[0, :2].copy(), q[0, 2:].copy(), c4, tau,
                                v_in, v_out, k_in, k_out))
    return out
