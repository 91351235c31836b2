"""Progress and cancellation callbacks shared by long ``core`` functions.

A long function takes ``progress(fraction, message)`` and ``cancelled()``; both are
optional. :func:`check` raises :class:`~courtside.core.errors.CancelledError` when asked to
stop, and :func:`sub_progress` maps a stage of the work onto a slice of the caller's bar.
"""

from __future__ import annotations

from collections.abc import Callable

from .errors import CancelledError

Progress = Callable[[float, str], None]
Cancelled = Callable[[], bool]


def report(progress: Progress | None, fraction: float, message: str) -> None:
    """Call ``progress`` if given, with ``fraction`` clipped to [0, 1]."""
    if progress is not None:
        progress(min(max(float(fraction), 0.0), 1.0), message)


def check(cancelled: Cancelled | None) -> None:
    """Raise :class:`CancelledError` if ``cancelled()`` says so."""
    if cancelled is not None and cancelled():
        raise CancelledError("cancelled by the user; nothing was written")


def sub_progress(progress: Progress | None, start: float, stop: float) -> Progress | None:
    """A callback that maps [0, 1] of a sub-task onto [start, stop] of ``progress``."""
    if progress is None:
        return None

    def inner(fraction: float, message: str) -> None:
        report(progress, start + (stop - start) * fraction, message)

    return inner
