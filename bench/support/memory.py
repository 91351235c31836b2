"""Memory readings for the benchmarks, from ``/proc/self`` (Linux).

The peak is the process's own: ``VmHWM``, the high-water mark of its address space, which
starts afresh at ``exec``. (``getrusage``'s ``ru_maxrss`` does not: Linux carries it over
from the parent across ``fork`` and ``exec``, so a child started by a big process reports
the parent's peak.)
"""

from __future__ import annotations

import os


def rss_mb() -> float:
    """The resident memory now (not the high-water mark), MB."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def peak_rss_mb() -> float:
    """The peak resident memory of this process since it started (``VmHWM``), MB."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError("/proc/self/status has no VmHWM line: peak memory needs Linux")
