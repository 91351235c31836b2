"""The colour of every sub-pixel of a rendered court, one band of image rows at a time.

:class:`BandShader` follows each sub-pixel's viewing ray (court frame) to what it meets
first and colours it there: the ground (surface texture, exact line rectangles with worn
paint, the light of the venue, the soft shadow of a stand, the shadows of the player, the net
and the posts), the walls, the stands or the sky; then the solids in front (the player's
ellipsoids and the posts) and the net. It also counts, for each painted line, the samples
seen and those hidden.

The surface texture (smooth at the scale of a pixel) is sampled once per pixel, at its centre;
everything with an edge (the lines, the playing area's border, the solids and the shadows they
cast, the net) is decided per sub-pixel.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..geometry.camera import CameraModel
from .court_layout import (
    HALF_D,
    HALF_L,
    LINE_NAMES,
    NET_AT_POSTS_M,
    POST_Y,
    CourtTruth,
    net_top_height,
)
from .court_props import NET_BAND_M, STRAP_HALF_WIDTH_M, net_hit, net_posts
from .court_surroundings import CourtScene
from .court_textures import GRAIN_CELL_M, crowd_raster, grain_tile, ground_raster, wall_raster
from .lens import project_points

MESH_BGR = np.array([26.0, 26.0, 28.0], np.float32)
MESH_OPACITY = 0.5
BAND_BGR = np.array([232.0, 234.0, 234.0], np.float32)
_GRAIN = {"clay": 0.05, "grass": 0.07}
_F32 = np.float32


@dataclass(frozen=True)
class ShadedBand:
    """Sub-pixel colours and occlusion of one band, phase-major as :mod:`.lens` yields it.

    ``colour`` has shape (P, rows, W, 3), float32 BGR; ``hidden`` (P, rows, W), bool: where
    the player, a post or the net's band stands in front of the ground.
    """

    colour: np.ndarray
    hidden: np.ndarray


def image_box(camera: CameraModel, R: np.ndarray, t: np.ndarray, corners: np.ndarray,
              margin_px: float = 3.0) -> tuple[int, int, int, int] | None:
    """Pixel columns ``[c0, c1)`` and rows ``[r0, r1)`` that can see a convex object given by
    the corners of a box around it: their projections' padded bounding box, the whole
    image when a corner does not project cleanly, None when nothing of it can be seen."""
    width, height = camera.image_size
    Xc = corners @ np.asarray(R).T + np.asarray(t)
    if np.all(Xc[:, 2] <= 0.0):
        return None
    uv, valid = project_points(camera, R, t, corners)
    if not valid.all():
        return 0, width, 0, height
    lo = np.floor(uv.min(axis=0) - margin_px).astype(int)
    hi = np.ceil(uv.max(axis=0) + margin_px).astype(int) + 1
    c0, r0 = max(lo[0], 0), max(lo[1], 0)
    c1, r1 = min(hi[0], width), min(hi[1], height)
    if c0 >= c1 or r0 >= r1:
        return None
    return int(c0), int(c1), int(r0), int(r1)


def _merged(intervals, margin: float = 1e-3) -> list[tuple[np.float32, np.float32]]:
    """The union of closed intervals, each widened by ``margin``, as few intervals."""
    out: list[list[float]] = []
    for lo, hi in sorted((lo - margin, hi + margin) for lo, hi in intervals):
        if out and lo <= out[-1][1]:
            out[-1][1] = max(out[-1][1], hi)
        else:
            out.append([lo, hi])
    return [(_F32(lo), _F32(hi)) for lo, hi in out]


def _shadow_box(corners: np.ndarray, sun: np.ndarray) -> tuple[float, float, float, float]:
    """Ground box ``(x0, x1, y0, y1)`` holding the shadow of the box ``corners`` (N, 3)."""
    xy = np.vstack([corners[:, :2], corners[:, :2] - corners[:, 2:3] / sun[2] * sun[:2]])
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    return float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])


class BandShader:
    """Shades bands of sub-pixel rays for one camera, pose, court and scene.

    Parameters
    ----------
    camera : CameraModel
    R_cam_court : ndarray, shape (3, 3)
    t_cam_court : ndarray, shape (3,)
    court : CourtTruth
    scene : CourtScene
    """

    def __init__(self, camera: CameraModel, R_cam_court: np.ndarray, t_cam_court: np.ndarray,
                 court: CourtTruth, scene: CourtScene) -> None:
        venue = scene.venue
        self.R = np.asarray(R_cam_court, float)
        self.C = [float(c) for c in -self.R.T @ np.asarray(t_cam_court, float)]
        self.scene = scene
        self.sun = [float(c) for c in scene.sun_direction]
        self.ambient = float(scene.ambient)
        hx, hy = venue.wall_x_m + 0.5, venue.wall_y_m + 0.5
        self.far = (hx + 1.0, hy + 1.0)
        self.ground = ground_raster(court, hx, hy, light_seed=scene.light_seed,
                                   light_amplitude=scene.light_amplitude)
        self.grain = grain_tile(court.texture_seed + 1, _GRAIN.get(court.surface, 0.035))
        self.cot = 1.0 / np.tan(np.radians(venue.stand_slope_deg))
        self.sin_slope = np.sin(np.radians(venue.stand_slope_deg))
        reach = max(venue.wall_x_m, venue.wall_y_m)
        self.walls = wall_raster(venue.seed, 2.0 * reach + 1.0, venue.wall_height_m,
                                 venue.wall_bgr)
        self.crowd = crowd_raster(venue.seed + 1, 2.0 * (reach + venue.stand_height_m
                                                         * self.cot) + 2.0,
                                  venue.stand_height_m / self.sin_slope + 1.0)
        lines = court.lines()
        self.boxes = [(_F32(a.x0), _F32(a.y0), _F32(a.x1), _F32(a.y1)) for a in lines]
        # Bands of |x| and |y| that hold every line (1 mm margin): a quick first test.
        self.x_bands = _merged([(min(abs(a.x0), abs(a.x1)), max(abs(a.x0), abs(a.x1)))
                                for a in lines if a.x1 - a.x0 < 1.0])
        self.y_bands = _merged([(min(abs(a.y0), abs(a.y1)) if a.y0 * a.y1 > 0 else 0.0,
                                 max(abs(a.y0), abs(a.y1))) for a in lines if a.x1 - a.x0 >= 1.0])
        self.reach = (_F32(HALF_L + 1e-3), _F32(HALF_D + 1e-3))
        m = court.inner_margin_m
        self.inner = (_F32(HALF_L + m), _F32(HALF_D + m))
        self.palette = np.array([court.surround_bgr, court.court_bgr], np.float32)
        self.paint_bgr = np.asarray(court.paint_bgr, np.float32)
        player = scene.player.body() if scene.player is not None else ()
        self.solids = tuple(player) + net_posts()
        sun = np.asarray(self.sun)
        self.solid_boxes = [image_box(camera, self.R, t_cam_court, e.box()) for e in self.solids]
        self.shadow_boxes = [_shadow_box(e.box(), sun) for e in self.solids]
        y_net, top = POST_Y + 0.1, NET_AT_POSTS_M + 0.05
        self.net_box = image_box(camera, self.R, t_cam_court, np.array(
            [[a, b, c] for a in (-0.1, 0.1) for b in (-y_net, y_net) for c in (0.0, top)]))
        self.seen = np.zeros(len(LINE_NAMES), np.int64)
        self.hidden_count = np.zeros(len(LINE_NAMES), np.int64)

    # --- the ground -------------------------------------------------------------------------
    def _ground_colour(self, gx: np.ndarray, gy: np.ndarray, centre: int):
        """Colour of the ground at sub-pixel ground points, before the light.

        Returns
        -------
        albedo : ndarray, shape gx.shape + (3,), float32
        candidates : ndarray of int
            Flat indices of the samples near a line (where the exact tests were made).
        masks : list of ndarray of bool
            Per line (court order), which of the candidates lie on it.
        """
        shape = gx.shape
        px, py = gx[centre], gy[centre]                      # pixel centres, (rows, W)
        tex = self.ground.sample(px, py)[None]               # (1, rows, W, 4)
        n = _F32(self.grain.shape[0])
        gu, gv = px * _F32(1.0 / GRAIN_CELL_M), py * _F32(1.0 / GRAIN_CELL_M)
        gu -= np.floor(gu / n) * n          # into the tile: the border rule stays cheap
        gv -= np.floor(gv / n) * n
        grain = cv2.remap(self.grain, gu, gv, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)
        rgb = tex[..., :3] * grain[None, ..., None]
        ax, ay = np.abs(gx), np.abs(gy)
        inner = (ax <= self.inner[0]) & (ay <= self.inner[1])
        albedo = self.palette[inner.view(np.uint8)]          # surround or court colour
        albedo *= rgb
        near = np.zeros(shape, bool)
        for lo, hi in self.x_bands:
            near |= (ax >= lo) & (ax <= hi)
        for lo, hi in self.y_bands:
            near |= (ay >= lo) & (ay <= hi)
        near &= (ax <= self.reach[0]) & (ay <= self.reach[1])
        candidates = np.flatnonzero(near)
        cx, cy = gx.ravel()[candidates], gy.ravel()[candidates]
        masks = [(cx >= x0) & (cx < x1) & (cy >= y0) & (cy < y1) for x0, y0, x1, y1 in self.boxes]
        on_line = candidates[np.logical_or.reduce(masks)]
        if on_line.size:
            flat = albedo.reshape(-1, 3)
            pixel = on_line % (shape[1] * shape[2])          # the sample's pixel in the band
            wear = tex.reshape(-1, 4)[pixel, 3][:, None]
            paint = self.paint_bgr * grain.ravel()[pixel][:, None]
            flat[on_line] = paint * (1.0 - wear) + flat[on_line] * wear
        return albedo, candidates, masks

    def _stand_shadow(self, gx: np.ndarray, gy: np.ndarray) -> np.ndarray:
        """The stand's soft shadow on the ground (0 lit, 1 full shadow), float32."""
        edge = self.scene.shadow_edge
        if edge is None:
            return np.zeros(np.shape(gx), np.float32)
        nx, ny, offset, penumbra = edge
        f = np.clip((nx * gx + ny * gy - offset) * (1.0 / penumbra) + 0.5, 0.0, 1.0)
        return (f * f * (3.0 - 2.0 * f)).astype(np.float32)

    def _direct(self, px, py, pz, nx, ny, nz) -> np.ndarray:
        """Light on raised surface points with normals: ambient, plus the sun's Lambert term
        unless the stand's shadow falls on them."""
        sx, sy, sz = self.sun
        lambert = np.maximum(nx * sx + ny * sy + nz * sz, 0.0)
        lit = 1.0 - self._stand_shadow(px - pz * (sx / sz), py - pz * (sy / sz))
        return (self.ambient + (1.0 - self.ambient) * lambert * lit).astype(np.float32)

    def _shadow(self, gx: np.ndarray, gy: np.ndarray, ground: np.ndarray) -> np.ndarray:
        """Fraction of direct light blocked at ground points (0 lit, 1 full shadow)."""
        sx, sy, sz = self.sun
        shadow = self._stand_shadow(gx, gy)
        if abs(sx) > 1e-6:
            near = ground & (np.abs(gx) < (NET_AT_POSTS_M + 0.1) * abs(sx) / sz)
            if near.any():
                px, py = gx[near], gy[near]
                s = -px / sx
                yn, zn = py + s * sy, s * sz
                top = net_top_height(yn)
                inside = (s > 0) & (np.abs(yn) <= POST_Y) & (zn <= top)
                opaque = inside & ((zn >= top - NET_BAND_M) | (np.abs(yn) <= STRAP_HALF_WIDTH_M))
                shadow[near] = np.maximum(shadow[near],
                                          np.where(opaque, 1.0, np.where(inside, 0.3, 0.0)))
        if not ground.any():
            return shadow
        on = gx[ground], gy[ground]
        gx0, gx1, gy0, gy1 = on[0].min(), on[0].max(), on[1].min(), on[1].max()
        for solid, (x0, x1, y0, y1) in zip(self.solids, self.shadow_boxes, strict=True):
            if x0 > gx1 or x1 < gx0 or y0 > gy1 or y1 < gy0:
                continue
            sel = ground & (gx >= x0) & (gx <= x1) & (gy >= y0) & (gy <= y1)
            if sel.any():
                s = solid.enter(gx[sel], gy[sel], 1e-4, sx, sy, sz)
                shadow[sel] = np.where(s > 0.0, 1.0, shadow[sel])
        return shadow

    # --- walls, stands and sky ---------------------------------------------------------------
    def _surroundings(self, dx, dy, dz, s_wx, s_wy):
        """Colour and ray distance of rays that miss the ground (1D arrays)."""
        Cx, Cy, Cz = self.C
        venue = self.scene.venue
        colour = np.empty((dx.size, 3), np.float32)
        dist = np.full(dx.size, np.inf, np.float32)
        on_x = s_wx <= s_wy
        s_w = np.where(on_x, s_wx, s_wy)
        z = Cz + s_w * dz
        wall = np.isfinite(s_w) & (z <= venue.wall_height_m)
        if wall.any():
            # Lateral coordinates run to the right as seen from the court.
            k = np.where(on_x, np.where(dx > 0, 0, 1), np.where(dy > 0, 2, 3))[wall]
            lateral = np.where(on_x, np.where(dx > 0, -1.0, 1.0) * (Cy + s_w * dy),
                               np.where(dy > 0, 1.0, -1.0) * (Cx + s_w * dx))[wall]
            b = k * self.walls.block_m + (venue.wall_height_m - z[wall])
            shade = np.where(k < 2, 0.85, 0.75) * (0.9 + 0.05 * z[wall])
            colour[wall] = self.walls.sample(lateral[None, :], b[None, :])[0] * shade[:, None]
            dist[wall] = s_w[wall]
        rest = ~wall
        if rest.any():
            colour[rest], dist[rest] = self._stands(dx[rest], dy[rest], dz[rest])
        return colour, dist

    def _stands(self, dx, dy, dz):
        Cx, Cy, Cz = self.C
        venue = self.scene.venue
        c, hw = self.cot, venue.wall_height_m
        best = np.full(dx.shape, np.inf, np.float32)
        which = np.zeros(dx.shape, np.int8)
        with np.errstate(divide="ignore", invalid="ignore"):
            for k, (d, o, wall) in enumerate(((dx, Cx, venue.wall_x_m), (dy, Cy, venue.wall_y_m))):
                sgn = np.sign(d)
                den = sgn * d - c * dz
                s = ((wall - c * hw) - sgn * o + c * Cz) / den
                ok = (den > 0) & (s > 0) & (s < best)
                best = np.where(ok, s, best)
                which = np.where(ok, k, which)
        z = Cz + best * dz
        stand = np.isfinite(best) & (z <= hw + venue.stand_height_m)
        colour = np.empty(dx.shape + (3,), np.float32)
        colour[:] = np.asarray(venue.sky_bgr, np.float32)
        if stand.any():
            s = best[stand]
            on_x = which[stand] == 0
            lateral = np.where(on_x, Cy + s * dy[stand], Cx + s * dx[stand])
            k = np.where(on_x, np.where(dx[stand] > 0, 0, 1), np.where(dy[stand] > 0, 2, 3))
            up = np.maximum(z[stand] - hw, 0.0) / self.sin_slope
            b = k * self.crowd.block_m + up
            shade = 0.75 - 0.3 * up / (venue.stand_height_m / self.sin_slope)
            colour[stand] = self.crowd.sample(lateral[None, :], b[None, :])[0] * shade[:, None]
        return colour, np.where(stand, best, np.inf)

    # --- one band -----------------------------------------------------------------------------
    def shade(self, x: np.ndarray, y: np.ndarray, r0: int, r1: int) -> ShadedBand:
        """Shade the band of pixel rows ``[r0, r1)`` from its rays ``(x, y, 1)`` (camera
        frame, shape (P, rows, W) each, phase-major; the middle phase at the pixel centres).

        Returns
        -------
        ShadedBand
        """
        R = self.R.tolist()
        Cx, Cy, Cz = self.C
        x, y = x.astype(np.float32), y.astype(np.float32)
        dx = R[0][0] * x + R[1][0] * y + R[2][0]
        dy = R[0][1] * x + R[1][1] * y + R[2][1]
        dz = R[0][2] * x + R[1][2] * y + R[2][2]
        venue = self.scene.venue
        with np.errstate(divide="ignore", invalid="ignore"):
            s_g = np.where(dz < 0, -Cz / dz, np.inf)
            s_wx = (np.copysign(_F32(venue.wall_x_m), dx) - Cx) / dx
            s_wy = (np.copysign(_F32(venue.wall_y_m), dy) - Cy) / dy
        s_wx[~(s_wx > 0)] = np.inf
        s_wy[~(s_wy > 0)] = np.inf
        ground = s_g < np.minimum(s_wx, s_wy)
        # Off the ground, a point just beyond the ground raster: far from every line, and
        # cheap for the raster's border rule.
        gx = np.where(ground, Cx + s_g * dx, _F32(self.far[0]))
        gy = np.where(ground, Cy + s_g * dy, _F32(self.far[1]))
        colour, candidates, masks = self._ground_colour(gx, gy, len(x) // 2)
        lit = self.ambient + (1.0 - self.ambient) * (1.0 - self._shadow(gx, gy, ground))
        colour *= lit[..., None]
        dist = np.where(ground, s_g, np.inf)
        other = ~ground
        if other.any():
            colour[other], dist[other] = self._surroundings(dx[other], dy[other], dz[other],
                                                            s_wx[other], s_wy[other])
        hidden = np.zeros(gx.shape, bool)
        self._draw_solids(dx, dy, dz, colour, dist, hidden, r0, r1)
        if self.net_box is not None and self.net_box[2] < r1 and self.net_box[3] > r0:
            sl = (slice(None), slice(None), slice(self.net_box[0], self.net_box[1]))
            self._draw_net(dx[sl], dy[sl], dz[sl], colour[sl], dist[sl], hidden[sl])
        hidden_candidates = hidden.ravel()[candidates]
        for k, mk in enumerate(masks):
            self.seen[k] += np.count_nonzero(mk)
            self.hidden_count[k] += np.count_nonzero(mk & hidden_candidates)
        return ShadedBand(colour, hidden)

    def _draw_solids(self, dx, dy, dz, colour, dist, hidden, r0: int, r1: int) -> None:
        """Paint the player's parts and the posts where they are in front (in place)."""
        Cx, Cy, Cz = self.C
        best = which = None
        for j, (solid, box) in enumerate(zip(self.solids, self.solid_boxes, strict=True)):
            if box is None or box[2] >= r1 or box[3] <= r0:
                continue
            if best is None:
                best = np.full(dx.shape, np.inf, np.float32)
                which = np.full(dx.shape, -1, np.int16)
            sl = (slice(None), slice(None), slice(box[0], box[1]))
            s = solid.enter(Cx, Cy, Cz, dx[sl], dy[sl], dz[sl])
            hit = (s > 0.0) & (s < best[sl])
            best[sl] = np.where(hit, s, best[sl])
            which[sl] = np.where(hit, j, which[sl])
        if best is None:
            return
        front = best < dist
        if not front.any():
            return
        s_f, k_f = best[front], which[front]
        px, py, pz = Cx + s_f * dx[front], Cy + s_f * dy[front], Cz + s_f * dz[front]
        shaded = np.empty(s_f.shape + (3,), np.float32)
        for j in np.unique(k_f):
            sel = k_f == j
            normal = self.solids[j].normal(px[sel], py[sel], pz[sel])
            light = self._direct(px[sel], py[sel], pz[sel], *normal)
            shaded[sel] = np.asarray(self.solids[j].bgr, np.float32) * light[:, None]
        colour[front] = shaded
        dist[front] = s_f
        hidden[front] = True

    def _draw_net(self, dx, dy, dz, colour, dist, hidden) -> None:
        """Paint the net over a block of rays where it is in front (in place)."""
        Cx, Cy, Cz = self.C
        s, kind, alpha = net_hit(Cx, Cy, Cz, dx, dy, dz)
        front = s < dist
        if not front.any():
            return
        s_f = s[front]
        facing = 0.4 + 0.6 * abs(self.sun[0])
        light = np.zeros(s.shape, np.float32)
        light[front] = self._direct(Cx + s_f * dx[front], Cy + s_f * dy[front],
                                    Cz + s_f * dz[front], facing, 0.0, 0.0)
        band = front & (kind == 2)
        mesh = front & (kind == 1)
        colour[band] = BAND_BGR * light[band][:, None]
        hidden[band] = True
        a = (MESH_OPACITY * alpha[mesh]).astype(np.float32)[:, None]
        colour[mesh] = colour[mesh] * (1.0 - a) + MESH_BGR * light[mesh][:, None] * a
        dist[front] = s[front]

    def line_hidden_fractions(self) -> dict[str, float]:
        """For each line seen so far, the fraction of its samples hidden."""
        return {name: float(self.hidden_count[k] / self.seen[k])
                for k, name in enumerate(LINE_NAMES) if self.seen[k] > 0}
