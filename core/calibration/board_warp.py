"""The board's deviation from a plane: mrcal's two-parameter parabolic bow.

Printed boards are never flat: paper on foam board bows with humidity and sags under its
own weight by a millimetre or more. A calibration that assumes a plane then bends the
intrinsics to absorb the bow (a 2 mm bow on a 0.385 m board moves the principal point by
tens of pixels). As in mrcal (D. Kogan, "mrcal", ``calobject_warp``), the corner at board
coordinates ``(x, y)`` sits at height

    z = wx (1 - xr^2) + wy (1 - yr^2)

along the board's own ``+z`` axis (:class:`courtside.core.board.spec.BoardSpec`'s frame:
``x`` along a row of corners, ``y`` down the columns, ``z = x cross y``, which points away
from a camera that sees the board's face), where ``xr, yr`` run from -1 to 1 across the
outermost corners. ``wx`` and ``wy`` are thus the bow at the board's centre along each axis,
zero at the edge corners: positive when the centre lies farther from the camera than the
edges.

A richer shape, for boards that sag rather than bow (flatter at the centre, steeper at the
edges) or are held at all four edges, adds three terms:

    z += qx (1 - xr^2)^2 + qy (1 - yr^2)^2 + d (1 - xr^2)(1 - yr^2)

The calibration keeps them only where they predict held-out views better
(:mod:`.pipeline`). Either way :attr:`BoardWarp.warp_m` is the bow of the centre along each
axis against the middle of the edges: ``wx + qx + d`` and ``wy + qy + d``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..board.spec import BoardSpec
from ..errors import CalibrationError

WARP_NAMES = ("warp_x", "warp_y")
RICH_WARP_NAMES = (*WARP_NAMES, "warp_x4", "warp_y4", "warp_xy")
# warp_m = CENTRE_BOW @ coefficients: the centre's bow along x and along y.
CENTRE_BOW = np.array([[1.0, 0.0, 1.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0, 1.0]])
# A printed, mounted board that bows by more than this share of its width is not a plane
# any more: the parabola no longer describes it and its corners' spacing is not the print's.
MAX_WARP_FRACTION = 0.02


@dataclass(frozen=True)
class BoardWarp:
    """The bow of one board, and the corner-grid extent it is normalized over.

    Attributes
    ----------
    coefficients : ndarray, shape (5,)
        ``[wx, wy, qx, qy, d]`` (:data:`RICH_WARP_NAMES`), metres; the last three are 0 for
        mrcal's parabola.
    extent : tuple of float
        ``(x0, x1, y0, y1)``: board coordinates of the outermost corners.
    """

    coefficients: np.ndarray
    extent: tuple[float, float, float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "coefficients", _coefficients(self.coefficients))
        object.__setattr__(self, "extent", tuple(float(e) for e in self.extent))

    @classmethod
    def flat(cls, object_points: np.ndarray) -> BoardWarp:
        """A flat board over the extent of ``object_points``, shape (N, 3)."""
        p = np.asarray(object_points, float)
        return cls(np.zeros(5), (float(p[:, 0].min()), float(p[:, 0].max()),
                                 float(p[:, 1].min()), float(p[:, 1].max())))

    @classmethod
    def for_board(cls, board: BoardSpec, coefficients=(0.0, 0.0)) -> BoardWarp:
        """A board's shape from ``[wx, wy]`` (the parabola) or all five coefficients,
        normalized over its inner-corner grid."""
        s = board.square_m
        return cls(coefficients, (0.0, (board.cols - 1) * s, 0.0, (board.rows - 1) * s))

    def with_warp(self, coefficients: np.ndarray) -> BoardWarp:
        """The same extent with ``[wx, wy]`` or all five coefficients."""
        return BoardWarp(coefficients, self.extent)

    @property
    def warp_m(self) -> np.ndarray:
        """``[bow along x, bow along y]``: the centre against the middle of the edges, m."""
        return CENTRE_BOW @ self.coefficients

    @property
    def rich(self) -> bool:
        """Whether the shape has more than mrcal's two parabolic terms."""
        return bool(np.any(self.coefficients[2:]))

    @property
    def is_flat(self) -> bool:
        return not np.any(self.coefficients)

    def basis(self, xy: np.ndarray) -> np.ndarray:
        """The five shape functions at board points, shape (N, 2) -> (N, 5):
        ``z = basis @ coefficients``."""
        xy = np.asarray(xy, float)
        x0, x1, y0, y1 = self.extent
        xr = (2.0 * xy[:, 0] - (x0 + x1)) / max(x1 - x0, 1e-12)
        yr = (2.0 * xy[:, 1] - (y0 + y1)) / max(y1 - y0, 1e-12)
        bx, by = 1.0 - xr * xr, 1.0 - yr * yr
        return np.column_stack([bx, by, bx * bx, by * by, bx * by])

    def height(self, xy: np.ndarray) -> np.ndarray:
        """The board's ``z`` at board points ``xy``, shape (N, 2) -> (N,)."""
        return self.basis(xy) @ self.coefficients

    def apply(self, object_points: np.ndarray) -> np.ndarray:
        """The nominal flat corners, shape (N, 3), moved onto the bowed surface."""
        p = np.array(object_points, float, copy=True)
        p[:, 2] = p[:, 2] + self.height(p[:, :2])
        return p

    def describe(self, sigma3_m: np.ndarray | None = None, *,
                 z_away_from_camera: bool = True) -> str:
        """E.g. ``"board bowed 2.10 ± 0.10 mm along x (away from the camera), 0.30 ± 0.10 mm
        along y (toward the camera) at its centre"``; ``z_away_from_camera`` says which way
        the board's ``+z`` pointed in the views (:func:`z_points_away`)."""
        parts = []
        for k, axis in enumerate("xy"):
            w = 1e3 * float(self.warp_m[k])
            pm = "" if sigma3_m is None else f" ± {1e3 * float(sigma3_m[k]):.2g}"
            side = "away from the camera" if (w > 0) == z_away_from_camera else \
                "toward the camera"
            parts.append(f"{abs(w):.2f}{pm} mm along {axis} ({side})")
        shape = " (sagging: the 5-term shape)" if self.rich else ""
        return "board bowed " + ", ".join(parts) + f" at its centre (3 sigma){shape}"


def _coefficients(values) -> np.ndarray:
    c = np.asarray(values, float).reshape(-1)
    if c.size == 2:
        c = np.concatenate([c, np.zeros(3)])
    if c.size != 5:
        raise CalibrationError(f"a board's shape has 2 or 5 coefficients, got {c.size}")
    return c


def z_points_away(R_cam_board) -> bool:
    """Whether the board's ``+z`` axis points away from the camera in most views."""
    return bool(np.median([np.asarray(R)[2, 2] for R in R_cam_board]) > 0) \
        if len(R_cam_board) else True


def check_warp(warp: BoardWarp) -> None:
    """Refuse a bow that a printed plane cannot have.

    Raises
    ------
    CalibrationError
        A bow over :data:`MAX_WARP_FRACTION` of the board's width along either axis.
    """
    x0, x1, y0, y1 = warp.extent
    span = max(x1 - x0, y1 - y0)
    worst = float(np.max(np.abs(warp.warp_m)))
    if worst > MAX_WARP_FRACTION * span:
        raise CalibrationError(
            f"the board would be bowed by {1e3 * worst:.1f} mm, over "
            f"{100 * MAX_WARP_FRACTION:.0f}% of its {1e3 * span:.0f} mm width: that is not a "
            "printed plane. Check the board size and square size given, mount the print on "
            "something rigid and flat, and capture again")
