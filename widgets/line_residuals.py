"""The table of a court registration's painted lines: how many edge points each line gave,
their rms residual after the fit, and the line's estimated width with its 3-sigma.

:class:`LineResidualTable` takes one :class:`LineRow` per line; the rms cell is tinted on
the residual colour scale of :mod:`.court_overlay` (the colours of the edge points over the
image), and a line that gave no edge points is greyed. Selecting a row emits its line.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from PySide6.QtCore import Signal
from PySide6.QtGui import QBrush, QColor
from PySide6.QtWidgets import QAbstractItemView, QWidget

from .court_overlay import residual_colour
from .parameter_table import ParameterTable
from .style import PALETTE

HEADERS = ("line", "points", "rms (px)", "width ± 3σ (mm)", "ITF (mm)")


@dataclass(frozen=True)
class LineRow:
    """One painted line in the table.

    Attributes
    ----------
    line : str
        The line's name (``"near_baseline"``).
    edge_points : int
        Edge points the fit used on both edges of the line (0: not seen).
    rms_px : float
        Their rms residual, pixels (NaN when none).
    width_mm, width_3sigma_mm : float
        The estimated painted width and its 3 sigma, millimetres (NaN when not estimated).
    itf : str
        What the ITF rules allow, millimetres ("50", "50–100").
    measured : bool
        Whether the width was measured across the line (both edges seen); otherwise it is
        inferred from where the line's centre lies, is less sure than its 3 sigma says, and
        is shown in grey.
    """

    line: str
    edge_points: int
    rms_px: float
    width_mm: float
    width_3sigma_mm: float
    itf: str
    measured: bool = True


def _num(value: float, fmt: str) -> str:
    return "—" if value is None or not math.isfinite(value) else format(value, fmt)


class LineResidualTable(ParameterTable):
    """Per-line edge residuals and widths.

    Signals
    -------
    lineSelected(str)
        The line of the row the user selected.
    """

    lineSelected = Signal(str)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self._rows: list[LineRow] = []
        self.itemSelectionChanged.connect(self._selected)
        self.set_lines([], scale_px=1.0)

    def set_lines(self, rows: Sequence[LineRow], *, scale_px: float,
                  message: str = "no lines fitted yet") -> None:
        """Show one row per line (lines with edge points first, as given).

        Parameters
        ----------
        rows : sequence of LineRow
        scale_px : float
            The residual coloured red (the edge points' scale over the image).
        message : str
            What the table says when ``rows`` is empty.
        """
        self._rows = list(rows)
        self.clearSpans()
        if not self._rows:     # the message across the whole row, the columns as headed
            self.set_rows(HEADERS, [(message, "", "", "", "")])
            self.item(0, 0).setForeground(QBrush(QColor(PALETTE.muted_text)))
            self.setSpan(0, 0, 1, self.columnCount())
            self.resizeColumnsToContents()
            return
        cells = []
        for r in self._rows:
            width = (f"{_num(r.width_mm, '.1f')} ± {_num(r.width_3sigma_mm, '.1f')}"
                     if math.isfinite(r.width_mm) else "—")
            cells.append((r.line.replace("_", " "), str(int(r.edge_points)),
                          _num(r.rms_px, ".2f"), width, r.itf))
        self.set_rows(HEADERS, cells)
        for i, r in enumerate(self._rows):
            if r.edge_points <= 0:
                for c in range(self.columnCount()):
                    self.item(i, c).setForeground(QBrush(QColor(PALETTE.muted_text)))
                    self.item(i, c).setToolTip("this line gave no edge points (not seen, "
                                               "covered, or outside the image)")
                continue
            if not r.measured:
                self.item(i, 3).setForeground(QBrush(QColor(PALETTE.muted_text)))
                self.item(i, 3).setToolTip("this line is too thin in the image for its two "
                                           "edges: its width is inferred from where its "
                                           "centre lies, not measured across it")
            if math.isfinite(r.rms_px):
                colour = residual_colour(r.rms_px, scale_px)
                colour.setAlpha(150)
                self.item(i, 2).setBackground(QBrush(colour))
                self.item(i, 2).setForeground(QBrush(QColor("black")))

    def lines(self) -> list[LineRow]:
        return list(self._rows)

    def cell_text(self, line: str, column: str) -> str:
        """The text of ``column`` (one of :data:`HEADERS`) in the row of ``line``."""
        i = [r.line for r in self._rows].index(line)
        return self.item(i, HEADERS.index(column)).text()

    def select_line(self, line: str) -> None:
        i = [r.line for r in self._rows].index(line)
        self.selectRow(i)

    def _selected(self) -> None:
        rows = {i.row() for i in self.selectedIndexes()}
        if len(rows) == 1 and self._rows:
            (i,) = rows
            if i < len(self._rows):
                self.lineSelected.emit(self._rows[i].line)


__all__ = ["HEADERS", "LineResidualTable", "LineRow"]
