"""Radio link models: unit disk, quasi-unit disk, and DOI (range varies with direction).

- Unit disk: u and v are linked iff ``d(u, v) <= R``.
- Quasi-unit disk (Kuhn, Wattenhofer, Zollinger 2003): always linked within ``alpha R``,
  never beyond ``R``, and with probability ``p_link`` in between (one draw per pair, so
  the link is symmetric).
- DOI, the radio irregularity model of Zhou et al. (2004): each node's range in azimuth
  degree ``k`` is ``R K_k`` with ``K_0 = 1`` and ``K_k = K_{k-1} + U(-DOI, DOI)``. We
  close the random walk into a loop (a Brownian bridge: the drift ``K_360 - K_0`` is
  removed linearly, so degree 359 meets degree 0 smoothly) and clip ``K`` to [0.1, 2].
  A link needs both ends to reach each other, ``d <= R min(K_u(theta_uv), K_v(theta_vu))``,
  so links stay symmetric. In 3D the azimuth is taken in the xy plane.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .checks import choice, in_range

MODELS = ("unit-disk", "quasi-unit-disk", "doi")
DEGREES = 360


@dataclass(frozen=True)
class Radio:
    """A link model.

    Parameters
    ----------
    model : {"unit-disk", "quasi-unit-disk", "doi"}
    alpha : float
        Quasi-unit disk: the sure range as a fraction of R, in (0, 1].
    p_link : float
        Quasi-unit disk: link probability between ``alpha R`` and R, in [0, 1].
    doi : float
        DOI: the largest range change from one degree to the next, in [0, 0.2].
    """

    model: str = "unit-disk"
    alpha: float = 0.5
    p_link: float = 0.5
    doi: float = 0.0

    def __post_init__(self) -> None:
        choice("radio model", self.model, MODELS)
        object.__setattr__(self, "alpha", in_range("alpha", self.alpha, 1e-6, 1.0))
        object.__setattr__(self, "p_link", in_range("p_link", self.p_link, 0.0, 1.0))
        object.__setattr__(self, "doi", in_range("doi", self.doi, 0.0, 0.2))

    def reach_bound(self, radius: float) -> float:
        """An upper bound of the longest link, metres (for memory estimates)."""
        if self.model == "doi" and self.doi > 0:
            return radius * min(2.0, 1.0 + 3.0 * self.doi * np.sqrt(DEGREES))
        return radius

    def patterns(self, n: int, rng: np.random.Generator) -> np.ndarray | None:
        """Per-node range factors ``K`` by azimuth degree, shape (n, 360), float32; or None."""
        if self.model != "doi":
            return None
        steps = rng.uniform(-self.doi, self.doi, size=(n, DEGREES)).astype(np.float32)
        walk = np.concatenate([np.zeros((n, 1), np.float32), np.cumsum(steps, axis=1)], 1)
        drift = walk[:, -1:] * (np.arange(DEGREES + 1, dtype=np.float32) / DEGREES)
        return np.clip(1.0 + (walk - drift)[:, :DEGREES], 0.1, 2.0)

    def reach(self, radius: float, patterns: np.ndarray | None) -> float:
        """The longest possible link of this network, metres."""
        if patterns is None:
            return radius
        return float(radius * patterns.max()) if patterns.size else radius

    def keep(self, d: np.ndarray, radius: float, rng: np.random.Generator, *,
             vectors: np.ndarray | None = None, pattern_a: np.ndarray | None = None,
             pattern_b: np.ndarray | None = None) -> np.ndarray:
        """Which candidate pairs are linked.

        Parameters
        ----------
        d : ndarray, shape (E,)
            Pair distances, metres (all within :meth:`reach`).
        radius : float
        rng : numpy.random.Generator
            Quasi-unit disk draws (one per pair, in the given pair order).
        vectors : ndarray, shape (E, dim), optional
            ``b - a`` per pair (DOI only).
        pattern_a, pattern_b : ndarray, shape (E, 360), optional
            Range factors of each pair's ends (DOI only); None for an isotropic end (a
            mobile beacon).

        Returns
        -------
        ndarray of bool, shape (E,)
        """
        if self.model == "unit-disk":
            return d <= radius
        if self.model == "quasi-unit-disk":
            draw = rng.random(d.shape[0])
            return (d <= self.alpha * radius) | ((d <= radius) & (draw < self.p_link))
        assert vectors is not None
        az = np.degrees(np.arctan2(vectors[:, 1], vectors[:, 0]))
        k_ab = np.floor(az).astype(np.int64) % DEGREES
        k_ba = (k_ab + DEGREES // 2) % DEGREES
        rows = np.arange(d.shape[0])
        factor = np.full(d.shape[0], np.inf)
        if pattern_a is not None:
            factor = np.minimum(factor, pattern_a[rows, k_ab])
        if pattern_b is not None:
            factor = np.minimum(factor, pattern_b[rows, k_ba])
        return d <= radius * factor
