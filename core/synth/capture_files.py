"""Rendered captures written to a folder: the images as PNG and the ground truth as
``ground_truth.json`` (``courtside.synthetic-capture/1`` or ``courtside.synthetic-stereo/1``)."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import cv2

from ..errors import CourtsideError
from .captures import SyntheticCapture, SyntheticStereoCapture


def _capture_dict(capture: SyntheticCapture, names: Sequence[str]) -> dict:
    cam = capture.camera
    return {
        "image_size": list(cam.image_size),
        "model": cam.model,
        "camera_matrix": cam.K.tolist(),
        "dist_coeffs": cam.dist.tolist(),
        "views": [
            {"image": name, "R": v.R_cam_board.tolist(), "t": v.t_cam_board.tolist(),
             "corners": v.corners.tolist()}
            for name, v in zip(names, capture.views, strict=True)
        ],
    }


def _write_images(capture: SyntheticCapture, folder: Path, prefix: str) -> list[Path]:
    paths = []
    for i, view in enumerate(capture.views, start=1):
        path = folder / f"{prefix}{i:02d}.png"
        if not cv2.imwrite(str(path), view.image):
            raise CourtsideError(f"could not write {path}; check that the folder is writable")
        paths.append(path)
    return paths


def write_capture(
    capture: SyntheticCapture, folder: str | Path, prefix: str = "view"
) -> list[Path]:
    """Write the views as ``{prefix}01.png``, ``{prefix}02.png`` ... and
    ``ground_truth.json`` (format ``courtside.synthetic-capture/1``) into ``folder``.

    Returns
    -------
    list of Path
        The image files, in view order.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = _write_images(capture, folder, prefix)
    doc = {"format": "courtside.synthetic-capture/1", "board": capture.board.to_dict(),
           **_capture_dict(capture, [p.name for p in paths])}
    (folder / "ground_truth.json").write_text(json.dumps(doc, indent=1))
    return paths


def write_stereo_capture(
    stereo: SyntheticStereoCapture, folder: str | Path
) -> tuple[list[Path], list[Path]]:
    """Write ``left01.png`` ..., ``right01.png`` ... and ``ground_truth.json`` (format
    ``courtside.synthetic-stereo/1``, with the true rig and the bumped pairs, 0-based).

    Returns
    -------
    (list of Path, list of Path)
        The left and the right image files, in pair order.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    left = _write_images(stereo.left, folder, "left")
    right = _write_images(stereo.right, folder, "right")
    doc = {
        "format": "courtside.synthetic-stereo/1",
        "board": stereo.left.board.to_dict(),
        "R_right_left": stereo.R_right_left.tolist(),
        "t_right_left": stereo.t_right_left.tolist(),
        "bumped_pairs": list(stereo.bumped_pairs),
        "left": _capture_dict(stereo.left, [p.name for p in left]),
        "right": _capture_dict(stereo.right, [p.name for p in right]),
    }
    (folder / "ground_truth.json").write_text(json.dumps(doc, indent=1))
    return left, right
