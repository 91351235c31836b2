"""The live caller on candidates as the cameras deliver them: provisional calls within a
tenth of a second of the bounce, final calls identical to ``courtside track``'s, the offset
found from the ball, drops counted, a stopped camera making no calls.

The candidates are the truth simulator's ball (:mod:`courtside.core.synth.ball_truth`)
projected by the synth's own lens with pixel noise, no rendering: two rallies with the empty
court between them, delivered in batches with a clock that the test advances.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from courtside.core.errors import CourtsideError, InputFileError
from courtside.core.geometry.rig import Rig
from courtside.core.live.caller import PROVISIONAL_FRAMES, STALL_S, LiveCall, LiveCaller
from courtside.core.live.calls_file import CallsFile
from courtside.core.live.quick_bounce import QuickBounce, quick_bounce
from courtside.core.synth.ball_truth import simulate_true_shot
from courtside.core.synth.lens import project_points
from courtside.core.synth.rally import courtside_rig
from courtside.core.tracking.detection import Candidate
from courtside.core.tracking.pipeline import track_candidates

FPS = 340.0
RIG = courtside_rig()
GAP = 250         # frames of the empty court before, between and after the rallies


def _shot(v0, w0=(0.0, -150.0, 0.0), p0=(10.0, 1.0, 1.1)):
    probe = simulate_true_shot(p0, v0, w0, 2.0, n_bounces_max=1)
    return simulate_true_shot(p0, v0, w0, probe.bounces[0].t_end + 0.25, n_bounces_max=1)


SHOTS = (_shot((-28.0, -0.6, 2.0)), _shot((-24.0, 0.9, 3.0), p0=(9.0, -2.0, 1.2)))


def _match(offset: float = 0.0, noise_px: float = 0.15, seed: int = 0, shots=SHOTS,
           drift: float = 0.0):
    """Each camera's candidates per slot over the match, and each rally's first slot: the
    right camera's slot j shows the instant of the left camera's slot
    j - offset - drift j / 1000."""
    rng = np.random.default_rng(seed)
    cams: list[dict[int, list[Candidate]]] = [{}, {}]
    starts = []
    slot0 = GAP
    for shot in shots:
        starts.append(slot0)
        n = int(np.floor(shot.t_end * FPS))
        for c, (pc, off, rate) in enumerate(((RIG.cameras[0], 0.0, 0.0),
                                             (RIG.cameras[1], offset, drift))):
            j = np.arange(-5, n + 5)
            t = (j - off - rate * (j + slot0) / 1000.0) / FPS
            keep = (t >= 0) & (t <= shot.t_end)
            uv, _ = project_points(pc.camera, pc.R_cam_world, pc.t_cam_world,
                                   shot.positions(t[keep]))
            uv = uv + rng.normal(0, noise_px, uv.shape)
            for jj, u in zip(j[keep], uv, strict=True):
                s = int(jj) + slot0
                cams[c][s] = [Candidate(float(u[0]), float(u[1]), 4.0, 0.9, 50, 1.0, 0.0, s)]
        slot0 += n + GAP
    return cams, starts, slot0


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def _play(caller: LiveCaller, cams, end: int, *, batch: int = 4, stop_right_at=None,
          drop_left=(), finish: bool = True) -> list[LiveCall]:
    """Deliver every slot in batches, each frame arriving at slot / fps, the caller
    stepped after each batch with the clock 2 ms past the last arrival."""
    clock = caller.clock
    out: list[LiveCall] = []
    for s0 in range(0, end, batch):
        slots = range(s0, min(s0 + batch, end))
        for c in (0, 1):
            if c == 1 and stop_right_at is not None and s0 >= stop_right_at:
                if not caller.cameras[1].stopped:
                    caller.camera_stopped(1)
                continue
            got = [(s, s / FPS, cams[c].get(s, [])) for s in slots
                   if not (c == 0 and s in drop_left)]
            dropped = [s for s in slots if c == 0 and s in drop_left]
            if dropped:
                caller.add_dropped(0, dropped)
            caller.add_frames(c, got)
        clock.now = (slots[-1]) / FPS + 0.002
        out += caller.step()
    clock.now += 1.0
    return out + caller.finish() if finish else out


def _track_calls(cams, offset):
    left = sorted(cams[0].items())
    right = sorted(cams[1].items())
    return track_candidates(RIG, left, right, FPS, offset=offset).bounces


@pytest.fixture(scope="module")
def genlocked():
    cams, starts, end = _match()
    caller = LiveCaller(RIG, FPS, offset=0.0, clock=Clock())
    calls = _play(caller, cams, end)
    return cams, starts, end, caller, calls


def test_each_bounce_gets_a_prompt_provisional_call_and_a_final_one(genlocked):
    _, starts, end, caller, calls = genlocked
    prov = [c for c in calls if c.kind == "provisional"]
    final = [c for c in calls if c.kind == "final"]
    assert len(prov) == len(final) == len(SHOTS)
    for shot, start, p, f in zip(SHOTS, starts, prov, final, strict=True):
        t_true = start / FPS + shot.bounces[0].t
        assert abs(p.t - t_true) < 3e-3 and abs(f.t - t_true) < 1e-3
        assert np.linalg.norm(p.xy - shot.bounces[0].xy) < 0.01
        assert np.linalg.norm(f.xy - shot.bounces[0].xy) < 0.005
        # the provisional call waits for the outgoing flight's first frames, not longer
        assert PROVISIONAL_FRAMES / FPS <= p.latency_s <= (PROVISIONAL_FRAMES + 16) / FPS
        assert f.corrects == p.frame and f.latency_s > p.latency_s
        assert p.call.call == f.call.call and p.call.line == f.call.line
        assert abs(p.call.margin_m - f.call.margin_m) < 0.005
    assert caller.dropped == (0, 0) and caller.paired == end


def test_final_calls_are_those_of_courtside_track(genlocked):
    cams, *_, calls = genlocked
    final = [c for c in calls if c.kind == "final"]
    tracked = _track_calls(cams, 0.0)
    assert len(tracked) == len(final)
    # track fits the two rallies in one analysis (apart, at a break), live each on its own
    for f, b in zip(final, tracked, strict=True):
        assert (f.call.call, f.call.line) == (b.call.call, b.call.line)
        assert f.call.margin_m == pytest.approx(b.call.margin_m, abs=1e-5)
        assert f.t == pytest.approx(b.t, abs=1e-6)


def test_an_unchanged_final_call_is_not_written_and_a_changed_one_corrects(genlocked):
    *_, calls = genlocked
    for c in calls:
        doc = c.to_json()
        assert set(doc) >= {"t", "frame", "xy", "call", "line", "margin_m", "sigma_m",
                            "confidence", "latency_s"}
        assert doc["call"] in ("IN", "OUT") and len(doc["sigma_m"]) == 2
        if c.kind == "final":
            assert doc["corrects"] == c.corrects
            assert c.written == c.changed
        else:
            assert c.written and "corrects" not in doc


def test_the_offset_is_found_from_the_ball_and_its_fraction_refined():
    cams, _, end = _match(offset=2.4, seed=1)
    caller = LiveCaller(RIG, FPS, offset=None, clock=Clock())
    calls = _play(caller, cams, end)
    assert caller.shift == 2
    assert caller.fraction == pytest.approx(0.4, abs=0.03)
    final = [c for c in calls if c.kind == "final"]
    tracked = _track_calls(cams, None)
    assert [(c.call.call, c.call.line) for c in final] == \
        [(b.call.call, b.call.line) for b in tracked]
    for f, b in zip(final, tracked, strict=True):
        assert abs(f.call.margin_m - b.call.margin_m) < 5e-4


def test_clocks_that_drift_are_not_settled_on_one_offset():
    """Four rallies from cameras whose clocks drift by 2 frames per 1000: each rally's
    offset is at its own reference frame, so none is pooled and the offset is never taken as
    given (before, their fractions were pooled into one, which later rallies were analysed
    with); the live offset follows the drift. The same rallies from steady clocks settle."""
    shots = SHOTS * 2
    steady = LiveCaller(RIG, FPS, offset=None, clock=Clock())
    _play(steady, *_match(offset=0.4, noise_px=0.05, seed=1, shots=shots)[::2])
    assert steady.offset_settled
    cams, _, end = _match(offset=0.4, noise_px=0.05, seed=1, shots=shots, drift=2.0)
    caller = LiveCaller(RIG, FPS, offset=None, clock=Clock())
    _play(caller, cams, end)
    assert not caller.offset_settled
    assert any("different rates" in w for w in caller.warnings)
    last = max(s for s in cams[0] if s < end)
    assert caller.shift + caller.fraction == pytest.approx(0.4 + 2.0 * last / 1000.0, abs=0.15)


def test_a_serve_is_called_against_the_box_across_from_the_server():
    # served from the far baseline, right of the centre mark, 1.5 m long of the service line
    # (inside the singles court)
    serve = _shot((-40.0, 3.0, -4.0), w0=(0.0, 200.0, 0.0), p0=(11.9, -0.8, 2.7))
    cams, starts, end = _match(shots=(serve, SHOTS[0]))
    calls = _play(LiveCaller(RIG, FPS, offset=0.0, clock=Clock()), cams, end)
    prov = [c for c in calls if c.kind == "provisional"]
    final = [c for c in calls if c.kind == "final"]
    assert len(prov) == 2 and len(final) == 2
    for c in (prov[0], final[0]):
        assert c.serve_box == "near_left"
        assert (c.call.call, c.call.line) == ("OUT", "near_service_line")
    assert prov[0].to_json()["serve"] == "near_left"
    # the groundstroke that follows is no serve, and called against the singles court
    assert prov[1].serve_box is None and "serve" not in prov[1].to_json()
    assert "service" not in prov[1].call.line
    # as courtside track calls the serve with --serve-box near_left
    left = sorted((s, c) for s, c in cams[0].items() if s < starts[1])
    right = sorted((s, c) for s, c in cams[1].items() if s < starts[1])
    tr = track_candidates(RIG, left, right, FPS, offset=0.0, serve_box="near_left").bounces
    assert tr[0].call.line == final[0].call.line
    assert abs(tr[0].call.margin_m - final[0].call.margin_m) < 1e-4
    # and as courtside track --serve-box auto calls the whole match
    auto = track_candidates(RIG, sorted(cams[0].items()), sorted(cams[1].items()), FPS,
                            offset=0.0, serve_box="auto").bounces
    assert [(b.call.call, b.call.line) for b in auto] == \
        [(c.call.call, c.call.line) for c in final]


def test_a_camera_that_stops_makes_no_more_calls():
    cams, starts, end = _match(seed=2)
    caller = LiveCaller(RIG, FPS, offset=0.0, clock=Clock())
    stop = starts[1] - 10
    calls = _play(caller, cams, end, stop_right_at=stop, finish=False)
    # the left camera is still paired (with empty right sides), nothing waits, no call
    assert caller.paired >= end - 8 and len(caller.cameras[0].frames) <= 8
    assert calls and all(c.frame < stop for c in calls)
    assert not [c for c in caller.finish() if c.frame >= stop]


def test_a_provisional_call_the_final_one_changes_is_corrected(monkeypatch):
    import courtside.core.live.caller as caller_module

    real = caller_module.quick_bounce

    def biased(*args, **kwargs):        # a provisional fit 5 mm off
        qb = real(*args, **kwargs)
        if qb is None:
            return None
        lc = caller_module.LineCall(qb.call.call, qb.call.line, qb.call.margin_m + 0.005,
                                    qb.call.sigma_m, qb.call.confidence,
                                    qb.call.contact_radius_m)
        return QuickBounce(qb.t, qb.xy, qb.xy_end, qb.cov, qb.normal_speed_mps, lc)

    monkeypatch.setattr(caller_module, "quick_bounce", biased)
    cams, _, end = _match(seed=5)
    calls = _play(LiveCaller(RIG, FPS, offset=0.0, clock=Clock()), cams, end)
    final = [c for c in calls if c.kind == "final"]
    assert final and all(c.changed and c.written and c.corrects is not None for c in final)
    assert all(c.to_json()["corrects"] == c.corrects for c in final)


def test_a_provisional_call_the_final_analysis_does_not_confirm_is_withdrawn(monkeypatch):
    import courtside.core.live.caller as caller_module

    monkeypatch.setattr(caller_module, "analyse_rally", lambda *a: ([], None, [], None))
    cams, _, end = _match(seed=6)
    calls = _play(LiveCaller(RIG, FPS, offset=0.0, clock=Clock()), cams, end)
    prov = [c for c in calls if c.kind == "provisional"]
    gone = [c for c in calls if c.kind == "withdrawn"]
    assert prov and [c.corrects for c in gone] == [c.frame for c in prov]
    doc = gone[0].to_json()
    assert doc["withdrawn"] is True and "call" not in doc and doc["final"] is True


def test_a_value_that_is_not_finite_is_written_as_null():
    c = LiveCall(10, 0.03, np.array([1.0, 2.0]), np.array([np.nan, 0.001]), None,
                 "withdrawn", float("nan"), 10)
    doc = c.to_json()
    assert doc["latency_s"] is None
    json.dumps(doc, allow_nan=False)


def test_dropped_frames_are_counted_and_named_in_the_calls_near_them():
    cams, starts, end = _match(seed=3)
    bounce = starts[0] + int(SHOTS[0].bounces[0].t * FPS)
    drop = {bounce - 10, bounce - 9, bounce - 30}
    caller = LiveCaller(RIG, FPS, offset=0.0, clock=Clock())
    calls = _play(caller, cams, end, drop_left=drop)
    assert caller.dropped == (3, 0)
    first = [c for c in calls if c.call is not None and c.frame < starts[1]]
    assert first and all(c.dropped_frames == 3 for c in first)
    assert first[0].to_json()["dropped_frames"] == 3


def test_quick_bounce_needs_both_sides_of_the_bounce():
    from courtside.core.geometry.triangulate import triangulate

    cams, starts, _ = _match(seed=4)
    slots = np.array(sorted(s for s in cams[0] if s < starts[1]), float)
    b = int(starts[0] + SHOTS[0].bounces[0].t * FPS)
    uv = np.array([[[cams[0][s][0].u, cams[0][s][0].v], [cams[1][s][0].u, cams[1][s][0].v]]
                   for s in slots])
    xyz = triangulate(uv[:, 0], uv[:, 1], RIG).points
    whole = quick_bounce(RIG, slots, xyz, uv, b, FPS)
    assert whole is not None and np.linalg.norm(whole.xy - SHOTS[0].bounces[0].xy) < 0.01
    keep = slots <= b + 4                  # the outgoing flight not seen yet
    assert quick_bounce(RIG, slots[keep], xyz[keep], uv[keep], b, FPS) is None


def test_a_rig_not_registered_to_the_court_is_refused():
    rig = Rig(RIG.cameras, "left")
    with pytest.raises(CourtsideError, match="register-court"):
        LiveCaller(rig, FPS)


def test_the_calls_file_holds_whole_lines(tmp_path):
    path = tmp_path / "calls.jsonl"
    with CallsFile(path) as f:
        f.write({"t": 1.0, "frame": 340, "call": "IN"})
        f.write({"t": 2.0, "frame": 680, "call": "OUT", "corrects": 340})
    lines = path.read_text().splitlines()
    assert [json.loads(s)["frame"] for s in lines] == [340, 680]
    with pytest.raises(InputFileError, match="cannot be written"):
        CallsFile(tmp_path / "missing" / "calls.jsonl")


def test_a_break_in_play_is_neither_a_flight_nor_a_hidden_bounce():
    from courtside.core.tracking.segments import BREAK_S, find_events

    fps = 340.0
    t1 = np.arange(60) / fps                       # going down at the end of one rally,
    t2 = t1[-1] + BREAK_S + 0.5 + np.arange(60) / fps   # up at the start of the next
    z1 = 0.2 - 0.8 * t1
    z2 = 0.1 + 3.0 * (t2 - t2[0])
    t = np.concatenate([t1, t2])
    xyz = np.column_stack([np.zeros_like(t), np.zeros_like(t), np.concatenate([z1, z2])])
    assert [(e.kind, e.index) for e in find_events(t, xyz)] == [("break", 60)]


def _memory_source(n: int, fps: float):
    from courtside.core.live.sources import LiveSource, SourceInfo

    frames = [np.full((16, 16, 3), k % 256, np.uint8) for k in range(n)]
    return LiveSource(lambda: (SourceInfo("memory", "memory", (16, 16), fps, n),
                               iter(enumerate(frames))))


def test_a_slow_detector_drops_the_oldest_frames_and_never_queues_without_bound():
    import time

    from courtside.core.live.sources import PacedFeed

    feed = PacedFeed(_memory_source(300, 1000.0), 1000.0, pace="realtime", max_lag_s=0.02)
    taken, most = [], 0
    while not feed.ended:
        got = feed.take(1)
        taken += [s for s, _, _ in got]
        most = max(most, len(feed._queue))
        time.sleep(0.003)                  # a third of the frame rate
    dropped = feed.take_dropped()
    assert dropped and most <= feed.capacity
    assert sorted(taken + dropped) == list(range(300))


def test_asap_waits_for_the_detector_and_drops_nothing():
    from courtside.core.live.sources import PacedFeed

    feed = PacedFeed(_memory_source(120, 1000.0), 1000.0, pace="asap", max_lag_s=0.005)
    taken = []
    while not feed.ended:
        taken += [s for s, _, _ in feed.take(2)]
    assert taken == list(range(120)) and not feed.take_dropped()


def test_a_camera_that_stalls_is_taken_as_stopped_with_a_warning():
    cams, starts, end = _match(seed=7)
    caller = LiveCaller(RIG, FPS, offset=0.0, clock=Clock())
    stall = starts[1] - 10
    end += int(STALL_S * FPS) + 100        # the empty court goes on
    for s0 in range(0, end, 4):            # the right camera delivers nothing after `stall`
        slots = range(s0, min(s0 + 4, end))
        caller.add_frames(0, [(s, s / FPS, cams[0].get(s, [])) for s in slots])
        if s0 < stall:
            caller.add_frames(1, [(s, s / FPS, cams[1].get(s, [])) for s in slots])
        caller.clock.now = slots[-1] / FPS + 0.002
        caller.step()
    assert caller.cameras[1].stopped and any("delivered no frame" in w
                                             for w in caller.warnings)
    assert caller.paired >= end - 8 and len(caller.cameras[0].frames) <= 8
