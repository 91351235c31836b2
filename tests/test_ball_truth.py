"""The benchmark's truth simulator of a tennis ball: its flight, its bounce, and that it is not
the model the tracker fits."""

from itertools import islice

import numpy as np
import pytest

from courtside.core.synth.ball_truth import (
    DEFAULT_TRUE_BALL,
    DEFAULT_TRUE_COURT,
    STANDARD_GRAVITY,
    TrueBall,
    TrueCourt,
    TrueWind,
    drag_coefficient,
    lift_coefficient,
    simulate_true_shot,
    spin_decay_rate,
)
from courtside.core.synth.rally import RallyRenderer, courtside_rig

R = DEFAULT_TRUE_BALL.radius
TOUCHING = R + 1e-5  # a start height from which the ball touches the court at once
GROUNDSTROKE = ([11.0, 0.0, 1.0], [-25.0, 0.0, 4.0], [0.0, -200.0, 0.0])  # topspin, to -x


def _bounce_from(v_in, w_in=(0.0, 0.0, 0.0), court=DEFAULT_TRUE_COURT):
    shot = simulate_true_shot([0.0, 0.0, TOUCHING], v_in, w_in, 0.012, court=court,
                              n_bounces_max=1)
    assert len(shot.bounces) == 1
    return shot, shot.bounces[0]


def _energy(shot, t):
    m = DEFAULT_TRUE_BALL.mass
    inertia = DEFAULT_TRUE_BALL.inertia_factor * m * R**2
    p, v, w = shot.positions(t), shot.velocities(t), shot.angular_velocities(t)
    return (0.5 * m * np.sum(v * v, axis=1) + 0.5 * inertia * np.sum(w * w, axis=1)
            + m * STANDARD_GRAVITY * p[:, 2])


# --- the bounce -------------------------------------------------------------------------
def test_a_ball_dropped_from_the_itf_height_bounces_like_a_tennis_ball():
    shot = simulate_true_shot([0.0, 0.0, 2.54], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 1.0,
                              n_bounces_max=1)
    b = shot.bounces[0]
    assert 0.72 < b.vertical_cor < 0.78            # ITF: 0.73-0.76 off concrete
    assert 0.003 < b.contact_time_s < 0.007
    assert 0.005 < b.max_compression_m < 0.02
    assert np.allclose(b.xy_end, 0.0, atol=1e-9)    # no spin, no slip: straight back up


def test_restitution_falls_slowly_as_the_impact_gets_harder():
    cors = [_bounce_from([0.0, 0.0, -v])[1].vertical_cor for v in (5.0, 10.0, 15.0, 20.0)]
    assert np.all(np.diff(cors) < 0)
    assert 0.68 < min(cors) and max(cors) < 0.80
    times = [_bounce_from([0.0, 0.0, -v])[1].contact_time_s for v in (5.0, 20.0)]
    assert times[1] < times[0] < 0.007 and times[1] > 0.003


def test_during_the_contact_the_centre_is_that_of_the_compressed_ball():
    shot, b = _bounce_from([-15.0, 0.0, -5.0])
    t = np.linspace(b.t, b.t_end, 101)[1:-1]
    z = shot.positions(t)[:, 2]
    assert np.all(z < R) and np.all(shot.in_contact(t))
    assert np.isclose(R - shot.positions([b.t_mid])[0, 2], b.max_compression_m, atol=1e-12)
    assert b.max_compression_m >= R - z.min() - 1e-12
    assert np.allclose(shot.positions([b.t_mid])[0, :2], b.xy_mid)
    assert not shot.in_contact([0.5 * b.t, b.t_end + 1e-4]).any()


def test_topspin_leaves_faster_and_lower_than_backspin():
    # ball moving to -x: topspin turns its top towards -x, a spin about -y
    _, top = _bounce_from([-15.0, 0.0, -5.0], [0.0, -300.0, 0.0])
    _, back = _bounce_from([-15.0, 0.0, -5.0], [0.0, 300.0, 0.0])
    assert -top.v_out[0] > -back.v_out[0] + 1.0
    angle = [np.arctan2(b.v_out[2], -b.v_out[0]) for b in (top, back)]
    assert angle[0] < angle[1] - np.radians(2.0)
    assert back.skid_m > top.skid_m


def test_a_low_ball_slides_throughout_and_a_steep_one_grips_and_overspins():
    # Cross 2002: at low angles a ball without spin slides through the bounce; at higher
    # angles it grips, the friction reverses, and it leaves spinning faster than rolling
    _, low = _bounce_from([-12.0 * np.cos(np.radians(15)), 0.0, -12.0 * np.sin(np.radians(15))])
    shot, steep = _bounce_from([-6.0, 0.0, -10.0])
    assert not low.gripped and steep.gripped
    assert [s.kind for s in shot.segments[1:-1]] == ["slide", "grip", "slide"]
    assert R * -steep.w_out[1] > -steep.v_out[0]      # overspin (w_y < 0 turns forward)
    t = np.linspace(steep.t, steep.t_end, 400)
    ax = np.gradient(shot.velocities(t)[:, 0], t)
    assert ax.max() > 50.0 and ax.min() < -50.0       # the friction force reverses


def test_a_shot_ends_at_the_touch_after_its_last_allowed_bounce():
    p0, v0, w0 = GROUNDSTROKE
    shot = simulate_true_shot(p0, v0, w0, 3.0, n_bounces_max=1)
    assert len(shot.bounces) == 1
    assert np.isclose(shot.positions([shot.t_end])[0, 2], R, atol=1e-9)
    assert shot.t_end > shot.bounces[0].t_end


def test_a_ball_left_bouncing_comes_to_rest_on_the_court_not_through_it():
    shot = simulate_true_shot([0.0, 0.0, 0.05], [0.5, 0.0, 0.0], [0.0, 0.0, 0.0], 5.0,
                              n_bounces_max=100)
    assert 3 < len(shot.bounces) < 100 and shot.t_end < 5.0
    heights = [-b.v_in[2] for b in shot.bounces]
    assert np.all(np.diff(heights) < 0)
    z = shot.positions(np.linspace(shot.t_start, shot.t_end, 5000))[:, 2]
    assert z.min() >= R - max(b.max_compression_m for b in shot.bounces) - 1e-12


# --- the flight -------------------------------------------------------------------------
def test_energy_never_increases_in_flight_in_still_air():
    p0, v0, w0 = GROUNDSTROKE
    shot = simulate_true_shot(p0, v0, w0, 3.0, n_bounces_max=2)
    for seg in shot.segments:
        if seg.kind == "flight":
            e = _energy(shot, np.linspace(seg.t_start, seg.t_end, 300))
            assert np.all(np.diff(e) <= 1e-9 * e[0])
            assert e[-1] < e[0]


def test_without_spin_or_wind_the_ball_stays_in_its_vertical_plane():
    heading = np.array([-0.8, 0.6, 0.0])
    shot = simulate_true_shot([10.0, -3.0, 1.0], 22.0 * heading + [0.0, 0.0, 5.0], [0, 0, 0],
                              3.0, n_bounces_max=2)
    assert len(shot.bounces) == 2
    t = np.linspace(shot.t_start, shot.t_end, 2000)
    off_plane = (shot.positions(t)[:, :2] - [10.0, -3.0]) @ np.array([0.6, 0.8])
    assert np.abs(off_plane).max() < 1e-9


def test_a_crosswind_drifts_the_ball_with_it():
    p0, v0, w0 = GROUNDSTROKE
    calm = simulate_true_shot(p0, v0, w0, 2.0, n_bounces_max=1).bounces[0].xy
    left = simulate_true_shot(p0, v0, w0, 2.0, wind_mps=(0.0, 3.0, 0.0),
                              n_bounces_max=1).bounces[0].xy
    right = simulate_true_shot(p0, v0, w0, 2.0, wind_mps=TrueWind(mean_mps=(0.0, -3.0, 0.0)),
                               n_bounces_max=1).bounces[0].xy
    assert calm[1] == pytest.approx(0.0, abs=1e-9)
    assert 0.1 < left[1] < 1.0 and np.isclose(right[1], -left[1], rtol=1e-6)


def test_a_gust_varies_the_wind_smoothly():
    gust = TrueWind(mean_mps=(1.0, 0.0, 0.0), gust_mps=(0.0, 2.0, 0.0), gust_period_s=2.0)
    assert np.allclose(gust.velocity(0.5), [1.0, 2.0, 0.0])
    assert np.allclose(gust.velocity(1.5), [1.0, -2.0, 0.0])
    p0, v0, w0 = GROUNDSTROKE
    steady = simulate_true_shot(p0, v0, w0, 2.0, n_bounces_max=1).bounces[0].xy
    gusty = simulate_true_shot(p0, v0, w0, 2.0, wind_mps=gust, n_bounces_max=1).bounces[0].xy
    assert np.linalg.norm(gusty - steady) > 0.01


def test_spin_decays_monotonically_at_the_rate_of_the_air_torque():
    p0, v0, w0 = GROUNDSTROKE
    shot = simulate_true_shot(p0, v0, w0, 3.0, n_bounces_max=1)
    seg = shot.segments[0]
    t = np.linspace(seg.t_start, seg.t_end, 400)
    spin = np.linalg.norm(shot.angular_velocities(t), axis=1)
    assert np.all(np.diff(spin) < 0)
    speed = np.linalg.norm(shot.velocities(t), axis=1)
    expected = 200.0 * np.exp(-np.trapezoid(spin_decay_rate(speed), t))
    assert spin[-1] == pytest.approx(expected, rel=1e-3)
    assert 2.0 < 1.0 / spin_decay_rate(30.0) < 6.0    # a time constant of a few seconds
    assert 0.05 < 1.0 - spin[-1] / 200.0 < 0.3         # lost over a 0.8 s flight


def test_the_drag_coefficient_falls_with_speed_and_rises_with_spin():
    cd = drag_coefficient(np.array([5.0, 15.0, 30.0, 50.0, 70.0]))
    assert np.all(np.diff(cd) < 0)
    assert 0.5 < cd.min() and cd.max() < 0.65
    assert drag_coefficient(30.0, 0.2) > drag_coefficient(30.0, 0.1) > drag_coefficient(30.0)
    # Stepanek 1988: C_L = 1 / (2.022 + 0.981 / S), not the fitted S / (1 + 2 S)
    assert lift_coefficient(0.2) == pytest.approx(1.0 / (2.022 + 0.981 / 0.2))
    assert lift_coefficient(0.0) == 0.0


# --- the truth is not the fitted model ------------------------------------------------------
def test_the_truth_lands_elsewhere_than_the_fitted_model_would_have_it():
    from courtside.core.tracking.physics import bounce, simulate_shot

    p0, v0, w0 = (np.asarray(a, float) for a in GROUNDSTROKE)
    truth = simulate_true_shot(p0, v0, w0, 3.0, n_bounces_max=1).bounces[0]
    fitted = simulate_shot(p0, v0, w0, 3.0, n_bounces_max=1).bounces[0]
    assert np.linalg.norm(truth.xy - fitted.xy) > 0.01
    # and the same incoming ball leaves the two bounces differently
    v_out, _ = bounce(truth.v_in, truth.w_in)
    assert np.linalg.norm(truth.v_out - v_out) > 0.05 * np.linalg.norm(v_out)


def test_halving_the_tolerance_moves_the_bounce_by_less_than_a_micron():
    p0, v0, w0 = GROUNDSTROKE
    a = simulate_true_shot(p0, v0, w0, 3.0, n_bounces_max=2)
    b = simulate_true_shot(p0, v0, w0, 3.0, n_bounces_max=2, rtol=5e-11)
    for x, y in zip(a.bounces, b.bounces, strict=True):
        assert np.abs(x.xy - y.xy).max() < 1e-6
        assert np.abs(x.xy_end - y.xy_end).max() < 1e-6


def test_it_reads_like_a_fitted_shot_where_the_tools_expect_one():
    p0, v0, w0 = GROUNDSTROKE
    shot = simulate_true_shot(p0, v0, w0, 3.0, n_bounces_max=1, t0=0.5)
    assert shot.t_start == 0.5
    assert np.allclose(shot.positions([0.5])[0], p0) and np.allclose(shot.velocities([0.5]), v0)
    assert np.allclose(shot.spins[0], w0)
    b = shot.bounces[0]
    assert b.xy.shape == (2,) and b.v_in[2] < 0 < b.v_out[2]
    assert np.isclose(shot.positions([b.t])[0, 2], R, atol=1e-9)
    with pytest.raises(ValueError, match="span"):
        shot.positions([0.4])


@pytest.mark.parametrize("kwargs, match", [
    ({"duration": 0.0}, "duration"),
    ({"duration": float("nan")}, "duration"),
    ({"p0": [0.0, float("nan"), 1.0]}, "p0"),
    ({"v0": [1.0, 2.0]}, "v0"),
    ({"p0": [0.0, 0.0, 0.01]}, "below the court"),
    ({"n_bounces_max": -1}, "n_bounces_max"),
    ({"wind_mps": (0.0, float("inf"), 0.0)}, "mean_mps"),
])
def test_bad_arguments_are_refused(kwargs, match):
    args = {"p0": [0.0, 0.0, 1.0], "v0": [5.0, 0.0, 0.0], "w0": [0.0, 0.0, 0.0],
            "duration": 1.0} | kwargs
    with pytest.raises(ValueError, match=match):
        simulate_true_shot(args.pop("p0"), args.pop("v0"), args.pop("w0"), args.pop("duration"),
                           **args)


def test_bad_balls_courts_and_winds_are_refused():
    with pytest.raises(ValueError, match="mass"):
        TrueBall(mass=0.0)
    with pytest.raises(ValueError, match="friction_mu"):
        TrueCourt(friction_mu=-0.1)
    with pytest.raises(ValueError, match="gust_period_s"):
        TrueWind(gust_period_s=0.0)
    with pytest.raises(ValueError, match="flatten"):
        simulate_true_shot([0.0, 0.0, TOUCHING], [0.0, 0.0, -80.0], [0.0, 0.0, 0.0], 0.01)


def test_a_court_with_more_friction_takes_more_speed_off_the_ball():
    clay = TrueCourt(friction_mu=0.8)
    _, hard = _bounce_from([-15.0, 0.0, -5.0])
    _, slow = _bounce_from([-15.0, 0.0, -5.0], court=clay)
    assert -slow.v_out[0] < -hard.v_out[0]


# --- drawn by the rally renderer ------------------------------------------------------------
def test_the_rally_renderer_draws_the_true_ball_where_it_is():
    # a ball coming down near the near baseline, on the court in the third frame
    shot = simulate_true_shot([-10.0, 1.0, R + 0.012], [-4.0, 0.5, -3.0], [0.0, -50.0, 0.0],
                              0.05, n_bounces_max=1)
    b = shot.bounces[0]
    rig = courtside_rig(image_size=(320, 180), focal_px=325.0)
    rend = RallyRenderer(rig, shot, fps=340.0, noise_std=0.0, distractors=False)
    frames = list(islice(rend.frames(), 3))
    assert b.t < frames[2][1].t < b.t_end      # the third frame shows the ball on the court
    for images, truth in frames:
        for pc in rig.cameras:
            background = np.clip(rend.background[pc.name], 0, 255).astype(np.uint8)
            ink = np.abs(images[pc.name].astype(float) - background).sum(axis=2)
            assert ink.sum() > 0
            vv, uu = np.nonzero(ink)
            centroid = np.array([uu @ ink[vv, uu], vv @ ink[vv, uu]]) / ink[vv, uu].sum()
            X = shot.positions([truth.t])
            expected = pc.camera.project(X, pc.R_cam_world, pc.t_cam_world)[0]
            assert np.linalg.norm(centroid - expected) < 0.3
