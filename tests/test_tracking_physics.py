"""Ball flight, bounce, trajectory fits and stereo triangulation on simulated data."""

import numpy as np
import pytest

from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.rig import PosedCamera, Rig
from courtside.core.geometry.rotations import look_at
from courtside.core.geometry.triangulate import triangulate
from courtside.core.tracking import (
    BALL_RADIUS,
    DEFAULT_BALL,
    GRAVITY,
    bounce,
    bounce_point,
    fit_segment,
    simulate_flight,
    simulate_shot,
)

FPS = 340.0
ALPHA = 0.55  # the bounce model's default inertia factor


def _contact_x(w0):
    t = np.linspace(0.0, 2.0, 201)
    flight = simulate_flight([-11.5, 0.0, 1.0], [25.0, 0.0, 5.0], w0, t)
    assert flight.contact_time is not None
    return flight.contact_position[0]


# --- flight -------------------------------------------------------------------------------
def test_a_dropped_ball_first_falls_freely():
    t = np.linspace(0.0, 0.2, 21)
    flight = simulate_flight([0.0, 0.0, 2.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], t)
    fall = 2.0 - flight.positions[:, 2]
    assert np.allclose(fall, 0.5 * GRAVITY * t**2, rtol=3e-3, atol=1e-9)
    assert flight.contact_time is None


def test_a_long_drop_tends_to_terminal_speed():
    t = np.linspace(0.0, 10.0, 101)
    flight = simulate_flight([0.0, 0.0, 500.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], t)
    speed = np.linalg.norm(flight.velocities, axis=1)
    v_terminal = np.sqrt(GRAVITY / (DEFAULT_BALL.k_aero * DEFAULT_BALL.drag_cd))  # ~22 m/s
    assert np.all(np.diff(speed) > 0)
    assert np.all(np.diff(np.diff(speed)) < 0)  # the speed gain shrinks
    assert speed[-1] == pytest.approx(v_terminal, rel=0.01)


def test_drag_slows_a_fast_serve_plausibly():
    t = np.linspace(0.0, 0.6, 6001)
    flight = simulate_flight([-10.0, 0.0, 3.0], [50.0, 0.0, 0.0], [0.0, 0.0, 0.0], t)
    i = np.searchsorted(flight.positions[:, 0], 10.0)
    v_after_20m = np.linalg.norm(flight.velocities[i])
    loss = 1.0 - v_after_20m / 50.0
    # A horizontal ball loses speed as v = v0 exp(-k C_D x): ~33 % over 20 m at C_D = 0.55.
    assert 0.2 < loss < 0.4
    closed_form = 1.0 - np.exp(-DEFAULT_BALL.k_aero * DEFAULT_BALL.drag_cd * 20.0)
    assert loss == pytest.approx(closed_form, abs=0.01)


def test_topspin_dips_earlier_and_backspin_floats_longer():
    flat = _contact_x([0.0, 0.0, 0.0])
    topspin = _contact_x([0.0, 300.0, 0.0])  # +y spin: the ball's top moves towards +x
    backspin = _contact_x([0.0, -300.0, 0.0])
    assert topspin < flat - 0.5
    assert backspin > flat + 0.5


# --- bounce -------------------------------------------------------------------------------
def test_a_steep_ball_without_spin_grips_and_leaves_rolling():
    v_out, w_out = bounce([15.0, 0.0, -6.0], [0.0, 0.0, 0.0], e_z=0.75, friction_mu=0.6)
    assert v_out[2] == pytest.approx(0.75 * 6.0)
    # Grip: the horizontal impulse 15 alpha / (1 + alpha) = 5.3 m/s is within mu J_n = 6.3 m/s.
    assert v_out[0] == pytest.approx(15.0 / (1.0 + ALPHA))
    assert w_out[1] == pytest.approx(v_out[0] / BALL_RADIUS)  # topspin, rolling
    assert v_out[1] == w_out[0] == w_out[2] == 0.0


def test_a_skidding_ball_slides_throughout_and_gains_less_spin():
    v_out, w_out = bounce([25.0, 0.0, -3.0], [0.0, 0.0, 0.0], e_z=0.75, friction_mu=0.6)
    impulse = 0.6 * (1.0 + 0.75) * 3.0  # mu J_n, per unit mass
    assert v_out[2] == pytest.approx(2.25)
    assert v_out[0] == pytest.approx(25.0 - impulse)
    assert w_out[1] == pytest.approx(impulse / (ALPHA * BALL_RADIUS))
    assert v_out[0] - BALL_RADIUS * w_out[1] > 0  # still slipping forward at take-off


def test_a_ball_rolling_in_keeps_its_horizontal_speed():
    v_out, w_out = bounce([12.0, 0.0, -5.0], [0.0, 12.0 / BALL_RADIUS, 0.0])
    assert v_out[0] == pytest.approx(12.0)
    assert w_out[1] == pytest.approx(12.0 / BALL_RADIUS)


def test_shot_bounces_touch_the_ground_at_the_contact_points():
    shot = simulate_shot([-11.0, 1.0, 1.0], [25.0, -1.0, 3.0], [0.0, 150.0, 0.0], 3.0,
                         n_bounces_max=2)
    assert len(shot.bounces) == 2
    for b in shot.bounces:
        p = shot.positions(np.array([b.t]))[0]
        assert p[2] == pytest.approx(BALL_RADIUS, abs=1e-9)
        assert np.allclose(p[:2], b.xy, atol=1e-9)
        assert b.v_out[2] == pytest.approx(-0.75 * b.v_in[2])
    t = np.linspace(shot.t_start, shot.t_end, 500)
    assert np.all(shot.positions(t)[:, 2] >= BALL_RADIUS - 1e-9)


# --- trajectory fit -----------------------------------------------------------------------
@pytest.fixture(scope="module")
def shot():
    return simulate_shot([-11.0, 1.0, 1.0], [25.0, -1.0, 3.0], [0.0, 0.0, 0.0], 1.5,
                         n_bounces_max=1)


def _samples(shot, t, seed):
    rng = np.random.default_rng(seed)
    return shot.positions(t) + rng.normal(0.0, 0.005, (t.size, 3))


def _windows(shot):
    b = shot.bounces[0]
    n = int(0.3 * FPS)
    return b.t - 0.3 + np.arange(n) / FPS, b.t + (np.arange(n) + 0.5) / FPS


def test_fit_recovers_the_launch_and_the_contact_from_noisy_samples(shot):
    t_in, _ = _windows(shot)
    contact_errors, contact_sigmas = [], []
    for seed in range(8):
        fit = fit_segment(t_in, _samples(shot, t_in, seed), sigma=0.005)
        assert np.linalg.norm(fit.p0 - shot.positions(t_in[:1])[0]) < 0.01
        assert np.linalg.norm(fit.v0 - shot.velocities(t_in[:1])[0]) < 0.05
        assert fit.rms_m == pytest.approx(0.005 * np.sqrt(3), rel=0.15)
        contact = fit.ground_contact(BALL_RADIUS)
        assert abs(contact.t - shot.bounces[0].t) < 1e-3
        contact_errors.append(contact.xy - shot.bounces[0].xy)
        contact_sigmas.append(np.sqrt(np.diag(contact.cov_xy)))
    # Extrapolating a 0.3 s flight to the ground: a few mm along the court, ~1 mm across,
    # and the propagated covariance says so.
    rms = np.sqrt(np.mean(np.square(contact_errors), axis=0))
    sigma = np.mean(contact_sigmas, axis=0)
    assert np.all(rms < [0.008, 0.002])
    assert np.all((rms > 0.5 * sigma) & (rms < 2.2 * sigma))


def test_bounce_point_merges_incoming_and_outgoing_fits(shot):
    # The outgoing flight carries the topspin the bounce gave it: fit the spin too.
    t_in, t_out = _windows(shot)
    errors, sigmas = [], []
    for seed in range(4):
        incoming = fit_segment(t_in, _samples(shot, t_in, 10 + seed), sigma=0.005,
                               fit_spin=True)
        outgoing = fit_segment(t_out, _samples(shot, t_out, 20 + seed), sigma=0.005,
                               fit_spin=True)
        est = bounce_point(incoming, outgoing, BALL_RADIUS)
        errors.append(np.linalg.norm(est.xy - shot.bounces[0].xy))
        sigmas.append(np.linalg.norm(est.sigma_m))
        assert np.trace(est.cov_xy) < np.trace(est.incoming.cov_xy)
    errors, sigmas = np.array(errors), np.array(sigmas)
    assert np.median(errors) < 0.005
    assert np.all(errors < 3.5 * sigmas)
    assert 0.3 < np.sqrt(np.mean(errors**2)) / np.mean(sigmas) < 3.0


# --- triangulation ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def court_rig():
    target = np.array([6.0, 0.0, 0.5])
    cams = []
    for name, centre, dist in (
        ("left", [0.0, -8.0, 4.0], [-0.08, 0.02, 0.001, -0.0005, 0.0]),
        ("right", [12.0, -8.0, 4.0], [-0.05, 0.01, -0.0008, 0.0004, 0.0]),
    ):
        R, t = look_at(centre, target)
        cam = CameraModel(1400.0, 1400.0, 640.0, 360.0, 0.0, dist, (1280, 720))
        cams.append(PosedCamera(name, cam, R, t))
    return Rig(tuple(cams), frame="court")


def _points_seen_by_both(rig, n, seed):
    rng = np.random.default_rng(seed)
    X = np.column_stack([rng.uniform(3.0, 9.0, n), rng.uniform(-3.0, 3.0, n),
                         rng.uniform(0.0, 2.0, n)])
    uv = [c.camera.project(X, c.R_cam_world, c.t_cam_world) for c in rig.cameras]
    inside = np.ones(n, bool)
    for p in uv:
        inside &= (p[:, 0] > 0) & (p[:, 0] < 1279) & (p[:, 1] > 0) & (p[:, 1] < 719)
    return X[inside], uv[0][inside], uv[1][inside]


@pytest.mark.parametrize("method", ["dlt", "optimal"])
def test_noise_free_pixels_triangulate_exactly(court_rig, method):
    X, uv_l, uv_r = _points_seen_by_both(court_rig, 300, 0)
    assert len(X) > 100
    res = triangulate(uv_l, uv_r, court_rig, method=method)
    assert np.max(np.linalg.norm(res.points - X, axis=1)) < 1e-6
    assert np.max(res.reprojection_px) < 1e-6


def test_optimal_triangulation_beats_dlt_under_pixel_noise(court_rig):
    X, uv_l, uv_r = _points_seen_by_both(court_rig, 3000, 1)
    rng = np.random.default_rng(2)
    sigma = 0.3
    nl = uv_l + rng.normal(0.0, sigma, uv_l.shape)
    nr = uv_r + rng.normal(0.0, sigma, uv_r.shape)
    dlt = triangulate(nl, nr, court_rig, method="dlt")
    opt = triangulate(nl, nr, court_rig, method="optimal")
    err_dlt = np.linalg.norm(dlt.points - X, axis=1)
    err_opt = np.linalg.norm(opt.points - X, axis=1)
    assert np.mean(err_opt) <= np.mean(err_dlt)
    assert np.mean(err_opt) < 0.005  # millimetres at ~10 m range
    # Four pixel coordinates, three unknowns: the optimal residual has one degree of freedom,
    # so the summed squared reprojection error per point averages sigma^2.
    chi = np.sqrt(np.mean(np.sum(opt.reprojection_px**2, axis=1)))
    assert chi == pytest.approx(sigma, rel=0.1)
    assert np.mean(np.sum(opt.reprojection_px**2, axis=1)) <= np.mean(
        np.sum(dlt.reprojection_px**2, axis=1))
