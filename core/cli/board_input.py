"""What the checkerboard commands share: the board options, and reading and detecting the
images with a clear error when no board is found."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from ..board.detection import detect_corners, detect_views
from ..board.spec import BoardSpec
from ..calibration.model_selection import LENS_CHOICES
from ..errors import BoardNotFoundError
from ..files.images import read_images
from .progress_bar import ProgressBar


def add_board_args(q: argparse.ArgumentParser) -> None:
    """The options every checkerboard command takes."""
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
    q.add_argument("--board-shape", choices=("auto", "bowed", "flat"), default="auto",
                   help="bowed: estimate the board's bow (mrcal's parabola) with the rest; "
                        "flat: hold the board flat; auto: bowed for the refined method, "
                        "flat for the default one (default: auto)")
    q.add_argument("--lens-model", choices=LENS_CHOICES, default="auto",
                   help="the lens model: pinhole-opencv5 (k1, k2, p1, p2, k3), "
                        "pinhole-opencv8 (rational), pinhole-opencv12 (rational and thin "
                        "prism), fisheye-kb4 (Kannala-Brandt, as cv2.fisheye); auto: the "
                        "5-term model for the default method, and for the refined method the "
                        "model that predicts held-out views best (default: auto)")


def board_from_args(args):
    return BoardSpec.parse(args.board, args.square)


def fit_warp_from_args(args) -> bool | None:
    """``calibrate``'s ``fit_warp`` from ``--board-shape`` (None: the method decides)."""
    return {"auto": None, "bowed": True, "flat": False}[args.board_shape]


def detect_images(paths: Sequence[Path], board, detector: str, label: str):
    bar = ProgressBar(f"reading {label}")
    images = read_images(paths)
    bar.close()
    bar = ProgressBar(f"detecting {label}")
    dets = detect_views(images, board, [p.name for p in paths], detector=detector, progress=bar)
    bar.close()
    if not any(d.found for d in dets):
        hint = ""
        if board.cols != board.rows:
            swapped = BoardSpec(board.rows, board.cols, board.square_m)
            if detect_corners(images[0], swapped, detector=detector).found:
                hint = f" (it looks like {board.rows}x{board.cols}: try --board " \
                       f"{board.rows}x{board.cols})"
        raise BoardNotFoundError(
            f"no {board.cols}x{board.rows} board found in any of the {len(paths)} {label}"
            f"{hint}; --board counts inner corners, for example 9x6 for a 10x7-square board")
    return images, dets
