"""The demo's scene: the true stereo rig, the board and the capture it renders, like the
seed paper's (two 640x480 cameras, f about 485 px, 13 cm apart, the right one turned
slightly inwards and knocked in one pair)."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

import numpy as np

from ..board.spec import BoardSpec
from ..errors import CourtsideError
from ..geometry.camera import CameraModel
from ..geometry.rotations import rotation_from_rvec
from ..synth import default_paper_camera

DEMO_PAIRS = 16
DEMO_SEED = 2017
BUMPED_PAIR = 11
BUMP_DEG = 2.0
BASELINE_M = 0.13
TOE_IN_DEG = 3.0
MIN_PAIRS = 8
DATA_VERSION = 1  # raise when the rendering changes, so old caches are not reused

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
        Stereo pairs to render (at least ``MIN_PAIRS``). Pair ``BUMPED_PAIR`` (0-based) is
        bumped; with fewer pairs than that, the second-to-last one is.

    Returns
    -------
    DemoScene
    """
    if n_pairs < MIN_PAIRS:
        raise CourtsideError(f"the demo needs at least {MIN_PAIRS} pairs, got {n_pairs}")
    left = default_paper_camera()
    right = CameraModel(487.9, 486.2, 322.4, 238.6, 0.0,
                        np.array([-0.0265, 0.0301, 0.0032, -0.0011, 0.0]), (640, 480))
    # The right camera stands 13 cm to the right and is turned inwards (towards -x).
    R = rotation_from_rvec(np.array([0.0, np.radians(TOE_IN_DEG), 0.0]))
    t = -R @ np.array([BASELINE_M, 0.0, 0.0])
    bumped = (min(BUMPED_PAIR, n_pairs - 2),)
    return DemoScene(left, right, R, t, BoardSpec(9, 6, 0.03), int(n_pairs), DEMO_SEED,
                     bumped, BUMP_DEG)
