"""The one owner of the application's background threads.

Three kinds of work run off the GUI thread, each on its own lane (a ``QThreadPool`` of
the runner), so that one kind never starves another:

- ``tasks``: the long ``core`` calls (calibrating, detecting, opening a review, sweeps),
  the live preview's board detection and the capture guidance;
- ``prefetch``: the review's read-ahead of the next frames (one thread per camera);
- ``thumbnails``: the corner review's thumbnails.

The runner starts the work, knows what runs (:meth:`TaskRunner.running`), and at exit
cancels the workers, drops what has not started and waits for the rest
(:meth:`TaskRunner.shutdown`).
"""

from __future__ import annotations

import itertools
import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from PySide6.QtCore import QObject, QThread, QThreadPool

from .worker import Worker

log = logging.getLogger("courtside.tasks")

LANES = ("tasks", "prefetch", "thumbnails")
PREFETCH_THREADS = 2     # one reader per camera: decoding releases the GIL
THUMBNAIL_THREADS = 2


@dataclass(frozen=True)
class RunningTask:
    """One piece of work that has started and not yet ended."""

    lane: str
    label: str
    started_s: float     # time.monotonic() when its thread picked it up


class _Entry:
    __slots__ = ("label", "lane", "started_s", "worker")

    def __init__(self, lane: str, label: str, worker: Worker | None) -> None:
        self.lane, self.label, self.worker = lane, label, worker
        self.started_s: float | None = None


class TaskRunner(QObject):
    """Starts background work on its lanes, lists what runs, and stops it all at exit.

    Parameters
    ----------
    parent : QObject, optional
        The main window: the pools are its children, so none outlives it.
    """

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        threads = {"tasks": max(QThread.idealThreadCount(), 2),
                   "prefetch": PREFETCH_THREADS, "thumbnails": THUMBNAIL_THREADS}
        self._pools: dict[str, QThreadPool] = {}
        for lane in LANES:
            pool = QThreadPool(self)
            pool.setObjectName(f"courtside-{lane}")
            pool.setMaxThreadCount(threads[lane])
            self._pools[lane] = pool
        self._lock = threading.Lock()
        self._entries: dict[int, _Entry] = {}
        self._keys = itertools.count()
        self._closed = False

    # ------------------------------------------------------------------ starting
    def pool(self, lane: str) -> QThreadPool:
        """The pool of ``lane`` (for a widget that queues its own jobs: the thumbnails)."""
        return self._pools[lane]

    def start(self, worker: Worker, *, lane: str = "tasks", label: str = "") -> Worker:
        """Run ``worker`` on ``lane``; its signals report back on the GUI thread.

        After :meth:`shutdown` nothing starts: the worker reports ``cancelled``.
        """
        if not self._submit(lane, label or worker.name, worker.run, worker):
            worker.signals.cancelled.emit()
        return worker

    def submit(self, fn: Callable[[], object], *, lane: str, label: str = "") -> bool:
        """Run a plain callable on ``lane`` (work that reports nothing, such as reading
        frames ahead into a cache); an exception it raises is logged. Returns False after
        :meth:`shutdown`."""
        return self._submit(lane, label or getattr(fn, "__name__", "job"), fn, None)

    def _submit(self, lane: str, label: str, fn: Callable[[], object],
                worker: Worker | None) -> bool:
        pool = self._pools[lane]       # a KeyError names an unknown lane
        entry = _Entry(lane, label, worker)
        with self._lock:
            if self._closed:
                return False
            key = next(self._keys)
            self._entries[key] = entry

        def job() -> None:
            with self._lock:
                entry.started_s = time.monotonic()
            try:
                fn()
            except Exception:   # a Worker reports its own errors; this is a plain job's
                log.warning("background job %s failed", label, exc_info=True)
            finally:
                with self._lock:
                    self._entries.pop(key, None)

        pool.start(job)
        return True

    # ------------------------------------------------------------------ knowing
    def running(self, lane: str | None = None) -> list[RunningTask]:
        """What runs now (started and not ended), on ``lane`` or on every lane."""
        with self._lock:
            return [RunningTask(e.lane, e.label, e.started_s) for e in self._entries.values()
                    if e.started_s is not None and lane in (None, e.lane)]

    def queued(self, lane: str | None = None) -> int:
        """How many jobs wait for a thread, on ``lane`` or on every lane."""
        with self._lock:
            return sum(1 for e in self._entries.values()
                       if e.started_s is None and lane in (None, e.lane))

    def active_threads(self) -> dict[str, int]:
        """Busy threads per lane (the thumbnails' jobs included, which the strip queues
        on its lane's pool itself)."""
        return {lane: pool.activeThreadCount() for lane, pool in self._pools.items()}

    # ------------------------------------------------------------------ stopping
    def drop_queued(self, lane: str) -> None:
        """Forget the jobs of ``lane`` that have not started (running ones go on)."""
        self._pools[lane].clear()
        with self._lock:
            for key in [k for k, e in self._entries.items()
                        if e.lane == lane and e.started_s is None]:
                del self._entries[key]

    def shutdown(self, timeout_s: float = 5.0) -> bool:
        """Stop everything: nothing new starts, queued jobs are dropped, running workers
        are cancelled, and the threads are waited for (at most ``timeout_s`` in all).

        Returns
        -------
        bool
            True when every thread ended in time.
        """
        with self._lock:
            self._closed = True
        for lane in LANES:
            self.drop_queued(lane)
        with self._lock:
            workers = [e.worker for e in self._entries.values() if e.worker is not None]
        for w in workers:
            w.cancel()
        deadline = time.monotonic() + timeout_s
        done = True
        for lane, pool in self._pools.items():
            left_ms = max(int(1000 * (deadline - time.monotonic())), 0)
            if not pool.waitForDone(left_ms):
                done = False
                log.warning("the %s threads did not end within %.1f s", lane, timeout_s)
        return done

    @property
    def closed(self) -> bool:
        return self._closed
