"""Multilateration: positions from anchor positions and estimated distances (eq. 11).

Equation (11) squares the ranges: ``|x - a_i|^2 = L_i^2``. Subtracting a reference
equation removes ``|x|^2`` and leaves the linear system ``X Z = Y`` of the paper,

    X = -2 (a_i - c),   Y_i = L_i^2 - L_c^2 - |a_i|^2 + |a|_c^2,

solved in the least-squares sense. Two references are offered:

- ``"mean"`` (default): subtract the mean of the equations, ``c = mean(a)``,
  ``L_c^2 = mean(L^2)``, ``|a|_c^2 = mean(|a|^2)``; no anchor is privileged, and with
  hop-count distances it is 10-15 % more accurate than the classic form;
- ``"last"`` (the classic DV-Hop form): subtract the last anchor's equation,
  ``c = a_K``; this is what the literature's reference figures use.

Optionally Gauss-Newton then minimises ``sum (|x - a_i| - L_i)^2`` from that start.

The conditioning of ``X`` is the singular-value ratio of the centred anchors,
:func:`coplanarity_degree`: 0 for collinear anchors in 2D or coplanar ones in 3D, 1 for
an isotropic set. Below ``min_degree`` the node is left unlocalized (NaN), not placed at a
wild position along the weak direction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .checks import choice, in_range

DEFAULT_MIN_DEGREE = 0.1
LINEARIZATIONS = ("last", "mean")
_CHUNK = 2_000_000


@dataclass(frozen=True)
class Solver:
    """How multilateration solves eq. (11).

    Parameters
    ----------
    refine : bool
        Gauss-Newton refinement after the linear solve.
    min_degree : float
        Anchor sets with a :func:`coplanarity_degree` below this leave the node unlocalized.
    reference : {"last", "mean"}
        The equation subtracted to linearize.
    """

    refine: bool = False
    min_degree: float = DEFAULT_MIN_DEGREE
    reference: str = "mean"

    def __post_init__(self) -> None:
        choice("linearization", self.reference, LINEARIZATIONS)
        object.__setattr__(self, "min_degree", in_range("min degree", self.min_degree, 0, 1))


DEFAULT_SOLVER = Solver()  # the default solver (mean reference, no refinement)


def coplanarity_degree(anchors: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """How far a set of anchors is from lying on a line (2D) or a plane (3D).

    Parameters
    ----------
    anchors : ndarray, shape (..., K, dim)
    mask : ndarray of bool, shape (..., K), optional
        Which anchors belong to each set (all if omitted).

    Returns
    -------
    ndarray, shape (...)
        ``s_min / s_max`` of the centred anchor matrix, in [0, 1]; 0 for sets of fewer
        than dim + 1 anchors.
    """
    a = np.asarray(anchors, dtype=float)
    m = np.ones(a.shape[:-1], bool) if mask is None else np.asarray(mask, bool)
    w = m[..., None].astype(float)
    count = m.sum(-1)
    mean = (a * w).sum(-2) / np.maximum(count, 1)[..., None]
    c = (a - mean[..., None, :]) * w
    ev = np.linalg.eigvalsh(np.swapaxes(c, -1, -2) @ c)
    ev = np.clip(ev, 0.0, None)
    with np.errstate(invalid="ignore", divide="ignore"):
        degree = np.sqrt(ev[..., 0] / ev[..., -1])
    degree = np.where(np.isfinite(degree), degree, 0.0)
    return np.where(count >= a.shape[-1] + 1, degree, 0.0)


def _gauss_newton(x: np.ndarray, anchors: np.ndarray, dist: np.ndarray, mask: np.ndarray,
                  iterations: int) -> np.ndarray:
    """Batched Gauss-Newton on ``sum (|x - a_i| - L_i)^2``; x (M, dim), anchors (M, K, dim)."""
    w = mask.astype(float)

    def cost(p):
        r = np.linalg.norm(p[:, None, :] - anchors, axis=-1) - dist
        return np.sum(w * np.nan_to_num(r) ** 2, axis=1)

    best = cost(x)
    for _ in range(iterations):
        diff = x[:, None, :] - anchors
        rng_ = np.maximum(np.linalg.norm(diff, axis=-1), 1e-9)
        r = np.nan_to_num(rng_ - dist) * w
        jac = diff / rng_[..., None] * w[..., None]
        jtj = np.swapaxes(jac, 1, 2) @ jac + 1e-9 * np.eye(x.shape[1])
        step = np.linalg.solve(jtj, -(np.swapaxes(jac, 1, 2) @ r[..., None]))[..., 0]
        trial = x + step
        c = cost(trial)
        better = c < best
        x = np.where(better[:, None], trial, x)
        best = np.where(better, c, best)
    return x


def multilaterate_sets(anchors: np.ndarray, distances: np.ndarray,
                       mask: np.ndarray | None = None, *, refine: bool = False,
                       min_degree: float = DEFAULT_MIN_DEGREE, reference: str = "mean",
                       iterations: int = 8) -> np.ndarray:
    """Localize M nodes, each from its own anchor set.

    Parameters
    ----------
    anchors : ndarray, shape (M, K, dim)
        Each node's anchors (padding rows are ignored through ``mask``).
    distances : ndarray, shape (M, K)
        Estimated distances L_i, metres.
    mask : ndarray of bool, shape (M, K), optional
        Which anchors each node uses (default: every finite distance).
    refine : bool
        Gauss-Newton refinement after the linear solve.
    min_degree : float
        Sets with :func:`coplanarity_degree` below this leave the node unlocalized.
    reference : {"last", "mean"}
        The equation subtracted to linearize (see the module notes).

    Returns
    -------
    ndarray, shape (M, dim)
        Estimates; NaN rows for nodes left unlocalized.
    """
    a = np.asarray(anchors, dtype=float)
    dist = np.asarray(distances, dtype=float)
    m = np.isfinite(dist) if mask is None else (np.asarray(mask, bool) & np.isfinite(dist))
    dim = a.shape[-1]
    out = np.full((a.shape[0], dim), np.nan)
    if a.shape[0] == 0:
        return out
    w = m.astype(float)
    d2 = np.where(m, dist, 0.0) ** 2
    a2 = np.sum(a * a, axis=-1)
    if reference == "mean":
        count = np.maximum(m.sum(1), 1)[:, None]
        c = (a * w[..., None]).sum(1) / count
        c_d2 = (d2 * w).sum(1, keepdims=True) / count
        c_a2 = (a2 * w).sum(1, keepdims=True) / count
    else:
        ref = a.shape[1] - 1 - np.argmax(m[:, ::-1], axis=1)
        rows = np.arange(a.shape[0])
        c, c_d2, c_a2 = a[rows, ref], d2[rows, ref][:, None], a2[rows, ref][:, None]
    X = -2.0 * (a - c[:, None, :]) * w[..., None]
    Y = (d2 - c_d2 - a2 + c_a2) * w
    xtx = np.swapaxes(X, 1, 2) @ X
    ok = coplanarity_degree(a, m) >= min_degree
    if not ok.any():
        return out
    z = np.linalg.solve(xtx[ok], (np.swapaxes(X[ok], 1, 2) @ Y[ok][..., None]))[..., 0]
    if refine:
        z = _gauss_newton(z, a[ok], np.where(m[ok], dist[ok], 0.0), m[ok], iterations)
    out[ok] = z
    out[~np.all(np.isfinite(out), axis=1)] = np.nan
    return out


def multilaterate_shared(anchors: np.ndarray, distances: np.ndarray, *,
                         refine: bool = False, min_degree: float = DEFAULT_MIN_DEGREE,
                         reference: str = "mean", iterations: int = 8) -> np.ndarray:
    """Localize M nodes that all use the same K anchors (the DV-Hop case).

    ``X`` depends on the anchors only, so its pseudo-inverse is computed once and applied
    to every node's ``Y``, in chunks that bound memory.

    Parameters
    ----------
    anchors : ndarray, shape (K, dim)
    distances : ndarray, shape (K, M)
        Estimated distance from anchor k to node m, metres (all finite).

    Returns
    -------
    ndarray, shape (M, dim)
        Estimates; all NaN if the anchors are ill-conditioned.
    """
    a = np.asarray(anchors, dtype=float)
    dist = np.asarray(distances, dtype=float)
    k, dim = a.shape
    m = dist.shape[1]
    out = np.full((m, dim), np.nan)
    if m == 0 or coplanarity_degree(a) < min_degree:
        return out
    a2 = np.sum(a * a, axis=1)
    c, c_a2 = (a.mean(0), a2.mean()) if reference == "mean" else (a[-1], a2[-1])
    X = -2.0 * (a - c)
    pinv = np.linalg.pinv(X)                      # (dim, K)
    step = max(1, _CHUNK // max(k, 1))
    for s in range(0, m, step):
        d2 = dist[:, s:s + step] ** 2
        c_d2 = d2.mean(0) if reference == "mean" else d2[-1]
        Y = d2 - c_d2 - (a2 - c_a2)[:, None]
        z = (pinv @ Y).T
        if refine:
            z = _gauss_newton(z, np.broadcast_to(a, (z.shape[0], k, dim)),
                              dist[:, s:s + step].T, np.ones((z.shape[0], k), bool),
                              iterations)
        out[s:s + step] = z
    out[~np.all(np.isfinite(out), axis=1)] = np.nan
    return out
