"""The checkerboard model: inner-corner grid, square size, and the colour convention."""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..errors import CourtsideError


@dataclass(frozen=True)
class BoardSpec:
    """A planar checkerboard.

    ``cols`` x ``rows`` count inner corners (9x6 for OpenCV's sample board). Corner ``k``
    sits at board coordinates ``(c * square_m, r * square_m, 0)`` with ``k = r * cols + c``:
    row by row, as OpenCV orders them. The square diagonally outside corner 0 (at
    ``x, y < 0``) is black, which fixes the physical corner 0 whenever ``cols + rows`` is odd.
    """

    cols: int
    rows: int
    square_m: float

    def __post_init__(self) -> None:
        if self.cols < 2 or self.rows < 2:
            raise CourtsideError(
                f"a board needs at least 2x2 inner corners, got {self.cols}x{self.rows}"
            )
        if not (np.isfinite(self.square_m) and self.square_m > 0):
            raise CourtsideError(
                f"square size must be a positive length in metres, got {self.square_m}")

    @classmethod
    def parse(cls, text: str, square_m: float) -> BoardSpec:
        """Parse ``"COLSxROWS"`` (inner corners), as the command line takes it."""
        m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
        if not m:
            raise CourtsideError(
                f"board size {text!r} is not COLSxROWS; give inner corners, for example 9x6"
            )
        return cls(int(m.group(1)), int(m.group(2)), float(square_m))

    @property
    def n_corners(self) -> int:
        return self.cols * self.rows

    @property
    def pattern_size(self) -> tuple[int, int]:
        """OpenCV's ``patternSize`` argument."""
        return (self.cols, self.rows)

    @property
    def colour_asymmetric(self) -> bool:
        """True when a 180-degree turn changes the colours, so corner 0 is physically fixed."""
        return (self.cols + self.rows) % 2 == 1

    def object_points(self) -> np.ndarray:
        """Board coordinates of the inner corners, shape (cols * rows, 3), in metres."""
        r, c = np.mgrid[0 : self.rows, 0 : self.cols]
        pts = np.zeros((self.n_corners, 3))
        pts[:, 0] = c.ravel() * self.square_m
        pts[:, 1] = r.ravel() * self.square_m
        return pts

    def is_black(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Whether board points ``(x, y)`` in metres fall on a black square."""
        i = np.floor(np.asarray(x) / self.square_m).astype(np.int64) + 1
        j = np.floor(np.asarray(y) / self.square_m).astype(np.int64) + 1
        return (i + j) % 2 == 0

    def to_dict(self) -> dict:
        return {"cols": self.cols, "rows": self.rows, "square_m": self.square_m}
