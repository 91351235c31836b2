"""Short labels for views, so that a view has the same short name in every widget.

:func:`short_view_labels` drops what all the views' names share (``left01.jpg``,
``left02.jpg`` become ``01``, ``02``) for tick labels, legends and tags.
"""

from __future__ import annotations

from collections.abc import Sequence


def _common_prefix(strings: Sequence[str]) -> str:
    """The longest string all of ``strings`` start with (character by character)."""
    first, last = min(strings), max(strings)  # the two that differ soonest
    n = 0
    while n < len(first) and first[n] == last[n]:
        n += 1
    return first[:n]


def short_view_labels(names: Sequence[str]) -> tuple[list[str], str]:
    """Labels for ticks and legends: the names without what they all share.

    ``["left01.jpg", "left02.jpg"]`` gives ``["01", "02"]`` and the pattern
    ``"left*.jpg"``; names that share nothing, or a single name, are kept whole.

    Parameters
    ----------
    names : sequence of str
        The views' names (image file names, usually).

    Returns
    -------
    labels : list of str
        One label per name, in order.
    pattern : str
        ``prefix + "*" + suffix`` when something was cut, else ``""``.
    """
    names = [str(n) for n in names]
    if len(names) < 2:
        return names, ""
    prefix = _common_prefix(names)
    suffix = _common_prefix([n[::-1] for n in names])[::-1]
    # Keep digits whole ("left09", "left10" share "left" and not "left0" / "left1").
    while prefix and prefix[-1].isdigit():
        prefix = prefix[:-1]
    while suffix and suffix[0].isdigit():
        suffix = suffix[1:]
    shortest = min(len(n) for n in names)
    if len(prefix) + len(suffix) >= shortest:
        suffix = ""
    if len(prefix) >= shortest:
        prefix = ""
    labels = [n[len(prefix):len(n) - len(suffix)] for n in names]
    if not (prefix or suffix) or any(not lab for lab in labels):
        return names, ""
    return labels, f"{prefix}*{suffix}"


__all__ = ["short_view_labels"]
