"""From a stereo track to bounce calls by the pixel fit (:mod:`.pixel_fit`).

The triangulated points find the flights and start them (:mod:`.segments`,
:func:`~.trajectory_fit.fit_segment`); every flight is then refitted, jointly with the
bounces that join them and, when asked, the cameras' time offset, to the two cameras'
pixel centres, each at its own camera's time. Centres seen by one camera only join the flight
they fall on (within :data:`SINGLE_GATE_PX` of its prediction).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from functools import partial

import numpy as np

from ..errors import CourtsideError
from ..geometry.rig import Rig
from .colour_resolution import both_full_colour
from .line_call import LineCall, call_skidding_bounce
from .pixel_fit import FittedBounce, FlightSpec, Observations, PixelFit, fit_rally
from .segments import find_events, split
from .serve import bounce_serve_boxes
from .trajectory_fit import fit_segments

POINT_SIGMA_M = 0.01
SINGLE_GATE_PX = 4.0
OFFSET_FLIGHTS = 3
"""Flights (the longest-seen groups) that the offset is estimated on: enough directions
across the images, at a cost that does not grow with the rally."""
WINDOW_S = 0.15
"""How much of a flight next to a bounce is fitted, s: the flight model (constant drag and
spin) drifts from a real ball by millimetres over half a second, while the last tenth of a
second before the bounce is what places it."""
DRIFT_FRAMES = 0.05
DRIFT_SIGMAS = 5.0
"""An offset that drifts by more than ``DRIFT_FRAMES`` over the rally, and by more than
``DRIFT_SIGMAS`` of its own sigma, is applied as a drift (centring errors that persist
over frames make a small drift look more certain than it is)."""
EDGE_FRAMES = 10
"""A one-camera centre up to this many frames beyond the track's first or last point still
joins the first or last flight."""


@dataclass(frozen=True)
class SingleView:
    """A ball centre seen by one camera in a frame without a stereo pair.

    ``camera`` is 0 (left) or 1 (right); ``slot`` the frame slot; ``uv`` (2,) the pixel."""

    camera: int
    slot: int
    uv: np.ndarray


@dataclass(frozen=True)
class PixelBounce:
    """One bounce, fitted in the pixels, and its call."""

    fitted: FittedBounce
    call: LineCall


@dataclass(frozen=True)
class PixelAnalysis:
    """The pixel fit of a rally.

    Attributes
    ----------
    fits : tuple of PixelFit
        One per group of flights joined by bounces.
    bounces : tuple of PixelBounce
        Every bounce, called, in time order.
    flights : int
    drift : (float, float) or None
        The offset's drift applied, frames per 1000 frames, and its reference slot.
    drift_cov : ndarray, shape (2, 2), or None
        With a drift, the covariance of the offset at its reference slot and of the rate
        (the pixel part widened as the offset's sigma is).
    offset_frames, offset_sigma_frames : float
        The offset (beyond the pairing's whole frames) the flights were fitted with, from
        the whole flights when estimated (sigma 0 when given), its sigma counting the rig's
        uncertainty.
    offset_noise_sigma_frames : float
        The part of that sigma from the pixel noise alone (widened, in frames that may be
        compressed, by how much the flights disagree on the offset,
        :func:`_flights_disagreement`): it shrinks as rallies are pooled, where the rig's
        part, shared by every rally, does not.
    """

    fits: tuple[PixelFit, ...]
    bounces: tuple[PixelBounce, ...]
    flights: int
    drift: tuple[float, float] | None = None
    offset_frames: float = 0.0
    offset_sigma_frames: float = 0.0
    offset_noise_sigma_frames: float = 0.0
    drift_cov: np.ndarray | None = None

    def offset_at(self, slot: float) -> tuple[float, float]:
        """The offset at frame slot ``slot`` along the drift, and its sigma (that of the
        offset and the rate together, :attr:`drift_cov`: extrapolated from the drift's
        reference slot, the rate's error grows with the distance)."""
        if self.drift is None:
            return self.offset_frames, self.offset_sigma_frames
        rate, ref = self.drift
        cov = self.drift_cov if self.drift_cov is not None else \
            np.diag([self.offset_sigma_frames ** 2, 0.0])
        g = np.array([1.0, (slot - ref) / 1000.0])
        return self.offset_frames + rate * g[1], float(np.sqrt(max(g @ cov @ g, 0.0)))


def _windows(t: np.ndarray, segs: list[tuple[int, int]], events, window_s: float
             ) -> list[tuple[int, int]]:
    """Each segment cut to its points within ``window_s`` of the bounces it touches; a
    segment that touches none is kept whole only when the rally has no bounce (its flights
    then still date the cameras), else dropped (``(a, a)``)."""
    any_bounce = any(e.kind == "bounce" for e in events)
    out = []
    for k, (a, b) in enumerate(segs):
        if b <= a or not np.isfinite(window_s):
            out.append((a, b))
            continue
        before = k > 0 and events[k - 1].kind == "bounce"
        after = k < len(events) and events[k].kind == "bounce"
        if not (before or after):
            out.append((a, a) if any_bounce else (a, b))
            continue
        lo = a if before else int(np.searchsorted(t, t[b - 1] - window_s))
        hi = b if after else int(np.searchsorted(t, t[a] + window_s, side="right"))
        if before and after and t[b - 1] - t[a] > 2 * window_s:
            lo, hi = a, b   # a flight between two bounces: both ends (kept whole)
        out.append((lo, hi))
    return out


def _specs(events, fits) -> tuple[list[FlightSpec], list[int]]:
    """The flights to fit and, for each, the segment it is."""
    specs: list[FlightSpec] = []
    seg_of: list[int] = []
    index_of: dict[int, int] = {}
    n = len(fits)
    for k in range(n):
        f = fits[k]
        if f is None:
            continue
        ends_in_bounce = k < len(events) and events[k].kind == "bounce" and \
            f.ground_contact(side="after") is not None
        starts_at_bounce = k > 0 and events[k - 1].kind == "bounce"
        prev = index_of.get(k - 1)
        prev_anchored = prev is not None and specs[prev].kind == "contact" and \
            specs[prev].contact_side == "end"
        if ends_in_bounce:
            spec = FlightSpec("contact", f, contact_side="end")
        elif starts_at_bounce and prev_anchored and f.ground_contact(side="before"):
            spec = FlightSpec("bounce", f, link=prev)
        elif starts_at_bounce and prev is None and f.ground_contact(side="before"):
            spec = FlightSpec("contact", f, contact_side="start")
        else:
            spec = FlightSpec("free", f)
        index_of[k] = len(specs)
        specs.append(spec)
        seg_of.append(k)
    return specs, seg_of


def _pose_covs(rig: Rig) -> tuple[list[np.ndarray | None],
                                  list[tuple[np.ndarray, np.ndarray] | None]]:
    """The registration's pose covariance of the first two cameras, and the pose's
    response to their intrinsics (None where unknown)."""
    covs: list[np.ndarray | None] = []
    responses: list[tuple[np.ndarray, np.ndarray] | None] = []
    for pc in rig.cameras[:2]:
        cov = resp = None
        if rig.registration is not None:
            try:
                reg = rig.registration.camera(pc.name)
            except KeyError:
                reg = None
            if reg is not None:
                cov, resp = reg.pose_covariance(), reg.intrinsics_response()
        if cov is not None and (cov.shape != (6, 6) or not np.all(np.isfinite(cov))):
            cov = resp = None
        covs.append(cov)
        responses.append(resp)
    return covs, responses


def _prepare(rig: Rig, frames: np.ndarray, t: np.ndarray, xyz: np.ndarray, uv: np.ndarray,
             singles: Sequence[SingleView], fps: float, events, offset_frames: float,
             window_s: float) -> tuple[list[FlightSpec], Observations] | None:
    """The flights to fit (within ``window_s`` of the bounces) and their observations, or
    None when no flight can be fitted."""
    # The flights start from the points clear of the bounces; the pixel fit then takes
    # every observation up to the contact it fits (:meth:`PixelFit.in_flight`).
    fits = fit_segments(t, xyz, _windows(t, split(t, xyz, events), events, window_s),
                        sigma=POINT_SIGMA_M)
    segs = _windows(t, split(t, xyz, events, guard=0), events, window_s)
    specs, seg_of = _specs(events, fits)
    if not specs:
        return None
    cams, slots, uvs, flight = [], [], [], []
    spans = []
    for j, k in enumerate(seg_of):
        a, b = segs[k]
        for c in (0, 1):
            cams.append(np.full(b - a, c))
            slots.append(frames[a:b].astype(float))
            uvs.append(uv[a:b, c])
            flight.append(np.full(b - a, j))
        lo = frames[a] - (EDGE_FRAMES if k == 0 else 0.5)
        hi = frames[b - 1] + (EDGE_FRAMES if k == len(segs) - 1 else 0.5)
        spans.append((lo, hi))
    # A bounce's two flights share the frames between them (a gap where a player hid the
    # ball from one camera): a centre there joins the one it fits best.
    for j, spec in enumerate(specs):
        if spec.kind == "bounce" and 0 <= spec.link < j:
            i = spec.link
            spans[i], spans[j] = ((spans[i][0], max(spans[i][1], spans[j][0])),
                                  (min(spans[j][0], spans[i][1]), spans[j][1]))
    for sv in singles:
        best, best_d = -1, SINGLE_GATE_PX
        for j, (lo, hi) in enumerate(spans):
            if not lo <= sv.slot <= hi:
                continue
            f = specs[j].start
            ts = (sv.slot - (offset_frames if sv.camera == 1 else 0.0)) / fps
            pc = rig.cameras[sv.camera]
            pred = pc.camera.project(f.position(np.array([ts])), pc.R_cam_world,
                                     pc.t_cam_world)[0]
            d = float(np.hypot(*(pred - sv.uv)))
            if d <= best_d:
                best, best_d = j, d
        if best >= 0:
            cams.append(np.array([sv.camera]))
            slots.append(np.array([float(sv.slot)]))
            uvs.append(np.asarray(sv.uv, float)[None])
            flight.append(np.array([best]))
    obs = Observations(np.concatenate(cams).astype(int), np.concatenate(slots),
                       np.vstack(uvs), np.concatenate(flight).astype(int))
    return specs, obs


def _groups(specs: Sequence[FlightSpec]) -> list[list[int]]:
    """The flights joined by bounces (a flight and the one leaving its bounce), in order."""
    group_of: list[int] = []
    groups: list[list[int]] = []
    for j, spec in enumerate(specs):
        if spec.kind == "bounce" and 0 <= spec.link < j:
            g = group_of[spec.link]
            groups[g].append(j)
        else:
            g = len(groups)
            groups.append([j])
        group_of.append(g)
    return groups


def _largest_groups(specs: Sequence[FlightSpec], obs: Observations, n_flights: int
                    ) -> list[int]:
    """The flights of the groups with the most observations, at least ``n_flights`` of
    them when there are."""
    groups = _groups(specs)
    count = np.bincount(obs.flight, minlength=len(specs))
    ranked = sorted(groups, key=lambda g: -int(count[g].sum()))
    chosen: list[int] = []
    for g in ranked:
        if len(chosen) >= n_flights:
            break
        chosen.extend(g)
    return sorted(chosen)


def _subset(specs: Sequence[FlightSpec], obs: Observations, flights: Sequence[int]
            ) -> tuple[list[FlightSpec], Observations]:
    """The flights ``flights`` (whole groups) and their observations, renumbered."""
    new = {old: k for k, old in enumerate(flights)}
    sub = [replace(specs[f], link=new[specs[f].link]) if specs[f].kind == "bounce"
           else specs[f] for f in flights]
    keep = np.isin(obs.flight, list(flights))
    o = obs.subset(keep)
    return sub, Observations(o.camera, o.slot, o.uv, np.array([new[int(f)] for f in o.flight],
                                                              int))


def _drift(whole: PixelFit, obs: Observations) -> tuple[float, float] | None:
    """The offset's drift when the whole flights show one (:data:`DRIFT_SIGMAS`,
    :data:`DRIFT_FRAMES`); ``(rate, reference slot)``, else None."""
    if whole.rate is None:
        return None
    rate, sd = whole.rate
    span = float(np.ptp(obs.slot))
    if abs(rate) > DRIFT_SIGMAS * sd and abs(rate) * span / 1000.0 > DRIFT_FRAMES:
        return rate, whole.rate_ref_slot
    return None


def _confirmed_drift(fit_whole: Callable[..., PixelFit], all_obs: Observations,
                     offset_frames: float) -> bool:
    """Whether the drift the whole flights showed still shows with each flight's centring
    bias fitted (under a prior of one sigma of the pixel noise, :data:`~.pixel_fit.BIAS_SCALE`,
    not re-estimated). A check that cannot be fitted confirms it (as before the check).

    Frames that are not known to carry full-resolution colour may come from a codec whose
    motion prediction leaves a camera's ball behind along its image motion, by an amount that
    differs from one flight to the next: on two flights, one after the other, that passes for
    an offset that drifts. Two genlocked H.264 rallies of the tracking benchmark showed drifts
    of 0.2 and 0.4 frame per 1000 frames, beyond 5 sigma, and their offsets at the first frame
    came out 0.10 and 0.12 frame off. A real drift outlasts the biases; such a lag does not.
    ``fit_whole`` fits the whole flights given the remaining keywords of
    :func:`~.pixel_fit.fit_rally`; ``all_obs`` are the whole rally's observations, over whose
    span a drift is judged.
    """
    try:
        check = fit_whole(offset_frames=offset_frames, fit_rate=True, rescale_bias=False)
    except (ValueError, np.linalg.LinAlgError):
        return True
    return _drift(check, all_obs) is not None


def _flights_disagreement(fit_one: Callable[..., PixelFit], specs: Sequence[FlightSpec],
                          obs: Observations, offset_frames: float,
                          drift: tuple[float, float] | None) -> float:
    """How much more the flights' own offsets disagree than their sigmas allow: the Birge
    ratio ``sqrt(chi^2 / dof)`` of each flight's offset fitted alone about their weighted
    mean (R. T. Birge, "The calculation of errors by the method of least squares", Phys.
    Rev. 40, 207, 1932; the Particle Data Group's scale factor), at least 1; ``dof`` is
    ``n - 1``, ``n - 2`` with a drift, and the ratio 1 when no degree of freedom is left.

    Frames that may be compressed carry a lag along each flight's image motion that
    differs from one flight to the next (see :func:`_confirmed_drift`). To one flight such a
    lag and a time offset are the same thing, so the fit of the whole flights, whose model
    has no such lag, averages the flights' offsets as if each were exact to its pixel noise:
    on the tracking benchmark's H.264 rallies 3 offsets in 10 fell outside their 3 sigma
    (exact rig), the worst by 2.5 times; widened by this ratio, 1 does, by a tenth. Each
    flight is fitted free (no bounce joins it to the others), with the rig's uncertainty,
    whose pose errors also move each flight's offset its own way, but from the same errors
    in every flight: the chi^2 is generalized, over the flights' noise apart and the rig's
    shared part (on a registered rig that part mostly explains the disagreement of two
    flights, and the ratio stays near 1). A drift applied to the whole flights is taken off
    each flight's offset at its middle slot.
    ``fit_one`` fits one flight given the remaining arguments of
    :func:`~.pixel_fit.fit_rally`.
    """
    offsets, sigmas, factors = [], [], []
    for j, spec in enumerate(specs):
        one = obs.subset(obs.flight == j)
        one = Observations(one.camera, one.slot, one.uv, np.zeros(one.slot.size, int))
        try:
            f = fit_one([FlightSpec("free", spec.start)], one, offset_frames=offset_frames)
        except (ValueError, np.linalg.LinAlgError):
            continue
        if not (np.isfinite(f.offset_frames) and np.isfinite(f.offset_noise_sigma_frames)
                and f.offset_noise_sigma_frames > 0):
            continue
        offset = f.offset_frames
        if drift is not None:
            rate, ref = drift
            offset -= rate * (float(np.median(one.slot)) - ref) / 1000.0
        offsets.append(offset)
        sigmas.append(f.offset_noise_sigma_frames)
        factors.append(f.offset_rig_factor)
    dof = len(offsets) - 1 - (drift is not None)
    if dof < 1:
        return 1.0
    # The flights' offsets share the rig's error: their covariance is the pixel noise's,
    # apart, plus the rig's, from the same sources in every flight (pixel_fit.rig_factor).
    cov = np.diag(np.square(sigmas))
    if all(g is not None for g in factors) and len({g.size for g in factors}) == 1:
        G = np.array(factors)
        cov += G @ G.T
    o = np.asarray(offsets)
    inv = np.linalg.pinv(cov)
    ones = np.ones(o.size)
    mean = float(ones @ inv @ o) / float(ones @ inv @ ones)
    r = o - mean
    chi2 = float(r @ inv @ r)
    return max(1.0, float(np.sqrt(chi2 / dof)))


@dataclass(frozen=True)
class _OffsetEstimate:
    """The offset from the whole flights (see :func:`_estimate_offset`)."""

    offset_frames: float
    sigma: float
    noise_sigma: float
    prior: tuple[float, float]
    drift: tuple[float, float] | None
    drift_cov: np.ndarray | None


def _estimate_offset(rig: Rig, prepared: tuple[list[FlightSpec], Observations], fps: float,
                     offset_frames: float, covs, responses,
                     full_colour: tuple[bool | None, bool | None]) -> _OffsetEstimate:
    """The offset, and its drift when there is one, from the largest groups of the whole
    flights (``prepared``, with the whole rally's observations).

    The reported sigma counts the rig's uncertainty (a pose error along the ball's image
    motion passes for an offset); in frames that may be compressed its pixel part is widened
    by the flights' disagreement (:func:`_flights_disagreement`), and with a drift the
    offset and the rate are widened alike (``drift_cov``: the offset away from the drift's
    reference slot is extrapolated along the rate). The prior of the fits near the bounces,
    which propagate the same rig error themselves, is the whole fit's pixel-noise sigma, not
    the widened one: under the wider prior each bounce's own codec lag pulled the offset,
    and the bounce with it (an H.264 rally of the tracking benchmark went from 1.9 to
    3.8 mm).
    """
    specs, obs = _subset(*prepared, _largest_groups(*prepared, OFFSET_FLIGHTS))
    fit = partial(fit_rally, rig.cameras[:2], fps=fps, fit_offset=True, pose_covs=covs,
                  intrinsics=responses)
    fit_whole = partial(fit, specs, obs)
    whole = fit_whole(offset_frames=offset_frames, fit_rate=True, fit_bias=False)
    drift = _drift(whole, prepared[1])
    compressed = not both_full_colour(full_colour)
    if drift is not None and compressed and \
            not _confirmed_drift(fit_whole, prepared[1], whole.offset_frames):
        # no drift after all: the offset is fitted again as a constant
        drift = None
        whole = fit_whole(offset_frames=whole.offset_frames, fit_bias=False)
    noise_sd = whole.offset_noise_sigma_frames
    ratio = _flights_disagreement(partial(fit, fit_bias=False), specs, obs,
                                  whole.offset_frames, drift) if compressed else 1.0
    # the offset (and the rate): the pixel part widened, the rig's part kept
    i = [whole.model.i_offset] + ([whole.model.i_rate] if drift is not None else [])
    L = whole.rig_factor[i] if whole.rig_factor is not None else np.zeros((len(i), 0))
    shared = L @ L.T
    cov = ratio ** 2 * (whole.cov[np.ix_(i, i)] - shared) + shared
    return _OffsetEstimate(whole.offset_frames, float(np.sqrt(max(cov[0, 0], 0.0))),
                           ratio * noise_sd, (whole.offset_frames, max(noise_sd, 1e-4)),
                           drift, cov if drift is not None else None)


def analyse_pixels(rig: Rig, frames: np.ndarray, xyz: np.ndarray, uv: np.ndarray,
                   singles: Sequence[SingleView], fps: float, *, offset_frames: float = 0.0,
                   estimate_offset: bool = False, line_set: str = "singles",
                   serve_box: str | None = None, window_s: float = WINDOW_S,
                   full_colour: tuple[bool | None, bool | None] = (None, None)
                   ) -> PixelAnalysis:
    """Find the flights in the triangulated track, fit them in the pixels, call the bounces.

    Parameters
    ----------
    rig : Rig
        Registered to the court.
    frames : ndarray of int, shape (N,)
        Frame slot of each triangulated point (the left camera's; the right camera's slot
        is the same after the pairing).
    xyz : ndarray, shape (N, 3)
        The triangulated points (to find and start the flights).
    uv : ndarray, shape (N, 2, 2)
        The left and the right pixel centre of each point.
    singles : sequence of SingleView
    fps : float
    offset_frames : float
        The right camera's offset beyond the pairing (the start when estimated).
    estimate_offset : bool
    line_set, serve_box
        As for :func:`~.line_call.call_bounce`; the serve box applies to the first bounce,
        ``"auto"`` judges each rally's first one (:func:`~.serve.bounce_serve_boxes`).
    full_colour : (bool or None, bool or None)
        Whether each camera's frames carry full-resolution colour (see
        :func:`~.pixel_fit.fit_rally`).
    """
    t = frames / fps
    events = find_events(t, xyz)
    covs, responses = _pose_covs(rig)
    prior = drift = drift_cov = None
    offset_sd = noise_sd = 0.0
    try:
        if estimate_offset:
            # The offset from the whole flights first: the more of the ball's path, in more
            # directions across each image, the less a camera's centring error along the
            # ball's image motion passes for a time offset. The fit near the bounces then
            # refines it under that estimate as a prior.
            prepared = _prepare(rig, frames, t, xyz, uv, singles, fps, events, offset_frames,
                                np.inf)
            if prepared is not None:
                est = _estimate_offset(rig, prepared, fps, offset_frames, covs, responses,
                                       full_colour)
                offset_frames, offset_sd, noise_sd = est.offset_frames, est.sigma, est.noise_sigma
                prior, drift, drift_cov = est.prior, est.drift, est.drift_cov
        prepared = _prepare(rig, frames, t, xyz, uv, singles, fps, events, offset_frames,
                            window_s)
        if prepared is None:
            return PixelAnalysis((), (), 0, drift, offset_frames, offset_sd, noise_sd,
                                 drift_cov)
        specs = prepared[0]
        # Flights that share no bounce share nothing but the offset, whose estimate above
        # each takes as its prior: they are fitted apart (the cost grows with the rally's
        # length, not with its square).
        fits = [fit_rally(rig.cameras[:2], *_subset(*prepared, group), fps,
                          offset_frames=offset_frames, fit_offset=estimate_offset,
                          pose_covs=covs, intrinsics=responses, offset_prior=prior,
                          drift=drift, full_colour=full_colour)
                for group in _groups(specs)]
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise CourtsideError(f"the flights could not be fitted to the pixels: {exc}") from exc
    out = []
    fitted = [fb for fit in fits for fb in fit.bounces]
    boxes = bounce_serve_boxes(serve_box, t, xyz, events, [fb.t for fb in fitted])
    for fb, box in zip(fitted, boxes, strict=True):
        vn = abs(float(fb.v_in[2])) if np.isfinite(fb.v_in[2]) else abs(float(fb.v_out[2]))
        lc = call_skidding_bounce(fb.xy, fb.xy_end, fb.cov, normal_speed_mps=vn,
                                  line_set=line_set, serve_box=box)
        out.append(PixelBounce(fb, lc))
    return PixelAnalysis(tuple(fits), tuple(out), len(specs), drift, offset_frames,
                         offset_sd, noise_sd, drift_cov)
