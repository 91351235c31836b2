"""Choosing each node's anchors so that they are not close to one plane (§3.3).

In 3D, four or more anchors close to one plane give two mirror solutions of eq. (11) and
an ill-conditioned ``X``; virtual beacons make this common, since a mobile beacon flying a
level lane broadcasts from one plane. The paper's "common plane degree" is not defined
there; we measure it as the singular-value ratio of the centred anchor set,
:func:`.multilateration.coplanarity_degree` (``s_3 / s_1``: 0 for a plane, 1 for an
isotropic set). Unlike a tetrahedron-volume ratio it is defined for sets of any size and
is exactly the conditioning of the mean-centred ``X`` of eq. (11).

:func:`select_anchor_sets` starts from each node's ``start`` nearest anchors in hops
(near anchors have the smallest distance errors) and, while the set's degree is below
``target`` and it has fewer than ``largest`` anchors, adds the candidate among the
``pool`` nearest that raises the degree most.
"""

from __future__ import annotations

import numpy as np

from .graph import UNREACHABLE
from .multilateration import coplanarity_degree


def nearest_candidates(hops: np.ndarray, pool: int) -> tuple[np.ndarray, np.ndarray]:
    """Each node's ``pool`` nearest anchors in hops (ties: lower anchor index first).

    Parameters
    ----------
    hops : ndarray of uint16, shape (M, A)
        Node-to-anchor hop counts.

    Returns
    -------
    index : ndarray of int, shape (M, P)
        Anchor indices, P = min(pool, A).
    valid : ndarray of bool, shape (M, P)
        False where the anchor is unreachable.
    """
    p = min(pool, hops.shape[1])
    index = np.argsort(hops, axis=1, kind="stable")[:, :p]
    valid = np.take_along_axis(hops, index, axis=1) != UNREACHABLE
    return index, valid


def select_anchor_sets(positions: np.ndarray, valid: np.ndarray, *, start: int,
                       largest: int, target: float) -> tuple[np.ndarray, np.ndarray]:
    """Grow each node's anchor set until it is far enough from a plane.

    Parameters
    ----------
    positions : ndarray, shape (M, P, dim)
        Each node's candidate anchors, nearest first.
    valid : ndarray of bool, shape (M, P)
    start, largest : int
        Initial and largest set sizes.
    target : float
        Coplanarity degree to reach, in [0, 1].

    Returns
    -------
    chosen : ndarray of bool, shape (M, P)
    degree : ndarray, shape (M,)
        The degree of each chosen set.
    """
    p = positions.shape[1]
    rank = np.cumsum(valid, axis=1)
    chosen = valid & (rank <= start)
    degree = coplanarity_degree(positions, chosen)
    for _ in range(max(largest - start, 0)):
        need = (degree < target) & (chosen.sum(1) < largest) & (valid & ~chosen).any(1)
        if not need.any():
            break
        rows = np.flatnonzero(need)
        trial = chosen[rows][:, None, :] | np.eye(p, dtype=bool)[None]     # (R, P, P)
        free = valid[rows] & ~chosen[rows]
        deg = coplanarity_degree(np.broadcast_to(positions[rows][:, None],
                                                 (rows.size, p, p, positions.shape[2])),
                                 trial)
        deg = np.where(free, deg, -1.0)
        best = np.argmax(deg, axis=1)                                       # nearest on ties
        chosen[rows, best] = True
        degree[rows] = deg[np.arange(rows.size), best]
    return chosen, degree
