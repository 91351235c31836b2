"""Opening a review session: the rig, the two cameras' frames and a track, checked against
each other before anything is shown.

:func:`open_review` refuses inputs that cannot be reviewed (a rig not in the court frame,
frames of another size than the rig's cameras, a track that belongs to other videos) with
a :class:`~courtside.core.errors.CourtsideError` that says what to do, and lists what can be
reviewed but deserves a note (videos of different lengths, dropped frames, a track without
a bounce) in ``ReviewInputs.warnings``.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from pathlib import Path

from ..errors import CourtsideError, InputFileError
from ..geometry.rig import Rig
from ..progress import Cancelled, Progress, report, sub_progress
from ..tracking.pipeline import Track
from .frames import FrameReader

FPS_TOLERANCE = 0.01   # a track's fps may differ from the videos' stated fps by 1%
NO_BOUNCE = "no bounce in this track: nothing to review, the path is still shown"


@dataclass(frozen=True)
class ReviewInputs:
    """What a review session shows.

    Attributes
    ----------
    rig : Rig
        In the court frame; ``rig.cameras[0]`` is the left camera.
    left, right : FrameReader
        The frames of each camera, by slot (close them when the session ends).
    track : Track or None
    warnings : tuple of str
        What the official should know before trusting the view (not errors).
    """

    rig: Rig
    left: FrameReader
    right: FrameReader
    track: Track | None
    warnings: tuple[str, ...]

    def close(self) -> None:
        """Close both readers."""
        self.left.close()
        self.right.close()


def _missing_slots(reader: FrameReader, upto: int) -> int:
    return upto + 1 - int(((reader.slots >= 0) & (reader.slots <= upto)).sum())


def _check_track(track: Track, left: FrameReader, right: FrameReader) -> list[str]:
    last = max(left.last_slot, right.last_slot)
    frames = [p.frame for p in track.points] + [g.last_frame for g in track.gaps]
    if frames and max(frames) > last:
        raise CourtsideError(
            f"the track file does not match the videos: it has frame {max(frames)} but the "
            f"videos end at frame {last}; open the track made from these videos (and the "
            "same frame offset), or track them again")
    for side, reader in (("left", left), ("right", right)):
        if reader.fps is not None and abs(track.fps - reader.fps) > FPS_TOLERANCE * reader.fps:
            raise CourtsideError(
                f"the track file does not match the videos: the track is at {track.fps:g} "
                f"fps, the {side} video at {reader.fps:g} fps; open the track made from "
                "these videos, or track them again")
    return [] if track.bounces else [NO_BOUNCE]


def open_review(rig: Rig | str | Path, left: str | Path, right: str | Path,
                track: Track | str | Path | None = None, *, offset: int = 0,
                progress: Progress | None = None,
                cancelled: Cancelled | None = None) -> ReviewInputs:
    """Open and cross-check the inputs of a stereo review.

    Parameters
    ----------
    rig : Rig, str or Path
        A rig registered to the court, or its ``courtside.rig/1`` file.
    left, right : str or Path
        Each camera's video file or folder of frames.
    track : Track, str or Path, optional
        The track of these videos, or its ``courtside.track/1`` file.
    offset : int
        Frames skipped at the start of both sources (as given to tracking).
    progress : callable, optional
        ``progress(fraction, message)`` while the videos are indexed.
    cancelled : callable, optional
        ``cancelled() -> bool``.

    Returns
    -------
    ReviewInputs

    Raises
    ------
    InputFileError
        A file is missing or unreadable (``ImageError`` for a corrupt video,
        ``FormatError`` for a malformed rig or track).
    CourtsideError
        The rig is not in the court frame, the frames are not of the rig's image size, or
        the track does not match the videos (frames beyond their end, another fps).
    CancelledError
        When ``cancelled()`` says so.
    """
    from ..io import load_rig
    from ..io.track_file import load_track

    if not isinstance(rig, Rig):
        rig = load_rig(rig)
    if rig.frame != "court":
        raise CourtsideError(f"the rig is in the {rig.frame!r} frame, not the court's: run "
                             "`courtside register-court` on it first, then open the "
                             "registered rig")
    if len(rig.cameras) < 2:
        raise CourtsideError("a stereo review needs a rig of two cameras")
    if track is not None and not isinstance(track, Track):
        track = load_track(track)
    for name, src in (("left", left), ("right", right)):
        if not Path(src).exists():
            raise InputFileError(f"the {name} video {src} does not exist; check the path")
    readers: list[FrameReader] = []
    try:
        for k, src in enumerate((left, right)):
            readers.append(FrameReader(src, offset=offset,
                                       progress=sub_progress(progress, 0.5 * k, 0.5 * k + 0.5),
                                       cancelled=cancelled))
        lr, rr = readers
        warnings: list[str] = []
        for side, reader, pc in (("left", lr, rig.cameras[0]), ("right", rr, rig.cameras[1])):
            if tuple(reader.size) != tuple(pc.camera.image_size):
                w, h = reader.size
                cw, ch = pc.camera.image_size
                raise CourtsideError(
                    f"the {side} frames are {w}x{h} but the rig's {pc.name} camera was "
                    f"calibrated at {cw}x{ch}; give the videos this rig was calibrated for "
                    "(or the rig of these cameras)")
        if lr.last_slot != rr.last_slot:
            warnings.append(f"the videos differ in length: the left ends at frame "
                            f"{lr.last_slot}, the right at frame {rr.last_slot}; past the "
                            "shorter one only one view is shown")
        if lr.fps is not None and rr.fps is not None and \
                abs(lr.fps - rr.fps) > FPS_TOLERANCE * max(lr.fps, rr.fps):
            warnings.append(f"the videos state different frame rates ({lr.fps:g} and "
                            f"{rr.fps:g} fps); check that they are the same rally")
        for side, reader in (("left", lr), ("right", rr)):
            missing = _missing_slots(reader, reader.last_slot)
            if missing:
                warnings.append(f"the {side} camera dropped {missing} frame(s); those frames "
                                "are shown as dropped and are gaps in the track")
        if track is not None:
            warnings += _check_track(track, lr, rr)
    except BaseException:
        for r in readers:
            with contextlib.suppress(Exception):
                r.close()
        raise
    report(progress, 1.0, "review session opened")
    return ReviewInputs(rig, lr, rr, track, tuple(warnings))
