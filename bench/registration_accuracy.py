"""Court registration end to end, on rendered installations nobody in the project has seen.

Each installation (:func:`courtside.core.synth.installation.random_installation`) is a court
with its own line widths, surface, light, shadows and a player, and two cameras chosen at
random among three spots: behind the near baseline at a corner, high behind its centre, and
beside a sideline at 4-8 m. Focal lengths 1200-2200 px at 1280x720, k1 from -0.15 to 0. The
renders are the synth's own (rays cast through its own lens onto the ground, supersampled),
not the model the fit uses.

For each installation, as a technician would:

1. each camera is calibrated on its own from 40 rendered checkerboard views, the board
   filling 50-90 % of the image width and tilted up to 60 degrees (the capture the
   technician's guide asks of a court camera), by ``courtside calibrate --method refined``;
2. the cameras are registered by ``courtside register-court --camera ... --court-image ...``:
   - **lines, 4 clicks**: 4 clicked keypoints per camera with 3 px of noise (every other
     installation, one click on the neighbouring corner, one line width off), refined on
     the painted lines;
   - **lines, no clicks**: the court found in the image alone, refined on the lines;
   - beside them, **clicks only** with every visible keypoint clicked at 0.5 px and at 1 px
     (no line fit), and the **exact rig**;
3. a rally rendered with the true cameras (a groundstroke or a serve bouncing within 10 cm
   of a line of the near half, flown and bounced by the truth simulator
   :mod:`courtside.core.synth.ball_truth`, not by the physics the tracker fits) is tracked
   with each rig (``core.tracking.pipeline.track_frames``, what ``courtside track`` runs on
   frames in memory).

Reported per mode: the camera rotation and position errors, the bounce-point error against
the truth, the calls right where the true |margin| exceeds 10 mm, the pose-error
Mahalanobis distances under the reported covariance, and the registration time.

Targets (the two line modes, end to end): bounce error mean <= 2 mm and max <= 5 mm; camera
rotation error median <= 0.003 degrees; every call right where the true margin exceeds
10 mm; refining one camera at most 2 s and finding the court at most 10 s (median).

    .venv/bin/python bench/registration_accuracy.py [--installations 20] [--jobs 2]
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from support.common import Bench
from support.installations import quiet
from support.truth_rallies import true_margin, truth_rally

from courtside.core.court.installation import register_camera, register_installation
from courtside.core.errors import CourtsideError
from courtside.core.geometry.rig import PosedCamera, Rig
from courtside.core.geometry.rotations import log_rotation, rotation_angle
from courtside.core.io.camera_file import load_camera
from courtside.core.io.rig_file import load_rig
from courtside.core.synth.installation import (
    CALIBRATION_BOARD,
    COURT_CAPTURE_POSES,
    COURT_CAPTURE_VIEWS,
    all_visible_points,
    clicked_points,
    random_installation,
    render_calibration_views,
    render_installation_images,
    write_calibration_views,
)
from courtside.core.synth.rally import RallyRenderer
from courtside.core.tracking.pipeline import track_frames

MODES = ("lines, 4 clicks", "lines, no clicks", "clicks only, 0.5 px", "clicks only, 1 px",
         "exact rig")
LINE_MODES = MODES[:2]


def _pose_errors(rig: Rig, inst) -> dict:
    rot, pos, maha = [], [], []
    reg = rig.registration
    for pc, true in zip(rig.cameras, inst.cameras, strict=True):
        rot.append(float(np.degrees(rotation_angle(pc.R_cam_world @ true.R_cam_court.T))))
        pos.append(1000 * float(np.linalg.norm(pc.centre_world - true.position)))
        if reg is not None:
            d = np.concatenate([log_rotation(true.R_cam_court @ pc.R_cam_world.T),
                                true.t_cam_court - pc.t_cam_world])
            cov = reg.camera(pc.name).pose_covariance()
            maha.append(float(np.sqrt(d @ np.linalg.solve(cov, d))))
    return {"rot_deg": rot, "pos_mm": pos, "mahalanobis": maha}


def _track(rig: Rig, true: Rig, rally, seed: int) -> dict:
    rend = RallyRenderer(true, rally.shot, fps=340, seed=seed)
    a, b = (c.name for c in true.cameras)
    left, right = itertools.tee(rend.frames())
    track = track_frames(rig, ((t.frame, f[a]) for f, t in left),
                         ((t.frame, f[b]) for f, t in right), 340.0, serve_box=rally.serve_box)
    bounce = rally.shot.bounces[0]
    margin = true_margin(rally.shot, rally.serve_box)
    near = [bb for bb in track.bounces if abs(bb.t - bounce.t) < 0.05]
    if not near:
        return {"bounce_mm": float("nan"), "call": None, "true_margin": margin}
    bb = near[0]
    return {"bounce_mm": 1000 * float(np.linalg.norm(bb.xy - bounce.xy)), "call": bb.call.call,
            "true_margin": margin, "sigma_mm": 1000 * float(bb.call.sigma_m)}


def run(k: int) -> dict:
    rng = np.random.default_rng(2000 + k)
    inst = random_installation(rng)
    true = Rig(tuple(PosedCamera(c.name, c.camera, c.R_cam_court, c.t_cam_court)
                     for c in inst.cameras), "court")
    out = {"k": k, "placements": [c.placement for c in inst.cameras],
           "fx": [c.camera.fx for c in inst.cameras], "modes": {}}
    images = render_installation_images(inst)
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        views = write_calibration_views(
            render_calibration_views(inst, n_views=COURT_CAPTURE_VIEWS,
                                     pose_options=COURT_CAPTURE_POSES),
            tmp / "views")
        cam_args, image_args = [], []
        cams = {}
        for c in inst.cameras:
            code, err = quiet(["calibrate", str(views[c.name][0].parent), "--board",
                                f"{CALIBRATION_BOARD.cols}x{CALIBRATION_BOARD.rows}",
                                "--square", str(CALIBRATION_BOARD.square_m),
                                "--method", "refined", "--out", str(tmp / f"{c.name}.json")])
            if code:
                out["error"] = f"calibrate {c.name}: {err}"
                return out
            cams[c.name] = load_camera(tmp / f"{c.name}.json").camera
            cam_args += ["--camera", f"{c.name}={tmp / (c.name + '.json')}"]
            cv2.imwrite(str(tmp / f"{c.name}.png"), images[c.name].image)
            image_args += ["--court-image", f"{c.name}={tmp / (c.name + '.png')}"]
        out["intrinsics_fx_err"] = [abs(cams[c.name].fx - c.camera.fx) for c in inst.cameras]
        out["intrinsics_pp_err"] = [float(np.hypot(cams[c.name].cx - c.camera.cx,
                                                   cams[c.name].cy - c.camera.cy))
                                    for c in inst.cameras]
        clicks = {c.name: clicked_points(images[c.name], rng, 4, 3.0, wrong_corner=k % 2 == 0)
                  for c in inst.cameras}
        every = {s: {c.name: all_visible_points(images[c.name], rng, s) for c in inst.cameras}
                 for s in (0.5, 1.0)}
        for name, data in (("clicks", clicks), ("c05", every[0.5]), ("c10", every[1.0])):
            (tmp / f"{name}.json").write_text(json.dumps(data))
        runs = {
            MODES[0]: cam_args + image_args + ["--points", str(tmp / "clicks.json")],
            MODES[1]: cam_args + image_args,
            MODES[2]: cam_args + ["--points", str(tmp / "c05.json"), "--point-sigma-px", "0.5"],
            MODES[3]: cam_args + ["--points", str(tmp / "c10.json"), "--point-sigma-px", "1"],
        }
        rally = truth_rally(np.random.default_rng(7000 + k), k)
        for mode, args in runs.items():
            t0 = time.perf_counter()
            code, err = quiet(["register-court", *args, "--out", str(tmp / "rig.json")])
            seconds = time.perf_counter() - t0
            if code:
                out["modes"][mode] = {"error": err, "seconds": seconds}
                continue
            rig = load_rig(tmp / "rig.json")
            out["modes"][mode] = {**_pose_errors(rig, inst), **_track(rig, true, rally, k),
                                  "seconds": seconds}
        out["modes"][MODES[4]] = {"rot_deg": [0.0, 0.0], "pos_mm": [0.0, 0.0],
                                  "mahalanobis": [], **_track(true, true, rally, k)}
        # the registration's own share: the same clicks and images with the true intrinsics
        exact_k = register_installation([(c.name, c.camera) for c in inst.cameras],
                                        images={n: r.image for n, r in images.items()},
                                        points=clicks)
        out["true_intrinsics_rot_deg"] = _pose_errors(exact_k.rig, inst)["rot_deg"]
        # the time of one camera's refinement and of one court search, in-process
        c = inst.cameras[0]
        t0 = time.perf_counter()
        register_camera(c.name, cams[c.name], image=images[c.name].image, points=clicks[c.name])
        out["refine_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        try:
            register_camera(c.name, cams[c.name], image=images[c.name].image)
            out["find_s"] = time.perf_counter() - t0
        except CourtsideError:      # its failure is counted by the "no clicks" mode
            out["find_s"] = float("nan")
    return out


def _summary(rows: list[dict], mode: str) -> dict:
    done = [r["modes"][mode] for r in rows if mode in r.get("modes", {})]
    ok = [m for m in done if "error" not in m]
    rot = np.concatenate([m["rot_deg"] for m in ok]) if ok else np.array([np.nan])
    pos = np.concatenate([m["pos_mm"] for m in ok]) if ok else np.array([np.nan])
    bounce = np.array([m["bounce_mm"] for m in ok]) if ok else np.array([np.nan])
    located = bounce[np.isfinite(bounce)]
    decided = [m for m in ok if abs(m["true_margin"]) > 0.010 and np.isfinite(m["bounce_mm"])]
    right = [m for m in decided if m["call"] == ("IN" if m["true_margin"] >= 0 else "OUT")]
    maha = np.array([d for m in ok for d in m["mahalanobis"]], float)
    maha = maha[np.isfinite(maha)]   # the exact rig reports no covariance
    return {"registered": len(ok), "tried": len(done),
            "failures": [m["error"] for m in done if "error" in m],
            "rot_median_deg": float(np.nanmedian(rot)), "rot_max_deg": float(np.nanmax(rot)),
            "pos_median_mm": float(np.nanmedian(pos)), "pos_max_mm": float(np.nanmax(pos)),
            "bounce_mean_mm": float(np.mean(located)) if located.size else float("nan"),
            "bounce_max_mm": float(np.max(located)) if located.size else float("nan"),
            "bounces_missed": int(len(ok) - located.size),
            "calls": [len(right), len(decided)],
            "mahalanobis_median": float(np.median(maha)) if maha.size else float("nan"),
            "mahalanobis_p90": float(np.percentile(maha, 90)) if maha.size else float("nan")}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--installations", type=int, default=20)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    bench = Bench(__file__, a)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.jobs) as ex:
        rows = list(ex.map(run, range(a.installations)))
    broken = [r for r in rows if "error" in r]
    rows = [r for r in rows if "error" not in r]
    spots = sorted({p for r in rows for p in r["placements"]})
    print(f"{len(rows)} rendered installations (spots: {', '.join(spots)}); "
          f"{len(broken)} could not be calibrated")
    for r in broken:
        print(f"  installation {r['k']}: {r['error']}")
    print(f"{'mode':<22}{'posed':>7}{'rot med':>10}{'rot max':>10}{'pos med':>9}{'pos max':>9}"
          f"{'bounce mean':>13}{'max':>7}{'calls':>9}{'Mahal. med/p90':>16}")
    summaries = {}
    for mode in MODES:
        s = summaries[mode] = _summary(rows, mode)
        print(f"{mode:<22}{s['registered']:>3}/{s['tried']:<3}{s['rot_median_deg']:>9.4f}°"
              f"{s['rot_max_deg']:>9.4f}°{s['pos_median_mm']:>7.1f}mm{s['pos_max_mm']:>7.1f}mm"
              f"{s['bounce_mean_mm']:>11.2f}mm{s['bounce_max_mm']:>6.1f}"
              f"{s['calls'][0]:>5}/{s['calls'][1]:<3}"
              f"{s['mahalanobis_median']:>8.2f}/{s['mahalanobis_p90']:.2f}")
        for f in s["failures"][:3]:
            print(f"    refused: {f[:160]}")
    refine = float(np.nanmedian([r["refine_s"] for r in rows])) if rows else float("nan")
    find = float(np.nanmedian([r["find_s"] for r in rows])) if rows else float("nan")
    print(f"one camera refined on the lines: median {refine:.2f} s; court found without "
          f"clicks and refined: median {find:.2f} s")
    own = float(np.median([x for r in rows for x in r["true_intrinsics_rot_deg"]])) \
        if rows else float("nan")
    print(f"camera rotation error of {MODES[0]} with the true intrinsics instead of the "
          f"calibrated ones: median {own:.4f} deg (the rest is the calibration's: a principal "
          "point off by d px turns the camera by d/f rad)")
    pp = float(np.median([x for r in rows for x in r["intrinsics_pp_err"]])) \
        if rows else float("nan")
    print(f"the calibrated principal point's error: median {pp:.3f} px "
          f"({COURT_CAPTURE_VIEWS} views)")
    ratio = summaries[MODES[0]]["bounce_mean_mm"] / summaries[MODES[3]]["bounce_mean_mm"]
    print(f"bounce error, lines with 4 clicks / every keypoint clicked at 1 px: {ratio:.2f}")
    print(f"in {time.perf_counter() - t0:.0f} s")
    bench.figure("installations", rows)
    bench.figure("summaries", summaries)
    bench.figure("rotation_median_true_intrinsics_deg", own)
    bench.figure("principal_point_error_median_px", pp)
    for mode in LINE_MODES:
        s = summaries[mode]
        key = "clicks" if "4 clicks" in mode else "found"
        bench.target(f"{key}_registered", f"{mode}: installations not registered",
                     s["tried"] - s["registered"], "<=", 0)
        bench.target(f"{key}_bounce_mean_mm", f"{mode}: bounce error, mean", s["bounce_mean_mm"],
                     "<=", 2.0, "mm")
        bench.target(f"{key}_bounce_max_mm", f"{mode}: bounce error, max", s["bounce_max_mm"],
                     "<=", 5.0, "mm")
        bench.target(f"{key}_rotation_median_deg", f"{mode}: camera rotation error, median",
                     s["rot_median_deg"], "<=", 0.003, "deg")
        bench.target(f"{key}_wrong_calls", f"{mode}: wrong calls, true |margin| > 10 mm",
                     s["calls"][1] - s["calls"][0], "<=", 0)
    bench.target("refine_s", "one camera refined on the lines (median)", refine, "<=", 2.0, "s")
    bench.target("find_s", "the court found without clicks, and refined (median)", find, "<=",
                 10.0, "s")
    bench.target("calibrated", "installations whose cameras could not be calibrated",
                 len(broken), "<=", 0)
    return bench.finish()


if __name__ == "__main__":
    sys.exit(main())
