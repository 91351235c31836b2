"""Beacon localization against the literature, and the paper's claims, over 100 seeds.

- Classic DV-Hop, 100 nodes in 100 x 100 m with 20 beacons, at R = 20, 25 and 30 m,
  beside the literature's average errors 0.46 R, 0.36 R and 0.31 R (target: within
  0.05 R). The literature linearizes eq. (11) against the last beacon; we print that form
  (the reference, which the target is on) and our default mean-centred form beside it.
- 3D-DV-Hop, 250 nodes in a 50 m cube with 10 % beacons (R = 15 m), reported.
- DV-Hop in a C-shaped region against the square (target: at least 2x worse).
- The claims below are the paper's, reported (HOLDS or not), not targets of ours.
- The paper's claims on the same networks (trial t uses seed 1 + t for every algorithm):
  TMB-DV-Hop < MB-DV-Hop < DV-Hop in mean error; the multi-mobile-beacon hierarchy <
  3D-DV-Hop, with a smaller spread across trials. Each margin is reported with the
  spread of the paired per-network difference and the share of networks where it holds.

    .venv/bin/python bench/beacons_reference.py [--trials 100] [--workers 2]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from support.common import Bench

from courtside.core.beacons import RunSpec
from courtside.core.beacons.experiments import sweep

LITERATURE = {20: 0.46, 25: 0.36, 30: 0.31}


def _stats(e: np.ndarray) -> str:
    return f"{e.mean():.3f} ± {e.std():.3f} R [{e.min():.3f}, {e.max():.3f}]"


def _paired(name_a: str, a: np.ndarray, name_b: str, b: np.ndarray) -> dict:
    d = b - a
    half = 1.96 * d.std() / np.sqrt(d.size)
    holds = a.mean() < b.mean()
    verdict = ("HOLDS" if d.mean() > half else "holds in the mean, within noise") if holds \
        else ("DOES NOT HOLD" if -d.mean() > half else "does not hold, within noise")
    print(f"    {name_a} {a.mean():.3f} R < {name_b} {b.mean():.3f} R: {verdict}; "
          f"margin {d.mean():+.3f} R ± {half:.3f} (95 %, paired std {d.std():.3f}), "
          f"better on {100 * np.mean(d > 0):.0f} % of the networks")
    return {"a": float(a.mean()), "b": float(b.mean()), "margin": float(d.mean()),
            "half_95": float(half), "holds": bool(holds), "verdict": verdict,
            "better_share": float(np.mean(d > 0))}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    bench = Bench(__file__, args)
    t_all = time.perf_counter()
    kw = dict(trials=args.trials, workers=args.workers)

    print(f"classic DV-Hop, 100 nodes in 100 x 100 m, 20 beacons, {args.trials} seeds")
    runs = {lin: sweep(RunSpec("dv-hop", 100, 20, 25.0, seed=1, linearization=lin),
                       vary="radius", values=list(LITERATURE), **kw)
            for lin in ("last", "mean")}
    print("    R    literature   ours (classic, last-beacon form)      ratio  |diff|  "
          "ours (mean form)   coverage")
    for i, (r, lit) in enumerate(LITERATURE.items()):
        e = runs["last"].errors("dv-hop", i)
        m = runs["mean"].errors("dv-hop", i)
        cov = runs["last"].rows[i].coverage[0]
        within = bench.target(f"literature_diff[R={r}]", f"classic DV-Hop at R = {r} m, "
                              f"|mean error - literature {lit:.2f} R|", abs(e.mean() - lit),
                              "<=", 0.05, "R")
        bench.figure(f"dv_hop[R={r}]", {"last": float(e.mean()), "mean": float(m.mean()),
                                        "literature": lit, "coverage": float(cov)})
        print(f"  {r:4d} m   {lit:.2f} R     {_stats(e):34s}  {e.mean() / lit:5.2f}  "
              f"{abs(e.mean() - lit):.3f} {'ok' if within else 'OUT'}  {m.mean():.3f} R   "
              f"{100 * cov:.1f} %")

    print("\n3D-DV-Hop, 250 nodes in a 50 m cube, 25 beacons (10 %), R = 15 m")
    b3 = RunSpec("3d-dv-hop", 250, 25, 15.0, dim=3, side=50.0, seed=1)
    s3 = sweep(b3, algorithms=["3d-dv-hop", "hierarchy", "tmb-dv-hop"], **kw)
    e3 = s3.errors("3d-dv-hop")
    print(f"    3D-DV-Hop: {_stats(e3)}, coverage {100 * s3.rows[0].coverage[0]:.1f} %")

    print("\nC-shaped region against the square (DV-Hop, R = 25 m)")
    sq = runs["mean"].errors("dv-hop", 1)
    cs = sweep(RunSpec("dv-hop", 100, 20, 25.0, region="c", seed=1), **kw)
    ec = cs.errors("dv-hop")
    ratio = ec.mean() / sq.mean()
    bench.target("c_over_square", "DV-Hop mean error, C-shaped region over the square",
                 ratio, ">=", 2.0, "x")
    print(f"    square {_stats(sq)}\n    C      {_stats(ec)}\n    C / square = {ratio:.2f} x "
          f"(target >= 2: {'ok' if ratio >= 2 else 'NO'})")

    print("\nthe paper's claims, on the same networks (default solver: mean-centred eq. 11)")
    for lin in ("mean", "last"):
        print(f"  linearization {lin}:")
        fam = sweep(RunSpec("dv-hop", 100, 20, 25.0, seed=1, linearization=lin),
                    algorithms=["dv-hop", "mb-dv-hop", "tmb-dv-hop"], vary="radius",
                    values=list(LITERATURE), **kw)
        for i, r in enumerate(LITERATURE):
            dv, mb, tmb = (fam.errors(a, i) for a in ("dv-hop", "mb-dv-hop", "tmb-dv-hop"))
            print(f"   R = {r} m: DV {_stats(dv)}; MB {_stats(mb)}; TMB {_stats(tmb)}")
            bench.figure(f"claim[{lin}, R={r}] TMB < MB", _paired("TMB", tmb, "MB", mb))
            bench.figure(f"claim[{lin}, R={r}] MB < DV", _paired("MB", mb, "DV", dv))
    h = s3.errors("hierarchy")
    print("  3D (250 nodes, 50 m cube, 25 beacons, 3 mobile beacons, R = 15 m):")
    print(f"    hierarchy {_stats(h)}, coverage {100 * s3.rows[1].coverage[0]:.1f} %; "
          f"3D-DV-Hop {_stats(e3)}")
    bench.figure("claim[3D] hierarchy < 3D-DV-Hop", _paired("hierarchy", h, "3D-DV-Hop", e3))
    bench.figure("claim[3D] spread", {"hierarchy_std": float(h.std()),
                                      "dv_hop_3d_std": float(e3.std())})
    print(f"    spread across trials: hierarchy std {h.std():.3f} R vs 3D-DV-Hop "
          f"{e3.std():.3f} R ({'smaller: HOLDS' if h.std() < e3.std() else 'DOES NOT HOLD'}"
          f", ratio {h.std() / e3.std():.2f}); range {h.max() - h.min():.3f} vs "
          f"{e3.max() - e3.min():.3f} R")
    tmb3 = s3.errors("tmb-dv-hop")
    one = sweep(RunSpec("hierarchy", 250, 25, 15.0, dim=3, side=50.0, seed=1, levels=1),
                **kw).errors("hierarchy")
    print("    ablation, same virtual beacons: every anchor, no coplanarity selection "
          f"(3 mobile beacons, TMB-DV-Hop in 3D) {_stats(tmb3)}")
    print(f"    ablation: one level only (no secondary beacons) {_stats(one)}")
    bench.figure("ablation", {"tmb_dv_hop_3d": float(tmb3.mean()),
                              "one_level": float(one.mean())})
    print(f"\n{time.perf_counter() - t_all:.0f} s in all")
    return bench.finish()


if __name__ == "__main__":
    sys.exit(main())
