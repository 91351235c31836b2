"""Tracking accuracy on rendered rallies with ground truth (two courtside cameras, 340 fps,
1280x720, motion blur, sensor noise, a moving player and a resting spare ball).

Each rally is a serve or a groundstroke of 20-60 m/s with topspin or slice, aimed (by a
shooting method on the flight model) to bounce within 10 cm of a line of the near half: the
baseline, a singles sideline, or for serves the service line. Reported: the mean and maximum
bounce-point error (mm), the call accuracy where the true |margin| exceeds 10 mm, the RMS
error of the 3D points, and the detection recall and precision per camera.

The rallies are tracked with the exact rig, the one they were rendered with: the figures
leave out every calibration and court-registration error, so they are not end-to-end
figures and are not to be set beside a line-calling system's published accuracy.

Targets: every bounce located; bounce-point error mean <= 5 mm and max <= 10 mm; no wrong
call where the true |margin| exceeds 10 mm; detection recall and precision >= 99 %.

    .venv/bin/python bench/tracking_accuracy.py [--rallies 30] [--jobs 2]
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from support.common import Bench
from support.rallies import aimed_shot

from courtside.core.court.model import signed_margin
from courtside.core.synth.rally import RallyRenderer, courtside_rig
from courtside.core.tracking.detection import BallDetector
from courtside.core.tracking.line_call import contact_radius
from courtside.core.tracking.pipeline import track_frames


def make_rally(k: int):
    return aimed_shot(np.random.default_rng(100 + k), k)


def run(k: int) -> dict:
    shot, miss, line, top, speed = make_rally(k)
    rig = courtside_rig()
    b = shot.bounces[0]
    # end the rally a quarter second after the bounce
    from courtside.core.tracking.physics import simulate_shot as sim

    shot = sim(shot.positions(np.array([shot.t_start]))[0], shot.velocities(
        np.array([shot.t_start]))[0], shot.spins[0], b.t + 0.25, n_bounces_max=1)
    rend = RallyRenderer(rig, shot, fps=340, seed=k)
    left, right, truth = [], [], []
    det = {c.name: BallDetector(image_size=c.camera.image_size) for c in rig.cameras}
    hits = {c.name: [0, 0, 0] for c in rig.cameras}  # visible, found, reported
    for frames, tr in rend.frames():
        left.append((tr.frame, frames["left"]))
        right.append((tr.frame, frames["right"]))
        truth.append(tr)
        for c in rig.cameras:
            cands = det[c.name].detect(frames[c.name], tr.frame)
            if tr.frame == 0:
                continue
            vis = tr.visible[c.name]
            hits[c.name][0] += vis
            if cands:
                hits[c.name][2] += 1
                ok = np.hypot(cands[0].u - tr.uv[c.name][0], cands[0].v - tr.uv[c.name][1]) < 2
                hits[c.name][1] += bool(vis and ok)
    t0 = time.perf_counter()
    box = "near_left" if line == "service" else None  # the serve goes cross-court
    track = track_frames(rig, left, right, 340.0, serve_box=box)
    dt = time.perf_counter() - t0
    tx = {t.frame: t.xyz for t in truth}
    e3 = np.array([np.linalg.norm(p.xyz - tx[p.frame]) for p in track.points])
    r = contact_radius(abs(b.v_in[2]))
    true_margin, _true_line = signed_margin(b.xy, "singles", serve_box=box,
                                            footprint_radius_m=r)
    out = {"k": k, "line": line, "top": top, "speed": speed, "aim_miss": miss,
           "true_margin": true_margin, "rms3d": float(np.sqrt(np.mean(e3 ** 2))),
           "n_points": len(track.points), "frames": len(left), "track_s": dt,
           "recall": sum(h[1] for h in hits.values()) / max(sum(h[0] for h in hits.values()),
                                                             1),
           "precision": sum(h[1] for h in hits.values()) / max(sum(h[2] for h in
                                                                   hits.values()), 1)}
    near = [bb for bb in track.bounces if abs(bb.t - b.t) < 0.05]
    if near:
        bb = near[0]
        lc = bb.call
        out.update(err=float(np.linalg.norm(bb.xy - b.xy)), call=lc.call,
                   margin=lc.margin_m, sigma=float(lc.sigma_m))
    else:
        out.update(err=np.nan, call=None, margin=np.nan, sigma=np.nan)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rallies", type=int, default=30)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    bench = Bench(__file__, a)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.jobs) as ex:
        rows = list(ex.map(run, range(a.rallies)))
    found = [r for r in rows if np.isfinite(r["err"])]
    err = np.array([r["err"] for r in found]) * 1000
    err_mean, err_max = (float(err.mean()), float(err.max())) if len(err) else (np.nan, np.nan)
    decided = [r for r in found if abs(r["true_margin"]) > 0.010]
    correct = [r for r in decided if r["call"] == ("IN" if r["true_margin"] >= 0 else "OUT")]
    allc = [r for r in found if r["call"] == ("IN" if r["true_margin"] >= 0 else "OUT")]
    print(f"{len(rows)} rendered rallies ({sum(r['line'] == 'service' for r in rows)} serves), "
          f"speeds {min(r['speed'] for r in rows):.0f}-{max(r['speed'] for r in rows):.0f} "
          f"m/s, |true margin| <= {1000 * max(abs(r['true_margin']) for r in rows):.0f} mm")
    print(f"  bounces located        {len(found)} of {len(rows)}")
    print(f"  bounce-point error     mean {err_mean:.2f} mm, max {err_max:.2f} mm   "
          "(targets 5 and 10 mm; exact rig: no calibration or registration error)")
    print(f"  call accuracy          {len(correct)} of {len(decided)} where |margin| > 10 mm "
          f"({100 * len(correct) / max(len(decided), 1):.1f}%), {len(allc)} of {len(found)} "
          "overall")
    rms3d = 1000 * float(np.mean([r["rms3d"] for r in rows]))
    recall = 100 * float(np.mean([r["recall"] for r in rows]))
    precision = 100 * float(np.mean([r["precision"] for r in rows]))
    print(f"  3D point RMS error     {rms3d:.2f} mm")
    print(f"  detection recall       {recall:.2f}%, precision {precision:.2f}%  (targets 99%)")
    worst = sorted(found, key=lambda r: -r["err"])[:3]
    for r in worst:
        print(f"    rally {r['k']:2d} ({r['line']}, {'topspin' if r['top'] else 'slice'}, "
              f"{r['speed']:.0f} m/s): error {1000 * r['err']:.2f} mm, margin "
              f"{1000 * r['true_margin']:+.1f} mm, called {r['call']} "
              f"({1000 * r['margin']:+.1f} ± {1000 * r['sigma']:.1f} mm)")
    print(f"in {time.perf_counter() - t0:.0f} s")
    bench.figure("rallies", rows)
    bench.figure("calls_right_decided", [len(correct), len(decided)])
    bench.figure("calls_right_all", [len(allc), len(found)])
    bench.figure("rms3d_mm", rms3d)
    bench.target("bounces_missed", "rallies whose bounce was not located",
                 len(rows) - len(found), "<=", 0)
    bench.target("bounce_error_mean_mm", "bounce-point error, mean (exact rig)", err_mean,
                 "<=", 5.0, "mm")
    bench.target("bounce_error_max_mm", "bounce-point error, max (exact rig)", err_max,
                 "<=", 10.0, "mm")
    bench.target("wrong_calls", "wrong calls where the true |margin| > 10 mm",
                 len(decided) - len(correct), "<=", 0)
    bench.target("recall_pct", "detection recall, both cameras", recall, ">=", 99.0, "%")
    bench.target("precision_pct", "detection precision, both cameras", precision, ">=", 99.0,
                 "%")
    return bench.finish()


if __name__ == "__main__":
    sys.exit(main())
