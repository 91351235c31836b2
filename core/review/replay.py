"""A short replay clip of a bounce: both views side by side, the ball ringed, the frame
number and a title burned in, written as MP4 (``mp4v``) with OpenCV.
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from ..errors import CourtsideError
from ..progress import Cancelled, Progress, check, report
from .frames import FrameReader

MAX_WIDTH_PX = 1920
RING_BGR = (0, 0, 255)
TEXT_BGR = (255, 255, 255)
DROPPED_BGR = (96, 96, 96)


def _panel(img: np.ndarray | None, size: tuple[int, int], scale: float,
           uv: np.ndarray | None) -> np.ndarray:
    w, h = size
    if img is None:
        panel = np.full((h, w, 3), DROPPED_BGR, np.uint8)
        (tw, th), _ = cv2.getTextSize("frame dropped", cv2.FONT_HERSHEY_SIMPLEX, 1.0, 2)
        cv2.putText(panel, "frame dropped", ((w - tw) // 2, (h + th) // 2),
                    cv2.FONT_HERSHEY_SIMPLEX, 1.0, TEXT_BGR, 2, cv2.LINE_AA)
        return panel
    panel = cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA) if scale != 1.0 else img
    if uv is not None:
        p = np.asarray(uv, dtype=float).reshape(2)
        if np.all(np.isfinite(p)):
            centre = (round(float(p[0]) * scale), round(float(p[1]) * scale))
            cv2.circle(panel, centre, max(round(14 * scale), 6), RING_BGR, 2, cv2.LINE_AA)
    return panel


def write_replay_clip(path: str | os.PathLike, left: FrameReader, right: FrameReader,
                      first_slot: int, last_slot: int, *, fps_out: float = 30.0,
                      ball_uv: dict[int, tuple[np.ndarray | None, np.ndarray | None]]
                      | None = None, title: str = "", progress: Progress | None = None,
                      cancelled: Cancelled | None = None) -> Path:
    """Write the frames ``first_slot .. last_slot`` of both cameras as an MP4 clip.

    Parameters
    ----------
    path : str or path-like
        The ``.mp4`` file to write (atomically: a temporary file, then a rename).
    left, right : FrameReader
    first_slot, last_slot : int
        Inclusive; one clip frame per slot, a slot a camera dropped drawn as a grey panel
        saying "frame dropped".
    fps_out : float
        Frame rate of the clip (30 plays a 340 fps rally about 11x slower).
    ball_uv : dict of int to (ndarray (2,) or None, ndarray (2,) or None), optional
        The ball per slot in each view's distorted pixels (full resolution), ringed.
    title : str
        Burned in at the top left, with the frame number.
    progress, cancelled : callable, optional

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    CourtsideError
        A bad slot range, a path that is not ``.mp4``, or OpenCV cannot write MP4 here
        (no ``mp4v`` encoder); nothing is written then.
    CancelledError
        When ``cancelled()`` says so; the previous file, if any, is left as it was.
    """
    from ..files.atomic import atomic_output

    target = Path(path)
    if target.suffix.lower() != ".mp4":
        raise CourtsideError(f"a replay clip is written as MP4: give a file name ending in "
                             f".mp4, not {target.name!r}")
    first, last = int(first_slot), int(last_slot)
    if last < first:
        raise CourtsideError(f"the clip's last frame ({last}) is before its first ({first})")
    if not (np.isfinite(fps_out) and fps_out > 0):
        raise CourtsideError(f"the clip's frame rate must be positive, got {fps_out}")
    (wl, hl), (wr, hr) = left.size, right.size
    scale = min(1.0, MAX_WIDTH_PX / float(wl + wr))
    sl = (round(wl * scale), round(hl * scale))
    sr = (round(wr * scale), round(hr * scale))
    width = sl[0] + sr[0]
    height = max(sl[1], sr[1])
    width += width % 2
    height += height % 2
    ball_uv = ball_uv or {}
    n = last - first + 1
    with atomic_output(target) as tmp:
        writer = cv2.VideoWriter(str(tmp), cv2.VideoWriter_fourcc(*"mp4v"), float(fps_out),
                                 (width, height))
        if not writer.isOpened():
            raise CourtsideError("OpenCV cannot write MP4 (mp4v) on this system, so the "
                                 "replay clip was not written; install an OpenCV build with "
                                 "FFmpeg (opencv-python from PyPI has it)")
        try:
            for k, slot in enumerate(range(first, last + 1)):
                check(cancelled)
                uv_l, uv_r = ball_uv.get(slot, (None, None))
                canvas = np.zeros((height, width, 3), np.uint8)
                pl = _panel(left.read(slot), sl, scale, uv_l)
                pr = _panel(right.read(slot), sr, scale, uv_r)
                canvas[:sl[1], :sl[0]] = pl
                canvas[:sr[1], sl[0]:sl[0] + sr[0]] = pr
                text = f"{title}  frame {slot}" if title else f"frame {slot}"
                cv2.putText(canvas, text, (12, 34), cv2.FONT_HERSHEY_SIMPLEX, 0.9, (0, 0, 0),
                            4, cv2.LINE_AA)
                cv2.putText(canvas, text, (12, 34), cv2.FONT_HERSHEY_SIMPLEX, 0.9, TEXT_BGR,
                            2, cv2.LINE_AA)
                writer.write(canvas)
                if k % 10 == 0:
                    report(progress, (k + 1) / n, f"writing the replay: frame {k + 1} of {n}")
        finally:
            writer.release()
        if tmp.stat().st_size == 0:
            raise CourtsideError(f"OpenCV wrote an empty clip for {target}; check the free "
                                 "space")
    report(progress, 1.0, f"replay clip written to {target}")
    return target
