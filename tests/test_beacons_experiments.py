"""Sweeps: seeds, statistics, CSV/JSON contract, cancellation, local and Dask executors."""

import csv
import io
import json

import numpy as np
import pytest

from courtside.core.beacons import RunSpec, run
from courtside.core.beacons.experiments import CSV_COLUMNS, sweep
from courtside.core.errors import CancelledError

BASE = RunSpec("dv-hop", 60, 12, 30, seed=11)


def test_trial_t_uses_seed_s_plus_t_and_the_statistics_are_over_trials():
    res = sweep(BASE, trials=4, executor="serial")
    want = [run(RunSpec("dv-hop", 60, 12, 30, seed=11 + t)).mean_error_r for t in range(4)]
    np.testing.assert_allclose(res.errors("dv-hop"), want)
    (row,) = res.rows
    assert row.error == pytest.approx((np.mean(want), np.std(want), min(want), max(want)))
    assert row.first_seed == 11 and row.trials == 4


def test_the_same_sweep_gives_the_same_numbers():
    a = sweep(BASE, vary="beacons", values=[6, 12], trials=3, executor="serial")
    b = sweep(BASE, vary="beacons", values=[6, 12], trials=3, executor="serial")
    assert a.rows == b.rows and len(a.rows) == 2


def test_csv_and_json_carry_the_contract_fields(tmp_path):
    res = sweep(BASE, algorithms=["dv-hop", "centroid"], vary="radius", values=[25, 35],
                trials=2, executor="serial")
    res.write(tmp_path / "s.csv")
    rows = list(csv.DictReader(io.StringIO((tmp_path / "s.csv").read_text())))
    assert tuple(rows[0]) == CSV_COLUMNS
    assert [(r["algorithm"], float(r["value"])) for r in rows] == [
        ("dv-hop", 25.0), ("dv-hop", 35.0), ("centroid", 25.0), ("centroid", 35.0)]
    res.write(tmp_path / "s.json")
    doc = json.loads((tmp_path / "s.json").read_text())
    assert doc["format"] == "courtside.beacons-sweep/1" and doc["vary"] == "radius"
    assert len(doc["trials"]) == 8 and doc["rows"][0]["coverage_mean"] <= 1.0
    assert not list(tmp_path.glob(".*tmp*"))        # atomic writes leave no temporary


def test_progress_reaches_one_and_cancel_stops_the_sweep():
    seen = []
    sweep(BASE, trials=3, executor="serial", progress=lambda f, m: seen.append(f))
    assert seen[-1] == 1.0 and seen == sorted(seen)
    calls = []
    with pytest.raises(CancelledError):
        sweep(BASE, trials=50, executor="serial",
              cancelled=lambda: calls.append(1) or len(calls) > 2)
    assert len(calls) == 3


def test_the_local_process_pool_gives_the_serial_results():
    kw = dict(algorithms=["dv-hop", "mb-dv-hop"], trials=4)
    serial = sweep(BASE, executor="serial", **kw)
    local = sweep(BASE, executor="local", workers=2, **kw)
    assert local.outcomes == serial.outcomes and local.rows == serial.rows


def test_a_dask_cluster_gives_the_local_results():
    distributed = pytest.importorskip("distributed")
    kw = dict(algorithms=["dv-hop", "tmb-dv-hop"], vary="radius", values=[25, 35], trials=3)
    serial = sweep(BASE, executor="serial", **kw)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        seen = []
        remote = sweep(BASE, dask=cluster.scheduler_address, progress=lambda f, m:
                       seen.append(m), **kw)
    assert remote.outcomes == serial.outcomes and remote.rows == serial.rows
    assert any("Dask" in m for m in seen)
