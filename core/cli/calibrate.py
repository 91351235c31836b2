"""``courtside calibrate``: one camera from checkerboard images."""

from __future__ import annotations

from ..calibration.pipeline import calibrate
from ..files.images import expand_image_paths
from ..io.camera_file import save_camera
from ..report.text import calibration_table
from .board_input import (
    add_board_args,
    board_from_args,
    detect_images,
    fit_warp_from_args,
)
from .progress_bar import ProgressBar


def cmd_calibrate(args) -> int:
    board = board_from_args(args)
    paths = expand_image_paths(args.images)
    images, dets = detect_images(paths, board, args.detector, "images")
    size = (images[0].shape[1], images[0].shape[0])
    bar = ProgressBar(f"calibrating ({args.method})")
    result = calibrate(dets, board, size, method=args.method, images=images,
                       fit_warp=fit_warp_from_args(args),
                       lens_model=args.lens_model, progress=bar)
    bar.close()
    print(calibration_table(result))
    save_camera(args.out, result)
    print(f"wrote {args.out}")
    return 0


def add_parser(sub) -> None:
    q = sub.add_parser("calibrate", help="calibrate one camera from checkerboard images")
    q.add_argument("images", nargs="+", metavar="IMAGES", help="image files or folders")
    add_board_args(q)
    q.add_argument("--out", required=True, metavar="CAMERA.json")
    q.set_defaults(func=cmd_calibrate)
