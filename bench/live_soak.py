"""Live calling soak: ``courtside live --pace realtime --record DIR --record-minutes N`` for
``--minutes`` of wall time on a looping rendered match at 340 fps, 1280x720.

The match is :mod:`live_latency`'s (``--rallies`` rallies from the truth simulator, each
between the empty court, looped), handed over from memory as a capture card would. Every
``SAMPLE_S`` the memory of every process of the session (the one that started it, the two
detectors, the caller, the final analyses: the resident set, less what the frames held in
memory take, which is loaded once before the clock starts) is sampled. Reported: memory at
the start (after the first minute, once every process has warmed up) and at the end; the
calls made and how many were identical to ``courtside track``'s call of the same bounce;
the frames dropped; the recording's size on disk, and the share of the frames it holds.

Targets: memory growth from the first minute to the end <= 100 MB (the detectors hold the
frames, several GB, from before the start: growth is what counts); at most 0.1 frame dropped
per 1000 frame pairs; every final call identical to track's; the ring keeps the recording
within ``--record-minutes`` (plus the segment being written).

    .venv/bin/python bench/live_soak.py [--minutes 30] [--record-minutes 2] [--frames-dir D]
"""

from __future__ import annotations

import argparse
import io
import shutil
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import psutil

sys.path.insert(0, str(Path(__file__).resolve().parent))
from live_latency import FPS, TrackFrames, cached_match, compare_with_track, final_calls
from support.common import Bench
from support.installations import true_rig
from support.live_frames import MemoryMatch

from courtside.core.cli.live import run_session
from courtside.core.live.recording import SEGMENT_S
from courtside.core.live.session import LiveSession
from courtside.core.synth.installation import random_installation
from courtside.core.tracking.parallel import track_videos

SAMPLE_S = 30.0
"""How often the memory is sampled, s."""
WARM_S = 60.0
"""The start's memory is taken after this long (every process has warmed up by then)."""


def tree_memory(root: psutil.Process) -> dict[str, float]:
    """Unique set size (private memory) of ``root`` and each process below it, MB."""
    out = {}
    for p in [root, *root.children(recursive=True)]:
        try:
            mem = p.memory_full_info()
            out[f"{p.pid} {p.name()}"] = mem.uss / 1e6
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
    return out


def folder_size(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--record-minutes", type=float, default=2.0)
    ap.add_argument("--rallies", type=int, default=4)
    ap.add_argument("--seed", type=int, default=5000)
    ap.add_argument("--frames-dir", type=Path, default=None,
                    help="the rendered match, kept and reused (as live_latency.py's)")
    ap.add_argument("--record-dir", type=Path, default=None,
                    help="where to record (a new folder; a temporary one by default)")
    args = ap.parse_args()
    bench = Bench(__file__, args)
    inst = random_installation(np.random.default_rng(args.seed))
    rig = true_rig(inst)
    with tempfile.TemporaryDirectory(prefix="live-soak-") as tmp_name:
        tmp = Path(tmp_name)
        files, _info = cached_match(rig, args, tmp)
        names = [c.name for c in rig.cameras[:2]]
        loop_frames = MemoryMatch(files[names[0]], FPS).frames_per_loop
        loops = int(np.ceil(args.minutes * 60.0 * FPS / loop_frames))
        track = track_videos(rig, TrackFrames(files[names[0]], FPS),
                             TrackFrames(files[names[1]], FPS), FPS, offset=None,
                             serve_box="auto")
        print(f"{loops} loops of {loop_frames} frames ({loop_frames / FPS:.1f} s, "
              f"{len(track.bounces)} bounces by track)", flush=True)
        rec = args.record_dir or tmp / "recording"
        left = MemoryMatch(files[names[0]], FPS, loops=loops, name="left frames in memory")
        right = MemoryMatch(files[names[1]], FPS, loops=loops, name="right frames in memory")
        me = psutil.Process()
        samples: list[dict] = []
        stop = threading.Event()
        frames_mb = sum(np.load(f, mmap_mode="r").nbytes for f, _ in
                        dict.fromkeys(tuple(x) for x in files[names[0]])) / 1e6

        def sample(t0: float) -> None:
            while not stop.wait(SAMPLE_S):
                mem = tree_memory(me)
                disk = folder_size(rec) if rec.exists() else 0
                samples.append({"t_s": time.monotonic() - t0, "mb": mem,
                                "record_mb": disk / 1e6})
                total = sum(mem.values())
                print(f"  {samples[-1]['t_s']:6.0f} s: {total:8.0f} MB in "
                      f"{len(mem)} processes, recording {disk / 1e9:.2f} GB", flush=True)

        with LiveSession(rig, left, right, FPS, offset=None, pace="realtime", record=rec,
                         record_minutes=args.record_minutes) as session:
            session.start(timeout=600.0)
            t0 = time.monotonic()
            sampler = threading.Thread(target=sample, args=(t0,), daemon=True)
            sampler.start()
            summary = run_session(session, calls=None, out=io.StringIO(), err=sys.stderr)
            wall = time.monotonic() - t0
            stop.set()
        record_bytes = folder_size(rec)
        segments = max(len(list((rec / cam).glob("*.mkv*"))) for cam in ("left", "right"))
        if args.record_dir is None:
            shutil.rmtree(rec, ignore_errors=True)
    # the frames in memory (loaded before the clock) are in each detector's private memory
    start = next((s for s in samples if s["t_s"] >= WARM_S), samples[0] if samples else None)
    end = samples[-1] if samples else None
    start_mb = sum(start["mb"].values()) if start else float("nan")
    end_mb = sum(end["mb"].values()) if end else float("nan")
    growth = end_mb - start_mb
    finals = final_calls(summary.calls)
    cmp = compare_with_track(finals, track, loop_frames)
    got = sum(r[0] for r in summary.recording) if summary.recording else 0
    seen = got + (sum(r[1] for r in summary.recording) if summary.recording else 0)
    per_1000 = 1000.0 * sum(summary.dropped) / max(summary.paired, 1)
    ring_segments = int(np.ceil(args.record_minutes * 60.0 / SEGMENT_S)) + 1
    print(f"soak: {wall / 60:.1f} min, {summary.paired} frame pairs "
          f"({summary.paired / wall:.0f}/s), dropped {summary.dropped[0]}/{summary.dropped[1]}"
          f" ({per_1000:.3f} per 1000 pairs)")
    print(f"  memory {start_mb:.0f} MB at {start['t_s'] if start else 0:.0f} s, {end_mb:.0f} MB"
          f" at the end ({growth:+.0f} MB; the frames in memory: {frames_mb:.0f} MB a camera)")
    print(f"  calls: {len(summary.calls)} lines, {len(finals)} bounces; against track: "
          f"{cmp['same']} the same, {len(cmp['differ'])} differ, {cmp['extra']} live only, "
          f"{cmp['missing']} track only")
    print(f"  recording: {record_bytes / 1e9:.2f} GB on disk at the end (ring of "
          f"{args.record_minutes:g} min: {segments} segments a camera), "
          f"{100 * got / max(seen, 1):.1f}% of the frames recorded")
    bench.figure("samples", samples)
    bench.figure("summary", {"paired": summary.paired, "dropped": summary.dropped,
                             "calls": len(summary.calls), "bounces": len(finals),
                             "against_track": cmp, "wall_s": wall,
                             "recording": summary.recording, "record_bytes": record_bytes,
                             "warnings": list(summary.warnings)})
    bench.target("memory_growth_mb", "memory growth from the first minute to the end",
                 growth, "<=", 100.0, "MB")
    bench.target("dropped_per_1000", "frames dropped per 1000 frame pairs", per_1000, "<=",
                 0.1, "")
    bench.target("finals_differing", "final calls not identical to track's",
                 float(len(cmp["differ"]) + cmp["extra"] + cmp["missing"]), "<=", 0, "calls")
    bench.target("record_segments", "segments a camera on disk at the end (the ring keeps "
                 f"{args.record_minutes:g} min and the one being written)", float(segments),
                 "<=", ring_segments, "")
    return bench.finish()


if __name__ == "__main__":
    sys.exit(main())
