"""The review demo: one rendered rally with a bounce a few millimetres outside a line.

:func:`review_demo` renders (once, then from the cache) a groundstroke seen by the
courtside rig (:func:`courtside.core.synth.rally.courtside_rig`, 1280x720 at 340 fps), flown by
the truth simulator (not the model the tracker fits) and aimed with
:func:`courtside.core.synth.aiming.aim` so that the ball's contact footprint (every patch
from the first touch to the lift-off) lands ``DEMO_MARGIN_M`` outside the near baseline (a
close call: OUT by a few mm). It writes the
frames as two image folders, the rig, the track the tracking engine makes of those frames,
and the bounce's ground truth. The rally is short (from ``LEAD_S`` before the bounce to
``TAIL_S`` after) so the first build takes seconds, not minutes.

The cache entry ``review-demo-v<DATA_VERSION>/`` under the courtside cache root
(:func:`.cache.default_cache_dir`) is complete or absent: it is built in a temporary
folder beside it and renamed into place when complete.
"""

from __future__ import annotations

import itertools
import json
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..court.model import HALF_LENGTH_M
from ..errors import CourtsideError
from ..progress import Cancelled, Progress, check, report, sub_progress
from .cache import build_lock, default_cache_dir, remove_stale_temps, remove_tree

DATA_VERSION = 4  # raise when the track changes (tracker, detector): old caches are rebuilt
FPS = 340.0
DEMO_MARGIN_M = -0.004     # the footprint's edge 4 mm beyond the outside edge of the line
LEAD_S = 0.3               # rally start before the bounce
TAIL_S = 0.2               # rally end after the bounce
SEED = 5
_FILES = ("rig.json", "track.json", "truth.json", "manifest.json")


@dataclass(frozen=True)
class ReviewDemo:
    """Where the review demo's files are.

    Attributes
    ----------
    rig_path : Path
        ``courtside.rig/1``, in the court frame.
    left_dir, right_dir : Path
        The frames of each camera, ``00000.png`` ... (file numbers are the frame slots).
    track_path : Path
        ``courtside.track/1`` made by the tracking engine from those frames.
    truth_path : Path
        The bounce's ground truth (``courtside.review-demo-truth/1``): its time, contact
        point, incoming velocity, footprint radius, the deciding line and the true margin.
    true_margin_mm : float
        The true signed margin of the bounce, mm (negative: OUT).
    """

    rig_path: Path
    left_dir: Path
    right_dir: Path
    track_path: Path
    truth_path: Path
    true_margin_mm: float


def demo_from(folder: Path) -> ReviewDemo | None:
    """The demo in ``folder`` when it is complete, else None."""
    try:
        truth = json.loads((folder / "truth.json").read_text(encoding="utf-8"))
        manifest = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
        margin_mm = float(truth["true_margin_m"]) * 1000.0
        n = int(manifest["frames"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if not all((folder / f).is_file() for f in _FILES):
        return None
    for side in ("left", "right"):
        if not ((folder / side / "00000.png").is_file()
                and (folder / side / f"{n - 1:05d}.png").is_file()):
            return None
    return ReviewDemo(folder / "rig.json", folder / "left", folder / "right",
                      folder / "track.json", folder / "truth.json", margin_mm)


def _aimed_shot():
    """The demo's shot, from ``LEAD_S`` before the bounce to ``TAIL_S`` after, flown and
    bounced by the truth simulator (:mod:`courtside.core.synth.ball_truth`: the ball slides
    a few centimetres while on the court), and the bounce's true largest patch radius,
    margin and deciding line."""
    from ..synth.aiming import aim
    from ..synth.ball_truth import simulate_true_shot, true_footprint_margin

    def truth(p, v, w, duration):
        return simulate_true_shot(p, v, w, duration, n_bounces_max=1)

    p0 = np.array([10.5, 1.2, 1.0])        # a groundstroke from the far baseline
    speed = 27.0
    y_target = -0.8
    d = np.array([-HALF_LENGTH_M, y_target]) - p0[:2]
    horiz = np.array([d[0], d[1], 0.0]) / np.linalg.norm(d)
    spin = 150.0 * np.cross(horiz, [0.0, 0.0, 1.0])   # backspin: w x v points up (a slice)
    x_target = -HALF_LENGTH_M - 0.02 + DEMO_MARGIN_M
    for _ in range(4):   # the footprint (its skid, its patches) depends on the landing
        shot, _miss = aim(p0, speed, spin, np.array([x_target, y_target]), simulate=truth)
        margin, _, _ = true_footprint_margin(shot)
        x_target -= margin - DEMO_MARGIN_M    # x grows into the court at the near baseline
    b = shot.bounces[0]
    t0 = b.t - LEAD_S
    short = simulate_true_shot(shot.positions(np.array([t0]))[0],
                               shot.velocities(np.array([t0]))[0],
                               shot.angular_velocities(np.array([t0]))[0], LEAD_S + TAIL_S,
                               n_bounces_max=1)
    margin, line, r = true_footprint_margin(short)
    return short, r, margin, line


def _build(folder: Path, progress: Progress | None, cancelled: Cancelled | None) -> None:
    from ..files.json_writing import write_json
    from ..io import save_rig
    from ..io.track_file import save_track
    from ..synth.rally import RallyRenderer, courtside_rig
    from ..tracking.frames import FrameStream
    from ..tracking.pipeline import track_frames

    report(progress, 0.0, "aiming the demo rally")
    shot, r, margin, line = _aimed_shot()
    rig = courtside_rig()
    check(cancelled)
    rend = RallyRenderer(rig, shot, fps=FPS, seed=SEED)
    render_p = sub_progress(progress, 0.05, 0.6)
    n = rend.write(folder, progress=render_p)   # writes <folder>/left, right, ground_truth
    check(cancelled)
    save_rig(folder / "rig.json", rig)
    # Track the frames as rendered again in memory: the rendering is deterministic and PNG
    # lossless, so they are the written frames, without decoding 2 x 170 PNGs (~7 s).
    # The check below makes sure of it.
    stream_l, stream_r = itertools.tee(rend.frames(), 2)
    first: dict[str, np.ndarray] = {}

    def camera(stream, name):
        for frames, tr in stream:
            if tr.frame == 0:
                first[name] = frames[name]
            yield tr.frame, frames[name]

    track = track_frames(rig, camera(stream_l, "left"), camera(stream_r, "right"), FPS,
                         n_frames=n, progress=sub_progress(progress, 0.6, 0.98),
                         cancelled=cancelled)
    for name, img in first.items():
        (_, written), = itertools.islice(FrameStream(folder / name), 1)
        if not np.array_equal(written, img):
            raise CourtsideError(f"the review demo's {name} frames on disk differ from the "
                                 "rendered ones; build the demo again (refresh)")
    save_track(folder / "track.json", track)
    b = shot.bounces[0]
    write_json(folder / "truth.json", {
        "format": "courtside.review-demo-truth/1", "fps": FPS,
        "bounce": {"t": b.t, "frame": b.t * FPS, "xy": [float(v) for v in b.xy],
                   "xy_end": [float(v) for v in b.xy_end], "t_end": b.t_end,
                   "v_in": [float(v) for v in b.v_in]},
        "contact_radius_m": r, "line": line, "call": "IN" if margin >= 0 else "OUT",
        "true_margin_m": margin})
    write_json(folder / "manifest.json", {"format": "courtside.review-demo/1",
                                          "data_version": DATA_VERSION, "frames": n})


def review_demo(cache_dir: Path | None = None, *, refresh: bool = False,
                progress: Progress | None = None,
                cancelled: Cancelled | None = None) -> ReviewDemo:
    """The review demo's files, rendered and tracked on the first call, then cached.

    Parameters
    ----------
    cache_dir : Path, optional
        The cache root (default :func:`.cache.default_cache_dir`); the demo goes to
        ``review-demo-v1/`` in it.
    refresh : bool
        Build it again even when the cache holds it.
    progress : callable, optional
        ``progress(fraction, message)``.
    cancelled : callable, optional
        ``cancelled() -> bool``, checked between the stages and while tracking; nothing
        is left in the cache when it says so.

    Returns
    -------
    ReviewDemo

    Raises
    ------
    CancelledError
        When ``cancelled()`` says so.
    CourtsideError
        When the cache folder cannot be written.
    """
    root = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    final = root / f"review-demo-v{DATA_VERSION}"
    if not refresh:
        demo = demo_from(final)
        if demo is not None:
            report(progress, 1.0, "review demo loaded from the cache")
            return demo
    try:
        with build_lock(root, final.name):
            if not refresh:          # built by another process while this one waited
                demo = demo_from(final)
                if demo is not None:
                    report(progress, 1.0, "review demo loaded from the cache")
                    return demo
            return _build_into(root, final, progress, cancelled)
    except OSError as exc:
        raise CourtsideError(f"cannot write the review demo into {root}: "
                             f"{exc.strerror or exc}; check that the cache folder is "
                             "writable") from exc


def _build_into(root: Path, final: Path, progress: Progress | None,
                cancelled: Cancelled | None) -> ReviewDemo:
    check(cancelled)
    try:
        root.mkdir(parents=True, exist_ok=True)
        remove_stale_temps(root, ".review-demo-")
        tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.", suffix=".tmp", dir=root))
    except OSError as exc:
        raise CourtsideError(f"cannot write the review demo into {root}: "
                             f"{exc.strerror or exc}; check that the cache folder is "
                             "writable") from exc
    try:
        _build(tmp, progress, cancelled)
        if final.exists():
            trash = Path(tempfile.mkdtemp(prefix=".review-demo-trash-", suffix=".tmp",
                                          dir=root))
            os.replace(final, trash / final.name)
            shutil.rmtree(trash, ignore_errors=True)
        try:
            os.replace(tmp, final)
        except OSError:
            if demo_from(final) is None:   # not another run's finished copy
                raise
    except OSError as exc:
        raise CourtsideError(f"cannot write the review demo into {final}: "
                             f"{exc.strerror or exc}; check the free space and "
                             "permissions") from exc
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    demo = demo_from(final)
    if demo is None:
        raise CourtsideError(f"the review demo in {final} is incomplete after building it; "
                             "check the free space and build it again (refresh)")
    remove_earlier_versions(root)
    report(progress, 1.0, "review demo built")
    return demo


def remove_earlier_versions(root: Path) -> None:
    """Delete the review demos of earlier :data:`DATA_VERSION` s in ``root`` (each some
    450 MB of frames no version of this program reads any more)."""
    for folder in root.glob("review-demo-v*"):
        version = folder.name.removeprefix("review-demo-v")
        if folder.is_dir() and version.isdigit() and int(version) < DATA_VERSION:
            remove_tree(folder, root)


__all__ = ["ReviewDemo", "remove_earlier_versions", "review_demo"]
