"""Rallies from the truth simulator (:mod:`courtside.core.synth.ball_truth`), for the tracking
benchmarks: the ball flies and bounces by physics the tracker does not fit (no inverse crime),
in a wind, and is filmed by cameras with their own offsets and exposures, written as image
folders, MJPG or H.264 videos the way cameras deliver them."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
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


H264_BITRATE = 30_000_000
"""Bit rate of the H.264 files, bit/s: a camera streaming 1280x720 at 340 fps over gigabit
Ethernet (x264 at a constant quality would smooth the sensor noise away, and the ball's edges
with it, at a tenth of this)."""


class _H264Writer:
    """An H.264 MP4 file (x264, 4:2:0, no B-frames, as cameras stream it, at
    :data:`H264_BITRATE`) through PyAV, which ``cv2.VideoCapture`` reads back. OpenCV's own
    writer has no H.264 encoder.

    x264 runs on one thread: with frame threads it writes other bits for the same frames on
    every run, and a benchmark's H.264 figures could not be reproduced (rally k = 14's
    offset error was 0.09-0.12 frame over five encodings of the same frames, and 0.001 or
    0.07-0.08 with ``tune=psnr``)."""

    def __init__(self, path: Path, fps: float, size: tuple[int, int],
                 bitrate: int = H264_BITRATE, tune: str | None = None) -> None:
        import av  # a dev dependency, for the benchmarks only

        self.container = av.open(str(path), "w")
        rate = Fraction(fps).limit_denominator(1000)
        self.stream = self.container.add_stream("libx264", rate=rate)
        self.stream.width, self.stream.height = size
        self.stream.pix_fmt = "yuv420p"
        self.stream.bit_rate = bitrate
        self.stream.options = {"preset": "veryfast", "bf": "0", "threads": "1",
                               "maxrate": str(bitrate), "bufsize": str(bitrate // 10),
                               **({"tune": tune} if tune else {})}
        self._frame = av.VideoFrame

    def write(self, img: np.ndarray) -> None:
        frame = self._frame.from_ndarray(np.ascontiguousarray(img), format="bgr24")
        for packet in self.stream.encode(frame):
            self.container.mux(packet)

    def release(self) -> None:
        for packet in self.stream.encode(None):
            self.container.mux(packet)
        self.container.close()


def write_rally(frames, folder: Path, codec: str, fps: float, names: tuple[str, str],
                drop: dict[str, int] | None = None, truth: list | None = None,
                h264_bitrate: int = H264_BITRATE, h264_tune: str | None = None
                ) -> tuple[Path, Path, int]:
    """Write a rendered rally's frames per camera: ``"png"`` folders (``frame_00012.png``,
    a frame a camera dropped simply missing), ``"mjpg"`` AVI or ``"h264"`` MP4 files;
    returns the two paths and the number of frames. Each frame's truth is appended to
    ``truth`` when given; H.264 is written at ``h264_bitrate`` bit/s, with x264's
    ``h264_tune`` when given (``"psnr"``: no psychovisual tuning)."""
    folder.mkdir(parents=True, exist_ok=True)
    drop = drop or {}
    writers: dict[str, cv2.VideoWriter | _H264Writer] = {}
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
            elif codec == "h264":
                if name not in writers:
                    paths[name] = folder / f"{name}.mp4"
                    writers[name] = _H264Writer(paths[name], fps, (img.shape[1], img.shape[0]),
                                                h264_bitrate, h264_tune)
                writers[name].write(img)
            else:
                raise ValueError(f"codec is 'png', 'mjpg' or 'h264', got {codec!r}")
        if truth is not None:
            truth.append(tr)
        n += 1
    for w in writers.values():
        w.release()
    return paths[names[0]], paths[names[1]], n
