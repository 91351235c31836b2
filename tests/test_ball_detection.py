"""Ball detection on rendered high-speed frames: found, accurate, not fooled.

Its speed is measured by bench/tracking_speed.py."""


import numpy as np
import pytest

from courtside.core.errors import CourtsideError
from courtside.core.synth.ball_frames import iter_ball_frames
from courtside.core.tracking.detection import BallDetector, Candidate, DetectorConfig

SIZE = (1280, 720)
N = 240
WARMUP = 1   # the first frame only initializes the background


def _run(blur: bool, *, seed: int, ball_path_px=None, n: int = N):
    det = BallDetector(DetectorConfig(), image_size=SIZE)
    out = []
    for i, (frame, uv, info) in enumerate(iter_ball_frames(
            n, image_size=SIZE, seed=seed, blur=blur, ball_path_px=ball_path_px)):
        out.append((det.detect(frame, i), np.array(uv), info))
    return out


def _scores(results):
    hits, errs = 0, []
    for cands, uv, _ in results[WARMUP:]:
        if cands and np.hypot(cands[0].u - uv[0], cands[0].v - uv[1]) <= 1.5:
            hits += 1
            errs.append((cands[0].u - uv[0], cands[0].v - uv[1]))
    reported = sum(1 for c, _, _ in results[WARMUP:] if c)
    n = len(results) - WARMUP
    rms = float(np.sqrt(np.mean(np.sum(np.square(errs), axis=1)))) if errs else np.inf
    return hits / n, hits / max(reported, 1), rms


@pytest.fixture(scope="module")
def sharp():
    return _run(False, seed=1)


@pytest.fixture(scope="module")
def blurred():
    return _run(True, seed=2)


def test_sharp_ball_is_found_with_sub_pixel_accuracy(sharp):
    recall, precision, rms = _scores(sharp)
    assert recall >= 0.99
    assert precision >= 0.99
    assert rms < 0.3


def test_motion_blurred_ball_is_found_with_sub_pixel_accuracy(blurred):
    recall, precision, rms = _scores(blurred)
    assert recall >= 0.99
    assert precision >= 0.99
    assert rms < 0.6


def test_fast_streak_is_centred_and_oriented():
    k = np.arange(60)
    path = np.stack([100 + 14.0 * k, 150 + 3.3 * k, np.full(k.size, 5.0)], axis=1)
    res = _run(True, seed=3, ball_path_px=path, n=60)
    recall, _, rms = _scores(res)
    assert recall >= 0.98
    assert rms < 0.6
    best = [c[0] for c, _, _ in res[WARMUP:] if c]
    assert np.median([b.elongation for b in best]) > 1.2
    assert np.median([b.angle_rad for b in best]) == pytest.approx(np.arctan2(3.3, 14), abs=0.1)


def test_resting_ball_is_never_the_best_candidate(sharp, blurred):
    for results in (sharp, blurred):
        for cands, _, info in results[3:]:
            su, sv = info["static_uv"]
            for c in cands:
                assert np.hypot(c.u - su, c.v - sv) > 12


def test_player_blob_is_never_reported(sharp, blurred):
    for results in (sharp, blurred):
        for cands, uv, info in results:
            x0, y0, x1, y1 = info["player_box"]
            for c in cands:
                is_ball = np.hypot(c.u - uv[0], c.v - uv[1]) <= 3
                assert is_ball or not (x0 - 5 <= c.u <= x1 + 5 and y0 - 5 <= c.v <= y1 + 5)


def test_candidates_are_sorted_and_scored(sharp):
    for cands, _, _ in sharp:
        assert all(isinstance(c, Candidate) for c in cands)
        assert [c.score for c in cands] == sorted((c.score for c in cands), reverse=True)
        assert all(0.0 <= c.score <= 1.0 for c in cands)
        assert len(cands) <= DetectorConfig().max_candidates


@pytest.mark.parametrize("bad", [
    np.zeros((720, 1280), np.uint8),
    np.zeros((720, 1280, 3), np.float32),
    np.zeros((480, 640, 3), np.uint8),
    "frame.png",
])
def test_corrupt_frame_is_refused_with_a_clear_message(bad):
    det = BallDetector(image_size=SIZE)
    with pytest.raises(CourtsideError, match="frame must"):
        det.detect(bad, 0)


def test_bad_config_is_refused():
    with pytest.raises(CourtsideError, match="radius"):
        DetectorConfig(min_radius_px=5.0, max_radius_px=2.0)


def test_memory_is_constant_over_frames():
    det = BallDetector(image_size=SIZE)
    frames = [f for f, _, _ in iter_ball_frames(40, image_size=SIZE, seed=5)]

    def held_bytes():
        arrays = [v for v in vars(det).values() if isinstance(v, np.ndarray)]
        arrays += [img for _, img, _ in det._history] + det._spare
        return sum(a.nbytes for a in arrays)

    for i, f in enumerate(frames[:10]):
        det.detect(f, i)
    after_ten = held_bytes()
    for i, f in enumerate(frames[10:], start=10):
        det.detect(f, i)
    assert held_bytes() == after_ten
    # one downscaled float background and the six full frames of the temporal background
    assert after_ten <= 320 * 180 * 3 * 4 + 6 * 1280 * 720 * 3 + 64


def test_backwards_seek_restarts_the_background():
    det = BallDetector(image_size=SIZE)
    frames = [f for f, _, _ in iter_ball_frames(5, image_size=SIZE, seed=6)]
    for i, f in enumerate(frames):
        det.detect(f, i)
    assert det.detect(frames[0], 0) == []


class _CountingDetector(BallDetector):
    """Counts the whole-frame downscalings (the whole searches)."""

    whole = 0

    def _downscaled(self, frame, size=None):
        if size is None:
            self.whole += 1
        return super()._downscaled(frame, size)


def _top_centres(results):
    return [(c[0].u, c[0].v) if c else None for c, _, _ in results]


@pytest.mark.parametrize("blur", [False, True])
def test_windowed_search_finds_the_ball_as_the_whole_search_does(blur):
    frames = list(iter_ball_frames(N, image_size=SIZE, seed=7, blur=blur))
    whole = BallDetector(image_size=SIZE)
    windowed = _CountingDetector(DetectorConfig(full_search_every=3), image_size=SIZE)
    a = [whole.detect(f, i) for i, (f, _, _) in enumerate(frames)]
    b = [windowed.detect(f, i) for i, (f, _, _) in enumerate(frames)]
    # one frame in three searched whole, the others in windows round the ball
    assert windowed.whole == pytest.approx(N / 3, abs=2)
    found = [i for i in range(N) if a[i]]
    assert len(found) >= 0.99 * (N - WARMUP)
    shift = np.array([np.hypot(a[i][0].u - b[i][0].u, a[i][0].v - b[i][0].v) if b[i]
                      else np.inf for i in found])
    # the same blob, and mostly the same centre (the background, updated on whole searches
    # only, may pick another earlier frame to read the coverage against)
    assert np.mean(shift < 1e-6) >= 0.9
    assert np.mean(shift < 0.06) >= 0.98
    recall, precision, rms = _scores([(c, np.array(uv), info)
                                      for c, (_, uv, info) in zip(b, frames, strict=True)])
    assert recall >= 0.98 and precision >= 0.99
    assert rms < (0.6 if blur else 0.3)


def _jumping_path(n: int, jump_at: int) -> np.ndarray:
    """A ball moving right along the top of the frame, then (from ``jump_at``) on the other
    side of it, far from where it was heading."""
    i = np.arange(n, dtype=float)
    path = np.column_stack([200 + 4 * i, np.full(n, 150.0), np.full(n, 5.0)])
    path[jump_at:, 0] = 1000 - 4 * (i[jump_at:] - jump_at)
    path[jump_at:, 1] = 550.0
    return path


def test_a_ball_far_from_the_windows_is_found_at_the_next_whole_search():
    n, jump = 40, 20
    frames = list(iter_ball_frames(n, image_size=SIZE, seed=8, blur=False,
                                   ball_path_px=_jumping_path(n, jump)))
    det = BallDetector(DetectorConfig(full_search_every=3), image_size=SIZE)
    first_after = None
    for i, (f, uv, _) in enumerate(frames):
        cands = det.detect(f, i)
        if i >= jump and first_after is None and cands and \
                np.hypot(cands[0].u - uv[0], cands[0].v - uv[1]) < 1.5:
            first_after = i
    assert first_after is not None and first_after - jump <= 2


def test_a_gap_in_the_frames_is_searched_whole():
    n, jump = 40, 20
    frames = list(iter_ball_frames(n, image_size=SIZE, seed=8, blur=False,
                                   ball_path_px=_jumping_path(n, jump)))
    det = _CountingDetector(DetectorConfig(full_search_every=3), image_size=SIZE)
    for i in range(10):
        det.detect(frames[i][0], i)
    det.whole = 0
    f, uv, _ = frames[jump + 1]
    cands = det.detect(f, jump + 1)        # frames were skipped: no window can be trusted
    assert det.whole == 1
    assert cands and np.hypot(cands[0].u - uv[0], cands[0].v - uv[1]) < 1.5


def test_full_search_every_must_be_a_positive_integer():
    with pytest.raises(CourtsideError, match="full_search_every"):
        DetectorConfig(full_search_every=0)
    with pytest.raises(CourtsideError, match="full_search_every"):
        DetectorConfig(full_search_every=2.5)


def test_a_fast_ball_is_followed_between_whole_searches():
    n = 30
    i = np.arange(n, dtype=float)
    path = np.column_stack([40 + 40 * i, 300 + 2 * i, np.full(n, 5.0)])   # 40 px a frame
    frames = list(iter_ball_frames(n, image_size=SIZE, seed=9, blur=False, ball_path_px=path))
    whole = BallDetector(image_size=SIZE)
    windowed = BallDetector(DetectorConfig(full_search_every=3), image_size=SIZE)

    def hits(det):
        return sum(1 for k, (f, uv, _) in enumerate(frames)
                   if (c := det.detect(f, k)) and np.hypot(c[0].u - uv[0], c[0].v - uv[1]) < 1.5)

    found = hits(whole)
    assert found >= n - 2
    assert hits(windowed) >= found - 1       # at most the frame after it was first found


def test_frames_not_a_multiple_of_the_downscale_are_all_searched_whole():
    size = (1282, 722)
    frames = [f for f, _, _ in iter_ball_frames(40, image_size=size, seed=10)]
    whole = BallDetector(image_size=size)
    windowed = _CountingDetector(DetectorConfig(full_search_every=3), image_size=size)
    for k, f in enumerate(frames):
        a, b = whole.detect(f, k), windowed.detect(f, k)
        assert [(c.u, c.v, c.score) for c in a] == [(c.u, c.v, c.score) for c in b]
    assert windowed.whole == len(frames)
