"""What the load benchmark's parts share: an event-loop stall meter, the event pump, and a
fresh main window."""

from __future__ import annotations

import time


class StallMeter:
    """A 10 ms QTimer on the GUI thread; the longest gap between its ticks is the stall."""

    def __init__(self) -> None:
        from PySide6.QtCore import QTimer

        self.ticks: list[float] = []
        self.timer = QTimer()
        self.timer.setInterval(10)
        self.timer.timeout.connect(lambda: self.ticks.append(time.perf_counter()))

    def __enter__(self) -> StallMeter:
        self.ticks.clear()
        self.timer.start()
        return self

    def __exit__(self, *exc) -> None:
        self.timer.stop()

    def longest_ms(self) -> float:
        import numpy as np

        return 1000.0 * float(np.diff(self.ticks).max()) if len(self.ticks) > 1 else 0.0


def pump(app, seconds: float = 0.0, until=None, timeout: float = 600.0) -> None:
    """Run the event loop for ``seconds``, or until ``until()`` is true."""
    t_end = time.perf_counter() + (timeout if until else seconds)
    while time.perf_counter() < t_end:
        app.processEvents()
        if until is not None and until():
            return
        time.sleep(0.001)


def new_window():
    from courtside.app.main import build_window

    w = build_window(demo=False)
    w.show_error = lambda title, msg: print(f"  ! {title}: {msg.splitlines()[0]}")
    w.ask_recover = lambda rec: False
    w.locate_media = lambda p: None
    w.resize(1400, 900)
    w.show()
    return w


def dispose(app, w) -> None:
    w.sessions.timer.stop()
    w.hide()
    w.deleteLater()
    pump(app, 0.05)

