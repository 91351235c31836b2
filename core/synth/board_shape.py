"""The truth simulator's bent boards: how a printed board really leaves its plane.

This is the simulator's own description of a board's shape, written apart from the model
the calibration fits (:mod:`courtside.core.calibration.board_warp`, mrcal's parabola): a
board that bows with humidity takes a constant-curvature arc, one that sags under its own
weight between supports at its edges takes the deflection of a uniformly loaded, simply
supported beam, ``(1 - u^2)(5 - u^2) / 5`` (a quartic, flatter at the centre). A
:class:`BentBoard` mixes the two along each board axis and adds them.

Heights are along the board's ``+z`` (``x cross y`` in :class:`BoardSpec`'s frame) and
``u`` runs from -1 to 1 across the outermost inner corners, so ``bow_m`` is the deflection
of the centre against the edge corners; beyond them (the outer squares, the quiet zone) the
shape continues.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..board.spec import BoardSpec


def _arc(u: np.ndarray, half_chord: float, bow: float) -> np.ndarray:
    """A circular arc through ``u = +-1`` (height 0) and ``u = 0`` (height ``bow``)."""
    if bow == 0.0:
        return np.zeros_like(u)
    d = abs(bow)
    radius = (half_chord * half_chord + d * d) / (2.0 * d)
    s = np.clip(u * half_chord, -radius, radius)
    return np.sign(bow) * (np.sqrt(radius * radius - s * s) - (radius - d))


def _sag(u: np.ndarray, bow: float) -> np.ndarray:
    """A uniformly loaded beam on supports at ``u = +-1``, deflected by ``bow`` at u = 0."""
    uu = u * u
    return bow * (1.0 - uu) * (5.0 - uu) / 5.0


@dataclass(frozen=True)
class BentBoard:
    """A board bent out of its plane.

    Attributes
    ----------
    board : BoardSpec
    bow_m : tuple of float
        Deflection of the centre along the board's x and y axes, metres (along ``+z``).
    sag_share : tuple of float
        Along each axis, the share (0 to 1) of the gravity-sag profile; the rest is an arc.
    """

    board: BoardSpec
    bow_m: tuple[float, float]
    sag_share: tuple[float, float] = (0.0, 0.0)

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Height ``z`` of the board at board coordinates ``(x, y)``, any (same) shape."""
        s = self.board.square_m
        out = np.zeros(np.broadcast(x, y).shape)
        for coord, n, bow, share in ((x, self.board.cols, self.bow_m[0], self.sag_share[0]),
                                     (y, self.board.rows, self.bow_m[1], self.sag_share[1])):
            half = 0.5 * (n - 1) * s
            u = (np.asarray(coord, float) - half) / half
            out = out + (1.0 - share) * _arc(u, half, float(bow)) + share * _sag(u, float(bow))
        return out

    def points(self) -> np.ndarray:
        """The inner corners on the bent surface, shape (cols * rows, 3), board frame."""
        p = self.board.object_points().copy()
        p[:, 2] = self.height(p[:, 0], p[:, 1])
        return p

    def intersect(self, origin: np.ndarray, dx: np.ndarray, dy: np.ndarray, dz: np.ndarray,
                  iterations: int = 4) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Where rays from ``origin`` (board frame, shape (3,)) along ``(dx, dy, dz)`` meet the
        surface: the plane's intersection, then fixed-point steps along the ray (the slope
        of a bow of millimetres over a board is a few thousandths, so each step gains
        about three digits).

        Returns
        -------
        x, y : ndarray
            Board coordinates of the hit.
        lam : ndarray
            Ray parameter (positive in front of the camera).
        """
        lam = -origin[2] / dz
        for _ in range(iterations):
            x = origin[0] + lam * dx
            y = origin[1] + lam * dy
            lam = (self.height(x, y) - origin[2]) / dz
        return origin[0] + lam * dx, origin[1] + lam * dy, lam
