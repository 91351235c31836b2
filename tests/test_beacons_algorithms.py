"""Mobile beacons, TMB sharing, the 3D hierarchy and the baselines."""

import numpy as np
import pytest

from courtside.core.beacons import RunSpec, make_network, run
from courtside.core.beacons.baselines import centroid, kleinrock_silvester_hop_size
from courtside.core.beacons.coplanarity import select_anchor_sets
from courtside.core.beacons.paths import broadcasts, routes
from courtside.core.beacons.region import Region


@pytest.mark.parametrize("kind", ["scan", "waypoint", "spiral"])
@pytest.mark.parametrize("dim", [2, 3])
def test_broadcasts_are_delta_apart_along_the_route_and_inside_the_region(kind, dim):
    region = Region("c", dim, 60.0)
    (route,) = routes(region, kind, 1, 15.0, np.random.default_rng(0))
    pts = broadcasts(route, 5.0, region)
    assert len(pts) > 20 and region.contains(pts).all()
    full = broadcasts(route, 5.0, Region("square", dim, 60.0))
    step = np.linalg.norm(np.diff(full, axis=0), axis=1)
    # chords never exceed the arc spacing, except where points off the square were dropped
    assert np.mean(step <= 5.0 + 1e-9) > 0.9 and np.median(step) > 4.5


def test_scan_lanes_are_path_spacing_apart():
    (route,) = routes(Region("square", 2, 100.0), "scan", 1, 20.0, np.random.default_rng(0))
    assert sorted(set(route[:, 1].tolist())) == [10.0, 30.0, 50.0, 70.0, 90.0]


def test_mobile_runs_add_virtual_beacons_and_work_without_static_beacons():
    spec = RunSpec("mb-dv-hop", 100, 0, 25, seed=3)
    r = run(spec)
    assert len(r.virtual_beacons) > 20 and r.coverage == 1.0 and r.mean_error_r < 0.6
    t = run(RunSpec("tmb-dv-hop", 100, 0, 25, seed=3))
    assert len(t.virtual_beacons) > 2.5 * len(r.virtual_beacons)
    assert r.params["mobile_beacons"] == 1 and t.params["mobile_beacons"] == 3
    assert r.params["broadcast_spacing"] == 12.5 and r.params["path_spacing"] == 25


def test_mobile_algorithms_share_the_static_network_of_dv_hop():
    a = run(RunSpec("dv-hop", 100, 20, 25, seed=5))
    b = run(RunSpec("tmb-dv-hop", 100, 20, 25, seed=5))
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.is_beacon, b.is_beacon)


def test_mobile_beacons_beat_static_dv_hop_on_average():
    dv, tmb = [], []
    for seed in range(6):
        dv.append(run(RunSpec("dv-hop", 100, 20, 25, seed=seed)).mean_error_r)
        tmb.append(run(RunSpec("tmb-dv-hop", 100, 20, 25, seed=seed)).mean_error_r)
    assert np.mean(tmb) < np.mean(dv)


def test_hierarchy_localizes_in_levels_and_beats_3d_dv_hop():
    spec = RunSpec("hierarchy", 150, 15, 15, dim=3, side=40, seed=2)
    h = run(spec)
    assert h.levels is not None and (h.levels[h.unknown] == 0).any()
    assert h.coverage > 0.95
    d = run(RunSpec("3d-dv-hop", 150, 15, 15, dim=3, side=40, seed=2))
    assert h.mean_error_r < d.mean_error_r
    assert {n["level"] for n in h.to_document()["nodes"]} <= {-1, 0, 1, 2}


def test_coplanar_candidates_get_an_anchor_off_the_plane():
    rng = np.random.default_rng(0)
    flat = np.column_stack([rng.uniform(0, 50, (9, 2)), np.full(9, 5.0)])
    cand = np.vstack([flat, [[25.0, 25.0, 40.0]]])[None]          # nearest 9 are coplanar
    valid = np.ones((1, 10), bool)
    chosen, degree = select_anchor_sets(cand, valid, start=6, largest=10, target=0.2)
    assert chosen[0, 9] and degree[0] >= 0.2
    chosen, degree = select_anchor_sets(cand[:, :9], valid[:, :9], start=6, largest=9,
                                        target=0.2)
    assert degree[0] < 1e-9                                      # nothing could help


def test_centroid_places_a_node_at_the_mean_of_the_beacons_it_hears():
    net = make_network(nodes=40, beacons=12, radius=30, seed=1)
    loc = centroid(net)
    p = net.positions
    i = int(np.flatnonzero(~net.is_beacon)[0])
    heard = [b for b in net.beacon_ids if np.linalg.norm(p[b] - p[i]) <= 30]
    if heard:
        np.testing.assert_allclose(loc.estimates[i], p[heard].mean(0))
    else:
        assert np.isnan(loc.estimates[i]).all()


def test_amorphous_hop_size_is_below_r_and_grows_with_density():
    a, b = kleinrock_silvester_hop_size(8, 1.0), kleinrock_silvester_hop_size(20, 1.0)
    assert 0.5 < a < b < 1.0
    r = run(RunSpec("amorphous", 150, 20, 20, seed=2))
    assert r.coverage > 0.9 and r.mean_error_r < 0.8


def test_a_c_shaped_region_is_worse_than_the_square():
    sq = np.mean([run(RunSpec("dv-hop", 100, 20, 25, seed=s)).mean_error_r
                  for s in range(5)])
    c = np.mean([run(RunSpec("dv-hop", 100, 20, 25, region="c", seed=s)).mean_error_r
                 for s in range(5)])
    assert c > 1.5 * sq
