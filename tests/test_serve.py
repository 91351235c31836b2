"""Serves recognized from the flight's start, on the truth simulator's shots (not the
tracker's physics)."""

import numpy as np
import pytest

from courtside.core.court.model import HALF_LENGTH_M
from courtside.core.synth.ball_truth import simulate_true_shot
from courtside.core.tracking.serve import serve_box

FPS = 340.0


def _flight(p0, v0, w0=(0.0, -150.0, 0.0), *, seen_from=None, toss=False, seed=0):
    """The points of a shot up to its first bounce, 3 mm of noise; with ``toss``, 0.6 s of
    a ball tossed straight up at the contact point before it; with ``seen_from``, only
    where the ball is at least that far (m) from the hitter's baseline."""
    shot = simulate_true_shot(p0, v0, w0, 2.5, n_bounces_max=1)
    t = np.arange(0.0, shot.bounces[0].t - 0.01, 1.0 / FPS)
    xyz = shot.positions(t)
    if toss:
        tt = np.arange(-0.6, 0.0, 1.0 / FPS)
        up = np.column_stack([np.full_like(tt, p0[0]), np.full_like(tt, p0[1]),
                              p0[2] - 4.9 * tt * (0.6 + tt)])
        t, xyz = np.concatenate([tt, t]), np.vstack([up, xyz])
    if seen_from is not None:
        keep = HALF_LENGTH_M - np.sign(p0[0]) * xyz[:, 0] >= seen_from
        t, xyz = t[keep], xyz[keep]
    return t, xyz + np.random.default_rng(seed).normal(0.0, 0.003, xyz.shape)


@pytest.mark.parametrize(("p0", "v0", "w0", "box"), [
    ((11.9, -0.8, 2.7), (-42.0, 3.0, -3.0), (0.0, 200.0, 0.0), "near_left"),
    ((11.9, 1.2, 2.6), (-27.0, -2.5, 2.0), (-300.0, 0.0, 100.0), "near_right"),  # kick
    ((-11.9, 0.5, 2.7), (45.0, -2.5, -4.0), (0.0, -150.0, 0.0), "far_right"),
    ((-12.3, -2.0, 2.5), (38.0, 3.5, -2.0), (0.0, -150.0, 0.0), "far_left"),
])
def test_a_serve_goes_into_the_box_across_the_centre_mark_from_the_server(p0, v0, w0, box):
    assert serve_box(*_flight(p0, v0, w0)) == box
    # first seen past the net (cameras covering the other half), or after the toss
    assert serve_box(*_flight(p0, v0, w0, seen_from=12.5, seed=1)) == box
    assert serve_box(*_flight(p0, v0, w0, toss=True)) == box


@pytest.mark.parametrize(("p0", "v0"), [
    ((10.0, 1.0, 1.1), (-28.0, -0.6, 2.0)),     # a groundstroke
    ((12.5, 0.0, 1.0), (-12.0, 0.0, 10.0)),     # a lob
    ((14.5, 0.0, 1.0), (-14.0, 0.0, 14.0)),     # a lob 2 m high over its baseline, slow
    ((3.0, 0.0, 2.8), (-30.0, 1.0, -5.0)),      # a smash, inside the court
    ((12.0, 0.0, 1.4), (-24.0, 0.0, 9.0)),      # a high topspin ball
    ((12.5, 1.0, 0.8), (-25.0, -0.6, 6.0)),     # a slice
])
def test_other_shots_are_not_serves(p0, v0):
    assert serve_box(*_flight(p0, v0)) is None
    for seen in (4.0, 8.0, 12.5):      # first seen further on
        assert serve_box(*_flight(p0, v0, seen_from=seen, seed=2)) is None


def test_a_serve_first_seen_too_far_on_is_not_judged():
    t, xyz = _flight((11.9, -0.8, 2.7), (-42.0, 3.0, -3.0), seen_from=15.0)
    assert serve_box(t, xyz) is None
    assert serve_box(t[:3], xyz[:3]) is None


def test_times_and_points_must_match():
    with pytest.raises(ValueError, match="length"):
        serve_box(np.zeros(5), np.zeros((6, 3)))


def test_each_rally_s_first_bounce_is_judged_with_auto():
    from courtside.core.tracking.segments import Event
    from courtside.core.tracking.serve import AUTO, bounce_serve_boxes

    t1, serve = _flight((11.9, -0.8, 2.7), (-42.0, 3.0, -3.0), (0.0, 200.0, 0.0))
    t2, stroke = _flight((10.0, 1.0, 1.1), (-28.0, -0.6, 2.0))
    t2 = t2 + t1[-1] + 2.0                   # the next rally, after a break in play
    t = np.concatenate([t1, t2])
    xyz = np.vstack([serve, stroke])
    events = [Event("break", len(t1))]
    # the serve's bounce, a second one, the stroke's
    bounces = [t1[-1] + 0.01, t1[-1] + 0.4, t2[-1] + 0.01]
    assert bounce_serve_boxes(AUTO, t, xyz, events, bounces) == ["near_left", None, None]
    # a box given is the first bounce's only; none is nobody's
    assert bounce_serve_boxes("far_right", t, xyz, events, bounces) == ["far_right", None, None]
    assert bounce_serve_boxes(None, t, xyz, events, bounces) == [None, None, None]


def test_a_later_bounce_is_not_the_serve_s_whose_own_bounce_was_missed():
    # an ace: its first bounce was not found, so the flight runs on to the second
    shot = simulate_true_shot((11.9, -0.8, 2.7), (-42.0, 3.0, -5.0), (0.0, 200.0, 0.0), 2.5,
                              n_bounces_max=2)
    first, second = shot.bounces[0].t, shot.bounces[1].t
    t = np.arange(0.0, second - 0.03, 1.0 / FPS)
    xyz = shot.positions(t) + np.random.default_rng(3).normal(0.0, 0.003, (len(t), 3))
    before = t < first - 0.03
    assert serve_box(t[before], xyz[before], first) == "near_left"
    assert serve_box(t, xyz, second) is None


def test_the_ball_bounced_before_the_serve_is_not_the_serve_s_bounce():
    from courtside.core.tracking.segments import find_events
    from courtside.core.tracking.serve import AUTO, bounce_serve_boxes

    # the server bounces the ball behind the baseline, tosses it, and serves
    tb = np.arange(0.0, 0.6, 1.0 / FPS)
    dribble = np.column_stack([np.full_like(tb, 11.9), np.full_like(tb, -0.8),
                               0.033 + 0.967 * ((tb - 0.3) / 0.3) ** 2])   # down and up
    t1, serve = _flight((11.9, -0.8, 2.7), (-40.0, 3.0, -5.0), (0.0, 200.0, 0.0), toss=True)
    t = np.concatenate([tb, t1 - t1[0] + 0.6 + 1.0 / FPS])
    xyz = np.vstack([dribble, serve])
    landing = simulate_true_shot((11.9, -0.8, 2.7), (-40.0, 3.0, -5.0), (0.0, 200.0, 0.0),
                                 2.5, n_bounces_max=1).bounces[0].t
    bounces = [0.3, t[-1] - t1[-1] + landing]        # the dribble's, the serve's
    events = find_events(t, xyz)
    assert bounce_serve_boxes(AUTO, t, xyz, events, bounces) == [None, "near_left"]


def test_a_serve_struck_beside_the_centre_mark_and_seen_late_gets_no_box():
    t, xyz = _flight((11.9, -0.05, 2.7), (-42.0, 3.5, -3.0), (0.0, 200.0, 0.0), seen_from=12.5)
    assert serve_box(t, xyz) is None


@pytest.mark.parametrize("seed", range(5))
def test_the_toss_is_skipped_with_centimetres_of_noise(seed):
    t, xyz = _flight((11.9, -0.8, 2.7), (-42.0, 3.0, -3.0), (0.0, 200.0, 0.0), toss=True,
                     seed=seed)
    xyz = xyz + np.random.default_rng(100 + seed).normal(0.0, 0.02, xyz.shape)
    assert serve_box(t, xyz) == "near_left"


def test_times_must_increase():
    t = np.arange(10, dtype=float) / FPS
    t[5] = t[4]
    with pytest.raises(ValueError, match="increase"):
        serve_box(t, np.zeros((10, 3)))
