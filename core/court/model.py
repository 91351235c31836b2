"""ITF tennis court geometry in the court frame, and the line-call margin.

The court frame (docs/design.md): origin on the ground at the centre of the net, ``x`` along the
court towards the far baseline, ``y`` across, ``z`` up, metres. The frame is right-handed,
so ``y`` points to the *left* of a person standing behind the near baseline and looking
down the court. Hence:

- **near** is the ``x < 0`` half, **far** the ``x > 0`` half;
- **left** is the ``y > 0`` side, **right** the ``y < 0`` side (as seen from the near end,
  for both halves of the court).

Dimensions follow the ITF Rules of Tennis (Rule 1 and Appendix): 23.77 m x 10.97 m doubles,
8.23 m singles, service lines 6.40 m from the net, all *to the outside edges of the lines*;
a line lies inside the area it bounds. Lines are 5 cm wide, the baselines up to 10 cm
(``baseline_width_m``), the centre marks 10 cm long, and the centre service line is
centred on ``y = 0``. The net posts stand 0.914 m outside the doubles sidelines; the net
is 1.07 m high at the posts and 0.914 m at the centre.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LENGTH_M = 23.77
DOUBLES_WIDTH_M = 10.97
SINGLES_WIDTH_M = 8.23
SERVICE_LINE_FROM_NET_M = 6.40
LINE_WIDTH_M = 0.05
BASELINE_WIDTH_M = 0.10
CENTRE_MARK_LENGTH_M = 0.10
NET_POST_OUTSIDE_M = 0.914
NET_HEIGHT_POSTS_M = 1.07
NET_HEIGHT_CENTRE_M = 0.914

HALF_LENGTH_M = LENGTH_M / 2.0            # 11.885: outer edge of each baseline
HALF_DOUBLES_M = DOUBLES_WIDTH_M / 2.0    # 5.485: outer edge of each doubles sideline
HALF_SINGLES_M = SINGLES_WIDTH_M / 2.0    # 4.115: outer edge of each singles sideline
NET_POST_Y_M = HALF_DOUBLES_M + NET_POST_OUTSIDE_M

SERVE_BOXES = ("near_left", "near_right", "far_left", "far_right")
LINE_SETS = ("singles", "doubles")


@dataclass(frozen=True)
class CourtLine:
    """One painted line: an axis-aligned rectangle on the ground.

    Attributes
    ----------
    name : str
        ``"near_baseline"``, ``"left_singles_sideline"``, ``"centre_service_line"`` ...
    x0, y0, x1, y1 : float
        Opposite corners in the court frame, metres, with ``x0 < x1`` and ``y0 < y1``.
    width : float
        The painted width of the line, metres.
    """

    name: str
    x0: float
    y0: float
    x1: float
    y1: float
    width: float

    def polygon(self) -> np.ndarray:
        """The four ground corners, counter-clockwise seen from above, shape (4, 2)."""
        return np.array([[self.x0, self.y0], [self.x1, self.y0],
                         [self.x1, self.y1], [self.x0, self.y1]])


def court_lines(baseline_width_m: float = BASELINE_WIDTH_M) -> tuple[CourtLine, ...]:
    """Every line of an ITF court, as rectangles on the ground.

    Parameters
    ----------
    baseline_width_m : float
        Width of the baselines, 0.05 to 0.10 m under the rules (default 0.10).

    Returns
    -------
    tuple of CourtLine
        Baselines, doubles and singles sidelines, service lines, the centre service line
        and the two centre marks (drawn inside the court, touching the baselines).
    """
    if not 0.0 < baseline_width_m <= 0.5:
        raise ValueError(f"baseline_width_m must be in (0, 0.5] m, got {baseline_width_m}")
    L, D, S, V, w = HALF_LENGTH_M, HALF_DOUBLES_M, HALF_SINGLES_M, SERVICE_LINE_FROM_NET_M, \
        LINE_WIDTH_M
    b = float(baseline_width_m)
    hw = w / 2.0
    m = CENTRE_MARK_LENGTH_M
    return (
        CourtLine("near_baseline", -L, -D, -L + b, D, b),
        CourtLine("far_baseline", L - b, -D, L, D, b),
        CourtLine("left_doubles_sideline", -L, D - w, L, D, w),
        CourtLine("right_doubles_sideline", -L, -D, L, -D + w, w),
        CourtLine("left_singles_sideline", -L, S - w, L, S, w),
        CourtLine("right_singles_sideline", -L, -S, L, -S + w, w),
        CourtLine("near_service_line", -V, -S, -V + w, S, w),
        CourtLine("far_service_line", V - w, -S, V, S, w),
        CourtLine("centre_service_line", -V, -hw, V, hw, w),
        CourtLine("near_centre_mark", -L + b, -hw, -L + b + m, hw, w),
        CourtLine("far_centre_mark", L - b - m, -hw, L - b, hw, w),
    )


def court_image_polylines(baseline_width_m: float = BASELINE_WIDTH_M) -> np.ndarray:
    """The line rectangles as 3D ground points for drawing or rendering.

    Returns
    -------
    ndarray, shape (K, 4, 3)
        The corners of each :func:`court_lines` rectangle (in its order), ``z = 0``.
    """
    lines = court_lines(baseline_width_m)
    out = np.zeros((len(lines), 4, 3))
    for k, line in enumerate(lines):
        out[k, :, :2] = line.polygon()
    return out


def _keypoints() -> dict[str, tuple[float, float, float]]:
    L, D, S, V = HALF_LENGTH_M, HALF_DOUBLES_M, HALF_SINGLES_M, SERVICE_LINE_FROM_NET_M
    kp: dict[str, tuple[float, float, float]] = {}
    for end, sx in (("near", -1.0), ("far", 1.0)):
        for side, sy in (("left", 1.0), ("right", -1.0)):
            kp[f"{end}_baseline_doubles_{side}"] = (sx * L, sy * D, 0.0)
            kp[f"{end}_baseline_singles_{side}"] = (sx * L, sy * S, 0.0)
            kp[f"{end}_service_line_singles_{side}"] = (sx * V, sy * S, 0.0)
        kp[f"{end}_baseline_centre"] = (sx * L, 0.0, 0.0)
        kp[f"{end}_service_line_centre"] = (sx * V, 0.0, 0.0)
    for side, sy in (("left", 1.0), ("right", -1.0)):
        kp[f"net_post_{side}_top"] = (0.0, sy * NET_POST_Y_M, NET_HEIGHT_POSTS_M)
        kp[f"net_post_{side}_base"] = (0.0, sy * NET_POST_Y_M, 0.0)
    kp["net_centre_top"] = (0.0, 0.0, NET_HEIGHT_CENTRE_M)
    return kp


#: Points a technician can click, by name, in the court frame (metres).
#:
#: Ground points (``z = 0``) are the *outside* corner of a line intersection: where the
#: outer edges of the two lines meet (``near_baseline_singles_left`` is where the outer
#: edge of the near baseline meets the outer edge of the left singles sideline).
#: ``*_baseline_centre`` and ``*_service_line_centre`` are the points of the baseline's /
#: service line's outer edge on the court's centre line ``y = 0`` (where the centre mark /
#: centre service line meets it). Net points: the top and foot of the post centres, and the
#: top of the net band at the centre strap.
KEYPOINTS: dict[str, tuple[float, float, float]] = _keypoints()


def list_keypoints() -> list[tuple[str, np.ndarray]]:
    """Every keypoint name with its court coordinates, shape (3,), in a stable order."""
    return [(name, np.array(xyz, dtype=float)) for name, xyz in KEYPOINTS.items()]


def _boundary(line_set: str, serve_box: str | None) -> list[tuple[str, float, str, float]]:
    """The four outer edges of the area a ball must land in.

    Each edge is ``(axis, value, line_name, sign)``: the inside is where
    ``sign * (coord - value) >= 0``.
    """
    L, S = HALF_LENGTH_M, HALF_SINGLES_M
    hw = LINE_WIDTH_M / 2.0
    if serve_box is not None:
        if serve_box not in SERVE_BOXES:
            raise ValueError(f"serve_box must be one of {SERVE_BOXES} or None, "
                             f"got {serve_box!r}")
        end, side = serve_box.split("_")
        sx = -1.0 if end == "near" else 1.0
        sy = 1.0 if side == "left" else -1.0
        return [
            ("x", sx * SERVICE_LINE_FROM_NET_M, f"{end}_service_line", -sx),
            ("x", 0.0, "net", sx),
            ("y", sy * S, f"{side}_singles_sideline", -sy),
            ("y", -sy * hw, "centre_service_line", sy),
        ]
    if line_set not in LINE_SETS:
        raise ValueError(f"line_set must be one of {LINE_SETS}, got {line_set!r}")
    W = S if line_set == "singles" else HALF_DOUBLES_M
    return [
        ("x", -L, "near_baseline", 1.0),
        ("x", L, "far_baseline", -1.0),
        ("y", W, f"left_{line_set}_sideline", -1.0),
        ("y", -W, f"right_{line_set}_sideline", 1.0),
    ]


def signed_margins(
    xy: np.ndarray, line_set: str = "singles", *, serve_box: str | None = None,
    footprint_radius_m: float | np.ndarray = 0.0,
) -> tuple[np.ndarray, list[str]]:
    """Vectorized :func:`signed_margin` for N contact points.

    Parameters
    ----------
    xy : ndarray, shape (N, 2)
        Footprint centres on the ground, court frame.
    line_set : {"singles", "doubles"}
    serve_box : {"near_left", "near_right", "far_left", "far_right"}, optional
    footprint_radius_m : float or ndarray, shape (N,)

    Returns
    -------
    margins : ndarray, shape (N,)
        Metres, positive inside; IN when ``>= 0``.
    lines : list of str
        The deciding line of each point.
    """
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    r = np.broadcast_to(np.asarray(footprint_radius_m, dtype=float), (len(p),))
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(r))):
        raise ValueError("contact points and footprint radii must be finite")
    if np.any(r < 0):
        raise ValueError("footprint_radius_m must be non-negative")
    edges = _boundary(line_set, serve_box)
    d = np.column_stack([sign * (p[:, 0 if axis == "x" else 1] - value)
                         for axis, value, _, sign in edges])     # (N, 4), >= 0 inside
    inside = np.all(d >= 0.0, axis=1)
    outside_dist = np.sqrt(np.sum(np.minimum(d, 0.0) ** 2, axis=1))
    margins = np.where(inside, d.min(axis=1), -outside_dist) + r
    names = [e[2] for e in edges]
    lines = [names[k] for k in np.argmin(d, axis=1)]
    return margins, lines


def signed_margin(
    xy: np.ndarray, line_set: str = "singles", *, serve_box: str | None = None,
    footprint_radius_m: float = 0.0,
) -> tuple[float, str]:
    """Signed distance from a ball's footprint to the outer edge of the nearest boundary.

    The footprint is a disc of radius ``footprint_radius_m`` centred at ``xy``. The ball is
    IN when the disc touches any part of a boundary line, i.e. when the margin is ``>= 0``:

        margin = (distance of ``xy`` inside the outer boundary edge) + footprint_radius_m

    where the distance is negative outside (the Euclidean distance to the boundary
    rectangle, so beyond a corner it is measured to the corner).

    Parameters
    ----------
    xy : ndarray, shape (2,)
        Footprint centre on the ground, court frame, metres.
    line_set : {"singles", "doubles"}
        Which sidelines bound the court (ignored when ``serve_box`` is given).
    serve_box : {"near_left", "near_right", "far_left", "far_right"}, optional
        For a serve: the box bounded by the service line, the centre service line (the
        whole of its width belongs to both boxes), the singles sideline and the net.
    footprint_radius_m : float
        Radius of the contact footprint, metres (0 for a point).

    Returns
    -------
    margin_m : float
        Metres, positive inside.
    line : str
        The deciding line: inside, the nearest one; outside, the one the ball is furthest
        beyond (``"net"`` for a serve landing on the server's side).
    """
    p = np.asarray(xy, dtype=float).reshape(-1)
    if p.shape != (2,):
        raise ValueError(f"xy must have shape (2,), got {np.shape(xy)}")
    m, lines = signed_margins(p[None, :], line_set, serve_box=serve_box,
                              footprint_radius_m=footprint_radius_m)
    return float(m[0]), lines[0]
