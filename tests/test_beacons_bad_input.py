"""Every bad input of issue 6 gets a clear CourtsideError or counted unlocalized nodes."""

import math

import pytest

from courtside.core.beacons import (
    BeaconInputError,
    NetworkTooLargeError,
    RunSpec,
    make_network,
    run,
)
from courtside.core.beacons.experiments import sweep
from courtside.core.beacons.multilateration import Solver
from courtside.core.beacons.radio import Radio
from courtside.core.errors import CourtsideError


@pytest.mark.parametrize("kwargs, words", [
    (dict(nodes=0), "nodes must be >= 2"),
    (dict(nodes=-5), "nodes must be >= 2"),
    (dict(radius=0.0), "radius must be > 0"),
    (dict(radius=-3.0), "radius must be > 0"),
    (dict(radius=math.nan), "radius must be a finite number"),
    (dict(side=math.inf), "side must be a finite number"),
    (dict(beacons=-1), "beacons must be >= 0"),
    (dict(beacons=200), "cannot exceed nodes"),
    (dict(beacons=2), "needs at least 3 static beacons"),
    (dict(doi=math.nan, radio="doi"), "doi must be a finite number"),
    (dict(jitter=2.0), "jitter must be between 0 and 1"),
    (dict(algorithm="nope"), "algorithm must be one of"),
    (dict(algorithm="hierarchy"), "3D algorithm"),
    (dict(dim=3, beacons=3, algorithm="3d-dv-hop"), "needs at least 4 static beacons in 3D"),
    (dict(path_spacing=math.nan, algorithm="mb-dv-hop"), "path spacing must be a finite"),
    (dict(mobile_beacons=2, algorithm="tmb-dv-hop"), "uses 3 mobile beacon"),
])
def test_bad_parameters_are_refused_with_a_message(kwargs, words):
    base = dict(algorithm="dv-hop", nodes=100, beacons=20, radius=25.0)
    base.update(kwargs)
    with pytest.raises(BeaconInputError, match=words):
        RunSpec(**base)


def test_bad_network_parameters_are_refused_by_the_engine_too():
    with pytest.raises(BeaconInputError, match="radius"):
        make_network(nodes=10, beacons=3, radius=float("nan"))
    with pytest.raises(BeaconInputError, match="nodes"):
        make_network(nodes=1.5, beacons=0, radius=10)
    with pytest.raises(BeaconInputError, match="alpha"):
        Radio("quasi-unit-disk", alpha=math.nan)
    with pytest.raises(BeaconInputError, match="linearization"):
        Solver(reference="first")


def test_a_network_too_big_for_memory_is_refused_before_allocation():
    with pytest.raises(NetworkTooLargeError, match="GiB"):
        run(RunSpec("dv-hop", 10**9, 10**5, 10.0, side=10**6))
    with pytest.raises(NetworkTooLargeError, match="use fewer nodes"):
        make_network(nodes=10_000, beacons=100, radius=10, memory_limit=1 << 20)


def test_a_path_spacing_larger_than_the_region_is_refused():
    with pytest.raises(BeaconInputError, match="path spacing"):
        run(RunSpec("mb-dv-hop", 50, 0, 20, path_spacing=500))


def test_a_sweep_checks_every_trial_before_running_any():
    calls = []
    with pytest.raises(BeaconInputError, match="needs at least 3"):
        sweep(RunSpec("dv-hop", 100, 20, 25), vary="beacons", values=[10, 2], trials=2,
              executor="serial", progress=lambda f, m: calls.append(f))
    assert calls == []
    with pytest.raises(BeaconInputError, match="cannot vary"):
        sweep(RunSpec("dv-hop", 100, 20, 25), vary="colour", values=[1], trials=2)
    with pytest.raises(BeaconInputError, match="trials must be >= 1"):
        sweep(RunSpec("dv-hop", 100, 20, 25), trials=0)


def test_an_isolated_network_counts_every_node_unlocalized():
    r = run(RunSpec("dv-hop", 30, 5, 0.01, seed=1))
    assert r.unlocalized == 25 and r.coverage == 0.0 and math.isnan(r.mean_error_r)
    doc = r.to_document()
    assert doc["mean_error_r"] is None and len(doc["unreachable"]) == 25


def test_every_beacon_error_is_a_courtside_error():
    assert issubclass(BeaconInputError, CourtsideError)
    assert issubclass(NetworkTooLargeError, BeaconInputError)
