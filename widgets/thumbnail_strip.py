"""A horizontal strip of thumbnails, made lazily off the GUI thread.

Only items the view paints ask for a thumbnail; a small `QThreadPool` makes them (reading
files with `QImageReader` at thumbnail size, or calling a loader), and an LRU cache keeps
the recent ones. Requests for items scrolled far out of sight are dropped before they run,
so dragging across 500 images stays smooth and loads little.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from PySide6.QtCore import (
    QAbstractListModel,
    QModelIndex,
    QObject,
    QPersistentModelIndex,
    QPoint,
    QRect,
    QRunnable,
    QSize,
    Qt,
    QThreadPool,
    Signal,
)
from PySide6.QtGui import QColor, QImage, QImageReader, QPainter, QPen, QPixmap, QResizeEvent
from PySide6.QtWidgets import (
    QAbstractItemView,
    QListView,
    QSizePolicy,
    QStyle,
    QStyledItemDelegate,
    QStyleOptionViewItem,
    QWidget,
)

from .qt_images import numpy_to_qimage

Loader = Callable[[int], np.ndarray]
ModelIndex = QModelIndex | QPersistentModelIndex

THUMB_SIZE = QSize(128, 96)   # the largest thumbnail; a lower strip draws them smaller
_MIN_THUMB_H = 32
_PAD = 4
_CAPTION_H = 18
_CACHE_SIZE = 240
_KEEP_MARGIN = 8          # items either side of the visible range whose requests survive


class _JobSignals(QObject):
    loaded = Signal(int, int, QImage)   # row, generation, thumbnail
    failed = Signal(int, int, str)      # row, generation, reason
    skipped = Signal(int, int)          # row, generation


class _ThumbnailJob(QRunnable):
    """Make one thumbnail, unless it is no longer wanted when its turn comes."""

    def __init__(self, row: int, generation: int, source: str | None, loader: Loader | None,
                 wanted: Callable[[int, int], bool]) -> None:
        super().__init__()
        self.signals = _JobSignals()
        self._row, self._generation = row, generation
        self._source, self._loader, self._wanted = source, loader, wanted

    def run(self) -> None:
        row, gen = self._row, self._generation
        if not self._wanted(row, gen):
            self.signals.skipped.emit(row, gen)
            return
        try:
            image = self._make()
        except Exception as exc:  # a bad file must not kill the worker thread
            self.signals.failed.emit(row, gen, str(exc) or type(exc).__name__)
            return
        self.signals.loaded.emit(row, gen, image)

    def _make(self) -> QImage:
        if self._loader is not None:
            image = numpy_to_qimage(self._loader(self._row))
        else:
            reader = QImageReader(self._source or "")
            size = reader.size()
            if size.isValid():
                reader.setScaledSize(size.scaled(THUMB_SIZE, Qt.AspectRatioMode.KeepAspectRatio))
            image = reader.read()
            if image.isNull():
                raise OSError(f"cannot read {self._source}: {reader.errorString()}")
        return image.scaled(THUMB_SIZE, Qt.AspectRatioMode.KeepAspectRatio,
                            Qt.TransformationMode.SmoothTransformation)


class ThumbnailModel(QAbstractListModel):
    """Captions, status badges and lazily made thumbnails of a list of images.

    ``pool`` is the thread pool that makes the thumbnails (the application's thumbnail
    lane); without one the model makes a small pool of its own.
    """

    def __init__(self, parent: QObject | None = None, pool: QThreadPool | None = None) -> None:
        super().__init__(parent)
        if pool is None:
            pool = QThreadPool(self)
            pool.setMaxThreadCount(2)
        self._pool = pool
        self._names: list[str] = []
        self._captions: list[str] = []
        self._loader: Loader | None = None
        self._status: dict[int, tuple[str, str]] = {}
        self._cache: OrderedDict[int, QPixmap] = OrderedDict()
        self._failed: dict[int, str] = {}
        self._pending: set[int] = set()
        self._wanted: set[int] = set()
        self._lock = threading.Lock()
        self._generation = 0
        self._signals: dict[tuple[int, int], _JobSignals] = {}

    # ------------------------------------------------------------- contents
    def set_items(self, names: Sequence[str | Path], loader: Loader | None = None) -> None:
        """Replace the items: file paths (read with Qt) or names for ``loader(index)``."""
        self.beginResetModel()
        with self._lock:
            self._generation += 1
            self._wanted.clear()
        self._pool.clear()
        self._names = [str(n) for n in names]
        self._captions = [Path(n).name or str(n) for n in self._names]
        self._loader = loader
        self._status.clear()
        self._cache.clear()
        self._failed.clear()
        self._pending.clear()
        self.endResetModel()

    def set_status(self, row: int, colour: str, tooltip: str = "") -> None:
        """Badge colour (any QColor name, e.g. "green", "red", "grey") and tooltip of a row."""
        self._status[row] = (colour, tooltip)
        index = self.index(row)
        self.dataChanged.emit(index, index)

    def status(self, row: int) -> tuple[str, str] | None:
        """``(colour, tooltip)`` of a row's badge, or None."""
        return self._status.get(row)

    def rowCount(self, parent: ModelIndex = QModelIndex()) -> int:  # noqa: B008
        return 0 if parent.isValid() else len(self._names)

    def data(self, index: ModelIndex, role: int = Qt.ItemDataRole.DisplayRole) -> object:
        if not index.isValid() or not 0 <= index.row() < len(self._names):
            return None
        row = index.row()
        if role == Qt.ItemDataRole.DisplayRole:
            return self._captions[row]
        if role == Qt.ItemDataRole.ToolTipRole:
            tip = self._status.get(row, ("", ""))[1]
            if row in self._failed:
                tip = f"{tip}\n{self._failed[row]}".strip()
            return f"{self._names[row]}\n{tip}".strip()
        return None

    # ----------------------------------------------------------- thumbnails
    def thumbnail(self, row: int) -> QPixmap | str | None:
        """The cached thumbnail, an error text, or None after asking for it to be made."""
        if row in self._cache:
            self._cache.move_to_end(row)
            return self._cache[row]
        if row in self._failed:
            return self._failed[row]
        with self._lock:
            self._wanted.add(row)
        if row not in self._pending:
            self._pending.add(row)
            source = None if self._loader is not None else self._names[row]
            job = _ThumbnailJob(row, self._generation, source, self._loader, self._is_wanted)
            job.signals.loaded.connect(self._on_loaded)
            job.signals.failed.connect(self._on_failed)
            job.signals.skipped.connect(self._on_skipped)
            self._signals[row, self._generation] = job.signals  # alive until it reports
            self._pool.start(job)
        return None

    def keep_only(self, first: int, last: int) -> None:
        """Drop pending requests outside rows ``first..last`` (they are out of sight)."""
        with self._lock:
            self._wanted = {r for r in self._wanted if first <= r <= last}

    def wait_for_done(self, msecs: int = 5000) -> bool:
        """Block until the workers are idle (for tests and shutdown)."""
        return self._pool.waitForDone(msecs)

    def _is_wanted(self, row: int, generation: int) -> bool:
        with self._lock:
            return generation == self._generation and row in self._wanted

    def _finish(self, row: int, generation: int) -> bool:
        self._signals.pop((row, generation), None)
        if generation != self._generation:
            return False
        self._pending.discard(row)
        with self._lock:
            self._wanted.discard(row)
        return True

    def _on_loaded(self, row: int, generation: int, image: QImage) -> None:
        if not self._finish(row, generation):
            return
        self._cache[row] = QPixmap.fromImage(image)
        while len(self._cache) > _CACHE_SIZE:
            self._cache.popitem(last=False)
        index = self.index(row)
        self.dataChanged.emit(index, index)

    def _on_failed(self, row: int, generation: int, reason: str) -> None:
        if self._finish(row, generation):
            self._failed[row] = reason
            index = self.index(row)
            self.dataChanged.emit(index, index)

    def _on_skipped(self, row: int, generation: int) -> None:
        self._finish(row, generation)


def item_size(box: QSize) -> QSize:
    """Size of one item of the strip around a thumbnail box."""
    return QSize(box.width() + 2 * _PAD, box.height() + _CAPTION_H + 2 * _PAD)


class _ThumbnailDelegate(QStyledItemDelegate):
    """Paint a thumbnail (a grey tile while it loads), its caption and its status badge."""

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.box = QSize(THUMB_SIZE)

    def sizeHint(self, option: QStyleOptionViewItem, index: ModelIndex) -> QSize:
        return item_size(self.box)

    def paint(self, painter: QPainter, option: QStyleOptionViewItem, index: ModelIndex) -> None:
        model = index.model()
        assert isinstance(model, ThumbnailModel)
        rect: QRect = option.rect
        palette = option.palette
        painter.save()
        painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        painter.setRenderHint(QPainter.RenderHint.SmoothPixmapTransform)
        selected = bool(option.state & QStyle.StateFlag.State_Selected)
        if selected:
            painter.setPen(Qt.PenStyle.NoPen)
            painter.setBrush(palette.highlight())
            painter.drawRoundedRect(rect.adjusted(1, 1, -1, -1), 5, 5)
        box = QRect(rect.left() + _PAD, rect.top() + _PAD, self.box.width(), self.box.height())
        thumb = model.thumbnail(index.row())
        if isinstance(thumb, QPixmap):
            size = thumb.size()
            if size.width() > box.width() or size.height() > box.height():
                size = size.scaled(box.size(), Qt.AspectRatioMode.KeepAspectRatio)
            target = QRect(0, 0, size.width(), size.height())
            target.moveCenter(box.center())
            painter.drawPixmap(target, thumb)
        else:
            painter.setPen(Qt.PenStyle.NoPen)
            painter.setBrush(QColor(70, 72, 78) if thumb is None else QColor(110, 40, 40))
            painter.drawRoundedRect(box, 3, 3)
            painter.setPen(QColor(200, 200, 200))
            painter.drawText(box, Qt.AlignmentFlag.AlignCenter, "…" if thumb is None else "!")
        status = model.status(index.row())
        if status is not None:
            badge = QRect(box.right() - 15, box.top() + 4, 12, 12)
            painter.setPen(QPen(QColor(255, 255, 255), 1.5))
            painter.setBrush(QColor(status[0]))
            painter.drawEllipse(badge)
        caption = QRect(rect.left() + _PAD, box.bottom() + 1, rect.width() - 2 * _PAD, _CAPTION_H)
        painter.setPen(palette.highlightedText().color() if selected else palette.text().color())
        text = option.fontMetrics.elidedText(str(index.data()), Qt.TextElideMode.ElideMiddle,
                                             caption.width())
        painter.drawText(caption, Qt.AlignmentFlag.AlignCenter, text)
        painter.restore()


class ThumbnailStrip(QListView):
    """A one-row, horizontally scrolling strip of image thumbnails with status badges.

    Signals
    -------
    currentChanged(int)
        Index of the newly current item (by click, keyboard or `set_current`).
    """

    currentChanged = Signal(int)

    def __init__(self, parent: QWidget | None = None, *, pool: QThreadPool | None = None
                 ) -> None:
        super().__init__(parent)
        self._model = ThumbnailModel(self, pool)
        self.setModel(self._model)
        self._delegate = _ThumbnailDelegate(self)
        self.setItemDelegate(self._delegate)
        self.setFlow(QListView.Flow.LeftToRight)
        self.setWrapping(False)
        self.setUniformItemSizes(True)
        self.setSpacing(2)
        self.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self.setHorizontalScrollMode(QAbstractItemView.ScrollMode.ScrollPerPixel)
        self.setVerticalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        self.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOn)
        self.horizontalScrollBar().setSingleStep(40)
        self.horizontalScrollBar().valueChanged.connect(self._prune_requests)
        self.selectionModel().currentChanged.connect(
            lambda current, _previous: self.currentChanged.emit(current.row()))
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Fixed)

    def sizeHint(self) -> QSize:
        """Tall enough for full-size thumbnails, captions and the scroll bar."""
        height = (item_size(THUMB_SIZE).height() + 2 * self.spacing() + 2 * self.frameWidth()
                  + self.horizontalScrollBar().sizeHint().height())
        return QSize(6 * item_size(THUMB_SIZE).width(), height)

    def resizeEvent(self, event: QResizeEvent) -> None:
        """Fit the thumbnails to the height the strip is given (e.g. by setFixedHeight)."""
        super().resizeEvent(event)
        room = self.viewport().height() - 2 * self.spacing() - _CAPTION_H - 2 * _PAD
        height = max(_MIN_THUMB_H, min(THUMB_SIZE.height(), room))
        box = QSize(round(height * THUMB_SIZE.width() / THUMB_SIZE.height()), height)
        if box != self._delegate.box:
            self._delegate.box = box
            self.scheduleDelayedItemsLayout()

    def model(self) -> ThumbnailModel:
        return self._model

    def set_items(self, names: Sequence[str | Path], loader: Loader | None = None) -> None:
        """Show ``names`` (file paths, or captions when ``loader(index)`` gives the pixels).

        Parameters
        ----------
        names : sequence of str or Path
            One caption per image; without a loader these are the files to read.
        loader : callable, optional
            ``loader(index) -> ndarray`` uint8 (H, W) or (H, W, 3); runs on a worker thread.
        """
        self._model.set_items(names, loader)

    def set_status(self, index: int, colour_name: str, tooltip: str = "") -> None:
        """Set the badge of item ``index``: a colour name ("green", "red", "grey"...)."""
        self._model.set_status(index, colour_name, tooltip)

    def set_current(self, index: int) -> None:
        """Make item ``index`` current and scroll it into view."""
        model_index = self._model.index(index)
        self.setCurrentIndex(model_index)
        self.scrollTo(model_index, QAbstractItemView.ScrollHint.PositionAtCenter)

    def current(self) -> int:
        """Index of the current item, or -1."""
        return self.currentIndex().row()

    def visible_range(self) -> tuple[int, int]:
        """First and last item indices (at least partly) in sight; (0, -1) when empty."""
        count = self._model.rowCount()
        if count == 0:
            return 0, -1
        area = self.viewport().rect()
        y = area.center().y()
        first = self.indexAt(QPoint(area.left() + 1, y)).row()
        last = self.indexAt(QPoint(area.right() - 1, y)).row()
        return max(first, 0), (count - 1 if last < 0 else last)

    def _prune_requests(self) -> None:
        first, last = self.visible_range()
        self._model.keep_only(first - _KEEP_MARGIN, last + _KEEP_MARGIN)
