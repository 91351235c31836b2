"""``courtside.track/1``: the 3D ball path and the called bounces (docs/design.md).

:func:`save_track` writes a :class:`courtside.core.tracking.pipeline.Track`; :func:`load_track`
reads it back. Besides the contract's fields (``sync``, each bounce's ``cov_m2``), the writer
adds ``frames``, ``gaps``, ``warnings`` and, per bounce, ``contact_radius_m``,
``speed_in_kmh``, ``speed_out_kmh``, ``margin_sigma_m`` (the margin's own sigma) and, from
the pixel fit, ``xy_end`` (the centre at lift-off) and ``contact_time_s``; the reader
tolerates their absence (files written by other tools).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from ..errors import FormatError
from ..files.fields import Fields
from ..files.json_writing import write_json
from ..files.reading import read_json

KIND = "track"
_HINT = "write the track again with `courtside track`"


def _finite_or_none(value: float) -> float | None:
    """A number for the file: ``null`` when unknown (NaN)."""
    return float(value) if value is not None and math.isfinite(value) else None


def track_to_dict(track) -> dict:
    """The document of a :class:`courtside.core.tracking.pipeline.Track`.

    Unknown speeds (NaN, e.g. of a track read from a file without them) are written as
    ``null``.
    """
    return {
        "format": "courtside.track/1",
        "fps": track.fps,
        "frames": track.frames,
        "points": [{"frame": p.frame, "t": round(p.t, 6),
                    "xyz": [float(v) for v in p.xyz],
                    "reproj_px": [float(v) for v in p.reproj_px]} for p in track.points],
        "bounces": [_bounce(b) for b in track.bounces],
        "gaps": [{"first_frame": g.first_frame, "last_frame": g.last_frame,
                  "reason": g.reason} for g in track.gaps],
        "warnings": list(track.warnings),
        **({"sync": _sync(track.sync)} if track.sync is not None else {}),
    }


def _bounce(b) -> dict:
    out = {"t": b.t, "xy": [float(v) for v in b.xy],
           "sigma_m": [float(v) for v in b.sigma_m],
           "cov_m2": [[float(v) for v in row] for row in np.asarray(b.cov_xy)],
           "call": b.call.call, "line": b.call.line, "margin_m": b.call.margin_m,
           "margin_sigma_m": b.call.sigma_m,
           "confidence": b.call.confidence, "contact_radius_m": b.call.contact_radius_m,
           "speed_in_kmh": _finite_or_none(b.speed_in_kmh),
           "speed_out_kmh": _finite_or_none(b.speed_out_kmh)}
    if b.xy_end is not None:
        out["xy_end"] = [float(v) for v in b.xy_end]
    if math.isfinite(b.contact_time_s):
        out["contact_time_s"] = float(b.contact_time_s)
    return out


def _sync(sy) -> dict:
    out = {"offset_frames": float(sy.offset_frames),
           "offset_3sigma_frames": _finite_or_none(sy.offset_3sigma_frames),
           "method": sy.method}
    if sy.drift_per_1000_frames:
        out["drift_per_1000_frames"] = float(sy.drift_per_1000_frames)
    return out


def save_track(path: str | os.PathLike, track) -> Path:
    """Write a track atomically."""
    return write_json(path, track_to_dict(track))


def _margin_sigma(line: str, cov_xy: np.ndarray) -> float:
    from ..tracking.line_call import line_normal

    n = line_normal(line)
    return float(np.sqrt(max(n @ cov_xy @ n, 1e-12)))


def track_from_dict(doc: dict, source: str | os.PathLike = "<track>"):
    """Check a ``courtside.track/1`` document and build the track it describes.

    Parameters
    ----------
    doc : dict
        The parsed document (its ``"format"`` already checked by :func:`read_json`).
    source : str or path-like
        The file, named in error messages.

    Returns
    -------
    core.tracking.pipeline.Track

    Raises
    ------
    FormatError
        A required field is missing, of the wrong type or shape, or non-finite; the
        message names it.

    Notes
    -----
    The file holds less than the track in memory; what it lacks is derived:

    - ``BounceCall.cov_xy`` is ``cov_m2``, or ``diag(sigma_m ** 2)`` in a file without it;
    - ``LineCall.sigma_m`` (the margin's uncertainty) is ``margin_sigma_m``, or in a file
      without it the covariance projected on the deciding line's normal, as
      :func:`courtside.core.tracking.line_call.call_bounce` computes it;
    - a missing ``contact_radius_m`` is 0 (a point footprint), missing or ``null`` speeds
      are NaN, a missing ``frames`` is one past the last frame named by a point or gap,
      missing ``gaps`` and ``warnings`` are empty.
    """
    from ..tracking.line_call import LineCall
    from ..tracking.pipeline import BounceCall, Gap, SyncEstimate, Track, TrackPoint

    f = Fields(doc, source, hint=_HINT)
    fps = f.number("fps", positive=True)
    points = []
    for p in f.items("points"):
        points.append(TrackPoint(p.integer("frame", minimum=0), p.number("t"),
                                 p.array("xyz", (3,)), p.array("reproj_px", (2,))))
    bounces = []
    for b in f.items("bounces"):
        call = b.string("call")
        if call not in ("IN", "OUT"):
            b.fail("call", f'must be "IN" or "OUT", got {call!r}')
        line = b.string("line")
        sigma = b.array("sigma_m", (2,))
        if np.any(sigma < 0):
            b.fail("sigma_m", f"must not be negative, got {sigma.tolist()}")
        confidence = b.number("confidence", minimum=0.0)
        if confidence > 1.0:
            b.fail("confidence", f"is a probability, at most 1, got {confidence:g}")
        cov = np.diag(sigma ** 2)
        if b.has("cov_m2"):
            cov = b.array("cov_m2", (2, 2))
            if not np.allclose(cov, cov.T, rtol=1e-6, atol=1e-15) or \
                    np.any(np.linalg.eigvalsh(0.5 * (cov + cov.T)) < -1e-15):
                b.fail("cov_m2", "must be a symmetric positive semi-definite 2x2 matrix")
        margin_sigma = b.number("margin_sigma_m", positive=True, optional=True,
                                default=_margin_sigma(line, cov))
        lc = LineCall(call, line, b.number("margin_m"), margin_sigma, confidence,
                      b.number("contact_radius_m", minimum=0.0, optional=True, default=0.0))
        bounces.append(BounceCall(
            b.number("t"), b.array("xy", (2,)), sigma, lc, cov,
            b.number("speed_in_kmh", minimum=0.0, optional=True, default=math.nan),
            b.number("speed_out_kmh", minimum=0.0, optional=True, default=math.nan),
            b.array("xy_end", (2,)) if b.has("xy_end") else None,
            b.number("contact_time_s", minimum=0.0, optional=True, default=math.nan)))
    gaps = []
    if f.has("gaps"):
        for g in f.items("gaps"):
            first = g.integer("first_frame", minimum=0)
            last = g.integer("last_frame", minimum=0)
            if last < first:
                g.fail("last_frame", f"is before first_frame ({last} < {first})")
            gaps.append(Gap(first, last, g.string("reason", optional=True) or "unknown"))
    named = [p.frame for p in points] + [g.last_frame for g in gaps]
    frames = f.integer("frames", minimum=0, optional=True,
                       default=(max(named) + 1) if named else 0)
    sync = None
    if f.has("sync"):
        sy = f.sub("sync")
        method = sy.string("method")
        if method not in ("estimated", "given"):
            sy.fail("method", f'must be "estimated" or "given", got {method!r}')
        sync = SyncEstimate(sy.number("offset_frames"),
                            sy.number("offset_3sigma_frames", minimum=0.0, optional=True,
                                      default=math.nan), method,
                            sy.number("drift_per_1000_frames", optional=True, default=0.0))
    return Track(float(fps), tuple(points), tuple(bounces), tuple(gaps), int(frames),
                 f.strings("warnings"), sync)


def load_track(path: str | os.PathLike):
    """Read a ``courtside.track/1`` file (the inverse of :func:`save_track`).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    core.tracking.pipeline.Track
        See :func:`track_from_dict` for the fields derived when the file lacks them.

    Raises
    ------
    InputFileError
        The file is missing or unreadable.
    FormatError
        It is not a ``courtside.track/1`` file, or a field is missing, malformed or
        non-finite; the message names the field.
    """
    p = Path(path)
    doc = read_json(p, KIND)
    try:
        return track_from_dict(doc, p)
    except FormatError:
        raise
    except (TypeError, ValueError) as exc:   # a value the checks above did not foresee
        raise FormatError(f"{p}: not a valid courtside.track/1 file ({exc}); {_HINT}") from exc
