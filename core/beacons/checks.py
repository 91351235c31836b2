"""Input checks at the door of the beacon engine, and the error they raise.

Every public function of :mod:`courtside.core.beacons` checks its user-facing parameters with these
helpers, so a bad value is reported by its name, with what was expected and what to do.
"""

from __future__ import annotations

import math
import numbers

from ..errors import CourtsideError


class BeaconInputError(CourtsideError):
    """A beacon network or experiment was asked for with impossible parameters."""


class NetworkTooLargeError(BeaconInputError):
    """The network would not fit in memory; it was refused before anything was allocated."""


def positive_int(name: str, value: object, *, minimum: int = 1) -> int:
    """``value`` as an int >= ``minimum``, or :class:`BeaconInputError` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        if isinstance(value, numbers.Real) and math.isfinite(float(value)) \
                and float(value).is_integer():
            value = int(value)
        else:
            raise BeaconInputError(f"{name} must be a whole number >= {minimum}, got {value!r}")
    if int(value) < minimum:
        raise BeaconInputError(f"{name} must be >= {minimum}, got {value}; "
                               f"give a larger {name}")
    return int(value)


def finite(name: str, value: object) -> float:
    """``value`` as a finite float, or :class:`BeaconInputError` naming ``name``."""
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise BeaconInputError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise BeaconInputError(f"{name} must be a finite number, got {value!r}; "
                               f"give a real value for {name}")
    return v


def positive(name: str, value: object) -> float:
    """``value`` as a finite float > 0, or :class:`BeaconInputError` naming ``name``."""
    v = finite(name, value)
    if v <= 0:
        raise BeaconInputError(f"{name} must be > 0, got {v:g}; give a positive {name}")
    return v


def in_range(name: str, value: object, low: float, high: float) -> float:
    """``value`` as a finite float in [low, high], or :class:`BeaconInputError`."""
    v = finite(name, value)
    if not low <= v <= high:
        raise BeaconInputError(f"{name} must be between {low:g} and {high:g}, got {v:g}")
    return v


def choice(name: str, value: object, options: tuple[str, ...]) -> str:
    """``value`` if it is one of ``options``, or :class:`BeaconInputError` listing them."""
    if value not in options:
        raise BeaconInputError(f"{name} must be one of {', '.join(options)}; got {value!r}")
    return str(value)
