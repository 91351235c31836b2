"""Checkerboard detection with a corner order that is the same in every view and camera.

OpenCV's detectors (``findChessboardCornersSB``, and the classic ``findChessboardCorners``
with ``cornerSubPix``) find the inner corners, but may return them mirrored or rotated by
half a turn. :func:`canonical_order` fixes that from the image itself: the grid is made
right-handed (board x to the image right, y down, seen from the front), and corner 0 is the
one whose outside diagonal square is black (see
:class:`~courtside.core.board.spec.BoardSpec`). For a colour-symmetric board (``cols +
rows`` even) the colours cannot tell; then corner 0 is the one that puts the board's x axis
towards the image right, and a view with the board turned near 90 degrees is rejected as
ambiguous.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from ..progress import Cancelled, Progress, check, report
from .spec import BoardSpec

DETECTORS = ("sb", "classic", "auto")


@dataclass(frozen=True)
class Detection:
    """The corners found in one image, or the reason none were.

    Attributes
    ----------
    image : str
        The image's name (its file name, or a label).
    corners : ndarray, shape (cols * rows, 2), or None
        Sub-pixel corners in :class:`BoardSpec` order.
    reason : str or None
        Why no corners were returned.
    detector : str
        ``"sb"`` or ``"classic"``: which detector produced the corners.
    """

    image: str
    corners: np.ndarray | None
    reason: str | None = None
    detector: str = ""

    @property
    def found(self) -> bool:
        return self.corners is not None


def _detect_sb(gray: np.ndarray, board: BoardSpec) -> np.ndarray | None:
    flags = cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_EXHAUSTIVE | cv2.CALIB_CB_ACCURACY
    ok, corners = cv2.findChessboardCornersSB(gray, board.pattern_size, flags=flags)
    return corners.reshape(-1, 2).astype(float) if ok else None


def _detect_classic(gray: np.ndarray, board: BoardSpec, window: int) -> np.ndarray | None:
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    ok, corners = cv2.findChessboardCorners(gray, board.pattern_size, flags=flags)
    if not ok:
        return None
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-4)
    half = max(1, window // 2)
    corners = cv2.cornerSubPix(gray, corners, (half, half), (-1, -1), criteria)
    return corners.reshape(-1, 2).astype(float)


def _cell_contrast(gray: np.ndarray, grid: np.ndarray) -> float:
    """Mean intensity of cells expected white minus cells expected black.

    ``grid`` has shape (rows, cols, 2). Cell (r, c) between corners (r, c) and (r+1, c+1)
    lies on board square (c + 1, r + 1), which is black when ``c + r`` is even.
    """
    centres = 0.25 * (grid[:-1, :-1] + grid[1:, :-1] + grid[:-1, 1:] + grid[1:, 1:])
    blurred = cv2.blur(gray, (3, 3)).astype(float)
    h, w = gray.shape
    xs = np.clip(np.rint(centres[..., 0]).astype(int), 0, w - 1)
    ys = np.clip(np.rint(centres[..., 1]).astype(int), 0, h - 1)
    values = blurred[ys, xs]
    r, c = np.mgrid[0 : centres.shape[0], 0 : centres.shape[1]]
    black = (r + c) % 2 == 0
    return float(values[~black].mean() - values[black].mean())


def _candidate_grids(grid: np.ndarray) -> list[np.ndarray]:
    """The orderings of a right-handed grid a detector may confuse: half turns, and quarter
    turns for square boards."""
    out = [grid, grid[::-1, ::-1]]
    if grid.shape[0] == grid.shape[1]:
        q = np.rot90(grid, k=1, axes=(0, 1))
        out += [q, q[::-1, ::-1]]
    return out


def canonical_order(
    corners: np.ndarray, board: BoardSpec, gray: np.ndarray
) -> tuple[np.ndarray | None, str | None]:
    """Reorder detected corners so that corner 0 is the same physical corner in every view.

    Parameters
    ----------
    corners : ndarray, shape (cols * rows, 2)
        Corners in the detector's order (row by row, ``cols`` per row).
    board : BoardSpec
    gray : ndarray, shape (H, W)
        The image, to read the colours of the squares.

    Returns
    -------
    corners : ndarray, shape (cols * rows, 2), or None
    reason : str or None
        Why the order could not be fixed (the view should then be rejected).
    """
    grid = np.asarray(corners, float).reshape(board.rows, board.cols, 2)
    e_c = (grid[:, -1] - grid[:, 0]).mean(axis=0)
    e_r = (grid[-1, :] - grid[0, :]).mean(axis=0)
    if e_c[0] * e_r[1] - e_c[1] * e_r[0] < 0:  # mirrored: the board would face away
        grid = grid[::-1]
    candidates = _candidate_grids(grid)
    contrasts = [_cell_contrast(gray, g) for g in candidates]
    spread = max(abs(c) for c in contrasts)
    if spread < 8.0:
        return None, "too little contrast between the squares to tell the board's orientation"
    # Keep the orderings whose colours fit (white cells brighter than black ones).
    fitting = [g for g, c in zip(candidates, contrasts, strict=True) if c > 0.5 * spread]
    if len(fitting) == 1:
        return fitting[0].reshape(-1, 2), None
    # Colour-symmetric board: corner 0 is the one that puts the board's x axis rightwards.
    def rightness(g: np.ndarray) -> float:
        v = (g[:, -1] - g[:, 0]).mean(axis=0)
        return float(v[0] / (np.linalg.norm(v) + 1e-12))

    scores = sorted(((rightness(g), i) for i, g in enumerate(fitting)), reverse=True)
    if scores[0][0] < 0.5 or (len(scores) > 1 and scores[0][0] - scores[1][0] < 0.5):
        return None, (
            "the board is colour-symmetric and turned too far from upright to tell corner 0; "
            "hold it with its rows roughly horizontal, or use a board with cols + rows odd"
        )
    return fitting[scores[0][1]].reshape(-1, 2), None


def detect_corners(
    gray: np.ndarray, board: BoardSpec, *, detector: str = "auto", name: str = "",
    subpix_window: int = 11,
) -> Detection:
    """Find the board's inner corners in one grayscale image.

    Parameters
    ----------
    gray : ndarray, shape (H, W), uint8
    board : BoardSpec
    detector : {"auto", "sb", "classic"}
        ``"auto"`` tries ``findChessboardCornersSB`` first and the classic detector after.
    name : str
        The image's name, for the report.
    subpix_window : int
        Full width of the ``cornerSubPix`` window of the classic detector (5 or 11 usually).

    Returns
    -------
    Detection
    """
    if detector not in DETECTORS:
        raise ValueError(f"detector must be one of {DETECTORS}, got {detector!r}")
    order = ("sb", "classic") if detector == "auto" else (detector,)
    for det in order:
        corners = _detect_sb(gray, board) if det == "sb" else _detect_classic(
            gray, board, subpix_window)
        if corners is None:
            continue
        if not np.all(np.isfinite(corners)):
            continue
        ordered, reason = canonical_order(corners, board, gray)
        if ordered is None:
            return Detection(name, None, reason, det)
        return Detection(name, ordered, None, det)
    tried = " and ".join(order)
    return Detection(
        name, None,
        f"no {board.cols}x{board.rows} board found ({tried} detector); the whole board must be "
        "in view, sharp and not too oblique", "",
    )


def detect_views(
    images: Sequence[np.ndarray], board: BoardSpec, names: Sequence[str] | None = None, *,
    detector: str = "auto", subpix_window: int = 11,
    progress: Progress | None = None, cancelled: Cancelled | None = None,
) -> list[Detection]:
    """Detect the board in every image, with progress and cancellation.

    Returns
    -------
    list of Detection
        One per image, in order.
    """
    names = list(names) if names is not None else [f"view{i:02d}" for i in range(len(images))]
    out = []
    for i, (img, nm) in enumerate(zip(images, names, strict=True)):
        check(cancelled)
        report(progress, i / max(len(images), 1), f"detecting corners in {nm}")
        out.append(detect_corners(img, board, detector=detector, name=nm,
                                  subpix_window=subpix_window))
    report(progress, 1.0, "corners detected")
    return out


def detect_corners_fast(gray: np.ndarray, board: BoardSpec, *, name: str = "",
                        max_width: int = 400) -> Detection:
    """A quick detection for live previews: the classic detector with its fast check on a
    downscaled image, then ``cornerSubPix`` at full resolution. Tens of milliseconds at
    640x480, where :func:`detect_corners` takes a hundred or more; the corners of captured
    views are detected again with :func:`detect_corners`.
    """
    h, w = gray.shape[:2]
    scale = min(1.0, max_width / w)
    small = cv2.resize(gray, (int(w * scale), int(h * scale)), interpolation=cv2.INTER_AREA) \
        if scale < 1.0 else gray
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_FAST_CHECK
    ok, corners = cv2.findChessboardCorners(small, board.pattern_size, flags=flags)
    if not ok:
        return Detection(name, None, "no board in view", "fast")
    corners = (corners.reshape(-1, 2) / scale).astype(np.float32).reshape(-1, 1, 2)
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 1e-3)
    corners = cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1), criteria).reshape(-1, 2)
    ordered, reason = canonical_order(corners.astype(float), board, gray)
    if ordered is None:
        return Detection(name, None, reason, "fast")
    return Detection(name, ordered, None, "fast")
