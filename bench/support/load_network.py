"""Load benchmark, part (c): a 100,000-node network in the beacon workspace (see
``load_test.py``)."""

from __future__ import annotations

import time

from .load_harness import StallMeter, dispose, new_window, pump

N_NODES = 100_000


def part_c(app) -> dict:
    """Part (c), printed; returns its figures."""
    import courtside.widgets.network_view as nv

    w = new_window()
    ws = w.beacons
    w.sidebar.setCurrentRow(w.stack.indexOf(ws))
    pump(app, until=lambda: ws.model.bundle is not None and not w.busy, timeout=60)
    p = ws.panel
    p.set_algorithms(["dv-hop"])
    p.side.setValue(3162)
    p.nodes.setValue(N_NODES)
    p.beacons.setValue(300)
    p.radius.setValue(25)
    ws.tabs.setCurrentIndex(0)
    pump(app, 0.2)
    view = ws.network_view
    with StallMeter() as meter:
        t0 = time.perf_counter()
        ws.run_one()
        pump(app, until=lambda: not w.busy, timeout=300)
        view.repaint()
        pump(app, 0.05)
        run_s = time.perf_counter() - t0
    assert view.picture is not None and len(view.picture.positions) == N_NODES, "not drawn"
    pic = view.picture
    links = 0 if pic.links is None else len(pic.links)
    note = view.note_label.text() if view.note_label.isVisibleTo(view) else ""

    def redraw() -> float:
        best = []
        for _ in range(3):
            t = time.perf_counter()
            view.set_picture(pic)
            view.set_links_visible(True)
            view.repaint()
            view.grab()
            app.processEvents()
            best.append(time.perf_counter() - t)
        return min(best)

    ours = redraw()
    shown, links_shown = view.nodes_shown, view.links_shown
    budgets = nv.NODE_BUDGET, nv.LINK_BUDGET
    nv.NODE_BUDGET = nv.LINK_BUDGET = 10**9       # the naive drawing: every mark
    try:
        full = redraw()
        full_nodes, full_links = view.nodes_shown, view.links_shown
    finally:
        nv.NODE_BUDGET, nv.LINK_BUDGET = budgets
    dispose(app, w)
    print(f"(c) a {N_NODES:,}-node DV-Hop network (3.2 km square, R = 25 m, 300 beacons, "
          f"{links:,} links) in the beacon workspace")
    print(f"  Run -> network painted: {run_s:.1f} s (on the worker); longest event-loop stall "
          f"{meter.longest_ms():6.0f} ms")
    print(f"  redraw, decimated ({shown:,} nodes, {links_shown:,} links drawn): "
          f"{1000 * ours:6.0f} ms")
    print(f"  redraw, everything ({full_nodes:,} nodes, {full_links:,} links drawn): "
          f"{1000 * full:6.0f} ms   ratio full / decimated {full / ours:.1f} x")
    print(f"  note shown to the user: \"{note}\"")
    return {"links": links, "run_s": run_s, "run_stall_ms": meter.longest_ms(),
            "redraw_ms": 1000 * ours, "nodes_shown": shown, "links_shown": links_shown,
            "full_redraw_ms": 1000 * full, "note": note}


