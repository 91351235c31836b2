"""The result of one run, and its ``courtside.beacons/1`` file.

Errors are over the unknown nodes (not beacons) that were localized, as a fraction of R.
``coverage`` is the share of unknown nodes localized; ``unlocalized`` counts the others,
``unreachable`` lists the unknown nodes with no path to any anchor (a disconnected
network). In the file a beacon's ``estimate`` is its own (known) position, so the nodes
with ``"estimate": null`` are exactly the ``unlocalized`` ones.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..files.fields import Fields
from ..files.json_writing import write_json
from ..files.reading import format_tag, read_json


@dataclass(frozen=True, eq=False)
class BeaconRun:
    """One localization run.

    Attributes
    ----------
    algorithm : str
    params : dict
        The resolved run parameters (``RunSpec.params``).
    positions : ndarray, shape (N, dim)
        True positions.
    is_beacon : ndarray of bool, shape (N,)
    estimates : ndarray, shape (N, dim)
        NaN rows for unlocalized nodes.
    unreachable : ndarray of bool, shape (N,)
    virtual_beacons : ndarray, shape (V, dim)
    levels : ndarray of int, shape (N,), or None
    """

    algorithm: str
    params: dict
    positions: np.ndarray
    is_beacon: np.ndarray
    estimates: np.ndarray
    unreachable: np.ndarray
    virtual_beacons: np.ndarray
    levels: np.ndarray | None = None

    @property
    def radius(self) -> float:
        return float(self.params["radius"])

    @property
    def unknown(self) -> np.ndarray:
        """Mask of the unknown (non-beacon) nodes, shape (N,)."""
        return ~self.is_beacon

    @property
    def errors_r(self) -> np.ndarray:
        """Error of each localized unknown node as a fraction of R, shape (M,)."""
        u = self.unknown & np.all(np.isfinite(self.estimates), axis=1)
        return np.linalg.norm(self.estimates[u] - self.positions[u], axis=1) / self.radius

    @property
    def unlocalized(self) -> int:
        return int(np.sum(self.unknown & ~np.all(np.isfinite(self.estimates), axis=1)))

    @property
    def coverage(self) -> float:
        """Share of unknown nodes localized, in [0, 1] (1 when there are none)."""
        total = int(self.unknown.sum())
        return 1.0 if total == 0 else 1.0 - self.unlocalized / total

    @property
    def mean_error_r(self) -> float:
        """NaN when no unknown node was localized."""
        e = self.errors_r
        return float(e.mean()) if e.size else float("nan")

    @property
    def max_error_r(self) -> float:
        e = self.errors_r
        return float(e.max()) if e.size else float("nan")

    def to_document(self) -> dict:
        """The ``courtside.beacons/1`` document."""
        nodes = []
        for i in range(self.positions.shape[0]):
            est = self.estimates[i]
            nodes.append({"id": i, "beacon": bool(self.is_beacon[i]),
                          "true": [float(v) for v in self.positions[i]],
                          "estimate": [float(v) for v in est] if np.all(np.isfinite(est))
                          else None})
            if self.levels is not None:
                nodes[-1]["level"] = int(self.levels[i])

        def num(v: float):
            return None if not np.isfinite(v) else float(v)

        doc = {"format": format_tag("beacons"), "algorithm": self.algorithm,
               "params": dict(self.params), "nodes": nodes,
               "mean_error_r": num(self.mean_error_r), "max_error_r": num(self.max_error_r),
               "unlocalized": self.unlocalized, "coverage": float(self.coverage),
               "unreachable": [int(i) for i in np.flatnonzero(self.unreachable & self.unknown)]}
        if len(self.virtual_beacons):
            doc["virtual_beacons"] = [[float(v) for v in p] for p in self.virtual_beacons]
        return doc


def write_run(path: str | os.PathLike, run: BeaconRun) -> Path:
    """Write ``run`` as a ``courtside.beacons/1`` file, atomically."""
    return write_json(path, run.to_document())


def read_run_summary(path: str | os.PathLike) -> dict:
    """Read the summary of a ``courtside.beacons/1`` file, with its fields checked.

    Returns
    -------
    dict
        ``algorithm``, ``params`` (dict), ``unlocalized`` (int), ``nodes`` (the node list),
        and ``mean_error_r`` / ``max_error_r`` (float, or None if nothing was localized).
    """
    doc = read_json(path, "beacons")
    f = Fields(doc, path)
    out = {"algorithm": f.string("algorithm"), "params": dict(f.sub("params").data),
           "unlocalized": f.integer("unlocalized", minimum=0),
           "nodes": [dict(n.data) for n in f.items("nodes")]}
    for key in ("mean_error_r", "max_error_r"):
        out[key] = None if f.raw(key) is None else f.number(key, minimum=0.0)
    return out
