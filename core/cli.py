"""The ``courtside`` command line. Bad input prints one line to stderr and exits 2."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from . import __version__
from .errors import CourtsideError


class ProgressBar:
    """A one-line progress bar on stderr (plain lines when stderr is not a terminal)."""

    def __init__(self, label: str, stream=None) -> None:
        self.label = label
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.start = time.monotonic()
        self.last_pct = -10

    def __call__(self, fraction: float, message: str) -> None:
        pct = int(100 * fraction)
        if self.tty:
            width = 30
            fill = int(width * fraction)
            self.stream.write(f"\r{self.label} [{'#' * fill}{'.' * (width - fill)}] {pct:3d}% "
                              f"{message[:50]:<50}")
            self.stream.flush()
        elif pct >= self.last_pct + 10 or pct == 100:
            self.last_pct = pct
            self.stream.write(f"{self.label}: {pct:3d}% {message}\n")
            self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write(f"\r{self.label}: done in {time.monotonic() - self.start:.1f} s"
                              + " " * 70 + "\n")
            self.stream.flush()


def _board(args):
    from .board_spec import BoardSpec

    return BoardSpec.parse(args.board, args.square)


def _detect(paths: Sequence[Path], board, detector: str, label: str):
    from .board import detect_views
    from .io.images import read_images

    bar = ProgressBar(f"reading {label}")
    images = read_images(paths)
    bar.close()
    bar = ProgressBar(f"detecting {label}")
    dets = detect_views(images, board, [p.name for p in paths], detector=detector, progress=bar)
    bar.close()
    if not any(d.found for d in dets):
        from .errors import BoardNotFoundError

        hint = ""
        if board.cols != board.rows:
            from .board import detect_corners
            from .board_spec import BoardSpec

            swapped = BoardSpec(board.rows, board.cols, board.square_m)
            if detect_corners(images[0], swapped, detector=detector).found:
                hint = f" (it looks like {board.rows}x{board.cols}: try --board " \
                       f"{board.rows}x{board.cols})"
        raise BoardNotFoundError(
            f"no {board.cols}x{board.rows} board found in any of the {len(paths)} {label}"
            f"{hint}; --board counts inner corners, for example 9x6 for a 10x7-square board")
    return images, dets


def cmd_calibrate(args) -> int:
    from .calibration.pipeline import calibrate
    from .io.camera_file import save_camera
    from .io.images import expand_image_paths
    from .report_text import calibration_table

    board = _board(args)
    paths = expand_image_paths(args.images)
    images, dets = _detect(paths, board, args.detector, "images")
    size = (images[0].shape[1], images[0].shape[0])
    bar = ProgressBar(f"calibrating ({args.method})")
    result = calibrate(dets, board, size, method=args.method, images=images, progress=bar)
    bar.close()
    print(calibration_table(result))
    save_camera(args.out, result)
    print(f"wrote {args.out}")
    return 0


def cmd_stereo(args) -> int:
    from .calibration.stereo import stereo_calibrate
    from .io.images import expand_image_paths
    from .io.rig_file import save_rig
    from .report_text import calibration_table, stereo_table

    board = _board(args)
    lp, rp = expand_image_paths(args.left), expand_image_paths(args.right)
    if len(lp) != len(rp):
        raise CourtsideError(f"{len(lp)} left images but {len(rp)} right images; give them in "
                             "pairs, sorted by name in the same order")
    li, ld = _detect(lp, board, args.detector, "left images")
    ri, rd = _detect(rp, board, args.detector, "right images")
    bar = ProgressBar(f"stereo calibration ({args.method})")
    st = stereo_calibrate(ld, rd, board, (li[0].shape[1], li[0].shape[0]),
                          (ri[0].shape[1], ri[0].shape[0]), method=args.method,
                          left_images=li, right_images=ri, progress=bar)
    bar.close()
    print("Left camera\n" + calibration_table(st.left))
    print("Right camera\n" + calibration_table(st.right))
    print(stereo_table(st))
    save_rig(args.out, st.rig)
    print(f"wrote {args.out}")
    return 0


def cmd_export(args) -> int:
    import json

    from .io.camera_file import load_camera
    from .io.exports import export_camera, export_rig
    from .io.rig_file import load_rig

    src = Path(args.source)
    kind = None
    try:
        with open(src, encoding="utf-8") as fh:
            kind = json.load(fh).get("format")
    except (OSError, ValueError, AttributeError):
        kind = None  # load_rig below reports what is wrong with the file
    if kind == "courtside.camera/1":
        written = export_camera(load_camera(src), args.to, args.out)
    else:
        written = export_rig(load_rig(src), args.to, args.out)
    for p in written:
        print(f"wrote {p}")
    return 0


def cmd_register_court(args) -> int:
    if args.list_keypoints:
        from .court import list_keypoints

        width = max(len(name) for name, _ in list_keypoints())
        for name, xyz in list_keypoints():
            print(f"{name:<{width}}  {xyz[0]:7.3f}  {xyz[1]:7.3f}  {xyz[2]:6.3f}")
        return 0
    missing = [opt for opt in ("rig", "points", "out") if getattr(args, opt) is None]
    if missing:
        raise CourtsideError("register-court needs " + ", ".join(f"--{m}" for m in missing)
                             + " (or --list-keypoints to see the keypoint names)")
    from .court_registration import load_points, register_court
    from .io.rig_file import load_rig, save_rig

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


def cmd_demo(args) -> int:
    from .demo import run_demo

    bar = ProgressBar("demo")
    report = run_demo(Path(args.out), progress=bar)
    bar.close()
    print(f"report: {report}")
    return 0


def cmd_track(args) -> int:
    from .io.rig_file import load_rig
    from .io.track_file import save_track
    from .tracking.frames import FrameStream
    from .tracking.parallel import track_videos

    rig = load_rig(args.rig)
    left = FrameStream(args.left)
    right = FrameStream(args.right, offset=args.offset)
    if left.size != rig.cameras[0].camera.image_size or \
            right.size != rig.cameras[1].camera.image_size:
        raise CourtsideError(
            f"the videos are {left.size[0]}x{left.size[1]} and {right.size[0]}x"
            f"{right.size[1]}, the rig's cameras {rig.cameras[0].camera.image_size} and "
            f"{rig.cameras[1].camera.image_size}; use the rig of these cameras")
    for s, name in ((left, "left"), (right, "right")):
        if s.fps is not None and abs(s.fps - args.fps) > 0.01 * args.fps:
            sys.stderr.write(f"courtside: warning: the {name} video says {s.fps:g} fps, "
                             f"tracking at --fps {args.fps:g}\n")
    bar = ProgressBar("tracking")
    n = min(len(left), len(right)) or None
    track = track_videos(rig, args.left, args.right, args.fps, offset=args.offset, n_frames=n,
                         line_set=args.court, serve_box=args.serve_box, progress=bar)
    bar.close()
    for w in track.warnings:
        sys.stderr.write(f"courtside: warning: {w}\n")
    print(f"{len(track.points)} 3D points over {track.frames} frame pairs, "
          f"{len(track.gaps)} gaps")
    for g in track.gaps:
        print(f"  gap frames {g.first_frame}-{g.last_frame}: {g.reason}")
    for b in track.bounces:
        print(f"  bounce at t={b.t:.4f} s, ({b.xy[0]:.3f}, {b.xy[1]:.3f}) m: {b.call.call} "
              f"by {1000 * b.call.margin_m:+.1f} mm from {b.call.line} "
              f"(sigma {1000 * b.call.sigma_m:.1f} mm, confidence {b.call.confidence:.3f})")
    save_track(args.out, track)
    print(f"wrote {args.out}")
    return 0


def cmd_gui(args) -> int:
    try:
        from app.main import main as gui_main
    except ImportError as exc:
        raise CourtsideError(f"the desktop application cannot start: {exc}; run "
                             "`make demo` to install what it needs") from None
    return gui_main(args.session)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="courtside", description=(
        "Electronic line calling on binocular stereo vision: camera and stereo calibration."))
    p.add_argument("--version", action="version", version=f"courtside {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def board_args(q):
        q.add_argument("--board", required=True, metavar="COLSxROWS",
                       help="inner corners, e.g. 9x6")
        q.add_argument("--square", required=True, type=float, metavar="METRES",
                       help="square size in metres, e.g. 0.03")
        q.add_argument("--method", choices=("default", "refined"), default="refined",
                       help="default: Zhang + LM with the full 5-term model (what OpenCV "
                            "gives); refined: model selection, control-point refinement, "
                            "outlier rejection (default: refined)")
        q.add_argument("--detector", choices=("auto", "sb", "classic"), default="auto",
                       help="corner detector (default: auto, SB then classic)")

    q = sub.add_parser("calibrate", help="calibrate one camera from checkerboard images")
    q.add_argument("images", nargs="+", metavar="IMAGES", help="image files or folders")
    board_args(q)
    q.add_argument("--out", required=True, metavar="CAMERA.json")
    q.set_defaults(func=cmd_calibrate)

    q = sub.add_parser("stereo-calibrate", help="calibrate a stereo pair")
    q.add_argument("--left", nargs="+", required=True, metavar="IMAGES")
    q.add_argument("--right", nargs="+", required=True, metavar="IMAGES")
    board_args(q)
    q.add_argument("--out", required=True, metavar="RIG.json")
    q.set_defaults(func=cmd_stereo)

    q = sub.add_parser("export", help="export a rig or camera to another tool's format")
    q.add_argument("source", metavar="RIG.json", help="a courtside.rig/1 or camera/1 file")
    q.add_argument("--to", required=True, choices=("opencv", "ros", "kalibr", "colmap"))
    q.add_argument("--out", required=True, metavar="PATH")
    q.set_defaults(func=cmd_export)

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

    q = sub.add_parser("demo", help="the whole pipeline on the built-in demo data, headless")
    q.add_argument("--out", required=True, metavar="DIR")
    q.set_defaults(func=cmd_demo)

    q = sub.add_parser("track", help="track the ball in two synchronized videos and call "
                       "its bounces")
    q.add_argument("--rig", required=True, metavar="RIG.json",
                   help="a rig registered to the court")
    q.add_argument("--left", required=True, metavar="VIDEO_OR_DIR")
    q.add_argument("--right", required=True, metavar="VIDEO_OR_DIR")
    q.add_argument("--fps", required=True, type=float)
    q.add_argument("--offset", type=int, default=0,
                   help="frames the right camera is ahead of the left (default 0)")
    q.add_argument("--court", choices=("singles", "doubles"), default="singles")
    q.add_argument("--serve-box", choices=("near_left", "near_right", "far_left", "far_right"),
                   default=None, help="the rally starts with a serve: call its first bounce "
                   "against this service box")
    q.add_argument("--out", required=True, metavar="TRACK.json")
    q.set_defaults(func=cmd_track)

    from .beacons.cli import add_beacons_parser
    add_beacons_parser(sub)

    q = sub.add_parser("gui", help="the desktop application (no argument: the demo session)")
    q.add_argument("session", nargs="?", metavar="SESSION",
                   help="a folder of calibration images to open")
    q.set_defaults(func=cmd_gui)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except CourtsideError as exc:
        sys.stderr.write(f"\ncourtside: error: {exc}\n" if sys.stderr.isatty()
                         else f"courtside: error: {exc}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("courtside: interrupted; nothing was written\n")
        return 130


if __name__ == "__main__":
    sys.exit(main())
