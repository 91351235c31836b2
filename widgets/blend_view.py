"""An image view whose slider blends between two images of one size (original, undistorted)."""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import QHBoxLayout, QLabel, QSlider, QVBoxLayout, QWidget

from courtside.widgets.image_view import ImageView


def _rgb(image: np.ndarray) -> np.ndarray:
    return np.repeat(image[:, :, None], 3, axis=2) if image.ndim == 2 else image


class BlendView(QWidget):
    """Show ``(100 - w)% a + w% b`` for the slider's value ``w`` in 0..100.

    The zoom and the overlays of `image_view` are kept while the slider moves.

    Signals
    -------
    blendChanged(int)
        The slider's new value, 0 (all ``a``) .. 100 (all ``b``).
    """

    blendChanged = Signal(int)

    def __init__(self, parent: QWidget | None = None, left_label: str = "original",
                 right_label: str = "undistorted") -> None:
        super().__init__(parent)
        self.image_view = ImageView(self)
        self._slider = QSlider(Qt.Orientation.Horizontal, self)
        self._slider.setRange(0, 100)
        self._slider.setPageStep(10)
        self._slider.setTickPosition(QSlider.TickPosition.TicksBelow)
        self._slider.setTickInterval(25)
        self._slider.setToolTip("Blend between the two images")
        self._left = QLabel(left_label, self)
        self._right = QLabel(right_label, self)
        controls = QHBoxLayout()
        controls.setContentsMargins(6, 2, 6, 2)
        controls.addWidget(self._left)
        controls.addWidget(self._slider, 1)
        controls.addWidget(self._right)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(4)
        layout.addWidget(self.image_view, 1)
        layout.addLayout(controls)
        self._a: np.ndarray | None = None
        self._b: np.ndarray | None = None
        self._slider.valueChanged.connect(self._on_slider)

    def set_images(self, a: np.ndarray | None, b: np.ndarray | None) -> None:
        """Set both images: uint8, same height and width (grey and RGB may be mixed)."""
        if a is None or b is None:
            self._a = self._b = None
            self.image_view.set_image(None)
            return
        a, b = np.asarray(a), np.asarray(b)
        if a.shape[:2] != b.shape[:2]:
            raise ValueError(f"images differ in size: {a.shape[:2]} and {b.shape[:2]}")
        if a.dtype != np.uint8 or b.dtype != np.uint8:
            raise ValueError(f"images must be uint8, got {a.dtype} and {b.dtype}")
        if a.ndim != b.ndim:
            a, b = _rgb(a), _rgb(b)
        self._a, self._b = a, b
        self._show()

    def set_labels(self, left: str, right: str) -> None:
        """Texts at the slider's ends."""
        self._left.setText(left)
        self._right.setText(right)

    def blend(self) -> int:
        """The slider's value, 0..100."""
        return self._slider.value()

    def set_blend(self, value: int) -> None:
        """Move the slider (emits `blendChanged` when the value changes)."""
        self._slider.setValue(int(value))

    def slider(self) -> QSlider:
        """The blend slider (for keyboard focus and tests)."""
        return self._slider

    def _on_slider(self, value: int) -> None:
        self._show()
        self.blendChanged.emit(value)

    def _show(self) -> None:
        if self._a is None or self._b is None:
            return
        w = self._slider.value()
        if w == 0:
            shown = self._a
        elif w == 100:
            shown = self._b
        else:
            mix = self._a.astype(np.uint16) * (100 - w) + self._b.astype(np.uint16) * w
            shown = ((mix + 50) // 100).astype(np.uint8)
        self.image_view.set_image(shown)
