"""Beacon engine at scale: 100,000 nodes, against networkx, and on a Dask cluster.

- DV-Hop end to end (deployment, KD-tree links, BFS hop counts from 1,000 beacons,
  hop sizes, multilateration) on 100,000 nodes in 2D, at the density of the classic
  setting (100 nodes per 100 x 100 m, R = 25 m, so a 3,162 m square). Targets: 30 s or
  less, peak memory 2 GB or less. Run in a fresh process so that its peak RSS is its own.
- Beside it, on 2,000 nodes with 200 beacons, a straightforward networkx implementation
  (``random_geometric_graph``, one ``single_source_shortest_path_length`` per beacon,
  Python loops for eq. 9, one ``lstsq`` per node): the speed ratio, and the largest
  difference between the two sets of estimates (they solve the same equations).
- A sweep of 1,000 DV-Hop trials on a Dask ``LocalCluster`` of 2 worker processes
  against the local process pool of 2 workers: the time ratio, and whether the results
  are identical.

Targets: the 100,000-node run in 30 s or less and 2 GB or less (left out with
``--skip-large``); networkx and courtside localize the same nodes, their estimates within
1e-6 m of each other; the Dask sweep's outcomes identical to the local pool's.

    .venv/bin/python bench/beacons_scale.py [--skip-large]
"""

from __future__ import annotations

import argparse
import multiprocessing
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from support.common import Bench
from support.memory import peak_rss_mb

from courtside.core.beacons import RunSpec, build_network, localize, run
from courtside.core.beacons.experiments import sweep


def _large(_: int = 0) -> tuple[float, float, float, float]:
    """The 100,000-node run; returns seconds, peak RSS MB, mean error (R), coverage."""
    t = time.perf_counter()
    r = run(RunSpec("dv-hop", 100_000, 1_000, 25.0, side=100 * np.sqrt(1000), seed=1))
    dt = time.perf_counter() - t
    peak = peak_rss_mb()
    return dt, peak, r.mean_error_r, r.coverage


def networkx_dv_hop(positions: np.ndarray, beacons: np.ndarray, radius: float) -> np.ndarray:
    """DV-Hop the straightforward way, with networkx and Python loops (mean-centred eq. 11)."""
    import networkx as nx

    n = len(positions)
    g = nx.random_geometric_graph(n, radius, pos={i: positions[i] for i in range(n)})
    hops = [nx.single_source_shortest_path_length(g, int(b)) for b in beacons]
    size = []
    for i, bi in enumerate(beacons):
        dist = hop = 0.0
        for j, bj in enumerate(beacons):
            if i != j and int(bj) in hops[i]:
                dist += float(np.linalg.norm(positions[bi] - positions[bj]))
                hop += hops[i][int(bj)]
        size.append(dist / hop if hop else np.nan)
    est = np.full((n, 2), np.nan)
    for v in range(n):
        near, best = None, None
        for i in range(len(beacons)):
            h = hops[i].get(v)
            if h is not None and np.isfinite(size[i]) and (best is None or h < best):
                near, best = i, h
        reach = [i for i in range(len(beacons)) if v in hops[i]]
        if near is None or len(reach) < 3:
            continue
        a = positions[beacons[reach]]
        d = np.array([size[near] * hops[i][v] for i in reach])
        a2, d2 = (a * a).sum(1), d * d
        X = -2 * (a - a.mean(0))
        Y = d2 - d2.mean() - a2 + a2.mean()
        est[v] = np.linalg.lstsq(X, Y, rcond=None)[0]
    est[beacons] = positions[beacons]
    return est


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--skip-large", action="store_true", help="skip the 100,000-node run")
    ap.add_argument("--trials", type=int, default=1000, help="Dask sweep trials")
    args = ap.parse_args()
    bench = Bench(__file__, args)

    if args.skip_large:
        bench.skip("large_s", "DV-Hop end to end, 100,000 nodes", "<=", 30.0, "s",
                   "--skip-large")
        bench.skip("large_peak_mb", "peak RSS of the 100,000-node run", "<=", 2048.0, "MB",
                   "--skip-large")
    else:
        ctx = multiprocessing.get_context("spawn")
        with ctx.Pool(1) as pool:
            dt, peak, err, cov = pool.apply(_large, (0,))
        print("DV-Hop end to end, 100,000 nodes, 1,000 beacons, 2D (3,162 m square, R = 25 m)")
        print(f"    time   {dt:6.1f} s    target <= 30 s    {'ok' if dt <= 30 else 'NO'}"
              f"   ({dt / 30:.2f} of the budget)")
        print(f"    memory {peak:6.0f} MB   target <= 2048 MB {'ok' if peak <= 2048 else 'NO'}"
              f"   (peak RSS of the process, imports included; {peak / 2048:.2f} of it)")
        print(f"    mean error {err:.3f} R, coverage {100 * cov:.1f} %")
        bench.figure("large", {"seconds": dt, "peak_mb": peak, "mean_error_r": err,
                               "coverage": cov})
        bench.target("large_s", "DV-Hop end to end, 100,000 nodes", dt, "<=", 30.0, "s")
        bench.target("large_peak_mb", "peak RSS of the 100,000-node run", peak, "<=", 2048.0,
                     "MB")

    spec = RunSpec("dv-hop", 2000, 200, 25.0, side=100 * np.sqrt(20), seed=1)
    net = build_network(spec)
    t = time.perf_counter()
    for _ in range(3):
        ours = localize(build_network(spec), spec)
    t_ours = (time.perf_counter() - t) / 3
    t = time.perf_counter()
    ref = networkx_dv_hop(net.positions, net.beacon_ids, spec.radius)
    t_nx = time.perf_counter() - t
    both = np.isfinite(ref).all(1) & np.isfinite(ours.estimates).all(1)
    same_set = bool(np.array_equal(np.isfinite(ref).all(1), np.isfinite(ours.estimates).all(1)))
    diff = float(np.abs(ref[both] - ours.estimates[both]).max())
    print("\nDV-Hop, 2,000 nodes, 200 beacons: courtside vs straightforward networkx")
    print(f"    courtside {1000 * t_ours:8.1f} ms   networkx {1000 * t_nx:8.1f} ms   "
          f"speed ratio {t_nx / t_ours:6.1f} x")
    print(f"    same nodes localized: {same_set}; largest estimate difference {diff:.2e} m")
    bench.figure("networkx", {"courtside_s": t_ours, "networkx_s": t_nx,
                              "speed_ratio": t_nx / t_ours})
    bench.target("networkx_other_nodes", "nodes localized by only one of networkx and "
                 "courtside", int(np.sum(np.isfinite(ref).all(1)
                                         != np.isfinite(ours.estimates).all(1))), "<=", 0)
    bench.target("networkx_diff_m", "largest difference of the estimates from networkx's",
                 diff, "<=", 1e-6, "m")

    from distributed import LocalCluster

    base = RunSpec("dv-hop", 100, 20, 25.0, seed=1)
    t = time.perf_counter()
    local = sweep(base, trials=args.trials, workers=2)
    t_local = time.perf_counter() - t
    t = time.perf_counter()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        t_start = time.perf_counter() - t
        t = time.perf_counter()
        remote = sweep(base, trials=args.trials, dask=cluster.scheduler_address)
        t_dask = time.perf_counter() - t
    same = remote.outcomes == local.outcomes
    print(f"\nsweep of {args.trials} DV-Hop trials (100 nodes, 20 beacons, R = 25 m)")
    print(f"    local pool, 2 processes  {t_local:6.2f} s")
    print(f"    Dask LocalCluster, 2 workers {t_dask:6.2f} s (+ {t_start:.1f} s to start it)"
          f"   Dask / local = {t_dask / t_local:.2f}")
    print(f"    identical results: {same}; mean error {local.rows[0].error[0]:.4f} R both")
    bench.figure("dask", {"local_s": t_local, "dask_s": t_dask, "start_s": t_start,
                          "dask_over_local": t_dask / t_local})
    bench.target("dask_differs", "Dask sweep outcomes not identical to the local pool's",
                 int(not same), "<=", 0)
    return bench.finish()


if __name__ == "__main__":
    sys.exit(main())
