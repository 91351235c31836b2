"""One frame of the court from a camera: an image file, or ``VIDEO@FRAME``, a frame of a
video picked by its number (0 is the first)."""

from __future__ import annotations

import re
from pathlib import Path

import cv2
import numpy as np

from ..errors import ImageError
from .images import decode_image

_AT_FRAME = re.compile(r"^(?P<video>.+)@(?P<frame>\d+)$")


def read_court_frame(spec: str | Path, frame: int | None = None) -> np.ndarray:
    """Read a court frame, BGR uint8, shape (H, W, 3).

    Parameters
    ----------
    spec : str or Path
        An image file (PNG, JPEG, ...), or ``VIDEO@FRAME``: frame number ``FRAME`` (from 0)
        of a video file. A file whose own name ends in ``@digits`` is read as that file.
    frame : int, optional
        Read this frame of the video ``spec`` (which is then a plain path).

    Raises
    ------
    ImageError
        The file is missing or not an image; the video cannot be opened, or has fewer
        frames than asked for.
    """
    text = str(spec)
    if frame is not None:
        if frame < 0:
            raise ImageError(f"frame numbers start at 0, got {frame}")
        video = Path(text)
    else:
        m = _AT_FRAME.match(text)
        if m is None or Path(text).exists():
            return decode_image(text)
        video, frame = Path(m["video"]), int(m["frame"])
    if not video.is_file():
        raise ImageError(f"cannot read {video}: no such file (a court frame is an image, or "
                         "VIDEO@FRAME for a frame of a video)")
    cap = cv2.VideoCapture(str(video))
    try:
        if not cap.isOpened():
            raise ImageError(f"{video} cannot be opened as a video; give an image, or a "
                             "video file OpenCV can read")
        count = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
        if count > 0 and frame >= count:
            raise ImageError(f"{video} has {count} frames; frame {frame} does not exist "
                             f"(frames are numbered from 0 to {count - 1})")
        cap.set(cv2.CAP_PROP_POS_FRAMES, frame)
        ok, img = cap.read()
        if not ok or img is None:
            raise ImageError(f"{video}: frame {frame} cannot be read (the video is shorter "
                             "or damaged); pick another frame")
        return np.ascontiguousarray(img)
    finally:
        cap.release()
