"""Frames held in memory, handed to ``courtside live`` the way a capture card hands them
over: a picklable source (:class:`courtside.core.live.sources.LiveSource` takes any callable
returning its description and its frames), so that each detector process loads its own
camera's frames. The match is a sequence of segments of ``.npy`` files (the rallies, and
the empty court between them, cycled to the length wanted), played back to back and
looped."""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np

from courtside.core.live.sources import SourceInfo


class MemoryMatch:
    """Frames of ``.npy`` files, ``(N, H, W, 3)`` uint8 each: every segment ``(file,
    frames)`` plays ``frames`` frames of its file (cycling through it when that is more than
    it holds), one segment after the other; the whole sequence ``loops`` times.

    Every file is read into the process's memory before the first frame, as a capture
    card's buffers are (about 2.8 MB a frame at 1280x720). Frames mapped from the files
    instead (the page cache) are read a third slower by the detector, a cost of the mapping,
    not of the footage.
    """

    def __init__(self, segments: Sequence[tuple[str, int]], fps: float, *, loops: int = 1,
                 name: str = "memory") -> None:
        self.segments = [(str(f), int(n)) for f, n in segments]
        self.fps, self.loops, self.name = float(fps), int(loops), name

    @property
    def frames_per_loop(self) -> int:
        return sum(n for _, n in self.segments)

    def __call__(self) -> tuple[SourceInfo, Iterator[tuple[int, np.ndarray]]]:
        arrays = {f: np.load(f) for f in dict.fromkeys(f for f, _ in self.segments)}
        h, w = next(iter(arrays.values())).shape[1:3]
        info = SourceInfo(self.name, "memory", (int(w), int(h)), self.fps,
                          self.frames_per_loop * self.loops)

        def frames() -> Iterator[tuple[int, np.ndarray]]:
            slot = 0
            for _ in range(self.loops):
                for f, n in self.segments:
                    a = arrays[f]
                    for k in range(n):
                        yield slot, a[k % len(a)]
                        slot += 1
        return info, frames()
