"""How the review's two camera views share their pane: side by side or one above the
other, whichever shows more of the footage."""

from __future__ import annotations

SWITCH_MARGIN = 0.05   # the other arrangement must show 5 % more footage to be chosen


def shown_area(box_w: float, box_h: float, footage: tuple[int, int]) -> float:
    """Pixels of the screen that ``footage`` (width, height) covers when fitted into a box
    of ``box_w`` x ``box_h`` with its aspect kept."""
    fw, fh = footage
    if box_w <= 0 or box_h <= 0 or fw <= 0 or fh <= 0:
        return 0.0
    scale = min(box_w / fw, box_h / fh)
    return scale * fw * scale * fh


def stack_views(pane: tuple[int, int], footage: tuple[int, int], *, stacked: bool,
                title_px: int = 0, spacing_px: int = 0) -> bool:
    """Whether the two views should stand one above the other in ``pane``.

    Parameters
    ----------
    pane : tuple of int
        ``(width, height)`` the two views share, their titles included.
    footage : tuple of int
        ``(width, height)`` of the frames.
    stacked : bool
        The arrangement now: it is kept unless the other one shows at least
        ``SWITCH_MARGIN`` more of the footage, so that a resize near the crossover does
        not flip the layout to and fro.
    title_px, spacing_px : int
        The height of a view's title, and the gap between the views.

    Returns
    -------
    bool
        True for one above the other. Without titles the crossover is where the pane's
        aspect equals the footage's: narrower panes stack.
    """
    w, h = pane
    side = 2 * shown_area((w - spacing_px) / 2, h - title_px, footage)
    above = 2 * shown_area(w, (h - spacing_px) / 2 - title_px, footage)
    if stacked:
        return not side > (1 + SWITCH_MARGIN) * above
    return above > (1 + SWITCH_MARGIN) * side
