"""The Beacon network workspace: build a network, run the algorithms, compare them.

The parameter panel on the left; on the right the network view with a node inspector,
and the comparison plots (average error and coverage against the swept parameter, the
CDF of per-node errors), each exportable as PNG, SVG and CSV. "Run" localizes one network
with every chosen algorithm (inline when it is quick, else on the worker); "Sweep" runs
a comparison on the worker, with progress and Cancel, and its trials stream into the
plots. A cancelled or failed sweep keeps its finished trials, marked PARTIAL.

Register it with ``window.add_workspace("Beacons", BeaconWorkspace(window))``.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np
from PySide6.QtCore import Qt, QTimer
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QFileDialog,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QScrollArea,
    QSplitter,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

from courtside.core.errors import CourtsideError
from courtside.widgets.network_view import NetworkPicture, NetworkView
from courtside.widgets.sweep_plots import CdfPlot, StatsVsParameterPlot

from .parameter_panel import ParameterPanel
from .view_model import (
    INLINE_BUDGET,
    BeaconModel,
    RunBundle,
    label,
    run_cost,
    run_networks,
    run_sweep,
)


def _xyz(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.1f}" for v in p) + ") m"


def describe(spec, *, vary: str = "") -> str:
    """The fixed settings of a run or sweep, for titles (the varied one left out)."""
    parts = []
    if vary != "nodes":
        parts.append(f"N = {spec.nodes}")
    if vary != "beacons":
        parts.append(f"B = {spec.beacons}")
    if vary != "radius":
        parts.append(f"R = {spec.radius:g} m")
    shape = {"square": "square" if spec.dim == 2 else "cube", "c": "C shape",
             "o": "O shape"}[spec.region]
    parts.append(f"{spec.side:g} m {shape} ({spec.dim}D)")
    if spec.radio != "unit-disk":
        parts.append(spec.radio + (f" {spec.doi:g}" if spec.radio == "doi" else ""))
    return ", ".join(parts)


class BeaconWorkspace(QWidget):
    """The analyst's workspace for beacon localization (see the module notes).

    Parameters
    ----------
    window : MainWindow
        Its ``run_task``, status bar and ``show_error`` are used.
    model : BeaconModel, optional
    """

    def __init__(self, window, model: BeaconModel | None = None) -> None:
        super().__init__()
        self.window = window
        self.model = model or BeaconModel(self)
        self.panel = ParameterPanel()
        self.run_button = QPushButton("Run (one network)")
        self.run_button.setToolTip("localize one network with every chosen algorithm")
        self.sweep_button = QPushButton("Sweep (compare)")
        self.sweep_button.setToolTip("many seeded trials per algorithm and value, on the "
                                     "worker; Cancel in the status bar keeps finished trials")
        left = QWidget()
        ll = QVBoxLayout(left)
        ll.setContentsMargins(0, 0, 0, 0)
        scroll = QScrollArea()
        scroll.setWidgetResizable(True)
        scroll.setWidget(self.panel)
        # the panel scrolls down, never sideways: the pane is as wide as the panel needs
        scroll.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        scroll.setMinimumWidth(self.panel.minimumSizeHint().width() + 2 * scroll.frameWidth()
                               + scroll.verticalScrollBar().sizeHint().width())
        ll.addWidget(scroll, 1)
        buttons = QHBoxLayout()
        buttons.addWidget(self.run_button)
        buttons.addWidget(self.sweep_button)
        ll.addLayout(buttons)
        left.setMinimumWidth(440)

        self.network_view = NetworkView()
        self.shown_algorithm = QComboBox()
        self.links_box = QCheckBox("radio links")
        self.links_box.setChecked(True)
        self.inspector = QLabel("click or hover a node to inspect it")
        self.inspector.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.inspector.setWordWrap(True)
        net_page = QWidget()
        nl = QVBoxLayout(net_page)
        nl.setContentsMargins(0, 0, 0, 0)
        bar = QHBoxLayout()
        bar.addWidget(QLabel("show"))
        bar.addWidget(self.shown_algorithm)
        bar.addWidget(self.links_box)
        bar.addStretch(1)
        nl.addLayout(bar)
        nl.addWidget(self.network_view, 1)
        nl.addWidget(self.inspector)

        self.error_plot = StatsVsParameterPlot(
            title="Average localization error", y_label="average error (fraction of R)")
        self.coverage_plot = StatsVsParameterPlot(
            title="Coverage", y_label="coverage (% of unknown nodes localized)",
            y_percent=True)
        self.cdf_plot = CdfPlot()
        self.tabs = QTabWidget()
        self.tabs.addTab(net_page, "Network")
        for plot, name in ((self.error_plot, "Average error"),
                           (self.coverage_plot, "Coverage"), (self.cdf_plot, "Error CDF")):
            self.tabs.addTab(self._with_exports(plot, name), name)
        self.status = QLabel("set the network and the algorithms, then Run or Sweep")
        self.status.setWordWrap(True)
        self.status.setTextFormat(Qt.TextFormat.RichText)
        right = QWidget()
        rl = QVBoxLayout(right)
        rl.setContentsMargins(0, 0, 0, 0)
        rl.addWidget(self.tabs, 1)
        rl.addWidget(self.status)
        split = QSplitter()
        split.setObjectName("beaconsSplitter")    # its state is remembered per user
        split.setChildrenCollapsible(False)
        split.addWidget(left)
        split.addWidget(right)
        split.setStretchFactor(1, 1)
        split.setSizes([410, 1000])
        self.splitter = split
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        lay.addWidget(split)

        self.run_button.clicked.connect(self.run_one)
        self.sweep_button.clicked.connect(self.start_sweep)
        self.links_box.toggled.connect(self.network_view.set_links_visible)
        self.shown_algorithm.currentIndexChanged.connect(self._draw_network)
        self.network_view.nodeClicked.connect(self.inspect)
        self.network_view.nodeHovered.connect(self._hovered)
        self.model.runChanged.connect(self._on_run)
        self.model.sweepReset.connect(self._on_sweep_reset)
        self.model.sweepUpdated.connect(self._on_sweep_update)
        self.model.sweepFinished.connect(self._on_sweep_finished)
        if hasattr(window, "busyChanged"):
            window.busyChanged.connect(self._busy)

    def _with_exports(self, plot, name: str) -> QWidget:
        page = QWidget()
        pl = QVBoxLayout(page)
        pl.setContentsMargins(0, 0, 0, 0)
        pl.addWidget(plot, 1)
        row = QHBoxLayout()
        row.addStretch(1)
        for kind in ("PNG", "SVG", "CSV"):
            b = QPushButton(f"Export {kind}...")
            b.clicked.connect(lambda _=False, k=kind, p=plot, n=name: self._export(p, n, k))
            row.addWidget(b)
        pl.addLayout(row)
        return page

    def _export(self, plot, name: str, kind: str) -> None:
        ext = kind.lower()
        path, _ = QFileDialog.getSaveFileName(
            self, f"Export {name} as {kind}", f"{name.lower().replace(' ', '_')}.{ext}",
            f"{kind} (*.{ext})")
        if not path:
            return
        try:
            out = getattr(plot, f"export_{ext}")(Path(path))
        except OSError as exc:
            self.window.show_error(f"Export {kind}", f"could not write {path}: {exc}")
            return
        self._say(f"wrote {out}")

    def _busy(self, busy: bool) -> None:
        self.run_button.setEnabled(not busy)
        self.sweep_button.setEnabled(not busy)

    def _say(self, html: str, *, error: bool = False) -> None:
        self.status.setText(f"<span style='color:#b00000'>{html}</span>" if error else html)
        self.window.statusBar().showMessage(html.split("<")[0][:200], 8000)

    def _failed(self, title: str, message: str) -> None:
        self._say(f"{title}: {message.splitlines()[0] if message else 'failed'}", error=True)
        self.window.show_error(title, message)

    # ------------------------------------------------------------------ run one
    def showEvent(self, event) -> None:
        """The first time it is shown, the workspace runs its default network, so that an
        analyst never meets an empty plot."""
        super().showEvent(event)
        if self.model.bundle is None and not getattr(self, "_first_run", False):
            self._first_run = True
            QTimer.singleShot(0, self.run_one)

    def run_one(self) -> None:
        """Localize one network with every chosen algorithm."""
        algs = self.panel.algorithms()
        if not algs:
            self._failed("Run", "choose at least one algorithm")
            return
        try:
            specs = [self.panel.spec(a) for a in algs]
        except CourtsideError as exc:
            self._failed("Run", str(exc))
            return
        if run_cost(specs) <= INLINE_BUDGET:
            try:
                bundle = run_networks(specs)
            except CourtsideError as exc:
                self._failed("Run", str(exc))
                return
            self.model.set_bundle(bundle)
            return
        self.window.run_task(f"localizing {specs[0].nodes:,} nodes", run_networks, specs,
                             on_done=self.model.set_bundle,
                             on_failed=lambda m: self._failed("Run", m))

    def _on_run(self) -> None:
        b = self.model.bundle
        assert b is not None
        self.shown_algorithm.blockSignals(True)
        self.shown_algorithm.clear()
        for s in b.specs:
            self.shown_algorithm.addItem(label(s.algorithm), s.algorithm)
        self.shown_algorithm.blockSignals(False)
        self._draw_network()
        self.cdf_plot.set_curves({label(a): r.errors_r for a, r in b.runs.items()},
                                 title="CDF of per-node error: " + describe(b.specs[0])
                                 + f", seed {b.specs[0].seed}")
        lines = []
        for a, r in b.runs.items():
            unreach = b.unreachable_ids(a)
            text = (f"<b>{label(a)}</b>: average error {r.mean_error_r:.3f} R, max "
                    f"{r.max_error_r:.3f} R, coverage {100 * r.coverage:.1f} % "
                    f"({r.unlocalized} unlocalized)")
            if not np.isfinite(r.mean_error_r):
                text = (f"<b>{label(a)}</b>: <span style='color:#b00000'>no unknown node "
                        f"was localized</span> ({r.unlocalized} unlocalized)")
            if unreach.size:
                ids = ", ".join(str(i) for i in unreach[:12]) + (" ..." if unreach.size > 12
                                                                  else "")
                text += (f"; <span style='color:#b00000'>{unreach.size} unknown nodes are "
                         f"unreachable (disconnected network): {ids}</span>")
            lines.append(text)
        self._say("<br>".join(lines))
        self.tabs.setCurrentIndex(0)

    def _draw_network(self) -> None:
        b = self.model.bundle
        a = self.shown_algorithm.currentData()
        if b is None or a is None:
            return
        r = b.runs[a]
        spec = next(s for s in b.specs if s.algorithm == a)
        self.network_view.set_picture(NetworkPicture(
            r.positions, r.is_beacon, r.estimates, b.node_errors(a), b.links,
            r.virtual_beacons, b.paths.get(a, []),
            f"{label(a)}: {describe(spec)}, seed {spec.seed}; "
            + (f"average error {r.mean_error_r:.3f} R" if np.isfinite(r.mean_error_r)
               else "no unknown node could be localized")))
        self.network_view.set_links_visible(self.links_box.isChecked())

    def _hovered(self, index: int) -> None:
        if index >= 0:
            self.inspect(index)

    def inspect(self, index: int) -> str:
        """Show (and return) what core computed for node ``index``."""
        b = self.model.bundle
        a = self.shown_algorithm.currentData()
        if b is None or a is None:
            return ""
        r = b.runs[a]
        hops = int(b.hops_to_beacon[index])
        hop_text = (f"{hops} hops to the nearest static beacon" if hops >= 0 else
                    "no static beacon reachable")
        if r.is_beacon[index]:
            text = f"node {index}: static beacon at {_xyz(r.positions[index])}"
        elif not np.all(np.isfinite(r.estimates[index])):
            why = ("unreachable: no path to any anchor (disconnected network)"
                   if r.unreachable[index] else "not localized (too few or ill-placed "
                   "anchors)")
            text = f"node {index}: true {_xyz(r.positions[index])}; {why}; {hop_text}"
        else:
            text = (f"node {index}: true {_xyz(r.positions[index])}; estimate "
                    f"{_xyz(r.estimates[index])}; error {b.node_errors(a)[index]:.3f} R; "
                    f"{hop_text}")
        self.inspector.setText(text)
        self.network_view.select_node(index)
        return text

    # ------------------------------------------------------------------ sweeps
    def start_sweep(self) -> None:
        """Start the comparison sweep on the worker."""
        try:
            request = self.panel.sweep_request()
        except CourtsideError as exc:
            self._failed("Sweep", str(exc))
            return
        self.model.begin_sweep(request)
        self.window.run_task(
            f"sweep: {request.total:,} trials", run_sweep, request,
            on_trial=self.model.relay.trial.emit, on_done=self.model.finish_sweep,
            on_failed=self._sweep_failed,
            on_cancelled=lambda: self.model.stop_sweep("cancelled"))
        self.tabs.setCurrentIndex(1)

    def _sweep_failed(self, message: str) -> None:
        first = message.splitlines()[0] if message else "failed"
        self.model.stop_sweep("failed", first)
        self.window.show_error("Sweep", message)

    def _on_sweep_reset(self) -> None:
        r = self.model.request
        assert r is not None
        names = [label(a) for a in r.algorithms]
        x_label = self.panel.x_label() if self.panel.vary.currentText() == r.vary else r.vary
        what = f"{describe(r.base, vary=r.vary)}, {r.trials} trials per point"
        self.error_plot.reset(r.algorithms, r.values, x_label, labels=names,
                              title=f"Average localization error: {what}")
        self.coverage_plot.reset(r.algorithms, r.values, x_label, labels=names,
                                 title=f"Coverage: {what}")
        self._say(f"sweep of {r.total:,} trials started")

    def _on_sweep_update(self, new: list) -> None:
        s = self.model.summary
        assert s is not None
        rows = defaultdict(list)
        for row in s.rows:
            rows[row.algorithm].append(row)
        for a, rs in rows.items():
            n = [x.trials for x in rs]
            self.error_plot.set_stats(a, *zip(*[x.error for x in rs], strict=True), n)
            self.coverage_plot.set_stats(a, *zip(*[x.coverage for x in rs], strict=True), n)
        by_alg = defaultdict(list)
        for o in new:
            by_alg[o.algorithm].append(o)
        for a, os_ in by_alg.items():
            vi = [o.value_index for o in os_]
            tr = [o.trial for o in os_]
            self.error_plot.add_points(a, vi, tr, [o.mean_error_r for o in os_])
            self.coverage_plot.add_points(a, vi, tr, [o.coverage for o in os_])
        total = self.model.request.total if self.model.request else 0
        self.status.setText(f"sweep: {len(self.model.outcomes):,} of {total:,} trials in")

    def _on_sweep_finished(self, how: str) -> None:
        self._on_sweep_update([])
        partial = self.model.partial
        for plot in (self.error_plot, self.coverage_plot):
            plot.set_partial(partial)
        s = self.model.summary
        if how == "done":
            best = []
            assert s is not None
            for a in dict.fromkeys(r.algorithm for r in s.rows):
                means = [r.error[0] for r in s.rows if r.algorithm == a]
                best.append(f"{label(a)} " + " / ".join(f"{m:.3f}" for m in means))
            self._say(f"sweep done: {len(self.model.outcomes):,} trials; average error "
                      f"(fraction of R) per value: " + "; ".join(best))
        else:
            self._say(f"<b>PARTIAL</b> sweep: {partial}; the plots show the finished "
                      "trials only", error=True)


__all__ = ["BeaconWorkspace", "RunBundle"]
