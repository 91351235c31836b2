"""Rallies from the truth simulator (:mod:`courtside.core.synth.ball_truth`), for the tracking
benchmarks: the ball flies and bounces by physics the tracker does not fit (no inverse crime),
in a wind, and is filmed by cameras with their own offsets and exposures, written as image
folders or MJPG videos the way cameras deliver them."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from courtside.core.synth.ball_truth import TrueShot, simulate_true_shot, true_footprint_margin

from .rallies import aimed_shot

TAIL_S = 0.2
"""How long a rally goes on after the bounce's lift-off, s."""


@dataclass(frozen=True)
class TruthRally:
    shot: TrueShot
    serve_box: str | None
    line: str
    topspin: bool
    speed: float
    wind_mps: np.ndarray
    aim_miss_m: float


def truth_rally(rng: np.random.Generator, k: int, *, max_wind_mps: float = 3.0) -> TruthRally:
    """Shot ``k`` of :func:`aimed_shot` (a serve, a baseline or a sideline groundstroke within
    10 cm of the line), aimed and flown by the truth in a steady horizontal wind of 0 to
    ``max_wind_mps``, ending :data:`TAIL_S` after the first bounce."""
    speed_w = rng.uniform(0.0, max_wind_mps)
    heading = rng.uniform(0.0, 2 * np.pi)
    wind = np.array([speed_w * np.cos(heading), speed_w * np.sin(heading), 0.0])

    def simulate(p, v, w, duration):
        return simulate_true_shot(p, v, w, duration, wind_mps=wind, n_bounces_max=1)

    aimed, miss, line, top, speed = aimed_shot(rng, k, serve_speed=(40, 55),
                                               stroke_speed=(20, 35), spin=(80, 250),
                                               simulate=simulate)
    b = aimed.bounces[0]
    p0 = aimed.positions(np.array([aimed.t_start]))[0]
    v0 = aimed.velocities(np.array([aimed.t_start]))[0]
    shot = simulate_true_shot(p0, v0, aimed.spins[0], b.t_end - aimed.t_start + TAIL_S,
                              wind_mps=wind, n_bounces_max=1)
    return TruthRally(shot, "near_left" if line == "service" else None, line, top, speed,
                      wind, miss)


def true_margin(shot: TrueShot, serve_box: str | None) -> float:
    """The true call's margin (:func:`~courtside.core.synth.ball_truth.true_footprint_margin`)."""
    return true_footprint_margin(shot, serve_box=serve_box)[0]


def write_rally(frames, folder: Path, codec: str, fps: float, names: tuple[str, str],
                drop: dict[str, int] | None = None) -> tuple[Path, Path, int]:
    """Write a rendered rally's frames per camera: ``"png"`` folders (``frame_00012.png``,
    a frame a camera dropped simply missing) or ``"mjpg"`` AVI files; returns the two paths
    and the number of frames."""
    folder.mkdir(parents=True, exist_ok=True)
    drop = drop or {}
    writers: dict[str, cv2.VideoWriter] = {}
    paths = {}
    n = 0
    for imgs, tr in frames:
        for name in names:
            img = imgs[name]
            if codec == "png":
                d = folder / name
                d.mkdir(exist_ok=True)
                paths[name] = d
                if drop.get(name) != tr.frame:
                    cv2.imwrite(str(d / f"frame_{tr.frame:05d}.png"), img)
            elif codec == "mjpg":
                if name not in writers:
                    paths[name] = folder / f"{name}.avi"
                    writers[name] = cv2.VideoWriter(
                        str(paths[name]), cv2.VideoWriter_fourcc(*"MJPG"), fps,
                        (img.shape[1], img.shape[0]))
                writers[name].write(img)
            else:
                raise ValueError(f"codec is 'png' or 'mjpg', got {codec!r}")
        n += 1
    for w in writers.values():
        w.release()
    return paths[names[0]], paths[names[1]], n
