"""Range-free localization of sensor-network nodes from hop counts (paper §3.3, §4.2).

A static network (:mod:`.network`, :mod:`.radio`, :mod:`.graph`) holds a few beacons that
know their position; the unknown nodes estimate theirs from hop counts: DV-Hop and
3D-DV-Hop (:mod:`.dvhop`), the mobile-beacon variants MB-DV-Hop and TMB-DV-Hop
(:mod:`.mobile`), the 3D multi-mobile-beacon hierarchy (:mod:`.hierarchy`) and the Centroid
and Amorphous baselines (:mod:`.baselines`), all ending in :mod:`.multilateration`.
:mod:`.experiments` sweeps them over many seeded random networks, locally or on Dask.
"""

from .checks import BeaconInputError, NetworkTooLargeError
from .localize import ALGORITHMS, build_network, localize, run
from .network import Network, make_network
from .result import BeaconRun
from .spec import RunSpec

__all__ = ["ALGORITHMS", "BeaconInputError", "BeaconRun", "Network", "NetworkTooLargeError",
           "RunSpec", "build_network", "localize", "make_network", "run"]
