"""Random access to one camera's frames by frame slot, for a player that steps, jumps and
plays back.

Slots are numbered as :class:`courtside.core.tracking.frames.FrameStream` numbers them, so a track's
``frame`` indexes the same image here: for a folder, the number in the file names relative
to the first kept file (when every name carries one, increasing), else the order; for a
video, the frame's timestamp (``CAP_PROP_POS_MSEC``) times the stated frame rate, relative
to the first kept frame, else the order. A slot that no frame has (dropped by the camera,
or out of range) reads as ``None``.

A video is scanned once when it is opened (``grab()`` only, no decoding into images) to
learn every frame's slot. Reading then keeps the capture open and decodes forward; only a
jump backwards or far ahead seeks (``CAP_PROP_POS_FRAMES``). The last ``cache_frames``
frames read are kept (least recently used first out), so stepping back and forth around a
bounce costs nothing after the first pass.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from pathlib import Path

import cv2
import numpy as np

from ..errors import ImageError, InputFileError
from ..files.images import IMAGE_SUFFIXES, decode_image
from ..progress import Cancelled, Progress, check, report
from ..tracking.frames import SlotClock, check_video_length, file_numbers

_FORWARD_GRAB_MAX = 24   # a jump ahead of at most this many frames grabs instead of seeking


class FrameReader:
    """Random access to one camera's frames by frame slot.

    Parameters
    ----------
    source : str or Path
        A video file (anything ``cv2.VideoCapture`` reads) or a folder of images.
    offset : int
        Frames to skip at the start (the same offset given to tracking).
    cache_frames : int
        Decoded frames kept in memory (each ``w * h * 3`` bytes).
    progress : callable, optional
        ``progress(fraction, message)`` during the scan of a video.
    cancelled : callable, optional
        ``cancelled() -> bool``, checked during the scan.

    Attributes
    ----------
    path : Path
    size : tuple of int
        ``(width, height)`` in pixels.
    fps : float or None
        The video's stated frame rate (None for a folder or a video without one).
    slots : ndarray of int, shape (N,)
        The slots present, increasing, from 0.
    last_slot : int
        ``slots[-1]``.

    Raises
    ------
    InputFileError
        The source does not exist.
    ImageError
        It holds no readable frame (a corrupt video, a folder without images).
    """

    def __init__(self, source: str | Path, *, offset: int = 0, cache_frames: int = 24,
                 progress: Progress | None = None,
                 cancelled: Cancelled | None = None) -> None:
        self.path = Path(source)
        self.offset = int(offset)
        if self.offset < 0:
            raise ImageError(f"the frame offset must be 0 or more, got {offset}")
        self.cache_frames = max(int(cache_frames), 1)
        self._cache: OrderedDict[int, np.ndarray] = OrderedDict()
        self._lock = threading.Lock()      # the cache (held for microseconds)
        self._io_lock = threading.Lock()   # the video capture (held while decoding)
        self._cap: cv2.VideoCapture | None = None
        self._files: list[Path] | None = None
        self._next_index = 0      # decode position of the open capture (kept frames)
        if not self.path.exists():
            raise InputFileError(f"{self.path} does not exist; give a video file or a folder "
                                 "of frames")
        if self.path.is_dir():
            self._open_folder()
        else:
            self._open_video(progress, cancelled)
        self._slot_index = {int(s): k for k, s in enumerate(self.slots)}

    # --- opening ---------------------------------------------------------------------
    def _open_folder(self) -> None:
        files = sorted(p for p in self.path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        if not files:
            raise ImageError(f"the folder {self.path} holds no images; give a folder of "
                             "frames (png, jpg ...) or a video file")
        numbers = file_numbers(files)
        files = files[self.offset:]
        if not files:
            raise ImageError(f"{self.path}: the offset {self.offset} skips every frame; give "
                             "a smaller offset")
        first = decode_image(files[0], cv2.IMREAD_COLOR)
        self._files = files
        self.size = (int(first.shape[1]), int(first.shape[0]))
        self.fps = None
        if numbers is not None:
            nums = np.array(numbers[self.offset:], dtype=np.int64)
            self.slots = nums - nums[0]
        else:
            self.slots = np.arange(len(files), dtype=np.int64)
        self._put(0, first)

    def _open_video(self, progress: Progress | None, cancelled: Cancelled | None) -> None:
        cap = cv2.VideoCapture(str(self.path))
        if not cap.isOpened():
            raise ImageError(f"{self.path} is not a readable video (corrupt or of an unknown "
                             "format); convert it to MP4 or export the frames as images")
        try:
            # the index needs timestamps only: read the packets without decoding them
            # (FFmpeg backend; ~150x faster at 1280x720 MJPG; ignored where unsupported)
            cap.set(cv2.CAP_PROP_FORMAT, -1)
            fps = cap.get(cv2.CAP_PROP_FPS)
            self.fps = float(fps) if fps and np.isfinite(fps) and fps > 0 else None
            n_est = int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
            for _ in range(self.offset):
                if not cap.grab():
                    raise ImageError(f"{self.path}: the offset {self.offset} skips every "
                                     "frame; give a smaller offset")
            slots: list[int] = []
            clock = SlotClock(self.fps)
            self._seek_base = self.offset     # the first kept frame's place for a seek
            while cap.grab():
                slots.append(clock.next(cap))
                if len(slots) == 1 and self.fps:
                    self._seek_base = round(float(cap.get(cv2.CAP_PROP_POS_MSEC))
                                            * self.fps / 1000.0)
                if len(slots) % 200 == 0:
                    check(cancelled)
                    if n_est > 0:
                        report(progress, len(slots) / n_est,
                               f"indexing {self.path.name}: frame {len(slots)} of {n_est}")
        except BaseException:
            cap.release()
            raise
        cap.release()
        if not slots:
            raise ImageError(f"{self.path}: no frame could be decoded; the video is corrupt "
                             "or empty")
        check_video_length(self.path, slots[-1] + 1 + self.offset, n_est)
        self.slots = np.array(slots, dtype=np.int64)
        self._has_holes = bool(len(slots) and slots[-1] + 1 != len(slots))
        self._cap = self._new_capture()
        first = self._decode_next()
        if first is None:
            self.close()
            raise ImageError(f"{self.path}: no frame could be decoded; the video is corrupt")
        self.size = (int(first.shape[1]), int(first.shape[0]))
        self._put(0, first)
        report(progress, 1.0, f"indexed {self.path.name}: {len(slots)} frames")

    def _new_capture(self) -> cv2.VideoCapture:
        cap = cv2.VideoCapture(str(self.path))
        for _ in range(self.offset):
            cap.grab()
        self._next_index = 0
        return cap

    # --- reading ---------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.slots)

    @property
    def last_slot(self) -> int:
        return int(self.slots[-1])

    def has(self, slot: int) -> bool:
        """Whether a frame is present at ``slot``."""
        return int(slot) in self._slot_index

    def is_cached(self, slot: int) -> bool:
        """Whether ``read(slot)`` would come from the cache (a missing slot counts as
        cached: reading it costs nothing)."""
        index = self._slot_index.get(int(slot))
        return index is None or index in self._cache

    def clear_cache(self) -> None:
        """Forget the cached frames (the next reads decode again)."""
        with self._lock:
            self._cache.clear()

    def _put(self, index: int, img: np.ndarray) -> None:
        self._cache[index] = img
        self._cache.move_to_end(index)
        while len(self._cache) > self.cache_frames:
            self._cache.popitem(last=False)

    def _decode_next(self) -> np.ndarray | None:
        ok, img = self._cap.read()
        self._next_index += 1
        return img if ok and img is not None else None

    def _read_video(self, index: int) -> np.ndarray | None:
        if self._cap is None:
            self._cap = self._new_capture()
        ahead = index - self._next_index
        if ahead < 0 or ahead > _FORWARD_GRAB_MAX:
            if self.fps and self._has_holes:
                return self._seek_by_time(index)
            self._cap.set(cv2.CAP_PROP_POS_FRAMES, float(self.offset + index))
            self._next_index = index
        else:
            for _ in range(ahead):
                self._cap.grab()
                self._next_index += 1
        return self._decode_next()

    def _slot_now(self) -> int:
        """The slot of the frame last grabbed, from its timestamp."""
        ms = float(self._cap.get(cv2.CAP_PROP_POS_MSEC))
        return round(ms * self.fps / 1000.0) - self._seek_base

    def _seek_by_time(self, index: int) -> np.ndarray | None:
        """Seek a video whose timestamps skip frames (a recording with drops): OpenCV
        seeks by time but counts frames after the seek as if none were missing, so where
        it lands is read from the timestamp and corrected."""
        target = int(self.slots[index])
        guess = target
        for _ in range(8):
            self._cap.set(cv2.CAP_PROP_POS_FRAMES, float(self._seek_base + max(guess, 0)))
            if not self._cap.grab():
                break
            got = self._slot_now()
            while got < target and self._cap.grab():
                got = self._slot_now()
            if got == target:
                ok, img = self._cap.retrieve()
                self._next_index = index + 1
                return img if ok and img is not None else None
            guess -= max(got - target, 1)
        # no seek landed: read from the start (slow, but right)
        self._cap.release()
        self._cap = self._new_capture()
        for _ in range(index):
            self._cap.grab()
        self._next_index = index
        return self._decode_next()

    def _read_file(self, index: int) -> np.ndarray:
        p = self._files[index]
        img = decode_image(p, cv2.IMREAD_COLOR)
        if (img.shape[1], img.shape[0]) != self.size:
            raise ImageError(f"{p} is {img.shape[1]}x{img.shape[0]}, the other frames "
                             f"{self.size[0]}x{self.size[1]}; every frame of a camera must "
                             "have one size")
        return img

    def read(self, slot: int) -> np.ndarray | None:
        """The frame at ``slot``.

        Parameters
        ----------
        slot : int

        Returns
        -------
        ndarray, shape (h, w, 3), uint8, or None
            BGR, a copy the caller may draw on; ``None`` when no frame has this slot
            (dropped by the camera, or out of range).

        Raises
        ------
        ImageError
            The frame exists but cannot be decoded.
        """
        index = self._slot_index.get(int(slot))
        if index is None:
            return None
        cached = self._cached_copy(index)
        if cached is not None:
            return cached
        if self._files is not None:
            img = self._read_file(index)   # files decode in parallel, no lock needed
        else:
            # a reader of a cached frame never waits for another frame's decoding
            with self._io_lock:
                cached = self._cached_copy(index)
                if cached is not None:
                    return cached
                img = self._read_video(index)
            if img is None:
                raise ImageError(f"{self.path}: frame {slot} cannot be decoded; the "
                                 "video is damaged there")
            if (img.shape[1], img.shape[0]) != self.size:
                raise ImageError(f"{self.path}: frame {slot} is {img.shape[1]}x"
                                 f"{img.shape[0]}, not {self.size[0]}x{self.size[1]}")
        with self._lock:
            self._put(index, img)
        return img.copy()

    def _cached_copy(self, index: int) -> np.ndarray | None:
        with self._lock:
            img = self._cache.get(index)
            if img is None:
                return None
            self._cache.move_to_end(index)
        return img.copy()

    def close(self) -> None:
        """Release the video and drop the cached frames."""
        with self._io_lock, self._lock:
            if self._cap is not None:
                self._cap.release()
                self._cap = None
            self._cache.clear()

    def __enter__(self) -> FrameReader:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return (f"FrameReader({str(self.path)!r}, {len(self)} frames, slots 0-"
                f"{self.last_slot}, {self.size[0]}x{self.size[1]}, fps={self.fps})")
