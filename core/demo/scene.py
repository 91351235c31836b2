"""The demo's scene: the true stereo rig, the board and the capture it renders, like the
seed paper's (two 640x480 cameras, f about 485 px, 13 cm apart, the right one turned
slightly inwards and knocked in one pair).

What the demo is made of (pairs, seed, the bumped pair and by how much, baseline, toe-in,
board) is the demo manifest, ``demo.json`` of :mod:`courtside.resources`, read here once.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

import numpy as np

from courtside.resources import read_json

from ..board.spec import BoardSpec
from ..errors import CourtsideError, FormatError
from ..geometry.camera import CameraModel
from ..geometry.rotations import rotation_from_rvec
from ..synth import default_paper_camera

MANIFEST_NAME = "demo.json"
MANIFEST_FORMAT = "courtside.demo/1"
MIN_PAIRS = 8
DATA_VERSION = 1  # raise when the rendering changes, so old caches are not reused


@dataclass(frozen=True)
class DemoManifest:
    """The demo manifest: what the built-in demo renders.

    Attributes
    ----------
    pairs : int
        Stereo pairs rendered by default.
    seed : int
        Seed of the rendering (board poses, noise).
    bumped_pair : int
        0-based pair in which the right camera was knocked.
    bump_deg : float
        How far it was turned then, degrees.
    baseline_m : float
        Distance between the cameras, metres.
    toe_in_deg : float
        How far the right camera is turned inwards, degrees.
    board : BoardSpec
    """

    pairs: int
    seed: int
    bumped_pair: int
    bump_deg: float
    baseline_m: float
    toe_in_deg: float
    board: BoardSpec


def parse_manifest(doc: object) -> DemoManifest:
    """Check a demo manifest's fields and return them.

    Raises
    ------
    FormatError
        A field is missing or of the wrong kind (the message names it).
    """
    if not isinstance(doc, dict) or doc.get("format") != MANIFEST_FORMAT:
        raise FormatError(f"the demo manifest must be a JSON object with \"format\": "
                          f"\"{MANIFEST_FORMAT}\"; reinstall courtside")

    def number(name: str, kind: type) -> float:
        value = doc.get(name)
        if isinstance(value, bool) or not isinstance(value, int | float) or (
                kind is int and not isinstance(value, int)):
            what = "whole number" if kind is int else "number"
            raise FormatError(f"the demo manifest's {name!r} must be a {what}, got "
                              f"{value!r}; reinstall courtside")
        return kind(value)

    board = doc.get("board")
    if not isinstance(board, dict):
        raise FormatError("the demo manifest's 'board' must be an object with cols, rows "
                          "and square_m; reinstall courtside")
    try:
        spec = BoardSpec(int(board["cols"]), int(board["rows"]), float(board["square_m"]))
    except (KeyError, TypeError, ValueError) as exc:
        raise FormatError(f"the demo manifest's board is malformed ({exc}); reinstall "
                          "courtside") from None
    return DemoManifest(number("pairs", int), number("seed", int),
                        number("bumped_pair", int), number("bump_deg", float),
                        number("baseline_m", float), number("toe_in_deg", float), spec)


def demo_manifest() -> DemoManifest:
    """The demo manifest shipped with courtside (``courtside.resources/demo.json``)."""
    try:
        doc = read_json(MANIFEST_NAME)
    except ValueError as exc:
        raise FormatError(f"the demo manifest is not valid JSON ({exc}); reinstall "
                          "courtside") from None
    return parse_manifest(doc)


MANIFEST = demo_manifest()
DEMO_PAIRS = MANIFEST.pairs
BASELINE_M = MANIFEST.baseline_m
TOE_IN_DEG = MANIFEST.toe_in_deg

CAMERAS = ("left", "right")


@dataclass(frozen=True)
class DemoScene:
    """What the demo renders: the true rig, the board and the capture."""

    left: CameraModel
    right: CameraModel
    R_right_left: np.ndarray
    t_right_left: np.ndarray
    board: BoardSpec
    n_pairs: int
    seed: int
    bumped_pairs: tuple[int, ...]
    bump_rotation_deg: float

    def parameters(self) -> dict:
        """Everything that determines the rendered images, as JSON data."""
        def cam(c: CameraModel) -> dict:
            return {"K": c.K.tolist(), "dist": c.dist.tolist(), "size": list(c.image_size)}

        return {"data_version": DATA_VERSION, "left": cam(self.left), "right": cam(self.right),
                "R_right_left": self.R_right_left.tolist(),
                "t_right_left": self.t_right_left.tolist(), "board": self.board.to_dict(),
                "n_pairs": self.n_pairs, "seed": self.seed,
                "bumped_pairs": list(self.bumped_pairs),
                "bump_rotation_deg": self.bump_rotation_deg}

    @property
    def key(self) -> str:
        """A short hash of :meth:`parameters`: the name of the cache folder."""
        text = json.dumps(self.parameters(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:12]


def demo_scene(n_pairs: int = DEMO_PAIRS) -> DemoScene:
    """The demo's courtside rig and capture.

    Parameters
    ----------
    n_pairs : int
        Stereo pairs to render (at least ``MIN_PAIRS``). The manifest's bumped pair
        (0-based) is bumped; with fewer pairs than that, the second-to-last one is.

    Returns
    -------
    DemoScene
    """
    if n_pairs < MIN_PAIRS:
        raise CourtsideError(f"the demo needs at least {MIN_PAIRS} pairs, got {n_pairs}")
    m = MANIFEST
    left = default_paper_camera()
    right = CameraModel(487.9, 486.2, 322.4, 238.6, 0.0,
                        np.array([-0.0265, 0.0301, 0.0032, -0.0011, 0.0]), (640, 480))
    # The right camera stands a baseline to the right and is turned inwards (towards -x).
    R = rotation_from_rvec(np.array([0.0, np.radians(m.toe_in_deg), 0.0]))
    t = -R @ np.array([m.baseline_m, 0.0, 0.0])
    bumped = (min(m.bumped_pair, n_pairs - 2),)
    return DemoScene(left, right, R, t, m.board, int(n_pairs), m.seed, bumped, m.bump_deg)
