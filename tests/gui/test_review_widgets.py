"""The stereo review widgets, driven as an official would, with a screenshot of each.

Screenshots go to ``bench-out/screenshots/widgets/``; each test checks its picture is not
blank and that the colours that carry the meaning (the call badge, the footprint, the
warning) are there. The true 3D court view needs OpenGL, which the offscreen platform of
the test process does not have: that test runs a child process on the Xvfb display
pytest-xvfb started, with Qt's xcb platform and Mesa's software OpenGL, as the board view's
test does.
"""

from __future__ import annotations

import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import QPoint, Qt
from PySide6.QtGui import QColor, QGuiApplication, QImage
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication, QWidget

from courtside.core.court.model import KEYPOINTS, court_lines
from courtside.widgets.bounce_closeup import TOO_CLOSE_TEXT, BounceCloseupView
from courtside.widgets.closeup_ground import EDGE_COLOUR
from courtside.widgets.court_3d_view import FALLBACK_NOTE, PRESETS, Court3DView
from courtside.widgets.health_strip import LEGEND, HealthStrip
from courtside.widgets.style import PALETTE
from tests.gui.helpers import run_gl_child

ROOT = Path(__file__).resolve().parents[2]
SHOTS = ROOT / "bench-out" / "screenshots" / "widgets"
FPS = 340.0
BALL_RADIUS_M = 0.033


# ------------------------------------------------------------------ helpers
def settle() -> None:
    """Let pyqtgraph finish laying out (axes and legends resize after the first paint)."""
    QTest.qWait(100)


def rgb_array(image: QImage) -> np.ndarray:
    img = image.convertToFormat(QImage.Format.Format_RGB888)
    rows = np.frombuffer(img.constBits(), np.uint8).reshape(img.height(), img.bytesPerLine())
    return rows[:, : 3 * img.width()].reshape(img.height(), img.width(), 3).copy()


def count_near(pixels: np.ndarray, colour: str | tuple[int, int, int], tol: int = 12) -> int:
    """How many pixels are within ``tol`` (per channel) of ``colour``."""
    c = QColor(colour) if isinstance(colour, str) else QColor(*colour)
    target = np.array([c.red(), c.green(), c.blue()])
    return int(np.all(np.abs(pixels.astype(int) - target) <= tol, axis=-1).sum())


def save_screenshot(what: QWidget | QImage, name: str) -> np.ndarray:
    """Save a widget (or a rendered image) as a PNG, check it is not blank, return pixels."""
    SHOTS.mkdir(parents=True, exist_ok=True)
    settle()
    image = what if isinstance(what, QImage) else what.grab().toImage()
    path = SHOTS / f"{name}.png"
    assert image.save(str(path)), f"could not write {path}"
    pixels = rgb_array(image)
    assert pixels.std() > 10.0, f"{path} is blank"
    return pixels


def show(qtbot, widget: QWidget, size: tuple[int, int]) -> QWidget:
    qtbot.addWidget(widget)
    widget.resize(*size)
    widget.show()
    qtbot.waitExposed(widget)
    QApplication.processEvents()
    return widget


# ---------------------------------------------------------------- the scene
def court_outlines() -> list[np.ndarray]:
    return [np.column_stack([line.polygon(), np.zeros(4)]) for line in court_lines()]


def net_polyline() -> np.ndarray:
    names = ("net_post_right_base", "net_post_right_top", "net_centre_top",
             "net_post_left_top", "net_post_left_base")
    return np.array([KEYPOINTS[n] for n in names], dtype=float)


def rally() -> dict:
    """A cross-court rally shot at 340 fps: a drive from the near baseline, a bounce deep in
    the far court, the rise after it; a few frames lost, and a stretch without speeds."""
    dt, g, k_drag = 1.0 / FPS, np.array([0.0, 0.0, -9.81]), 0.012
    p, v = np.array([-11.6, -2.8, 0.95]), np.array([31.0, 4.1, 3.2])
    path, speeds, bounces = [], [], []
    for _ in range(int(1.3 * FPS)):
        path.append(p.copy())
        speeds.append(float(np.linalg.norm(v)))
        v = v + (g - k_drag * np.linalg.norm(v) * v) * dt
        p = p + v * dt
        if p[2] < BALL_RADIUS_M and v[2] < 0:
            bounces.append([p[0], p[1], 0.0])
            p[2], v[2], v[:2] = BALL_RADIUS_M, -0.72 * v[2], 0.78 * v[:2]
    path, speeds = np.array(path), np.array(speeds)
    path[150:158] = np.nan                       # one camera lost the ball
    speeds[300:320] = np.nan
    # the disputed one: a second bounce mark, just beyond the far baseline, called OUT
    bounces.append([11.885 + BALL_RADIUS_M + 0.004, 1.9, 0.0])
    return dict(path=path, speeds=speeds, bounces=np.array(bounces),
                bounce_in=np.array([True] * (len(bounces) - 1) + [False]))


def cameras() -> list[tuple[np.ndarray, np.ndarray]]:
    """Two cameras high behind the near baseline, one each side, looking at the court."""
    out = []
    for centre in (np.array([-19.0, -7.5, 6.5]), np.array([-19.0, 7.5, 6.5])):
        fwd = np.array([2.0, 0.0, 0.0]) - centre
        fwd /= np.linalg.norm(fwd)
        right = np.cross(fwd, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        down = np.cross(fwd, right)
        out.append((centre, np.vstack([right, down, fwd])))
    return out


def scene() -> dict:
    return dict(lines=court_outlines(), net=net_polyline(), cameras=cameras(), **rally())


# -------------------------------------------------------------- court view
def test_court_view_falls_back_to_top_and_side_views_offscreen(qtbot):
    if QGuiApplication.platformName() != "offscreen":
        pytest.skip(f"the fallback is automatic on the offscreen platform; this run uses "
                    f"{QGuiApplication.platformName()!r}")
    w = show(qtbot, Court3DView(), (900, 640))
    s = scene()
    w.set_scene(**s)
    w.set_current(s["path"][90])
    assert not w.is_3d and w.gl_view is None
    assert w.note_label.isVisible() and w.note_label.text() == FALLBACK_NOTE
    assert FALLBACK_NOTE == "3D view unavailable (no OpenGL): showing top and side views"
    (x0, x1), (y0, y1) = w.top_plot.getViewBox().viewRange()
    assert x0 < -11.885 and x1 > 11.885 and y0 < -5.485 and y1 > 5.485   # the whole court
    pixels = save_screenshot(w.render_image(), "court3d_fallback")
    assert count_near(pixels, PALETTE.calls["IN"], tol=20) > 30    # the IN bounce mark
    assert count_near(pixels, PALETTE.calls["OUT"], tol=20) > 30   # the OUT bounce mark
    assert count_near(pixels, "#d7f23c", tol=20) > 30      # the ball now


def test_line_preset_zooms_both_views_on_the_bounce(qtbot):
    w = show(qtbot, Court3DView(prefer_3d=False), (900, 640))
    s = scene()
    w.set_scene(**s)
    assert PRESETS == ("broadcast", "top", "side", "line")
    target = s["bounces"][-1]
    w.set_preset("line", target)
    assert w.preset == "line"
    for plot, v in ((w.top_plot, 1), (w.side_plot, 2)):
        (x0, x1), (v0, v1) = plot.getViewBox().viewRange()
        assert x0 < target[0] < x1 and v0 < target[v] < v1
        assert x1 - x0 < 5.0                             # metres, not the whole court
    w.set_preset("top")
    (x0, x1), _ = w.top_plot.getViewBox().viewRange()
    assert x1 - x0 > 23.77
    with pytest.raises(ValueError, match="broadcast"):
        w.set_preset("bird")


def test_current_ball_follows_the_frame_and_hides(qtbot):
    w = show(qtbot, Court3DView(prefer_3d=False), (700, 500))
    s = scene()
    w.set_scene(**s)
    w.set_current(s["path"][40])
    ball, h, v = w._current_items[0]
    xs, ys = ball.getData()
    assert (xs[0], ys[0]) == pytest.approx((s["path"][40][h], s["path"][40][v]))
    w.set_current(s["path"][152])                       # a lost frame: NaN hides the ball
    assert len(ball.getData()[0]) == 0


def test_court_view_rejects_speeds_that_do_not_match_the_path(qtbot):
    w = show(qtbot, Court3DView(prefer_3d=False), (400, 300))
    s = scene()
    with pytest.raises(ValueError, match="one speed per position"):
        w.set_scene(lines=s["lines"], path=s["path"], speeds=s["speeds"][:-5])


GL_CHILD = textwrap.dedent("""
    import json, sys
    import numpy as np
    from PySide6.QtGui import QGuiApplication, QImage
    from PySide6.QtWidgets import QApplication

    app = QApplication(sys.argv)
    from courtside.widgets.court_3d_view import Court3DView

    d = np.load(sys.argv[1])
    lines = [d[k] for k in sorted(f for f in d.files if f.startswith("line"))]
    cams = [(d["cam_c"][k], d["cam_R"][k]) for k in range(len(d["cam_c"]))]
    w = Court3DView()
    w.resize(900, 620)
    w.show()
    for _ in range(5):
        app.processEvents()
    w.set_scene(lines=lines, net=d["net"], path=d["path"], speeds=d["speeds"],
                bounces=d["bounces"], bounce_in=d["bounce_in"], cameras=cams)
    w.set_current(d["path"][90])
    w.set_preset("broadcast")
    for _ in range(20):
        app.processEvents()
    scene = w.gl_view.grabFramebuffer() if w.is_3d else QImage()
    ok = (not scene.isNull()) and scene.save(sys.argv[2]) and w.render_image().save(sys.argv[3])
    print(json.dumps({"platform": QGuiApplication.platformName(), "is_3d": w.is_3d,
                      "saved": bool(ok)}))
""")


def test_court_view_renders_in_3d_under_xvfb(xvfb, tmp_path):
    s = scene()
    data = tmp_path / "scene.npz"
    np.savez(data, **{f"line{k:02d}": a for k, a in enumerate(s["lines"])}, net=s["net"],
             path=s["path"], speeds=s["speeds"], bounces=s["bounces"],
             bounce_in=s["bounce_in"], cam_c=np.array([c for c, _ in s["cameras"]]),
             cam_R=np.array([R for _, R in s["cameras"]]))
    SHOTS.mkdir(parents=True, exist_ok=True)
    scene_png, widget_png = tmp_path / "scene.png", SHOTS / "court3d_gl.png"
    run_gl_child(xvfb, GL_CHILD, data, scene_png, widget_png)
    pixels = rgb_array(QImage(str(scene_png)))
    assert pixels.std() > 10.0
    assert count_near(pixels, PALETTE.court_surface, tol=6) > 20000     # the blue court
    assert count_near(pixels, "#ffffff", tol=20) > 2000     # its white lines
    assert count_near(pixels, PALETTE.calls["OUT"], tol=30) > 20       # the OUT mark
    assert rgb_array(QImage(str(widget_png))).std() > 10.0


# ----------------------------------------------------------- bounce close-up
def closeup_args(margin_mm: float, call: str, too_close: bool, sigma_mm: float) -> dict:
    """A bounce at the near baseline whose footprint is ``margin_mm`` inside its outer edge
    (the baseline's outer edge is x = -11.885, its normal into the court +x)."""
    r = BALL_RADIUS_M
    x = -11.885 - r + margin_mm / 1000.0
    return dict(xy=np.array([x, 1.62]), line="near_baseline", call=call, margin_mm=margin_mm,
                sigma_mm=sigma_mm, confidence=0.987 if not too_close else 0.64,
                too_close=too_close, footprint_radius_m=r,
                ellipse_axes_m=np.array([2.45 * sigma_mm, 1.6 * sigma_mm]) / 1000.0,
                ellipse_angle_rad=0.35, line_polygons=[line.polygon() for line in court_lines()],
                window_m=0.30, speed_in_kmh=151.6, speed_out_kmh=112.3,
                edge_point_m=np.array([-11.885, 1.62]), edge_normal=np.array([1.0, 0.0]))


def test_closeup_shows_the_call_footprint_and_margin(qtbot, tmp_path):
    w = show(qtbot, BounceCloseupView(), (600, 450))
    w.set_closeup(**closeup_args(3.2, "IN", too_close=False, sigma_mm=1.1))
    assert w.message is None
    pixels = save_screenshot(w, "bounce_closeup")
    assert count_near(pixels, PALETTE.calls["IN"], tol=10) > 3000  # the IN badge, green
    yellow = (pixels[..., 0] > 190) & (pixels[..., 1] > 180) & (pixels[..., 2] < 80)
    assert yellow.sum() > 1500                                     # the footprint
    assert count_near(pixels, PALETTE.warning, tol=10) == 0        # no warning
    out = tmp_path / "review.png"
    w.render_png(str(out))
    w.render_png(str(out))                                         # replaces it
    assert QImage(str(out)).size() == w.size()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["review.png"]   # no temp left


def test_too_close_to_call_warns_and_still_shows_the_call(qtbot):
    w = show(qtbot, BounceCloseupView(), (600, 450))
    w.set_closeup(**closeup_args(-1.5, "OUT", too_close=True, sigma_mm=1.2))
    pixels = save_screenshot(w, "bounce_closeup_too_close")
    assert count_near(pixels, PALETTE.warning, tol=10) > 5000     # the amber warning
    assert count_near(pixels, PALETTE.calls["OUT"], tol=10) > 3000  # the OUT badge, red
    assert "2σ" in TOO_CLOSE_TEXT


def near_mask(pixels: np.ndarray, colour: str, tol: int) -> np.ndarray:
    target = np.array(QColor(colour).getRgb()[:3])
    return np.all(np.abs(pixels.astype(int) - target) <= tol, axis=-1)


def test_closeup_draws_the_edge_core_gives_and_no_edge_without_one(qtbot):
    w = show(qtbot, BounceCloseupView(), (600, 450))
    args = closeup_args(3.2, "IN", too_close=False, sigma_mm=1.1)
    for normal, side in (([1.0, 0.0], "below"), ([-1.0, 0.0], "above")):
        # +x into the court is up on the screen: out of court is below the edge; with the
        # court given on the other side, out of court is above it
        w.set_closeup(**{**args, "edge_normal": np.array(normal)})
        pixels = rgb_array(w.grab().toImage())
        edge_rows = np.flatnonzero(near_mask(pixels[:, :380], EDGE_COLOUR, 8).sum(axis=1) > 100)
        assert len(edge_rows), "the outer edge is drawn across the view"
        outside_rows = np.flatnonzero(near_mask(pixels, PALETTE.court_surround, 6).any(axis=1))
        assert len(outside_rows) > 10
        if side == "below":
            assert outside_rows.min() >= edge_rows.min() - 2
        else:
            assert outside_rows.max() <= edge_rows.max() + 2
    w.set_closeup(**{**args, "edge_point_m": None, "edge_normal": None})
    pixels = rgb_array(w.grab().toImage())
    assert count_near(pixels, EDGE_COLOUR, tol=8) == 0             # nothing to draw
    assert count_near(pixels, PALETTE.court_surround, tol=6) == 0
    with pytest.raises(ValueError, match="together"):
        w.set_closeup(**{**args, "edge_normal": None})


def test_closeup_clear_shows_a_message(qtbot):
    w = show(qtbot, BounceCloseupView(), (600, 450))
    w.set_closeup(**closeup_args(3.2, "IN", too_close=False, sigma_mm=1.1))
    w.clear("This track has no bounces")
    assert w.message == "This track has no bounces"
    with pytest.raises(ValueError, match="IN"):
        w.set_closeup(**{**closeup_args(3.2, "IN", False, 1.1), "call": "FAULT"})


# -------------------------------------------------------------- health strip
def rally_status(n: int = 100_000) -> np.ndarray:
    """Tracked points between stretches without a ball, with a few short problems."""
    status = np.ones(n, dtype=np.uint8)
    for a in range(2_000, n - 8_000, 9_000):
        status[a:a + 6_000] = 0
    status[20_350:20_356] = 2        # six frames where one camera lost the ball
    status[47_100:47_400] = 3        # a stretch of high reprojection error
    status[70_010] = 4               # one dropped frame
    return status


def test_health_strip_shows_short_gaps_and_emits_clicked_frames(qtbot):
    w = show(qtbot, HealthStrip(), (900, 22))
    status = rally_status()
    t0 = time.perf_counter()
    w.set_status(status, bounce_frames=[5_000, 31_000, 74_900])
    w.repaint()
    assert time.perf_counter() - t0 < 2.0                          # 100k frames, fast
    w.set_current(20_353)
    pixels = save_screenshot(w, "health_strip")
    for code in (0, 1, 2, 3, 4):                                   # even six frames show
        assert count_near(pixels, LEGEND[code][0], tol=6) > 0, LEGEND[code][1]
    x = round(w.frame_x(47_250))
    assert "high reprojection error" in w.tooltip_text(x)
    with qtbot.waitSignal(w.frameClicked, timeout=1000) as blocker:
        qtbot.mouseClick(w, Qt.MouseButton.LeftButton, pos=QPoint(450, 11))
    assert blocker.args == [w.frame_at(450)]
    assert abs(blocker.args[0] - 50_000) <= 111                    # a pixel is ~111 frames


def test_health_strip_drag_scrubs_through_frames(qtbot):
    w = show(qtbot, HealthStrip(), (500, 22))
    w.set_status(np.zeros(1_000, dtype=np.uint8))
    frames: list[int] = []
    w.frameClicked.connect(frames.append)
    qtbot.mousePress(w, Qt.MouseButton.LeftButton, pos=QPoint(100, 10))
    for x in (150, 200, 250):
        qtbot.mouseMove(w, QPoint(x, 10))
    qtbot.mouseRelease(w, Qt.MouseButton.LeftButton, pos=QPoint(250, 10))
    assert frames[0] == 200 and frames[-1] == 500
    assert frames == sorted(frames) and len(frames) >= 2


def test_health_strip_tooltip_names_the_status_and_rejects_bad_codes(qtbot):
    w = show(qtbot, HealthStrip(), (500, 22))
    w.set_status(np.array([0] * 200 + [2] * 50 + [4] * 250, dtype=np.uint8))
    assert w.tooltip_text(w.frame_x(220)) == "frame 220: one camera lost the ball"
    assert w.tooltip_text(w.frame_x(10)) == "frame 10: tracked"
    with pytest.raises(ValueError, match=r"\[7\]"):
        w.set_status(np.array([0, 7, 1], dtype=np.uint8))
