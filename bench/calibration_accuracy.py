"""Calibration accuracy on rendered sets with known ground truth.

Half the sets use the seed paper's setup (640x480, f ~485 px, 9x9 inner corners of 2 cm,
Table 2 distortion), half a wide-angle lens (k1 ~ -0.3). For each method it reports the
mean |fx - fx_true|, mean |cx - cx_true| and the RMS of the ground-truth corners reprojected
through the estimated model (estimated intrinsics and poses). Methods: courtside default and
refined, and cv2.calibrateCamera on OpenCV's own detections (classic + cornerSubPix 5x5 and
11x11, and SB), so the comparison is with OpenCV at its best. Each method calibrates on
every view its detector finds (ours then rejects views by itself; the truth filters none);
the truth only puts the corners in the detector's order for the figure.

Target: over all sets, courtside refined's GT RMS is no larger than the best OpenCV
variant's (a ratio of at most 1). The |fx| and |cx| ratios are reported beside it.

    .venv/bin/python bench/calibration_accuracy.py [--sets 50] [--views 15] [--jobs 2]
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from support.calibration import opencv_calibrate, opencv_detect, rms, truth_in_detected_order
from support.common import Bench

from courtside.core.board.detection import detect_views
from courtside.core.calibration.pipeline import calibrate
from courtside.core.geometry.camera import CameraModel
from courtside.core.synth import (
    default_paper_camera,
    default_wide_camera,
    paper_board,
    render_capture,
)

METHODS = ("courtside default", "courtside refined", "opencv classic 5x5",
           "opencv classic 11x11", "opencv SB")


def run_set(args: tuple[str, int, int]) -> dict:
    lens, seed, n_views = args
    cam = default_paper_camera() if lens == "paper" else default_wide_camera()
    board = paper_board()
    cap = render_capture(cam, board, n_views, seed=1000 * (lens == "wide") + seed)
    imgs = [v.image for v in cap.views]
    truth = [v.corners for v in cap.views]
    obj = board.object_points()
    out = {"lens": lens, "seed": seed}
    dets = detect_views(imgs, board)
    for method in ("default", "refined"):
        t0 = time.perf_counter()
        res = calibrate(dets, board, cam.image_size, method=method, images=imgs)
        dt = time.perf_counter() - t0
        used = [i for i, v in enumerate(res.views) if v.used]
        errs = []
        for k, i in enumerate(used):
            gt = truth_in_detected_order(dets[i].corners, truth[i], obj)
            errs.append(res.camera.project(obj, res.R_cam_board[k], res.t_cam_board[k]) - gt)
        out[f"courtside {method}"] = (abs(res.camera.fx - cam.fx), abs(res.camera.cx - cam.cx),
                                      rms(np.concatenate(errs)), dt, len(used))
    for how, name in (("classic5", "opencv classic 5x5"), ("classic11", "opencv classic 11x11"),
                      ("sb", "opencv SB")):
        # Every view OpenCV's detector finds goes into its calibration, as every view ours
        # finds goes into ours: the truth only orders the corners for the figure.
        corners, gts = [], []
        for img, gt in zip(imgs, truth, strict=True):
            c = opencv_detect(img, board.pattern_size, how)
            if c is not None:
                corners.append(c)
                gts.append(truth_in_detected_order(c, gt, obj))
        t0 = time.perf_counter()
        K, D, Rs, ts = opencv_calibrate(obj, corners, cam.image_size)
        dt = time.perf_counter() - t0
        est = CameraModel.from_matrix(K, D, cam.image_size)
        errs = [est.project(obj, R, t) - g for R, t, g in zip(Rs, ts, gts, strict=True)]
        out[name] = (abs(K[0, 0] - cam.fx), abs(K[0, 2] - cam.cx), rms(np.concatenate(errs)), dt,
                     len(corners))
    return out


def summarize(rows: list[dict], title: str) -> dict:
    print(f"\n{title} ({len(rows)} sets)")
    print(f"{'method':<22} {'|dfx| px':>10} {'|dcx| px':>10} {'GT RMS px':>10} {'time s':>8}"
          f" {'views':>6}")
    means = {}
    for m in METHODS:
        a = np.array([r[m] for r in rows], dtype=float)
        means[m] = a.mean(axis=0)
        print(f"{m:<22} {means[m][0]:10.4f} {means[m][1]:10.4f} {means[m][2]:10.4f} "
              f"{means[m][3]:8.3f} {means[m][4]:6.1f}")
    best = {k: min(means[m][k] for m in METHODS if m.startswith("opencv")) for k in range(3)}
    ref, dflt = means["courtside refined"], means["courtside default"]
    print("refined / OpenCV's best:  " + "  ".join(
        f"{n} {ref[k] / best[k]:.2f}" for k, n in enumerate(("fx", "cx", "GT RMS"))))
    print("refined / default:        " + "  ".join(
        f"{n} {ref[k] / dflt[k]:.2f}" for k, n in enumerate(("fx", "cx", "GT RMS"))))
    return {"means": {m: dict(zip(("dfx_px", "dcx_px", "gt_rms_px", "seconds", "views"),
                                  means[m].tolist(), strict=True)) for m in METHODS},
            "refined_over_opencv_best": {n: ref[k] / best[k] for k, n in
                                         enumerate(("dfx", "dcx", "gt_rms"))}}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sets", type=int, default=50, help="total rendered sets (half per lens)")
    ap.add_argument("--views", type=int, default=15)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    if a.sets < 2:
        ap.error("--sets must be at least 2 (half of them per lens)")
    bench = Bench(__file__, a)
    jobs = [(lens, s, a.views) for lens in ("paper", "wide") for s in range(a.sets // 2)]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.jobs) as ex:
        rows = list(ex.map(run_set, jobs))
    bench.figure("paper", summarize([r for r in rows if r["lens"] == "paper"],
                                    "paper setup (f 485 px, Table 2 lens)"))
    bench.figure("wide", summarize([r for r in rows if r["lens"] == "wide"],
                                   "wide-angle lens (k1 -0.30)"))
    every = bench.figure("all", summarize(rows, "all sets"))
    print(f"\n{len(rows)} sets in {time.perf_counter() - t0:.0f} s")
    ratio = every["refined_over_opencv_best"]
    bench.target("gt_rms_ratio", "GT RMS of courtside refined over OpenCV's best, all sets",
                 ratio["gt_rms"], "<=", 1.0, "x")
    return bench.finish()


if __name__ == "__main__":
    sys.exit(main())
