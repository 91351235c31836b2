"""An :class:`~.image_view.ImageView` with any number of named overlay layers.

Each layer holds polylines and/or markers of one style and can be shown or hidden on its
own, so that a player can redraw only what changes from frame to frame (the ball markers)
and keep the rest (the court lines, a reprojected path) as they are.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QGraphicsItem, QWidget

from .image_view import ImageView
from .overlay_items import (
    MarkerItem,
    SegmentsItem,
    as_points,
    cosmetic_pen,
    polyline_segments,
)

_LAYER_Z0 = 10.0


@dataclass(frozen=True)
class LayerStyle:
    """How a layer draws: ``colour``, line ``width`` (screen px), ``dashed``, the marker
    ``marker`` shape ("ring", "x" or "+") and its ``size`` (screen px)."""

    colour: str = "#00e5ff"
    width: float = 1.5
    dashed: bool = False
    marker: str = "ring"
    size: float = 6.0


class LayeredImageView(ImageView):
    """ImageView plus named layers (drawn above the built-in overlays, in creation order).

    Parameters
    ----------
    parent : QWidget, optional
    """

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._layers: dict[str, list[QGraphicsItem]] = {}
        self._visible: dict[str, bool] = {}
        self._order: list[str] = []

    def set_layer(self, name: str, *, polylines: Sequence[np.ndarray] | None = None,
                  points: np.ndarray | None = None, style: LayerStyle | None = None) -> None:
        """Replace the content of layer ``name``.

        Parameters
        ----------
        name : str
        polylines : sequence of ndarray, shape (K, 2)
            Image pixels; NaN rows break a polyline.
        points : ndarray, shape (N, 2)
            Marker positions (NaN rows are skipped).
        style : LayerStyle
        """
        st = style or LayerStyle()
        if name not in self._layers:
            self._order.append(name)
            self._layers[name] = []
            self._visible[name] = True
        for item in self._layers[name]:
            self.scene().removeItem(item)
        items: list[QGraphicsItem] = []
        segments = [_segments(np.asarray(p, float)) for p in polylines or ()]
        segments = [s for s in segments if len(s)]
        if segments:
            style_pen = Qt.PenStyle.DashLine if st.dashed else Qt.PenStyle.SolidLine
            items.append(SegmentsItem(np.concatenate(segments),
                                       cosmetic_pen(st.colour, st.width, style_pen)))
        if points is not None and len(points):
            pts = as_points(points)
            pts = pts[np.all(np.isfinite(pts), axis=1)]
            if len(pts):
                if st.marker == "ring":
                    items.append(MarkerItem(pts, "black", "ring", st.size, st.width + 2.0))
                items.append(MarkerItem(pts, st.colour, st.marker, st.size, st.width))
        z = _LAYER_Z0 + self._order.index(name)
        zoom = self.zoom()
        for item in items:
            item.setZValue(z)
            if isinstance(item, MarkerItem):
                item.set_scene_per_px(1.0 / zoom)
            item.setVisible(self._visible[name])
            self.scene().addItem(item)
        self._layers[name] = items

    def clear_layer(self, name: str) -> None:
        """Empty layer ``name`` (it keeps its place and visibility)."""
        if name in self._layers:
            self.set_layer(name)

    def set_layer_visible(self, name: str, visible: bool) -> None:
        """Show or hide layer ``name`` (a layer not yet created starts that way)."""
        if name not in self._layers:
            self._order.append(name)
            self._layers[name] = []
        self._visible[name] = bool(visible)
        for item in self._layers[name]:
            item.setVisible(bool(visible))

    def layer_visible(self, name: str) -> bool:
        return self._visible.get(name, False)

    def layer_items(self, name: str) -> list[QGraphicsItem]:
        """The scene items of layer ``name`` (for tests)."""
        return list(self._layers.get(name, []))

    def _scale_changed(self) -> None:
        super()._scale_changed()
        zoom = self.zoom()
        for items in getattr(self, "_layers", {}).values():
            for item in items:
                if isinstance(item, MarkerItem):
                    item.set_scene_per_px(1.0 / zoom)


def _segments(polyline: np.ndarray) -> np.ndarray:
    """Segments ``(u0, v0, u1, v1)`` between consecutive finite points, shape (S, 4)."""
    if polyline.ndim != 2 or polyline.shape[1] != 2 or len(polyline) < 2:
        return np.empty((0, 4))
    seg = polyline_segments(polyline)
    return seg[np.all(np.isfinite(seg), axis=1)]


__all__ = ["LayerStyle", "LayeredImageView"]
