"""The truth simulator's own ITF court: painted lines with their own widths, the net, the
keypoints, and the court's colours.

Separate code from :mod:`courtside.core.court.model` (what registration fits): the
constants are written again here from the ITF Rules of Tennis (Rule 1 and Appendix I), so
that a mistake in one is caught by comparing the two (the tests do, and only they).

Court frame: origin on the ground at the centre of the net, ``x`` towards the far baseline,
``y`` to the left seen from the near end, ``z`` up, metres. The court is 23.77 m x 10.97 m
(doubles), 8.23 m (singles); the service lines are 6.40 m from the net; every dimension is
measured to the *outside* edges of the lines, and a line lies inside the area it bounds. The
centre service line is centred on ``y = 0``; the centre marks are 10 cm long, inside the
court, touching the baselines. The net posts stand 0.914 m outside the doubles sidelines;
the net is 1.07 m high at the posts and 0.914 m at the centre.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

COURT_LENGTH_M = 23.77
DOUBLES_WIDTH_M = 10.97
SINGLES_WIDTH_M = 8.23
NET_TO_SERVICE_LINE_M = 6.40
CENTRE_MARK_LENGTH_M = 0.10
POST_OUTSIDE_DOUBLES_M = 0.914
NET_AT_POSTS_M = 1.07
NET_AT_CENTRE_M = 0.914

HALF_L = COURT_LENGTH_M / 2.0        # outer edge of a baseline, |x|
HALF_D = DOUBLES_WIDTH_M / 2.0       # outer edge of a doubles sideline, |y|
HALF_S = SINGLES_WIDTH_M / 2.0       # outer edge of a singles sideline, |y|
SERVICE_X = NET_TO_SERVICE_LINE_M    # outer edge of a service line, |x|
POST_Y = HALF_D + POST_OUTSIDE_DOUBLES_M

#: The painted lines, in the order and with the names of the court model's lines.
LINE_NAMES = (
    "near_baseline", "far_baseline",
    "left_doubles_sideline", "right_doubles_sideline",
    "left_singles_sideline", "right_singles_sideline",
    "near_service_line", "far_service_line",
    "centre_service_line", "near_centre_mark", "far_centre_mark",
)
BASELINES = ("near_baseline", "far_baseline")

#: Court colours, BGR: the playing area inside the outer edges of the lines, the run-off
#: around it, and the paint.
SURFACES: dict[str, dict[str, tuple[float, float, float]]] = {
    "blue_hard": {"court": (150, 100, 58), "surround": (82, 122, 62), "paint": (232, 236, 238)},
    "green_hard": {"court": (72, 112, 52), "surround": (60, 86, 44), "paint": (228, 234, 232)},
    "two_blue_hard": {"court": (168, 108, 34), "surround": (186, 140, 82),
                      "paint": (236, 238, 236)},
    "clay": {"court": (62, 98, 186), "surround": (56, 90, 172), "paint": (206, 216, 226)},
    "grass": {"court": (62, 132, 84), "surround": (56, 124, 78), "paint": (226, 234, 232)},
}


@dataclass(frozen=True)
class PaintedLine:
    """One painted line: an axis-aligned rectangle on the ground, court frame.

    ``x0 < x1`` and ``y0 < y1`` are opposite corners, metres; ``width`` is the painted width
    (the rectangle's short side).
    """

    name: str
    x0: float
    y0: float
    x1: float
    y1: float
    width: float


@dataclass(frozen=True)
class CourtTruth:
    """One real court: the width of each line, its colours and its surface.

    Attributes
    ----------
    line_widths_m : mapping of str to float
        Width of every line of :data:`LINE_NAMES`, metres.
    surface : str
        A key of :data:`SURFACES` ("blue_hard", "green_hard", "two_blue_hard", "clay",
        "grass"): it also selects the texture (grass has mowing stripes, clay sweep marks).
    court_bgr, surround_bgr, paint_bgr : tuple of float
        Colours of the playing area, of the run-off and of the line paint, BGR 0-255.
    inner_margin_m : float
        How far beyond the outer edges of the baselines and doubles sidelines the playing
        area's colour reaches (0: the colour changes at the lines' outer edges).
    wear : float
        0 (fresh paint) to 1: how much of the surface shows through worn paint, at most.
    texture_seed : int
        Seed of the surface texture and of the wear pattern (one court, one texture).
    """

    line_widths_m: Mapping[str, float]
    surface: str = "blue_hard"
    court_bgr: tuple[float, float, float] = SURFACES["blue_hard"]["court"]
    surround_bgr: tuple[float, float, float] = SURFACES["blue_hard"]["surround"]
    paint_bgr: tuple[float, float, float] = SURFACES["blue_hard"]["paint"]
    inner_margin_m: float = 0.0
    wear: float = 0.1
    texture_seed: int = 0

    def __post_init__(self) -> None:
        missing = [n for n in LINE_NAMES if n not in self.line_widths_m]
        if missing:
            raise ValueError(f"line widths missing for {missing}")
        bad = {n: w for n, w in self.line_widths_m.items() if not 0.0 < float(w) <= 0.2}
        if bad:
            raise ValueError(f"line widths must be in (0, 0.2] m, got {bad}")
        if self.surface not in SURFACES:
            raise ValueError(f"surface must be one of {tuple(SURFACES)}, got {self.surface!r}")
        object.__setattr__(self, "line_widths_m",
                           {n: float(self.line_widths_m[n]) for n in LINE_NAMES})

    def lines(self) -> tuple[PaintedLine, ...]:
        """The painted rectangles with this court's widths, in :data:`LINE_NAMES` order."""
        return painted_lines(self.line_widths_m)


def standard_court(surface: str = "blue_hard", *, baseline_width_m: float = 0.10,
                   line_width_m: float = 0.05) -> CourtTruth:
    """A court with the ITF's nominal widths and the surface's nominal colours."""
    widths = {n: (baseline_width_m if n in BASELINES else line_width_m) for n in LINE_NAMES}
    c = SURFACES[surface]
    return CourtTruth(widths, surface, c["court"], c["surround"], c["paint"])


def random_court(rng: np.random.Generator) -> CourtTruth:
    """A random real court: each line its own width (baselines 5-10 cm, the others
    4.5-5.5 cm), a random surface, its colours varied by up to about 8 %, a random
    playing-area margin and paint wear."""
    widths = {n: float(rng.uniform(0.05, 0.10) if n in BASELINES else rng.uniform(0.045, 0.055))
              for n in LINE_NAMES}
    surface = str(rng.choice(list(SURFACES)))
    c = SURFACES[surface]

    def vary(bgr, spread):
        g = rng.uniform(1.0 - spread, 1.0 + spread) * rng.uniform(1 - spread / 3, 1 + spread / 3, 3)
        return tuple(float(v) for v in np.clip(np.asarray(bgr) * g, 0.0, 255.0))

    same_colour = surface in ("clay", "grass")
    margin = 0.0 if same_colour or rng.uniform() < 0.5 else float(rng.uniform(0.2, 1.5))
    return CourtTruth(
        widths, surface, vary(c["court"], 0.08), vary(c["surround"], 0.08),
        vary(c["paint"], 0.03), margin, float(rng.uniform(0.0, 0.35)),
        int(rng.integers(2**31)),
    )


def painted_lines(widths: Mapping[str, float]) -> tuple[PaintedLine, ...]:
    """The painted rectangles for given widths, in :data:`LINE_NAMES` order.

    Parameters
    ----------
    widths : mapping of str to float
        Width of every line, metres.
    """
    L, D, S, V = HALF_L, HALF_D, HALF_S, SERVICE_X
    w = {n: float(widths[n]) for n in LINE_NAMES}
    bn, bf = w["near_baseline"], w["far_baseline"]
    c = w["centre_service_line"] / 2.0
    mn, mf = w["near_centre_mark"] / 2.0, w["far_centre_mark"] / 2.0
    m = CENTRE_MARK_LENGTH_M
    boxes = {
        "near_baseline": (-L, -D, -L + bn, D),
        "far_baseline": (L - bf, -D, L, D),
        "left_doubles_sideline": (-L, D - w["left_doubles_sideline"], L, D),
        "right_doubles_sideline": (-L, -D, L, -D + w["right_doubles_sideline"]),
        "left_singles_sideline": (-L, S - w["left_singles_sideline"], L, S),
        "right_singles_sideline": (-L, -S, L, -S + w["right_singles_sideline"]),
        "near_service_line": (-V, -S, -V + w["near_service_line"], S),
        "far_service_line": (V - w["far_service_line"], -S, V, S),
        "centre_service_line": (-V, -c, V, c),
        "near_centre_mark": (-L + bn, -mn, -L + bn + m, mn),
        "far_centre_mark": (L - bf - m, -mf, L - bf, mf),
    }
    return tuple(PaintedLine(n, *boxes[n], w[n]) for n in LINE_NAMES)


def net_top_height(y: np.ndarray) -> np.ndarray:
    """Height of the top of the net band over ``y``: straight from 1.07 m at the posts to
    0.914 m at the centre strap (the cord runs straight on either side of the strap)."""
    a = np.minimum(np.abs(np.asarray(y, dtype=float)), POST_Y) / POST_Y
    return NET_AT_CENTRE_M + (NET_AT_POSTS_M - NET_AT_CENTRE_M) * a


# --- keypoints --------------------------------------------------------------------------------
def keypoint_table() -> dict[str, tuple[float, float, float]]:
    """The points a technician clicks, by name, court frame, metres.

    Ground points are outside corners of line intersections: where the outer edges of the
    two lines meet; ``*_baseline_centre`` / ``*_service_line_centre`` are the points of the
    baseline's / service line's outer edge on ``y = 0``. Net points: the top and the foot
    of each post's centre, and the top of the net at the centre strap.
    """
    table: dict[str, tuple[float, float, float]] = {}
    for end, sx in (("near", -1.0), ("far", 1.0)):
        for side, sy in (("left", 1.0), ("right", -1.0)):
            table[f"{end}_baseline_doubles_{side}"] = (sx * HALF_L, sy * HALF_D, 0.0)
            table[f"{end}_baseline_singles_{side}"] = (sx * HALF_L, sy * HALF_S, 0.0)
            table[f"{end}_service_line_singles_{side}"] = (sx * SERVICE_X, sy * HALF_S, 0.0)
        table[f"{end}_baseline_centre"] = (sx * HALF_L, 0.0, 0.0)
        table[f"{end}_service_line_centre"] = (sx * SERVICE_X, 0.0, 0.0)
    for side, sy in (("left", 1.0), ("right", -1.0)):
        table[f"net_post_{side}_top"] = (0.0, sy * POST_Y, NET_AT_POSTS_M)
        table[f"net_post_{side}_base"] = (0.0, sy * POST_Y, 0.0)
    table["net_centre_top"] = (0.0, 0.0, NET_AT_CENTRE_M)
    return table


def keypoint_lines(name: str) -> tuple[str, str]:
    """The two lines whose outer edges meet at a ground keypoint: ``(across, along)``, the
    first running across the court (a baseline or a service line), the second along it (a
    sideline, a centre mark or the centre service line)."""
    parts = name.split("_")
    end = parts[0]
    across = f"{end}_baseline" if parts[1] == "baseline" else f"{end}_service_line"
    if parts[-1] == "centre":
        along = f"{end}_centre_mark" if parts[1] == "baseline" else "centre_service_line"
    else:
        along = f"{parts[-1]}_{parts[-2]}_sideline"
    return across, along


def neighbouring_corners(name: str, court: CourtTruth) -> list[tuple[float, float, float]]:
    """The other corners of a ground keypoint's line intersection, one line width away.

    A technician may click the corner of the same intersection that shows best rather than
    the outside one: on the inner edge of the across line (``x`` moved towards the net by its
    width), or on the other edge of the along line (``y`` moved by its width); at a centre
    point, where the centre line meets the inner edge of the across line, on either side.

    Returns
    -------
    list of (x, y, z)
        Two or three points, court frame.
    """
    x, y, _ = keypoint_table()[name]
    across, along = keypoint_lines(name)
    w_across = court.line_widths_m[across]
    w_along = court.line_widths_m[along]
    into_x = -np.sign(x)            # from an outer edge towards the net
    corners = [(x + into_x * w_across, y, 0.0)]
    if y == 0.0:
        xi = x + into_x * w_across
        corners += [(xi, w_along / 2.0, 0.0), (xi, -w_along / 2.0, 0.0)]
    else:
        corners.append((x, y - np.sign(y) * w_along, 0.0))
    return [(float(a), float(b), float(c)) for a, b, c in corners]
