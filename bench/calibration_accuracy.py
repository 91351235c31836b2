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

The warped family renders a bent board (:class:`courtside.core.synth.board_shape.BentBoard`:
arcs and gravity sags, 0.5-3 mm at the centre along each axis, either way) of 10x7 inner
corners of 35 mm (0.385 m wide) on a 1280x720 camera, fx 900-1100, k1 -0.15 to 0, 20 views.
Its figures are the mean error of fx, fy, cx, cy and the largest error of the estimated bow,
for courtside refined (bow estimated), refined with the board held flat, default, OpenCV at
its best (classic 5x5, 11x11 and SB detections, each with the 5, 8 and 12-coefficient
models) and mrcal (``mrcal-calibrate-cameras`` with its board-warp fit, on our detector's
corners and on OpenCV SB's, OPENCV5 and OPENCV8; the best of them), where it is installed.
Targets there: refined <= 0.5x the better of OpenCV's and mrcal's best, the bow within
0.2 mm on every set, and the model-is-wrong warning on at least 95% of the warped sets
fitted flat and at most 5% of the flat sets (the paper and wide families, refined). On the
flat families the refined method is also run holding the board flat (what it was before
the bow): estimating the bow must cost at most 5% of GT RMS there.

    .venv/bin/python bench/calibration_accuracy.py [--sets 50] [--views 15] [--jobs 2]
        [--warped-sets 20] [--families paper,wide,warped]
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from support import mrcal_runner
from support.calibration import (
    opencv_calibrate,
    opencv_calibrate_model,
    opencv_detect,
    rms,
    truth_in_detected_order,
)
from support.common import Bench

from courtside.core.board.detection import detect_views
from courtside.core.board.spec import BoardSpec
from courtside.core.calibration.pipeline import calibrate
from courtside.core.geometry.camera import CameraModel
from courtside.core.synth import (
    default_paper_camera,
    default_wide_camera,
    paper_board,
    random_board_poses,
    render_capture,
    render_checkerboard,
)
from courtside.core.synth.board_shape import BentBoard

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
        if method == "refined":
            out["warning"] = res.model_check.likely
    # Today's refined method before the bow (the board held flat), on the same corners: the
    # bow's two terms must not cost accuracy on a flat board.
    res = calibrate(dets, board, cam.image_size, method="refined", images=imgs, fit_warp=False)
    used = [i for i, v in enumerate(res.views) if v.used]
    errs = [res.camera.project(obj, res.R_cam_board[k], res.t_cam_board[k])
            - truth_in_detected_order(dets[i].corners, truth[i], obj) for k, i in enumerate(used)]
    out["flat_board_gt_rms"] = rms(np.concatenate(errs))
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


WARPED_METHODS = ("courtside refined", "courtside refined, flat board", "courtside default")
OPENCV_MODELS = (5, 8, 12)


def _intrinsics_error(fx, fy, cx, cy, cam: CameraModel) -> float:
    return float(np.mean(np.abs([fx - cam.fx, fy - cam.fy, cx - cam.cx, cy - cam.cy])))


def run_warped_set(args: tuple[int, int]) -> dict:
    seed, n_views = args
    rng = np.random.default_rng(50_000 + seed)
    fx = rng.uniform(900, 1100)
    cam = CameraModel(fx, fx * rng.uniform(0.998, 1.002), 640 + rng.uniform(-12, 12),
                      360 + rng.uniform(-8, 8), 0.0,
                      [rng.uniform(-0.15, 0.0), rng.uniform(0.0, 0.08), 0, 0, 0], (1280, 720))
    board = BoardSpec(10, 7, 0.035)
    bow = rng.uniform(0.5e-3, 3e-3, 2) * rng.choice([-1.0, 1.0], 2)
    shape = BentBoard(board, (float(bow[0]), float(bow[1])), tuple(rng.uniform(0, 1, 2)))
    poses = random_board_poses(cam, board, n_views, rng)
    imgs = [render_checkerboard(cam, board, R, t, rng=rng, shape=shape).image for R, t in poses]
    dets = detect_views(imgs, board)
    out: dict = {"seed": seed, "bow_m": bow.tolist()}
    for name, method, fw in (("courtside refined", "refined", True),
                             ("courtside refined, flat board", "refined", False),
                             ("courtside default", "default", False)):
        res = calibrate(dets, board, cam.image_size, method=method, images=imgs, fit_warp=fw)
        c = res.camera
        werr = (float(np.max(np.abs(res.warp.warp_m - bow))) if res.warp is not None
                else float("nan"))
        out[name] = (_intrinsics_error(c.fx, c.fy, c.cx, c.cy, cam), werr,
                     res.model_check.likely)
    obj = board.object_points()
    best = np.inf
    sb = None
    for how in ("classic5", "classic11", "sb"):
        corners = [c for c in (opencv_detect(g, board.pattern_size, how) for g in imgs)
                   if c is not None]
        if how == "sb":
            sb = corners
        if len(corners) < 3:
            continue
        for model in OPENCV_MODELS:
            K, _ = opencv_calibrate_model(obj, corners, cam.image_size, model)
            best = min(best, _intrinsics_error(K[0, 0], K[1, 1], K[0, 2], K[1, 2], cam))
    out["opencv best"] = (best, float("nan"), None)
    if mrcal_runner.available():
        mbest, mwarp = np.inf, float("nan")
        ours = [d.corners for d in dets if d.found]
        for corners in (ours, sb or []):
            if len(corners) < 3:
                continue
            for lens in ("LENSMODEL_OPENCV5", "LENSMODEL_OPENCV8"):
                m = mrcal_runner.calibrate(corners, board.cols, board.rows, board.square_m,
                                           cam.image_size, 1000.0, lens)
                if m is None:
                    continue
                e = _intrinsics_error(m["fx"], m["fy"], m["cx"], m["cy"], cam)
                if e < mbest:
                    mbest = e
                    mwarp = (float(np.max(np.abs(np.asarray(m["warp_m"]) - bow)))
                             if m["warp_m"] else float("nan"))
        out["mrcal best"] = (mbest, mwarp, None)
    return out


def summarize_warped(rows: list[dict]) -> dict:
    print(f"\nwarped boards ({len(rows)} sets: 10x7 x 35 mm, bow 0.5-3 mm, 1280x720)")
    print(f"{'method':<32} {'mean |d fx,fy,cx,cy| px':>24} {'bow error max mm':>17}"
          f" {'warned':>7}")
    names = [*WARPED_METHODS, "opencv best"] + (["mrcal best"] if "mrcal best" in rows[0]
                                                else [])
    out: dict = {}
    for m in names:
        e = np.array([r[m][0] for r in rows], float)
        w = np.array([r[m][1] for r in rows], float)
        warned = sum(r[m][2] is not None for r in rows)
        wmax = float(np.nanmax(w)) if np.isfinite(w).any() else float("nan")
        out[m] = {"intrinsics_error_px": float(e.mean()), "bow_error_max_m": wmax,
                  "warned": warned}
        print(f"{m:<32} {e.mean():24.4f} {1e3 * wmax:17.3f} {warned:4d}/{len(rows)}")
    if "mrcal best" not in out:
        print("mrcal: not installed (apt-get install mrcal python3-mrcal); not compared")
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
    ap.add_argument("--warped-sets", type=int, default=20)
    ap.add_argument("--families", default="paper,wide,warped",
                    help="comma-separated, of paper, wide, warped")
    a = ap.parse_args()
    families = set(a.families.split(","))
    if not families or families - {"paper", "wide", "warped"}:
        ap.error("--families takes some of paper, wide, warped")
    if a.sets < 2:
        ap.error("--sets must be at least 2 (half of them per lens)")
    bench = Bench(__file__, a)
    jobs = [(lens, s, a.views) for lens in ("paper", "wide") if lens in families
            for s in range(a.sets // 2)]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.jobs) as ex:
        rows = list(ex.map(run_set, jobs))
        warped = (list(ex.map(run_warped_set, [(s, 20) for s in range(a.warped_sets)]))
                  if "warped" in families else [])
    for lens, title in (("paper", "paper setup (f 485 px, Table 2 lens)"),
                        ("wide", "wide-angle lens (k1 -0.30)")):
        if lens in families:
            bench.figure(lens, summarize([r for r in rows if r["lens"] == lens], title))
    if rows:
        every = bench.figure("all", summarize(rows, "all sets"))
        ratio = every["refined_over_opencv_best"]
        bench.target("gt_rms_ratio", "GT RMS of courtside refined over OpenCV's best, flat "
                     "boards", ratio["gt_rms"], "<=", 1.0, "x")
        flat = float(np.mean([r["flat_board_gt_rms"] for r in rows]))
        bowed = every["means"]["courtside refined"]["gt_rms_px"]
        print(f"courtside refined held flat (the method before the bow): GT RMS {flat:.4f} px; "
              f"with the bow {bowed:.4f} px")
        bench.figure("flat_board_refined_gt_rms_px", flat)
        bench.target("bow_cost_flat", "flat boards: GT RMS of courtside refined with the bow "
                     "over the same method holding the board flat", bowed / flat, "<=", 1.05,
                     "x")
        false_alarms = sum(r["warning"] is not None for r in rows) / len(rows)
        bench.target("warning_flat", "share of flat sets warned of a wrong model (refined)",
                     100 * false_alarms, "<=", 5.0, "%")
    if warped:
        w = bench.figure("warped", summarize_warped(warped))
        refs = [w[m]["intrinsics_error_px"] for m in ("opencv best", "mrcal best") if m in w]
        bench.target("warped_ratio", "warped boards: courtside refined's intrinsics error over "
                     "the best of OpenCV and mrcal", w["courtside refined"]["intrinsics_error_px"]
                     / min(refs), "<=", 0.5, "x")
        bench.target("warped_bow", "warped boards: largest error of the estimated bow",
                     1e3 * w["courtside refined"]["bow_error_max_m"], "<=", 0.2, "mm")
        bench.target("warning_warped", "share of warped sets fitted flat that are warned",
                     100 * w["courtside refined, flat board"]["warned"] / len(warped), ">=",
                     95.0, "%")
    print(f"\n{len(rows) + len(warped)} sets in {time.perf_counter() - t0:.0f} s")
    return bench.finish()


if __name__ == "__main__":
    sys.exit(main())
