"""Clicking named court keypoints on an image: pick a name, click it, drag to adjust,
Delete to remove, with a zoom loupe following the cursor.

- :class:`KeypointView`: a :class:`~.layered_image_view.LayeredImageView` that places the
  current keypoint where the user clicks, moves a click that is dragged, removes the
  selected click on Delete or Backspace, and labels each click with its residual (pixels,
  when the caller gives them).
- :class:`KeypointPicker`: the list of keypoint names beside a :class:`KeypointView`, kept
  in step with it.

Both take plain data (names, pixel coordinates, residuals) and emit signals; what a click
means is for the caller to decide.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from PySide6.QtCore import QPointF, Qt, Signal
from PySide6.QtGui import QBrush, QColor, QFont, QFontMetrics, QKeyEvent, QMouseEvent
from PySide6.QtWidgets import (
    QAbstractItemView,
    QApplication,
    QHBoxLayout,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QPushButton,
    QSizePolicy,
    QVBoxLayout,
    QWidget,
)

from .layered_image_view import LayeredImageView, LayerStyle
from .loupe import Loupe
from .overlay_items import LabelItem
from .style import PALETTE

CLICK_COLOUR = "#ffe600"
SELECTED_COLOUR = "#ff3bd4"
#: A press this close (screen pixels) to a click grabs it for dragging.
GRAB_RADIUS_PX = 10.0
#: How far an arrow key moves the selected click (image pixels); with Shift, the coarse step.
NUDGE_FINE_PX = 0.25
NUDGE_COARSE_PX = 2.0
_NUDGES = {Qt.Key.Key_Left: (-1, 0), Qt.Key.Key_Right: (1, 0), Qt.Key.Key_Up: (0, -1),
           Qt.Key.Key_Down: (0, 1)}
_CLICKS_LAYER = "keypoint clicks"
_SELECTED_LAYER = "keypoint selected"


class KeypointView(LayeredImageView):
    """An image on which named keypoints are clicked, dragged and removed.

    A left click places the current keypoint (:meth:`set_current`) there, or moves it
    there when it was already placed. A press on a click (within :data:`GRAB_RADIUS_PX`)
    selects that keypoint; dragging it moves it. The arrow keys move the current keypoint's
    click by :data:`NUDGE_FINE_PX` (with Shift, :data:`NUDGE_COARSE_PX`); Delete or
    Backspace removes it. Elsewhere, dragging pans and the wheel zooms, as in any image view.

    Signals
    -------
    keypointPlaced(str, float, float)
        A keypoint was placed or moved to ``(u, v)`` (image pixels, distorted).
    keypointRemoved(str)
    keypointSelected(str)
        A click was pressed without moving it: that keypoint is now the current one.
    """

    keypointPlaced = Signal(str, float, float)
    keypointRemoved = Signal(str)
    keypointSelected = Signal(str)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._clicks: dict[str, tuple[float, float]] = {}
        self._residuals: dict[str, float] = {}
        self._current: str | None = None
        self._drag: str | None = None
        self._drag_start: QPointF | None = None
        self._labels: list[tuple[str, LabelItem]] = []
        self.placing = True
        self.loupe = Loupe(self)
        self.loupe_enabled = True
        self.viewport().setMouseTracking(True)
        self.set_layer_visible(_CLICKS_LAYER, True)
        self.set_layer_visible(_SELECTED_LAYER, True)
        self.pointClicked.connect(self._place)

    # ------------------------------------------------------------------ data
    def set_image(self, image: np.ndarray | None) -> None:
        super().set_image(image)
        self.loupe.set_image(image)

    def set_current(self, name: str | None) -> None:
        """The keypoint that the next click places (None: clicks place nothing)."""
        self._current = name
        self._redraw()

    def current(self) -> str | None:
        return self._current

    def set_clicks(self, clicks: Mapping[str, Sequence[float]]) -> None:
        """Show these clicks, ``{keypoint: (u, v)}``, replacing the ones shown."""
        self._clicks = {str(k): (float(uv[0]), float(uv[1])) for k, uv in clicks.items()}
        self._residuals = {k: v for k, v in self._residuals.items() if k in self._clicks}
        self._redraw()

    def clicks(self) -> dict[str, tuple[float, float]]:
        """The clicks shown, ``{keypoint: (u, v)}``."""
        return dict(self._clicks)

    def set_residuals(self, residuals_px: Mapping[str, float] | None) -> None:
        """Label each click with its residual in pixels (None: no numbers)."""
        self._residuals = {str(k): float(v) for k, v in (residuals_px or {}).items()}
        self._redraw()

    def residual_labels(self) -> dict[str, str]:
        """The text beside each click that has a residual, ``{keypoint: "1.3"}``."""
        return {name: label.toolTip() for name, label in self._labels}

    # ------------------------------------------------------------------ drawing
    def _redraw(self) -> None:
        others = [uv for k, uv in self._clicks.items() if k != self._current]
        self.set_layer(_CLICKS_LAYER, points=np.array(others).reshape(-1, 2),
                       style=LayerStyle(colour=CLICK_COLOUR, width=2.0, size=6.0))
        sel = self._clicks.get(self._current) if self._current else None
        self.set_layer(_SELECTED_LAYER, points=np.array([sel]) if sel else None,
                       style=LayerStyle(colour=SELECTED_COLOUR, width=2.5, size=8.0))
        for _, label in self._labels:
            self.scene().removeItem(label)
        self._labels = []
        for name, (u, v) in self._clicks.items():
            if name not in self._residuals:
                continue
            text = f"{self._residuals[name]:.1f}"
            colour = SELECTED_COLOUR if name == self._current else CLICK_COLOUR
            label = LabelItem(text, colour, (9, -6))
            label.setToolTip(text)
            label.setPos(u, v)
            label.setZValue(60)
            self.scene().addItem(label)
            self._labels.append((name, label))

    # ------------------------------------------------------------------ editing
    def _place(self, u: float, v: float) -> None:
        if not self.placing or self._current is None:
            return
        self._clicks[self._current] = (u, v)
        self._residuals.pop(self._current, None)
        self._redraw()
        self.keypointPlaced.emit(self._current, u, v)

    def remove(self, name: str | None = None) -> bool:
        """Remove the click of ``name`` (the current keypoint by default); emits
        ``keypointRemoved``. Returns whether there was one."""
        name = name or self._current
        if name is None or name not in self._clicks:
            return False
        del self._clicks[name]
        self._residuals.pop(name, None)
        self._redraw()
        self.keypointRemoved.emit(name)
        return True

    def click_near(self, viewport_pos: QPointF) -> str | None:
        """The click within :data:`GRAB_RADIUS_PX` of a viewport position, if any."""
        best, best_d = None, GRAB_RADIUS_PX
        for name, (u, v) in self._clicks.items():
            at = self.mapFromScene(QPointF(u, v))
            d = float(np.hypot(at.x() - viewport_pos.x(), at.y() - viewport_pos.y()))
            if d <= best_d:
                best, best_d = name, d
        return best

    # ------------------------------------------------------------------ events
    def mousePressEvent(self, event: QMouseEvent) -> None:
        if event.button() == Qt.MouseButton.LeftButton:
            name = self.click_near(event.position())
            if name is not None:
                self._drag, self._drag_start = name, event.position()
                event.accept()
                return
        super().mousePressEvent(event)

    def mouseMoveEvent(self, event: QMouseEvent) -> None:
        pos = event.position()
        scene = self.mapToScene(pos.toPoint())
        if self._drag is not None:
            if (pos - self._drag_start).manhattanLength() >= QApplication.startDragDistance():
                self._clicks[self._drag] = (float(scene.x()), float(scene.y()))
                self._residuals.pop(self._drag, None)
                if self._current != self._drag:
                    self._current = self._drag
                    self.keypointSelected.emit(self._drag)
                self._redraw()
            event.accept()
        else:
            super().mouseMoveEvent(event)
        self._update_loupe(scene, pos)

    def mouseReleaseEvent(self, event: QMouseEvent) -> None:
        if self._drag is not None and event.button() == Qt.MouseButton.LeftButton:
            name, start = self._drag, self._drag_start
            self._drag = self._drag_start = None
            event.accept()
            if (event.position() - start).manhattanLength() < QApplication.startDragDistance():
                self._current = name
                self._redraw()
                self.keypointSelected.emit(name)
                return
            scene = self.mapToScene(event.position().toPoint())
            u, v = self._on_image(scene.x(), scene.y())
            self._clicks[name] = (u, v)
            self._redraw()
            self.keypointPlaced.emit(name, u, v)
            return
        super().mouseReleaseEvent(event)

    def keyPressEvent(self, event: QKeyEvent) -> None:
        if event.key() in (Qt.Key.Key_Delete, Qt.Key.Key_Backspace):
            self.remove()
            event.accept()
            return
        if event.key() in _NUDGES and self._current in self._clicks:
            coarse = bool(event.modifiers() & Qt.KeyboardModifier.ShiftModifier)
            dx, dy = _NUDGES[event.key()]
            self.nudge(dx * (NUDGE_COARSE_PX if coarse else NUDGE_FINE_PX),
                       dy * (NUDGE_COARSE_PX if coarse else NUDGE_FINE_PX))
            event.accept()
            return
        super().keyPressEvent(event)

    def nudge(self, du: float, dv: float) -> None:
        """Move the current keypoint's click by ``(du, dv)`` image pixels (the arrow keys),
        finer than a mouse can place it when the image is shown smaller than its pixels."""
        name = self._current
        if name is None or name not in self._clicks:
            return
        u, v = self._clicks[name]
        u, v = self._on_image(u + du, v + dv)
        self._clicks[name] = (u, v)
        self._residuals.pop(name, None)
        self._redraw()
        self.keypointPlaced.emit(name, u, v)
        if self.loupe_enabled and self.image() is not None:
            at = self.mapFromScene(QPointF(u, v))
            self.loupe.show_at(QPointF(u, v), at)

    def _on_image(self, u: float, v: float) -> tuple[float, float]:
        """``(u, v)`` moved onto the image's rectangle, if it lies outside."""
        rect = self.image_rect()
        return (float(min(max(u, rect.left()), rect.right())),
                float(min(max(v, rect.top()), rect.bottom())))

    def leaveEvent(self, event) -> None:
        self.loupe.hide()
        super().leaveEvent(event)

    def _update_loupe(self, scene: QPointF, pos: QPointF) -> None:
        if not self.loupe_enabled or self.image() is None \
                or not self.image_rect().contains(scene):
            self.loupe.hide()
            return
        self.loupe.show_at(scene, pos.toPoint())


class KeypointPicker(QWidget):
    """The keypoint names (placed ones ticked, with their residuals) beside the image.

    Choosing a name in the list makes it the one the next click places; selecting a click
    on the image selects its name. "Remove click" (or Delete) removes the selected click.

    Signals
    -------
    keypointPlaced(str, float, float), keypointRemoved(str), keypointSelected(str)
        As :class:`KeypointView`'s; ``keypointSelected`` also when a name is chosen in the
        list.
    """

    keypointPlaced = Signal(str, float, float)
    keypointRemoved = Signal(str)
    keypointSelected = Signal(str)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.view = KeypointView()
        self.names = QListWidget()
        self.names.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self.names.setMinimumWidth(200)
        self.names.setSizePolicy(QSizePolicy.Policy.Preferred, QSizePolicy.Policy.Expanding)
        self.remove_button = QPushButton("Remove click")
        self.remove_button.setToolTip("remove the selected keypoint's click (Delete)")
        self.count = QLabel()
        self.count.setWordWrap(True)
        hint = QLabel("Choose a keypoint, then click it on the image (the loupe follows the "
                      f"cursor). Drag a click, or nudge it with the arrow keys "
                      f"({NUDGE_FINE_PX:g} px; Shift: {NUDGE_COARSE_PX:g} px); Delete "
                      "removes it.")
        hint.setWordWrap(True)
        hint.setStyleSheet(f"color: {PALETTE.muted_text};")
        side = QVBoxLayout()
        side.setContentsMargins(0, 0, 0, 0)
        side.addWidget(QLabel("<b>Keypoints</b>"))
        side.addWidget(self.names, 1)
        side.addWidget(self.count)
        side.addWidget(self.remove_button)
        side.addWidget(hint)
        self._side = QWidget()
        self._side.setLayout(side)
        self._side.setMaximumWidth(250)
        lay = QHBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self._side)
        lay.addWidget(self.view, 1)
        self.names.currentItemChanged.connect(self._chosen)
        self.remove_button.clicked.connect(lambda: self.view.remove())
        self.view.keypointPlaced.connect(self._placed)
        self.view.keypointRemoved.connect(self._removed)
        self.view.keypointSelected.connect(self._selected_on_image)
        self._update_list()

    # ------------------------------------------------------------------ data
    def set_keypoints(self, names: Sequence[str]) -> None:
        """The keypoint names to choose from, in the order listed."""
        current = self.view.current()
        self.names.blockSignals(True)
        self.names.clear()
        for name in names:
            item = QListWidgetItem(name)
            item.setData(Qt.ItemDataRole.UserRole, name)
            item.setToolTip(name)
            self.names.addItem(item)
        self.names.blockSignals(False)
        # wide enough for the longest name with its tick and residual, in bold
        bold = QFont(self.names.font())
        bold.setBold(True)
        text = max((f"✓ 99.9 px  {n}" for n in names), key=len, default="")
        width = max(200, QFontMetrics(bold).horizontalAdvance(text) + 40)
        self.names.setMinimumWidth(width)
        self._side.setMaximumWidth(width + 10)
        self.set_current(current if current in names else (names[0] if names else None))

    def keypoints(self) -> list[str]:
        return [self.names.item(i).data(Qt.ItemDataRole.UserRole)
                for i in range(self.names.count())]

    def set_image(self, image: np.ndarray | None) -> None:
        self.view.set_image(image)

    def set_clicks(self, clicks: Mapping[str, Sequence[float]]) -> None:
        self.view.set_clicks(clicks)
        self._update_list()

    def clicks(self) -> dict[str, tuple[float, float]]:
        return self.view.clicks()

    def set_residuals(self, residuals_px: Mapping[str, float] | None) -> None:
        """Each click's residual in pixels, beside the click and in the list."""
        self.view.set_residuals(residuals_px)
        self._update_list()

    def set_current(self, name: str | None) -> None:
        """Select ``name`` in the list (and make it the one the next click places)."""
        for i in range(self.names.count()):
            if self.names.item(i).data(Qt.ItemDataRole.UserRole) == name:
                self.names.setCurrentRow(i)
                return
        self.view.set_current(None)

    def current(self) -> str | None:
        return self.view.current()

    # ------------------------------------------------------------------ wiring
    def _chosen(self, item: QListWidgetItem | None, _previous=None) -> None:
        name = item.data(Qt.ItemDataRole.UserRole) if item is not None else None
        if name != self.view.current():
            self.view.set_current(name)
        self.remove_button.setEnabled(name in self.view.clicks())
        if name is not None:
            self.keypointSelected.emit(name)

    def _selected_on_image(self, name: str) -> None:
        self.names.blockSignals(True)
        self.set_current(name)
        self.names.blockSignals(False)
        self.view.set_current(name)
        self.remove_button.setEnabled(name in self.view.clicks())
        self.keypointSelected.emit(name)

    def _placed(self, name: str, u: float, v: float) -> None:
        self._update_list()
        self.keypointPlaced.emit(name, u, v)

    def _removed(self, name: str) -> None:
        self._update_list()
        self.keypointRemoved.emit(name)

    def _update_list(self) -> None:
        clicks = self.view.clicks()
        res = self.view.residual_labels()
        bold = QFont()
        bold.setBold(True)
        for i in range(self.names.count()):
            item = self.names.item(i)
            name = item.data(Qt.ItemDataRole.UserRole)
            if name in clicks:          # the residual first: a long name would hide it
                item.setText(f"✓ {res[name]:>4} px  {name}" if name in res else f"✓ {name}")
                item.setFont(bold)
                item.setForeground(QBrush(QColor(PALETTE.text)))
            else:
                item.setText(f"   {name}")
                item.setFont(QFont())
                item.setForeground(QBrush(QColor(PALETTE.muted_text)))
        n = len(clicks)
        self.count.setText(f"{n} keypoint{'s' if n != 1 else ''} clicked")
        self.remove_button.setEnabled(self.view.current() in clicks)


__all__ = ["CLICK_COLOUR", "GRAB_RADIUS_PX", "SELECTED_COLOUR", "KeypointPicker",
           "KeypointView"]
