"""The court-registration widgets, driven as a technician would: clicking keypoints with the
loupe, dragging and removing them, the court model and its edge residuals over the image,
the line table and the top view of the cameras. Each takes plain data; what it shows must
be exactly that data."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from PySide6.QtCore import QEvent, QPoint, QPointF, Qt
from PySide6.QtGui import QImage, QMouseEvent
from PySide6.QtWidgets import QApplication, QWidget

from courtside.widgets.court_overlay import (
    AFTER_COLOUR,
    BEFORE_COLOUR,
    N_RESIDUAL_BINS,
    CourtOverlay,
    CourtOverlayLegend,
    nice_scale_px,
    residual_bins,
)
from courtside.widgets.court_top_view import CameraMark, CourtTopView, ellipse_axes, round_factor
from courtside.widgets.keypoint_picker import NUDGE_COARSE_PX, NUDGE_FINE_PX, KeypointPicker
from courtside.widgets.line_residuals import HEADERS, LineResidualTable, LineRow
from courtside.widgets.loupe import LOUPE_ZOOM
from courtside.widgets.style import view_colour

SHOTS = Path(__file__).resolve().parents[2] / "bench-out" / "screenshots" / "court-widgets"
NAMES = ["near_baseline_singles_left", "near_baseline_singles_right",
         "near_service_line_singles_left", "near_service_line_singles_right"]


def shown(qtbot, widget: QWidget, width: int, height: int) -> QWidget:
    qtbot.addWidget(widget)
    widget.resize(width, height)
    widget.show()
    qtbot.waitExposed(widget)
    return widget


def grab_rgb(widget: QWidget) -> np.ndarray:
    image = widget.grab().toImage().convertToFormat(QImage.Format.Format_RGB888)
    a = np.frombuffer(image.constBits(), np.uint8).reshape(image.height(),
                                                           image.bytesPerLine())
    return a[:, : 3 * image.width()].reshape(image.height(), image.width(), 3).copy()


def save(widget: QWidget, name: str) -> None:
    SHOTS.mkdir(parents=True, exist_ok=True)
    assert widget.grab().save(str(SHOTS / f"{name}.png"))


def court_like_image(w: int = 640, h: int = 360) -> np.ndarray:
    """A blue surface with white lines: a trapezoid like a court seen from behind."""
    img = np.full((h, w, 3), (160, 106, 59), np.uint8)[:, :, ::-1].copy()   # RGB blue
    quad = np.array([[120, 330], [520, 330], [430, 80], [210, 80]], np.int32)
    cv2.polylines(img, [quad], True, (255, 255, 255), 3)
    cv2.line(img, (320, 330), (320, 80), (255, 255, 255), 2)
    return img


def press_move_release(view, start: QPoint, end: QPoint) -> None:
    """A real drag on the viewport: press, moves with the button held, release."""
    vp = view.viewport()

    def send(kind, pos, buttons):
        ev = QMouseEvent(kind, QPointF(pos), vp.mapToGlobal(QPointF(pos)),
                         Qt.MouseButton.LeftButton, buttons, Qt.KeyboardModifier.NoModifier)
        QApplication.sendEvent(vp, ev)

    held = Qt.MouseButton.LeftButton
    send(QEvent.Type.MouseButtonPress, start, held)
    for f in np.linspace(0.2, 1.0, 5):
        send(QEvent.Type.MouseMove, start + (end - start) * float(f), held)
    send(QEvent.Type.MouseButtonRelease, end, Qt.MouseButton.NoButton)


def hover(view, pos: QPoint) -> None:
    vp = view.viewport()
    ev = QMouseEvent(QEvent.Type.MouseMove, QPointF(pos), vp.mapToGlobal(QPointF(pos)),
                     Qt.MouseButton.NoButton, Qt.MouseButton.NoButton,
                     Qt.KeyboardModifier.NoModifier)
    QApplication.sendEvent(vp, ev)


@pytest.fixture
def picker(qtbot):
    p = shown(qtbot, KeypointPicker(), 1000, 520)
    p.set_keypoints(NAMES)
    p.set_image(court_like_image())
    return p


# ------------------------------------------------------------------ the keypoint picker
def test_choosing_a_name_then_clicking_places_that_keypoint(qtbot, picker):
    view = picker.view
    picker.names.setCurrentRow(2)
    assert picker.current() == NAMES[2]
    with qtbot.waitSignal(picker.keypointPlaced) as placed:
        qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton,
                         pos=view.mapFromScene(QPointF(210.0, 80.0)))
    name, u, v = placed.args
    assert name == NAMES[2] and abs(u - 210) <= 1.0 and abs(v - 80) <= 1.0
    assert picker.clicks() == {NAMES[2]: (u, v)}
    assert picker.names.item(2).text().startswith("✓")
    assert not picker.names.item(0).text().startswith("✓")
    # clicking elsewhere with the same name moves that keypoint, it adds none
    qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton,
                     pos=view.mapFromScene(QPointF(300.0, 200.0)))
    assert list(picker.clicks()) == [NAMES[2]]
    assert abs(picker.clicks()[NAMES[2]][0] - 300) <= 1.0


def test_dragging_a_click_adjusts_it_and_does_not_pan(qtbot, picker):
    view = picker.view
    picker.set_clicks({NAMES[0]: (120.0, 330.0), NAMES[1]: (520.0, 330.0)})
    picker.set_current(NAMES[1])
    view.zoom_by(2.0, QPointF(view.mapFromScene(QPointF(150, 300))))
    before = view.mapFromScene(QPointF(0, 0))
    start = view.mapFromScene(QPointF(120.0, 330.0)) + QPoint(3, -2)   # near, not on it
    end = view.mapFromScene(QPointF(131.0, 322.0))
    with qtbot.waitSignal(picker.keypointPlaced) as placed:
        press_move_release(view, start, end)
    name, u, v = placed.args
    assert name == NAMES[0]
    assert abs(u - 131.0) <= 1.0 and abs(v - 322.0) <= 1.0
    assert view.mapFromScene(QPointF(0, 0)) == before        # the image did not pan
    assert picker.current() == NAMES[0]                      # the dragged one is selected
    assert picker.clicks()[NAMES[1]] == (520.0, 330.0)


def test_a_press_on_a_click_selects_it_and_delete_removes_it(qtbot, picker):
    view = picker.view
    picker.set_clicks({NAMES[0]: (120.0, 330.0), NAMES[3]: (430.0, 80.0)})
    picker.set_current(NAMES[0])
    with qtbot.waitSignal(picker.keypointSelected) as selected:
        qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton,
                         pos=view.mapFromScene(QPointF(430.0, 80.0)))
    assert selected.args == [NAMES[3]]
    assert picker.names.currentRow() == 3
    assert picker.clicks()[NAMES[3]] == (430.0, 80.0)        # selecting did not move it
    view.setFocus()
    with qtbot.waitSignal(picker.keypointRemoved) as removed:
        qtbot.keyClick(view, Qt.Key.Key_Delete)
    assert removed.args == [NAMES[3]]
    assert list(picker.clicks()) == [NAMES[0]]
    picker.set_current(NAMES[0])
    with qtbot.waitSignal(picker.keypointRemoved):
        qtbot.mouseClick(picker.remove_button, Qt.MouseButton.LeftButton)
    assert picker.clicks() == {}
    assert not picker.remove_button.isEnabled()


def test_the_arrow_keys_nudge_the_selected_click_finer_than_the_mouse(qtbot, picker):
    view = picker.view
    picker.set_clicks({NAMES[0]: (120.0, 330.0), NAMES[1]: (520.0, 330.0)})
    picker.set_current(NAMES[0])
    picker.set_residuals({NAMES[0]: 1.5, NAMES[1]: 0.5})
    view.setFocus()
    with qtbot.waitSignal(picker.keypointPlaced) as placed:
        qtbot.keyClick(view, Qt.Key.Key_Right)
    assert placed.args == [NAMES[0], 120.0 + NUDGE_FINE_PX, 330.0]
    qtbot.keyClick(view, Qt.Key.Key_Up, Qt.KeyboardModifier.ShiftModifier)
    qtbot.keyClick(view, Qt.Key.Key_Left)
    qtbot.keyClick(view, Qt.Key.Key_Down)
    assert picker.clicks()[NAMES[0]] == (120.0, 330.0 - NUDGE_COARSE_PX + NUDGE_FINE_PX)
    assert picker.clicks()[NAMES[1]] == (520.0, 330.0)          # the others stay
    assert NAMES[0] not in view.residual_labels()               # a moved click's is stale
    assert view.loupe.isVisible()
    # never off the image
    for _ in range(400):
        view.nudge(-NUDGE_COARSE_PX, 0.0)
    assert picker.clicks()[NAMES[0]][0] == view.image_rect().left()


def test_each_click_shows_its_residual_beside_it_and_in_the_list(qtbot, picker):
    picker.set_clicks({NAMES[0]: (120.0, 330.0), NAMES[1]: (520.0, 330.0)})
    picker.set_residuals({NAMES[0]: 0.84, NAMES[1]: 2.349})
    assert picker.view.residual_labels() == {NAMES[0]: "0.8", NAMES[1]: "2.3"}
    assert picker.names.item(1).text() == f"✓  2.3 px  {NAMES[1]}"
    # moving a click makes its old residual meaningless: its number goes
    qtbot.mouseClick(picker.names.viewport(), Qt.MouseButton.LeftButton,
                     pos=picker.names.visualItemRect(picker.names.item(1)).center())
    qtbot.mouseClick(picker.view.viewport(), Qt.MouseButton.LeftButton,
                     pos=picker.view.mapFromScene(QPointF(500.0, 300.0)))
    assert picker.view.residual_labels() == {NAMES[0]: "0.8"}
    save(picker, "keypoint-picker")


def test_the_loupe_follows_the_cursor_with_the_image_pixels_magnified(qtbot, picker):
    view = picker.view
    rng = np.random.default_rng(3)
    image = rng.integers(0, 255, (90, 160, 3), dtype=np.uint8)
    picker.set_image(image)
    u, v = 61.0, 37.0
    pos = view.mapFromScene(QPointF(u, v))
    hover(view, pos)
    loupe = view.loupe
    assert loupe.isVisible()
    centre = loupe.centre()
    assert abs(centre.x() - u) <= 0.5 and abs(centre.y() - v) <= 0.5
    assert not loupe.geometry().contains(pos)                # beside the cursor, not on it
    assert loupe.magnification() >= LOUPE_ZOOM
    # the pixel a few loupe pixels off the cross hair is the image's pixel there
    pix = grab_rgb(loupe)
    mag = loupe.magnification()
    c = loupe.width() / 2.0
    iu, iv = round(centre.x()), round(centre.y())
    for du, dv in ((0, -2), (2, 0), (-3, 1)):
        x = int(c + (iu + du - centre.x()) * mag)
        y = int(c + (iv + dv - centre.y()) * mag)
        assert np.abs(pix[y, x].astype(int) - image[iv + dv, iu + du]).max() <= 2
    # a click's residual label is drawn in the view, not over the loupe's cross hair
    picker.set_clicks({NAMES[0]: (u + 1.0, v)})
    hover(view, pos)
    without = grab_rgb(loupe)
    picker.set_residuals({NAMES[0]: 12.5})
    assert picker.view.residual_labels() == {NAMES[0]: "12.5"}
    hover(view, pos)
    assert np.array_equal(grab_rgb(loupe), without)
    hover(view, view.mapFromScene(QPointF(-40.0, -40.0)))     # off the image
    assert not loupe.isVisible()


# ------------------------------------------------------------------ the court overlay
def test_court_before_and_after_and_the_edge_residuals_are_drawn_as_given(qtbot):
    picker = shown(qtbot, KeypointPicker(), 900, 500)
    picker.set_image(court_like_image())
    overlay = CourtOverlay(picker.view)
    before = [np.array([[110.0, 335.0], [205.0, 85.0]]), np.array([[205.0, 85.0],
                                                                   [435.0, 85.0]])]
    after = [np.array([[120.0, 330.0], [210.0, 80.0]])]
    overlay.set_court("before", before)
    overlay.set_court("after", after)
    (b_item,) = picker.view.layer_items(overlay.layer("before"))
    (a_item,) = picker.view.layer_items(overlay.layer("after"))
    assert b_item.pen().color().name() == BEFORE_COLOUR.lower()
    assert a_item.pen().color().name() == AFTER_COLOUR.lower()
    assert b_item.pen().style() == Qt.PenStyle.DashLine
    rng = np.random.default_rng(0)
    uv = rng.uniform([100, 80], [540, 330], (400, 2))
    res = rng.normal(0, 0.4, 400)
    overlay.set_edges(uv, res, scale_px=1.0)
    want = np.bincount(residual_bins(res, 1.0), minlength=N_RESIDUAL_BINS)
    assert overlay.bin_counts() == want.tolist() and overlay.edge_count == 400
    overlay.set_visible("before", False)
    assert not b_item.isVisible()
    legend = CourtOverlayLegend()
    legend.set_entries(before=True, after=True, scale_px=1.0, clicks=True)
    assert legend.entries() == ["click (its residual, px)",
                                "court from the clicks or the search",
                                "court refined on the lines", "edge residual 0 to 1 px"]
    overlay.set_visible("before", True)
    save(picker.view, "court-overlay")
    overlay.clear()
    assert overlay.edge_count == 0 and not overlay.has_court("after")


def test_residual_bins_run_green_to_red_and_scales_are_round():
    bins = residual_bins(np.array([0.0, 0.49, -0.5, 0.99, 1.0, 7.0, np.nan]), 1.0)
    assert bins.tolist() == [0, 5, 6, 11, 11, 11, 11]
    assert nice_scale_px(np.full(50, 0.3)) == 0.5
    assert nice_scale_px(np.linspace(0, 1.7, 100)) == 2.0
    assert nice_scale_px(np.linspace(0, 14.0, 100)) == 20.0
    with pytest.raises(ValueError):
        residual_bins(np.zeros(3), 0.0)


# ------------------------------------------------------------------ the line table
def test_the_line_table_shows_each_line_as_given(qtbot):
    table = shown(qtbot, LineResidualTable(), 620, 300)
    nan = float("nan")
    rows = [LineRow("near_baseline", 412, 0.213, 81.04, 2.61, "50–100"),
            LineRow("left_singles_sideline", 230, 1.6, 49.6, 1.2, "50"),
            LineRow("far_baseline", 0, nan, nan, nan, "50–100", measured=False)]
    table.set_lines(rows, scale_px=1.0)
    assert [table.horizontalHeaderItem(c).text() for c in range(5)] == list(HEADERS)
    assert table.cell_text("near_baseline", "points") == "412"
    assert table.cell_text("near_baseline", "rms (px)") == "0.21"
    assert table.cell_text("near_baseline", "width ± 3σ (mm)") == "81.0 ± 2.6"
    assert table.cell_text("far_baseline", "rms (px)") == "—"
    # the rms cell is tinted on the edge points' colour scale: green for 0.2 px, red for 1.6
    green = table.item(0, 2).background().color()
    red = table.item(1, 2).background().color()
    assert green.green() > green.red() and red.red() > red.green()
    with qtbot.waitSignal(table.lineSelected) as chosen:
        table.select_line("left_singles_sideline")
    assert chosen.args == ["left_singles_sideline"]
    save(table, "line-table")


# ------------------------------------------------------------------ the top view
def test_ellipse_axes_and_the_round_enlargement():
    C = np.array([[4e-6, 0.0], [0.0, 1e-6]])                 # sigma 2 mm in x, 1 mm in y
    major, minor, angle = ellipse_axes(C)
    assert major == pytest.approx(0.006) and minor == pytest.approx(0.003)
    assert abs(np.sin(angle)) < 1e-9
    R = np.array([[0.0, -1.0], [1.0, 0.0]])
    _, _, turned = ellipse_axes(R @ C @ R.T)
    assert abs(np.cos(turned)) < 1e-9
    assert round_factor(0.006) == 200.0                       # 1.5 / 0.006 = 250 -> 200
    assert round_factor(0.002) == 500.0
    assert round_factor(2.0) == 1.0


def test_the_top_view_draws_each_camera_where_it_stands(qtbot):
    view = shown(qtbot, CourtTopView(), 720, 440)
    rects = [np.array([[-11.885, -5.485], [-11.785, -5.485], [-11.785, 5.485],
                       [-11.885, 5.485]]),
             np.array([[-11.885, 5.435], [11.885, 5.435], [11.885, 5.485],
                       [-11.885, 5.485]])]
    view.set_court(rects, net=np.array([[0.0, -6.4], [0.0, 6.4]]))
    cams = [CameraMark("left", np.array([-20.0, 4.0, 6.0]), np.diag([4e-6, 1e-6]),
                       np.array([1.0, -0.2]), np.array([0.006, 0.003, 0.004])),
            CameraMark("side", np.array([2.0, -12.0, 7.5]), np.diag([9e-6, 9e-6]),
                       np.array([0.0, 1.0]), np.array([0.009, 0.009, 0.012]))]
    view.set_cameras(cams)
    assert view.ellipse_factor() == 100.0                     # 1.5 m / 9 mm = 167 -> 100
    bounds = view.world_bounds()
    for c in cams:
        assert bounds.contains(QPointF(*c.position_m[:2]))
    pix = grab_rgb(view)
    for k, c in enumerate(cams):
        at = view.to_screen(c.position_m[:2])
        want = view_colour(2 * k)
        got = pix[round(at.y()), round(at.x())].astype(int)
        assert np.abs(got - [want.red(), want.green(), want.blue()]).max() <= 12
    # the arrow of the side camera points up the screen (court +y)
    at = view.to_screen(cams[1].position_m[:2])
    ahead = view.to_screen(cams[1].position_m[:2] + np.array([0.0, 2.0]))
    assert ahead.y() < at.y()
    save(view, "top-view")
