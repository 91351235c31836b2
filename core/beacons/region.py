"""Deployment regions: the square (2D) or cube (3D), and the C- and O-shaped regions.

The C and O shapes are the ones the range-free localization literature uses to show how
DV-Hop suffers when shortest paths bend around a hole. Both are cut from the square of
side ``s``, with arms ``s/3`` thick; in 3D they are extruded along z (the hole goes
through the whole cube):

- ``"c"``: the square without the notch ``(s/3, s] x (s/3, 2s/3)``, open towards +x;
- ``"o"``: the square without the central square ``(s/3, 2s/3)^2``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .checks import BeaconInputError, choice, positive

REGIONS = ("square", "c", "o")


@dataclass(frozen=True)
class Region:
    """Where the static nodes are deployed.

    Parameters
    ----------
    kind : {"square", "c", "o"}
        "square" is the cube in 3D.
    dim : {2, 3}
    side : float
        Edge of the bounding square or cube, metres.
    """

    kind: str
    dim: int
    side: float

    def __post_init__(self) -> None:
        choice("region", self.kind, REGIONS)
        if self.dim not in (2, 3):
            raise BeaconInputError(f"dim must be 2 or 3, got {self.dim!r}")
        object.__setattr__(self, "side", positive("side", self.side))

    @property
    def fraction(self) -> float:
        """The share of the bounding box that the region covers (1, 7/9 or 8/9)."""
        return {"square": 1.0, "c": 7.0 / 9.0, "o": 8.0 / 9.0}[self.kind]

    @property
    def volume(self) -> float:
        """Area (2D) or volume (3D) of the region, m^dim."""
        return self.fraction * self.side ** self.dim

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Which points lie in the region.

        Parameters
        ----------
        points : ndarray, shape (M, dim)

        Returns
        -------
        ndarray of bool, shape (M,)
        """
        p = np.asarray(points, dtype=float)
        s = self.side
        inside = np.all((p >= 0.0) & (p <= s), axis=1)
        x, y = p[:, 0], p[:, 1]
        mid_y = (y > s / 3) & (y < 2 * s / 3)
        if self.kind == "c":
            inside &= ~((x > s / 3) & mid_y)
        elif self.kind == "o":
            inside &= ~((x > s / 3) & (x < 2 * s / 3) & mid_y)
        return inside
