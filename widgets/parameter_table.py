"""A read-only table of parameters: names, then one or more value columns."""

from __future__ import annotations

from collections.abc import Sequence

from PySide6.QtCore import QSize, Qt
from PySide6.QtGui import QBrush, QColor, QGuiApplication, QKeyEvent, QKeySequence
from PySide6.QtWidgets import (
    QAbstractItemView,
    QHeaderView,
    QTableWidget,
    QTableWidgetItem,
    QWidget,
)

from .style import mono_font

#: Background and text of highlighted rows: a soft amber, readable in light and dark themes.
HIGHLIGHT_BACKGROUND = QColor(255, 226, 150)
HIGHLIGHT_TEXT = QColor(40, 30, 0)
_CELL_PADDING = 4


class ParameterTable(QTableWidget):
    """Rows of ``(parameter, value, value, ...)``; highlighted rows are tinted.

    The first column holds names; value columns use a monospace font, right-aligned, so
    digits line up. Cells cannot be edited; Ctrl+C copies the selection as TSV.
    """

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectItems)
        self.verticalHeader().setVisible(False)
        self.verticalHeader().setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        self.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Interactive)
        self.horizontalHeader().setStretchLastSection(False)
        self.horizontalHeader().setDefaultAlignment(Qt.AlignmentFlag.AlignCenter)
        self.setWordWrap(False)
        self.setStyleSheet("QTableWidget::item { padding: 2px 8px; }")
        self._mono = mono_font()
        self._highlight: list[bool] = []

    def set_rows(self, headers: Sequence[str], rows: Sequence[Sequence[str]],
                 highlight: Sequence[bool] | None = None) -> None:
        """Replace the table's contents.

        Parameters
        ----------
        headers : sequence of str
            Column titles, the parameter column first.
        rows : sequence of tuples of str
            One tuple per row, as long as ``headers``; values are shown as given.
        highlight : sequence of bool, optional
            One flag per row; True rows are tinted.
        """
        flags = list(highlight) if highlight is not None else [False] * len(rows)
        if len(flags) != len(rows):
            raise ValueError(f"highlight has {len(flags)} flags for {len(rows)} rows")
        for i, row in enumerate(rows):
            if len(row) != len(headers):
                raise ValueError(f"row {i} has {len(row)} cells for {len(headers)} headers")
        self.clear()
        self.setColumnCount(len(headers))
        self.setRowCount(len(rows))
        self.setHorizontalHeaderLabels([str(h) for h in headers])
        self._highlight = [bool(f) for f in flags]
        for r, (row, tinted) in enumerate(zip(rows, self._highlight, strict=True)):
            for c, text in enumerate(row):
                item = QTableWidgetItem(str(text))
                item.setFlags(Qt.ItemFlag.ItemIsSelectable | Qt.ItemFlag.ItemIsEnabled)
                if c > 0:
                    item.setFont(self._mono)
                    item.setTextAlignment(Qt.AlignmentFlag.AlignRight
                                          | Qt.AlignmentFlag.AlignVCenter)
                if tinted:
                    item.setBackground(QBrush(HIGHLIGHT_BACKGROUND))
                    item.setForeground(QBrush(HIGHLIGHT_TEXT))
                self.setItem(r, c, item)
        self.resizeColumnsToContents()
        for c in range(self.columnCount()):   # breathing room either side of the text
            self.setColumnWidth(c, self.columnWidth(c) + _CELL_PADDING)
        self.updateGeometry()

    def highlighted_rows(self) -> list[int]:
        """Indices of the tinted rows."""
        return [i for i, flag in enumerate(self._highlight) if flag]

    def selection_tsv(self) -> str:
        """The selected cells as tab-separated text, one line per row, in table order."""
        cells = sorted((i.row(), i.column()) for i in self.selectedIndexes())
        if not cells:
            return ""
        rows = sorted({r for r, _ in cells})
        cols = sorted({c for _, c in cells})
        chosen = set(cells)
        lines = []
        for r in rows:
            values = []
            for c in cols:
                item = self.item(r, c)
                values.append(item.text() if (r, c) in chosen and item is not None else "")
            lines.append("\t".join(values))
        return "\n".join(lines) + "\n"

    def copy_selection(self) -> str:
        """Put the selection on the clipboard as TSV and return that text."""
        text = self.selection_tsv()
        if text:
            QGuiApplication.clipboard().setText(text)
        return text

    def keyPressEvent(self, event: QKeyEvent) -> None:
        if event.matches(QKeySequence.StandardKey.Copy):
            self.copy_selection()
            event.accept()
            return
        super().keyPressEvent(event)

    def sizeHint(self) -> QSize:
        """Wide and tall enough for every column and up to 16 rows, without scrolling."""
        width = 2 * self.frameWidth() + sum(self.columnWidth(c) for c in range(self.columnCount()))
        if self.rowCount() > 16:
            width += self.verticalScrollBar().sizeHint().width()
        height = 2 * self.frameWidth() + self.horizontalHeader().height()
        height += sum(self.rowHeight(r) for r in range(min(self.rowCount(), 16)))
        return QSize(max(width, 200), max(height, 80))
