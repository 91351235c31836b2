"""``courtside beacons run`` and ``courtside beacons sweep``.

Registered by :func:`add_parser` from :mod:`courtside.core.cli.main`. Numbers are parsed here,
not by argparse, so that a bad value gives the house's one-line error and exit code 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import math

from ..beacons.checks import BeaconInputError
from ..beacons.experiments import VARIABLES, sweep
from ..beacons.localize import run
from ..beacons.multilateration import LINEARIZATIONS
from ..beacons.network import DEPLOYMENTS
from ..beacons.paths import PATHS
from ..beacons.radio import MODELS
from ..beacons.region import REGIONS
from ..beacons.result import write_run
from ..beacons.spec import ALGORITHMS, RunSpec
from .progress_bar import ProgressBar

_INT_FIELDS = ("nodes", "beacons", "seed", "mobile_beacons", "levels")
_FLOAT_FIELDS = ("side", "radius", "jitter", "alpha", "p_link", "doi", "path_spacing",
                 "broadcast_spacing")


def _number(name: str, text: str | None, kind: type):
    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        raise BeaconInputError(f"--{name.replace('_', '-')} must be a number, "
                               f"got {text!r}") from None
    if kind is int:
        if not math.isfinite(value) or not value.is_integer():
            raise BeaconInputError(f"--{name.replace('_', '-')} must be a whole number, "
                                   f"got {text!r}")
        return int(value)
    return value


def _spec(args, algorithm: str) -> RunSpec:
    fields = {"algorithm": algorithm, "dim": int(args.dim), "region": args.region,
              "deployment": args.deployment, "radio": args.radio, "path": args.path,
              "linearization": args.linearization, "refine": args.refine}
    for name in _INT_FIELDS + _FLOAT_FIELDS:
        value = _number(name, getattr(args, name), int if name in _INT_FIELDS else float)
        if value is not None:
            fields[name] = value
    return RunSpec(**fields)


def _network_args(q: argparse.ArgumentParser) -> None:
    q.add_argument("--dim", choices=("2", "3"), default="2", help="2 or 3 (default 2)")
    q.add_argument("--region", choices=REGIONS, default="square",
                   help="square (a cube in 3D), c or o shaped (default square)")
    q.add_argument("--side", metavar="METRES", help="edge of the square/cube (default 100)")
    q.add_argument("--nodes", required=True, metavar="N",
                   help="static nodes, beacons included")
    q.add_argument("--beacons", required=True, metavar="B", help="static beacons")
    q.add_argument("--radius", required=True, metavar="R", help="radio range, metres")
    q.add_argument("--seed", metavar="S", help="random seed (default 1)")
    q.add_argument("--deployment", choices=DEPLOYMENTS, default="uniform",
                   help="uniform random, or a jittered grid (default uniform)")
    q.add_argument("--jitter", metavar="J", help="grid jitter in [0, 1] (default 0.5)")
    q.add_argument("--radio", choices=MODELS, default="unit-disk",
                   help="link model (default unit-disk)")
    q.add_argument("--alpha", metavar="A",
                   help="quasi-unit-disk: always linked within A x R (default 0.5)")
    q.add_argument("--p-link", dest="p_link", metavar="P",
                   help="quasi-unit-disk: link probability between A R and R (default 0.5)")
    q.add_argument("--doi", metavar="DOI",
                   help="DOI model: largest range change per degree, 0..0.2 (default 0)")
    g = q.add_argument_group("mobile beacons (mb-dv-hop, tmb-dv-hop, hierarchy)")
    g.add_argument("--mobile-beacons", dest="mobile_beacons", metavar="M",
                   help="number of mobile beacons (default: mb 1, tmb 3, hierarchy 3)")
    g.add_argument("--path", choices=PATHS, default="scan",
                   help="route of each mobile beacon (default scan)")
    g.add_argument("--path-spacing", dest="path_spacing", metavar="METRES",
                   help="lane / spiral turn / layer spacing (default R)")
    g.add_argument("--broadcast-spacing", dest="broadcast_spacing", metavar="METRES",
                   help="distance between broadcasts, Δ (default R/2)")
    g.add_argument("--levels", metavar="L", help="hierarchy levels (default 3)")
    q.add_argument("--linearization", choices=LINEARIZATIONS, default="mean",
                   help="eq. 11 reference: mean (default) or last (classic DV-Hop)")
    q.add_argument("--refine", action="store_true",
                   help="Gauss-Newton refinement after the linear solve")


def cmd_run(args) -> int:
    spec = _spec(args, args.algorithm)
    bar = ProgressBar("beacons run")
    result = run(spec, progress=bar)
    bar.close()
    write_run(args.out, result)
    unknown = int(result.unknown.sum())
    mean = "n/a" if math.isnan(result.mean_error_r) else f"{result.mean_error_r:.3f} R"
    worst = "n/a" if math.isnan(result.max_error_r) else f"{result.max_error_r:.3f} R"
    unreachable = int((result.unreachable & result.unknown).sum())
    print(f"{spec.algorithm}: mean error {mean}, max {worst}; "
          f"{unknown - result.unlocalized}/{unknown} unknown nodes localized"
          + (f", {unreachable} unreachable" if unreachable else "") + f" -> {args.out}")
    return 0


def cmd_sweep(args) -> int:
    algorithms = [a.strip() for a in args.algorithm.split(",") if a.strip()]
    for a in algorithms:
        if a not in ALGORITHMS:
            raise BeaconInputError(f"unknown algorithm {a!r}; choose from "
                                   f"{', '.join(ALGORITHMS)}")
    if not algorithms:
        raise BeaconInputError("give at least one --algorithm")
    base = _spec(args, algorithms[0])
    values: list = []
    if args.vary:
        if not args.values:
            raise BeaconInputError(f"--vary {args.vary} needs --values, e.g. --values 20,25,30")
        field = VARIABLES[args.vary]
        kind = int if field in _INT_FIELDS else float
        values = [_number(args.vary, v.strip(), kind) for v in args.values.split(",")]
    elif args.values:
        raise BeaconInputError("--values needs --vary (which parameter the values are for)")
    for a in algorithms[1:]:
        dataclasses.replace(base, algorithm=a)     # checks each algorithm's constraints
    trials = _number("trials", args.trials, int)
    workers = _number("workers", args.workers, int)
    bar = ProgressBar("beacons sweep")
    result = sweep(base, algorithms=algorithms, vary=args.vary, values=values,
                   trials=trials, workers=workers, dask=args.dask, progress=bar,
                   executor="serial" if workers == 1 else "local")
    bar.close()
    result.write(args.out)
    if args.json:
        result.write(args.json)
    for row in result.rows:
        e, c = row.error, row.coverage
        value = "" if row.value is None else f" {row.vary}={row.value:g}"
        print(f"{row.algorithm}{value}: error {e[0]:.3f} ± {e[1]:.3f} R "
              f"[{e[2]:.3f}, {e[3]:.3f}], coverage {100 * c[0]:.1f} % over {row.trials} trials")
    print(f"-> {args.out}" + (f", {args.json}" if args.json else ""))
    return 0


def add_parser(sub) -> None:
    """Add ``beacons run`` and ``beacons sweep`` to the top-level subparsers ``sub``."""
    p = sub.add_parser("beacons", help="range-free localization of a sensor network "
                       "(DV-Hop family)")
    bsub = p.add_subparsers(dest="beacons_command", required=True, metavar="COMMAND")
    q = bsub.add_parser("run", help="localize one seeded network and write RESULT.json",
                        description="Localize one seeded random network. Algorithms: "
                        + ", ".join(ALGORITHMS) + ".")
    q.add_argument("--algorithm", required=True, choices=ALGORITHMS)
    _network_args(q)
    q.add_argument("--out", required=True, metavar="RESULT.json")
    q.set_defaults(func=cmd_run)

    q = bsub.add_parser("sweep", help="many seeded trials while one parameter varies",
                        description="Trial t uses seed S + t for every algorithm and value, "
                        "so algorithms are compared on the same networks.")
    q.add_argument("--algorithm", required=True, metavar="NAME[,NAME...]",
                   help="one or more of " + ", ".join(ALGORITHMS))
    _network_args(q)
    q.add_argument("--vary", choices=tuple(VARIABLES), help="the parameter to sweep")
    q.add_argument("--values", metavar="V1,V2,...", help="its values")
    q.add_argument("--trials", required=True, metavar="T", help="trials per value")
    q.add_argument("--workers", metavar="W", help="local processes (default: CPU count)")
    q.add_argument("--dask", metavar="SCHEDULER_ADDRESS",
                   help="run on a Dask distributed cluster, e.g. tcp://10.0.0.5:8786")
    q.add_argument("--out", required=True, metavar="SWEEP.csv",
                   help="CSV, or JSON if the name ends in .json")
    q.add_argument("--json", metavar="SWEEP.json", help="also write the JSON (every trial)")
    q.set_defaults(func=cmd_sweep)
