"""Calibration of the real photographs in ``../shared/data/real``: in-sample RMS,
leave-one-view-out prediction RMS and fx +- 3 sigma for courtside default, courtside refined
and cv2.calibrateCamera (OpenCV's classic detector with 11x11 cornerSubPix, and its SB
detector); then, for both stereo sets, the stereo RMS, epipolar error, baseline and rig
verdict beside cv2.stereoCalibrate.

Leave-one-out: each view in turn is left out, the method calibrates on the others, and the
held-out view's corners are predicted (only its board pose is fitted, intrinsics frozen).
"own corners" predicts each method's own corners of that view (the refined method re-locates
them with the model trained without the view); "common corners" predicts the same OpenCV
classic 11x11 corners for every method, so that better corners alone cannot win.

    .venv/bin/python bench/calibration_real.py [--jobs 2] [--sets opencv-left,stereo-wide,...]
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import opencv_detect, rms

from courtside.core.board.detection import detect_views
from courtside.core.board.spec import BoardSpec
from courtside.core.calibration.bundle_adjust import bundle_adjust
from courtside.core.calibration.control_points import symmetric_corners
from courtside.core.calibration.pipeline import calibrate
from courtside.core.calibration.stereo import stereo_calibrate
from courtside.core.files.images import read_images
from courtside.core.geometry.camera import CameraModel

REAL = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "real"
SETS = {  # name: (board, square, cameras)
    "opencv-left": ((9, 6), 0.030, ("left",)),
    "stereo-wide": ((9, 6), 0.024, ("left", "right")),
    "stereo-near": ((6, 9), 0.024, ("left", "right")),
}
FX_PUBLISHED = {"opencv-left": 532.8}


def _predict(camera: CameraModel, board: BoardSpec, corners: np.ndarray) -> np.ndarray:
    """Residuals of held-out corners with the intrinsics frozen (pose from PnP, then LM)."""
    obj = board.object_points()
    _ok, rv, tv = cv2.solvePnP(obj, corners.astype(np.float64), camera.K, camera.dist)
    fit = bundle_adjust(camera, [cv2.Rodrigues(rv)[0]], [tv.reshape(3)], [obj], [corners], free=())
    return fit.all_residuals


def _opencv(board, corners, size):
    obj = [board.object_points().astype(np.float32)] * len(corners)
    img = [c.astype(np.float32).reshape(-1, 1, 2) for c in corners]
    out = cv2.calibrateCameraExtended(obj, img, size, None, None)
    rms_, K, D, _, _, std_intr = out[:6]
    return CameraModel.from_matrix(K, D.reshape(-1)[:5], size), float(rms_), \
        3 * float(std_intr.reshape(-1)[0])


def run_camera(job: tuple[str, str]) -> dict:
    name, cam = job
    (cols, rows), square, _ = SETS[name]
    board = BoardSpec(cols, rows, square)
    paths = sorted((REAL / name).glob(f"{cam}*.jpg"))
    images = read_images(paths)
    size = (images[0].shape[1], images[0].shape[0])
    dets = detect_views(images, board, [p.name for p in paths])
    common = [opencv_detect(g, board.pattern_size, "classic11") for g in images]
    # The common corners must be in our corner order (OpenCV may turn the board).
    for i, (c, d) in enumerate(zip(common, dets, strict=True)):
        if c is not None and d.found and np.linalg.norm(c[0] - d.corners[0]) > \
                np.linalg.norm(c[-1] - d.corners[0]):
            common[i] = c[::-1].copy()
    found = [i for i, d in enumerate(dets) if d.found]
    out = {"set": name, "camera": cam, "views": len(found)}
    for method in ("default", "refined"):
        t0 = time.perf_counter()
        res = calibrate(dets, board, size, method=method, images=images)
        dt = time.perf_counter() - t0
        own, com = [], []
        for i in found:
            train = [d for j, d in enumerate(dets) if j != i]
            timgs = [g for j, g in enumerate(images) if j != i]
            m = calibrate(train, board, size, method=method, images=timgs).camera
            corners = dets[i].corners
            if method == "refined":  # re-locate the held-out corners with the trained model
                _ok, rv, tv = cv2.solvePnP(board.object_points(), corners, m.K, m.dist)
                c2 = symmetric_corners(images[i], m, cv2.Rodrigues(rv)[0], tv.reshape(3), board)
                corners = np.where(np.isfinite(c2), c2, corners)
            own.append(_predict(m, board, corners))
            if common[i] is not None:
                com.append(_predict(m, board, common[i]))
        out[method] = dict(rms=res.rms_px, loo_own=rms(np.concatenate(own)),
                           loo_common=rms(np.concatenate(com)), fx=res.camera.fx,
                           fx3=res.sigma3.fx, time=dt, model="+".join(res.estimated))
    for how, label in (("classic11", "opencv classic 11x11"), ("sb", "opencv SB")):
        corners = [opencv_detect(g, board.pattern_size, how) for g in images]
        idx = [i for i, c in enumerate(corners) if c is not None]
        t0 = time.perf_counter()
        m, r, fx3 = _opencv(board, [corners[i] for i in idx], size)
        dt = time.perf_counter() - t0
        own, com = [], []
        for i in idx:
            mi, _, _ = _opencv(board, [corners[j] for j in idx if j != i], size)
            own.append(_predict(mi, board, corners[i]))
            if common[i] is not None:
                com.append(_predict(mi, board, common[i]))
        out[label] = dict(rms=r, loo_own=rms(np.concatenate(own)),
                          loo_common=rms(np.concatenate(com)), fx=m.fx, fx3=fx3, time=dt,
                          model="k1+k2+p1+p2+k3")
    return out


def run_stereo(name: str) -> list[str]:
    (cols, rows), square, _ = SETS[name]
    board = BoardSpec(cols, rows, square)
    lp, rp = sorted((REAL / name).glob("left*.jpg")), sorted((REAL / name).glob("right*.jpg"))
    li, ri = read_images(lp), read_images(rp)
    size = (li[0].shape[1], li[0].shape[0])
    ld = detect_views(li, board, [p.name for p in lp])
    rd = detect_views(ri, board, [p.name for p in rp])
    lines = [f"\n{name}: stereo"]
    lines.append(f"  {'method':<26}{'RMS px':>8}{'epipolar px':>13}{'baseline m':>12}"
                 f"{'+-3sigma':>10}  verdict")
    for method in ("default", "refined"):
        st = stereo_calibrate(ld, rd, board, size, size, method=method, left_images=li,
                              right_images=ri)
        s = st.rig.stereo
        verdict = "rigid" if s.rigid else "NOT rigid, pairs flagged: " + ", ".join(
            str(f.pair) for f in s.flagged_pairs)
        lines.append(f"  courtside {method:<16}{s.rms_px:8.3f}{s.epipolar_px:13.3f}"
                     f"{s.baseline_m:12.4f}{s.baseline_3sigma_m:10.4f}  {verdict}")
    both = [i for i in range(len(ld)) if ld[i].found and rd[i].found]
    obj = [board.object_points().astype(np.float32)] * len(both)
    pl = [ld[i].corners.astype(np.float32) for i in both]
    pr = [rd[i].corners.astype(np.float32) for i in both]
    _, K1, D1, _, _ = cv2.calibrateCamera(obj, pl, size, None, None)
    _, K2, D2, _, _ = cv2.calibrateCamera(obj, pr, size, None, None)
    r, K1, D1, K2, D2, _R, T, _E, F = cv2.stereoCalibrate(
        obj, pl, pr, K1, D1, K2, D2, size, flags=cv2.CALIB_FIX_INTRINSIC)
    ul = np.concatenate([cv2.undistortPoints(p, K1, D1, P=K1).reshape(-1, 2) for p in pl])
    ur = np.concatenate([cv2.undistortPoints(p, K2, D2, P=K2).reshape(-1, 2) for p in pr])
    lr = cv2.computeCorrespondEpilines(ul.reshape(-1, 1, 2), 1, F).reshape(-1, 3)
    ll = cv2.computeCorrespondEpilines(ur.reshape(-1, 1, 2), 2, F).reshape(-1, 3)
    epi = 0.5 * (np.abs(np.sum(lr[:, :2] * ur, 1) + lr[:, 2])
                 + np.abs(np.sum(ll[:, :2] * ul, 1) + ll[:, 2]))
    lines.append(f"  {'cv2.stereoCalibrate':<26}{r:8.3f}{epi.mean():13.3f}"
                 f"{np.linalg.norm(T):12.4f}{'':>10}  (no rigidity check)")
    return lines


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--sets", default=",".join(SETS))
    a = ap.parse_args()
    names = [n for n in a.sets.split(",") if n]
    missing = [n for n in names if not (REAL / n).is_dir()]
    if missing:
        print(f"real data sets not found: {', '.join(missing)} (expected under {REAL})")
        return 1
    jobs = [(n, c) for n in names for c in SETS[n][2]]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.jobs) as ex:
        rows = list(ex.map(run_camera, jobs))
        stereo = list(ex.map(run_stereo, [n for n in names if len(SETS[n][2]) == 2]))
    methods = ("default", "refined", "opencv classic 11x11", "opencv SB")
    for r in rows:
        print(f"\n{r['set']} / {r['camera']} ({r['views']} views)")
        print(f"  {'method':<22}{'RMS px':>8}{'LOO own':>9}{'LOO common':>12}"
              f"{'fx':>11}{'+-3sigma':>10}{'time s':>8}  model")
        for m in methods:
            v = r[m]
            print(f"  {m:<22}{v['rms']:8.4f}{v['loo_own']:9.4f}{v['loo_common']:12.4f}"
                  f"{v['fx']:11.2f}{v['fx3']:10.2f}{v['time']:8.3f}  {v['model']}")
        best = min(r[m]["loo_common"] for m in methods[2:])
        print(f"  refined LOO / OpenCV's best LOO: own corners "
              f"{r['refined']['loo_own'] / min(r[m]['loo_own'] for m in methods[2:]):.2f}, "
              f"common corners {r['refined']['loo_common'] / best:.2f}")
        if r["set"] in FX_PUBLISHED:
            ref = FX_PUBLISHED[r["set"]]
            print(f"  refined fx vs the published {ref}: "
                  f"{100 * (r['refined']['fx'] - ref) / ref:+.2f}%")
    for lines in stereo:
        print("\n".join(lines))
    print(f"\nin {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
