"""Calibration of the real photographs in ``../shared/data/real``: in-sample RMS,
leave-one-view-out prediction RMS and fx +- 3 sigma for courtside default, courtside refined
and cv2.calibrateCamera (OpenCV's classic detector with 11x11 cornerSubPix, and its SB
detector); then, for both stereo sets, the stereo RMS, epipolar error, baseline and rig
verdict beside cv2.stereoCalibrate. Every OpenCV call is given explicit stopping criteria
(1000 iterations or a step of 1e-12).

Leave-one-out: each view in turn is left out, the method calibrates on the others, and the
held-out view's corners are predicted (only its board pose is fitted, intrinsics frozen).
"own corners" predicts each method's own corners of that view (the refined method re-locates
them with the model trained without the view); "common corners" predicts the same OpenCV
classic 11x11 corners for every method, so that better corners alone cannot win.

Stereo: OpenCV is given what courtside is given. Each camera is calibrated on every view in
which it shows the board, then cv2.stereoCalibrate (intrinsics held, as ours holds them)
solves on the pairs the courtside method kept. Both rigs are then measured one way, on the
corners our detector found: the RMS over both views with each pair's board pose fitted to
the rig, and the mean symmetric epipolar distance, on the pairs kept and on every pair in
which both views show the board.

Targets: on every camera, courtside refined's leave-one-out RMS on common corners is no
larger than OpenCV's best (a ratio of at most 1); on each stereo set, its epipolar error on
the pairs it kept is no larger than cv2.stereoCalibrate's on the same pairs.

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
from scipy.optimize import least_squares

sys.path.insert(0, str(Path(__file__).resolve().parent))
from support.calibration import OPENCV_CRITERIA, opencv_detect, rms
from support.common import Bench

from courtside.core.board.detection import detect_views
from courtside.core.board.spec import BoardSpec
from courtside.core.calibration.board_warp import BoardWarp
from courtside.core.calibration.bundle_adjust import bundle_adjust
from courtside.core.calibration.control_points import symmetric_corners
from courtside.core.calibration.pipeline import calibrate
from courtside.core.calibration.stereo import stereo_calibrate
from courtside.core.files.images import read_images
from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.epipolar import fundamental_matrix, symmetric_epipolar_distance
from courtside.core.geometry.rotations import rotation_from_rvec

REAL = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "real"
SETS = {  # name: (board, square, cameras)
    "opencv-left": ((9, 6), 0.030, ("left",)),
    "stereo-wide": ((9, 6), 0.024, ("left", "right")),
    "stereo-near": ((6, 9), 0.024, ("left", "right")),
}


def _predict(camera: CameraModel, board: BoardSpec, corners: np.ndarray,
             warp: BoardWarp | None = None) -> np.ndarray:
    """Residuals of held-out corners with the intrinsics (and the board's bow, when the
    method estimated one) frozen: pose from PnP, then LM."""
    obj = board.object_points()
    _ok, rv, tv = cv2.solvePnP(obj, *camera.opencv_points(corners))
    fit = bundle_adjust(camera, [cv2.Rodrigues(rv)[0]], [tv.reshape(3)], [obj], [corners],
                        free=(), warp=warp)
    return fit.all_residuals


def _opencv(board, corners, size):
    obj = [board.object_points().astype(np.float32)] * len(corners)
    img = [c.astype(np.float32).reshape(-1, 1, 2) for c in corners]
    out = cv2.calibrateCameraExtended(obj, img, size, None, None, criteria=OPENCV_CRITERIA)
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
            trained = calibrate(train, board, size, method=method, images=timgs)
            m, warp = trained.camera, trained.warp
            corners = dets[i].corners
            if method == "refined":  # re-locate the held-out corners with the trained model
                _ok, rv, tv = cv2.solvePnP(board.object_points(), *m.opencv_points(corners))
                c2 = symmetric_corners(images[i], m, cv2.Rodrigues(rv)[0], tv.reshape(3), board,
                                       warp=warp)
                corners = np.where(np.isfinite(c2), c2, corners)
            own.append(_predict(m, board, corners, warp))
            if common[i] is not None:
                com.append(_predict(m, board, common[i], warp))
        out[method] = dict(rms=res.rms_px, loo_own=rms(np.concatenate(own)),
                           loo_common=rms(np.concatenate(com)), fx=res.camera.fx,
                           fx3=res.sigma3.fx, time=dt,
                           model=f"{res.camera.model} {'+'.join(res.estimated)}",
                           warp_mm=None if res.warp is None else (1e3 * res.warp.warp_m).tolist(),
                           warp_3sigma_mm=None if res.warp_sigma3_m is None else
                           (1e3 * res.warp_sigma3_m).tolist(),
                           warning=res.model_check.warning)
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


def _pair_residuals(cam_l: CameraModel, cam_r: CameraModel, R: np.ndarray, t: np.ndarray,
                obj: np.ndarray, uv_l: np.ndarray, uv_r: np.ndarray) -> np.ndarray:
    """The residuals of one pair, shape (2N, 2), with the board pose that fits both views
    best for the given rig (``x_r = R x_l + t``): PnP in the left view, then LM over both."""
    _ok, rv, tv = cv2.solvePnP(obj, *cam_l.opencv_points(uv_l))

    def res(x):
        Rb = rotation_from_rvec(x[:3])
        return np.concatenate([cam_l.project(obj, Rb, x[3:]) - uv_l,
                               cam_r.project(obj, R @ Rb, R @ x[3:] + t) - uv_r]).ravel()

    fit = least_squares(res, np.concatenate([rv.ravel(), tv.ravel()]), method="lm")
    return fit.fun.reshape(-1, 2)


def rig_figures(rig: tuple, obj: np.ndarray, uv_l: list[np.ndarray], uv_r: list[np.ndarray]
                ) -> dict:
    """Stereo RMS and epipolar error of a rig on given pairs, measured one way for every
    method: the RMS over the corners of both views with each pair's board pose fitted to
    the rig, and the mean symmetric epipolar distance (undistorted pixels).

    Parameters
    ----------
    rig : (CameraModel, CameraModel, ndarray (3, 3), ndarray (3,))
        Left and right camera, and ``R, t`` with ``x_r = R x_l + t``.
    obj : ndarray, shape (N, 3)
    uv_l, uv_r : list of ndarray, shape (N, 2)
        The corners of each pair in each view.
    """
    cam_l, cam_r, R, t = rig
    res = np.concatenate([_pair_residuals(cam_l, cam_r, R, t, obj, a, b)
                          for a, b in zip(uv_l, uv_r, strict=True)])
    F = fundamental_matrix(cam_l, cam_r, R, t)
    epi = np.concatenate([symmetric_epipolar_distance(F, cam_l.undistort_pixels(a),
                                                      cam_r.undistort_pixels(b))
                          for a, b in zip(uv_l, uv_r, strict=True)])
    return {"pairs": len(uv_l), "rms_px": rms(res), "epipolar_px": float(epi.mean()),
            "baseline_m": float(np.linalg.norm(t))}


def _opencv_rig(obj, found_l, found_r, pairs, size) -> tuple:
    """OpenCV given what courtside is given: each camera calibrated on every view in which
    it found the board, then ``cv2.stereoCalibrate`` (intrinsics held, as ours holds them)
    on ``pairs``; both with :data:`OPENCV_CRITERIA`."""
    cams = []
    for found in (found_l, found_r):
        img = [c.astype(np.float32).reshape(-1, 1, 2) for c in found.values()]
        _, K, D, _, _ = cv2.calibrateCamera([obj.astype(np.float32)] * len(img), img, size,
                                            None, None, criteria=OPENCV_CRITERIA)
        cams.append((K, D))
    (K1, D1), (K2, D2) = cams
    o = [obj.astype(np.float32)] * len(pairs)
    pl = [found_l[i].astype(np.float32).reshape(-1, 1, 2) for i in pairs]
    pr = [found_r[i].astype(np.float32).reshape(-1, 1, 2) for i in pairs]
    _r, K1, D1, K2, D2, R, T, _E, _F = cv2.stereoCalibrate(
        o, pl, pr, K1, D1, K2, D2, size, flags=cv2.CALIB_FIX_INTRINSIC,
        criteria=OPENCV_CRITERIA)
    return (CameraModel.from_matrix(K1, D1.reshape(-1)[:5], size),
            CameraModel.from_matrix(K2, D2.reshape(-1)[:5], size), R, T.reshape(3))


def run_stereo(name: str) -> dict:
    """Both courtside methods and ``cv2.stereoCalibrate`` on one stereo set. Each
    courtside method reports on the pairs it kept; OpenCV solves on those same pairs, and
    both rigs are measured one way (:func:`rig_figures`) on those pairs and on every pair
    in which our detector found the board in both views."""
    (cols, rows), square, _ = SETS[name]
    board = BoardSpec(cols, rows, square)
    obj = board.object_points()
    lp, rp = sorted((REAL / name).glob("left*.jpg")), sorted((REAL / name).glob("right*.jpg"))
    li, ri = read_images(lp), read_images(rp)
    size = (li[0].shape[1], li[0].shape[0])
    ld = detect_views(li, board, [p.name for p in lp])
    rd = detect_views(ri, board, [p.name for p in rp])
    found_l = {i: d.corners for i, d in enumerate(ld) if d.found}
    found_r = {i: d.corners for i, d in enumerate(rd) if d.found}
    every = [i for i in found_l if i in found_r]
    out = {"set": name, "pairs_found": len(every), "methods": {}}
    for method in ("default", "refined"):
        st = stereo_calibrate(ld, rd, board, size, size, method=method, left_images=li,
                              right_images=ri)
        s = st.rig.stereo
        kept = [p.pair for p in st.pairs if not p.flagged]
        ours = (st.rig.cameras[0].camera, st.rig.cameras[1].camera, st.R_right_left,
                st.t_right_left)
        ref = _opencv_rig(obj, found_l, found_r, kept, size)
        measured = {}
        for label, rig in (("courtside", ours), ("opencv", ref)):
            for on, idx in (("kept", kept), ("all", every)):
                measured[f"{label}_{on}"] = rig_figures(
                    rig, obj, [found_l[i] for i in idx], [found_r[i] for i in idx])
        out["methods"][method] = {
            "own_report": {"rms_px": s.rms_px, "epipolar_px": s.epipolar_px,
                           "baseline_m": s.baseline_m, "baseline_3sigma_m": s.baseline_3sigma_m,
                           "pairs_used": s.pairs_used, "rigid": s.rigid,
                           "flagged_pairs": [f.pair for f in s.flagged_pairs]},
            "kept_pairs": kept, **measured}
    return out


def print_stereo(r: dict) -> None:
    print(f"\n{r['set']}: stereo ({r['pairs_found']} pairs with the board found in both views)")
    for method, m in r["methods"].items():
        own = m["own_report"]
        verdict = "rigid" if own["rigid"] else "NOT rigid, pairs flagged: " + ", ".join(
            str(p) for p in own["flagged_pairs"])
        print(f"  courtside {method}, as it reports itself: RMS {own['rms_px']:.3f} px, "
              f"epipolar {own['epipolar_px']:.3f} px on its {own['pairs_used']} pairs, "
              f"baseline {own['baseline_m']:.4f} ± {own['baseline_3sigma_m']:.4f} m (3 "
              f"sigma); {verdict}")
        print(f"    measured one way, detected corners{'':<9}{'pairs':>6}{'RMS px':>9}"
              f"{'epipolar px':>13}{'baseline m':>12}")
        for key, label in (("courtside_kept", f"courtside {method}, its pairs"),
                           ("opencv_kept", "cv2.stereoCalibrate, the same pairs"),
                           ("courtside_all", f"courtside {method}, every pair"),
                           ("opencv_all", "cv2.stereoCalibrate, every pair")):
            v = m[key]
            print(f"    {label:<41}{v['pairs']:6d}{v['rms_px']:9.3f}{v['epipolar_px']:13.3f}"
                  f"{v['baseline_m']:12.4f}")
    print("  (cv2.stereoCalibrate has no rigidity check; it solves on courtside's pairs)")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--sets", default=",".join(SETS))
    a = ap.parse_args()
    bench = Bench(__file__, a)
    names = [n for n in a.sets.split(",") if n]
    unknown = [n for n in names if n not in SETS]
    if unknown:
        ap.error(f"unknown set(s) {', '.join(unknown)}; the sets are {', '.join(SETS)}")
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
        for m in ("default", "refined"):
            v = r[m]
            bow = ("board held flat" if v["warp_mm"] is None else
                   "board bow {:+.3f} +- {:.3f} mm along x, {:+.3f} +- {:.3f} mm along y".format(
                       v["warp_mm"][0], v["warp_3sigma_mm"][0], v["warp_mm"][1],
                       v["warp_3sigma_mm"][1]))
            print(f"  courtside {m}: {bow}; model check: {v['warning'] or 'no warning'}")
        own = r["refined"]["loo_own"] / min(r[m]["loo_own"] for m in methods[2:])
        common = r["refined"]["loo_common"] / min(r[m]["loo_common"] for m in methods[2:])
        print(f"  refined LOO / OpenCV's best LOO: own corners {own:.2f}, common corners "
              f"{common:.2f}")
        key = f"{r['set']}/{r['camera']}"
        bench.figure(key, r)
        bench.target(f"loo_ratio[{key}]", f"{key}: leave-one-out RMS on common corners, "
                     "courtside refined over OpenCV's best", common, "<=", 1.0, "x")
    for r in stereo:
        print_stereo(r)
        bench.figure(f"{r['set']}/stereo", r)
        m = r["methods"]["refined"]
        bench.target(f"epipolar_ratio[{r['set']}]", f"{r['set']}: epipolar error on the "
                     "pairs it kept, courtside refined over cv2.stereoCalibrate on the same "
                     "pairs", m["courtside_kept"]["epipolar_px"] / m["opencv_kept"]["epipolar_px"],
                     "<=", 1.0, "x")
    print(f"\nin {time.perf_counter() - t0:.0f} s")
    return bench.finish()


if __name__ == "__main__":
    sys.exit(main())
