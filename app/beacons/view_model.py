"""The view-model of the Beacon network workspace: the last run and the running sweep.

Every number it holds was computed by ``core.beacons``: the runs (:func:`run_networks`
calls ``build_network`` and ``localize``), the hop counts (``graph.hop_counts``), the
mobile routes (``paths.routes``) and the sweep's statistics (``experiments.sweep`` and,
while trials stream in or after a cancel, ``experiments.summarize``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from PySide6.QtCore import QObject, QTimer, Signal
from scipy import sparse

from courtside.core.beacons import BeaconRun, RunSpec, build_network, localize
from courtside.core.beacons.experiments import SweepResult, TrialOutcome, summarize, sweep
from courtside.core.beacons.graph import UNREACHABLE, hop_counts
from courtside.core.beacons.paths import routes
from courtside.core.beacons.spec import MOBILE
from courtside.core.progress import Cancelled, Progress, check, sub_progress

ALGORITHM_LABELS = {"dv-hop": "DV-Hop", "mb-dv-hop": "MB-DV-Hop", "tmb-dv-hop": "TMB-DV-Hop",
                    "3d-dv-hop": "3D-DV-Hop", "hierarchy": "multi-mobile-beacon hierarchy",
                    "centroid": "Centroid", "amorphous": "Amorphous"}
PARAMETER_LABELS = {"nodes": "static nodes N, beacons included (count)",
                    "beacons": "static beacons B (count)", "radius": "radio range R (m)",
                    "path-spacing": "mobile path spacing (m)",
                    "broadcast-spacing": "broadcast spacing \u0394 (m)",
                    "doi": "degree of irregularity DOI (unitless)",
                    "mobile-beacons": "mobile beacons (count)"}
INLINE_BUDGET = 8_000   # node-units (a static run of N nodes costs N, a mobile one 10 N)
REFRESH_MS = 100        # streamed trials reach the plots at most this often


def label(algorithm: str) -> str:
    """The algorithm's name as the paper writes it."""
    return ALGORITHM_LABELS.get(algorithm, algorithm)


def run_cost(specs: Sequence[RunSpec]) -> int:
    """A rough cost of running ``specs`` (about 30 us per unit on this machine)."""
    return sum(s.nodes * (10 if s.mobile else 1) for s in specs)


@dataclass(frozen=True, eq=False)
class RunBundle:
    """Several algorithms run on one network (the same seed and network fields).

    Attributes
    ----------
    specs : tuple of RunSpec
    runs : dict of str to BeaconRun
        By algorithm.
    links : ndarray of int, shape (E, 2)
        The network's radio links (i < j).
    hops_to_beacon : ndarray of int, shape (N,)
        Hops to the nearest static beacon (-1: none reachable, or no static beacon).
    paths : dict of str to list of ndarray
        Each mobile algorithm's routes.
    """

    specs: tuple[RunSpec, ...]
    runs: dict[str, BeaconRun]
    links: np.ndarray
    hops_to_beacon: np.ndarray
    paths: dict[str, list[np.ndarray]] = field(default_factory=dict)

    def node_errors(self, algorithm: str) -> np.ndarray:
        """Each node's error (fraction of R; NaN for beacons and unlocalized nodes),
        shape (N,): core's ``BeaconRun.errors_r`` put back at the nodes' indices."""
        r = self.runs[algorithm]
        out = np.full(len(r.positions), np.nan)
        out[r.unknown & np.all(np.isfinite(r.estimates), axis=1)] = r.errors_r
        return out

    def unreachable_ids(self, algorithm: str) -> np.ndarray:
        r = self.runs[algorithm]
        return np.flatnonzero(r.unreachable & r.unknown)


def run_networks(specs: Sequence[RunSpec], *, progress: Progress | None = None,
                 cancelled: Cancelled | None = None) -> RunBundle:
    """Build the specs' network once and localize it with each spec's algorithm.

    Parameters
    ----------
    specs : sequence of RunSpec
        Differing only in the algorithm (and its options).

    Returns
    -------
    RunBundle
    """
    specs = tuple(specs)
    widest = max(specs, key=lambda s: s.mobile)     # the memory estimate of a mobile run
    network = build_network(widest)
    upper = sparse.triu(network.adjacency, k=1).tocoo()
    links = np.column_stack([upper.row, upper.col]).astype(np.int64)
    n = len(network.positions)
    if network.beacon_ids.size:
        h = hop_counts(network.adjacency, network.beacon_ids).min(axis=0).astype(np.int64)
        h[h == UNREACHABLE] = -1
    else:
        h = np.full(n, -1, dtype=np.int64)
    runs, paths = {}, {}
    for k, spec in enumerate(specs):
        check(cancelled)
        runs[spec.algorithm] = localize(network, spec, progress=sub_progress(
            progress, k / len(specs), (k + 1) / len(specs)), cancelled=cancelled)
        if spec.mobile:
            s = spec.resolved()
            # the same stream localize gives the mobile beacons (routes draw from it first)
            rng = np.random.default_rng(np.random.SeedSequence(int(s.seed)).spawn(4)[3])
            count = {"mb-dv-hop": 1, "tmb-dv-hop": 3}.get(s.algorithm, s.mobile_beacons)
            paths[spec.algorithm] = routes(network.region, s.path, int(count or MOBILE[
                s.algorithm]), float(s.path_spacing), rng)
    return RunBundle(specs, runs, links, h, paths)


@dataclass(frozen=True)
class SweepRequest:
    """A comparison sweep, as the parameter panel describes it."""

    base: RunSpec
    algorithms: tuple[str, ...]
    vary: str
    values: tuple[float, ...]
    trials: int
    executor: str = "local"
    dask: str | None = None

    @property
    def total(self) -> int:
        return len(self.algorithms) * max(len(self.values), 1) * self.trials


def run_sweep(request: SweepRequest, *, on_trial=None, progress: Progress | None = None,
              cancelled: Cancelled | None = None) -> SweepResult:
    """``core.beacons.experiments.sweep`` of ``request`` (on the worker thread)."""
    return sweep(request.base, algorithms=request.algorithms, vary=request.vary,
                 values=request.values, trials=request.trials, executor=request.executor,
                 dask=request.dask or None, progress=progress, cancelled=cancelled,
                 on_trial=on_trial)


class TrialRelay(QObject):
    """Carries trials from the worker thread to the GUI thread (a queued signal)."""

    trial = Signal(object)


class BeaconModel(QObject):
    """The workspace's state.

    Signals
    -------
    runChanged()
        A new :attr:`bundle`.
    sweepReset()
        A sweep starts (:attr:`request` is set, no trial yet).
    sweepUpdated(list)
        New trials arrived (the list), and :attr:`summary` holds every trial so far.
    sweepFinished(str)
        ``"done"``, ``"cancelled"`` or ``"failed"``; :attr:`partial` says what is missing.
    """

    runChanged = Signal()
    sweepReset = Signal()
    sweepUpdated = Signal(list)
    sweepFinished = Signal(str)

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.bundle: RunBundle | None = None
        self.request: SweepRequest | None = None
        self.outcomes: list[TrialOutcome] = []
        self.summary: SweepResult | None = None
        self.partial: str | None = None
        self.relay = TrialRelay(self)
        self.relay.trial.connect(self._on_trial)
        self._pending: list[TrialOutcome] = []
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(REFRESH_MS)
        self._timer.timeout.connect(self.flush)

    # ------------------------------------------------------------------ runs
    def set_bundle(self, bundle: RunBundle) -> None:
        self.bundle = bundle
        self.runChanged.emit()

    # ---------------------------------------------------------------- sweeps
    def begin_sweep(self, request: SweepRequest) -> None:
        self.request = request
        self.outcomes, self._pending = [], []
        self.partial = None
        self.summary = summarize(request.base, request.vary, request.values,
                                 request.algorithms, [])
        self.sweepReset.emit()

    def _on_trial(self, outcome: TrialOutcome) -> None:
        self._pending.append(outcome)
        if not self._timer.isActive():
            self._timer.start()

    def flush(self) -> None:
        """Summarize the trials so far (core's statistics) and tell the plots."""
        self._timer.stop()
        if self.request is None or not self._pending:
            return
        new, self._pending = self._pending, []
        self.outcomes.extend(new)
        r = self.request
        self.summary = summarize(r.base, r.vary, r.values, r.algorithms, self.outcomes)
        self.sweepUpdated.emit(new)

    def finish_sweep(self, result: SweepResult) -> None:
        """The sweep finished: core's own result replaces the streamed summary."""
        self.flush()
        if self.request is not None:
            missing = {(o.algorithm, o.value_index, o.trial) for o in result.outcomes} - \
                {(o.algorithm, o.value_index, o.trial) for o in self.outcomes}
            extra = [o for o in result.outcomes
                     if (o.algorithm, o.value_index, o.trial) in missing]
            if extra:
                self.outcomes.extend(extra)
                self.summary = result
                self.sweepUpdated.emit(extra)
        self.summary = result
        self.partial = None
        self.sweepFinished.emit("done")

    def restore_sweep(self, request: SweepRequest, outcomes: Sequence[TrialOutcome],
                      partial: str | None = None) -> None:
        """Put a stored sweep back (a reopened session): its request, its trials (core's
        statistics summarize them, as when they streamed in) and, for a sweep that was
        cancelled or failed, what it missed.

        Parameters
        ----------
        request : SweepRequest
        outcomes : sequence of TrialOutcome
            The trials that had finished.
        partial : str, optional
            What the sweep missed (``"12 of 30 trials (cancelled)"``); None when complete.
        """
        self.begin_sweep(request)
        self._pending = list(outcomes)
        self.flush()
        self.partial = partial or None
        self.sweepFinished.emit("cancelled" if self.partial else "done")

    def stop_sweep(self, how: str, reason: str = "") -> None:
        """The sweep was cancelled or failed: keep the finished trials, marked partial."""
        self.flush()
        total = self.request.total if self.request else 0
        self.partial = f"{len(self.outcomes):,} of {total:,} trials ({how}" + \
            (f": {reason}" if reason else "") + ")"
        self.sweepFinished.emit(how)
