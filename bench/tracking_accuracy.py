"""Line calls end to end on rallies from the truth simulator, with cameras that are not
genlocked.

The rallies (:mod:`support.truth_rallies`) fly and bounce by the truth simulator
(:mod:`courtside.core.synth.ball_truth`: DOP853, Reynolds- and spin-dependent drag, spin
that decays, a 0-3 m/s wind, a bounce with a finite contact during which the ball slides
and grips), not by the model the tracker fits. Each is a serve or a groundstroke bouncing
within 10 cm of a line of the near half, filmed at 340 fps by the two cameras of a random
installation (:func:`courtside.core.synth.installation.random_installation`: corners,
behind the baseline, beside a sideline; focal lengths 1200-2200 px, barrel distortion),
each camera with its own exposure (0.5-2 ms; in a quarter of the rallies one camera's auto
exposure halves or doubles it mid-rally). The net and the players stand in front of the
ball where they are nearer a camera (the receiver beside the end of the flight hides it in
one view in about half the rallies). Half the rallies are genlocked, half have a random
offset of -3 to 3 frames (whole frames plus a fraction); half are written as PNG folders (a
quarter of those with a frame dropped by one camera), a quarter as MJPG and a quarter as
H.264 videos (x264 at 30 Mbit/s by default, through PyAV).

Each rally is tracked four ways: with the **exact rig** and **end to end** (the
installation's cameras calibrated from 40 rendered checkerboard views by ``courtside
calibrate``, registered on the painted lines from 4 rough clicks by ``courtside
register-court``), each by the **pixel fit** (``--offset auto``, the default) and by the
earlier **point fit** (triangulate, then fit; given the offset rounded to whole frames, the
best its ``--offset`` could take).

Reported per way: the bounce error (the fitted first touch against the true one), the
margin error (against the true footprint, every contact patch from touch to lift-off), the
estimated offset's error (and the share within its reported 3 sigma), the RMS of error/sigma
along each court axis, the share of true first touches inside the reported 95 % ellipse,
and the wrong calls.

Targets (pixel fit): exact rig mean <= 1 mm, max <= 3 mm; end to end mean <= 2 mm, max
<= 5 mm; offset error <= 0.05 frame; error/sigma RMS in 0.7-1.4 on each axis; 95 % ellipses
cover 90-98 %; no wrong call where the true margin exceeds 10 mm; no wrong call with
confidence >= 0.99.

    .venv/bin/python bench/tracking_accuracy.py [--installations 10] [--rallies 4] [--jobs 2]
        [--codecs png,mjpg,h264] [--h264-mbps 30] [--h264-tune psnr]

``--codecs h264 --h264-mbps 60`` reruns the same H.264 rallies at another bit rate (a sweep
of what the codec costs); the targets are then judged on those rallies alone.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from support.common import Bench
from support.installations import register_end_to_end, true_rig
from support.truth_rallies import H264_BITRATE, true_margin, truth_rally, write_rally

from courtside.core.errors import CourtsideError
from courtside.core.synth.installation import random_installation
from courtside.core.synth.rally import RallyRenderer
from courtside.core.tracking.frames import FrameStream
from courtside.core.tracking.pipeline import track_frames

FPS = 340.0
CODECS = ("png", "mjpg", "h264")
WAYS = ("exact rig, pixel fit", "exact rig, point fit", "end to end, pixel fit",
        "end to end, point fit")
CHI2_95_2DOF = 5.991


def _track(rig, left: Path, right: Path, offset, method: str, box) -> dict:
    t0 = time.perf_counter()
    try:
        tr = track_frames(rig, iter(FrameStream(left)), iter(FrameStream(right)), FPS,
                          offset=offset, method=method, serve_box=box)
    except CourtsideError as exc:
        return {"error": str(exc)}
    return {"track": tr, "seconds": time.perf_counter() - t0}


def _score(res: dict, rally, t_true: float, offset_true: float, margin_true: float) -> dict:
    if "error" in res:
        return {"error": res["error"]}
    tr = res["track"]
    b0 = rally.shot.bounces[0]
    near = [b for b in tr.bounces if abs(b.t - t_true) < 0.05]
    out = {"seconds": res["seconds"], "offset_est": tr.sync.offset_frames if tr.sync else 0.0,
           "offset_err": abs((tr.sync.offset_frames if tr.sync else 0.0) - offset_true),
           "offset_3sigma": tr.sync.offset_3sigma_frames if tr.sync else float("nan"),
           "warnings": list(tr.warnings)}
    if not near:
        return {**out, "found": False}
    b = near[0]
    e = np.asarray(b.xy) - b0.xy
    cov = np.asarray(b.cov_xy)
    right = (b.call.call == "IN") == (margin_true >= 0)
    return {**out, "found": True, "err_mm": 1000 * float(np.linalg.norm(e)),
            "e": e.tolist(), "sigma": [float(np.sqrt(cov[0, 0])), float(np.sqrt(cov[1, 1]))],
            "d2": float(e @ np.linalg.solve(cov, e)),
            "margin_err_mm": 1000 * abs(b.call.margin_m - margin_true),
            "margin": b.call.margin_m, "margin_sigma": b.call.sigma_m,
            "call_right": bool(right), "confidence": b.call.confidence}


def _codec(k: int) -> str:
    return "png" if (k // 2) % 2 == 0 else ("mjpg" if (k // 4) % 2 == 0 else "h264")


def run(j: int, rallies: int, codecs: tuple[str, ...] = CODECS,
        h264_bitrate: int = H264_BITRATE, h264_tune: str | None = None) -> list[dict]:
    if not any(_codec(j * rallies + r) in codecs for r in range(rallies)):
        return []
    rng = np.random.default_rng(5000 + j)
    inst = random_installation(rng)
    exact = true_rig(inst)
    names = (inst.cameras[0].name, inst.cameras[1].name)
    rows = []
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        t0 = time.perf_counter()
        e2e, err = register_end_to_end(inst, tmp, rng, wrong_corner=j % 2 == 0)
        setup_s = time.perf_counter() - t0
        for r in range(rallies):
            k = j * rallies + r
            rally = truth_rally(np.random.default_rng(9000 + k), k)
            genlocked = k % 2 == 0
            offset = 0.0 if genlocked else float(rng.uniform(-3, 3))
            codec = _codec(k)
            drop = {names[1]: int(rng.integers(40, 120))} if codec == "png" and k % 4 == 0 \
                else None
            exposures = {n: float(rng.uniform(0.5e-3, 2e-3)) for n in names}
            change = None
            if k % 4 == 1:      # an auto exposure stepping mid-rally
                cam = names[int(rng.integers(2))]
                n_frames = int((rally.shot.t_end - rally.shot.t_start) * FPS)
                change = {cam: (int(rng.integers(n_frames // 3, 2 * n_frames // 3)),
                                exposures[cam] * float(rng.choice([0.5, 2.0])))}
            if codec not in codecs:     # its draws made all the same: the others unchanged
                continue
            rend = RallyRenderer(exact, rally.shot, fps=FPS, seed=k,
                                 offsets_frames={names[1]: offset}, exposures_s=exposures,
                                 exposure_changes=change, occlusion=True)
            truth: list = []
            left, right, n = write_rally(rend.frames(), tmp / f"rally{r}", codec, FPS, names,
                                         drop, truth, h264_bitrate, h264_tune)
            hidden = [sum(tr.occluded[nm] and tr.visible[nm] for tr in truth) for nm in names]
            b0 = rally.shot.bounces[0]
            margin = true_margin(rally.shot, rally.serve_box)
            row = {"k": k, "inst": j, "line": rally.line, "speed": rally.speed,
                   "wind": float(np.linalg.norm(rally.wind_mps)), "offset": offset,
                   "codec": codec, "dropped": drop is not None, "frames": n,
                   "exposure_change": change is not None, "hidden_frames": hidden,
                   "true_margin": margin, "skid_m": float(np.linalg.norm(b0.xy_end - b0.xy)),
                   "contact_s": b0.contact_time_s, "setup_s": setup_s, "ways": {}}
            for way in WAYS:
                rig = exact if way.startswith("exact") else e2e
                if rig is None:
                    row["ways"][way] = {"error": err}
                    continue
                pixel = way.endswith("pixel fit")
                res = _track(rig, left, right, None if pixel else float(round(offset)),
                             "pixels" if pixel else "points", rally.serve_box)
                row["ways"][way] = _score(res, rally, b0.t, offset, margin)
            rows.append(row)
    return rows


def _summary(rows: list[dict], way: str) -> dict:
    done = [r["ways"][way] for r in rows]
    ok = [w for w in done if w.get("found")]
    err = np.array([w["err_mm"] for w in ok]) if ok else np.array([np.nan])
    e = np.array([w["e"] for w in ok]).reshape(-1, 2)
    s = np.array([w["sigma"] for w in ok]).reshape(-1, 2)
    z = e / s if len(ok) else np.full((1, 2), np.nan)
    d2 = np.array([w["d2"] for w in ok])
    decided = [(w, r) for w, r in zip(done, rows, strict=True)
               if w.get("found") and abs(r["true_margin"]) > 0.010]
    return {"located": len(ok), "tried": len(done),
            "errors": sorted({w["error"] for w in done if "error" in w}),
            "err_mean_mm": float(np.mean(err)), "err_max_mm": float(np.max(err)),
            "margin_err_mean_mm": float(np.mean([w["margin_err_mm"] for w in ok]))
            if ok else float("nan"),
            "margin_err_max_mm": float(np.max([w["margin_err_mm"] for w in ok]))
            if ok else float("nan"),
            "z_rms": [float(np.sqrt(np.mean(z[:, 0] ** 2))),
                      float(np.sqrt(np.mean(z[:, 1] ** 2)))],
            "ellipse95": float(np.mean(d2 <= CHI2_95_2DOF)) if d2.size else float("nan"),
            "wrong_decided": sum(not w["call_right"] for w, _ in decided),
            "decided": len(decided),
            "wrong_confident": sum(1 for w in ok if not w["call_right"]
                                   and w["confidence"] >= 0.99),
            "offset_err_max": float(max((w["offset_err"] for w in done if "offset_err" in w),
                                        default=np.nan)),
            "offset_err_median": float(np.median([w["offset_err"] for w in done
                                                  if "offset_err" in w] or [np.nan])),
            "offset_within_3sigma": float(np.mean([w["offset_err"] <= w["offset_3sigma"]
                                                   for w in done if "offset_3sigma" in w]
                                                  or [np.nan])),
            "seconds_median": float(np.median([w["seconds"] for w in done if "seconds" in w]
                                              or [np.nan]))}


GROUPS = (("PNG", lambda r: r["codec"] == "png"), ("MJPG", lambda r: r["codec"] == "mjpg"),
          ("H.264", lambda r: r["codec"] == "h264"),
          ("hidden in one view", lambda r: max(r["hidden_frames"]) > 0),
          ("exposure change", lambda r: r["exposure_change"]),
          ("not genlocked", lambda r: r["offset"] != 0))


def _breakdown(rows: list[dict], way: str) -> list[str]:
    out = []
    for label, member in GROUPS:
        ws = [r["ways"][way] for r in rows if member(r)]
        err = [w["err_mm"] for w in ws if w.get("found")]
        if ws:
            e = np.array([w["e"] for w in ws if w.get("found")]).reshape(-1, 2)
            sg = np.array([w["sigma"] for w in ws if w.get("found")]).reshape(-1, 2)
            z = np.sqrt(np.mean((e / sg) ** 2, axis=0)) if len(e) else [np.nan, np.nan]
            out.append(f"      {label:<20} {len(err):2d} of {len(ws):2d}: mean "
                       f"{np.mean(err) if err else np.nan:5.2f} mm, max "
                       f"{np.max(err) if err else np.nan:5.2f} mm; error/sigma RMS "
                       f"{z[0]:.2f}, {z[1]:.2f}")
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--installations", type=int, default=10)
    ap.add_argument("--rallies", type=int, default=4, help="rallies per installation")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--codecs", default=",".join(CODECS),
                    help="only the rallies written with these (comma-separated; the others "
                         "are skipped, and the kept ones are the same rallies as in a full run; "
                         "figures in bench-out/tracking_accuracy-CODECS.json)")
    ap.add_argument("--h264-mbps", type=float, default=H264_BITRATE / 1e6,
                    help="bit rate of the H.264 files, Mbit/s")
    ap.add_argument("--h264-tune", choices=("psnr", "ssim", "film"), default=None,
                    help="x264's tuning (psnr: no psychovisual optimization, as a camera's "
                         "hardware encoder); by default x264's own")
    a = ap.parse_args()
    codecs = tuple(c.strip() for c in a.codecs.split(","))
    if not codecs or any(c not in CODECS for c in codecs):
        ap.error(f"--codecs takes some of {', '.join(CODECS)}, got {a.codecs!r}")
    if not a.h264_mbps > 0:
        ap.error(f"--h264-mbps must be positive, got {a.h264_mbps}")
    bench = Bench(__file__, a, variant=None if set(codecs) == set(CODECS) else
                  "-".join(c for c in CODECS if c in codecs))
    t0 = time.perf_counter()
    each = partial(run, rallies=a.rallies, codecs=codecs, h264_bitrate=int(a.h264_mbps * 1e6),
                   h264_tune=a.h264_tune)
    with ProcessPoolExecutor(a.jobs) as ex:
        rows = [row for chunk in ex.map(each, range(a.installations)) for row in chunk]
    n = len(rows)
    print(f"{n} truth rallies on {a.installations} installations "
          f"({sum(r['line'] == 'service' for r in rows)} serves; "
          f"{sum(r['offset'] != 0 for r in rows)} not genlocked; "
          f"{sum(r['codec'] == 'mjpg' for r in rows)} MJPG, "
          f"{sum(r['codec'] == 'h264' for r in rows)} H.264, "
          f"{sum(r['exposure_change'] for r in rows)} with an exposure change, "
          f"{sum(max(r['hidden_frames']) > 0 for r in rows)} hidden in one view for "
          f"{min((max(r['hidden_frames']) for r in rows if max(r['hidden_frames'])), default=0)}"
          f"-{max(max(r['hidden_frames']) for r in rows)} frames, "
          f"{sum(r['dropped'] for r in rows)} with a dropped frame), speeds "
          f"{min(r['speed'] for r in rows):.0f}-{max(r['speed'] for r in rows):.0f} m/s, "
          f"wind up to {max(r['wind'] for r in rows):.1f} m/s, skid "
          f"{100 * min(r['skid_m'] for r in rows):.0f}-{100 * max(r['skid_m'] for r in rows):.0f}"
          f" cm, |true margin| <= {1000 * max(abs(r['true_margin']) for r in rows):.0f} mm")
    summaries = {}
    for way in WAYS:
        s = summaries[way] = _summary(rows, way)
        print(f"  {way}:")
        print(f"    bounces located        {s['located']} of {s['tried']}"
              + (f"  ({'; '.join(s['errors'])})" if s["errors"] else ""))
        print(f"    bounce error           mean {s['err_mean_mm']:.2f} mm, max "
              f"{s['err_max_mm']:.2f} mm (first touch)")
        print(f"    margin error           mean {s['margin_err_mean_mm']:.2f} mm, max "
              f"{s['margin_err_max_mm']:.2f} mm (true footprint)")
        print(f"    error/sigma RMS        x {s['z_rms'][0]:.2f}, y {s['z_rms'][1]:.2f}; "
              f"inside the 95% ellipse {100 * s['ellipse95']:.0f}%")
        print("\n".join(_breakdown(rows, way)))
        print(f"    wrong calls            {s['wrong_decided']} of {s['decided']} where "
              f"|margin| > 10 mm; {s['wrong_confident']} wrong at confidence >= 0.99")
        if way.endswith("pixel fit"):
            print(f"    offset error           median {s['offset_err_median']:.4f}, max "
                  f"{s['offset_err_max']:.4f} frames; within the reported 3 sigma "
                  f"{100 * s['offset_within_3sigma']:.0f}%")
        print(f"    track time             median {s['seconds_median']:.1f} s per rally")
    print(f"in {time.perf_counter() - t0:.0f} s")
    bench.figure("rallies", rows)
    bench.figure("summaries", summaries)
    ex, e2e = summaries[WAYS[0]], summaries[WAYS[2]]
    bench.target("exact_mean_mm", "bounce error, mean, exact rig", ex["err_mean_mm"], "<=",
                 1.0, "mm")
    bench.target("exact_max_mm", "bounce error, max, exact rig", ex["err_max_mm"], "<=", 3.0,
                 "mm")
    bench.target("e2e_mean_mm", "bounce error, mean, end to end", e2e["err_mean_mm"], "<=",
                 2.0, "mm")
    bench.target("e2e_max_mm", "bounce error, max, end to end", e2e["err_max_mm"], "<=", 5.0,
                 "mm")
    bench.target("missed", "bounces not located (pixel fit, both rigs)",
                 ex["tried"] - ex["located"] + e2e["tried"] - e2e["located"], "<=", 0)
    bench.target("offset_err_frames", "estimated offset error, max",
                 max(ex["offset_err_max"], e2e["offset_err_max"]), "<=", 0.05, "frames")
    for name, s in (("exact", ex), ("e2e", e2e)):
        for axis, v in zip("xy", s["z_rms"], strict=True):
            bench.target(f"{name}_z_rms_{axis}_low", f"error/sigma RMS along {axis}, {name}",
                         v, ">=", 0.7)
            bench.target(f"{name}_z_rms_{axis}_high", f"error/sigma RMS along {axis}, {name}",
                         v, "<=", 1.4)
        bench.target(f"{name}_ellipse95_low", f"share inside the 95% ellipse, {name}",
                     100 * s["ellipse95"], ">=", 90.0, "%")
        bench.target(f"{name}_ellipse95_high", f"share inside the 95% ellipse, {name}",
                     100 * s["ellipse95"], "<=", 98.0, "%")
        bench.target(f"{name}_wrong_decided", f"wrong calls where |margin| > 10 mm, {name}",
                     s["wrong_decided"], "<=", 0)
        bench.target(f"{name}_wrong_confident", f"wrong calls at confidence >= 0.99, {name}",
                     s["wrong_confident"], "<=", 0)
    return bench.finish()


if __name__ == "__main__":
    sys.exit(main())
