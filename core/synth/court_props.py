"""Solid things on a rendered court, ray-cast: a player made of ellipsoids, the net and its
posts.

Everything here intersects rays ``o + s d`` (court frame, ``s > 0``) with 3D shapes, vectorized
over rays; the renderer casts camera rays through them (what hides the lines) and rays from
the ground towards the sun (the shadows they throw).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .court_layout import HALF_L, HALF_S, NET_AT_POSTS_M, POST_Y, net_top_height

POST_RADIUS_M = 0.045
NET_BAND_M = 0.06          # the white band at the top of the net
STRAP_HALF_WIDTH_M = 0.025
MESH_PITCH_M = 0.045


@dataclass(frozen=True)
class Ellipsoid:
    """A solid ellipsoid: the points ``p`` with ``|A (p - centre)| <= 1``.

    Attributes
    ----------
    centre : ndarray, shape (3,)
    A : ndarray, shape (3, 3)
        Maps an offset from the centre, court frame, to unit-sphere coordinates.
    bgr : tuple of float
        Its colour under full light.
    """

    centre: np.ndarray
    A: np.ndarray
    bgr: tuple[float, float, float]

    def enter(self, ox, oy, oz, dx, dy, dz):
        """Ray parameter ``s`` where rays ``o + s d`` enter it; NaN where they miss
        (broadcast arrays or floats; keeps float32 arrays float32)."""
        A = self.A.tolist()
        c = self.centre.tolist()
        ocx, ocy, ocz = ox - c[0], oy - c[1], oz - c[2]
        qo = [A[i][0] * ocx + A[i][1] * ocy + A[i][2] * ocz for i in range(3)]
        qd = [A[i][0] * dx + A[i][1] * dy + A[i][2] * dz for i in range(3)]
        a = qd[0] * qd[0] + qd[1] * qd[1] + qd[2] * qd[2]
        b = qo[0] * qd[0] + qo[1] * qd[1] + qo[2] * qd[2]
        cc = qo[0] * qo[0] + qo[1] * qo[1] + qo[2] * qo[2] - 1.0
        with np.errstate(invalid="ignore", divide="ignore"):
            return (-b - np.sqrt(b * b - a * cc)) / a

    def normal(self, px, py, pz):
        """Outward unit normal at surface points."""
        A = self.A.tolist()
        c = self.centre.tolist()
        q = [A[i][0] * (px - c[0]) + A[i][1] * (py - c[1]) + A[i][2] * (pz - c[2])
             for i in range(3)]
        n = [A[0][j] * q[0] + A[1][j] * q[1] + A[2][j] * q[2] for j in range(3)]
        norm = np.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
        return n[0] / norm, n[1] / norm, n[2] / norm

    def box(self) -> np.ndarray:
        """The eight corners of the axis-aligned box around it, shape (8, 3)."""
        half = np.linalg.norm(np.linalg.inv(self.A), axis=1)
        return _corners(self.centre - half, self.centre + half)


@dataclass(frozen=True)
class Post:
    """A net post: a vertical cylinder of radius 4.5 cm standing on ``(0, y)``, from the
    ground to 1.07 m, closed on top."""

    y: float
    bgr: tuple[float, float, float] = (48.0, 78.0, 42.0)
    radius: float = POST_RADIUS_M
    height: float = NET_AT_POSTS_M

    def enter(self, ox, oy, oz, dx, dy, dz):
        """Ray parameter where rays enter the post; NaN where they miss."""
        r, h = self.radius, self.height
        qx, qy = ox, oy - self.y
        with np.errstate(divide="ignore", invalid="ignore"):
            a = dx * dx + dy * dy
            b = qx * dx + qy * dy
            disc = b * b - a * (qx * qx + qy * qy - r * r)
            s = (-b - np.sqrt(disc)) / a
            z = oz + s * dz
            s = np.where((z >= 0.0) & (z <= h), s, np.nan)
            s_cap = (h - oz) / dz
            cx, cy = qx + s_cap * dx, qy + s_cap * dy
            cap = (cx * cx + cy * cy <= r * r) & (s_cap > 0.0) & ~(s <= s_cap)
        return np.where(cap, s_cap, s)

    def normal(self, px, py, pz):
        """Outward unit normal at surface points (the top, or the side)."""
        top = pz >= self.height - 1e-6
        zero = np.zeros_like(px)
        return (np.where(top, zero, px / self.radius), np.where(top, zero, (py - self.y)
                / self.radius), np.where(top, zero + 1.0, zero))

    def box(self) -> np.ndarray:
        r = self.radius
        return _corners(np.array([-r, self.y - r, 0.0]), np.array([r, self.y + r, self.height]))


def net_posts() -> tuple[Post, Post]:
    """The two posts, left (``y > 0``) and right."""
    return Post(POST_Y), Post(-POST_Y)


def _corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.array([[a, b, c] for a in (lo[0], hi[0]) for b in (lo[1], hi[1])
                     for c in (lo[2], hi[2])])


def _limb(p0, p1, radius: float, bgr) -> Ellipsoid:
    """An ellipsoid around the segment ``p0 - p1`` (a leg, an arm), ``radius`` thick."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    axis = p1 - p0
    half = np.linalg.norm(axis) / 2.0
    z = axis / (2.0 * half)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    Q = np.column_stack([x, y, z])                      # local axes in the court frame
    A = np.diag([1.0 / radius, 1.0 / radius, 1.0 / (half + 0.3 * radius)]) @ Q.T
    return Ellipsoid((p0 + p1) / 2.0, A, tuple(float(c) for c in bgr))


def _blob(centre, semi_axes, heading: float, bgr) -> Ellipsoid:
    """An ellipsoid with semi-axes (forward, lateral, up) turned by ``heading`` about z."""
    c, s = np.cos(heading), np.sin(heading)
    Q = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    A = np.diag(1.0 / np.asarray(semi_axes, float)) @ Q.T
    return Ellipsoid(np.asarray(centre, float), A, tuple(float(v) for v in bgr))


@dataclass(frozen=True)
class Player:
    """A player standing on the court, as a rough body of ellipsoids.

    Attributes
    ----------
    x, y : float
        Between the feet, on the ground, court frame, metres.
    heading_rad : float
        The direction the player faces, from the ``x`` axis towards ``y``.
    height_m : float
    stance_m : float
        Distance between the feet.
    shirt_bgr, shorts_bgr, skin_bgr, shoe_bgr, hair_bgr : tuple of float
    racket_side : int
        +1: racket in the left hand, -1: in the right.
    sleeves : bool
        Whether the shirt covers the upper arms.
    """

    x: float
    y: float
    heading_rad: float
    height_m: float = 1.85
    stance_m: float = 0.45
    shirt_bgr: tuple[float, float, float] = (40.0, 40.0, 160.0)
    shorts_bgr: tuple[float, float, float] = (40.0, 30.0, 30.0)
    skin_bgr: tuple[float, float, float] = (120.0, 150.0, 205.0)
    shoe_bgr: tuple[float, float, float] = (225.0, 225.0, 225.0)
    hair_bgr: tuple[float, float, float] = (30.0, 40.0, 55.0)
    racket_side: int = -1
    sleeves: bool = True

    def body(self) -> tuple[Ellipsoid, ...]:
        """The ellipsoids: shoes, legs, shorts, torso, arms, head, hair and racket."""
        k = self.height_m / 1.8
        h = self.heading_rad
        f = np.array([np.cos(h), np.sin(h), 0.0])      # forward
        lat = np.array([-np.sin(h), np.cos(h), 0.0])   # to the player's left
        up = np.array([0.0, 0.0, 1.0])
        base = np.array([self.x, self.y, 0.0])

        def at(fw, lt, z):
            return base + fw * k * f + lt * k * lat + z * k * up

        parts = []
        for side in (1.0, -1.0):
            foot_lt = side * self.stance_m / (2.0 * k)
            knee = at(0.06, (foot_lt + side * 0.1) / 2.0, 0.5)
            parts.append(_blob(at(0.05, foot_lt, 0.045), (0.14 * k, 0.05 * k, 0.05 * k), h,
                               self.shoe_bgr))
            parts.append(_limb(at(0.0, foot_lt, 0.08), knee, 0.05 * k, self.skin_bgr))
            parts.append(_limb(knee, at(0.0, side * 0.1, 0.92), 0.068 * k, self.skin_bgr))
        parts.append(_blob(at(0.0, 0.0, 0.86), (0.12 * k, 0.18 * k, 0.15 * k), h,
                           self.shorts_bgr))
        parts.append(_blob(at(0.0, 0.0, 1.2), (0.11 * k, 0.16 * k, 0.27 * k), h,
                           self.shirt_bgr))
        parts.append(_blob(at(0.0, 0.0, 1.43), (0.1 * k, 0.21 * k, 0.09 * k), h,
                           self.shirt_bgr))
        parts.append(_limb(at(0.0, 0.0, 1.48), at(0.0, 0.0, 1.6), 0.045 * k, self.skin_bgr))
        for side in (1.0, -1.0):
            shoulder = at(0.0, side * 0.21, 1.44)
            if side == self.racket_side:
                elbow, hand = at(0.12, side * 0.3, 1.2), at(0.35, side * 0.28, 1.08)
                grip = hand + 0.3 * k * (0.55 * f + 0.83 * up)
                parts.append(_limb(grip, grip + 0.05 * k * (0.55 * f + 0.83 * up),
                                   0.012 * k, (40.0, 40.0, 40.0)))
                parts.append(_limb(hand, grip, 0.013 * k, (40.0, 40.0, 40.0)))
                parts.append(_blob(grip + 0.16 * k * (0.55 * f + 0.83 * up),
                                   (0.012 * k, 0.125 * k, 0.155 * k), h + 0.2, (55.0, 55.0, 65.0)))
            else:
                elbow, hand = at(0.05, side * 0.27, 1.16), at(0.18, side * 0.26, 0.92)
            parts.append(_limb(shoulder, elbow, 0.045 * k, self.shirt_bgr
                               if self.sleeves else self.skin_bgr))
            parts.append(_limb(elbow, hand, 0.038 * k, self.skin_bgr))
        parts.append(_blob(at(0.0, 0.0, 1.68), (0.1 * k, 0.08 * k, 0.11 * k), h,
                           self.skin_bgr))
        parts.append(_blob(at(-0.02, 0.0, 1.73), (0.095 * k, 0.083 * k, 0.075 * k), h,
                           self.hair_bgr))
        return tuple(parts)

    def bounding_box(self) -> np.ndarray:
        """The eight corners of a box around the whole body, shape (8, 3)."""
        r = 0.75 * self.height_m / 1.8 + self.stance_m / 2.0
        top = 2.2 * self.height_m / 1.8
        xs, ys, zs = (self.x - r, self.x + r), (self.y - r, self.y + r), (0.0, top)
        return np.array([[a, b, c] for a in xs for b in ys for c in zs])


def random_player(rng: np.random.Generator) -> Player:
    """A player where players stand: half the time at the near baseline (feet on or beside
    it, where the lines are hidden most), else somewhere on the near half or at the far
    baseline; random build, stance and clothes."""
    where = rng.uniform()
    if where < 0.5:
        x, y = rng.uniform(-HALF_L - 0.7, -HALF_L + 0.5), rng.uniform(-HALF_S, HALF_S)
        heading = rng.normal(0.0, 0.4)
    elif where < 0.8:
        x, y = rng.uniform(-HALF_L + 1.0, -1.5), rng.uniform(-HALF_S - 0.5, HALF_S + 0.5)
        heading = rng.normal(0.0, 0.8)
    else:
        x, y = rng.uniform(HALF_L - 0.5, HALF_L + 1.5), rng.uniform(-HALF_S, HALF_S)
        heading = np.pi + rng.normal(0.0, 0.4)
    shirts = [(40, 40, 170), (200, 200, 200), (150, 80, 30), (40, 140, 60), (30, 30, 30),
              (60, 170, 220), (170, 60, 150)]
    shorts = [(35, 30, 30), (225, 225, 225), (120, 60, 30), (50, 50, 60)]
    skins = [(120, 150, 205), (95, 125, 175), (60, 85, 120), (140, 170, 220)]
    pick = lambda options: tuple(float(v) for v in options[rng.integers(len(options))])  # noqa: E731
    return Player(float(x), float(y), float(heading), float(rng.uniform(1.7, 1.95)),
                  float(rng.uniform(0.3, 0.7)), pick(shirts), pick(shorts), pick(skins),
                  racket_side=int(rng.choice([-1, 1])), sleeves=bool(rng.uniform() < 0.6))


# --- ray casting ------------------------------------------------------------------------------
def first_hit(solids, ox, oy, oz, dx, dy, dz):
    """Nearest ``s > 0`` at which rays ``o + s d`` enter any of the solids.

    Parameters
    ----------
    solids : sequence of Ellipsoid or Post
    ox, oy, oz, dx, dy, dz : float or ndarray, broadcastable
        Ray origins and directions, court frame (directions need not be unit).

    Returns
    -------
    s : ndarray
        The ray parameter of the hit, ``inf`` where there is none.
    index : ndarray of int
        Which solid was hit, -1 where none.
    """
    shape = np.broadcast_shapes(*(np.shape(a) for a in (ox, oy, oz, dx, dy, dz)))
    best = np.full(shape, np.inf)
    index = np.full(shape, -1, dtype=np.int16)
    for k, solid in enumerate(solids):
        s = solid.enter(ox, oy, oz, dx, dy, dz)
        hit = (s > 1e-9) & (s < best)
        best = np.where(hit, s, best)
        index = np.where(hit, k, index)
    return best, index


def net_hit(ox, oy, oz, dx, dy, dz):
    """Where rays cross the net, the plane ``x = 0`` between the posts below the net top.

    Returns
    -------
    s : ndarray
        Ray parameter of the crossing, ``inf`` where the ray misses the net.
    kind : ndarray of int8
        0 none, 1 mesh, 2 the white band at the top or the centre strap (opaque).
    mesh_alpha : ndarray
        The mesh's coverage where it is crossed: a soft grid of cords, pitch 4.5 cm.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        s = -ox / dx
        y = oy + s * dy
        z = oz + s * dz
    top = net_top_height(y)
    inside = (s > 0.0) & (np.abs(y) <= POST_Y) & (z >= 0.0) & (z <= top)
    opaque = inside & ((z >= top - NET_BAND_M) | (np.abs(y) <= STRAP_HALF_WIDTH_M))
    kind = np.where(inside, np.where(opaque, 2, 1), 0).astype(np.int8)
    # (rays parallel to the net's plane have no crossing: y, z are not finite there)
    gy = np.cos(2.0 * np.pi * np.where(inside, y, 0.0) / MESH_PITCH_M)
    gz = np.cos(2.0 * np.pi * np.where(inside, z, 0.0) / MESH_PITCH_M)
    mesh_alpha = 0.75 + 0.25 * np.maximum(gy, gz)
    return np.where(inside, s, np.inf), kind, mesh_alpha
