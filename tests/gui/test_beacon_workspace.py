"""The Beacon network workspace, driven as an analyst would: run a network, inspect a node,
sweep, cancel, export. Every number shown must be core's.

Screenshots go to ``bench-out/screenshots/beacons/`` and are checked not to be blank. The
3D view needs OpenGL: that test runs a child process on pytest-xvfb's display (as the
board view's test does); the offscreen fallback is tested in this process.
"""

from __future__ import annotations

import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import QSettings, Qt, QTimer
from PySide6.QtGui import QImage
from PySide6.QtTest import QTest

from courtside.app.beacons.parameter_panel import PRESETS
from courtside.app.beacons.workspace import BeaconWorkspace
from courtside.app.main_window import MainWindow
from courtside.core.beacons import RunSpec, run
from courtside.core.beacons.experiments import sweep
from courtside.widgets.network_view import FALLBACK_NOTE, LINK_BUDGET, NetworkPicture, NetworkView
from tests.gui.helpers import run_gl_child

ROOT = Path(__file__).resolve().parents[2]
SHOTS = ROOT / "bench-out" / "screenshots" / "beacons"


def distinct_colours(image: QImage) -> int:
    img = image.convertToFormat(QImage.Format.Format_RGB32)
    w, h = img.width(), img.height()
    rows = np.frombuffer(img.constBits(), np.uint8).reshape(h, img.bytesPerLine())
    return len(np.unique(rows[:, : 4 * w].reshape(-1, 4)[:, :3], axis=0))


def shoot(what, name: str) -> Path:
    SHOTS.mkdir(parents=True, exist_ok=True)
    QTest.qWait(100)
    image = what if isinstance(what, QImage) else what.grab().toImage()
    path = SHOTS / f"{name}.png"
    assert image.save(str(path))
    assert distinct_colours(image) > 20, f"{path} is blank"
    return path


@pytest.fixture
def window(qtbot, tmp_path):
    w = MainWindow(QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat))
    w.errors = []
    w.show_error = lambda title, msg: w.errors.append((title, msg))
    w.beacons = BeaconWorkspace(w)
    w.add_workspace("Beacons", w.beacons)
    qtbot.addWidget(w)
    w.resize(1500, 950)
    w.show()
    qtbot.waitExposed(w)
    return w


def set_fields(p, **kw) -> None:
    if "dim" in kw:
        p.dim.setCurrentIndex(0 if kw.pop("dim") == 2 else 1)
    if "algorithms" in kw:
        p.set_algorithms(kw.pop("algorithms"))
    for name, v in kw.items():
        w = getattr(p, name)
        if hasattr(w, "setValue"):
            w.setValue(v)
        elif hasattr(w, "setCurrentText"):
            w.setCurrentText(str(v))
        else:
            w.setText(str(v))


def wait_idle(qtbot, w, timeout=60_000):
    qtbot.waitUntil(lambda: not w.busy, timeout=timeout)


# ------------------------------------------------------------------ run one
def test_run_shows_cores_numbers_and_the_inspector_names_them(qtbot, window):
    ws = window.beacons
    set_fields(ws.panel, algorithms=["dv-hop", "mb-dv-hop", "tmb-dv-hop"], nodes=150,
               beacons=15, radius=20, seed=2)
    qtbot.mouseClick(ws.run_button, Qt.MouseButton.LeftButton)
    b = ws.model.bundle
    assert b is not None and set(b.runs) == {"dv-hop", "mb-dv-hop", "tmb-dv-hop"}
    want = run(RunSpec("tmb-dv-hop", 150, 15, 20, seed=2))
    np.testing.assert_array_equal(b.runs["tmb-dv-hop"].estimates, want.estimates)
    assert f"{want.mean_error_r:.3f} R" in ws.status.text()
    ws.shown_algorithm.setCurrentIndex(2)
    node = int(np.flatnonzero(want.unknown & np.isfinite(want.estimates[:, 0]))[0])
    text = ws.inspect(node)
    err = np.linalg.norm(want.estimates[node] - want.positions[node]) / 20
    assert f"error {err:.3f} R" in text and "hops" in text
    assert len(ws.network_view.picture.paths) == 3
    shoot(ws.network_view, "network_2d_tmb")
    ws.tabs.setCurrentIndex(3)
    shoot(ws.cdf_plot, "cdf_per_node_error")
    shoot(window, "workspace_after_run")


def test_links_toggle_off_and_ten_thousand_nodes_redraw_fast(qtbot):
    view = NetworkView()
    qtbot.addWidget(view)
    view.resize(900, 700)
    view.show()
    rng = np.random.default_rng(0)
    pos = rng.uniform(0, 1000, (10_000, 2))
    links = rng.integers(0, 10_000, (60_000, 2))
    err = rng.uniform(0, 1, 10_000)
    pic = NetworkPicture(pos, np.arange(10_000) % 100 == 0, pos + rng.normal(0, 5, pos.shape),
                         err, links)
    t = time.perf_counter()
    view.set_picture(pic)
    view.grab()
    assert time.perf_counter() - t < 3.0
    assert view.links_shown == LINK_BUDGET and "decimated" in view.note_label.text()
    view.set_links_visible(False)
    assert view.links_shown == 0


def test_3d_network_falls_back_to_its_projection_offscreen(qtbot, window):
    ws = window.beacons
    set_fields(ws.panel, dim=3, algorithms=["3d-dv-hop", "hierarchy"], side=50, nodes=150,
               beacons=20, radius=15)
    ws.run_one()
    assert set(ws.model.bundle.runs) == {"3d-dv-hop", "hierarchy"}
    ws.shown_algorithm.setCurrentIndex(1)
    assert not ws.network_view.is_3d and FALLBACK_NOTE in ws.network_view.note_label.text()
    shoot(ws.network_view.render_image(), "network_3d_fallback")


GL_CHILD = textwrap.dedent("""
    import json, sys
    from PySide6.QtGui import QGuiApplication
    from PySide6.QtWidgets import QApplication
    app = QApplication(sys.argv)
    from courtside.core.beacons import RunSpec
    from courtside.app.beacons.view_model import run_networks
    from courtside.app.beacons.workspace import describe
    from courtside.widgets.network_view import NetworkView, NetworkPicture
    spec = RunSpec("hierarchy", 200, 20, 15, dim=3, side=50, seed=3)
    b = run_networks([spec])
    r = b.runs["hierarchy"]
    v = NetworkView()
    v.resize(1000, 760)
    v.set_picture(NetworkPicture(r.positions, r.is_beacon, r.estimates,
                                 b.node_errors("hierarchy"), b.links, r.virtual_beacons,
                                 b.paths["hierarchy"], "Hierarchy: " + describe(spec)))
    v.set_links_visible(False)
    v.show()
    for _ in range(30):
        app.processEvents()
    ok = v.render_image().save(sys.argv[1])
    print(json.dumps({"platform": QGuiApplication.platformName(), "is_3d": v.is_3d,
                      "saved": bool(ok)}))
""")


def test_3d_network_renders_with_opengl_under_xvfb(xvfb, tmp_path):
    SHOTS.mkdir(parents=True, exist_ok=True)
    out = SHOTS / "network_3d_gl.png"
    run_gl_child(xvfb, GL_CHILD, out)
    assert distinct_colours(QImage(str(out))) > 50


# ------------------------------------------------------------------ sweeps
def test_plotted_means_are_cores_sweep_results(qtbot, window, tmp_path):
    ws = window.beacons
    set_fields(ws.panel, algorithms=["dv-hop", "tmb-dv-hop"], nodes=60, beacons=10,
               radius=30, seed=5, vary="radius", values="25, 30, 40", trials=4,
               executor="serial")
    ws.start_sweep()
    wait_idle(qtbot, window)
    want = sweep(RunSpec("dv-hop", 60, 10, 30, seed=5), algorithms=["dv-hop", "tmb-dv-hop"],
                 vary="radius", values=[25, 30, 40], trials=4, executor="serial")
    for a in ("dv-hop", "tmb-dv-hop"):
        rows = [r for r in want.rows if r.algorithm == a]
        np.testing.assert_allclose(ws.error_plot.plotted_means(a), [r.error[0] for r in rows])
        np.testing.assert_allclose(ws.coverage_plot.plotted_means(a),
                                   [r.coverage[0] for r in rows])
        assert ws.error_plot.trial_count(a) == 12
    assert ws.error_plot.partial is None and "sweep done" in ws.status.text()
    shoot(ws.error_plot, "sweep_average_error")
    shoot(ws.coverage_plot, "sweep_coverage")
    for kind in ("png", "svg", "csv"):
        out = getattr(ws.error_plot, f"export_{kind}")(tmp_path / f"err.{kind}")
        assert out.stat().st_size > 100
    assert "summary,DV-Hop,25," in (tmp_path / "err.csv").read_text()
    assert not list(tmp_path.glob(".*tmp*"))


def test_a_thousand_trial_sweep_does_not_stall_the_event_loop(qtbot, window):
    ws = window.beacons
    set_fields(ws.panel, algorithms=["dv-hop"], nodes=16, beacons=5, radius=45,
               vary="beacons", values="4, 5", trials=500, executor="serial")
    ticks: list[float] = []
    timer = QTimer()
    timer.setInterval(10)
    timer.timeout.connect(lambda: ticks.append(time.perf_counter()))
    timer.start()
    t0 = time.perf_counter()
    ws.start_sweep()
    wait_idle(qtbot, window, timeout=50_000)
    took = time.perf_counter() - t0
    timer.stop()
    assert len(ws.model.outcomes) == 1000
    # The sweep runs on the worker: the loop keeps ticking through it. Run on the GUI thread,
    # it would stall the loop for the whole sweep. (The stall itself, against its 100 ms
    # target, is measured by bench/beacon_panel_latency.py, not here: a shared machine's
    # scheduler can add a few hundred ms at any time.)
    gaps = np.diff(ticks)
    assert len(gaps) > 20 and gaps.max() < 0.2 * took, \
        f"longest stall {gaps.max():.3f} s of a {took:.1f} s sweep"


def test_a_cancelled_sweep_keeps_its_trials_marked_partial(qtbot, window):
    ws = window.beacons
    set_fields(ws.panel, algorithms=["dv-hop", "centroid"], nodes=40, beacons=8, radius=35,
               vary="radius", values="30, 35, 45", trials=300, executor="serial")
    ws.start_sweep()
    qtbot.waitUntil(lambda: len(ws.model.outcomes) >= 30, timeout=30_000)
    window.cancel_work()
    wait_idle(qtbot, window)
    n = len(ws.model.outcomes)
    assert 30 <= n < 1800
    assert ws.error_plot.partial and "cancelled" in ws.error_plot.partial
    assert "PARTIAL" in ws.status.text()
    assert sum(ws.error_plot.trial_count(a) for a in ("dv-hop", "centroid")) == n
    shoot(ws.error_plot, "sweep_partial_cancelled")


# ------------------------------------------------------------------ bad input
def test_a_disconnected_network_reports_its_unreachable_nodes(qtbot, window):
    ws = window.beacons
    set_fields(ws.panel, algorithms=["dv-hop"], nodes=80, beacons=10, radius=9, seed=1)
    ws.run_one()
    b = ws.model.bundle
    assert b.unreachable_ids("dv-hop").size > 0
    assert "unreachable (disconnected network)" in ws.status.text()
    node = int(b.unreachable_ids("dv-hop")[0])
    assert "unreachable" in ws.inspect(node)
    shoot(ws.network_view, "network_disconnected")


def test_too_few_beacons_gets_a_message_not_a_crash(qtbot, window):
    ws = window.beacons
    before = ws.model.bundle          # the default network, run when first shown
    set_fields(ws.panel, algorithms=["dv-hop"], nodes=50, beacons=2)
    ws.run_one()
    assert window.errors and "needs at least 3 static beacons" in window.errors[-1][1]
    assert ws.model.bundle is before  # a refused run keeps the previous result
    ws.panel.set_algorithms([])
    ws.start_sweep()
    assert "choose at least one algorithm" in window.errors[-1][1]


def test_fields_refuse_impossible_values(qtbot, window):
    p = window.beacons.panel
    p.nodes.setValue(30)
    p.beacons.setValue(500)
    assert p.beacons.value() == 30          # never more beacons than nodes
    p.radius.setValue(-5)
    assert p.radius.value() > 0
    p.values.setText("")
    QTest.keyClicks(p.values, "20, abc")
    assert p.values.text() == "20, "        # letters are refused in the field
    p.dim.setCurrentIndex(0)
    p.set_algorithms(["hierarchy"])
    item = next(p.algorithm_list.item(i) for i in range(p.algorithm_list.count())
                if p.algorithm_list.item(i).data(256) == "hierarchy")
    assert not item.flags() & Qt.ItemFlag.ItemIsEnabled  # 3D-only in 2D: greyed out


def test_presets_set_the_papers_comparisons(qtbot, window):
    p = window.beacons.panel
    p.apply_preset(next(k for k in PRESETS if k.startswith("Fig. 8")))
    assert p.dimension == 3 and p.algorithms() == ["3d-dv-hop", "hierarchy"]
    p.apply_preset(next(k for k in PRESETS if k.startswith("Literature")))
    r = p.sweep_request()
    assert r.values == (20.0, 25.0, 30.0) and r.base.linearization == "last"
    assert (r.base.nodes, r.base.beacons, r.base.side) == (100, 20, 100.0)
    shoot(window.beacons.panel, "parameter_panel")
