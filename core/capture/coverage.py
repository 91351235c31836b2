"""How well the captured views cover the image and the board's tilt directions.

A calibration is only as good as its views: corners near the image edges pin the
distortion, and boards tilted in several directions pin the focal length and the
principal point (Zhang 2000, Sec. 5). :func:`coverage_map` counts the corners that fell in
each cell of a grid over the image; :func:`tilt_coverage` sorts the views by the direction
the board was tilted in, so a capture tool can say which directions are still missing.

Tilt convention (shared by :mod:`.guidance`): the board's normal ``n = R_cam_board[:, 2]``
(pointing away from the camera) is decomposed into a turn about the camera's vertical
axis, ``about_y = atan2(n_x, n_z)``, and a turn about its horizontal axis,
``about_x = atan2(-n_y, n_z)``. Positive ``about_y`` is "tilted left" (the board's left
edge farther from the camera than its right edge), negative is "tilted right"; positive
``about_x`` is "tilted down" (bottom edge away), negative is "tilted up" (top edge away).
A turn of the board within its own plane changes neither.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import CourtsideError

TILT_BINS = ("flat", "left", "right", "up", "down")
DEFAULT_TILT_EDGES_DEG = (-90.0, -35.0, -20.0, -10.0, 10.0, 20.0, 35.0, 90.0)


@dataclass(frozen=True)
class CoverageMap:
    """Corners counted per cell of a grid laid over the image.

    Attributes
    ----------
    counts : ndarray of int, shape (rows, cols)
        Corners in each cell; cell ``[r, c]`` spans ``u`` in ``[c * w / cols, (c+1) * w / cols)``
        and ``v`` likewise with the rows (pixel edges, pixel (0, 0) centred on (0, 0)).
    views : ndarray of int, shape (rows, cols)
        How many views put at least one corner in each cell.
    grid : tuple of int
        ``(cols, rows)``.
    image_size : tuple of int
        ``(width, height)``.
    fraction_covered : float
        Fraction of cells holding at least one corner, in [0, 1].
    """

    counts: np.ndarray
    views: np.ndarray
    grid: tuple[int, int]
    image_size: tuple[int, int]
    fraction_covered: float

    @property
    def empty_cells(self) -> np.ndarray:
        """``(row, col)`` of the cells without a corner, shape (K, 2)."""
        return np.argwhere(self.counts == 0)


@dataclass(frozen=True)
class TiltCoverage:
    """The directions the board was tilted in, over all views.

    Attributes
    ----------
    about_x_deg, about_y_deg : ndarray, shape (V,)
        Each view's tilt about the camera's x and y axes, degrees (see the module notes
        for the signs).
    tilt_deg : ndarray, shape (V,)
        Angle between each board's normal and the optical axis, degrees.
    directions : tuple of tuple of str
        Per view, the bins it counts in: ``("flat",)``, or one or two of ``"left"``,
        ``"right"``, ``"up"``, ``"down"`` (a diagonal tilt counts in two).
    counts : dict of str to int
        Views per bin, for every name in :data:`TILT_BINS`.
    max_angle_deg : dict of str to float
        The steepest tilt seen in each direction bin (0 when none).
    missing : tuple of str
        Bins without any view, in :data:`TILT_BINS` order.
    edges_deg : ndarray, shape (B + 1,)
        Bin edges of the histograms.
    histogram_x, histogram_y : ndarray of int, shape (B,)
        Views per bin of ``about_x_deg`` and ``about_y_deg``.
    """

    about_x_deg: np.ndarray
    about_y_deg: np.ndarray
    tilt_deg: np.ndarray
    directions: tuple[tuple[str, ...], ...]
    counts: dict[str, int]
    max_angle_deg: dict[str, float]
    missing: tuple[str, ...]
    edges_deg: np.ndarray
    histogram_x: np.ndarray
    histogram_y: np.ndarray


def coverage_map(
    corners_per_view: Sequence[np.ndarray],
    image_size: tuple[int, int],
    *,
    grid: tuple[int, int] = (16, 12),
) -> CoverageMap:
    """Count the detected corners in each cell of a grid over the image.

    Parameters
    ----------
    corners_per_view : sequence of ndarray, shape (N_i, 2)
        Pixel positions of the corners of each view; rows with NaN (corners left out) and
        corners outside the image are ignored.
    image_size : tuple of int
        ``(width, height)``.
    grid : tuple of int
        ``(cols, rows)`` of the grid; 16 x 12 cells of 40 px on a 640 x 480 image.

    Returns
    -------
    CoverageMap
    """
    width, height = int(image_size[0]), int(image_size[1])
    cols, rows = int(grid[0]), int(grid[1])
    if width < 1 or height < 1:
        raise CourtsideError(f"image size must be positive, got {width}x{height}")
    if cols < 1 or rows < 1:
        raise CourtsideError(f"the coverage grid needs at least 1x1 cells, got {cols}x{rows}")
    counts = np.zeros((rows, cols), np.int64)
    views = np.zeros((rows, cols), np.int64)
    for corners in corners_per_view:
        uv = np.asarray(corners, float).reshape(-1, 2)
        uv = uv[np.all(np.isfinite(uv), axis=1)]
        # Pixel i covers [i - 0.5, i + 0.5): the image spans [-0.5, size - 0.5).
        c = np.floor((uv[:, 0] + 0.5) * cols / width).astype(np.int64)
        r = np.floor((uv[:, 1] + 0.5) * rows / height).astype(np.int64)
        inside = (c >= 0) & (c < cols) & (r >= 0) & (r < rows)
        flat = r[inside] * cols + c[inside]
        per_cell = np.bincount(flat, minlength=rows * cols).reshape(rows, cols)
        counts += per_cell
        views += per_cell > 0
    return CoverageMap(counts, views, (cols, rows), (width, height),
                       float(np.mean(counts > 0)))


def tilt_angles(R_cam_board: Sequence[np.ndarray] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tilt of each board about the camera's x and y axes.

    Parameters
    ----------
    R_cam_board : sequence of ndarray, shape (3, 3), or ndarray, shape (V, 3, 3)

    Returns
    -------
    about_x, about_y : ndarray, shape (V,)
        Radians; positive ``about_x`` is "down" (bottom edge away from the camera),
        positive ``about_y`` is "left" (left edge away).
    """
    R = np.asarray(R_cam_board, float).reshape(-1, 3, 3)
    n = R[:, :, 2].copy()
    n[n[:, 2] < 0] *= -1.0  # the normal that points away from the camera
    return np.arctan2(-n[:, 1], n[:, 2]), np.arctan2(n[:, 0], n[:, 2])


def tilt_coverage(
    R_cam_board: Sequence[np.ndarray] | np.ndarray,
    *,
    flat_deg: float = 10.0,
    edges_deg: Sequence[float] = DEFAULT_TILT_EDGES_DEG,
) -> TiltCoverage:
    """Sort the views by the direction the board was tilted in.

    Parameters
    ----------
    R_cam_board : sequence of ndarray, shape (3, 3)
        The board's rotation in each view (``x_cam = R @ x_board + t``).
    flat_deg : float
        A view whose tilt about both axes is below this is "flat"; otherwise it counts for
        every direction whose tilt component reaches it.
    edges_deg : sequence of float
        Bin edges of the per-axis histograms, degrees, increasing.

    Returns
    -------
    TiltCoverage
    """
    ax, ay = tilt_angles(R_cam_board) if len(R_cam_board) else (np.zeros(0), np.zeros(0))
    ax_d, ay_d = np.degrees(ax), np.degrees(ay)
    R = np.asarray(R_cam_board, float).reshape(-1, 3, 3)
    tilt = np.degrees(np.arccos(np.clip(np.abs(R[:, 2, 2]), 0.0, 1.0)))
    directions = []
    counts = dict.fromkeys(TILT_BINS, 0)
    steepest = dict.fromkeys(TILT_BINS, 0.0)
    for x, y in zip(ax_d, ay_d, strict=True):
        d = []
        if y >= flat_deg:
            d.append(("left", y))
        elif y <= -flat_deg:
            d.append(("right", -y))
        if x <= -flat_deg:
            d.append(("up", -x))
        elif x >= flat_deg:
            d.append(("down", x))
        if not d:
            d.append(("flat", max(abs(x), abs(y))))
        for name, angle in d:
            counts[name] += 1
            steepest[name] = max(steepest[name], float(angle))
        directions.append(tuple(name for name, _ in d))
    steepest["flat"] = 0.0
    edges = np.asarray(edges_deg, float)
    if edges.ndim != 1 or len(edges) < 2 or np.any(np.diff(edges) <= 0):
        raise CourtsideError(f"tilt histogram edges must increase, got {list(edges_deg)}")
    return TiltCoverage(
        about_x_deg=ax_d, about_y_deg=ay_d, tilt_deg=tilt, directions=tuple(directions),
        counts=counts, max_angle_deg=steepest,
        missing=tuple(name for name in TILT_BINS if counts[name] == 0),
        edges_deg=edges, histogram_x=np.histogram(ax_d, edges)[0],
        histogram_y=np.histogram(ay_d, edges)[0],
    )
