"""Long ``core`` calls on a worker thread, with progress and cancellation as Qt signals.

The pattern of Orange's ``concurrent`` workers and napari's ``thread_worker``: the algorithm
is a plain function taking ``progress`` and ``cancelled`` keyword arguments; only this module
knows about threads. ``progress`` becomes a queued signal; ``cancelled`` reads a flag that
the Cancel button sets. A :class:`~courtside.app.task_runner.TaskRunner` runs the workers.
"""

from __future__ import annotations

import threading
import traceback
from collections.abc import Callable
from typing import Any

from PySide6.QtCore import QObject, Signal

from courtside.core.errors import CancelledError, CourtsideError


class WorkerSignals(QObject):
    progress = Signal(float, str)
    finished = Signal(object)
    failed = Signal(str)
    cancelled = Signal()


class Worker:
    """``fn(*args, progress=..., cancelled=..., **kwargs)``, to run on a worker thread.

    Errors a user can cause (``CourtsideError``) arrive as ``failed(message)``; a bug arrives
    as ``failed`` with the traceback, so it is visible rather than lost. The signals are
    made on the thread that makes the worker (the GUI thread), so their slots run there.
    """

    def __init__(self, fn: Callable[..., Any], *args: Any, pass_callbacks: bool = True,
                 **kwargs: Any) -> None:
        self.fn, self.args, self.kwargs = fn, args, kwargs
        self.pass_callbacks = pass_callbacks
        self.signals = WorkerSignals()
        self._cancel = threading.Event()
        self.done = threading.Event()

    @property
    def name(self) -> str:
        """The function's name (what the task runner lists when no label is given)."""
        return getattr(self.fn, "__name__", type(self.fn).__name__)

    def cancel(self) -> None:
        self._cancel.set()

    @property
    def is_cancelled(self) -> bool:
        return self._cancel.is_set()

    def run(self) -> None:
        """Call the function (on the worker thread) and report through the signals."""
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
