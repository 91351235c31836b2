"""``courtside track``: the ball in two videos, and its bounces called."""

from __future__ import annotations

import argparse
import math
import sys

from ..errors import CourtsideError
from ..io.rig_file import load_rig
from ..io.track_file import save_track
from ..tracking.frames import FrameStream
from ..tracking.parallel import track_videos
from .progress_bar import ProgressBar


def parse_offset(text: str) -> float | None:
    """``--offset``: ``auto`` (None) or a finite number of frames."""
    if text.strip().lower() == "auto":
        return None
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected 'auto' or a number of frames, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"the offset must be finite, got {text!r}")
    return value


def cmd_track(args) -> int:
    rig = load_rig(args.rig)
    left = FrameStream(args.left)
    right = FrameStream(args.right)
    if left.size != rig.cameras[0].camera.image_size or \
            right.size != rig.cameras[1].camera.image_size:
        raise CourtsideError(
            f"the videos are {left.size[0]}x{left.size[1]} and {right.size[0]}x"
            f"{right.size[1]}, the rig's cameras {rig.cameras[0].camera.image_size} and "
            f"{rig.cameras[1].camera.image_size}; use the rig of these cameras")
    for s, name in ((left, "left"), (right, "right")):
        if s.fps is not None and abs(s.fps - args.fps) > 0.01 * args.fps:
            sys.stderr.write(f"courtside: warning: the {name} video says {s.fps:g} fps, "
                             f"tracking at --fps {args.fps:g}\n")
    bar = ProgressBar("tracking")
    n = min(len(left), len(right)) or None
    track = track_videos(rig, args.left, args.right, args.fps, offset=args.offset, n_frames=n,
                         line_set=args.court, serve_box=args.serve_box, progress=bar)
    bar.close()
    for w in track.warnings:
        sys.stderr.write(f"courtside: warning: {w}\n")
    print(f"{len(track.points)} 3D points over {track.frames} frame pairs, "
          f"{len(track.gaps)} gaps")
    if track.sync is not None:
        sy = track.sync
        told = (f"estimated from the ball, +- {sy.offset_3sigma_frames:.3f} (3 sigma)"
                if sy.method == "estimated" else "given")
        print(f"  camera offset {sy.offset_frames:+.3f} frames ({told})")
    for g in track.gaps:
        print(f"  gap frames {g.first_frame}-{g.last_frame}: {g.reason}")
    for b in track.bounces:
        print(f"  bounce at t={b.t:.4f} s, ({b.xy[0]:.3f}, {b.xy[1]:.3f}) m: {b.call.call} "
              f"by {1000 * b.call.margin_m:+.1f} mm from {b.call.line} "
              f"(sigma {1000 * b.call.sigma_m:.1f} mm, confidence {b.call.confidence:.3f})")
    save_track(args.out, track)
    print(f"wrote {args.out}")
    return 0


def add_parser(sub) -> None:
    q = sub.add_parser("track", help="track the ball in two synchronized videos and call "
                       "its bounces")
    q.add_argument("--rig", required=True, metavar="RIG.json",
                   help="a rig registered to the court")
    q.add_argument("--left", required=True, metavar="VIDEO_OR_DIR")
    q.add_argument("--right", required=True, metavar="VIDEO_OR_DIR")
    q.add_argument("--fps", required=True, type=float)
    q.add_argument("--offset", type=parse_offset, default=None, metavar="auto|FRAMES",
                   help="the right camera's frame i + FRAMES shows the instant of the left "
                   "camera's frame i (fractional when the cameras are not genlocked, "
                   "negative when the right one started later); 'auto' (the default) "
                   "estimates it from the ball")
    q.add_argument("--court", choices=("singles", "doubles"), default="singles")
    q.add_argument("--serve-box", choices=("near_left", "near_right", "far_left", "far_right",
                                            "auto"),
                   default=None, help="the rally starts with a serve: call its first bounce "
                   "against this service box; 'auto' calls the first bounce of every rally "
                   "whose flight was a serve (struck high and fast from behind a baseline) "
                   "against the box across the centre mark from the server")
    q.add_argument("--out", required=True, metavar="TRACK.json")
    q.set_defaults(func=cmd_track)
