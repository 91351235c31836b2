"""Splitting a 3D track into flights: bounces, hits and breaks (core.tracking.segments)."""

import numpy as np

from courtside.core.tracking.segments import find_events

FPS = 340.0
G = 9.81


def _hidden_bounce_track(rng: np.random.Generator, noise_m: float):
    """A ball that comes down at 5 m/s and leaves the ground at 4 m/s, hidden (no 3D
    point) from 12 frames before its bounce to 58 frames after it, as behind a player in
    one view and then in the other; points with ``noise_m`` of noise per axis."""
    t = np.arange(-0.4, 0.25, 1 / FPS)
    before = t < 0
    z = np.where(before, 0.0335 - 5.0 * t - G * t ** 2 / 2, 0.0335 + 4.0 * t - G * t ** 2 / 2)
    x = 20.0 * t
    keep = (t < -12 / FPS) | (t > 58 / FPS)
    xyz = np.column_stack([x, np.zeros_like(t), z])[keep]
    return t[keep], xyz + rng.normal(0.0, noise_m, xyz.shape), int(np.flatnonzero(~before[keep])[0])


def test_a_bounce_hidden_for_70_frames_is_found_in_its_gap_despite_the_points_noise():
    """Each side's vertical velocity at the gap comes from a ballistic fit to its points,
    not from a two-frame difference, which at 3 mm of noise is off by 0.7 m/s."""
    rng = np.random.default_rng(3)
    for _ in range(40):
        t, xyz, first_after = _hidden_bounce_track(rng, 0.003)
        bounces = [e.index for e in find_events(t, xyz) if e.kind == "bounce"]
        assert bounces == [first_after]


def test_a_gap_in_a_flight_that_only_goes_down_is_no_bounce():
    rng = np.random.default_rng(4)
    t = np.arange(0.0, 0.4, 1 / FPS)
    z = 2.0 - 1.0 * t - G * t ** 2 / 2
    keep = (t < 0.15) | (t > 0.3)
    xyz = np.column_stack([20 * t, np.zeros_like(t), z])[keep]
    xyz += rng.normal(0.0, 0.003, xyz.shape)
    assert not [e for e in find_events(t[keep], xyz) if e.kind == "bounce"]
