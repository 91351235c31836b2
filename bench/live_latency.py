"""Live calling latency: ``courtside live --pace realtime`` on rendered rallies at 340 fps,
1280x720, from frames in memory and from MJPG files, beside ``courtside track`` on the same
footage.

The match: ``--rallies`` rallies from the truth simulator (:mod:`support.truth_rallies`: a
serve or a groundstroke bouncing within 10 cm of a line, in a wind, the net and the players
in front of the ball where they are nearer a camera), filmed by the two genlocked cameras of
a random installation with the exact rig, each rally between ``LEAD_S`` of the empty court
(the players and the spare ball still there), played back to back and looped ``--loops``
times.

- **From memory** (what a capture card hands over): each detector process holds its
  camera's frames (:class:`support.live_frames.MemoryMatch`) and the session runs as
  ``courtside live`` runs it (:class:`courtside.core.live.session.LiveSession`, the calls
  relayed by :func:`courtside.core.cli.live.run_session`). Reported: the latency of the
  provisional and of the final calls (median, 95th percentile, max), the frames dropped,
  and every final call (after corrections) against ``courtside track``'s call of the same
  bounce (``track_videos`` on the same frames, ``--offset auto`` both).
- **From MJPG files**: the same match written as two MJPG AVI files, ``courtside live``
  run on them as a command; reported: the sustained frame pairs per second, the drops, the
  latencies, and where one frame's time goes (decoding and detection, each timed alone on
  one thread).

Targets (from memory): 0 frames dropped; provisional latency <= 150 ms at the 95th
percentile; every final call identical to track's (the same call on the same line).

    .venv/bin/python bench/live_latency.py [--rallies 4] [--loops 2] [--skip-mjpg]
"""

from __future__ import annotations

import argparse
import io
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from support.common import Bench
from support.installations import true_rig
from support.live_frames import MemoryMatch
from support.truth_rallies import truth_rally

from courtside.core.cli.live import run_session
from courtside.core.io.rig_file import save_rig
from courtside.core.live.session import LIVE_DETECTOR, LiveSession
from courtside.core.synth.installation import random_installation
from courtside.core.synth.rally import RallyRenderer
from courtside.core.tracking.detection import BallDetector
from courtside.core.tracking.parallel import track_videos

FPS = 340.0
LEAD_S = 0.3
"""The empty court rendered before and after each rally, s."""
IDLE_S = 2.0
"""The empty court between two rallies, s (rendered frames of it, cycled; between the
points of a match there are 20 s or more)."""
SAME_BOUNCE_S = 0.02


class TrackFrames(MemoryMatch):
    """The same frames for ``track_videos`` (a callable returning the frames alone)."""

    def __call__(self):
        return super().__call__()[1]


def render_match(rig, rallies: int, folder: Path) -> tuple[dict[str, list], list[dict]]:
    """Each rally with its lead-in and lead-out in one ``.npy`` per camera, and the empty
    court after it in another (cycled to :data:`IDLE_S`): the segments of each camera's
    match, ``(file, frames)``, and where each rally lies in it."""
    names = [c.name for c in rig.cameras[:2]]
    segments: dict[str, list] = {n: [] for n in names}
    info = []
    lead, idle = round(LEAD_S * FPS), round(IDLE_S * FPS)
    start = 0
    for k in range(rallies):
        rally = truth_rally(np.random.default_rng(9000 + k), k)
        rend = RallyRenderer(rig, rally.shot, fps=FPS, seed=k, occlusion=True)
        frames: dict[str, list[np.ndarray]] = {n: [] for n in names}
        empty: dict[str, list[np.ndarray]] = {n: [] for n in names}
        for imgs in rend.idle_frames(-lead, lead):
            for n in names:
                frames[n].append(imgs[n])
        for imgs, _ in rend.frames():
            for n in names:
                frames[n].append(imgs[n])
        for imgs in rend.idle_frames(rend.n_frames, 2 * lead):
            for n in names:
                (frames if len(frames[n]) < lead + rend.n_frames + lead
                 else empty)[n].append(imgs[n])
        for n in names:
            for what, data, count in (("rally", frames[n], len(frames[n])),
                                      ("idle", empty[n], idle)):
                path = folder / f"{n}_{k:02d}_{what}.npy"
                np.save(path, np.stack(data))
                segments[n].append((str(path), count))
        n_frames = len(frames[names[0]])
        info.append({"k": k, "line": rally.line, "first_slot": start, "frames": n_frames,
                     "t_bounce": start / FPS + LEAD_S + rally.shot.bounces[0].t
                     - rally.shot.t_start})
        start += n_frames + idle
    return segments, info


def cached_match(rig, args, tmp: Path) -> tuple[dict[str, list[str]], list[dict]]:
    """The rendered match, from ``--frames-dir`` when it holds this one already."""
    folder = args.frames_dir or tmp
    index = folder / "match.json"
    key = {"seed": args.seed, "rallies": args.rallies, "lead_s": LEAD_S, "idle_s": IDLE_S,
           "fps": FPS}
    if args.frames_dir is not None and index.exists():
        saved = json.loads(index.read_text())
        if saved.get("key") == key and all(Path(f).exists() for fs in saved["files"].values()
                                           for f, _ in fs):
            return saved["files"], saved["info"]
    folder.mkdir(parents=True, exist_ok=True)
    files, info = render_match(rig, args.rallies, folder)
    index.write_text(json.dumps({"key": key, "files": files, "info": info}))
    return files, info


def final_calls(calls) -> dict[int, object]:
    """The last word on each bounce: its final call (a correction or a confirmation), or
    the provisional one when no final came."""
    out: dict[int, object] = {}
    for c in calls:
        key = c.corrects if c.corrects is not None else c.frame
        if c.kind == "provisional":
            out.setdefault(key, c)
        else:
            out[key] = c
    return out


def compare_with_track(finals: dict[int, object], track, loop_frames: int) -> dict:
    """Each final live call against track's call of the same bounce (by time, modulo the
    loop)."""
    same, differ, extra, margin_diff = 0, [], 0, []
    for c in finals.values():
        if c.call is None:
            continue
        t = (c.frame % loop_frames) / FPS
        near = [b for b in track.bounces if abs(b.t - t) <= SAME_BOUNCE_S + 0.5 / FPS]
        if not near:
            extra += 1
            continue
        b = near[0]
        if (b.call.call, b.call.line) == (c.call.call, c.call.line):
            same += 1
            margin_diff.append(abs(b.call.margin_m - c.call.margin_m))
        else:
            differ.append({"frame": c.frame, "live": [c.call.call, c.call.line],
                           "track": [b.call.call, b.call.line]})
    loops = max(1, round(max((c.frame for c in finals.values()), default=0) / loop_frames))
    missing = max(len(track.bounces) * loops - same - len(differ), 0)
    return {"same": same, "differ": differ, "extra": extra, "missing": missing,
            "margin_diff_max_mm": 1000 * max(margin_diff) if margin_diff else float("nan")}


def _pct(values, q) -> float:
    return float(np.percentile(values, q)) if len(values) else float("nan")


def latency_figures(calls, kind: str) -> dict:
    lat = np.array([c.latency_s for c in calls if c.kind == kind and np.isfinite(c.latency_s)])
    return {"n": int(lat.size), "median_ms": 1000 * _pct(lat, 50),
            "p95_ms": 1000 * _pct(lat, 95), "max_ms": 1000 * float(lat.max()) if lat.size
            else float("nan")}


def run_memory(rig, files, loops: int) -> dict:
    names = [c.name for c in rig.cameras[:2]]
    left = MemoryMatch(files[names[0]], FPS, loops=loops, name="left frames in memory")
    right = MemoryMatch(files[names[1]], FPS, loops=loops, name="right frames in memory")
    t0 = time.monotonic()
    with LiveSession(rig, left, right, FPS, offset=None, pace="realtime") as session:
        session.start(timeout=300.0)
        t_start = time.monotonic()
        summary = run_session(session, calls=None, out=io.StringIO(), err=io.StringIO())
    return {"summary": summary, "wall_s": time.monotonic() - t_start,
            "setup_s": t_start - t0}


def write_mjpg(segments: list, path: Path) -> int:
    """One camera's match (once) as an MJPG AVI file."""
    writer = None
    n = 0
    for f, count in segments:
        a = np.load(f, mmap_mode="r")
        for k in range(count):
            img = np.ascontiguousarray(a[k % len(a)])
            if writer is None:
                writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), FPS,
                                         (img.shape[1], img.shape[0]))
            writer.write(img)
            n += 1
    writer.release()
    return n


def run_mjpg(rig_path: Path, left: Path, right: Path, calls_path: Path) -> dict:
    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "courtside.core.cli.main", "live",
                           "--rig", str(rig_path), "--left", str(left), "--right", str(right),
                           "--fps", str(FPS), "--pace", "realtime", "--calls",
                           str(calls_path)], capture_output=True, text=True)
    wall = time.monotonic() - t0
    lines = [json.loads(s) for s in calls_path.read_text().splitlines()] \
        if calls_path.exists() else []
    return {"code": proc.returncode, "wall_s": wall, "stdout": proc.stdout,
            "stderr": proc.stderr, "lines": lines}


def time_per_frame(path: Path, frames: int = 300) -> dict:
    """Decoding and detection of one camera's MJPG frames, each timed alone, one thread
    (the live session's detector settings)."""
    cv2.setNumThreads(1)
    cap = cv2.VideoCapture(str(path))
    imgs, t0 = [], time.perf_counter()
    for _ in range(frames):
        ok, img = cap.read()
        if not ok:
            break
        imgs.append(img)
    decode = (time.perf_counter() - t0) / max(len(imgs), 1)
    cap.release()
    det = BallDetector(LIVE_DETECTOR, image_size=(imgs[0].shape[1], imgs[0].shape[0]))
    t0 = time.perf_counter()
    for i, img in enumerate(imgs):
        det.detect(img, i)
    detect = (time.perf_counter() - t0) / max(len(imgs), 1)
    return {"decode_ms": 1000 * decode, "detect_ms": 1000 * detect,
            "one_core_fps": 1.0 / (decode + detect)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rallies", type=int, default=4)
    ap.add_argument("--loops", type=int, default=2)
    ap.add_argument("--seed", type=int, default=5000)
    ap.add_argument("--skip-mjpg", action="store_true")
    ap.add_argument("--frames-dir", type=Path, default=None,
                    help="keep the rendered match here and reuse it on the next run (about "
                    "1.6 GB a rally per camera); by default it is rendered in a temporary "
                    "folder and removed")
    args = ap.parse_args()
    bench = Bench(__file__, args)
    inst = random_installation(np.random.default_rng(args.seed))
    rig = true_rig(inst)
    with tempfile.TemporaryDirectory(prefix="live-bench-") as tmp_name:
        tmp = Path(tmp_name)
        t0 = time.monotonic()
        files, info = cached_match(rig, args, tmp)
        loop_frames = MemoryMatch(files[rig.cameras[0].name], FPS).frames_per_loop
        print(f"rendered {args.rallies} rallies, {loop_frames} frames per camera "
              f"({time.monotonic() - t0:.0f} s)")
        names = [c.name for c in rig.cameras[:2]]
        track = track_videos(rig, TrackFrames(files[names[0]], FPS),
                             TrackFrames(files[names[1]], FPS), FPS, offset=None,
                             serve_box="auto")
        print("track: " + "; ".join(f"t={b.t:.4f} {b.call.call} {b.call.line} "
                                    f"{1000 * b.call.margin_m:+.1f} mm" for b in track.bounces))
        mem = run_memory(rig, files, args.loops)
        s = mem["summary"]
        prov, fin = latency_figures(s.calls, "provisional"), latency_figures(s.calls, "final")
        finals = final_calls(s.calls)
        cmp = compare_with_track(finals, track, loop_frames)
        print(f"from memory: {s.paired} frame pairs in {mem['wall_s']:.1f} s "
              f"({s.paired / mem['wall_s']:.0f}/s), dropped {s.dropped[0]}/{s.dropped[1]}")
        for c in s.calls:
            if c.call is not None:
                print(f"  {c.kind:11s} frame {c.frame:6d} {c.call.call:3s} {c.call.line:24s} "
                      f"{1000 * c.call.margin_m:+9.1f} mm  {1000 * c.latency_s:6.0f} ms"
                      + (f"  corrects {c.corrects}" if c.corrects is not None else "")
                      + ("" if c.changed else " (confirms)"))
            else:
                print(f"  withdrawn   frame {c.frame:6d}")
        print(f"  provisional latency median {prov['median_ms']:.0f} ms, p95 "
              f"{prov['p95_ms']:.0f} ms, max {prov['max_ms']:.0f} ms ({prov['n']} calls)")
        print(f"  final latency median {fin['median_ms']:.0f} ms, p95 {fin['p95_ms']:.0f} ms, "
              f"max {fin['max_ms']:.0f} ms ({fin['n']} calls)")
        print(f"  against track: {cmp['same']} the same, {len(cmp['differ'])} differ, "
              f"{cmp['extra']} live only, {cmp['missing']} track only; margins within "
              f"{cmp['margin_diff_max_mm']:.2f} mm")
        bench.figure("memory", {"provisional": prov, "final": fin, "dropped": s.dropped,
                                "paired": s.paired, "wall_s": mem["wall_s"],
                                "against_track": cmp, "warnings": list(s.warnings),
                                "rallies": info})
        bench.target("dropped", "frames dropped from memory (both cameras)",
                     float(sum(s.dropped)), "<=", 0, "frames")
        bench.target("provisional_p95_ms", "provisional call latency, 95th percentile",
                     prov["p95_ms"], "<=", 150, "ms")
        bench.target("finals_differing", "final calls not identical to track's (differing, "
                     "live only or track only)", float(len(cmp["differ"]) + cmp["extra"]
                                                       + cmp["missing"]), "<=", 0, "calls")
        if not args.skip_mjpg:
            paths = {n: tmp / f"{n}.avi" for n in names}
            for n in names:
                write_mjpg(files[n], paths[n])
            rig_path = tmp / "rig.json"
            save_rig(rig_path, rig)
            res = run_mjpg(rig_path, paths[names[0]], paths[names[1]], tmp / "calls.jsonl")
            where = time_per_frame(paths[names[0]])
            print(f"from MJPG: exit {res['code']}, {res['wall_s']:.1f} s for {loop_frames} "
                  f"frames ({loop_frames / res['wall_s']:.0f} frame pairs/s sustained), "
                  f"{len(res['lines'])} lines written")
            print("  " + res["stdout"].strip().replace("\n", "\n  "))
            print(f"  one frame: decode {where['decode_ms']:.2f} ms + detect "
                  f"{where['detect_ms']:.2f} ms on one core = {where['one_core_fps']:.0f} "
                  "fps per camera")
            bench.figure("mjpg", {"code": res["code"], "wall_s": res["wall_s"],
                                  "sustained_fps": loop_frames / res["wall_s"],
                                  "lines": res["lines"], "stdout": res["stdout"],
                                  "stderr": res["stderr"][-2000:], "per_frame": where})
    return bench.finish()


if __name__ == "__main__":
    sys.exit(main())
