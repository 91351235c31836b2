"""A one-line progress bar on stderr, the ``progress`` callback every command passes to a
long ``core`` function."""

from __future__ import annotations

import sys
import time


class ProgressBar:
    """A one-line progress bar on stderr (plain lines when stderr is not a terminal)."""

    def __init__(self, label: str, stream=None) -> None:
        self.label = label
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.start = time.monotonic()
        self.last_pct = -10

    def __call__(self, fraction: float, message: str) -> None:
        pct = int(100 * fraction)
        if self.tty:
            width = 30
            fill = int(width * fraction)
            self.stream.write(f"\r{self.label} [{'#' * fill}{'.' * (width - fill)}] {pct:3d}% "
                              f"{message[:50]:<50}")
            self.stream.flush()
        elif pct >= self.last_pct + 10 or pct == 100:
            self.last_pct = pct
            self.stream.write(f"{self.label}: {pct:3d}% {message}\n")
            self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write(f"\r{self.label}: done in {time.monotonic() - self.start:.1f} s"
                              + " " * 70 + "\n")
            self.stream.flush()
