"""When the live session lets its final analyses run (AnalysisGate): not while the ball is
in play, not while a detector is behind, but never held back for good."""

from courtside.core.live.session import (
    BEHIND_S,
    CAUGHT_UP_S,
    MAX_HOLD_S,
    MAX_PAUSE_S,
    MIN_RUN_S,
    STALE_S,
    AnalysisGate,
)


def test_paused_in_play_for_at_most_the_cap_and_again_after_the_next_break():
    g = AnalysisGate(paced=True, now=0.0)
    assert not g.pause(False, 1.0)                        # the ball last out of play at 1 s
    assert g.pause(True, 1.01)
    assert g.pause(True, 1.0 + MAX_PAUSE_S - 0.1)
    assert not g.pause(True, 1.0 + MAX_PAUSE_S + 0.1)     # play that is not a rally
    assert not g.pause(False, 30.0)
    assert g.pause(True, 30.1)                             # the next rally pauses again


def test_a_detector_behind_pauses_with_hysteresis():
    g = AnalysisGate(paced=True, now=0.0)
    g.report(1, BEHIND_S + 0.01, 0.0)
    assert g.pause(False, 0.0)
    g.report(1, 0.5 * (BEHIND_S + CAUGHT_UP_S), 0.1)      # better, not caught up
    assert g.pause(False, 0.1)
    g.report(1, CAUGHT_UP_S - 0.005, 0.2)
    assert not g.pause(False, 0.2)
    g.report(1, 0.5 * (BEHIND_S + CAUGHT_UP_S), 0.3)      # not behind enough to pause
    assert not g.pause(False, 0.3)


def test_always_behind_still_lets_the_analyses_run_in_turns():
    g = AnalysisGate(paced=True, now=0.0)
    ran = 0.0
    t = 0.0
    while t < 20.0:
        g.report(0, 0.2, t)
        if not g.pause(False, t):
            ran += 0.01
        t += 0.01
    share = ran / 20.0
    assert 0.5 * MIN_RUN_S / (MAX_HOLD_S + MIN_RUN_S) < share < 0.5
    # and in play, the play's own pause is not lost to the lag's turns
    assert g.pause(True, 20.0)


def test_a_stale_or_forgotten_lag_no_longer_counts():
    g = AnalysisGate(paced=True, now=0.0)
    g.report(0, 1.0, 0.0)
    assert g.pause(False, 0.1)
    assert not g.pause(False, STALE_S + 0.2)         # a camera that stalled says nothing
    g.report(1, 1.0, 5.0)
    g.forget(1)
    assert not g.pause(False, 5.1)


def test_files_read_as_fast_as_possible_are_paused_by_play_only():
    g = AnalysisGate(paced=False, now=0.0)
    g.report(0, 0.25, 0.0)            # a frame "arrives" when the reader hands it over
    assert not g.pause(False, 0.0)
    assert g.pause(True, 0.1)
