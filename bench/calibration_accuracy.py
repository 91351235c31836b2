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
the bow): estimating the bow must cost at most 5% of GT RMS there; and with the 5-term
model only (what it was before the lens families): choosing among the families must cost at
most 1%.

The wide-lens family renders flat boards through wide lenses, fx 500-800 at 1280x720: OpenCV's
rational and thin-prism model (12 coefficients) on half the sets, Kannala-Brandt's fisheye on
the other half, 20 views of a 10x7 x 35 mm board. Its figures are those of the warped family
(the bow's error is its size, the board being flat), for courtside refined (lens model chosen
by cross-validation) and default (the 5-term model), OpenCV at its best (classic 5x5, 11x11
and SB detections, each with the 5, 8 and 12-coefficient models and ``cv2.fisheye``) and
mrcal (OPENCV8 and OPENCV12 with its warp fit, on our corners and OpenCV SB's). Targets:
refined <= 0.5x the better of OpenCV's and mrcal's best, and the bow under 0.2 mm.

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
    opencv_calibrate_fisheye,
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
    # Today's refined method before the lens families (the 5-term model's sets only).
    res = calibrate(dets, board, cam.image_size, method="refined", images=imgs,
                    lens_model="pinhole-opencv5")
    used = [i for i, v in enumerate(res.views) if v.used]
    errs = [res.camera.project(obj, res.R_cam_board[k], res.t_cam_board[k])
            - truth_in_detected_order(dets[i].corners, truth[i], obj) for k, i in enumerate(used)]
    out["five_term_gt_rms"] = rms(np.concatenate(errs))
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


def _references(cam: CameraModel, board: BoardSpec, imgs, dets, opencv_models: tuple,
                mrcal_lenses: tuple[str, ...], focal_px: float, bow: np.ndarray) -> dict:
    """OpenCV at its best (every detector with every model of ``opencv_models``: 5, 8, 12
    coefficients or ``"fisheye"``) and mrcal (each of ``mrcal_lenses`` with its warp fit, on
    our detector's corners and OpenCV SB's), as ``(intrinsics error, bow error, None)``."""
    obj = board.object_points()
    best, best_name = np.inf, ""
    sb = None
    for how in ("classic5", "classic11", "sb"):
        corners = [c for c in (opencv_detect(g, board.pattern_size, how) for g in imgs)
                   if c is not None]
        if how == "sb":
            sb = corners
        if len(corners) < 3:
            continue
        for model in opencv_models:
            got = (opencv_calibrate_fisheye(obj, corners, cam.image_size) if model == "fisheye"
                   else opencv_calibrate_model(obj, corners, cam.image_size, model))
            if got is None:
                continue
            K = got[0]
            e = _intrinsics_error(K[0, 0], K[1, 1], K[0, 2], K[1, 2], cam)
            if e < best:
                best, best_name = e, f"{how} {model}"
    out: dict = {"opencv best": (best, float("nan"), None), "opencv best is": best_name}
    if mrcal_runner.available():
        mbest, mwarp = np.inf, float("nan")
        ours = [d.corners for d in dets if d.found]
        for corners in (ours, sb or []):
            if len(corners) < 3:
                continue
            for lens in mrcal_lenses:
                m = mrcal_runner.calibrate(corners, board.cols, board.rows, board.square_m,
                                           cam.image_size, focal_px, lens)
                if m is None:
                    continue
                e = _intrinsics_error(m["fx"], m["fy"], m["cx"], m["cy"], cam)
                if e < mbest:
                    mbest = e
                    mwarp = (float(np.max(np.abs(np.asarray(m["warp_m"]) - bow)))
                             if m["warp_m"] else float("nan"))
        out["mrcal best"] = (mbest, mwarp, None)
    return out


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
    out.update(_references(cam, board, imgs, dets, OPENCV_MODELS,
                           ("LENSMODEL_OPENCV5", "LENSMODEL_OPENCV8"), 1000.0, bow))
    return out


WIDE_METHODS = ("courtside refined", "courtside default")


def _wide_lens(seed: int, rng: np.random.Generator) -> CameraModel:
    """A wide lens, fx 500-800 at 1280x720: OpenCV's rational and thin-prism model on even
    seeds, Kannala-Brandt's on odd ones; redrawn until it is invertible over the image."""
    size = (1280, 720)
    while True:
        fx = rng.uniform(500, 800)
        fy = fx * rng.uniform(0.998, 1.002)
        cx, cy = 640 + rng.uniform(-12, 12), 360 + rng.uniform(-8, 8)
        if seed % 2 == 0:
            d = np.array([rng.uniform(-0.35, -0.15), rng.uniform(0.02, 0.1),
                          *rng.uniform(-5e-4, 5e-4, 2), rng.uniform(-0.01, 0.0),
                          rng.uniform(-0.1, 0.1), rng.uniform(-0.02, 0.02),
                          rng.uniform(-0.005, 0.005), *rng.uniform(-1e-3, 1e-3, 4)])
            cam = CameraModel(fx, fy, cx, cy, 0.0, d, size, "pinhole-opencv12")
        else:
            d = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.02, 0.01),
                          rng.uniform(-0.005, 0.005), rng.uniform(-0.001, 0.001)])
            cam = CameraModel(fx, fy, cx, cy, 0.0, d, size, "fisheye-kb4")
        # Monotonic along the image's diagonal, as far as the image reaches.
        reach = np.hypot(640 + 12, 360 + 8) / min(fx, fy) * 1.05
        r = np.linspace(0.0, 3.0, 3000)
        rd = np.linalg.norm(cam.distort(np.column_stack([r, r * 0.5625])), axis=1) / np.hypot(
            1.0, 0.5625)
        past = np.flatnonzero(rd >= reach)
        if len(past) and np.all(np.diff(rd[: past[0] + 1]) > 0):
            return cam


def run_wide_set(args: tuple[int, int]) -> dict:
    seed, n_views = args
    rng = np.random.default_rng(70_000 + seed)
    cam = _wide_lens(seed, rng)
    board = BoardSpec(10, 7, 0.035)
    poses = random_board_poses(cam, board, n_views, rng)
    imgs = [render_checkerboard(cam, board, R, t, rng=rng).image for R, t in poses]
    dets = detect_views(imgs, board)
    out: dict = {"seed": seed, "truth_model": cam.model}
    for name, method in (("courtside refined", "refined"), ("courtside default", "default")):
        res = calibrate(dets, board, cam.image_size, method=method, images=imgs)
        c = res.camera
        werr = (float(np.max(np.abs(res.warp.warp_m))) if res.warp is not None
                else float("nan"))
        out[name] = (_intrinsics_error(c.fx, c.fy, c.cx, c.cy, cam), werr,
                     res.model_check.likely)
        if method == "refined":
            out["chosen"] = f"{c.model} {'+'.join(res.estimated)}"
    out.update(_references(cam, board, imgs, dets, (*OPENCV_MODELS, "fisheye"),
                           ("LENSMODEL_OPENCV8", "LENSMODEL_OPENCV12"), float(cam.fx),
                           np.zeros(2)))
    return out


def _summarize_family(rows: list[dict], methods: tuple[str, ...], bow_label: str) -> dict:
    """Each method's mean intrinsics error, largest bow error and warnings, printed."""
    print(f"{'method':<32} {'mean |d fx,fy,cx,cy| px':>24} {bow_label:>17} {'warned':>7}")
    names = [*methods, "opencv best"] + (["mrcal best"] if "mrcal best" in rows[0] else [])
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


def summarize_wide(rows: list[dict]) -> dict:
    print(f"\nwide lenses ({len(rows)} sets: rational + thin prism and Kannala-Brandt, fx "
          "500-800 at 1280x720, flat 10x7 x 35 mm board)")
    out = _summarize_family(rows, WIDE_METHODS, "|bow| max mm")
    for truth in ("pinhole-opencv12", "fisheye-kb4"):
        sub = [r for r in rows if r["truth_model"] == truth]
        if sub:
            chosen: dict[str, int] = {}
            for r in sub:
                chosen[r["chosen"]] = chosen.get(r["chosen"], 0) + 1
            ref = np.mean([r["courtside refined"][0] for r in sub])
            ocv = np.mean([r["opencv best"][0] for r in sub])
            print(f"  {truth} lenses ({len(sub)}): refined {ref:.4f} px, OpenCV's best "
                  f"{ocv:.4f} px; refined chose {chosen}")
    out["opencv_best_variants"] = sorted({r["opencv best is"] for r in rows})
    return out


def summarize_warped(rows: list[dict]) -> dict:
    print(f"\nwarped boards ({len(rows)} sets: 10x7 x 35 mm, bow 0.5-3 mm, 1280x720)")
    return _summarize_family(rows, WARPED_METHODS, "bow error max mm")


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
    ap.add_argument("--wide-lens-sets", type=int, default=20)
    ap.add_argument("--families", default="paper,wide,warped,widelens",
                    help="comma-separated, of paper, wide, warped, widelens")
    a = ap.parse_args()
    families = set(a.families.split(","))
    if not families or families - {"paper", "wide", "warped", "widelens"}:
        ap.error("--families takes some of paper, wide, warped, widelens")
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
        wide = (list(ex.map(run_wide_set, [(s, 20) for s in range(a.wide_lens_sets)]))
                if "widelens" in families else [])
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
        five = float(np.mean([r["five_term_gt_rms"] for r in rows]))
        print(f"courtside refined with the 5-term model only (the method before the lens "
              f"families): GT RMS {five:.4f} px; choosing among them {bowed:.4f} px")
        bench.figure("five_term_refined_gt_rms_px", five)
        bench.target("lens_families_cost_flat", "flat boards: GT RMS of courtside refined "
                     "choosing among the lens families over the 5-term model only", bowed / five,
                     "<=", 1.01, "x")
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
    if wide:
        w = bench.figure("wide_lens", summarize_wide(wide))
        refs = [w[m]["intrinsics_error_px"] for m in ("opencv best", "mrcal best") if m in w]
        bench.target("wide_lens_ratio", "wide lenses: courtside refined's intrinsics error over "
                     "the best of OpenCV and mrcal", w["courtside refined"]["intrinsics_error_px"]
                     / min(refs), "<=", 0.5, "x")
        bench.target("wide_lens_bow", "wide lenses (flat boards): largest estimated bow",
                     1e3 * w["courtside refined"]["bow_error_max_m"], "<=", 0.2, "mm")
    print(f"\n{len(rows) + len(warped) + len(wide)} sets in {time.perf_counter() - t0:.0f} s")
    return bench.finish()


if __name__ == "__main__":
    sys.exit(main())
