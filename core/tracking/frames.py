"""Colour frames for tracking, streamed from a video file or a folder of images, one at a
time, so memory stays flat however long the rally is.

Each frame comes with its *frame slot*: its place on the camera's clock, counted from the
first frame read, so that a frame the camera dropped leaves a hole in the numbering instead
of shifting every later frame against the other camera. For a video the slot is the
frame's timestamp (``CAP_PROP_POS_MSEC``) times the video's frame rate; for a folder it is
the number in the file names (``frame_000123.png``) when every name carries one. Without
either, frames are numbered in order.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from ..errors import ImageError
from ..files.images import IMAGE_SUFFIXES, decode_image

_NUMBER = re.compile(r"(\d+)(?!.*\d)")  # the last run of digits in a name


def file_numbers(files: list[Path]) -> list[int] | None:
    """The frame number in each file name (its last run of digits), or None when a name
    has none or the numbers do not increase with the sorted names."""
    nums = []
    for p in files:
        m = _NUMBER.search(p.stem)
        if m is None:
            return None
        nums.append(int(m.group(1)))
    if any(b <= a for a, b in itertools.pairwise(nums)):
        return None
    return nums


def video_length_problem(path: Path, read: int, stated: int | None) -> str | None:
    """What is wrong with a video that ends well before the frame count its header
    states, or None. ``read`` counts the frame slots spanned (a recording whose timestamps
    skip the frames it dropped spans its whole duration).

    A truncated copy or an interrupted recording keeps the header of the whole video, so
    its decoder simply stops early. Containers whose count is an estimate (from the
    duration and the frame rate) may be off by a frame or two, or half a percent: a
    shortfall within that is accepted.
    """
    if stated is None or stated <= 0 or stated - read <= max(2, stated // 200):
        return None
    return (f"{path} ends after {read} frames, but its header states {stated}; the video "
            "is truncated (an interrupted copy or recording): copy it again, or cut it to "
            "its readable part (ffmpeg -i IN -c copy OUT)")


def check_video_length(path: Path, read: int, stated: int | None) -> None:
    """Refuse a video that ends well before the frame count its header states
    (:func:`video_length_problem`).

    Raises
    ------
    ImageError
        Fewer than ``stated`` frames, beyond that tolerance, could be decoded.
    """
    problem = video_length_problem(path, read, stated)
    if problem is not None:
        raise ImageError(problem)


class SlotClock:
    """Frame slots of a video from its timestamps (``CAP_PROP_POS_MSEC``) and frame rate,
    relative to the first frame read; without a frame rate, or with a backend that
    reports no timestamps (0), frames are counted. Timestamp jitter never reorders them.

    Call :meth:`next` once after each frame is read or grabbed.
    """

    def __init__(self, fps: float | None) -> None:
        self.fps = fps
        self.last = -1
        self._t0: float | None = None

    def next(self, cap: cv2.VideoCapture) -> int:
        slot = self.last + 1
        if self.fps:
            t_ms = float(cap.get(cv2.CAP_PROP_POS_MSEC))
            if self._t0 is None:
                self._t0 = t_ms
            slot = max(round((t_ms - self._t0) * self.fps / 1000.0), self.last + 1)
        self.last = slot
        return slot


class FrameStream:
    """Frames of one camera: ``len()`` when known, iteration yields ``(slot, bgr)``.

    Parameters
    ----------
    source : str or Path
        A video file (anything ``cv2.VideoCapture`` reads) or a folder of images sorted by
        name.
    offset : int
        Frames to skip at the start (to synchronize two cameras).

    Attributes
    ----------
    size : (width, height)
    count : int or None
        Frames after the offset, when known.
    fps : float or None
        The video's own frame rate, when it states one.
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
            first = decode_image(self.files[0], cv2.IMREAD_COLOR)
            self.size = (first.shape[1], first.shape[0])
            self.count = max(len(self.files) - self.offset, 0)
            self.fps = None
            self.numbers = file_numbers(self.files)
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

    #: After iterating a video that ended early: what is wrong with it (else None).
    truncation: str | None = None

    def __len__(self) -> int:
        return int(self.count or 0)

    def __iter__(self) -> Iterator[tuple[int, np.ndarray]]:
        if self.files is not None:
            nums = self.numbers[self.offset:] if self.numbers is not None else None
            for k, p in enumerate(self.files[self.offset:]):
                img = decode_image(p, cv2.IMREAD_COLOR)
                if (img.shape[1], img.shape[0]) != self.size:
                    raise ImageError(f"{p} is {img.shape[1]}x{img.shape[0]}, the others "
                                     f"{self.size[0]}x{self.size[1]}")
                yield (k if nums is None else nums[k] - nums[0]), img
            return
        cap = cv2.VideoCapture(str(self.path))
        try:
            for _ in range(self.offset):
                if not cap.grab():
                    return
            clock = SlotClock(self.fps)
            while True:
                ok, img = cap.read()
                if not ok or img is None:
                    # a long rally tracked so far is kept: the shortfall is a warning
                    # (the slots spanned: frames dropped while recording are no shortfall)
                    self.truncation = video_length_problem(
                        self.path, clock.last + 1 + self.offset,
                        None if self.count is None else self.count + self.offset)
                    return
                yield clock.next(cap), img
        finally:
            cap.release()
