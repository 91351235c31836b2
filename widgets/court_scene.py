"""What the court view draws, checked once: :class:`CourtScene`, with the geometry both of
its drawings (3D and the 2D projections) use.

Everything is in the court frame (origin on the ground at the centre of the net, x along
the court towards the far baseline, y across, z up, metres) and comes from the caller:
the widget computes no position, speed or call.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Run-off around the court drawn as the surround (m): behind the baselines, beside the
#: sidelines (the ITF's recommended minimum).
RUNOFF_M = (6.40, 3.66)
#: The doubles court (m), framed when no lines are given.
DEFAULT_HALF_COURT_M = (11.885, 5.485)
#: How deep a camera's frustum is drawn (m).
FRUSTUM_DEPTH_M = 1.4


@dataclass(frozen=True)
class CourtScene:
    """A rally over the court, as the court view draws it.

    Attributes
    ----------
    lines : tuple of ndarray, each shape (K, 3)
        The painted lines' outlines on the ground.
    net : ndarray, shape (M, 3)
        A polyline along the net's top and down its posts (M = 0: no net).
    path : ndarray, shape (N, 3)
        Ball positions frame by frame; a row of NaN breaks the line.
    speeds : ndarray, shape (N,), or None
        The ball's speed at each position (m/s).
    bounces : ndarray, shape (B, 3)
    bounce_in : ndarray of bool, shape (B,)
    cameras : tuple of (ndarray (3,), ndarray (3, 3))
        ``(centre_world, R_cam_world)`` of each camera.
    """

    lines: tuple[np.ndarray, ...]
    net: np.ndarray
    path: np.ndarray
    speeds: np.ndarray | None
    bounces: np.ndarray
    bounce_in: np.ndarray
    cameras: tuple[tuple[np.ndarray, np.ndarray], ...]

    def court_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Corners (lo, hi), shape (2,) each, of the court on the ground: the lines' extent
        (the doubles court when there are no lines)."""
        pts = [a[:, :2] for a in self.lines if len(a)]
        if pts:
            allp = np.vstack(pts)
            allp = allp[np.all(np.isfinite(allp), axis=1)]
            if len(allp):
                return allp.min(axis=0), allp.max(axis=0)
        h = np.array(DEFAULT_HALF_COURT_M)
        return -h, h

    def surround_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Corners (lo, hi) of the court with its run-off (:data:`RUNOFF_M`)."""
        lo, hi = self.court_box()
        return lo - np.array(RUNOFF_M), hi + np.array(RUNOFF_M)

    def line_azimuth(self, t: np.ndarray) -> float:
        """Azimuth (deg) looking along the line nearest ``t`` (shape (2,) or (3,)), from
        its outer side."""
        best, along_y = np.inf, True
        for a in self.lines:
            if len(a) < 2:
                continue
            lo, hi = a[:, :2].min(axis=0), a[:, :2].max(axis=0)
            d = float(np.linalg.norm(np.maximum(0.0, np.maximum(lo - t[:2], t[:2] - hi))))
            if d < best:
                best, along_y = d, (hi[1] - lo[1]) >= (hi[0] - lo[0])
        if along_y:       # a baseline or service line: stand beside the court, look across
            return 90.0 if t[1] >= 0 else -90.0
        return 180.0 if t[0] <= 0 else 0.0

    def path_segments(self) -> tuple[np.ndarray, np.ndarray]:
        """Start indices of the drawable path segments and each one's speed.

        A segment joins frames ``i`` and ``i + 1`` when both positions are finite (a NaN
        position breaks the line); its speed is the mean of its ends, NaN when either is
        (all NaN without speeds).

        Returns
        -------
        start : ndarray of int, shape (S,)
        speed : ndarray, shape (S,)
            m/s.
        """
        path = self.path
        if len(path) < 2:
            return np.zeros(0, dtype=int), np.zeros(0)
        ok = np.all(np.isfinite(path), axis=1)
        start = np.flatnonzero(ok[:-1] & ok[1:])
        if self.speeds is None:
            return start, np.full(len(start), np.nan)
        return start, 0.5 * (self.speeds[start] + self.speeds[start + 1])

    def has_speeds(self) -> bool:
        """Whether any position has a finite speed."""
        return self.speeds is not None and bool(np.any(np.isfinite(self.speeds)))


def _as_xyz(a: np.ndarray | None, name: str) -> np.ndarray:
    if a is None:
        return np.zeros((0, 3))
    p = np.asarray(a, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3), got {p.shape}")
    return p


def court_scene(*, lines: list[np.ndarray], net: np.ndarray | None = None,
                path: np.ndarray | None = None, speeds: np.ndarray | None = None,
                bounces: np.ndarray | None = None, bounce_in: np.ndarray | None = None,
                cameras: list[tuple[np.ndarray, np.ndarray]] | None = None) -> CourtScene:
    """Check what the caller gives and make a :class:`CourtScene` of it.

    The parameters are those of :meth:`~.court_3d_view.Court3DView.set_scene`; lines
    given as (K, 2) ground points get ``z = 0``.

    Returns
    -------
    CourtScene

    Raises
    ------
    ValueError
        When an array has the wrong shape, or the speeds or calls do not match the path or
        the bounces.
    """
    lines_ = []
    for k, line in enumerate(lines):
        a = np.asarray(line, dtype=float)
        if a.ndim != 2 or a.shape[1] not in (2, 3):
            raise ValueError(f"line {k} has shape {a.shape}, expected (K, 3)")
        if a.shape[1] == 2:
            a = np.column_stack([a, np.zeros(len(a))])
        lines_.append(a)
    path_ = _as_xyz(path, "path")
    speeds_ = None
    if speeds is not None:
        speeds_ = np.asarray(speeds, dtype=float).reshape(-1)
        if len(speeds_) != len(path_):
            raise ValueError(f"{len(speeds_)} speeds for {len(path_)} path points: "
                             "give one speed per position")
    bounces_ = _as_xyz(bounces, "bounces")
    if bounce_in is None:
        bin_ = np.ones(len(bounces_), dtype=bool)
    else:
        bin_ = np.asarray(bounce_in, dtype=bool).reshape(-1)
        if len(bin_) != len(bounces_):
            raise ValueError(f"{len(bin_)} calls for {len(bounces_)} bounces")
    cams = []
    for k, (c, R) in enumerate(cameras or []):
        c_, R_ = np.asarray(c, dtype=float).reshape(-1), np.asarray(R, dtype=float)
        if c_.shape != (3,) or R_.shape != (3, 3):
            raise ValueError(f"camera {k}: centre {c_.shape} and R {R_.shape}, "
                             "expected (3,) and (3, 3)")
        cams.append((c_, R_))
    return CourtScene(tuple(lines_), _as_xyz(net, "net"), path_, speeds_, bounces_, bin_,
                      tuple(cams))


__all__ = ["DEFAULT_HALF_COURT_M", "FRUSTUM_DEPTH_M", "RUNOFF_M", "CourtScene", "court_scene"]
