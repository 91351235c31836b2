"""``courtside register-court``: pose a calibrated rig in the court frame."""

from __future__ import annotations

import sys

from ..court.model import list_keypoints
from ..court.registration import load_points, register_court
from ..errors import CourtsideError
from ..io.rig_file import load_rig, save_rig


def cmd_register_court(args) -> int:
    if args.list_keypoints:
        width = max(len(name) for name, _ in list_keypoints())
        for name, xyz in list_keypoints():
            print(f"{name:<{width}}  {xyz[0]:7.3f}  {xyz[1]:7.3f}  {xyz[2]:6.3f}")
        return 0
    missing = [opt for opt in ("rig", "points", "out") if getattr(args, opt) is None]
    if missing:
        raise CourtsideError("register-court needs " + ", ".join(f"--{m}" for m in missing)
                             + " (or --list-keypoints to see the keypoint names)")
    rig = load_rig(args.rig)
    points = load_points(args.points)
    reg = register_court(rig, points, max_px=args.max_px, point_sigma_px=args.point_sigma_px)
    for cam, errs in reg.per_point_px.items():
        print(f"camera {cam}: reprojection error per keypoint (px)")
        width = max(len(k) for k in errs)
        for name, err in errs.items():
            print(f"  {name:<{width}}  {err:6.2f}")
    print(f"rms {reg.rms_px:.2f} px")
    if len(reg.rig.cameras) >= 2:
        first, second = reg.rig.cameras[0].name, reg.rig.cameras[1].name
        line = f"relative pose of camera {second} w.r.t. {first}: {reg.relative_pose}"
        if reg.relative_pose_moved_sigmas is not None:
            line += (f" with the stereo calibration (clicks at {args.point_sigma_px:g} px): "
                     f"moved {reg.relative_pose_moved_deg:.3f} deg, "
                     f"{reg.relative_pose_moved_mm:.1f} mm "
                     f"({reg.relative_pose_moved_sigmas:.1f} sigma)")
        print(line)
    for cam, pos in reg.camera_positions.items():
        print(f"camera {cam} at x={pos[0]:.3f} y={pos[1]:.3f} z={pos[2]:.3f} m (court frame)")
    for w in reg.warnings:
        sys.stderr.write(f"courtside: warning: {w}\n")
    save_rig(args.out, reg.rig)
    print(f"wrote {args.out}")
    return 0


def add_parser(sub) -> None:
    q = sub.add_parser("register-court",
                       help="pose a calibrated rig in the court frame from clicked keypoints")
    q.add_argument("--rig", metavar="RIG.json", help="the calibrated rig (courtside.rig/1)")
    q.add_argument("--points", metavar="POINTS.json",
                   help='clicked keypoints: {"left": {"KEYPOINT": [u, v], ...}, "right": ...}')
    q.add_argument("--out", metavar="RIG.json", help="the rig in the court frame")
    q.add_argument("--max-px", type=float, default=3.0, metavar="PX",
                   help="refuse if any keypoint reprojects further than this (default: 3)")
    q.add_argument("--point-sigma-px", type=float, default=1.0, metavar="PX",
                   help="noise of a clicked keypoint, which weighs the clicks against the "
                   "stereo calibration's relative pose when the rig holds its covariance "
                   "(default: 1)")
    q.add_argument("--list-keypoints", action="store_true",
                   help="print every keypoint name with its court coordinates and exit")
    q.set_defaults(func=cmd_register_court)
