"""One localization run, fully described: the network, the algorithm and its options.

A :class:`RunSpec` is what the CLI's ``beacons run`` builds, what an experiment varies,
and what is shipped to worker processes (it is small and picklable). Everything random
in a run derives from ``seed``, so a spec is a reproducible experiment.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from .checks import BeaconInputError, choice, finite, in_range, positive, positive_int
from .multilateration import LINEARIZATIONS
from .network import DEPLOYMENTS
from .paths import PATHS
from .radio import MODELS
from .region import REGIONS

ALGORITHMS = ("dv-hop", "3d-dv-hop", "mb-dv-hop", "tmb-dv-hop", "hierarchy", "centroid",
              "amorphous")
MOBILE = {"mb-dv-hop": 1, "tmb-dv-hop": 3, "hierarchy": 3}


@dataclass(frozen=True)
class RunSpec:
    """Parameters of one run (see ``courtside beacons run --help``).

    ``nodes`` counts every static node, beacons included. ``path_spacing`` defaults to R
    and ``broadcast_spacing`` to R / 2; ``mobile_beacons`` to 1 (MB), 3 (TMB, hierarchy).
    """

    algorithm: str
    nodes: int
    beacons: int
    radius: float
    dim: int = 2
    region: str = "square"
    side: float = 100.0
    seed: int = 1
    deployment: str = "uniform"
    jitter: float = 0.5
    radio: str = "unit-disk"
    alpha: float = 0.5
    p_link: float = 0.5
    doi: float = 0.0
    mobile_beacons: int | None = None
    path: str = "scan"
    path_spacing: float | None = None
    broadcast_spacing: float | None = None
    linearization: str = "mean"
    refine: bool = False
    levels: int = 3

    def __post_init__(self) -> None:
        choice("algorithm", self.algorithm, ALGORITHMS)
        if self.dim not in (2, 3):
            raise BeaconInputError(f"dim must be 2 or 3, got {self.dim!r}")
        if self.algorithm in ("3d-dv-hop", "hierarchy") and self.dim != 3:
            raise BeaconInputError(f"{self.algorithm} is a 3D algorithm: give --dim 3")
        if self.algorithm == "amorphous" and self.dim != 2:
            raise BeaconInputError("amorphous is a 2D algorithm: give --dim 2")
        choice("region", self.region, REGIONS)
        choice("deployment", self.deployment, DEPLOYMENTS)
        choice("radio", self.radio, MODELS)
        choice("path", self.path, PATHS)
        choice("linearization", self.linearization, LINEARIZATIONS)
        n = positive_int("nodes", self.nodes, minimum=2)
        b = positive_int("beacons", self.beacons, minimum=0)
        if b > n:
            raise BeaconInputError(f"beacons ({b}) cannot exceed nodes ({n}): nodes counts "
                                   "every static node, beacons included")
        positive("radius", self.radius)
        positive("side", self.side)
        finite("seed", self.seed)
        positive_int("seed", self.seed, minimum=0)
        in_range("jitter", self.jitter, 0.0, 1.0)
        in_range("alpha", self.alpha, 1e-6, 1.0)
        in_range("p_link", self.p_link, 0.0, 1.0)
        in_range("doi", self.doi, 0.0, 0.2)
        positive_int("levels", self.levels)
        if self.mobile_beacons is not None:
            positive_int("mobile beacons", self.mobile_beacons)
            fixed = {"mb-dv-hop": 1, "tmb-dv-hop": 3}.get(self.algorithm)
            if fixed is not None and self.mobile_beacons != fixed:
                raise BeaconInputError(f"{self.algorithm} uses {fixed} mobile beacon(s) by "
                                       f"definition, got {self.mobile_beacons}; use "
                                       "hierarchy (3D) for another count")
        for name in ("path_spacing", "broadcast_spacing"):
            if getattr(self, name) is not None:
                positive(name.replace("_", " "), getattr(self, name))
        need = {"centroid": 1}.get(self.algorithm, 0 if self.mobile else self.dim + 1)
        if b < need:
            raise BeaconInputError(
                f"{self.algorithm} needs at least {need} static beacons in {self.dim}D "
                f"(dim + 1 for multilateration), got {b}; add beacons, or use a "
                "mobile-beacon algorithm")

    @property
    def mobile(self) -> bool:
        return self.algorithm in MOBILE

    def resolved(self) -> RunSpec:
        """The spec with the algorithm-dependent defaults filled in."""
        if not self.mobile:
            return self
        return dataclasses.replace(
            self,
            mobile_beacons=self.mobile_beacons or MOBILE[self.algorithm],
            path_spacing=self.path_spacing or float(self.radius),
            broadcast_spacing=self.broadcast_spacing or float(self.radius) / 2)

    def params(self) -> dict:
        """The ``params`` object of a ``courtside.beacons/1`` file."""
        spec = self.resolved()
        out = {"dim": spec.dim, "region": spec.region, "side": spec.side,
               "nodes": spec.nodes, "beacons": spec.beacons, "radius": spec.radius,
               "seed": spec.seed, "deployment": spec.deployment, "radio": spec.radio,
               "linearization": spec.linearization, "refine": spec.refine}
        if spec.deployment == "grid":
            out["jitter"] = spec.jitter
        if spec.radio == "quasi-unit-disk":
            out.update(alpha=spec.alpha, p_link=spec.p_link)
        if spec.radio == "doi":
            out["doi"] = spec.doi
        if spec.mobile:
            out.update(mobile_beacons=spec.mobile_beacons, path=spec.path,
                       path_spacing=spec.path_spacing,
                       broadcast_spacing=spec.broadcast_spacing)
        if spec.algorithm == "hierarchy":
            out["levels"] = spec.levels
        return out
