"""Textures of a rendered court and its venue, as rasters the renderer samples.

- the ground: the surface's multi-scale texture (mottling, clay sweep marks, grass mowing
  stripes and wear, skid marks), the paint's wear, times the smooth light of the venue;
- a fine grain tile, 5 mm cells, repeated over the ground;
- the walls round the court (windscreens and advertising boards) and the crowd in the stands.

The line edges are *not* in any raster: the renderer decides line or not line exactly, per
sub-pixel; the rasters only modulate colours.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import cv2
import numpy as np

from .court_layout import HALF_L, HALF_S, CourtTruth

GROUND_CELL_M = 0.04
GRAIN_CELL_M = 0.005
GRAIN_TILE = 256
WALL_CELL_M = 0.02
CROWD_CELL_M = 0.04
_REMAP_ROW = 4096
_WORDS = ("COURTSIDE", "ACE", "MATCH POINT", "DEUCE", "GAME SET", "RALLY", "BASELINE",
          "SMASH", "TOPSPIN", "OPEN", "VOLLEY", "SERVE")


@dataclass(frozen=True)
class Raster:
    """A texture laid on a plane: cell ``(row, col)`` covers the plane point
    ``(a0 + col * cell, b0 + row * cell)`` in the plane's own two coordinates.

    Attributes
    ----------
    image : ndarray, shape (rows, cols, channels), float32 or uint8
    a0, b0 : float
        Plane coordinates of the centre of cell (0, 0), metres.
    cell : float
        Cell size, metres.
    block_m : float
        For several textures stacked down the raster (the four walls, the four stands):
        the offset in ``b`` from one to the next, metres.
    """

    image: np.ndarray
    a0: float
    b0: float
    cell: float
    block_m: float = 0.0

    def sample(self, a: np.ndarray, b: np.ndarray, border=cv2.BORDER_REFLECT) -> np.ndarray:
        """Bilinear samples at plane points (arrays of one shape), float32, shape
        ``a.shape + (channels,)`` (or ``a.shape`` for one channel)."""
        shape = np.shape(a)
        mx = ((np.ravel(a) - self.a0) * (1.0 / self.cell)).astype(np.float32)
        my = ((np.ravel(b) - self.b0) * (1.0 / self.cell)).astype(np.float32)
        # OpenCV's remap takes maps under 32767 wide: lay the points out in rows.
        n, row = mx.size, _REMAP_ROW
        pad = (-n) % row
        mx, my = np.pad(mx, (0, pad)), np.pad(my, (0, pad))
        out = cv2.remap(self.image, mx.reshape(-1, row), my.reshape(-1, row), cv2.INTER_LINEAR,
                        borderMode=border)
        channels = self.image.shape[2:]
        out = out.reshape((n + pad,) + channels)[:n].reshape(shape + channels)
        return out if out.dtype == np.float32 else out.astype(np.float32)


def fractal_noise(shape: tuple[int, int], rng: np.random.Generator,
                  octaves: tuple[tuple[int, float], ...], *, stretch: float = 1.0) -> np.ndarray:
    """Sum of smooth noise layers, shape ``shape``, float32, mean about 0.

    ``octaves`` are ``(cells, amplitude)``: ``cells`` random values across the width,
    cubic-interpolated to the full size, times ``amplitude``; ``stretch`` > 1 makes the
    cells that much longer across the width than down (streaks along the rows).
    """
    rows, cols = shape
    out = np.zeros(shape, np.float32)
    for cells, amplitude in octaves:
        cw = max(2, int(cells / stretch))
        ch = max(2, round(cells * rows / cols))
        coarse = rng.normal(0.0, 1.0, (ch, cw)).astype(np.float32)
        out += amplitude * cv2.resize(coarse, (cols, rows), interpolation=cv2.INTER_CUBIC)
    return out


def ground_raster(court: CourtTruth, half_x: float, half_y: float, *, light_seed: int = 0,
                  light_amplitude: float = 0.0) -> Raster:
    """The ground's colour multipliers and paint wear over ``|x| <= half_x, |y| <= half_y``.

    Parameters
    ----------
    court : CourtTruth
        Its surface, ``wear`` and ``texture_seed`` choose the texture.
    half_x, half_y : float
        Extent, metres.
    light_seed, light_amplitude : int, float
        The venue's smooth light (floodlight pools), a gain within ``1 +- light_amplitude``,
        multiplied in.

    Returns
    -------
    Raster
        Channels 0-2: BGR multipliers (about 1); channel 3: paint wear, 0 (intact) to
        ``court.wear``. Plane coordinates ``(x, y)``. Read-only (it may be shared).
    """
    return _ground_raster(court.surface, court.texture_seed, court.wear, float(half_x),
                          float(half_y), int(light_seed), float(light_amplitude))


@functools.lru_cache(maxsize=2)
def _ground_raster(surface: str, texture_seed: int, wear_level: float, half_x: float,
                   half_y: float, light_seed: int, light_amplitude: float) -> Raster:
    rng = np.random.default_rng(texture_seed)
    cols = int(np.ceil(2 * half_x / GROUND_CELL_M)) + 1
    rows = int(np.ceil(2 * half_y / GROUND_CELL_M)) + 1
    x = (-half_x + GROUND_CELL_M * np.arange(cols, dtype=np.float32))[None, :]
    y = (-half_y + GROUND_CELL_M * np.arange(rows, dtype=np.float32))[:, None]
    shape = (rows, cols)
    grey = 1.0 + fractal_noise(shape, rng, ((6, 0.03), (40, 0.025), (300, 0.015)))
    chroma = fractal_noise(shape, rng, ((20, 0.012),))
    tint = np.array([1.0, 1.0, 1.0], np.float32)
    if surface == "clay":
        grey += fractal_noise(shape, rng, ((10, 0.05), (160, 0.03)), stretch=6.0)
        scuffed = np.exp(-((np.abs(x) - HALF_L) ** 2) / 4.0 - (y / (HALF_S + 1)) ** 6)
        grey -= 0.10 * scuffed * (0.5 + fractal_noise(shape, rng, ((80, 0.6),)))
    elif surface == "grass":
        period = rng.uniform(1.6, 2.6)
        stripes = np.tanh(6.0 * np.cos(2.0 * np.pi * (x + rng.uniform(0, period)) / period))
        grey += 0.06 * stripes
        worn = np.exp(-((np.abs(x) - HALF_L + 0.6) ** 2) / 1.5 - (y / 2.5) ** 2)
        worn = np.clip(worn * (1.0 + fractal_noise(shape, rng, ((60, 0.8),))), 0.0, 1.0)
        tint = None
        brown = np.array([0.95, 0.85, 1.45], np.float32)         # towards earth, BGR
    pools = fractal_noise(shape, np.random.default_rng(light_seed), ((3, 1.0), (7, 0.5)))
    pools /= max(float(np.abs(pools).max()), 1e-6)
    gain = grey * (1.0 + light_amplitude * pools)
    image = np.empty((rows, cols, 4), np.float32)
    for c in range(3):
        image[..., c] = gain * (1.0 + (c - 1) * chroma)
    if tint is None:
        image[..., :3] *= 1.0 + worn[..., None] * (brown - 1.0)
    _skid_marks(image, rng, surface, half_x, half_y)
    wear = fractal_noise(shape, rng, ((30, 1.0), (200, 0.6)))
    wear = np.clip((wear - 0.6) * 1.5, 0.0, 1.0)
    near_ends = np.exp(-((np.abs(x) - HALF_L) ** 2) / 2.0 - (y / 2.0) ** 2)
    image[..., 3] = wear_level * np.clip(wear + 0.5 * near_ends, 0.0, 1.0)
    image.setflags(write=False)
    return Raster(image, -half_x, -half_y, GROUND_CELL_M)


def _skid_marks(image: np.ndarray, rng: np.random.Generator, surface: str,
                half_x: float, half_y: float) -> None:
    """Darker streaks of shoes and balls, mostly near the baselines and service lines."""
    n = int(rng.integers(20, 60)) if surface != "grass" else 0
    if n == 0:
        return
    marks = np.zeros(image.shape[:2], np.float32)
    for _ in range(n):
        x = rng.choice([-1.0, 1.0]) * rng.choice([HALF_L - 0.8, 6.4 - 1.0, HALF_L + 0.8]) \
            + rng.normal(0.0, 1.2)
        y = rng.uniform(-HALF_S - 1.0, HALF_S + 1.0)
        centre = (int((x + half_x) / GROUND_CELL_M), int((y + half_y) / GROUND_CELL_M))
        axes = (int(rng.uniform(0.1, 0.6) / GROUND_CELL_M),
                int(rng.uniform(0.02, 0.06) / GROUND_CELL_M) + 1)
        cv2.ellipse(marks, centre, axes, float(rng.uniform(0, 180)), 0, 360,
                    float(rng.uniform(0.04, 0.12)), -1)
    image[..., :3] *= (1.0 - cv2.GaussianBlur(marks, (0, 0), 1.0))[..., None]


@functools.lru_cache(maxsize=2)
def grain_tile(seed: int, amplitude: float) -> np.ndarray:
    """A tileable fine grain, shape (256, 256), float32, about ``1 +- amplitude``."""
    rng = np.random.default_rng(seed)
    pad = 4
    noise = np.pad(rng.normal(size=(GRAIN_TILE, GRAIN_TILE)).astype(np.float32), pad,
                   mode="wrap")
    fine = cv2.GaussianBlur(noise, (0, 0), 0.8)[pad:-pad, pad:-pad]
    fine /= max(float(fine.std()), 1e-6)
    tile = (1.0 + amplitude * fine).astype(np.float32)
    tile.setflags(write=False)
    return tile


@functools.lru_cache(maxsize=2)
def wall_raster(seed: int, length_m: float, height_m: float,
                base_bgr: tuple[float, float, float]) -> Raster:
    """Four walls, stacked: windscreen colour with advertising boards along the bottom.

    Plane coordinates ``(lateral, k * block_m + (height_m - z))`` for wall ``k`` (0: far,
    1: near, 2: left, 3: right), lateral from ``-length_m / 2``. Read-only.
    """
    rng = np.random.default_rng(seed)
    cols = int(np.ceil(length_m / WALL_CELL_M)) + 1
    block = int(np.ceil(height_m / WALL_CELL_M)) + 4
    image = np.empty((4 * block, cols, 3), np.uint8)
    board_rows = int(0.9 / WALL_CELL_M)
    palette = [(30, 30, 200), (200, 120, 20), (240, 240, 240), (20, 160, 230), (40, 40, 40),
               (60, 140, 30), (130, 30, 110)]
    for k in range(4):
        boards = np.zeros((board_rows + 2, cols, 3), np.uint8)
        c0 = 0
        while c0 < cols:
            w = int(rng.uniform(3.0, 7.0) / WALL_CELL_M)
            bg = palette[rng.integers(len(palette))]
            fg = palette[rng.integers(len(palette))]
            if fg == bg:
                fg = (250, 250, 250) if sum(bg) < 500 else (20, 20, 20)
            panel = np.empty((board_rows + 2, min(w, cols - c0), 3), np.uint8)
            panel[:] = bg
            word = _WORDS[rng.integers(len(_WORDS))]
            cv2.putText(panel, word, (int(0.1 * w), int(0.7 * board_rows)),
                        cv2.FONT_HERSHEY_DUPLEX, 0.9 * board_rows / 30.0, fg,
                        int(max(1, board_rows // 14)), cv2.LINE_AA)
            boards[:, c0:c0 + w] = panel
            c0 += w + int(rng.uniform(0.0, 0.3) / WALL_CELL_M)
        wall = np.empty((block, cols, 3), np.float32)
        wall[:] = np.asarray(base_bgr, np.float32)
        wall[block - board_rows - 2:] = boards
        wall *= 1.0 + fractal_noise((block, cols), rng, ((40, 0.03),))[..., None]
        image[k * block:(k + 1) * block] = np.clip(wall, 0, 255)
    image.setflags(write=False)
    # Two pad rows above the top of each wall: its top edge is at b = 2 cells.
    return Raster(image, -length_m / 2.0, -2.0 * WALL_CELL_M, WALL_CELL_M, block * WALL_CELL_M)


@functools.lru_cache(maxsize=2)
def crowd_raster(seed: int, length_m: float, depth_m: float) -> Raster:
    """Four stands of spectators, stacked, seen on the slope of each stand.

    Plane coordinates ``(lateral, k * block_m + t)``, ``t`` the distance up the slope.
    Read-only.
    """
    rng = np.random.default_rng(seed)
    seat_w, row_d = 0.5, 0.8
    n_seats = int(np.ceil(length_m / seat_w)) + 1
    n_rows = int(np.ceil(depth_m / row_d))
    pw, ph = round(seat_w / CROWD_CELL_M), round(row_d / CROWD_CELL_M)
    clothes = np.array([(40, 40, 170), (210, 210, 210), (150, 80, 30), (40, 140, 60),
                        (30, 30, 30), (60, 170, 220), (170, 60, 150), (90, 90, 90),
                        (20, 120, 200), (200, 160, 110)], np.uint8)
    skins = np.array([(120, 150, 205), (95, 125, 175), (60, 85, 120), (140, 170, 220)],
                     np.uint8)
    seat = np.array([70, 70, 75], np.uint8)
    yy, xx = np.mgrid[0:ph, 0:pw]
    head = ((xx - pw / 2) ** 2 / (0.22 * pw) ** 2 + (yy - 0.3 * ph) ** 2 / (0.15 * ph) ** 2) < 1
    body = (np.abs(xx - pw / 2) < 0.4 * pw) & (yy > 0.42 * ph)
    block = int(np.ceil(depth_m / CROWD_CELL_M)) + 1
    n = (n_rows + 1, n_seats)
    occupied = rng.uniform(size=n) < rng.uniform(0.6, 0.95)
    shirt = clothes[rng.integers(len(clothes), size=n)]
    skin = skins[rng.integers(len(skins), size=n)]
    # Seat by seat: the seat's colour, the spectator's shirt, then the head over it.
    cells = np.broadcast_to(seat, n + (ph, pw, 3)).copy()
    for mask, colour in ((body, shirt), (head, skin)):
        sel = occupied[:, :, None, None] & mask[None, None]
        cells[sel] = np.broadcast_to(colour[:, :, None, None, :], cells.shape)[sel]
    img = cells.transpose(0, 2, 1, 3, 4).reshape(n[0] * ph, n[1] * pw, 3)[:block]
    img[:, (np.arange(n[1] * pw) // pw) % 14 == 0] = (110, 110, 115)      # the aisles
    # The four stands: the same crowd, shifted along by a random number of seats.
    blocks = [np.roll(img, int(rng.integers(n_seats)) * pw, axis=1) for _ in range(4)]
    image = np.concatenate(blocks)
    image.setflags(write=False)
    return Raster(image, -length_m / 2.0, 0.0, CROWD_CELL_M, block * CROWD_CELL_M)
