"""An installation set up as a technician would: each camera calibrated on its own from
rendered checkerboard views (``courtside calibrate``), then registered on the painted lines
from 4 rough clicks (``courtside register-court --camera ... --court-image ... --points``)."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import cv2
import numpy as np

from courtside.core.cli.main import main as courtside
from courtside.core.geometry.rig import PosedCamera, Rig
from courtside.core.io.rig_file import load_rig
from courtside.core.synth.installation import (
    CALIBRATION_BOARD,
    COURT_CAPTURE_POSES,
    COURT_CAPTURE_VIEWS,
    Installation,
    clicked_points,
    render_calibration_views,
    render_installation_images,
    write_calibration_views,
)


def quiet(argv: list[str]) -> tuple[int, str]:
    """Run ``courtside ARGV`` without its output; its exit code and last error line."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = courtside(argv)
    return code, err.getvalue().strip().splitlines()[-1] if code else ""


def true_rig(inst: Installation) -> Rig:
    return Rig(tuple(PosedCamera(c.name, c.camera, c.R_cam_court, c.t_cam_court)
                     for c in inst.cameras), "court")


def register_end_to_end(inst: Installation, tmp: Path, rng: np.random.Generator,
                        wrong_corner: bool = False) -> tuple[Rig | None, str]:
    """Calibrate and register ``inst``'s cameras by the command line; the rig, or None and
    the error."""
    images = render_installation_images(inst)
    views = write_calibration_views(
        render_calibration_views(inst, n_views=COURT_CAPTURE_VIEWS,
                                 pose_options=COURT_CAPTURE_POSES),
        tmp / "views")
    args = []
    for c in inst.cameras:
        code, err = quiet(["calibrate", str(views[c.name][0].parent), "--board",
                           f"{CALIBRATION_BOARD.cols}x{CALIBRATION_BOARD.rows}",
                           "--square", str(CALIBRATION_BOARD.square_m), "--method", "refined",
                           "--out", str(tmp / f"{c.name}.json")])
        if code:
            return None, f"calibrate {c.name}: {err}"
        cv2.imwrite(str(tmp / f"{c.name}.png"), images[c.name].image)
        args += ["--camera", f"{c.name}={tmp / (c.name + '.json')}",
                 "--court-image", f"{c.name}={tmp / (c.name + '.png')}"]
    clicks = {c.name: clicked_points(images[c.name], rng, 4, 3.0, wrong_corner=wrong_corner)
              for c in inst.cameras}
    (tmp / "clicks.json").write_text(json.dumps(clicks))
    code, err = quiet(["register-court", *args, "--points", str(tmp / "clicks.json"),
                       "--out", str(tmp / "rig.json")])
    if code:
        return None, f"register-court: {err}"
    return load_rig(tmp / "rig.json"), ""
