"""Sweeps: many seeded trials of one or more algorithms while one parameter varies.

Trial t of a sweep uses seed ``base.seed + t`` for every algorithm and every value, so
algorithms are compared on the same networks (common random numbers) and any trial can be
reproduced alone with ``courtside beacons run --seed``. Trials run in batches:

- ``executor="local"`` (default): a :class:`concurrent.futures.ProcessPoolExecutor` with
  the ``spawn`` start method (safe under a GUI's threads, and on every platform);
- ``executor="serial"``: in this process (small sweeps, tests);
- ``dask="tcp://host:8786"``: the same batches on a Dask distributed cluster (the workers
  need courtside installed). Each trial is a pure function of its spec, so the results are
  identical to the local ones for the same seeds.

Each row reports mean, std, min and max over the trials of the average error (fraction
of R, over trials that localized at least one node) and of the coverage. ``on_trial``
streams each :class:`TrialOutcome` to the caller as it arrives (a GUI plots them live),
and :func:`summarize` gives the rows of any subset of trials (a cancelled sweep's).
"""

from __future__ import annotations

import concurrent.futures as cf
import csv
import dataclasses
import io
import math
import multiprocessing
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import CancelledError, CourtsideError
from ..files.atomic import write_text_atomic
from ..files.json_writing import write_json
from ..files.reading import format_tag
from ..progress import Cancelled, Progress, check, report
from .checks import BeaconInputError, positive_int
from .spec import RunSpec

VARIABLES = {"nodes": "nodes", "beacons": "beacons", "radius": "radius",
             "path-spacing": "path_spacing", "broadcast-spacing": "broadcast_spacing",
             "doi": "doi", "mobile-beacons": "mobile_beacons"}
_INTEGER = {"nodes", "beacons", "mobile_beacons"}
DASK_CONNECT_TIMEOUT = "10s"
CSV_COLUMNS = ("algorithm", "vary", "value", "trials", "mean_error_r_mean",
               "mean_error_r_std", "mean_error_r_min", "mean_error_r_max", "coverage_mean",
               "coverage_std", "coverage_min", "coverage_max", "unlocalized_mean",
               "trials_without_estimate", "first_seed")


@dataclass(frozen=True)
class TrialOutcome:
    """One trial's figures (small, so cheap to send back from a worker)."""

    algorithm: str
    value_index: int
    trial: int
    seed: int
    mean_error_r: float
    max_error_r: float
    coverage: float
    unlocalized: int


@dataclass(frozen=True)
class SweepRow:
    """Statistics over the trials of one (algorithm, value)."""

    algorithm: str
    vary: str
    value: float | None
    trials: int
    error: tuple[float, float, float, float]       # mean, std, min, max of mean_error_r
    coverage: tuple[float, float, float, float]
    unlocalized_mean: float
    trials_without_estimate: int
    first_seed: int

    def as_dict(self) -> dict:
        def num(v):
            return None if v is None or not math.isfinite(v) else float(v)

        keys = ("mean", "std", "min", "max")
        out = {"algorithm": self.algorithm, "vary": self.vary, "value": num(self.value),
               "trials": self.trials}
        out.update({f"mean_error_r_{k}": num(v) for k, v in zip(keys, self.error, strict=True)})
        out.update({f"coverage_{k}": num(v) for k, v in zip(keys, self.coverage, strict=True)})
        out.update(unlocalized_mean=num(self.unlocalized_mean),
                   trials_without_estimate=self.trials_without_estimate,
                   first_seed=self.first_seed)
        return out


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep: one row per (algorithm, value), and every trial."""

    base: RunSpec
    vary: str
    values: tuple
    rows: tuple[SweepRow, ...]
    outcomes: tuple[TrialOutcome, ...]

    def errors(self, algorithm: str, value_index: int = 0) -> np.ndarray:
        """Per-trial mean errors of one algorithm at one value, shape (T,), trial order."""
        o = sorted((x for x in self.outcomes
                    if x.algorithm == algorithm and x.value_index == value_index),
                   key=lambda x: x.trial)
        return np.array([x.mean_error_r for x in o])

    def to_csv(self) -> str:
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=CSV_COLUMNS, lineterminator="\n")
        w.writeheader()
        for row in self.rows:
            w.writerow({k: ("" if v is None else v) for k, v in row.as_dict().items()})
        return buf.getvalue()

    def to_document(self) -> dict:
        def num(v):
            return None if not math.isfinite(v) else float(v)

        return {"format": format_tag("beacons-sweep"), "base": self.base.params(),
                "vary": self.vary, "values": list(self.values),
                "rows": [r.as_dict() for r in self.rows],
                "trials": [{"algorithm": o.algorithm, "value_index": o.value_index,
                            "trial": o.trial, "seed": o.seed,
                            "mean_error_r": num(o.mean_error_r),
                            "max_error_r": num(o.max_error_r), "coverage": o.coverage,
                            "unlocalized": o.unlocalized} for o in self.outcomes]}

    def write(self, path: str | os.PathLike) -> Path:
        """Write CSV (``.csv``) or JSON (``.json``), atomically."""
        p = Path(path)
        if p.suffix.lower() == ".json":
            return write_json(p, self.to_document())
        return write_text_atomic(p, self.to_csv())


def run_batch(specs: Sequence[tuple[int, int, RunSpec]]) -> list[TrialOutcome]:
    """Run trials in this process (the unit of work sent to a worker).

    Parameters
    ----------
    specs : sequence of (value_index, trial, RunSpec)
    """
    from threadpoolctl import threadpool_limits

    from .localize import run

    out = []
    with threadpool_limits(1):  # one BLAS thread: parallelism is across trials
        for vi, t, spec in specs:
            r = run(spec)
            out.append(TrialOutcome(spec.algorithm, vi, t, spec.seed, r.mean_error_r,
                                    r.max_error_r, r.coverage, r.unlocalized))
    return out


def trial_specs(base: RunSpec, algorithms: Sequence[str], vary: str | None,
                values: Sequence, trials: int) -> list[tuple[int, int, RunSpec]]:
    """Every trial of a sweep, checked before any runs."""
    trials = positive_int("trials", trials)
    field = None
    if vary is not None:
        if vary not in VARIABLES:
            raise BeaconInputError(f"cannot vary {vary!r}; choose one of "
                                   f"{', '.join(VARIABLES)}")
        field = VARIABLES[vary]
        if not values:
            raise BeaconInputError(f"give the values of {vary} to sweep over")
    vals = list(values) if field else [None]
    out = []
    for alg in algorithms:
        for vi, v in enumerate(vals):
            changes: dict = {"algorithm": alg}
            if field is not None:
                if field in _INTEGER:
                    if not float(v).is_integer():
                        raise BeaconInputError(f"{vary} must be whole numbers, got {v!r}")
                    v = int(v)
                changes[field] = v
            for t in range(trials):
                changes["seed"] = base.seed + t
                out.append((vi, t, dataclasses.replace(base, **changes)))
    return out


OnTrial = Callable[[TrialOutcome], None]


def summarize(base: RunSpec, vary: str, values: Sequence, algorithms: Sequence[str],
              outcomes: Sequence[TrialOutcome]) -> SweepResult:
    """The rows of a sweep from the trials that have finished (all, or some of them).

    Parameters
    ----------
    base : RunSpec
    vary : str
        The varied parameter (``""`` when none).
    values : sequence of numbers
        Its values (empty when none).
    algorithms : sequence of str
    outcomes : sequence of TrialOutcome
        Any subset of the sweep's trials, in any order; an (algorithm, value) with no
        trial yet gets a row with ``trials == 0`` and NaN statistics.

    Returns
    -------
    SweepResult
    """
    algorithms = list(algorithms)
    outcomes = sorted(outcomes, key=lambda o: (algorithms.index(o.algorithm), o.value_index,
                                               o.trial))
    rows = []
    vals = list(values) if values else [None]
    groups: dict[tuple[str, int], list[TrialOutcome]] = {}
    for x in outcomes:  # one pass (a GUI summarizes a streaming sweep often)
        groups.setdefault((x.algorithm, x.value_index), []).append(x)
    for alg in algorithms:
        for vi, v in enumerate(vals):
            o = groups.get((alg, vi), [])
            err = np.array([x.mean_error_r for x in o])
            ok = err[np.isfinite(err)]
            cov = np.array([x.coverage for x in o])

            def stats(a):
                if a.size == 0:
                    return (math.nan,) * 4
                return (float(a.mean()), float(a.std()), float(a.min()), float(a.max()))

            rows.append(SweepRow(alg, vary, None if v is None else float(v), len(o),
                                 stats(ok), stats(cov),
                                 float(np.mean([x.unlocalized for x in o])) if o
                                 else math.nan,
                                 int(err.size - ok.size), o[0].seed if o else base.seed))
    return SweepResult(base, vary, tuple(vals), tuple(rows), tuple(outcomes))


def _batches(specs: list, workers: int) -> list[list]:
    size = max(1, min(50, math.ceil(len(specs) / (4 * max(workers, 1)))))
    return [specs[i:i + size] for i in range(0, len(specs), size)]


def _emit(on_trial: OnTrial | None, outcomes: Sequence[TrialOutcome]) -> None:
    if on_trial is not None:
        for o in outcomes:
            on_trial(o)


def _gather_local(batches: list, workers: int, progress: Progress | None,
                  cancelled: Cancelled | None, total: int,
                  on_trial: OnTrial | None = None) -> list[TrialOutcome]:
    ctx = multiprocessing.get_context("spawn")
    out: list[TrialOutcome] = []
    pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
    try:
        pending = {pool.submit(run_batch, b) for b in batches}
        while pending:
            done, pending = cf.wait(pending, timeout=0.25, return_when=cf.FIRST_COMPLETED)
            for f in done:
                batch = f.result()
                out.extend(batch)
                _emit(on_trial, batch)
            check(cancelled)
            if done:
                report(progress, len(out) / total, f"{len(out)}/{total} trials")
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    return out


def _gather_dask(batches: list, address: str, progress: Progress | None,
                 cancelled: Cancelled | None, total: int,
                 on_trial: OnTrial | None = None) -> list[TrialOutcome]:
    import distributed

    try:
        client = distributed.Client(address, timeout=DASK_CONNECT_TIMEOUT,
                                    set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise CourtsideError(f"cannot reach the Dask scheduler at {address}: {exc}; start "
                             "one (dask scheduler / dask worker) or check the address") from exc
    out: list[TrialOutcome] = []
    try:
        futures = client.map(run_batch, batches, pure=False)
        for f in distributed.as_completed(futures, loop=client.loop):
            batch = f.result()
            out.extend(batch)
            _emit(on_trial, batch)
            if cancelled is not None and cancelled():
                client.cancel(futures)
                raise CancelledError("cancelled by the user; nothing was written")
            report(progress, len(out) / total, f"{len(out)}/{total} trials on Dask")
    finally:
        client.close()
    return out


def sweep(base: RunSpec, *, algorithms: Sequence[str] | None = None, vary: str | None = None,
          values: Sequence = (), trials: int = 10, executor: str = "local",
          workers: int | None = None, dask: str | None = None,
          progress: Progress | None = None,
          cancelled: Cancelled | None = None,
          on_trial: OnTrial | None = None) -> SweepResult:
    """Run ``trials`` seeded trials per algorithm and value.

    Parameters
    ----------
    base : RunSpec
        The fixed parameters; ``base.seed`` is the first trial's seed.
    algorithms : sequence of str, optional
        Default: ``[base.algorithm]``.
    vary : str, optional
        One of :data:`VARIABLES` (``"nodes"``, ``"beacons"``, ``"radius"``,
        ``"path-spacing"``, ``"broadcast-spacing"``, ``"doi"``, ``"mobile-beacons"``).
    values : sequence of numbers
        The values of ``vary``.
    trials : int
        T, trials per (algorithm, value).
    executor : {"local", "serial"}
        Ignored when ``dask`` is given.
    workers : int, optional
        Local processes (default: the CPU count).
    dask : str, optional
        A Dask scheduler address; the sweep runs there.
    progress, cancelled : callables, optional
    on_trial : callable, optional
        Called with each :class:`TrialOutcome` as soon as it is back, in the calling
        thread, in completion order (batch by batch for the process pool and Dask). A
        cancelled sweep has streamed every trial that finished before it stopped.

    Returns
    -------
    SweepResult

    Raises
    ------
    BeaconInputError
        Bad parameters (checked for every trial before any runs).
    CancelledError
    """
    algorithms = list(algorithms or [base.algorithm])
    specs = trial_specs(base, algorithms, vary, values, trials)
    total = len(specs)
    report(progress, 0.0, f"0/{total} trials")
    if dask:
        batches = _batches(specs, 8)
        out = _gather_dask(batches, dask, progress, cancelled, total, on_trial)
    elif executor == "serial" or (workers or os.cpu_count() or 1) == 1 or total == 1:
        out = []
        for vi, t, spec in specs:
            check(cancelled)
            batch = run_batch([(vi, t, spec)])
            out.extend(batch)
            _emit(on_trial, batch)
            report(progress, len(out) / total, f"{len(out)}/{total} trials")
    elif executor == "local":
        w = positive_int("workers", workers or os.cpu_count() or 1)
        out = _gather_local(_batches(specs, w), w, progress, cancelled, total, on_trial)
    else:
        raise BeaconInputError(f"executor must be local or serial, got {executor!r}")
    report(progress, 1.0, f"{total}/{total} trials")
    return summarize(base, vary or "", values, algorithms, out)
