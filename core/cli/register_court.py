"""``courtside register-court``: pose calibrated cameras in the court frame.

Two forms (docs/design.md):

- ``--rig RIG.json --points POINTS.json [--court-image NAME=IMAGE ...]``: a stereo rig,
  its relative pose kept as a prior;
- ``--camera NAME=CAMERA.json ... --court-image NAME=IMAGE ... [--points POINTS.json]``:
  cameras calibrated one by one, standing anywhere around the court.

With court images each camera's pose is refined on the painted lines; without clicks the
court is found in the image.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from ..court.installation import InstallationRegistration, pose_moves, register_installation
from ..court.line_edges import COURTS
from ..court.line_fit import position_covariance
from ..court.model import list_keypoints
from ..court.registration import load_points, register_court
from ..errors import CourtsideError, InputFileError
from ..files.court_frame import read_court_frame
from ..geometry.rig import CameraRegistration, RegistrationReport, Rig
from ..io.camera_file import load_camera
from ..io.rig_file import load_rig, save_rig
from .progress_bar import ProgressBar

#: Default click noise: clicks alone pose the cameras / clicks only start a line fit.
POINTS_ONLY_SIGMA_PX = 1.0
LINE_START_SIGMA_PX = 3.0


def _named(values: list[str] | None, option: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for v in values or []:
        name, sep, path = v.partition("=")
        if not sep or not name or not path:
            raise CourtsideError(f"{option} takes NAME=PATH (for example {option} left=a.png),"
                                 f" got {v!r}")
        if name in out:
            raise CourtsideError(f"{option} names camera {name!r} twice")
        out[name] = path
    return out


def _print_keypoints() -> int:
    width = max(len(name) for name, _ in list_keypoints())
    for name, xyz in list_keypoints():
        print(f"{name:<{width}}  {xyz[0]:7.3f}  {xyz[1]:7.3f}  {xyz[2]:6.3f}")
    return 0


def _previous(args) -> Rig | None:
    """The installation's previous registration: ``--previous``, or the rig at ``--out``."""
    path = args.previous or (args.out if Path(args.out).is_file() else None)
    if path is None:
        return None
    try:
        rig = load_rig(path)
    except CourtsideError:
        if args.previous:
            raise
        return None          # --out is about to be replaced by a registered rig anyway
    if rig.frame != "court" and args.previous:
        raise CourtsideError(f"--previous {args.previous} is a rig in the {rig.frame!r} frame, "
                             "not a court registration; give a rig written by register-court")
    return rig if rig.frame == "court" else None


def _images(args, names: list[str]) -> dict[str, np.ndarray]:
    paths = _named(args.court_image, "--court-image")
    unknown = sorted(set(paths) - set(names))
    if unknown:
        raise CourtsideError(f"--court-image names camera(s) {', '.join(unknown)}, which are "
                             f"not registered here (the cameras: {', '.join(names)})")
    return {n: read_court_frame(p) for n, p in paths.items()}


def _report_points_only(args, rig: Rig, points, previous: Rig | None
                        ) -> tuple[Rig, list[str]]:
    """The ``--rig`` form without images: clicks alone, jointly with the stereo prior."""
    sigma = args.point_sigma_px or POINTS_ONLY_SIGMA_PX
    reg = register_court(rig, points, max_px=args.max_px, point_sigma_px=sigma,
                         court=args.court)
    for cam, errs in reg.per_point_px.items():
        print(f"camera {cam}: reprojection error per keypoint (px)")
        width = max(len(k) for k in errs)
        for name, err in errs.items():
            print(f"  {name:<{width}}  {err:6.2f}")
    print(f"rms {reg.rms_px:.2f} px")
    first, second = reg.rig.cameras[0].name, reg.rig.cameras[1].name
    line = f"relative pose of camera {second} w.r.t. {first}: {reg.relative_pose}"
    if reg.relative_pose_moved_sigmas is not None:
        line += (f" with the stereo calibration (clicks at {sigma:g} px): "
                 f"moved {reg.relative_pose_moved_deg:.3f} deg, "
                 f"{reg.relative_pose_moved_mm:.1f} mm "
                 f"({reg.relative_pose_moved_sigmas:.1f} sigma)")
    print(line)
    cams = []
    for c in reg.rig.cameras:
        cov = reg.pose_cov[c.name]
        pos3 = 3.0 * np.sqrt(np.clip(np.diag(position_covariance(
            c.R_cam_world, c.t_cam_world, cov)), 0, None))
        rot3 = 3.0 * math.degrees(math.sqrt(max(np.linalg.eigvalsh(cov[:3, :3]).max(), 0.0)))
        cams.append(CameraRegistration(c.name, tuple(map(float, c.centre_world)),
                                       tuple(map(float, pos3)), rot3, None, (),
                                       tuple(tuple(map(float, r)) for r in cov)))
        print(f"camera {c.name} at x={c.centre_world[0]:.3f} y={c.centre_world[1]:.3f} "
              f"z={c.centre_world[2]:.3f} m (court frame), +-{1000 * pos3.max():.0f} mm, "
              f"rotation +-{rot3:.3f} deg (3 sigma)")
    out = Rig(reg.rig.cameras, "court", reg.rig.stereo, RegistrationReport("points",
                                                                          tuple(cams)))
    return out, list(reg.warnings) + _moved(out, previous)


def _moved(rig: Rig, previous: Rig | None) -> list[str]:
    """Warnings for cameras whose clicks-only pose disagrees with the previous registration."""
    if previous is None:
        return []
    return pose_moves([(c.name, c.R_cam_world, c.t_cam_world,
                        rig.registration.camera(c.name).pose_covariance())
                       for c in rig.cameras], previous)


def _print_installation(result: InstallationRegistration) -> None:
    for c in result.cameras:
        how = {"clicks": "from its clicks", "found": "from the court found in its image"}
        p, s3 = c.position_m, c.position_3sigma_m
        print(f"camera {c.name}: posed {how[c.start]}"
              + (", refined on the lines" if c.line_fit is not None else ""))
        print(f"  at x={p[0]:.3f} y={p[1]:.3f} z={p[2]:.3f} m (court frame), 3 sigma "
              f"{1000 * s3[0]:.1f} / {1000 * s3[1]:.1f} / {1000 * s3[2]:.1f} mm; rotation "
              f"3 sigma {c.rotation_3sigma_deg:.4f} deg")
        if c.line_fit is not None:
            print(f"  edge rms {c.edge_rms_px:.3f} px (noise {c.line_fit.noise_px:.3f} px)")
            width = max(len(n) for n in c.lines)
            print(f"  {'line':<{width}}  points  rms px  width mm (3 sigma)")
            for n, ln in c.lines.items():
                if ln.edge_points == 0:
                    continue
                note = "" if ln.width_measured else "  (centre only: width inferred)"
                print(f"  {n:<{width}}  {ln.edge_points:6d}  {ln.rms_px:6.3f}  "
                      f"{1000 * ln.width_m:6.1f} +- {1000 * ln.width_3sigma_m:.1f}{note}")
        if c.click_residuals_px:
            listed = ", ".join(f"{k} {e:.1f}" for k, e in c.click_residuals_px.items())
            print(f"  clicks, px from the final pose: {listed}")


def cmd_register_court(args) -> int:
    if args.list_keypoints:
        return _print_keypoints()
    if args.out is None:
        raise CourtsideError("register-court needs --out RIG.json (or --list-keypoints to see "
                             "the keypoint names)")
    if bool(args.rig) == bool(args.camera):
        raise CourtsideError("register-court needs either --rig RIG.json (a stereo rig) or "
                             "--camera NAME=CAMERA.json for each camera, not both")
    if args.point_sigma_px is not None and not (math.isfinite(args.point_sigma_px)
                                                and args.point_sigma_px > 0):
        raise CourtsideError(f"--point-sigma-px must be a positive number of pixels, got "
                             f"{args.point_sigma_px:g}")
    points = load_points(args.points) if args.points else None
    previous = _previous(args)
    stereo_rig = None
    if args.rig:
        stereo_rig = load_rig(args.rig)
        cameras = [(c.name, c.camera) for c in stereo_rig.cameras]
        sigmas = None
    else:
        files = _named(args.camera, "--camera")
        cameras, sigmas = [], {}
        for name, path in files.items():
            if not Path(path).is_file():
                raise InputFileError(f"--camera {name}={path}: no such file; give a camera "
                                     "file written by courtside calibrate")
            result = load_camera(path)
            cameras.append((name, result.camera))
            sigmas[name] = result.intrinsics_sigma()
    names = [n for n, _ in cameras]
    images = _images(args, names)
    if stereo_rig is not None and not images:
        if points is None:
            raise CourtsideError("register-court --rig needs --points POINTS.json or "
                                 "--court-image NAME=IMAGE for its cameras")
        rig, warnings = _report_points_only(args, stereo_rig, points, previous)
    else:
        if args.max_px is not None:
            raise CourtsideError("--max-px applies to a stereo rig registered on clicks alone "
                                 "(--rig without --court-image); here the clicks are tested "
                                 "at --point-sigma-px")
        bar = ProgressBar("registering")
        try:
            result = register_installation(
                cameras, images=images, points=points,
                point_sigma_px=args.point_sigma_px or (
                    LINE_START_SIGMA_PX if images else POINTS_ONLY_SIGMA_PX),
                stereo_rig=stereo_rig, previous=previous,
                refine_distortion=args.refine_distortion,
                refine_principal_point=args.refine_principal_point, intrinsics_sigma=sigmas,
                court=args.court, progress=bar)
        finally:
            bar.close()
        _print_installation(result)
        rig, warnings = result.rig, list(result.warnings)
    for w in warnings:
        sys.stderr.write(f"courtside: warning: {w}\n")
    save_rig(args.out, rig)
    print(f"wrote {args.out} (registration: {rig.registration.method})")
    return 0


def add_parser(sub) -> None:
    q = sub.add_parser("register-court",
                       help="pose calibrated cameras in the court frame, on clicked keypoints "
                       "and the painted lines")
    q.add_argument("--rig", metavar="RIG.json", help="a calibrated stereo rig "
                   "(courtside stereo-calibrate); its relative pose is kept as a prior")
    q.add_argument("--camera", action="append", metavar="NAME=CAMERA.json",
                   help="a camera calibrated on its own (courtside calibrate); once per "
                   "camera, in the rig's order (track --left/--right read the first two)")
    q.add_argument("--court-image", action="append", metavar="NAME=IMAGE",
                   help="a frame of the court from that camera (PNG, JPEG or VIDEO@FRAME): "
                   "its pose is refined on the painted lines")
    q.add_argument("--points", metavar="POINTS.json",
                   help='clicked keypoints: {"left": {"KEYPOINT": [u, v], ...}, ...}; without '
                   "them the court is found in the images")
    q.add_argument("--court", choices=COURTS, default="doubles",
                   help="doubles: every line painted (default); singles: no doubles sidelines")
    q.add_argument("--out", metavar="RIG.json", help="the rig in the court frame")
    q.add_argument("--previous", metavar="RIG.json",
                   help="the installation's previous registration: a camera that moved since "
                   "is reported (default: the rig already at --out, if registered)")
    q.add_argument("--point-sigma-px", type=float, default=None, metavar="PX",
                   help=f"noise of a clicked keypoint: it scales the test that refuses a "
                   f"click the others contradict (default: {POINTS_ONLY_SIGMA_PX:g} px for "
                   f"clicks alone, {LINE_START_SIGMA_PX:g} px when they only start the fit "
                   "on the lines)")
    q.add_argument("--max-px", type=float, default=None, metavar="PX",
                   help="with clicks alone: refuse any keypoint that reprojects further than "
                   "this, in place of the test scaled to --point-sigma-px")
    q.add_argument("--refine-distortion", action="store_true",
                   help="also refine k1 and k2 on the lines, with the calibration as a prior")
    q.add_argument("--refine-principal-point", action="store_true",
                   help="also refine cx and cy on the lines, with the calibration as a prior "
                   "(a principal point off by d px turns the camera by d/f rad)")
    q.add_argument("--list-keypoints", action="store_true",
                   help="print every keypoint name with its court coordinates and exit")
    q.set_defaults(func=cmd_register_court)
