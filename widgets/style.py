"""The look every widget shares: the palette, the fonts and the style of a plot.

The colours are not written here: they live once in ``palette.json`` of the
``courtside.resources`` package, which the HTML report's figures read too
(:mod:`courtside.core.report.figures`), so that a view, a method or a call has the same
colour on screen and in the report. This module reads that file into :data:`PALETTE`.

Fonts are the application's family at the sizes below: :func:`font` in points for labels
and plots, :func:`pixel_font` in pixels for views that scale their drawing with their size,
:func:`mono_font` for tables of numbers.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import pyqtgraph as pg
from PySide6.QtGui import QColor, QFont, QFontDatabase

from courtside.resources import read_json

TICK_FONT_PT = 10
LABEL_FONT_PT = 11
TITLE_FONT_PT = 12


@dataclass(frozen=True)
class Palette:
    """The shared colours (``#rrggbb`` names), as ``palette.json`` gives them.

    Attributes
    ----------
    views : tuple of str
        One colour per view, cycled (matplotlib's tab20).
    methods, methods_flagged : mapping of str to str
        The colour of each calibration method (``"default"``, ``"refined"``), and its
        shade for a value flagged (above a threshold, rejected).
    limit : str
        A limit drawn over a value (the split-halves contour).
    difference_map : str
        The colour map of a difference over the image (a matplotlib name).
    calls : mapping of str to str
        ``"IN"`` and ``"OUT"``.
    warning : str
        Amber: look here (too close to call, a camera lost the ball, a suggestion).
    court_surface, court_surround, court_lines : str
        The playing surface, the run-off around it, the painted lines.
    camera : str
        Cameras and their frusta.
    text, caption_text, muted_text, note_text : str
        Text: titles and labels, captions, messages, notes about what is shown.
    background : str
        Behind plots and labels.
    """

    views: tuple[str, ...]
    methods: Mapping[str, str]
    methods_flagged: Mapping[str, str]
    limit: str
    difference_map: str
    calls: Mapping[str, str]
    warning: str
    court_surface: str
    court_surround: str
    court_lines: str
    camera: str
    text: str
    caption_text: str
    muted_text: str
    note_text: str
    background: str


def read_palette() -> Palette:
    """The palette of the ``courtside.resources`` package.

    Returns
    -------
    Palette
    """
    doc = read_json("palette.json")
    court, text = doc["court"], doc["text"]
    return Palette(
        views=tuple(doc["views"]), methods=MappingProxyType(dict(doc["methods"])),
        methods_flagged=MappingProxyType(dict(doc["methods_flagged"])), limit=doc["limit"],
        difference_map=doc["difference_map"], calls=MappingProxyType(dict(doc["calls"])),
        warning=doc["warning"], court_surface=court["surface"],
        court_surround=court["surround"], court_lines=court["lines"], camera=doc["camera"],
        text=text["plain"], caption_text=text["caption"], muted_text=text["muted"],
        note_text=text["note"], background=doc["background"])


PALETTE: Palette = read_palette()


# ------------------------------------------------------------------ colours
def view_colour(index: int) -> QColor:
    """The colour of view ``index`` (cycling after the palette's last).

    Parameters
    ----------
    index : int
        The view's position in the list of views.

    Returns
    -------
    QColor
    """
    return QColor(PALETTE.views[index % len(PALETTE.views)])


def call_colour(call: str) -> QColor:
    """The colour of a call, ``"IN"`` or ``"OUT"``."""
    return QColor(PALETTE.calls[call])


# -------------------------------------------------------------------- fonts
def font(points: int | None = None, *, bold: bool = False, italic: bool = False) -> QFont:
    """The application's font at ``points`` (its default size for None).

    Parameters
    ----------
    points : int, optional
        :data:`TICK_FONT_PT`, :data:`LABEL_FONT_PT` or :data:`TITLE_FONT_PT`, usually.
    bold, italic : bool

    Returns
    -------
    QFont
    """
    f = QFont()
    if points is not None:
        f.setPointSize(int(points))
    f.setBold(bold)
    f.setItalic(italic)
    return f


def pixel_font(px: float, *, bold: bool = False) -> QFont:
    """The application's font ``px`` pixels high (at least 8), for drawing that scales.

    Parameters
    ----------
    px : float
    bold : bool

    Returns
    -------
    QFont
    """
    f = QFont()
    f.setPixelSize(max(8, round(px)))
    f.setBold(bold)
    return f


def mono_font() -> QFont:
    """The system's fixed-width font, for columns of digits that must line up."""
    return QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont)


def label_style(colour: str, padding: str = "4px") -> str:
    """The style sheet of a text label over a plot: the plot's background, ``colour``.

    Parameters
    ----------
    colour : str
        A palette colour (:attr:`Palette.text`, :attr:`Palette.note_text` ...).
    padding : str
        CSS padding, ``"4px"`` or ``"0px 4px 4px 4px"``.

    Returns
    -------
    str
    """
    return (f"QLabel {{ background: {PALETTE.background}; color: {colour}; "
            f"padding: {padding}; }}")


# ---------------------------------------------------------------- plot style
def style_plot_item(plot: pg.PlotItem, *, title: str = "", x_label: str = "",
                    y_label: str = "") -> None:
    """Black axes, readable fonts and labels on one plot (per plot, not global options).

    Parameters
    ----------
    plot : pyqtgraph.PlotItem
    title, x_label, y_label : str
        The title and the axis labels; put the units in the label, "residual x (px)".
    """
    tick_font = font(TICK_FONT_PT)
    for side in ("left", "bottom", "right", "top"):
        axis = plot.getAxis(side)
        axis.setPen(pg.mkPen(PALETTE.text, width=1))
        axis.setTextPen(pg.mkPen(PALETTE.text))
        axis.setTickFont(tick_font)
        axis.enableAutoSIPrefix(False)
    if x_label:
        plot.setLabel("bottom", x_label, **axis_label_style())
    if y_label:
        plot.setLabel("left", y_label, **axis_label_style())
    set_plot_title(plot, title)


def set_plot_title(plot: pg.PlotItem, title: str) -> None:
    """Give ``plot`` a title in the shared title style (an empty one removes it)."""
    plot.setTitle(title, color=PALETTE.text, size=f"{TITLE_FONT_PT}pt")


def axis_label_style() -> dict[str, str]:
    """The keyword arguments of ``PlotItem.setLabel`` / ``AxisItem.setLabel`` for a label."""
    return {"color": PALETTE.text, "font-size": f"{LABEL_FONT_PT}pt"}


def style_projection_plot(plot: pg.PlotItem, grid_alpha: float = 0.15) -> None:
    """A 2D projection of a 3D scene: equal aspect, a light grid, no context menu."""
    plot.setAspectLocked(True, ratio=1.0)
    plot.setMenuEnabled(False)
    plot.hideButtons()
    plot.showGrid(x=True, y=True, alpha=grid_alpha)


__all__ = [
    "LABEL_FONT_PT",
    "PALETTE",
    "TICK_FONT_PT",
    "TITLE_FONT_PT",
    "Palette",
    "axis_label_style",
    "call_colour",
    "font",
    "label_style",
    "mono_font",
    "pixel_font",
    "read_palette",
    "set_plot_title",
    "style_plot_item",
    "style_projection_plot",
    "view_colour",
]
