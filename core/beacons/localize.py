"""Run one spec end to end: build the network, localize with the chosen algorithm.

This is the one entry point the CLI, the experiments and the GUI call.
"""

from __future__ import annotations

import numpy as np

from ..progress import Cancelled, Progress, sub_progress
from .baselines import amorphous, centroid
from .dvhop import dv_hop
from .hierarchy import HierarchyOptions, hierarchy
from .mobile import MobilePlan, mb_dv_hop, tmb_dv_hop
from .multilateration import Solver
from .network import Network, make_network
from .radio import Radio
from .result import BeaconRun
from .spec import ALGORITHMS, RunSpec

__all__ = ["ALGORITHMS", "build_network", "localize", "run"]


def _extra_anchors(spec: RunSpec) -> int:
    """A generous count of the virtual beacons a mobile run will add (memory estimate)."""
    if not spec.mobile:
        return 0
    s = spec.resolved()
    lanes = (spec.side / s.path_spacing + 1) ** (spec.dim - 1)
    return int(s.mobile_beacons * lanes * (spec.side + s.path_spacing)
               / s.broadcast_spacing * 1.5) + 16


def build_network(spec: RunSpec, *, memory_limit: int | None = None) -> Network:
    """The spec's network (the same for every algorithm with the same network fields)."""
    radio = Radio(spec.radio, alpha=spec.alpha, p_link=spec.p_link, doi=spec.doi)
    return make_network(dim=spec.dim, region=spec.region, side=spec.side, nodes=spec.nodes,
                        beacons=spec.beacons, radius=spec.radius, seed=spec.seed,
                        deployment=spec.deployment, jitter=spec.jitter, radio=radio,
                        extra_anchors=_extra_anchors(spec), memory_limit=memory_limit)


def localize(network: Network, spec: RunSpec, *, progress: Progress | None = None,
             cancelled: Cancelled | None = None) -> BeaconRun:
    """Localize ``network`` with ``spec.algorithm``.

    Parameters
    ----------
    network : Network
        Usually :func:`build_network` of the same spec.
    spec : RunSpec

    Returns
    -------
    BeaconRun
    """
    s = spec.resolved()
    solver = Solver(refine=s.refine, reference=s.linearization)
    kw = {"progress": progress, "cancelled": cancelled}
    # the mobile beacons' randomness is a fourth stream of the seed: the network's
    # three streams (deployment, beacons, radio) do not depend on the algorithm.
    mobile_rng = np.random.default_rng(np.random.SeedSequence(int(s.seed)).spawn(4)[3])
    if s.algorithm in ("dv-hop", "3d-dv-hop"):
        loc = dv_hop(network, solver=solver, **kw)
    elif s.algorithm == "centroid":
        loc = centroid(network, **kw)
    elif s.algorithm == "amorphous":
        loc = amorphous(network, solver=solver, **kw)
    else:
        plan = MobilePlan(s.mobile_beacons, s.path, s.path_spacing, s.broadcast_spacing)
        if s.algorithm == "mb-dv-hop":
            loc = mb_dv_hop(network, plan, mobile_rng, solver=solver, **kw)
        elif s.algorithm == "tmb-dv-hop":
            loc = tmb_dv_hop(network, plan, mobile_rng, solver=solver, **kw)
        else:
            loc = hierarchy(network, plan, mobile_rng, solver=solver,
                            options=HierarchyOptions(levels=s.levels), **kw)
    return BeaconRun(s.algorithm, s.params(), network.positions, network.is_beacon,
                     loc.estimates, loc.unreachable, loc.virtual_beacons, loc.levels)


def run(spec: RunSpec, *, progress: Progress | None = None,
        cancelled: Cancelled | None = None, memory_limit: int | None = None) -> BeaconRun:
    """Build the spec's network and localize it.

    Raises
    ------
    BeaconInputError
        Impossible parameters (also too few beacons for the algorithm).
    NetworkTooLargeError
        The network would not fit in memory.
    CancelledError
        ``cancelled()`` returned True.
    """
    network = build_network(spec, memory_limit=memory_limit)
    return localize(network, spec, progress=sub_progress(progress, 0.05, 1.0),
                    cancelled=cancelled)
