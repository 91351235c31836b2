"""Sweeps stream their trials (``on_trial``) and summarize any subset of them."""

import math

import pytest

from courtside.core.beacons import RunSpec
from courtside.core.beacons.experiments import summarize, sweep
from courtside.core.errors import CancelledError

BASE = RunSpec("dv-hop", 40, 8, 35, seed=3)


def test_every_trial_is_streamed_and_the_rows_are_the_summary_of_the_stream():
    seen = []
    res = sweep(BASE, algorithms=["dv-hop", "centroid"], vary="radius", values=[30, 40],
                trials=3, executor="serial", on_trial=seen.append)
    assert sorted(seen, key=lambda o: (o.algorithm, o.value_index, o.trial)) == \
        sorted(res.outcomes, key=lambda o: (o.algorithm, o.value_index, o.trial))
    again = summarize(BASE, "radius", [30, 40], ["dv-hop", "centroid"], seen[::-1])
    assert again.rows == res.rows


def test_the_process_pool_streams_too():
    seen = []
    res = sweep(BASE, trials=4, executor="local", workers=2, on_trial=seen.append)
    assert len(seen) == 4 and set(seen) == set(res.outcomes)


def test_a_cancelled_sweep_has_streamed_the_finished_trials():
    seen = []
    with pytest.raises(CancelledError):
        sweep(BASE, trials=20, executor="serial", on_trial=seen.append,
              cancelled=lambda: len(seen) >= 5)
    assert len(seen) == 5
    partial = summarize(BASE, "", [], ["dv-hop"], seen)
    assert partial.rows[0].trials == 5


def test_a_value_without_trials_yet_has_an_empty_row():
    res = summarize(BASE, "radius", [30, 40], ["dv-hop"], [])
    assert [r.trials for r in res.rows] == [0, 0]
    assert math.isnan(res.rows[0].error[0]) and math.isnan(res.rows[0].unlocalized_mean)
