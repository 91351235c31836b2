"""The plot widgets, driven as a user would, with a screenshot of each.

Screenshots go to ``bench-out/screenshots/widgets/``; each test checks its picture is
not blank. The true 3D board view needs OpenGL, which the offscreen platform of the test
process does not have: that test runs a child process on the Xvfb display pytest-xvfb
started, with Qt's xcb platform and Mesa's software OpenGL.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import QEvent, QPointF, Qt
from PySide6.QtGui import QCursor, QGuiApplication, QImage, QMouseEvent
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication, QWidget

from courtside.widgets.board_3d_view import (
    FALLBACK_NOTE,
    Board3DView,
    board_outline,
    camera_to_display,
)
from courtside.widgets.heatmap import HeatmapView
from courtside.widgets.residual_plot import ResidualScatter
from courtside.widgets.rms_bars import WARNING_COLOURS, ViewRmsBars
from courtside.widgets.style import PALETTE, view_colour
from courtside.widgets.view_labels import short_view_labels
from tests.gui.helpers import run_gl_child

ROOT = Path(__file__).resolve().parents[2]
SHOTS = ROOT / "bench-out" / "screenshots" / "widgets"
NAMES = [f"left{k:02d}.jpg" for k in range(1, 14)]


# ------------------------------------------------------------------ helpers
def settle() -> None:
    """Let pyqtgraph finish laying out (axes and legends resize after the first paint)."""
    QTest.qWait(100)


def distinct_colours(image: QImage) -> int:
    """How many distinct colours a picture has (1 for a blank one)."""
    img = image.convertToFormat(QImage.Format.Format_RGB32)
    w, h = img.width(), img.height()
    rows = np.frombuffer(img.constBits(), np.uint8).reshape(h, img.bytesPerLine())
    pixels = rows[:, : 4 * w].reshape(h, w, 4)[..., :3]
    return len(np.unique(pixels.reshape(-1, 3), axis=0))


def save_screenshot(what: QWidget | QImage, name: str) -> Path:
    """Save a widget (or an already rendered image) as a PNG and check it is not blank."""
    SHOTS.mkdir(parents=True, exist_ok=True)
    settle()
    image = what if isinstance(what, QImage) else what.grab().toImage()
    path = SHOTS / f"{name}.png"
    assert image.save(str(path)), f"could not write {path}"
    assert distinct_colours(image) > 1, f"{path} is blank"
    return path


def show(qtbot, widget: QWidget, size: tuple[int, int]) -> QWidget:
    qtbot.addWidget(widget)
    widget.resize(*size)
    widget.show()
    qtbot.waitExposed(widget)
    QApplication.processEvents()
    return widget


def residuals(seed: int = 1) -> list[np.ndarray]:
    """13 views of 54 corners; view 2 corner 5 excluded, view 2 corner 7 an outlier."""
    rng = np.random.default_rng(seed)
    res = [rng.normal(0.0, 0.1 + 0.015 * k, (54, 2)) for k in range(13)]
    res[2][5] = np.nan
    res[2][7] = (0.9, -0.7)
    return res


def send_mouse(widget: QWidget, kind: QEvent.Type, pos: QPointF,
               buttons: Qt.MouseButton) -> None:
    """A mouse event with the buttons held (QTest.mouseMove cannot hold a button).

    pyqtgraph drops mouse moves closer than 10 ms apart (its ``mouseRateLimit``), so
    each event waits a little first, with the cursor put where the event says.
    """
    QCursor.setPos(widget.mapToGlobal(pos).toPoint())  # or Qt may say the mouse left
    QTest.qWait(20)
    button = Qt.MouseButton.LeftButton if kind != QEvent.Type.MouseMove else Qt.MouseButton.NoButton
    event = QMouseEvent(kind, pos, widget.mapToGlobal(pos), button, buttons,
                        Qt.KeyboardModifier.NoModifier)
    QApplication.sendEvent(widget, event)
    QApplication.processEvents()


def posed_boards(n: int = 6, seed: int = 3) -> list[np.ndarray]:
    """9 x 6 corners, 30 mm squares, posed 0.45-0.75 m in front of the camera."""
    rng = np.random.default_rng(seed)
    cols, rows, square = 9, 6, 0.03
    grid = np.array([[c, r, 0.0] for r in range(rows) for c in range(cols)]) * square
    grid -= grid.mean(axis=0)
    boards = []
    for _ in range(n):
        ax, ay, az = rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6), rng.uniform(-0.3, 0.3)
        rx = np.array([[1, 0, 0], [0, np.cos(ax), -np.sin(ax)], [0, np.sin(ax), np.cos(ax)]])
        ry = np.array([[np.cos(ay), 0, np.sin(ay)], [0, 1, 0], [-np.sin(ay), 0, np.cos(ay)]])
        rz = np.array([[np.cos(az), -np.sin(az), 0], [np.sin(az), np.cos(az), 0], [0, 0, 1]])
        t = np.array([rng.uniform(-0.15, 0.15), rng.uniform(-0.1, 0.1), rng.uniform(0.45, 0.75)])
        boards.append(grid @ (rz @ ry @ rx).T + t)
    return boards


# -------------------------------------------------------------------- palette
def test_the_app_and_the_report_share_one_palette():
    from matplotlib import colormaps
    from matplotlib.colors import to_hex

    from courtside.core.report import figures

    assert PALETTE.views == figures.VIEW_COLOURS                   # one file, two readers
    assert dict(PALETTE.methods) == figures.METHOD_COLOURS
    assert dict(PALETTE.methods_flagged) == figures.FLAGGED_COLOURS
    assert (PALETTE.limit, PALETTE.difference_map) == (figures.LIMIT_COLOUR,
                                                        figures.DIFFERENCE_MAP)
    # the views keep matplotlib's tab20, as the report's figures always had them
    assert list(PALETTE.views) == [to_hex(colormaps["tab20"](i)) for i in range(20)]
    assert view_colour(21).name() == PALETTE.views[1]
    assert WARNING_COLOURS["refined"] == PALETTE.methods_flagged["refined"]


# ------------------------------------------------------------ residual scatter
def test_short_labels_drop_what_all_names_share():
    assert short_view_labels(["left09.jpg", "left10.jpg"]) == (["09", "10"], "left*.jpg")
    assert short_view_labels(["a.png", "b.png"]) == (["a", "b"], "*.png")
    assert short_view_labels(["same", "same"]) == (["same", "same"], "")


def test_scatter_shows_every_corner_that_was_used(qtbot):
    res = residuals()
    w = show(qtbot, ResidualScatter(), (820, 560))
    w.set_data(res, NAMES, "Left camera, default: reprojection error")
    finite = sum(int(np.all(np.isfinite(r), axis=1).sum()) for r in res)
    assert w.point_count() == finite == 13 * 54 - 1
    assert w.view_names() == NAMES
    assert w.data_extent() == pytest.approx(np.nanmax(np.abs(np.vstack(res))))
    save_screenshot(w, "residual_scatter")


def test_clicking_a_point_names_its_view_and_corner(qtbot):
    w = show(qtbot, ResidualScatter(), (820, 560))
    w.set_data(residuals(), NAMES, "Left camera")
    settle()
    pos = w.map_to_widget(0.9, -0.7).toPoint()  # view 2, corner 7 (corner 5 is NaN)
    with qtbot.waitSignal(w.pointClicked, timeout=2000) as blocker:
        qtbot.mouseMove(w.graphics.viewport(), pos)
        qtbot.mouseClick(w.graphics.viewport(), Qt.MouseButton.LeftButton, pos=pos)
    assert blocker.args == [2, 7]


def test_hovering_a_point_shows_view_corner_and_residual(qtbot):
    w = show(qtbot, ResidualScatter(), (820, 560))
    w.set_data(residuals(), NAMES, "Left camera")
    settle()
    pos = w.map_to_widget(0.9, -0.7)
    send_mouse(w.graphics.viewport(), QEvent.Type.MouseMove, pos + QPointF(30, 30),
               Qt.MouseButton.NoButton)
    send_mouse(w.graphics.viewport(), QEvent.Type.MouseMove, pos, Qt.MouseButton.NoButton)
    tip = w.plot_item.getViewBox().toolTip()
    assert "left03.jpg" in tip and "corner 7" in tip and "+0.900" in tip and "-0.700" in tip


def test_two_scatters_share_their_limits(qtbot):
    a = show(qtbot, ResidualScatter(), (500, 500))
    b = show(qtbot, ResidualScatter(), (500, 500))
    a.set_data(residuals(1), NAMES, "default")
    b.set_data([0.3 * r for r in residuals(2)], NAMES, "refined")
    r = 1.08 * max(a.data_extent(), b.data_extent())
    a.set_limits(r)
    b.set_limits(r)
    QApplication.processEvents()
    for w in (a, b):
        (x0, x1), (y0, y1) = w.plot_item.getViewBox().viewRange()
        assert min(x1 - x0, y1 - y0) == pytest.approx(2 * r, rel=1e-3)
    np.testing.assert_allclose(a.plot_item.getViewBox().viewRange(),
                               b.plot_item.getViewBox().viewRange(), rtol=1e-6)


# ------------------------------------------------------------------ RMS bars
def rms_series() -> dict[str, list[float | None]]:
    default = [0.30, 0.34, 0.26, 0.34, 0.62, 0.29, 0.33, 0.29, 0.30, 0.48, 0.32, 0.30, 0.28]
    refined: list[float | None] = [round(0.6 * v, 3) for v in default]
    refined[4] = None  # the refined method rejected view 4
    return {"default": default, "refined": refined}


def test_threshold_picks_the_views_above_it(qtbot):
    w = show(qtbot, ViewRmsBars(threshold=1.0), (820, 420))
    w.set_data(NAMES, rms_series())
    assert w.views_above() == []
    with qtbot.waitSignal(w.thresholdChanged, timeout=1000) as blocker:
        w.set_threshold(0.45)
    assert blocker.args == [pytest.approx(0.45)]
    assert w.views_above() == [4, 9]
    assert w.views_above(method="refined") == []  # view 4 was not used: never above
    assert w.views_above(0.2, method="refined") == [1, 3, 9]
    brushes = w._bars["default"].opts["brushes"]
    warn = [k for k, b in enumerate(brushes) if b.color().name() == WARNING_COLOURS["default"]]
    assert warn == [4, 9]
    save_screenshot(w, "view_rms_bars")


def test_dragging_the_threshold_line_moves_the_threshold(qtbot):
    w = show(qtbot, ViewRmsBars(threshold=0.45), (820, 420))
    w.set_data(NAMES, rms_series())
    settle()
    vb = w.plot_item.getViewBox()
    x_mid = 6.5  # between bars, on the line
    start = QPointF(w.graphics.mapFromScene(vb.mapViewToScene(QPointF(x_mid, 0.45))))
    end = QPointF(w.graphics.mapFromScene(vb.mapViewToScene(QPointF(x_mid, 0.31))))
    port = w.graphics.viewport()
    received: list[float] = []
    w.thresholdChanged.connect(received.append)
    send_mouse(port, QEvent.Type.MouseMove, start, Qt.MouseButton.NoButton)
    send_mouse(port, QEvent.Type.MouseButtonPress, start, Qt.MouseButton.LeftButton)
    for f in np.linspace(0.0, 1.0, 6)[1:]:
        send_mouse(port, QEvent.Type.MouseMove, start + f * (end - start),
                   Qt.MouseButton.LeftButton)
    send_mouse(port, QEvent.Type.MouseButtonRelease, end, Qt.MouseButton.NoButton)
    assert received, "dragging the line emitted no thresholdChanged"
    assert w.threshold() == pytest.approx(0.31, abs=0.01)
    assert w.views_above() == [1, 3, 4, 6, 9, 10]


def test_clicking_a_bar_names_its_view(qtbot):
    w = show(qtbot, ViewRmsBars(threshold=0.45), (820, 420))
    w.set_data(NAMES, rms_series())
    settle()
    pos = w.bar_centre(9, "refined").toPoint()
    with qtbot.waitSignal(w.viewClicked, timeout=2000) as blocker:
        qtbot.mouseClick(w.graphics.viewport(), Qt.MouseButton.LeftButton, pos=pos)
    assert blocker.args == [9]


# -------------------------------------------------------------------- heatmap
def split_halves_map() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    u, v = np.linspace(0, 639, 17), np.linspace(0, 479, 13)
    uu, vv = np.meshgrid(u, v)
    return u, v, 0.05 + 0.6 * (((uu - 320) / 320) ** 2 + ((vv - 240) / 240) ** 2)


def test_heatmap_shows_the_values_on_the_image_grid(qtbot):
    u, v, diff = split_halves_map()
    w = show(qtbot, HeatmapView(), (760, 600))
    verdict = ("Enough views: the halves agree within 0.25 px over the centre of the image, "
               "not in the corners, where few views reach")
    w.set_data(u, v, diff, verdict, label="projection difference between the halves",
               contour=0.25, image_size=(640, 480))
    assert w.levels() == pytest.approx((0.0, float(diff.max())))
    np.testing.assert_array_equal(w.image_item.image, diff)
    rect = w.image_item.mapRectToParent(w.image_item.boundingRect())
    du, dv = 639 / 16, 479 / 12  # each grid node in the middle of its cell
    assert (rect.left(), rect.top()) == pytest.approx((-du / 2, -dv / 2))
    assert (rect.right(), rect.bottom()) == pytest.approx((639 + du / 2, 479 + dv / 2))
    assert w.title_label.text() == verdict
    assert w.plot_item.getViewBox().yInverted()  # v runs down, as in the image
    save_screenshot(w, "heatmap_split_halves")
    w.set_data(u, v, diff, "capped", vmax=0.5)
    assert w.levels() == pytest.approx((0.0, 0.5))


def test_heatmap_doubles_as_a_coverage_map(qtbot):
    w = show(qtbot, HeatmapView(), (760, 560))
    _, _, diff = split_halves_map()
    w.set_data(np.arange(17.0), np.arange(13.0), diff, "values")
    values_map = w.colour_bar.colorMap()
    counts = np.zeros((48, 64))
    counts[10:40, 5:50] = 3
    counts[20:30, 20:40] = 7
    cells = np.arange(64) * 10.0 + 5.0, np.arange(48) * 10.0 + 5.0
    w.set_mask(counts, "How many views cover each part of the image", u=cells[0], v=cells[1])
    assert w.mode() == "mask" and w.levels() == pytest.approx((0.0, 7.0))
    assert w.colour_bar.colorMap() is not values_map
    save_screenshot(w, "heatmap_coverage_counts")
    w.set_mask(counts > 0, "Covered by at least one view", u=cells[0], v=cells[1])
    assert w.levels() == pytest.approx((0.0, 1.0))
    save_screenshot(w, "heatmap_coverage_mask")


# ------------------------------------------------------------------- 3D boards
def test_board_outline_is_the_grid_corners():
    board = posed_boards(1)[0]
    assert board_outline(board, (9, 6)).tolist() == [0, 8, 53, 45]
    assert sorted(board_outline(board).tolist()) == [0, 8, 45, 53]  # hull, same corners
    p = camera_to_display(np.array([[1.0, 2.0, 3.0]]))
    assert p.tolist() == [[1.0, 3.0, -2.0]]  # forward is display y, down is display -z


def test_board_view_falls_back_to_2d_offscreen(qtbot):
    if QGuiApplication.platformName() != "offscreen":
        pytest.skip(f"the fallback is automatic on the offscreen platform; this run uses "
                    f"{QGuiApplication.platformName()!r}")
    w = show(qtbot, Board3DView(), (900, 560))
    w.set_data(posed_boards(), NAMES[:6], frustum_size=0.12, board_shape=(9, 6),
               image_size=(640, 480))
    assert not w.is_3d and w.gl_view is None
    assert w.note_label.isVisible() and w.note_label.text() == FALLBACK_NOTE
    assert "3D view unavailable (no OpenGL)" in FALLBACK_NOTE
    (x0, x1), (z0, z1) = w.top_plot.getViewBox().viewRange()
    assert x0 < -0.1 and x1 > 0.2 and z0 < 0.0 and z1 > 0.7  # camera and boards in view
    settle()
    save_screenshot(w.render_image(), "board_3d_view_fallback")


def test_board_view_fallback_can_be_asked_for(qtbot):
    w = show(qtbot, Board3DView(prefer_3d=False), (600, 400))
    w.set_data(posed_boards(2), ["a", "b"])
    assert not w.is_3d and w.note_label.isVisible()


GL_CHILD = textwrap.dedent("""
    import json, sys
    import numpy as np
    from PySide6.QtGui import QGuiApplication, QImage
    from PySide6.QtWidgets import QApplication

    app = QApplication(sys.argv)
    from courtside.widgets.board_3d_view import Board3DView

    data = np.load(sys.argv[1])
    boards = [data[k] for k in sorted(data.files)]
    w = Board3DView()
    w.resize(900, 560)
    w.set_data(boards, [f"left{k:02d}.jpg" for k in range(1, len(boards) + 1)],
               frustum_size=0.12, board_shape=(9, 6), image_size=(640, 480))
    w.show()
    for _ in range(20):
        app.processEvents()
    scene = w.gl_view.grabFramebuffer() if w.is_3d else QImage()
    ok = (not scene.isNull()) and scene.save(sys.argv[2]) and w.render_image().save(sys.argv[3])
    print(json.dumps({"platform": QGuiApplication.platformName(), "is_3d": w.is_3d,
                      "saved": bool(ok)}))
""")


def test_board_view_renders_in_3d_under_xvfb(xvfb, tmp_path):
    boards = tmp_path / "boards.npz"
    np.savez(boards, **{f"b{k}": b for k, b in enumerate(posed_boards())})
    SHOTS.mkdir(parents=True, exist_ok=True)
    scene_png, widget_png = tmp_path / "scene.png", SHOTS / "board_3d_view_gl.png"
    run_gl_child(xvfb, GL_CHILD, boards, scene_png, widget_png)
    scene = QImage(str(scene_png))
    assert not scene.isNull() and scene.width() > 100
    # White background, dark frustum, coloured boards and a grid: many colours, not blank.
    assert distinct_colours(scene) > 50
    assert distinct_colours(QImage(str(widget_png))) > 50

