"""A checkerboard to print, at its true physical size.

The page holds the board's ``(cols + 1) x (rows + 1)`` squares, coloured by
:meth:`BoardSpec.is_black` (the square diagonally outside corner 0, at the top left, is
black), centred on the paper, with a white border (quiet zone) of at least one square on
every side, and a caption naming the board. The squares must lie inside the printable
area (``margin_mm`` from every edge of the paper); the quiet zone may reach into the margin,
which is white paper anyway.

- :func:`board_image`: the page as an 8-bit image at ``dpi``; square edges are rounded to
  whole pixels, so each square is within one pixel of ``square_m * dpi / 0.0254``.
- :func:`save_board_png`: that image, with its resolution stored in the PNG (``pHYs``), so
  an image viewer prints it at true size.
- :func:`save_board_pdf`: one vector page of the paper's size; printed at 100 % (no "fit to
  page") its squares are exact.
"""

from __future__ import annotations

import functools
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..board.spec import BoardSpec
from ..errors import CourtsideError
from ..files.atomic import write_bytes_atomic

PAPER_SIZES_MM = {"A4": (210.0, 297.0), "A3": (297.0, 420.0), "letter": (215.9, 279.4)}
QUIET_ZONE_SQUARES = 1.0
_MM_PER_INCH = 25.4
_CAPTION_MAX_MM = 4.0
_CAPTION_MIN_MM = 1.5


@dataclass(frozen=True)
class _Layout:
    page_mm: tuple[float, float]      # (width, height), oriented
    origin_mm: tuple[float, float]    # top-left corner of the squares
    caption: str
    caption_centre_mm: tuple[float, float] | None
    caption_height_mm: float


def _paper(paper: str) -> tuple[float, float]:
    for name, size in PAPER_SIZES_MM.items():
        if name.lower() == str(paper).lower():
            return size
    raise CourtsideError(f"unknown paper {paper!r}; use one of {', '.join(PAPER_SIZES_MM)}")


def _largest_square_mm(board: BoardSpec, page: tuple[float, float], margin_mm: float) -> float:
    nx, ny = board.cols + 1, board.rows + 1
    q = 2 * QUIET_ZONE_SQUARES
    w, h = page
    return min((w - 2 * margin_mm) / nx, (h - 2 * margin_mm) / ny, w / (nx + q), h / (ny + q))


def caption_text(board: BoardSpec) -> str:
    """``"9x6 inner corners, 30.0 mm squares — print at 100%, check with a ruler"``."""
    return (f"{board.cols}x{board.rows} inner corners, {1000 * board.square_m:.1f} mm squares"
            " — print at 100%, check with a ruler")


def _layout(board: BoardSpec, paper: str, margin_mm: float) -> _Layout:
    if not (np.isfinite(margin_mm) and margin_mm >= 0):
        raise CourtsideError(f"the margin must be 0 mm or more, got {margin_mm}")
    short, long_ = _paper(paper)
    wide = board.cols >= board.rows
    pages = [(long_, short), (short, long_)] if wide else [(short, long_), (long_, short)]
    s_mm = 1000.0 * board.square_m
    page = next((p for p in pages if _largest_square_mm(board, p, margin_mm) >= s_mm), None)
    if page is None:
        best = max(_largest_square_mm(board, p, margin_mm) for p in pages)
        best = np.floor(10.0 * best) / 10.0
        bigger = [n for n, (a, b) in PAPER_SIZES_MM.items() if a * b > short * long_]
        raise CourtsideError(
            f"a {board.cols}x{board.rows} board with {s_mm:.1f} mm squares "
            f"({(board.cols + 1) * s_mm:.0f} x {(board.rows + 1) * s_mm:.0f} mm, plus a white "
            f"border of one square) does not fit on {paper} paper with {margin_mm:g} mm "
            f"margins; the largest square that fits is {best:.1f} mm"
            + (f", or use {' or '.join(bigger)} paper" if bigger else ""))
    w, h = page
    bw, bh = (board.cols + 1) * s_mm, (board.rows + 1) * s_mm
    ox, oy = (w - bw) / 2.0, (h - bh) / 2.0
    text = caption_text(board)
    # The caption goes in the white space below (or else above) the quiet zone, within
    # the printable area; failing that, in the paper's bottom margin.
    quiet = QUIET_ZONE_SQUARES * s_mm
    below = (oy + bh + quiet, h - margin_mm)
    above = (margin_mm, oy - quiet)
    band = max((below, above), key=lambda b: b[1] - b[0])
    if band[1] - band[0] < 2 * _CAPTION_MIN_MM:
        band = (h - margin_mm, h)
    height = min(_CAPTION_MAX_MM, 0.5 * (band[1] - band[0]))
    # DejaVu Sans is about 0.55 em per character: keep the line inside the printable width.
    height = min(height, (w - 2 * margin_mm) / (0.55 * len(text)))
    centre = (w / 2.0, 0.5 * (band[0] + band[1])) if height >= _CAPTION_MIN_MM else None
    return _Layout((w, h), (ox, oy), text, centre, height)


@functools.lru_cache(maxsize=1)
def _font_path() -> str:
    from matplotlib import font_manager

    return font_manager.findfont("DejaVu Sans")


def _black_squares(board: BoardSpec) -> list[tuple[int, int]]:
    """``(i, j)`` of the black squares; square (i, j) spans board x in [(i - 1) s, i s]."""
    s = board.square_m
    i, j = np.mgrid[0 : board.cols + 1, 0 : board.rows + 1]
    black = board.is_black((i - 0.5) * s, (j - 0.5) * s)
    return [(int(a), int(b)) for a, b in zip(i[black], j[black], strict=True)]


def board_image(board: BoardSpec, *, dpi: float = 300, paper: str = "A4",
                margin_mm: float = 10.0) -> np.ndarray:
    """The printable page, at true size when printed at ``dpi``.

    Parameters
    ----------
    board : BoardSpec
    dpi : float
        Pixels per inch of the image.
    paper : {"A4", "A3", "letter"}
        Landscape when the board has at least as many columns as rows, else portrait.
    margin_mm : float
        The printer's unprintable margin; the squares stay inside it.

    Returns
    -------
    ndarray, shape (H, W), uint8
        The page (white 255, black 0), ``W = round(paper_width_mm / 25.4 * dpi)``.

    Raises
    ------
    CourtsideError
        The board does not fit on the paper (the message gives the largest square that
        does), or the dpi is out of range.
    """
    if not (np.isfinite(dpi) and 10 <= dpi <= 2400):
        raise CourtsideError(f"dpi must be between 10 and 2400, got {dpi}")
    lay = _layout(board, paper, margin_mm)
    px = dpi / _MM_PER_INCH
    W, H = (round(v * px) for v in lay.page_mm)
    page = np.full((H, W), 255, np.uint8)
    s_mm = 1000.0 * board.square_m
    ex = np.rint((lay.origin_mm[0] + s_mm * np.arange(board.cols + 2)) * px).astype(int)
    ey = np.rint((lay.origin_mm[1] + s_mm * np.arange(board.rows + 2)) * px).astype(int)
    for i, j in _black_squares(board):
        page[ey[j] : ey[j + 1], ex[i] : ex[i + 1]] = 0
    if lay.caption_centre_mm is not None:
        from PIL import Image, ImageDraw, ImageFont

        img = Image.fromarray(page, mode="L")
        size = max(round(lay.caption_height_mm * px), 6)
        font = ImageFont.truetype(_font_path(), size)
        cx, cy = (v * px for v in lay.caption_centre_mm)
        ImageDraw.Draw(img).text((cx, cy), lay.caption, fill=0, font=font, anchor="mm")
        page = np.asarray(img, np.uint8).copy()
    return page


def save_board_png(path: str | Path, board: BoardSpec, dpi: float = 300, paper: str = "A4",
                   *, margin_mm: float = 10.0) -> Path:
    """Write :func:`board_image` as a PNG that records its dpi, atomically.

    Returns
    -------
    Path
    """
    from PIL import Image

    page = board_image(board, dpi=dpi, paper=paper, margin_mm=margin_mm)
    buf = io.BytesIO()
    Image.fromarray(page, mode="L").save(buf, format="PNG", dpi=(float(dpi), float(dpi)))
    return write_bytes_atomic(path, buf.getvalue())


def save_board_pdf(path: str | Path, board: BoardSpec, paper: str = "A4", *,
                   margin_mm: float = 10.0) -> Path:
    """Write the page as a one-page vector PDF of the paper's size, atomically.

    Returns
    -------
    Path
    """
    from matplotlib.collections import PatchCollection
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    lay = _layout(board, paper, margin_mm)
    w, h = lay.page_mm
    fig = Figure(figsize=(w / _MM_PER_INCH, h / _MM_PER_INCH), facecolor="white")
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_xlim(0.0, w)
    ax.set_ylim(h, 0.0)  # millimetres from the top-left corner of the paper
    ax.set_axis_off()
    s_mm = 1000.0 * board.square_m
    ox, oy = lay.origin_mm
    squares = [Rectangle((ox + i * s_mm, oy + j * s_mm), s_mm, s_mm)
               for i, j in _black_squares(board)]
    ax.add_collection(PatchCollection(squares, facecolor="black", edgecolor="none",
                                      linewidth=0.0, antialiased=False))
    if lay.caption_centre_mm is not None:
        ax.text(*lay.caption_centre_mm, lay.caption, ha="center", va="center",
                fontsize=lay.caption_height_mm / _MM_PER_INCH * 72.0, family="DejaVu Sans")
    buf = io.BytesIO()
    fig.savefig(buf, format="pdf", metadata={"Title": lay.caption, "Creator": "courtside"})
    return write_bytes_atomic(path, buf.getvalue())
