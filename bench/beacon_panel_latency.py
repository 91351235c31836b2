"""Latency of the Beacon workspace: redrawing a 10,000-node network, and the longest
event-loop stall during a 1,000-trial sweep (target 100 ms).

- Redraw: a 10,000-node DV-Hop run (1 km square, R = 25 m, about 96,000 links) drawn by
  :class:`courtside.widgets.network_view.NetworkView` (one item per kind of mark, links decimated
  to its budget), until the widget is painted; beside it the naive drawing, one
  pyqtgraph item per node and per error segment (links left out: they would make it
  slower still), painted the same way.
- Stall: a QTimer ticks every 10 ms on the GUI thread while the workspace runs a
  1,000-trial sweep (tiny networks) on the worker with the trials streaming into the
  plots; the longest gap between ticks is what a user would feel. Beside it, the same
  sweep run on the GUI thread, the naive way, which stalls the loop for its whole length.

    .venv/bin/python bench/beacon_panel_latency.py
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from support.common import Bench

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")


def _painted(app, widget) -> None:
    widget.repaint()
    widget.grab()
    app.processEvents()


def main() -> int:
    a = argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()
    bench = Bench(__file__, a)
    import numpy as np
    import pyqtgraph as pg
    from PySide6.QtCore import QSettings, QTimer
    from PySide6.QtWidgets import QApplication

    from courtside.app.beacons.view_model import run_networks, run_sweep
    from courtside.app.beacons.workspace import BeaconWorkspace
    from courtside.app.main_window import MainWindow
    from courtside.core.beacons import RunSpec
    from courtside.widgets.network_view import NetworkPicture, NetworkView

    app = QApplication.instance() or QApplication([])
    spec = RunSpec("dv-hop", 10_000, 100, 25, side=1000, seed=1)
    b = run_networks([spec])
    r = b.runs["dv-hop"]
    pic = NetworkPicture(r.positions, r.is_beacon, r.estimates, b.node_errors("dv-hop"),
                         b.links, r.virtual_beacons, [], "10,000 nodes")
    view = NetworkView()
    view.resize(1000, 800)
    view.show()
    _painted(app, view)
    ours = []
    for _ in range(3):
        t0 = time.perf_counter()
        view.set_picture(pic)
        _painted(app, view)
        ours.append(time.perf_counter() - t0)

    naive_w = pg.PlotWidget()
    naive_w.resize(1000, 800)
    naive_w.show()
    _painted(app, naive_w)
    t0 = time.perf_counter()
    plot = naive_w.getPlotItem()
    err = b.node_errors("dv-hop")
    cmap = pg.colormap.get("CET-L8")
    for i in range(len(r.positions)):
        plot.addItem(pg.ScatterPlotItem([r.positions[i, 0]], [r.positions[i, 1]], size=3))
        if np.isfinite(err[i]):
            plot.addItem(pg.PlotDataItem([r.positions[i, 0], r.estimates[i, 0]],
                                         [r.positions[i, 1], r.estimates[i, 1]],
                                         pen=cmap.map(min(err[i] / 1.5, 1.0), mode="qcolor")))
    _painted(app, naive_w)
    naive = time.perf_counter() - t0
    naive_w.close()

    with tempfile.TemporaryDirectory() as tmp:
        w = MainWindow(QSettings(os.path.join(tmp, "s.ini"), QSettings.Format.IniFormat))
        ws = BeaconWorkspace(w)
        w.add_workspace("Beacons", ws)
        w.resize(1400, 900)
        w.show()
        p = ws.panel
        p.set_algorithms(["dv-hop"])
        p.nodes.setValue(16)
        p.beacons.setValue(5)
        p.radius.setValue(45)
        p.vary.setCurrentText("beacons")
        p.values.setText("4, 5")
        p.trials.setValue(500)
        p.executor.setCurrentText("serial")
        ws.tabs.setCurrentIndex(1)
        for _ in range(5):
            app.processEvents()
        ticks: list[float] = []
        timer = QTimer()
        timer.setInterval(10)
        timer.timeout.connect(lambda: ticks.append(time.perf_counter()))
        timer.start()
        t0 = time.perf_counter()
        ws.start_sweep()
        while w.busy:
            app.processEvents()
            time.sleep(0.001)
        worker_s = time.perf_counter() - t0
        timer.stop()
        gaps = np.diff(ticks)
        n_trials = len(ws.model.outcomes)
        request = p.sweep_request()
        t0 = time.perf_counter()
        run_sweep(request)                       # on the GUI thread: the naive way
        gui_s = time.perf_counter() - t0

    links = len(b.links)
    print("redraw of a 10,000-node network (DV-Hop, 1 km square, R = 25 m, "
          f"{links:,} links, {view.links_shown:,} drawn)")
    print(f"  NetworkView (one item per kind, connect='pairs'): best {1000 * min(ours):6.0f} ms"
          f"  (runs: {', '.join(f'{1000 * t:.0f}' for t in ours)} ms)")
    print(f"  naive (one item per node and per error segment, no links): {1000 * naive:6.0f} ms")
    print(f"  ratio naive / ours: {naive / min(ours):.0f} x")
    print(f"event-loop stall during a {n_trials:,}-trial sweep (16 nodes, executor serial on "
          "the worker, trials streaming into the plots)")
    print(f"  on the worker: longest stall {1000 * gaps.max():6.1f} ms, 99th percentile "
          f"{1000 * np.percentile(gaps, 99):5.1f} ms over {len(gaps)} ticks in "
          f"{worker_s:.1f} s   (target <= 100 ms)")
    print(f"  on the GUI thread (naive): the loop stalls for the whole {1000 * gui_s:.0f} ms")
    print(f"  ratio naive / worker stall: {gui_s / gaps.max():.0f} x")
    bench.figure("redraw_ms", [1000 * t for t in ours])
    bench.figure("naive_redraw_ms", 1000 * naive)
    bench.figure("links", {"all": links, "drawn": view.links_shown})
    bench.figure("trials", n_trials)
    bench.figure("stall_p99_ms", 1000 * float(np.percentile(gaps, 99)))
    bench.figure("naive_stall_ms", 1000 * gui_s)
    bench.target("stall_ms", f"longest event-loop stall during a {n_trials}-trial sweep on the "
                 "worker", 1000 * float(gaps.max()), "<=", 100.0, "ms")
    return bench.finish()


if __name__ == "__main__":
    sys.exit(main())
