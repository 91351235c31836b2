"""The reusable image widgets, driven as a user would, with a screenshot of each."""

from __future__ import annotations

import time
from pathlib import Path

import cv2
import numpy as np
import pytest
from PySide6.QtCore import QPoint, QPointF, Qt
from PySide6.QtGui import QGuiApplication, QImage, QWheelEvent
from PySide6.QtWidgets import QApplication, QTableWidgetSelectionRange, QWidget

from courtside.core.board.detection import detect_corners
from courtside.core.board.spec import BoardSpec
from courtside.widgets.blend_view import BlendView
from courtside.widgets.image_view import ImageView
from courtside.widgets.overlay_items import clip_line
from courtside.widgets.parameter_table import HIGHLIGHT_BACKGROUND, ParameterTable
from courtside.widgets.thumbnail_strip import ThumbnailStrip

ROOT = Path(__file__).resolve().parents[2]
SHOTS = ROOT / "bench-out" / "screenshots" / "widgets"
REAL_LEFT01 = ROOT.parent / "shared" / "data" / "real" / "opencv-left" / "left01.jpg"


def checkerboard(cols: int = 9, rows: int = 6, square: int = 24, margin: int = 30
                 ) -> tuple[np.ndarray, np.ndarray]:
    """A rendered board and its inner corners (pixel centres convention), row by row."""
    h, w = (rows + 1) * square + 2 * margin, (cols + 1) * square + 2 * margin
    v, u = np.mgrid[0:h, 0:w]
    cell = ((u - margin) // square + (v - margin) // square) % 2
    inside = (u >= margin) & (u < w - margin) & (v >= margin) & (v < h - margin)
    image = np.where(inside & (cell == 0), 30, 225).astype(np.uint8)
    cu, cv = np.meshgrid(np.arange(1, cols + 1), np.arange(1, rows + 1))
    corners = np.stack([cu.ravel(), cv.ravel()], axis=1) * square + margin - 0.5
    return image, corners.astype(float)


def save_shot(widget: QWidget, name: str) -> QImage:
    """Grab ``widget`` into the screenshots folder and check the picture is not blank."""
    SHOTS.mkdir(parents=True, exist_ok=True)
    pixmap = widget.grab()
    path = SHOTS / f"{name}.png"
    assert pixmap.save(str(path))
    image = pixmap.toImage().convertToFormat(QImage.Format.Format_RGB32)
    pixels = np.frombuffer(image.constBits(), np.uint32, image.sizeInBytes() // 4)
    assert len(np.unique(pixels)) > 1, f"{path} is blank"
    return image


def grab_array(widget: QWidget) -> np.ndarray:
    image = widget.grab().toImage().convertToFormat(QImage.Format.Format_RGB888)
    array = np.frombuffer(image.constBits(), np.uint8).reshape(
        image.height(), image.bytesPerLine())[:, : 3 * image.width()]
    return array.reshape(image.height(), image.width(), 3).copy()


def shown(qtbot, widget: QWidget, width: int, height: int) -> QWidget:
    qtbot.addWidget(widget)
    widget.resize(width, height)
    widget.show()
    qtbot.waitExposed(widget)
    return widget


def view_pos(view: ImageView, u: float, v: float) -> QPoint:
    """Where the image point (u, v) is on the view's viewport, in widget pixels."""
    return view.mapFromScene(QPointF(u, v))


# ------------------------------------------------------------------ ImageView
def test_image_is_shown_and_fitted(qtbot):
    image, _ = checkerboard()
    view = shown(qtbot, ImageView(), 500, 400)
    view.set_image(image)
    assert view.image_size() == (image.shape[1], image.shape[0])
    view.zoom_by(3.0)
    assert view.zoom() > 1.5
    view.fit()
    rect = view.mapFromScene(view.image_rect()).boundingRect()
    area = view.viewport().rect()
    assert area.contains(rect.adjusted(1, 1, -1, -1))
    # fitted: the image fills the viewport along one axis (up to fitInView's margin)
    assert max(rect.width() / area.width(), rect.height() / area.height()) > 0.97


def test_plus_minus_and_zero_keys_zoom_and_fit(qtbot):
    image, _ = checkerboard()
    view = shown(qtbot, ImageView(), 500, 400)
    view.set_image(image)
    fitted = view.zoom()
    qtbot.keyClick(view, Qt.Key.Key_Plus)
    assert view.zoom() == pytest.approx(fitted * 1.25)
    qtbot.keyClick(view, Qt.Key.Key_Minus)
    qtbot.keyClick(view, Qt.Key.Key_Minus)
    assert view.zoom() < fitted
    qtbot.keyClick(view, Qt.Key.Key_0)
    assert view.zoom() == pytest.approx(fitted)


def test_click_reports_image_coordinates_of_pixel_centres(qtbot):
    image, _ = checkerboard()
    view = shown(qtbot, ImageView(), 640, 480)
    view.set_image(image)
    view.zoom_by(2.0)
    for u, v in [(0.0, 0.0), (37.0, 12.0), (100.25, 80.75)]:
        with qtbot.waitSignal(view.pointClicked) as blocker:
            qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton,
                             pos=view_pos(view, u, v))
        got_u, got_v = blocker.args
        assert abs(got_u - u) <= 0.5 and abs(got_v - v) <= 0.5
    view.fit()
    outside = view_pos(view, -0.5, -0.5) - QPoint(5, 5)      # the dark margin round the image
    if view.viewport().rect().contains(outside):
        with qtbot.assertNotEmitted(view.pointClicked):
            qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton, pos=outside)


def test_click_near_a_corner_reports_its_index(qtbot):
    image, corners = checkerboard()
    view = shown(qtbot, ImageView(), 500, 400)
    view.set_image(image)
    view.set_corners(corners, cols=9)
    near = view_pos(view, *corners[13]) + QPoint(4, -3)
    with qtbot.waitSignal(view.cornerClicked) as blocker:
        qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton, pos=near)
    assert blocker.args == [13]
    far = view_pos(view, *(corners[13] + corners[14]) / 2)   # mid-way: 12 px from both
    with qtbot.assertNotEmitted(view.cornerClicked):
        qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton, pos=far)


def test_lines_are_clipped_to_the_image():
    w, h = 640, 480
    steep = clip_line(np.array([1.0, -0.01, -100.0]), w, h)        # u ≈ 100 + 0.01 v
    assert steep is not None
    for p in steep:
        assert -0.5 - 1e-9 <= p.x() <= w - 0.5 + 1e-9 and -0.5 - 1e-9 <= p.y() <= h - 0.5 + 1e-9
    assert {round(p.y(), 6) for p in steep} == {-0.5, h - 0.5}
    diagonal = clip_line(np.array([1.0, 1.0, -1000.0]), w, h)       # u + v = 1000
    assert sorted((round(p.x(), 6), round(p.y(), 6)) for p in diagonal) == [
        (520.5, 479.5), (639.5, 360.5)]
    assert clip_line(np.array([1.0, 1.0, 5000.0]), w, h) is None    # misses the image


def test_epipolar_lines_stay_inside_the_image(qtbot):
    image, _ = checkerboard()
    w = image.shape[1]
    view = shown(qtbot, ImageView(), 500, 400)
    view.set_image(image)
    lines = np.array([[0.3, 1.0, -120.0], [1.0, -0.2, -50.0], [0.0, 1.0, -90.0],
                      [1.0, 1.0, 1e5]])
    view.set_lines(lines)
    (item,) = view.overlay_items("lines")
    bounds = item.path().boundingRect()
    assert bounds.width() > 0.9 * w
    assert view.image_rect().adjusted(-1e-6, -1e-6, 1e-6, 1e-6).contains(bounds)
    assert item.pen().isCosmetic()


def test_five_hundred_corners_draw_quickly(qtbot):
    rng = np.random.default_rng(1)
    image = rng.integers(0, 255, (480, 640), dtype=np.uint8)
    corners = rng.uniform(0, 639, (500, 2)) * [1.0, 0.75]
    view = shown(qtbot, ImageView(), 640, 480)
    view.set_image(image)
    view.grab()
    start = time.perf_counter()
    view.set_corners(corners, cols=25)      # random rows: long, crossing polylines
    view.set_residuals(corners, rng.normal(0, 0.3, (500, 2)), magnify=20)
    view.grab()                             # renders the scene (repaint() may not, offscreen)
    elapsed = time.perf_counter() - start
    assert elapsed < 1.0, f"500 corners took {elapsed:.3f} s"
    assert len(view.overlay_items("corners")) < 30


def test_overlays_clear_independently(qtbot):
    image, corners = checkerboard()
    view = shown(qtbot, ImageView(), 400, 300)
    view.set_image(image)
    view.set_corners(corners, cols=9)
    view.set_points(corners[:3])
    view.set_hlines([50, 100])
    view.set_polygon(corners[[0, 8, 53, 45]])
    view.set_points(None)
    assert view.overlay_items("points") == []
    assert view.overlay_items("corners") and view.overlay_items("hlines")
    assert view.overlay_items("polygon")
    view.clear_overlays()
    assert all(view.overlay_items(name) == [] for name in ("corners", "hlines", "polygon"))
    view.set_message("No image for this view")
    assert view.message() == "No image for this view"
    view.set_message(None)
    assert view.message() == ""


def test_image_view_screenshots(qtbot):
    if REAL_LEFT01.is_file():
        gray = cv2.imread(str(REAL_LEFT01), cv2.IMREAD_GRAYSCALE)
        corners = detect_corners(gray, BoardSpec(9, 6, 0.03)).corners
    else:
        gray, corners = checkerboard()
    assert corners is not None
    view = shown(qtbot, ImageView(), 720, 540)
    view.set_image(gray)
    view.set_corners(corners, cols=9)
    save_shot(view, "image_view_corners")

    rng = np.random.default_rng(3)
    view.set_corners(None)
    view.set_residuals(corners, rng.normal(0, 0.15, corners.shape), magnify=60)
    save_shot(view, "image_view_residuals")

    view.set_residuals(None)
    view.set_points(corners[[0, 30]])
    view.set_lines(np.array([[0.05, 1.0, -200.0], [-0.1, 1.0, -260.0]]))
    view.set_hlines(np.arange(40, gray.shape[0], 80))
    view.zoom_by(2.0, QPointF(view_pos(view, *corners[0])))
    save_shot(view, "image_view_lines_zoomed")

    empty = shown(qtbot, ImageView(), 400, 300)
    empty.set_message("No image: left03.jpg could not be read")
    save_shot(empty, "image_view_message")


# ------------------------------------------------------------- ThumbnailStrip
class CountingLoader:
    """Renders a small numbered image and counts which indices were asked for."""

    def __init__(self) -> None:
        self.calls: list[int] = []

    def __call__(self, index: int) -> np.ndarray:
        self.calls.append(index)
        image, _ = checkerboard(cols=5, rows=4, square=20, margin=12)
        rgb = np.repeat(image[:, :, None], 3, axis=2)
        rgb[..., 0] = np.maximum(rgb[..., 0], (index * 37) % 256)
        cv2.putText(rgb, str(index), (8, 30), cv2.FONT_HERSHEY_SIMPLEX, 1.0, (255, 0, 0), 2)
        return rgb


def test_thumbnails_load_lazily_and_the_strip_scrolls(qtbot):
    loader = CountingLoader()
    strip = shown(qtbot, ThumbnailStrip(), 900, 160)
    names = [f"left{i:03d}.png" for i in range(500)]
    strip.set_items(names, loader)
    qtbot.waitUntil(lambda: len(loader.calls) >= 3, timeout=3000)
    strip.model().wait_for_done()
    qtbot.wait(50)
    first, last = strip.visible_range()
    assert first == 0 and 3 <= last < 20
    assert set(range(first, last + 1)) <= set(loader.calls)
    assert len(loader.calls) < 40

    bar = strip.horizontalScrollBar()
    for value in np.linspace(0, bar.maximum(), 12).astype(int):   # drag across the strip
        bar.setValue(int(value))
        qtbot.wait(5)
    qtbot.waitUntil(lambda: 499 in loader.calls, timeout=3000)
    strip.model().wait_for_done()
    assert strip.visible_range()[1] == 499
    assert len(loader.calls) < 150, f"{len(loader.calls)} of 500 thumbnails were made"


def test_strip_reports_current_item_and_shows_status(qtbot):
    loader = CountingLoader()
    strip = ThumbnailStrip()
    strip = shown(qtbot, strip, 760, strip.sizeHint().height())
    strip.set_items([f"/captures/left{i:02d}.jpg" for i in range(1, 31)], loader)
    for i, (colour, tip) in enumerate([("green", "found"), ("red", "no board"),
                                       ("grey", "excluded")] * 10):
        strip.set_status(i, colour, tip)
    with qtbot.waitSignal(strip.currentChanged) as blocker:
        strip.set_current(1)
    assert blocker.args == [1]
    assert "no board" in strip.model().index(1).data(Qt.ItemDataRole.ToolTipRole)
    rect = strip.visualRect(strip.model().index(2))
    with qtbot.waitSignal(strip.currentChanged) as blocker:
        qtbot.mouseClick(strip.viewport(), Qt.MouseButton.LeftButton, pos=rect.center())
    assert blocker.args == [2]
    qtbot.waitUntil(lambda: len(loader.calls) >= 5, timeout=3000)
    strip.model().wait_for_done()
    qtbot.wait(50)
    save_shot(strip, "thumbnail_strip")


def test_a_lower_strip_shrinks_its_thumbnails_and_keeps_the_captions(qtbot):
    loader = CountingLoader()
    strip = shown(qtbot, ThumbnailStrip(), 600, 200)
    strip.setFixedHeight(110)
    strip.set_items([f"right{i:02d}.jpg" for i in range(40)], loader)
    strip.set_status(0, "green", "found")
    qtbot.waitUntil(lambda: len(loader.calls) >= 4, timeout=3000)
    strip.model().wait_for_done()
    qtbot.wait(50)
    item = strip.visualRect(strip.model().index(0))
    assert 0 <= item.top() and item.bottom() < strip.viewport().height()
    save_shot(strip, "thumbnail_strip_low")


def test_strip_reads_files_and_marks_unreadable_ones(qtbot, tmp_path):
    paths = []
    for i in range(3):
        image, _ = checkerboard(cols=4, rows=3, square=30)
        path = tmp_path / f"view{i}.png"
        cv2.imwrite(str(path), image)
        paths.append(path)
    paths.append(tmp_path / "missing.png")
    strip = shown(qtbot, ThumbnailStrip(), 700, 160)
    strip.set_items(paths)
    qtbot.waitUntil(lambda: strip.model().thumbnail(3) is not None
                    and strip.model().thumbnail(0) is not None, timeout=3000)
    assert isinstance(strip.model().thumbnail(3), str)
    assert strip.model().thumbnail(0).width() > 0


# ------------------------------------------------------------- ParameterTable
def test_parameter_table_highlights_rows_and_copies_tsv(qtbot):
    table = shown(qtbot, ParameterTable(), 520, 260)
    headers = ["parameter", "default", "refined"]
    rows = [("fx", "657.39 ± 0.87", "657.46 ± 0.52"),
            ("fy", "657.76 ± 0.86", "657.94 ± 0.51"),
            ("cx", "302.97 ± 1.05", "303.19 ± 0.71"),
            ("k1", "-0.2557 ± 0.0049", "-0.2562 ± 0.0031"),
            ("err", "0.119 0.124", "0.096 0.101")]
    table.set_rows(headers, rows, highlight=[False, False, True, False, True])
    assert table.highlighted_rows() == [2, 4]
    assert table.item(2, 1).background().color() == HIGHLIGHT_BACKGROUND
    assert table.item(1, 1).background().style() == Qt.BrushStyle.NoBrush
    assert table.item(0, 1).font().fixedPitch() or table.item(0, 1).font() != table.font()
    assert not table.item(0, 1).flags() & Qt.ItemFlag.ItemIsEditable

    table.clearSelection()
    table.setRangeSelected(QTableWidgetSelectionRange(1, 0, 2, 2), True)
    table.setFocus()
    QGuiApplication.clipboard().clear()
    qtbot.keyClick(table, Qt.Key.Key_C, Qt.KeyboardModifier.ControlModifier)
    assert QGuiApplication.clipboard().text() == (
        "fy\t657.76 ± 0.86\t657.94 ± 0.51\ncx\t302.97 ± 1.05\t303.19 ± 0.71\n")
    table.clearSelection()
    table.resize(table.sizeHint())
    save_shot(table, "parameter_table")


# ------------------------------------------------------------------ BlendView
def test_blend_slider_changes_the_shown_pixels(qtbot):
    if REAL_LEFT01.is_file():
        original = cv2.imread(str(REAL_LEFT01), cv2.IMREAD_GRAYSCALE)
    else:
        original, _ = checkerboard()
    h, w = original.shape
    K = np.array([[530.0, 0, w / 2], [0, 530.0, h / 2], [0, 0, 1]])
    undistorted = cv2.undistort(original, K, np.array([-0.28, 0.1, 0, 0, 0]))
    blend = shown(qtbot, BlendView(), 640, 540)
    blend.set_images(original, undistorted)
    before = grab_array(blend.image_view)
    with qtbot.waitSignal(blend.blendChanged) as blocker:
        blend.set_blend(100)
    assert blocker.args == [100]
    np.testing.assert_array_equal(blend.image_view.image(), undistorted)
    after = grab_array(blend.image_view)
    assert np.mean(np.abs(after.astype(int) - before.astype(int))) > 2.0
    blend.set_blend(50)
    half = blend.image_view.image().astype(int)
    expected = (original.astype(int) + undistorted.astype(int)) / 2
    assert np.max(np.abs(half - expected)) <= 1
    save_shot(blend, "blend_view")


def test_wheel_zooms_about_the_cursor_and_drag_pans_without_clicking(qtbot):
    image, corners = checkerboard()
    view = shown(qtbot, ImageView(), 500, 400)
    view.set_image(image)
    target = corners[40]
    pos = QPointF(view_pos(view, *target))
    fitted = view.zoom()
    wheel = QWheelEvent(pos, view.viewport().mapToGlobal(pos), QPoint(0, 0), QPoint(0, 240),
                        Qt.MouseButton.NoButton, Qt.KeyboardModifier.NoModifier,
                        Qt.ScrollPhase.NoScrollPhase, False)
    QApplication.sendEvent(view.viewport(), wheel)
    assert view.zoom() == pytest.approx(fitted * 1.25 ** 2)
    after = view.mapToScene(pos.toPoint())
    assert np.hypot(after.x() - target[0], after.y() - target[1]) < 1.0

    before = view.mapToScene(view.viewport().rect().center())
    start = view.viewport().rect().center()
    with qtbot.assertNotEmitted(view.pointClicked):
        qtbot.mousePress(view.viewport(), Qt.MouseButton.LeftButton, pos=start)
        for step in range(1, 11):
            qtbot.mouseMove(view.viewport(), start + QPoint(6 * step, 4 * step))
        qtbot.mouseRelease(view.viewport(), Qt.MouseButton.LeftButton,
                           pos=start + QPoint(60, 40))
    moved = view.mapToScene(view.viewport().rect().center()) - before
    assert moved.x() < -5 and moved.y() < -5     # the image followed the hand
