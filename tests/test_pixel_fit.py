"""The rally fitted to the pixels: sub-frame offsets, the joint bounce, the uncertainty.

The observations are the truth simulator's ball (:mod:`courtside.core.synth.ball_truth`, not
the fitted model) projected by the synth's own lens, with pixel noise, at each camera's own
instants: no rendering, so each case runs in about a second.
"""

from __future__ import annotations

import numpy as np
import pytest

from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.rig import CameraRegistration, RegistrationReport, Rig
from courtside.core.geometry.rotations import rotation_from_rvec
from courtside.core.geometry.triangulate import triangulate
from courtside.core.synth.ball_truth import simulate_true_shot
from courtside.core.synth.lens import project_points
from courtside.core.synth.rally import courtside_rig
from courtside.core.tracking.detection import Candidate
from courtside.core.tracking.line_call import call_bounce, call_skidding_bounce
from courtside.core.tracking.offset_search import estimate_whole_offset
from courtside.core.tracking.pipeline import track_candidates
from courtside.core.tracking.pixel_analysis import analyse_pixels
from courtside.core.tracking.propagation import propagate
from courtside.core.tracking.sync import SyncReport, pair_by_slot

FPS = 340.0
RIG = courtside_rig()


def _shot(v0=(-28.0, -0.6, 2.0), w0=(0.0, -150.0, 0.0), p0=(10.0, 1.0, 1.1)):
    probe = simulate_true_shot(p0, v0, w0, 2.0, n_bounces_max=1)
    b = probe.bounces[0]
    return simulate_true_shot(p0, v0, w0, b.t_end + 0.2, n_bounces_max=1)


def _observe(shot, offset: float, noise_px: float, seed: int = 0, rig: Rig = RIG,
             drift: float = 0.0):
    """Each camera's ball centre in every frame: the right camera's frame j shows the
    instant (j - offset - drift j / 1000) / fps."""
    rng = np.random.default_rng(seed)
    n = int(np.floor(shot.t_end * FPS))
    out = []
    for c, off, rate in ((rig.cameras[0], 0.0, 0.0), (rig.cameras[1], offset, drift)):
        j = np.arange(-5, n + 5)
        t = (j - off - rate * j / 1000.0) / FPS
        keep = (t >= 0) & (t <= shot.t_end)
        j, t = j[keep], t[keep]
        uv, _ = project_points(c.camera, c.R_cam_world, c.t_cam_world, shot.positions(t))
        uv = uv + rng.normal(0, noise_px, uv.shape)
        out.append({int(a): uvk for a, uvk in zip(j, uv, strict=True)})
    return out


def _candidates(obs):
    return [[(j, [Candidate(float(u[0]), float(u[1]), 4.0, 0.9, 50, 1.0, 0.0, j)])
             for j, u in sorted(o.items())] for o in obs]


def _lossless() -> SyncReport:
    """A sync report for candidates from frames with full-resolution colour."""
    return SyncReport(full_colour=[True, True])


def _lag(obs: dict, shot, camera, lag_px: float, t_from: float, t_to: float) -> dict:
    """A camera's centres between ``t_from`` and ``t_to`` moved back along the ball's image
    motion by ``lag_px``, as a codec's motion prediction leaves them. Frame ``j`` is taken to
    show the instant ``j / FPS`` (the cameras genlocked)."""
    j = np.array(sorted(obs))
    t = np.clip(j / FPS, 0.0, shot.t_end - 1e-3)
    uv0, _ = project_points(camera.camera, camera.R_cam_world, camera.t_cam_world,
                            shot.positions(t))
    uv1, _ = project_points(camera.camera, camera.R_cam_world, camera.t_cam_world,
                            shot.positions(t + 1e-4))
    d = (uv1 - uv0) / np.linalg.norm(uv1 - uv0, axis=1, keepdims=True)
    d[(t < t_from) | (t >= t_to)] = 0.0
    return {int(a): obs[int(a)] - lag_px * dk for a, dk in zip(j, d, strict=True)}


def _analyse(shot, offset, noise_px, seed=0, given=None, rig: Rig = RIG,
             full_colour=(None, None), bias_px=(0.0, 0.0), lags=()):
    """The pixel analysis on frames paired at the offset's whole frames; ``bias_px`` shifts
    every left centre alike, each of ``lags``, ``(camera index, px, t_from, t_to)``, moves a
    camera's centres back along the ball's image motion (genlocked cameras only).
    ``full_colour`` is what the analysis is told of the frames."""
    obs = _observe(shot, offset, noise_px, seed, rig)
    obs[0] = {j: u + np.asarray(bias_px) for j, u in obs[0].items()}
    for c, px, t_from, t_to in lags:
        obs[c] = _lag(obs[c], shot, rig.cameras[c], px, t_from, t_to)
    shift = int(np.round(offset))
    slots = sorted(s for s in obs[0] if s + shift in obs[1])
    uv = np.array([[obs[0][s], obs[1][s + shift]] for s in slots])
    xyz = triangulate(uv[:, 0], uv[:, 1], rig).points
    res = analyse_pixels(rig, np.array(slots, float), xyz, uv, [], FPS,
                         offset_frames=0.0 if given is None else given - shift,
                         estimate_offset=given is None, full_colour=full_colour)
    return res, shift


@pytest.fixture(scope="module")
def shot():
    return _shot()


@pytest.mark.parametrize("offset", [0.0, 0.37, -1.62])
def test_the_offset_and_the_bounce_are_recovered_from_the_pixels(shot, offset):
    res, shift = _analyse(shot, offset, noise_px=0.2)
    fit = res
    assert abs(shift + fit.offset_frames - offset) < 0.02
    assert 0 < fit.offset_sigma_frames < 0.02
    (pb,) = res.bounces
    err = np.linalg.norm(pb.fitted.xy - shot.bounces[0].xy)
    assert err < 0.003, f"bounce {1000 * err:.2f} mm from the true first touch"
    # the lift-off is where the truth's ball leaves the court, after its skid
    assert np.linalg.norm(pb.fitted.xy_end - shot.bounces[0].xy_end) < 0.01
    assert 2e-3 < pb.fitted.contact_time_s < 8e-3


def test_a_given_fractional_offset_is_used_as_given(shot):
    res, shift = _analyse(shot, 0.37, noise_px=0.2, given=0.37)
    assert res.offset_sigma_frames == 0.0
    assert shift + res.offset_frames == pytest.approx(0.37)
    assert np.linalg.norm(res.bounces[0].fitted.xy - shot.bounces[0].xy) < 0.003


def test_ignoring_a_half_frame_offset_costs_millimetres(shot):
    """The point of the offset: the same pixels fitted as if genlocked land further off."""
    right, _ = _analyse(shot, 0.5, noise_px=0.1, given=0.5)
    wrong, _ = _analyse(shot, 0.5, noise_px=0.1, given=0.0)
    true = shot.bounces[0].xy
    assert np.linalg.norm(wrong.bounces[0].fitted.xy - true) > \
        3 * np.linalg.norm(right.bounces[0].fitted.xy - true)


def test_the_pixel_noise_is_estimated_and_the_sigma_follows_it(shot):
    """The reported sigma scales with the centres' noise, which the fit measures itself."""
    lo, _ = _analyse(shot, 0.2, noise_px=0.1, seed=1)
    hi, _ = _analyse(shot, 0.2, noise_px=0.4, seed=1)
    assert lo.fits[0].sigma_px == pytest.approx([0.1, 0.1], rel=0.3)
    assert hi.fits[0].sigma_px == pytest.approx([0.4, 0.4], rel=0.3)
    s_lo = np.sqrt(np.diag(lo.bounces[0].fitted.cov_xy))
    s_hi = np.sqrt(np.diag(hi.bounces[0].fitted.cov_xy))
    assert np.all(s_hi > 2.5 * s_lo)


def test_errors_over_noise_draws_match_the_reported_covariance(shot):
    """error/sigma along each axis over several noise draws: neither far below 1 (a sigma
    that cries wolf) nor far above (one that hides the error)."""
    z = []
    for seed in range(6):
        res, _ = _analyse(shot, 0.3, noise_px=0.3, seed=10 + seed)
        fb = res.bounces[0].fitted
        z.append((fb.xy - shot.bounces[0].xy) / np.sqrt(np.diag(fb.cov_xy)))
    rms = np.sqrt(np.mean(np.square(z), axis=0))
    assert np.all(rms < 2.5) and np.all(rms > 0.2), rms


def test_full_colour_frames_are_fitted_under_a_smaller_bias_prior(shot):
    """Centres without a persistent bias (white noise only) from frames whose colour is at
    full resolution: the bias prior's scale, re-estimated from the rally, falls to its floor,
    the sigma shrinks, and error/sigma is still near 1. Unknown colour keeps the cautious
    prior, whose sigma is about twice the error."""
    z = {False: [], True: []}
    sigma = {False: [], True: []}
    for seed in range(6):
        for full in (False, True):
            res, _ = _analyse(shot, 0.3, noise_px=0.3, seed=10 + seed,
                              full_colour=(True, True) if full else (None, None))
            fb = res.bounces[0].fitted
            s = np.sqrt(np.diag(fb.cov_xy))
            z[full].append((fb.xy - shot.bounces[0].xy) / s)
            sigma[full].append(s)
            scale = res.fits[0].model.bias_scale
            assert scale < 0.5 if full else scale == pytest.approx(1.0)
    assert np.all(np.mean(sigma[True], axis=0) < 0.8 * np.mean(sigma[False], axis=0))
    rms = np.sqrt(np.mean(np.square(z[True]), axis=0))
    assert np.all(rms > 0.35) and np.all(rms < 1.6), rms


def test_a_bias_the_cameras_disagree_on_raises_the_bias_prior(shot):
    """A whole pixel of bias (5 sigma of the noise) across the epipolar lines in the left
    camera: no flight can absorb it, the rally's own fit sees it, the prior's scale rises
    above 1, and the sigma covers the error it causes."""
    res, _ = _analyse(shot, 0.3, noise_px=0.2, seed=3, full_colour=(True, True),
                      bias_px=(0.0, 1.0))
    assert res.fits[0].model.bias_scale > 1.2
    fb = res.bounces[0].fitted
    err = (fb.xy - shot.bounces[0].xy) / np.sqrt(np.diag(fb.cov_xy))
    assert np.all(np.abs(err) < 3.0), err


def test_a_codecs_lag_that_differs_between_flights_is_not_taken_for_a_drift(shot):
    """A codec's motion prediction leaves a camera's ball behind along its image motion:
    here the left camera's by 0.15 px on the incoming flight and the right camera's on the
    outgoing one, which the fit of the whole flights reads as an offset that drifts. From
    frames that may be compressed, a drift must outlast each flight's centring bias to be
    believed, and this one does not; from frames declared lossless it is taken as real.
    (The offset itself is moved either way: to one flight, a lag along the motion and a time
    offset are the same thing.)"""
    tb = shot.bounces[0].t
    lags = ((0, 0.15, 0.0, tb), (1, 0.15, tb, np.inf))
    compressed, _ = _analyse(shot, 0.0, noise_px=0.05, seed=4, lags=lags,
                             full_colour=(False, False))
    lossless, _ = _analyse(shot, 0.0, noise_px=0.05, seed=4, lags=lags,
                           full_colour=(True, True))
    assert compressed.drift is None
    assert lossless.drift is not None


def test_the_offsets_sigma_widens_when_the_flights_disagree_on_it(shot):
    """The same lags, which to each flight are a time offset of its own, move the offset
    beyond 3 of its pixel-noise sigmas: in frames that may be compressed the sigma widens by
    how much the flights' own offsets disagree, and covers the error. Flights that agree
    leave it as frames declared lossless have it."""
    tb = shot.bounces[0].t
    lags = ((0, 0.15, 0.0, tb), (1, 0.15, tb, np.inf))
    agree, _ = _analyse(shot, 0.0, noise_px=0.05, seed=4)
    lossless, _ = _analyse(shot, 0.0, noise_px=0.05, seed=4, full_colour=(True, True))
    lagged, _ = _analyse(shot, 0.0, noise_px=0.05, seed=4, lags=lags)
    assert agree.offset_sigma_frames < 1.2 * lossless.offset_sigma_frames
    assert abs(lagged.offset_frames) > 3.0 * agree.offset_sigma_frames
    assert abs(lagged.offset_frames) < 3.0 * lagged.offset_sigma_frames
    assert lagged.offset_noise_sigma_frames == pytest.approx(lagged.offset_sigma_frames)


def test_the_registration_uncertainty_widens_the_bounce_covariance(shot):
    cov = np.diag([np.radians(0.01) ** 2] * 3 + [0.005 ** 2] * 3)
    cams = tuple(CameraRegistration(c.name, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.03, None, (),
                                    tuple(tuple(float(v) for v in r) for r in cov))
                 for c in RIG.cameras)
    registered = Rig(RIG.cameras, "court", registration=RegistrationReport("lines", cams))
    plain, _ = _analyse(shot, 0.0, noise_px=0.2, seed=3, given=0.0)
    wide, _ = _analyse(shot, 0.0, noise_px=0.2, seed=3, given=0.0, rig=registered)
    s0 = np.sqrt(np.diag(plain.bounces[0].fitted.cov_xy))
    s1 = np.sqrt(np.diag(wide.bounces[0].fitted.cov_xy))
    assert np.all(s1 > 1.5 * s0)
    assert wide.bounces[0].call.sigma_m > plain.bounces[0].call.sigma_m


def test_the_offsets_sigma_counts_the_rigs_uncertainty(shot):
    """A registered rig's pose error along the ball's image motion passes for a time
    offset: the offset's sigma counts it (drawn from the stated covariance, the errors stay
    within 3 sigma: 0.6 and 1.2 sigma here), while its pixel-noise part alone, kept for
    pooling over rallies, is exceeded 10 and 19 times."""
    from courtside.core.geometry.rig import PosedCamera

    cov = np.diag([np.radians(0.004) ** 2] * 3 + [0.002 ** 2] * 3)
    rng = np.random.default_rng(11)
    cams = tuple(CameraRegistration(c.name, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.03, None, (),
                                    tuple(tuple(float(v) for v in r) for r in cov))
                 for c in RIG.cameras)
    obs = _observe(shot, 0.3, 0.1, seed=5)
    slots = sorted(s for s in obs[0] if s in obs[1])
    uv = np.array([[obs[0][s], obs[1][s]] for s in slots])
    z_total, z_noise = [], []
    for _ in range(2):
        posed = []
        for c in RIG.cameras:
            d = rng.multivariate_normal(np.zeros(6), cov)
            dR = rotation_from_rvec(d[:3])
            posed.append(PosedCamera(c.name, c.camera, dR @ c.R_cam_world,
                                     dR @ c.t_cam_world + d[3:]))
        rig = Rig(tuple(posed), "court", registration=RegistrationReport("lines", cams))
        xyz = triangulate(uv[:, 0], uv[:, 1], rig).points
        res = analyse_pixels(rig, np.array(slots, float), xyz, uv, [], FPS,
                             estimate_offset=True)
        assert res.offset_sigma_frames > 1.5 * res.offset_noise_sigma_frames > 0
        err = res.offset_frames - 0.3
        z_total.append(err / res.offset_sigma_frames)
        z_noise.append(err / res.offset_noise_sigma_frames)
    assert np.max(np.abs(z_total)) < 3.0, z_total
    assert np.max(np.abs(z_noise)) > 3.0, z_noise


def test_the_rigs_factor_is_each_error_sources_response_in_fits_apart(shot):
    """Each flight fitted alone with the left camera's pose covariance: moving that camera
    by one sigma of one of its error sources (``rig_factor``'s columns) moves each flight's
    offset by that source's entry of the offset's rig factor, to first order. The columns
    are the same sources in both fits, which is what lets their covariance be read off."""
    from courtside.core.geometry.rig import PosedCamera
    from courtside.core.tracking.pixel_fit import FlightSpec, Observations, fit_rally
    from courtside.core.tracking.trajectory_fit import fit_segment

    obs = _observe(shot, 0.3, 0.05, seed=2)
    slots = np.array(sorted(s for s in obs[0] if s in obs[1]))
    uv = np.array([[obs[0][s], obs[1][s]] for s in slots])
    xyz = triangulate(uv[:, 0], uv[:, 1], RIG).points
    cov = np.diag([np.radians(0.01) ** 2] * 3 + [0.005 ** 2] * 3)
    w, v = np.linalg.eigh(cov)

    def fit(sel, rig, pose_cov):
        n = int(sel.sum())
        o = Observations(np.repeat([0, 1], n), np.tile(slots[sel], 2).astype(float),
                         np.vstack([uv[sel, 0], uv[sel, 1]]), np.zeros(2 * n, int))
        start = fit_segment(slots[sel] / FPS, xyz[sel], sigma=0.01)
        return fit_rally(rig.cameras[:2], [FlightSpec("free", start)], o, FPS,
                         offset_frames=0.3, fit_offset=True, pose_covs=(pose_cov, None),
                         fit_bias=False)

    tb = shot.bounces[0].t
    flights = (slots / FPS < tb - 0.02, slots / FPS > tb + 0.03)
    bases = [fit(sel, RIG, cov) for sel in flights]
    left = RIG.cameras[0]
    for k in (2, 4):    # a rotation, a shift
        d = np.sqrt(w[k]) * v[:, k]
        moved = Rig((PosedCamera(left.name, left.camera,
                                 rotation_from_rvec(d[:3]) @ left.R_cam_world,
                                 left.t_cam_world + d[3:]), RIG.cameras[1]), RIG.frame)
        for sel, base in zip(flights, bases, strict=True):
            delta = fit(sel, moved, None).offset_frames - base.offset_frames
            assert delta == pytest.approx(base.offset_rig_factor[k], rel=0.05, abs=2e-4)


def _compensating_response(pc, sigma_cx: float) -> np.ndarray:
    """The pose's response to one sigma of ``cx``: the small turn of the camera about its
    centre (about its y axis; over ``[r, t_cam_court]``, ``t`` turns too) that puts the
    court's points back where a principal point moved by ``sigma_cx`` had moved them,
    (6, 9)."""
    X = np.array([[-8.0, 0.0, 0.0]])
    cam = pc.camera
    moved = CameraModel(cam.fx, cam.fy, cam.cx + sigma_cx, cam.cy, cam.skew, cam.dist,
                        cam.image_size)
    best = None
    for a in (sigma_cx / cam.fx, -sigma_cx / cam.fx):
        r = np.array([0.0, a, 0.0])
        R = rotation_from_rvec(r) @ pc.R_cam_world
        t = rotation_from_rvec(r) @ pc.t_cam_world
        miss = np.abs(moved.project(X, R, t) -
                      cam.project(X, pc.R_cam_world, pc.t_cam_world)).max()
        if best is None or miss < best[0]:
            best = (miss, np.r_[r, t - pc.t_cam_world])
    assert best[0] < 0.05 * sigma_cx
    S = np.zeros((6, 9))
    S[:, 2] = best[1]
    return S


def test_an_intrinsics_error_is_propagated_with_the_pose_error_it_causes(shot):
    # a principal point known to 0.5 px, and the turn of the camera the line fit makes to
    # keep the court in place: taken alone the turn widens the bounce's covariance; taken
    # with the principal point's error it mostly cancels
    sig = np.zeros(9)
    sig[2] = 0.5

    def rig_with(response: bool) -> Rig:
        regs = []
        for pc in RIG.cameras:
            S = _compensating_response(pc, sig[2])
            regs.append(CameraRegistration(
                pc.name, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.03, None, (),
                tuple(tuple(float(v) for v in r) for r in S @ S.T),
                tuple(tuple(float(v) for v in r) for r in S) if response else None,
                tuple(float(v) for v in sig) if response else None))
        return Rig(RIG.cameras, "court", registration=RegistrationReport("lines", tuple(regs)))

    def sx(rig):
        res, _ = _analyse(shot, 0.0, noise_px=0.05, seed=4, given=0.0, rig=rig)
        return float(np.sqrt(res.bounces[0].fitted.cov_xy[0, 0]))

    plain, alone, joint = sx(RIG), sx(rig_with(False)), sx(rig_with(True))
    assert alone > 1.5 * plain
    assert joint < plain + 0.25 * (alone - plain), (plain, alone, joint)


def test_whole_frame_offset_from_the_candidates(shot):
    obs = _observe(shot, 7.3, noise_px=0.2)
    left, right = _candidates(obs)
    # a spare ball lying still in both views agrees at every shift: it must not decide
    still = [Candidate(300.0, 400.0, 4.0, 0.5, 50, 1.0, 0.0, 0),
             Candidate(900.0, 420.0, 4.0, 0.5, 50, 1.0, 0.0, 0)]
    left = [(j, c + [still[0]]) for j, c in left]
    right = [(j, c + [still[1]]) for j, c in right]
    whole = estimate_whole_offset(RIG, dict(left), dict(right))
    assert whole.shift == 7
    assert not whole.ambiguous


def test_track_candidates_estimates_the_offset_end_to_end(shot):
    obs = _observe(shot, -2.4, noise_px=0.2)
    left, right = _candidates(obs)
    track = track_candidates(RIG, left, right, FPS, offset=None)
    assert track.sync.method == "estimated"
    assert track.sync.offset_frames == pytest.approx(-2.4, abs=0.02)
    assert 0 < track.sync.offset_3sigma_frames < 0.05
    assert not track.warnings, track.warnings  # the shifted tails are not "shorter videos"
    (b,) = track.bounces
    assert np.linalg.norm(b.xy - shot.bounces[0].xy) < 0.004
    given = track_candidates(RIG, left, right, FPS, offset=-2.4)
    assert given.sync.method == "given" and given.sync.offset_frames == pytest.approx(-2.4)


def test_pairing_at_a_shift_skips_what_lies_outside_the_overlap():
    left = [(i, f"L{i}") for i in range(10)]
    right = [(j, f"R{j}") for j in range(10)]
    rep = SyncReport()
    pairs = list(pair_by_slot(left, right, rep, shift=3))
    assert [p[0] for p in pairs] == list(range(7))
    assert pairs[0] == (0, "L0", "R3")
    assert rep.warnings() == []
    rep = SyncReport()
    pairs = list(pair_by_slot(left, right, rep, shift=-2))
    assert pairs[0] == (2, "L2", "R0") and pairs[-1] == (9, "L9", "R7")
    assert rep.warnings() == []
    # a right video really shorter than the left still says so
    rep = SyncReport()
    list(pair_by_slot(left, right[:4], rep, shift=1))
    assert rep.ended_first == "right"


def test_a_skidding_footprint_is_called_by_its_most_inside_patch():
    cov = np.diag([1e-6] * 4)
    # touching down 45 mm beyond the baseline's outer edge (x = -11.885): a disc there is OUT
    touch = np.array([-11.93, 0.0])
    assert call_bounce(touch, cov[:2, :2], normal_speed_mps=8.0).call == "OUT"
    # skidding 60 mm back towards the court, the patch at mid-contact reaches the line: IN
    back = call_skidding_bounce(touch, np.array([-11.87, 0.0]), cov, normal_speed_mps=8.0)
    assert back.call == "IN" and back.line == "near_baseline"
    # skidding away from the court it stays OUT
    away = call_skidding_bounce(touch, np.array([-11.99, 0.0]), cov, normal_speed_mps=8.0)
    assert away.call == "OUT"
    # without a skid it is the disc of call_bounce, with the stiffness's share in sigma
    same = call_skidding_bounce(touch, touch, cov, normal_speed_mps=8.0)
    disc = call_bounce(touch, cov[:2, :2], normal_speed_mps=8.0)
    assert same.margin_m == pytest.approx(disc.margin_m, abs=1e-4)
    assert same.sigma_m > disc.sigma_m


def test_propagation_reads_any_times_off_one_grid_accurately():
    t = np.sort(np.random.default_rng(0).uniform(-0.4, 0.6, 300))
    coarse = propagate([0, 0, 1], [30.0, 1.0, 3.0], [0, 120.0, 0], 0.0, t)
    fine = propagate([0, 0, 1], [30.0, 1.0, 3.0], [0, 120.0, 0], 0.0, t, h_max=2e-4)
    assert np.abs(coarse - fine)[..., :3].max() < 1e-6     # a micrometre
    assert np.abs(coarse - fine)[..., 3:].max() < 1e-5


def test_clocks_that_run_at_different_rates_are_followed_and_reported(shot):
    """A right camera whose clock runs 0.2 % fast: its offset grows by 2 frames per 1000
    frames, half a frame over this rally. The track follows the drift, says so, and still
    places the bounce. (A drift of 50 ppm, a quartz clock's, shows only over rallies of
    several seconds.) The frames are declared lossless: at 0.2 px, a drift in frames that
    may be compressed must be larger to outlast a bias per flight (the next test)."""
    obs = _observe(shot, 0.3, noise_px=0.2, drift=2.0)
    left, right = _candidates(obs)
    track = track_candidates(RIG, left, right, FPS, offset=None, sync=_lossless())
    assert track.sync.drift_per_1000_frames == pytest.approx(2.0, abs=0.6)
    assert track.sync.offset_frames == pytest.approx(0.3, abs=0.03)   # at frame 0
    assert any("different rates" in w for w in track.warnings)
    assert np.linalg.norm(track.bounces[0].xy - shot.bounces[0].xy) < 0.004
    steady = track_candidates(RIG, *_candidates(_observe(shot, 0.3, noise_px=0.2)), FPS,
                              offset=None, sync=_lossless())
    assert steady.sync.drift_per_1000_frames == 0.0
    assert not any("different rates" in w for w in steady.warnings)


def test_the_offset_at_frame_0_counts_the_drifts_uncertainty(shot):
    """The same drift in a rally 2000 frames into the video: the offset at frame 0 is
    extrapolated 2000 frames back along the fitted rate, and its 3 sigma counts the rate's
    error (here 0.11 frame off, where the offset's own 3 sigma at the rally is 0.04)."""
    obs = _observe(shot, 0.3, noise_px=0.2, drift=2.0)
    late = [{j + 2000: u for j, u in o.items()} for o in obs]
    track = track_candidates(RIG, *_candidates(late), FPS, offset=None, sync=_lossless())
    assert track.sync.drift_per_1000_frames == pytest.approx(2.0, abs=0.6)
    err = track.sync.offset_frames - (0.3 - 2.0 * 2000 / 1000)
    assert abs(err) < track.sync.offset_3sigma_frames < 3.0


def test_a_drift_is_still_found_in_frames_that_may_be_compressed(shot):
    """From frames that may be compressed a drift must outlast each flight's centring bias,
    whose prior is the pixel noise: with centres as good as H.264's at 30 Mbit/s (0.05 px),
    drifts of 1 and 2 frames per 1000 are still found over this rally of 0.8 s. (With
    0.2 px centres a bias per flight could explain even 2 per 1000, and none is reported.)"""
    for rate in (1.0, 2.0):
        left, right = _candidates(_observe(shot, 0.3, noise_px=0.05, drift=rate))
        track = track_candidates(RIG, left, right, FPS, offset=None,
                                 sync=SyncReport(full_colour=[False, False]))
        assert track.sync.drift_per_1000_frames == pytest.approx(rate, abs=0.3)
        assert track.sync.offset_frames == pytest.approx(0.3, abs=0.03)   # at frame 0
        assert any("different rates" in w for w in track.warnings)
    left, right = _candidates(_observe(shot, 0.3, noise_px=0.2, drift=1.0))
    noisy = track_candidates(RIG, left, right, FPS, offset=None,
                             sync=SyncReport(full_colour=[False, False]))
    assert noisy.sync.drift_per_1000_frames == 0.0


def test_frames_seen_by_one_camera_still_constrain_the_flight(shot):
    """The right camera loses the ball for the 12 frames before the bounce (a player in
    front of it): those frames make no 3D point, but the left camera's centres in them
    still join the flight, and the bounce stays within millimetres."""
    obs = _observe(shot, 0.0, noise_px=0.2)
    left, right = _candidates(obs)
    j_bounce = int(shot.bounces[0].t * FPS)
    hidden = set(range(j_bounce - 12, j_bounce))
    right = [(j, [] if j in hidden else c) for j, c in right]
    track = track_candidates(RIG, left, right, FPS, offset=0.0)
    assert not any(p.frame in hidden for p in track.points)
    assert any("left camera only" in g.reason for g in track.gaps)
    (b,) = track.bounces
    assert np.linalg.norm(b.xy - shot.bounces[0].xy) < 0.003
    # the same without the one-camera frames lands further off
    points_only = track_candidates(RIG, [(j, [] if j in hidden else c) for j, c in left],
                                   right, FPS, offset=0.0)
    assert np.linalg.norm(points_only.bounces[0].xy - shot.bounces[0].xy) > \
        np.linalg.norm(b.xy - shot.bounces[0].xy)


def test_a_bounce_hidden_from_one_camera_is_still_found_and_located(shot):
    """The right camera loses the ball for 30 frames around the bounce (the receiver in
    front of it): the track has no 3D point near the ground, yet the bounce is found in the
    gap (down into it, up out of it), and the left camera's centres in it locate it."""
    obs = _observe(shot, 0.0, noise_px=0.2)
    left, right = _candidates(obs)
    j_bounce = int(shot.bounces[0].t * FPS)
    hidden = set(range(j_bounce - 15, j_bounce + 15))
    right = [(j, [] if j in hidden else c) for j, c in right]
    track = track_candidates(RIG, left, right, FPS, offset=0.0)
    assert min(p.xyz[2] for p in track.points) > 0.15     # nothing seen near the ground
    (b,) = track.bounces
    assert np.linalg.norm(b.xy - shot.bounces[0].xy) < 0.01
    err = (b.xy - shot.bounces[0].xy) / np.sqrt(np.diag(b.cov_xy))
    assert np.all(np.abs(err) < 4.0), err
