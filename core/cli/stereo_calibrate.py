"""``courtside stereo-calibrate``: a stereo pair from checkerboard image pairs."""

from __future__ import annotations

from ..calibration.stereo import stereo_calibrate
from ..errors import CourtsideError
from ..files.images import expand_image_paths
from ..io.rig_file import save_rig
from ..report.text import calibration_table, stereo_table
from .board_input import (
    add_board_args,
    board_from_args,
    detect_images,
    fit_warp_from_args,
)
from .progress_bar import ProgressBar


def cmd_stereo(args) -> int:
    board = board_from_args(args)
    lp, rp = expand_image_paths(args.left), expand_image_paths(args.right)
    if len(lp) != len(rp):
        raise CourtsideError(f"{len(lp)} left images but {len(rp)} right images; give them in "
                             "pairs, sorted by name in the same order")
    li, ld = detect_images(lp, board, args.detector, "left images")
    ri, rd = detect_images(rp, board, args.detector, "right images")
    bar = ProgressBar(f"stereo calibration ({args.method})")
    st = stereo_calibrate(ld, rd, board, (li[0].shape[1], li[0].shape[0]),
                          (ri[0].shape[1], ri[0].shape[0]), method=args.method,
                          left_images=li, right_images=ri,
                          fit_warp=fit_warp_from_args(args),
                       lens_model=args.lens_model, progress=bar)
    bar.close()
    print("Left camera\n" + calibration_table(st.left))
    print("Right camera\n" + calibration_table(st.right))
    print(stereo_table(st))
    save_rig(args.out, st.rig)
    print(f"wrote {args.out}")
    return 0


def add_parser(sub) -> None:
    q = sub.add_parser("stereo-calibrate", help="calibrate a stereo pair")
    q.add_argument("--left", nargs="+", required=True, metavar="IMAGES")
    q.add_argument("--right", nargs="+", required=True, metavar="IMAGES")
    add_board_args(q)
    q.add_argument("--out", required=True, metavar="RIG.json")
    q.set_defaults(func=cmd_stereo)
