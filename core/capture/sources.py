"""Frame sources behind one interface: a folder of images, a video file, a live camera.

Every source hands out 8-bit grayscale frames, shape (H, W), one per :meth:`read`, and
None when it has no more (the end of the folder or the video, or a camera unplugged).
OpenCV's video layer reports failures by printing warnings; here they are silenced while a
video or camera is opened and turned into :class:`~courtside.core.errors.CourtsideError` messages.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Protocol, runtime_checkable

import cv2
import numpy as np

from ..errors import CourtsideError, ImageError
from ..files.images import expand_image_paths, read_gray


@runtime_checkable
class FrameSource(Protocol):
    """Anything that yields grayscale frames.

    Attributes
    ----------
    size : tuple of int
        ``(width, height)`` of the frames.
    name : str
        For the user: a folder, a file name, ``"camera 0"``.
    """

    size: tuple[int, int]
    name: str

    def read(self) -> np.ndarray | None:
        """The next frame, shape (H, W), uint8, or None when there is none."""
        ...

    def close(self) -> None:
        """Release the file or device."""
        ...


@contextlib.contextmanager
def _quiet_opencv() -> Iterator[None]:
    """Silence OpenCV's log while probing devices and files, restoring its level after."""
    log = cv2.utils.logging
    level = log.getLogLevel()
    log.setLogLevel(log.LOG_LEVEL_SILENT)
    try:
        yield
    finally:
        log.setLogLevel(level)


def _to_gray(frame: np.ndarray) -> np.ndarray:
    """A decoded frame (gray, BGR or BGRA; 8 or 16 bit) as 8-bit grayscale, shape (H, W)."""
    if frame.dtype == np.uint16:
        frame = (frame >> 8).astype(np.uint8)
    elif frame.dtype != np.uint8:
        frame = np.clip(frame, 0, 255).astype(np.uint8)
    if frame.ndim == 3 and frame.shape[2] == 1:
        frame = frame[:, :, 0]
    elif frame.ndim == 3 and frame.shape[2] == 3:
        frame = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
    elif frame.ndim == 3 and frame.shape[2] == 4:
        frame = cv2.cvtColor(frame, cv2.COLOR_BGRA2GRAY)
    return np.ascontiguousarray(frame)


class _Closing:
    """Context-manager support for the sources."""

    def close(self) -> None:  # pragma: no cover - overridden
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class FolderSource(_Closing):
    """The images of files and folders, in order (folders sorted by name).

    Parameters
    ----------
    paths : iterable of str or Path
        Image files and folders of images.

    Raises
    ------
    ImageError
        A path is missing, holds no image, or the first image is unreadable. A later
        image that is unreadable or of another size raises when it is read.
    """

    def __init__(self, paths: Iterable[str | Path] | str | Path) -> None:
        if isinstance(paths, str | Path):
            paths = [paths]
        self.paths = expand_image_paths(paths)
        first = read_gray(self.paths[0])
        self.size = (int(first.shape[1]), int(first.shape[0]))
        given = list(paths)
        self.name = (str(given[0]) if len(given) == 1 else f"{len(self.paths)} images")
        self._pending: np.ndarray | None = first
        self._next = 1
        self.position = -1  # index of the last image returned

    def __len__(self) -> int:
        return len(self.paths)

    @property
    def current_path(self) -> Path | None:
        """The file of the last image returned."""
        return self.paths[self.position] if self.position >= 0 else None

    def read(self) -> np.ndarray | None:
        if self._pending is not None:
            img, self._pending = self._pending, None
            self.position = 0
            return img
        if self._next >= len(self.paths):
            return None
        path = self.paths[self._next]
        img = read_gray(path)
        if (img.shape[1], img.shape[0]) != self.size:
            raise ImageError(
                f"{path.name} is {img.shape[1]}x{img.shape[0]} but the first image is "
                f"{self.size[0]}x{self.size[1]}; use one camera at one resolution")
        self.position = self._next
        self._next += 1
        return img

    def close(self) -> None:
        self._pending = None
        self._next = len(self.paths)


def _open_video(path: Path) -> cv2.VideoCapture:
    if not path.is_file():
        raise ImageError(f"{path} does not exist; check the path")
    if path.stat().st_size == 0:
        raise ImageError(f"{path} is empty (0 bytes); re-copy or re-record it")
    with _quiet_opencv():
        cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        cap.release()
        raise ImageError(f"{path} is not a readable video (corrupt, truncated or an "
                         "unsupported format); re-copy it or convert it to MP4 or AVI")
    return cap


class VideoFileSource(_Closing):
    """The frames of a video file.

    Parameters
    ----------
    path : str or Path
    every_n : int, optional
        Return every n-th frame only (1 or None: all).
    max_frames : int, optional
        Stop after this many frames returned.

    Raises
    ------
    ImageError
        The file is missing, empty, not a video, or holds no readable frame. A video that
        ends before its header says simply ends.
    """

    def __init__(self, path: str | Path, *, every_n: int | None = None,
                 max_frames: int | None = None) -> None:
        self.path = Path(path)
        if every_n is not None and every_n < 1:
            raise CourtsideError(f"every_n must be a positive whole number, got {every_n}")
        if max_frames is not None and max_frames < 0:
            raise CourtsideError(f"max_frames must be 0 or more, got {max_frames}")
        self.every_n = int(every_n or 1)
        self.max_frames = max_frames
        self._cap = _open_video(self.path)
        with _quiet_opencv():
            ok, frame = self._cap.read()
        if not ok or frame is None:
            self._cap.release()
            raise ImageError(f"{self.path} holds no readable frame (corrupt or truncated "
                             "video); re-copy it or record it again")
        self._pending: np.ndarray | None = _to_gray(frame)
        self.size = (int(self._pending.shape[1]), int(self._pending.shape[0]))
        self.name = self.path.name
        self.fps = float(self._cap.get(cv2.CAP_PROP_FPS) or 0.0)
        self.frame_count = int(max(self._cap.get(cv2.CAP_PROP_FRAME_COUNT), 0))
        self._index = 0  # index of the next frame in the file
        self._returned = 0
        self.position = -1  # file index of the last frame returned

    def read(self) -> np.ndarray | None:
        if self._cap is None or (self.max_frames is not None
                                 and self._returned >= self.max_frames):
            return None
        with _quiet_opencv():
            if self._pending is not None:
                frame, self._pending = self._pending, None
            else:
                for _ in range(self.every_n - 1):
                    if not self._cap.grab():
                        return None
                    self._index += 1
                ok, raw = self._cap.read()
                if not ok or raw is None:
                    return None
                frame = _to_gray(raw)
        self.position = self._index
        self._index += 1
        self._returned += 1
        return frame

    def close(self) -> None:
        if self._cap is not None:
            self._cap.release()
            self._cap = None


def _sequential_pick(path: Path, wanted: set[int]) -> list[np.ndarray]:
    cap = _open_video(path)
    out: list[np.ndarray] = []
    try:
        with _quiet_opencv():
            last = max(wanted)
            for i in range(last + 1):
                if not cap.grab():
                    break
                if i in wanted:
                    ok, frame = cap.retrieve()
                    if ok and frame is not None:
                        out.append(_to_gray(frame))
    finally:
        cap.release()
    return out


def _count_frames(path: Path) -> int:
    cap = _open_video(path)
    n = 0
    try:
        with _quiet_opencv():
            while cap.grab():
                n += 1
    finally:
        cap.release()
    return n


def _spread(count: int, n: int) -> list[int]:
    return sorted({int(i) for i in np.rint(np.linspace(0, count - 1, min(n, count)))})


def sample_frames(path: str | Path, n: int) -> list[np.ndarray]:
    """``n`` frames spread evenly over a video, first and last included.

    Parameters
    ----------
    path : str or Path
    n : int
        Frames wanted; a shorter video gives all its frames.

    Returns
    -------
    list of ndarray, shape (H, W), uint8
        In time order.

    Raises
    ------
    ImageError
        The file is missing, not a video, or holds no readable frame.
    """
    if n < 1:
        raise CourtsideError(f"ask for at least one frame, got n={n}")
    p = Path(path)
    with VideoFileSource(p, max_frames=1) as src:  # checks the file and its first frame
        count = src.frame_count
        cap = src._cap
        frames: list[np.ndarray] = []
        if count > 0:
            with _quiet_opencv():
                for i in _spread(count, n):
                    if i == 0:
                        frames.append(src.read())
                        continue
                    cap.set(cv2.CAP_PROP_POS_FRAMES, i)
                    ok, raw = cap.read()
                    if not ok or raw is None:
                        break
                    frames.append(_to_gray(raw))
            if len(frames) == min(n, count):
                return frames
    # The header's frame count is missing or wrong (a truncated file): count the frames.
    real = _count_frames(p)
    return _sequential_pick(p, set(_spread(real, n))) if real else []


class CameraSource(_Closing):
    """A live camera, by OpenCV's device index.

    Raises
    ------
    CourtsideError
        The camera cannot be opened. :meth:`read` returns None once it stops delivering
        frames (unplugged).
    """

    def __init__(self, index: int) -> None:
        self.index = int(index)
        with _quiet_opencv():
            cap = cv2.VideoCapture(self.index)
        if not cap.isOpened():
            cap.release()
            raise CourtsideError(
                f"camera {self.index} could not be opened; check that it is plugged in and "
                "not in use by another program" + _known_cameras_hint())
        self._cap: cv2.VideoCapture | None = cap
        self.size = (int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)),
                     int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT)))
        self.name = f"camera {self.index}"

    def read(self) -> np.ndarray | None:
        if self._cap is None:
            return None
        with _quiet_opencv():
            ok, frame = self._cap.read()
        if not ok or frame is None:
            return None
        gray = _to_gray(frame)
        self.size = (int(gray.shape[1]), int(gray.shape[0]))
        return gray

    def close(self) -> None:
        if self._cap is not None:
            self._cap.release()
            self._cap = None


def _known_cameras_hint() -> str:
    found = list_cameras()
    return f" (cameras found: {', '.join(map(str, found))})" if found else " (no camera found)"


def list_cameras(max_index: int = 8) -> list[int]:
    """Indices of the cameras OpenCV can open, probed quietly.

    On Linux only indices with a ``/dev/videoN`` device are probed, so a machine without
    cameras answers at once.

    Parameters
    ----------
    max_index : int
        Probe indices ``0 .. max_index - 1``.

    Returns
    -------
    list of int
    """
    indices = range(max(int(max_index), 0))
    if sys.platform.startswith("linux"):
        indices = [i for i in indices if Path(f"/dev/video{i}").exists()]
    found = []
    with _quiet_opencv():
        for i in indices:
            cap = cv2.VideoCapture(i)
            try:
                if cap.isOpened():
                    found.append(i)
            finally:
                cap.release()
    return found
