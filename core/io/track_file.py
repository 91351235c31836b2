"""``courtside.track/1``: the 3D ball path and the called bounces (DESIGN.md)."""

from __future__ import annotations

import os
from pathlib import Path

from .json_files import write_json


def track_to_dict(track) -> dict:
    """The document of a :class:`core.tracking.pipeline.Track`."""
    return {
        "format": "courtside.track/1",
        "fps": track.fps,
        "frames": track.frames,
        "points": [{"frame": p.frame, "t": round(p.t, 6),
                    "xyz": [float(v) for v in p.xyz],
                    "reproj_px": [float(v) for v in p.reproj_px]} for p in track.points],
        "bounces": [{"t": b.t, "xy": [float(v) for v in b.xy],
                     "sigma_m": [float(v) for v in b.sigma_m], "call": b.call.call,
                     "line": b.call.line, "margin_m": b.call.margin_m,
                     "confidence": b.call.confidence,
                     "contact_radius_m": b.call.contact_radius_m,
                     "speed_in_kmh": b.speed_in_kmh, "speed_out_kmh": b.speed_out_kmh}
                    for b in track.bounces],
        "gaps": [{"first_frame": g.first_frame, "last_frame": g.last_frame,
                  "reason": g.reason} for g in track.gaps],
        "warnings": list(track.warnings),
    }


def save_track(path: str | os.PathLike, track) -> Path:
    """Write a track atomically."""
    return write_json(path, track_to_dict(track))
