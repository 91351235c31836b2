"""Recording a live session: each camera's frames as they arrive, in segments of MJPG video
that the Review workspace and ``courtside track`` open, with their timestamps.

Layout of a record folder (``courtside live --record DIR``)::

    DIR/recording.json                 what was recorded (format, fps, cameras, segments)
    DIR/left/segment_000000.mkv        MJPG in Matroska: each frame's timestamp is its slot
    DIR/left/segment_000000.csv        slot,t_s: each frame's slot and arrival (s from slot 0)
    DIR/right/...

Segment ``k`` of either camera holds the slots ``[k * S, (k + 1) * S)``, ``S`` being
:data:`SEGMENT_S` of frames. The segment being written is named ``*.part`` and renamed when
it is complete, so a session that is killed leaves whole segments and one readable
``.part`` (Matroska needs no index at the end), never a broken ``.mkv``.

Each frame is compressed once (JPEG through OpenCV's libjpeg-turbo) and its bytes are
muxed as they are (PyAV), with the timestamp ``round((slot - first) * 1000 / fps)`` ms,
``first`` being the segment's first slot (in its ``COURTSIDE_FIRST_SLOT`` tag): a dropped
frame leaves a hole in the timestamps, and readers that number frames by their timestamps
(:class:`~courtside.core.tracking.frames.FrameStream`,
:class:`~courtside.core.review.frames.FrameReader`) number them as the session did.

Recording never holds up calling: a :class:`Recorder` takes the frames on a thread of its
own, skips a frame when the camera's detector is behind (``busy``) or its own queue is full,
and counts every frame it skips. With ``--pace asap`` it records every frame (the reader
waits for it). With ``keep_minutes`` it is a ring: the oldest segments are deleted once the
footage is longer. A disk that fills stops the recording with a warning; calling goes on.

:func:`extract_clip` cuts the slots around a bounce out of the segments (the compressed
frames copied, nothing decoded) into a pair of clips whose first frames share a slot, as
the Review workspace opens them.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import queue
import re
import shutil
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np

from ..errors import CourtsideError
from ..files.atomic import write_text_atomic
from ..progress import Cancelled, Progress, check, report

FORMAT = "courtside.recording/1"
CAMERAS = ("left", "right")
SEGMENT_S = 30.0
"""Footage per segment, s (the ring deletes whole segments)."""
JPEG_QUALITY = 90
"""JPEG quality of the recorded frames (about 120 kB a 1280x720 court frame)."""
QUEUE_S = 0.05
"""Footage that may wait for the recorder before frames are skipped, s (each frame waiting
holds its memory: 2.8 MB at 1280x720)."""
MAX_STRIDE = 16
"""The shared stride never records fewer than one slot in this many."""
STRIDE_CALM_S = 5.0
"""A stride is lowered again after this long without pressure, s."""
PRESSURE_SHARE = 0.01
"""Pressure: more frames than this share of a second's skipped in a second (the queue full,
the detector behind). A skip now and then (a hiccup of the machine) raises no stride."""
RESERVE_BYTES = 512 * 2**20
"""Free space left on the disk: below it the ring deletes, or the recording stops."""
RECORD_NICE = 19
"""The recorder's thread runs at the lowest priority there is: below the detectors, the
caller and the final analyses (nice 14), so that recording takes only time left over."""
MAX_FPS = 500.0
"""Matroska's timestamps are in milliseconds: above this rate two slots could share one."""
_TIME_BASE = Fraction(1, 1000)
FIRST_SLOT_TAG = "COURTSIDE_FIRST_SLOT"
"""The Matroska tag holding a segment's first slot: its timestamps count from that frame
(so that a reader's frame count, from the duration, is the slots the segment spans)."""
_SEGMENT = re.compile(r"segment_(\d{6})\.mkv(\.part)?$")


class RecordingError(CourtsideError):
    """A record folder that cannot be written, or a recording that cannot be read."""


def check_record_folder(folder: str | os.PathLike, fps: float) -> Path:
    """Create the record folder and prove it writable, before the session starts.

    Raises
    ------
    RecordingError
        It cannot be created or written, it already holds a recording, or ``fps`` is too
        high for the timestamps.
    """
    if fps >= MAX_FPS:
        raise RecordingError(f"recording at {fps:g} fps is not supported (the timestamps are "
                             f"in milliseconds); record below {MAX_FPS:g} fps")
    path = Path(folder)
    try:
        path.mkdir(parents=True, exist_ok=True)
        if (path / "recording.json").exists() or any(_segments(path / c) for c in CAMERAS):
            raise RecordingError(f"the record folder {path} already holds a recording; give "
                                 "an empty or new folder")
        for cam in CAMERAS:
            (path / cam).mkdir(exist_ok=True)
        probe = path / ".courtside-write-test"
        probe.write_bytes(b"ok")
        probe.unlink()
    except RecordingError:
        raise
    except OSError as exc:
        why = exc.strerror or str(exc)
        raise RecordingError(f"the record folder {path} cannot be written ({why}); give a "
                             "folder you can write to") from None
    return path


def write_manifest(folder: Path, fps: float, *, keep_minutes: float | None,
                   started: str, extra: dict | None = None,
                   segment_s: float = SEGMENT_S) -> None:
    """``recording.json``: what the folder holds (written atomically)."""
    doc = {"format": FORMAT, "fps": float(fps), "cameras": list(CAMERAS),
           "segment_s": float(segment_s), "keep_minutes": keep_minutes, "started": started,
           "jpeg_quality": JPEG_QUALITY, **(extra or {})}
    write_text_atomic(folder / "recording.json", json.dumps(doc, indent=2) + "\n")


def read_manifest(folder: str | os.PathLike) -> dict:
    """The manifest of a record folder.

    Raises
    ------
    RecordingError
        The folder holds no recording.
    """
    path = Path(folder) / "recording.json"
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise RecordingError(f"{Path(folder)} is not a courtside recording ({exc}); give the "
                             "folder passed to --record") from None
    if doc.get("format") != FORMAT:
        raise RecordingError(f"{path} is not a {FORMAT} manifest")
    return doc


def _segments(cam_dir: Path) -> list[tuple[int, Path]]:
    """``(index, video)`` of a camera's segments, oldest first (``.part`` included)."""
    if not cam_dir.is_dir():
        return []
    out = []
    for p in cam_dir.iterdir():
        m = _SEGMENT.match(p.name)
        if m:
            out.append((int(m.group(1)), p))
    return sorted(out)


def _timestamps_of(video: Path) -> Path:
    name = video.name.replace(".mkv", ".csv")
    return video.with_name(name)


def _is_full(exc: OSError) -> bool:
    return exc.errno in (errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC))


class _Segment:
    """One segment being written: the video and its timestamps, both ``.part``."""

    def __init__(self, cam_dir: Path, index: int, fps: float, size: tuple[int, int]) -> None:
        import av

        self.index = index
        self.video = cam_dir / f"segment_{index:06d}.mkv.part"
        self.stamps = _timestamps_of(self.video)
        self._out = av.open(str(self.video), "w", format="matroska")
        try:
            stream = self._out.add_stream("mjpeg", rate=Fraction(fps).limit_denominator(1000))
            stream.width, stream.height = int(size[0]), int(size[1])
            stream.pix_fmt = "yuvj420p"
            stream.time_base = _TIME_BASE
            self._stream = stream
            self._csv = open(self.stamps, "w", encoding="utf-8")
            self._csv.write("slot,t_s\n")
        except BaseException:
            self._out.close()
            raise
        self.fps = fps
        self.bytes = 0
        self.first_slot: int | None = None

    def write(self, slot: int, t_s: float, jpeg: bytes) -> None:
        import av

        if self.first_slot is None:         # (the header is written with the first frame)
            self.first_slot = int(slot)
            self._out.metadata[FIRST_SLOT_TAG] = str(slot)
        packet = av.Packet(jpeg)
        packet.stream = self._stream
        packet.time_base = _TIME_BASE
        packet.pts = packet.dts = round((slot - self.first_slot) * 1000.0 / self.fps)
        self._out.mux(packet)
        self._csv.write(f"{slot},{t_s:.6f}\n")
        self.bytes += len(jpeg)

    def close(self) -> None:
        """Finish both files and give them their final names."""
        try:
            self._out.close()
        finally:
            self._csv.close()
        for part in (self.video, self.stamps):
            os.replace(part, part.with_name(part.name[:-len(".part")]))

    def abandon(self) -> None:
        """After a write failed: close what can be closed, keep the ``.part`` files."""
        with contextlib.suppress(Exception):
            self._out.close()
        with contextlib.suppress(Exception):
            self._csv.close()


class Recorder:
    """One camera's recording, on a thread of its own (see the module).

    Parameters
    ----------
    folder : Path
        The record folder (:func:`check_record_folder`).
    camera : int
        0 (left) or 1 (right).
    fps : float
    size : (int, int)
        Width and height of the frames.
    start_at : float
        ``time.monotonic()`` of slot 0: the timestamps file's ``t_s`` is from there.
    keep_minutes : float, optional
        Footage kept (a ring); all of it when None.
    blocking : bool
        Wait for room instead of skipping frames (``--pace asap``).
    busy : callable, optional
        ``busy() -> bool``: the camera's detector is behind, skip this frame.
    reserve_bytes : int
        Free space kept on the disk.
    segment_s : float
        Footage per segment (as the manifest states it).
    stride : multiprocessing.Value of int, optional
        Shared by both cameras' recorders: only slots that are multiples of it are
        recorded. A recorder that has to skip frames (its queue full, its detector behind)
        raises it (:data:`PRESSURE_SHARE`), and lowers it again after :data:`STRIDE_CALM_S`
        without; both
        cameras then record the same slots, so that a challenge finds stereo pairs, not
        two unrelated sets of frames.

    Attributes
    ----------
    recorded, skipped : int
        Frames written, and frames not recorded (the stride, queue full, detector behind,
        stopped).
    bytes : int
        Compressed footage written.
    warning : str or None
        Why the recording stopped early (a full disk, a write error).
    """

    def __init__(self, folder: Path, camera: int, fps: float, size: tuple[int, int], *,
                 start_at: float, keep_minutes: float | None = None, blocking: bool = False,
                 busy: Callable[[], bool] | None = None,
                 reserve_bytes: int = RESERVE_BYTES, segment_s: float = SEGMENT_S,
                 stride=None) -> None:
        import av  # noqa: F401  (imported now: an import on the first frame holds the GIL)

        self.dir = Path(folder) / CAMERAS[camera]
        self.dir.mkdir(parents=True, exist_ok=True)
        self.fps, self.size, self.start_at = float(fps), tuple(size), float(start_at)
        self.segment_frames = max(round(segment_s * self.fps), 1)
        self.keep_segments = (None if keep_minutes is None else
                              max(int(np.ceil(keep_minutes * 60.0 / segment_s)), 1) + 1)
        self.blocking, self.busy = blocking, busy
        self.reserve_bytes = int(reserve_bytes)
        self.recorded = self.bytes = 0
        self._skipped_offered = self._skipped_taken = 0    # (one counter a thread)
        self.warning: str | None = None
        self._closed = False
        self._segment: _Segment | None = None
        self._queue: queue.Queue = queue.Queue(maxsize=max(round(QUEUE_S * self.fps), 2))
        self._stride = stride
        self._pressure = 0          # frames skipped under pressure since the last check
        self._calm_since = self._checked = 0.0
        self._thread = threading.Thread(target=self._run, name="live-recorder", daemon=True)
        self._thread.start()

    @property
    def stopped(self) -> bool:
        return self.warning is not None

    @property
    def skipped(self) -> int:
        return self._skipped_offered + self._skipped_taken

    def offer(self, slot: int, arrival: float, frame: np.ndarray) -> None:
        """Hand a frame over (it is never written to afterwards)."""
        if self.warning is not None or self._closed:
            self._skipped_offered += 1
            return
        if (not self.blocking and self._stride is not None
                and slot % max(self._stride.value, 1)):
            self._skipped_offered += 1
            return
        item = (int(slot), float(arrival), frame)
        if self.blocking:
            self._queue.put(item)
            return
        try:
            self._queue.put_nowait(item)
        except queue.Full:
            self._skipped_offered += 1
            self._pressure += 1

    def close(self) -> None:
        """Write what is waiting and finish the last segment."""
        self._closed = True
        while self._thread.is_alive():
            try:
                self._queue.put(None, timeout=0.5)
                break
            except queue.Full:
                continue
        self._thread.join()

    def _adapt_stride(self, now: float) -> None:
        """Raise the shared stride under pressure, lower it after a calm spell."""
        if self._stride is None or now - self._checked < 1.0:
            return
        self._checked = now
        with self._stride.get_lock():
            if self._pressure > PRESSURE_SHARE * self.fps:
                self._stride.value = min(self._stride.value + 1, MAX_STRIDE)
                self._calm_since = now
            elif now - self._calm_since >= STRIDE_CALM_S and self._stride.value > 1:
                self._stride.value -= 1
                self._calm_since = now
        self._pressure = 0

    # --- the thread ----------------------------------------------------------------
    def _run(self) -> None:
        import cv2

        with contextlib.suppress(OSError, AttributeError):   # this thread only (Linux)
            os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), RECORD_NICE)
        params = [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY]
        while True:
            item = self._queue.get()
            if item is None:
                break
            if self.warning is not None:
                self._skipped_taken += 1
                continue
            slot, arrival, frame = item
            self._adapt_stride(arrival)
            if not self.blocking and self.busy is not None and self.busy():
                self._skipped_taken += 1       # calling first: the detector is behind
                self._pressure += 1
                continue
            try:
                ok, buf = cv2.imencode(".jpg", frame, params)
                if not ok:
                    raise OSError("the frame could not be compressed")
                self._write(slot, arrival - self.start_at, buf.tobytes())
            except OSError as exc:
                self._fail(exc)
                self._skipped_taken += 1
            except Exception as exc:  # a bug or a library failure: stop recording only
                self._fail(OSError(repr(exc)))
                self._skipped_taken += 1
        if self._segment is not None:
            try:
                self._segment.close()
            except OSError as exc:
                self._fail(exc)
            self._segment = None

    def _write(self, slot: int, t_s: float, jpeg: bytes) -> None:
        index = slot // self.segment_frames
        if self._segment is None or self._segment.index != index:
            if self._segment is not None:
                done, self._segment = self._segment, None
                done.close()
            self._make_room(index)
            self._segment = _Segment(self.dir, index, self.fps, self.size)
        self._segment.write(slot, t_s, jpeg)
        self.recorded += 1
        self.bytes += len(jpeg)
        if self.recorded % max(round(self.fps), 1) == 0:
            self._make_room(index)

    def _make_room(self, current: int) -> None:
        """The ring: delete segments beyond ``keep_minutes``; on a disk short of space,
        delete the oldest (with a ring) or stop."""
        old = [(k, p) for k, p in _segments(self.dir) if k != current]
        if self.keep_segments is not None:
            while old and current - old[0][0] >= self.keep_segments:
                _delete_segment(old.pop(0)[1])
        while shutil.disk_usage(self.dir).free < self.reserve_bytes:
            if self.keep_segments is None or not old:
                raise OSError(errno.ENOSPC, "the disk is almost full")
            _delete_segment(old.pop(0)[1])

    def _fail(self, exc: OSError) -> None:
        if self._segment is not None:
            self._segment.abandon()
            self._segment = None
        where = self.dir.parent
        if _is_full(exc):
            self.warning = (f"the disk holding {where} is full: recording stopped, calling "
                            "goes on; free some space, or keep fewer minutes of recording "
                            "(--record-minutes, the Live workspace's 'keep')")
        else:
            self.warning = (f"recording to {where} failed ({exc.strerror or exc}): recording "
                            "stopped, calling goes on")


def _delete_segment(video: Path) -> None:
    for p in (video, _timestamps_of(video)):
        with contextlib.suppress(FileNotFoundError):
            p.unlink()


# --- reading ---------------------------------------------------------------------------
def _packets(video: Path, fps: float) -> Iterator[tuple[int, bytes]]:
    """``(slot, JPEG bytes)`` of a segment, from its timestamps (no decoding)."""
    import av

    if not video.exists() and video.name.endswith(".part"):
        video = video.with_name(video.name[:-len(".part")])   # finished meanwhile
    if not video.exists():
        return      # deleted by the ring meanwhile: its frames are no longer recorded
    try:
        container = av.open(str(video))
    except (OSError, av.error.FFmpegError) as exc:
        raise RecordingError(f"{video} cannot be read ({exc}); the recording is damaged "
                             "there: the other segments can still be reviewed") from None
    with container:
        tags = {k.upper(): v for k, v in container.metadata.items()}
        try:
            base = int(tags.get(FIRST_SLOT_TAG, "0"))
        except ValueError:
            raise RecordingError(f"{video} is not a courtside recording's segment (its "
                                 f"{FIRST_SLOT_TAG} tag is not a number)") from None
        stream = container.streams.video[0]
        try:
            for packet in container.demux(stream):
                if packet.pts is None or packet.size == 0:
                    continue
                yield (base + round(float(packet.pts * packet.time_base) * fps),
                       bytes(packet))
        except av.error.FFmpegError:
            return      # a .part cut short by a crash: what was written before is kept


@dataclass(frozen=True)
class Clip:
    """Two cameras' clip cut from a recording.

    Attributes
    ----------
    left, right : Path
        The clips (MJPG in Matroska); their frame 0 is the recording's slot ``first_slot``.
    first_slot : int
    frames : int
        Slots the clips span.
    """

    left: Path
    right: Path
    first_slot: int
    frames: int


def recorded_slots(folder: str | os.PathLike) -> tuple[int, int] | None:
    """The first and last slot the left camera's recording still holds, or None."""
    doc = read_manifest(folder)
    segs = _segments(Path(folder) / "left")
    if not segs:
        return None
    first = next((s for s, _ in _packets(segs[0][1], doc["fps"])), None)
    last = None
    for s, _ in _packets(segs[-1][1], doc["fps"]):
        last = s
    return None if first is None or last is None else (first, last)


def extract_clip(folder: str | os.PathLike, first_slot: int, last_slot: int,
                 out_dir: str | os.PathLike, *, progress: Progress | None = None,
                 cancelled: Cancelled | None = None) -> Clip:
    """Copy the slots ``[first_slot, last_slot]`` of both cameras out of a recording.

    The clips start at the first slot both cameras hold, so that their frame numbers are
    the same instant's (as two videos started together); frames are copied, not decoded.

    Raises
    ------
    RecordingError
        The folder is no recording, or the slots are no longer (or not yet) recorded by
        both cameras.
    """
    folder = Path(folder)
    doc = read_manifest(folder)
    fps = float(doc["fps"])
    per_segment = max(round(float(doc["segment_s"]) * fps), 1)
    per_cam: list[list[tuple[int, bytes]]] = []
    for k, cam in enumerate(CAMERAS):
        got: list[tuple[int, bytes]] = []
        for index, video in _segments(folder / cam):
            lo = index * per_segment
            hi = lo + per_segment
            if hi <= first_slot or lo > last_slot:
                continue
            check(cancelled)
            got += [(s, b) for s, b in _packets(video, fps) if first_slot <= s <= last_slot]
        report(progress, 0.4 * (k + 1), f"reading the {cam} camera's recording")
        per_cam.append(got)
    common = sorted({s for s, _ in per_cam[0]} & {s for s, _ in per_cam[1]})
    if not common:
        raise RecordingError(
            f"the recording in {folder} holds no frame of both cameras between slots "
            f"{first_slot} and {last_slot} (deleted by the ring, or not recorded)")
    start = common[0]
    import cv2

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for cam, got in zip(CAMERAS, per_cam, strict=True):
        first = cv2.imdecode(np.frombuffer(got[0][1], np.uint8), cv2.IMREAD_COLOR)
        if first is None:
            raise RecordingError(f"the {cam} camera's recording in {folder} holds a frame "
                                 "that is not a JPEG; the recording is damaged")
        seg = _Segment(out, 0, fps, (first.shape[1], first.shape[0]))
        try:
            for s, b in got:
                if s >= start:
                    seg.write(s - start, (s - start) / fps, b)
        except BaseException:
            seg.abandon()
            raise
        seg.close()
        final = out / f"{cam}.mkv"
        os.replace(out / "segment_000000.mkv", final)
        os.replace(out / "segment_000000.csv", out / f"{cam}.csv")
        paths.append(final)
    report(progress, 1.0, "clip ready")
    span = max(s for s, _ in per_cam[0] + per_cam[1]) - start + 1
    return Clip(paths[0], paths[1], start, span)

