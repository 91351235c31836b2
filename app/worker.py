"""Long ``core`` calls on a ``QThreadPool``, with progress and cancellation as Qt signals.

The pattern of Orange's ``concurrent`` workers and napari's ``thread_worker``: the algorithm
is a plain function taking ``progress`` and ``cancelled`` keyword arguments; only this module
knows about threads. ``progress`` becomes a queued signal; ``cancelled`` reads a flag that
the Cancel button sets.
"""

from __future__ import annotations

import threading
import traceback
from collections.abc import Callable
from typing import Any

from PySide6.QtCore import QObject, QRunnable, QThreadPool, Signal

from courtside.core.errors import CancelledError, CourtsideError


class WorkerSignals(QObject):
    progress = Signal(float, str)
    finished = Signal(object)
    failed = Signal(str)
    cancelled = Signal()


class Worker(QRunnable):
    """Run ``fn(*args, progress=..., cancelled=..., **kwargs)`` on the pool.

    Errors a user can cause (``CourtsideError``) arrive as ``failed(message)``; a bug arrives
    as ``failed`` with the traceback, so it is visible rather than lost.
    """

    def __init__(self, fn: Callable[..., Any], *args: Any, pass_callbacks: bool = True,
                 **kwargs: Any) -> None:
        super().__init__()
        self.setAutoDelete(False)
        self.fn, self.args, self.kwargs = fn, args, kwargs
        self.pass_callbacks = pass_callbacks
        self.signals = WorkerSignals()
        self._cancel = threading.Event()
        self.done = threading.Event()

    def cancel(self) -> None:
        self._cancel.set()

    @property
    def is_cancelled(self) -> bool:
        return self._cancel.is_set()

    def run(self) -> None:
        kwargs = dict(self.kwargs)
        if self.pass_callbacks:
            kwargs["progress"] = lambda f, m: self.signals.progress.emit(float(f), str(m))
            kwargs["cancelled"] = self._cancel.is_set
        try:
            result = self.fn(*self.args, **kwargs)
        except CancelledError:
            self.signals.cancelled.emit()
        except CourtsideError as exc:
            self.signals.failed.emit(str(exc))
        except Exception:  # a bug: show it rather than lose it
            self.signals.failed.emit("internal error:\n" + traceback.format_exc())
        else:
            if self._cancel.is_set():
                self.signals.cancelled.emit()
            else:
                self.signals.finished.emit(result)
        finally:
            self.done.set()


def start(worker: Worker, pool: QThreadPool | None = None) -> Worker:
    """Start a worker on ``pool`` (the global pool by default) and return it."""
    (pool or QThreadPool.globalInstance()).start(worker)
    return worker
