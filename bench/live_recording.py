"""Live recording: ``courtside live --record`` on rendered rallies at 340 fps, 1280x720, and
each bounce challenged as the Live workspace challenges it, against the live final call.

The match is :mod:`live_latency`'s (``--rallies`` rallies from the truth simulator, the empty
court between them), handed over from memory. The session runs with ``--pace asap`` (every
frame recorded: on a 2-core machine, recording at 340 fps in real time keeps only part of
the frames, see ``live_soak.py``); then, for every final call, the clip around the bounce is
cut out of the recording (:func:`courtside.core.live.recording.extract_clip`, 2 s before and
1.5 s after, as Challenge does) and opened as the Review workspace opens it
(:func:`courtside.app.review.workspace.load_review`: the ball found and tracked again from
the recorded, JPEG-compressed frames). Reported: each bounce's live final call beside the
review's of the clip, the time to cut and to open each clip, and the recording's size.

Targets: every challenged bounce reviewed with the same call on the same line; the review's
margin within 2 mm of the live final margin (the recorded frames are JPEG, the live ones
were not).

    .venv/bin/python bench/live_recording.py [--rallies 4] [--frames-dir D]
"""

from __future__ import annotations

import argparse
import io
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from live_latency import FPS, cached_match, final_calls
from support.common import Bench
from support.installations import true_rig
from support.live_frames import MemoryMatch

from courtside.app.live.workspace import CLIP_AFTER_S, CLIP_BEFORE_S
from courtside.app.review.workspace import load_review
from courtside.core.cli.live import run_session
from courtside.core.io.rig_file import save_rig
from courtside.core.live.recording import extract_clip
from courtside.core.live.session import LiveSession
from courtside.core.synth.installation import random_installation


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rallies", type=int, default=4)
    ap.add_argument("--seed", type=int, default=5000)
    ap.add_argument("--frames-dir", type=Path, default=None,
                    help="the rendered match, kept and reused (as live_latency.py's)")
    args = ap.parse_args()
    bench = Bench(__file__, args)
    rig = true_rig(random_installation(np.random.default_rng(args.seed)))
    names = [c.name for c in rig.cameras[:2]]
    rows, same, margin_diff = [], 0, []
    with tempfile.TemporaryDirectory(prefix="live-rec-") as tmp_name:
        tmp = Path(tmp_name)
        files, _info = cached_match(rig, args, tmp)
        rec = tmp / "recording"
        left = MemoryMatch(files[names[0]], FPS, name="left frames in memory")
        right = MemoryMatch(files[names[1]], FPS, name="right frames in memory")
        with LiveSession(rig, left, right, FPS, offset=None, pace="asap",
                         record=rec) as session:
            session.start(timeout=600.0)
            summary = run_session(session, calls=None, out=io.StringIO(), err=sys.stderr)
        size = sum(p.stat().st_size for p in rec.rglob("*") if p.is_file())
        got = [r[0] for r in summary.recording]
        print(f"recorded {got[0]}/{got[1]} frames, {size / 1e9:.2f} GB "
              f"({size / max(sum(got), 1) / 1e3:.0f} kB a frame)", flush=True)
        rig_path = tmp / "rig.json"
        save_rig(rig_path, rig)
        finals = [c for c in final_calls(summary.calls).values() if c.call is not None]
        for c in sorted(finals, key=lambda c: c.frame):
            t0 = time.monotonic()
            clip = extract_clip(rec, max(c.frame - round(CLIP_BEFORE_S * FPS), 0),
                                c.frame + round(CLIP_AFTER_S * FPS), tmp / f"clip_{c.frame}")
            t_cut = time.monotonic() - t0
            inputs, _ = load_review(rig_path, clip.left, clip.right, fps=FPS,
                                    serve_box="auto")   # as Challenge does
            t_open = time.monotonic() - t0 - t_cut
            target = c.frame - clip.first_slot
            near = sorted(inputs.track.bounces, key=lambda b: abs(b.t * FPS - target))
            inputs.close()
            b = near[0] if near and abs(near[0].t * FPS - target) <= 3 else None
            ok = b is not None and (b.call.call, b.call.line) == (c.call.call, c.call.line)
            same += ok
            if ok:
                margin_diff.append(abs(b.call.margin_m - c.call.margin_m))
            rows.append({"frame": c.frame, "live": [c.call.call, c.call.line,
                                                    c.call.margin_m],
                         "review": None if b is None else [b.call.call, b.call.line,
                                                           b.call.margin_m],
                         "cut_s": t_cut, "open_s": t_open})
            rv = ("no bounce" if b is None else
                  f"{b.call.call} {b.call.line} {1000 * b.call.margin_m:+.1f} mm")
            print(f"  frame {c.frame:5d}: live {c.call.call} {c.call.line} "
                  f"{1000 * c.call.margin_m:+.1f} mm; review of the clip {rv} "
                  f"(cut {t_cut:.2f} s, opened and tracked in {t_open:.1f} s)", flush=True)
    worst = 1000 * max(margin_diff) if margin_diff else float("nan")
    print(f"{same} of {len(finals)} challenged bounces reviewed with the same call; margins "
          f"within {worst:.2f} mm")
    bench.figure("bounces", rows)
    bench.figure("recording", {"frames": got, "bytes": size})
    bench.target("differing", "challenged bounces not reviewed with the same call on the "
                 "same line", float(len(finals) - same), "<=", 0, "calls")
    bench.target("margin_diff_mm", "largest margin difference, review of the clip against "
                 "the live final call", worst, "<=", 2.0, "mm")
    return bench.finish()


if __name__ == "__main__":
    sys.exit(main())
