"""Calibration speed and agreement with OpenCV, measured in one run.

- refined on 25 views of 54 corners (9x6), from detected corners to the result (target 3 s);
- default against cv2.calibrateCamera on the same corners, as a time ratio (target 3x);
- agreement: the default method's fx, fy, cx, cy against cv2.calibrateCamera's on the same
  corners with the same model (target 0.05 px), on rendered sets and the real sample set.

cv2.calibrateCamera is given explicit stopping criteria (1000 iterations or a step of
1e-12), so that both solvers run to convergence.

    .venv/bin/python bench/calibration_speed.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from support.calibration import OPENCV_CRITERIA
from support.common import Bench

from courtside.core.board.detection import detect_views
from courtside.core.board.spec import BoardSpec
from courtside.core.calibration.pipeline import calibrate
from courtside.core.files.images import read_images
from courtside.core.synth import default_paper_camera, default_wide_camera, render_capture

BOARD = BoardSpec(9, 6, 0.03)
REAL = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "real" / "opencv-left"


def _cv(dets, size):
    obj = [BOARD.object_points().astype(np.float32)] * len(dets)
    img = [d.corners.astype(np.float32).reshape(-1, 1, 2) for d in dets]
    t0 = time.perf_counter()
    _, K, *_ = cv2.calibrateCamera(obj, img, size, None, None, criteria=OPENCV_CRITERIA)
    return K, time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    bench = Bench(__file__, a)
    cam = default_paper_camera()
    cap = render_capture(cam, BOARD, 25, seed=25)
    imgs = [v.image for v in cap.views]
    dets = detect_views(imgs, BOARD)
    assert sum(d.found for d in dets) == 25, "all 25 rendered views should be detected"

    t_ref = []
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        calibrate(dets, BOARD, cam.image_size, method="refined", images=imgs)
        t_ref.append(time.perf_counter() - t0)
    t_def, t_cv = [], []
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        calibrate(dets, BOARD, cam.image_size, method="default")
        t_def.append(time.perf_counter() - t0)
        t_cv.append(_cv(dets, cam.image_size)[1])
    print("speed, 25 views x 54 corners (median of", a.repeat, "runs)")
    print(f"  courtside refined         {np.median(t_ref):7.3f} s   (target <= 3 s)")
    print(f"  courtside default         {np.median(t_def):7.3f} s")
    print(f"  cv2.calibrateCamera       {np.median(t_cv):7.3f} s")
    ratio = np.median(t_def) / np.median(t_cv)
    print(f"  default / OpenCV          {ratio:7.2f} x  (target <= 3x)")

    print("\nagreement of the default method with cv2.calibrateCamera, same corners and model")
    print(f"  {'set':<28}{'|dfx|':>9}{'|dfy|':>9}{'|dcx|':>9}{'|dcy|':>9}   px")
    cases = [(f"rendered paper lens, seed {s}", default_paper_camera(), s) for s in range(3)]
    cases += [(f"rendered wide lens, seed {s}", default_wide_camera(), s) for s in range(3)]
    worst = 0.0
    for label, c, s in cases:
        cp = render_capture(c, BOARD, 15, seed=100 + s)
        dd = [d for d in detect_views([v.image for v in cp.views], BOARD) if d.found]
        worst = max(worst, _agree(label, dd, c.image_size))
    if REAL.is_dir():
        dd = [d for d in detect_views(read_images(sorted(REAL.glob("*.jpg"))), BOARD) if d.found]
        worst = max(worst, _agree("real opencv-left", dd, (640, 480)))
    print(f"  worst difference {worst:.2e} px (target <= 0.05 px)")
    bench.figure("default_s", float(np.median(t_def)))
    bench.figure("opencv_s", float(np.median(t_cv)))
    bench.target("refined_s", "courtside refined, 25 views of 54 corners (median)",
                 float(np.median(t_ref)), "<=", 3.0, "s")
    bench.target("default_over_opencv", "courtside default over cv2.calibrateCamera, time",
                 float(ratio), "<=", 3.0, "x")
    bench.target("agreement_px", "largest |fx, fy, cx, cy| difference of courtside default "
                 "from cv2.calibrateCamera", worst, "<=", 0.05, "px")
    return bench.finish()


def _agree(label, dets, size) -> float:
    ours = calibrate(dets, BOARD, size, method="default").camera
    K, _ = _cv(dets, size)
    d = np.abs([ours.fx - K[0, 0], ours.fy - K[1, 1], ours.cx - K[0, 2], ours.cy - K[1, 2]])
    print(f"  {label:<28}" + "".join(f"{v:9.1e}" for v in d))
    return float(d.max())


if __name__ == "__main__":
    sys.exit(main())
