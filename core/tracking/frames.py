"""Colour frames for tracking, streamed from a video file or a folder of images, one at a
time, so memory stays flat however long the rally is."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from ..errors import ImageError
from ..io.images import IMAGE_SUFFIXES


class FrameStream:
    """Frames of one camera: ``len()`` when known, iteration yields ``(index, bgr)``.

    Parameters
    ----------
    source : str or Path
        A video file (anything ``cv2.VideoCapture`` reads) or a folder of images sorted by
        name.
    offset : int
        Frames to skip at the start (to synchronize two cameras).
    """

    def __init__(self, source: str | Path, *, offset: int = 0) -> None:
        self.path = Path(source)
        self.offset = int(offset)
        if self.offset < 0:
            raise ImageError(f"frame offset must be 0 or more, got {offset}")
        if self.path.is_dir():
            self.files = sorted(p for p in self.path.iterdir()
                                if p.suffix.lower() in IMAGE_SUFFIXES)
            if not self.files:
                raise ImageError(f"folder {self.path} holds no images")
            first = cv2.imread(str(self.files[0]), cv2.IMREAD_COLOR)
            if first is None:
                raise ImageError(f"{self.files[0]} is not a readable image")
            self.size = (first.shape[1], first.shape[0])
            self.count = max(len(self.files) - self.offset, 0)
            self.fps = None
        elif self.path.is_file():
            self.files = None
            cap = cv2.VideoCapture(str(self.path))
            if not cap.isOpened():
                raise ImageError(f"{self.path} is not a readable video (corrupt or unknown "
                                 "format)")
            ok, frame = cap.read()
            if not ok or frame is None:
                cap.release()
                raise ImageError(f"{self.path}: no frame could be decoded; the file is "
                                 "corrupt or empty")
            self.size = (frame.shape[1], frame.shape[0])
            n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
            self.count = max(n - self.offset, 0) if n > 0 else None
            fps = cap.get(cv2.CAP_PROP_FPS)
            self.fps = float(fps) if fps and fps > 0 else None
            cap.release()
        else:
            raise ImageError(f"{self.path} does not exist; give a video file or a folder")

    def __len__(self) -> int:
        return int(self.count or 0)

    def __iter__(self) -> Iterator[tuple[int, np.ndarray]]:
        if self.files is not None:
            for k, p in enumerate(self.files[self.offset:]):
                img = cv2.imread(str(p), cv2.IMREAD_COLOR)
                if img is None:
                    raise ImageError(f"{p} is not a readable image")
                if (img.shape[1], img.shape[0]) != self.size:
                    raise ImageError(f"{p} is {img.shape[1]}x{img.shape[0]}, the others "
                                     f"{self.size[0]}x{self.size[1]}")
                yield k, img
            return
        cap = cv2.VideoCapture(str(self.path))
        try:
            for _ in range(self.offset):
                if not cap.grab():
                    return
            k = 0
            while True:
                ok, img = cap.read()
                if not ok or img is None:
                    return  # a video that ends early just ends
                yield k, img
                k += 1
        finally:
            cap.release()
