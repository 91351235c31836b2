"""The painted edges of the court model, sampled where a camera can see them, and the
intensity steps measured across them in an image.

Every long line of the ITF model (:func:`courtside.core.court.model.court_lines`; the
10 cm centre marks are too short to help) has two long edges. A line is placed by its
*reference*: the outer edge for a line bounding an area (positions in the rules are to the
outside edges), the centre for the centre service line, which is centred on ``y = 0``.
Its other edge lies ``width`` further inward. :func:`edge_samples` puts points along each
edge where no other line crosses it, the net does not hide it, and it is in the image.

:mod:`courtside.core.court.edge_measurement` then measures, along each sample's image
normal, where the paint really is. A line too thin in the image for its two edges to be
told apart (under :data:`MIN_EDGE_SEPARATION_PX`) is sampled at its centre instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry.camera import CameraModel
from .model import (
    BASELINE_WIDTH_M,
    HALF_SINGLES_M,
    LINE_WIDTH_M,
    NET_HEIGHT_POSTS_M,
    NET_POST_Y_M,
    CourtLine,
    court_lines,
)

#: The lines whose edges are fitted (every line of the model but the two centre marks).
FITTED_LINES: tuple[str, ...] = tuple(ln.name for ln in court_lines()
                                      if not ln.name.endswith("centre_mark"))
#: The kinds of court: every line painted, or no doubles sidelines.
COURTS = ("doubles", "singles")
#: Lines placed by their centre rather than by their outer edge.
CENTRED_LINES = frozenset({"centre_service_line"})
#: A line narrower than this in the image is measured at its centre, not at its edges.
MIN_EDGE_SEPARATION_PX = 3.5
#: Samples are kept about this far apart along an edge in the image, pixels.
SAMPLE_SPACING_PX = 2.5
_CROSSING_MARGIN_M = 0.04     # an edge is not sampled this close to a line crossing it


@dataclass(frozen=True)
class LineGeometry:
    """Where one painted line lies, in the terms the fit uses.

    Attributes
    ----------
    name : str
    axis : {"x", "y"}
        The ground coordinate that is constant along the line (``"x"`` for a baseline).
    reference : float
        That coordinate at the line's reference: the outer edge, or the centre of a
        centred line.
    inward : float
        +1 or -1: the direction, along ``axis``, from the reference into the paint.
    span : tuple of float
        The extent of the line along the other coordinate, metres.
    centred : bool
    """

    name: str
    axis: str
    reference: float
    inward: float
    span: tuple[float, float]
    centred: bool

    def offsets(self) -> tuple[float, float]:
        """The two edges' offsets from the reference, in units of the line width."""
        return (-0.5, 0.5) if self.centred else (0.0, 1.0)

    @property
    def centre_offset(self) -> float:
        """The centre's offset from the reference, in units of the line width."""
        return 0.0 if self.centred else 0.5


def nominal_width(name: str) -> float:
    """The ITF width a line is expected to have: 10 cm at most for a baseline, 5 cm else.

    The fit's prior centres a baseline between the two (7.5 cm), see
    :func:`courtside.core.court.line_fit.width_prior`.
    """
    return BASELINE_WIDTH_M if name.endswith("baseline") else LINE_WIDTH_M


def line_geometry(line: CourtLine) -> LineGeometry:
    """The reference, inward direction and span of a :class:`CourtLine` rectangle."""
    along_x = (line.x1 - line.x0) > (line.y1 - line.y0)
    axis = "y" if along_x else "x"
    lo, hi = (line.y0, line.y1) if along_x else (line.x0, line.x1)
    span = (line.x0, line.x1) if along_x else (line.y0, line.y1)
    if line.name in CENTRED_LINES:
        return LineGeometry(line.name, axis, 0.5 * (lo + hi), 1.0, span, True)
    # the outer edge is the one farther from the court's centre
    if abs(hi) >= abs(lo):
        return LineGeometry(line.name, axis, hi, -1.0, span, False)
    return LineGeometry(line.name, axis, lo, 1.0, span, False)


def fitted_geometry(court: str = "doubles") -> tuple[LineGeometry, ...]:
    """:class:`LineGeometry` of the lines fitted, in :data:`FITTED_LINES` order.

    Parameters
    ----------
    court : {"doubles", "singles"}
        A ``"singles"`` court has no doubles sidelines painted, and its baselines end at
        the singles sidelines.
    """
    if court not in COURTS:
        raise ValueError(f"court must be one of {COURTS}, got {court!r}")
    out = []
    for ln in court_lines():
        if ln.name not in FITTED_LINES:
            continue
        g = line_geometry(ln)
        if court == "singles":
            if "doubles" in g.name:
                continue
            if g.name.endswith("baseline"):
                g = LineGeometry(g.name, g.axis, g.reference, g.inward,
                                 (-HALF_SINGLES_M, HALF_SINGLES_M), g.centred)
        out.append(g)
    return tuple(out)


@dataclass(frozen=True)
class EdgeSamples:
    """Points along the visible edges (or, for thin lines, centres) of the court lines.

    Attributes
    ----------
    line : ndarray of int, shape (M,)
        Index into the geometry the samples were taken on (:func:`fitted_geometry`).
    along : ndarray, shape (M,)
        The ground coordinate along the line, metres.
    offset : ndarray, shape (M,)
        Where across the line the sample is, in units of the line's width from its
        reference (see :meth:`LineGeometry.offsets`).
    kind : ndarray of int, shape (M,)
        0 for an edge (a step from court to paint), 1 for a line centre.
    edge : ndarray of int, shape (M,)
        A running number of the edge the sample is on (samples of one edge are consecutive,
        in order along it).
    """

    line: np.ndarray
    along: np.ndarray
    offset: np.ndarray
    kind: np.ndarray
    edge: np.ndarray

    def __len__(self) -> int:
        return int(self.line.size)

    def subset(self, keep: np.ndarray) -> EdgeSamples:
        return EdgeSamples(self.line[keep], self.along[keep], self.offset[keep],
                           self.kind[keep], self.edge[keep])


def ground_points(samples: EdgeSamples, geometry: tuple[LineGeometry, ...],
                  widths: np.ndarray, *, across_shift: float = 0.0) -> np.ndarray:
    """The samples' points on the ground for the given line widths.

    Parameters
    ----------
    samples : EdgeSamples
    geometry : tuple of LineGeometry
    widths : ndarray, shape (L,)
        One width per line of ``geometry``, metres.
    across_shift : float
        Moves every point this far (metres) towards the inside of its line: used to find
        the image normal.

    Returns
    -------
    ndarray, shape (M, 3)
    """
    axis_x = np.array([g.axis == "x" for g in geometry])[samples.line]
    ref = np.array([g.reference for g in geometry])[samples.line]
    inward = np.array([g.inward for g in geometry])[samples.line]
    across = ref + inward * (samples.offset * widths[samples.line] + across_shift)
    X = np.zeros((len(samples), 3))
    X[:, 0] = np.where(axis_x, across, samples.along)
    X[:, 1] = np.where(axis_x, samples.along, across)
    return X


def _free_intervals(g: LineGeometry, across: float, others: tuple[LineGeometry, ...],
                    widths: dict[str, float]) -> list[tuple[float, float]]:
    """The parts of an edge at ``across`` that no other line covers."""
    free = [g.span]
    for o in others:
        if o.axis == g.axis or o.name == g.name:
            continue
        a_o, b_o = (o.reference + o.inward * f * widths[o.name] for f in o.offsets())
        lo_o, hi_o = min(a_o, b_o), max(a_o, b_o)
        if not (o.span[0] - _CROSSING_MARGIN_M <= across <= o.span[1] + _CROSSING_MARGIN_M):
            continue
        cut = (lo_o - _CROSSING_MARGIN_M, hi_o + _CROSSING_MARGIN_M)
        nxt = []
        for a, b in free:
            if cut[1] <= a or cut[0] >= b:
                nxt.append((a, b))
                continue
            if cut[0] > a:
                nxt.append((a, cut[0]))
            if cut[1] < b:
                nxt.append((cut[1], b))
        free = nxt
    return [(a, b) for a, b in free if b - a > 0.05]


def _hidden_by_net(X: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Ground points whose line of sight from ``centre`` passes through the net."""
    d = X - centre
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = -centre[0] / d[:, 0]
    cross = centre[None, :] + lam[:, None] * d
    return (lam > 0) & (lam < 1) & (np.abs(cross[:, 1]) <= NET_POST_Y_M + 0.05) & \
        (cross[:, 2] <= NET_HEIGHT_POSTS_M + 0.05)


def edge_samples(camera: CameraModel, R_cam_court: np.ndarray, t_cam_court: np.ndarray,
                 widths: np.ndarray, *, geometry: tuple[LineGeometry, ...] | None = None,
                 margin_px: float = 8.0, spacing_px: float = SAMPLE_SPACING_PX
                 ) -> EdgeSamples:
    """Sample the visible edges of the court lines for a camera pose.

    Parameters
    ----------
    camera : CameraModel
    R_cam_court : ndarray, shape (3, 3)
    t_cam_court : ndarray, shape (3,)
    widths : ndarray, shape (L,)
        The current width of each line of ``geometry``, metres.
    geometry : tuple of LineGeometry, optional
        The lines (default :func:`fitted_geometry` of a doubles court).
    margin_px : float
        Samples closer than this to the image border are dropped.
    spacing_px : float
        The spacing of the samples along each edge in the image.

    Returns
    -------
    EdgeSamples
        Edges of lines at least :data:`MIN_EDGE_SEPARATION_PX` wide in the image, and the
        centres of thinner ones; none hidden by the net, behind the camera or out of view.
    """
    geometry = fitted_geometry() if geometry is None else geometry
    wmap = {g.name: float(w) for g, w in zip(geometry, widths, strict=True)}
    centre = -R_cam_court.T @ t_cam_court
    w_img, h_img = camera.image_size
    # beyond the field of the image's corners a lens with k1 < 0 folds back, and points far
    # off the axis would land inside the image again: they are not seen, so not sampled
    corners = np.array([[0.0, 0.0], [w_img - 1.0, 0.0], [0.0, h_img - 1.0],
                        [w_img - 1.0, h_img - 1.0]])
    max_r2 = 1.1 * float(np.max(np.sum(camera.undistort_normalized(corners) ** 2, axis=1)))
    parts: list[tuple[np.ndarray, ...]] = []
    edge_id = 0
    for k, g in enumerate(geometry):
        for a, b in _free_intervals(g, g.reference, geometry, wmap) or []:
            n = max(int(np.ceil((b - a) / 0.01)), 2)     # 1 cm first, thinned in the image
            along = np.linspace(a, b, n)
            cand = EdgeSamples(np.full(n, k), along, np.zeros(n), np.zeros(n, int),
                               np.zeros(n, int))
            ref = ground_points(cand, geometry, widths)
            Xc = ref @ R_cam_court.T + t_cam_court
            front = Xc[:, 2] > 0.1
            with np.errstate(divide="ignore", invalid="ignore"):
                front &= np.sum((Xc[:, :2] / Xc[:, 2:3]) ** 2, axis=1) <= max_r2
            if not np.any(front):
                continue
            uv0 = camera.project(ref, R_cam_court, t_cam_court)
            inner = ground_points(EdgeSamples(cand.line, along, np.ones(n), cand.kind,
                                              cand.edge), geometry, widths)
            uv1 = camera.project(inner, R_cam_court, t_cam_court)
            sep = np.linalg.norm(uv1 - uv0, axis=1)
            inside = front & np.all((uv0 >= margin_px) & (uv0 <= np.array(
                [w_img - 1 - margin_px, h_img - 1 - margin_px])), axis=1)
            inside &= ~_hidden_by_net(ref, centre)
            for thin in (False, True):
                sel = inside & ((sep < MIN_EDGE_SEPARATION_PX) == thin)
                offsets = (g.centre_offset,) if thin else g.offsets()
                for off in offsets:
                    idx = np.flatnonzero(sel)
                    if idx.size < 2:
                        continue
                    # thin each run of samples to about spacing_px in the image
                    step = np.linalg.norm(np.diff(uv0[idx], axis=0), axis=1)
                    arc = np.concatenate([[0.0], np.cumsum(step)])
                    breaks = np.concatenate([[True], np.diff(idx) > 1])
                    keep = np.concatenate([[True], np.diff(np.floor(arc / spacing_px)) > 0])
                    keep |= breaks
                    idx = idx[keep]
                    m = idx.size
                    parts.append((np.full(m, k), along[idx], np.full(m, off),
                                  np.full(m, int(thin)), np.full(m, edge_id)))
                    edge_id += 1
    if not parts:
        return EdgeSamples(*(np.zeros(0, int) if i in (0, 3, 4) else np.zeros(0)
                             for i in range(5)))
    cols = [np.concatenate([p[i] for p in parts]) for i in range(5)]
    return EdgeSamples(cols[0].astype(int), cols[1], cols[2], cols[3].astype(int),
                       cols[4].astype(int))
