"""Rendered rallies with ground truth: an ITF court, two courtside cameras, and a ball whose
flight follows :mod:`courtside.core.tracking.physics`, imaged with motion blur, sensor noise and
distractors (a moving player-sized blob, a static ball-coloured object).

The court and net are rendered once per camera (ray-plane intersections, supersampled);
each frame then draws the ball into a small region of interest only, so a rally of
thousands of frames renders at hundreds of frames per second.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field

import cv2
import numpy as np

from ..court.model import NET_HEIGHT_CENTRE_M, NET_HEIGHT_POSTS_M, NET_POST_Y_M, court_lines
from ..geometry.camera import CameraModel
from ..geometry.rig import PosedCamera, Rig
from ..geometry.rotations import look_at
from ..tracking.physics import BALL_RADIUS, Shot
from .lens import project_points

COURT_BGR = np.array([140, 95, 55], float)      # blue hard court
SURROUND_BGR = np.array([80, 120, 60], float)   # green surround
LINE_BGR = np.array([235, 235, 235], float)
NET_BGR = np.array([40, 40, 40], float)
TAPE_BGR = np.array([230, 230, 230], float)
TAPE_M = 0.05                                   # the white band along the top of the net
PLAYER_BGR = (50, 60, 80)
BALL_BGR = np.array([60, 225, 215], float)      # optic yellow


def courtside_rig(image_size=(1280, 720), focal_px: float = 1300.0) -> Rig:
    """Two cameras high behind the near baseline, one each side, both seeing the whole near
    half of the court (baseline, sidelines and service lines), in the court frame."""
    w, h = image_size
    cams = []
    for name, side in (("left", 1.0), ("right", -1.0)):
        cam = CameraModel(focal_px, focal_px, (w - 1) / 2 + 3 * side, (h - 1) / 2 - 2, 0.0,
                          np.array([-0.05, 0.02, 0.0, 0.0, 0.0]), image_size)
        R, t = look_at(np.array([-19.0, 6.5 * side, 6.5]), np.array([-8.5, 0.0, 0.0]))
        cams.append(PosedCamera(name, cam, R, t))
    return Rig(tuple(cams), "court")


def _net_layer(pc: PosedCamera, supersample: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """The net as seen by one camera, for drawing over a ball beyond it: coverage (h, w, 1)
    and colour (h, w, 3), the mesh half covering, its top band of :data:`TAPE_M` white and
    covering all."""
    cam = pc.camera
    w, h = cam.image_size
    s = supersample
    off = (np.arange(s) + 0.5) / s - 0.5
    U, V = np.meshgrid((np.arange(w)[:, None] + off[None, :]).ravel(),
                       (np.arange(h)[:, None] + off[None, :]).ravel())
    d = cam.rays(np.column_stack([U.ravel(), V.ravel()])) @ pc.R_cam_world
    o = pc.centre_world
    ok = np.abs(d[:, 0]) > 1e-9
    lam = np.where(ok, -o[0] / np.where(ok, d[:, 0], 1.0), -1.0)
    pn = o[None, :] + lam[:, None] * d
    top = NET_HEIGHT_CENTRE_M + (NET_HEIGHT_POSTS_M - NET_HEIGHT_CENTRE_M) * (
        np.abs(pn[:, 1]) / NET_POST_Y_M) ** 2
    on = (lam > 0) & (np.abs(pn[:, 1]) <= NET_POST_Y_M) & (pn[:, 2] >= 0) & (pn[:, 2] <= top)
    tape = on & (pn[:, 2] >= top - TAPE_M)
    alpha = np.where(tape, 1.0, np.where(on, 0.5, 0.0))
    colour = np.where(tape[:, None], TAPE_BGR[None], NET_BGR[None]) * alpha[:, None]
    alpha = alpha.reshape(h, s, w, s).mean(axis=(1, 3))
    colour = colour.reshape(h, s, w, s, 3).mean(axis=(1, 3))
    colour = colour / np.maximum(alpha, 1e-9)[..., None]
    return alpha[..., None].astype(np.float32), colour.astype(np.float32)


def _render_background(pc: PosedCamera, supersample: int = 1) -> np.ndarray:
    cam = pc.camera
    w, h = cam.image_size
    s = supersample
    off = (np.arange(s) + 0.5) / s - 0.5
    uu = (np.arange(w)[:, None] + off[None, :]).ravel()
    vv = (np.arange(h)[:, None] + off[None, :]).ravel()
    U, V = np.meshgrid(uu, vv)
    rays = cam.rays(np.column_stack([U.ravel(), V.ravel()]))
    Rt = pc.R_cam_world.T
    d = rays @ Rt.T
    o = pc.centre_world
    img = np.empty((len(d), 3))
    img[:] = SURROUND_BGR * 0.8
    lam = np.where(d[:, 2] < -1e-9, -o[2] / np.where(d[:, 2] < -1e-9, d[:, 2], -1.0), np.inf)
    g = o[None, :] + lam[:, None] * d
    ground = np.isfinite(lam)
    x, y = g[:, 0], g[:, 1]
    court = ground & (np.abs(x) < 11.885 + 4.0) & (np.abs(y) < 5.485 + 2.5)
    img[ground] = SURROUND_BGR
    img[court] = COURT_BGR
    for line in court_lines():
        x0, x1 = sorted((line.x0, line.x1))
        y0, y1 = sorted((line.y0, line.y1))
        m = ground & (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
        img[m] = LINE_BGR
    # the net: the plane x = 0 between the posts, sagging to its centre height
    lam_n = np.where(np.abs(d[:, 0]) > 1e-9, -o[0] / np.where(np.abs(d[:, 0]) > 1e-9,
                                                            d[:, 0], 1.0), np.inf)
    pn = o[None, :] + lam_n[:, None] * d
    top = NET_HEIGHT_CENTRE_M + (NET_HEIGHT_POSTS_M - NET_HEIGHT_CENTRE_M) * (
        np.abs(pn[:, 1]) / NET_POST_Y_M) ** 2
    net = (lam_n > 0) & (lam_n < lam) & (np.abs(pn[:, 1]) <= NET_POST_Y_M) & \
        (pn[:, 2] >= 0) & (pn[:, 2] <= top)
    img[net] = 0.5 * img[net] + 0.5 * NET_BGR
    img = img.reshape(h, s, w, s, 3).mean(axis=(1, 3))
    rng = np.random.default_rng(7)
    texture = cv2.GaussianBlur(rng.normal(0, 6, (h, w)), (0, 0), 3)
    return np.clip(img + texture[..., None], 0, 255).astype(np.float32)


@dataclass(frozen=True)
class RallyFrameTruth:
    frame: int
    t: float
    xyz: np.ndarray                  # ball centre at mid-exposure, court frame
    uv: dict[str, np.ndarray] = field(default_factory=dict)   # per camera, distorted px
    visible: dict[str, bool] = field(default_factory=dict)
    occluded: dict[str, bool] = field(default_factory=dict)   # centre behind net or player


class RallyRenderer:
    """Renders a shot seen by the rig's cameras, frame by frame (streaming).

    Parameters
    ----------
    rig : Rig
        Cameras posed in the court frame.
    shot : Shot
        The ball's flight (:func:`courtside.core.tracking.physics.simulate_shot`).
    fps : float
    exposure_s : float
        Shutter time: the ball is drawn at ``blur_steps`` positions across it.
    offsets_frames : mapping of str to float, optional
        Per camera, how late its clock runs, in frames: its frame ``j`` shows the instant
        ``(j - offset) / fps`` after the start (docs/design.md's ``offset_frames`` for the
        right camera; fractional for cameras that are not genlocked). 0 by default.
    exposures_s : mapping of str to float, optional
        Per camera shutter times overriding ``exposure_s``.
    exposure_changes : mapping of str to (int, float), optional
        Per camera, a frame from which its shutter time changes, and the new time (an auto
        exposure stepping mid-rally): the motion blur changes with it and the sensor noise
        by ``sqrt(old / new)`` (the gain that keeps the image as bright).
    occlusion : bool
        Draw what stands between a camera and the ball over it: the net (its mesh half
        covering, its white top band of :data:`TAPE_M` all) over a ball on the far side of
        it, and the players (the one walking the near baseline, and a receiver standing
        beside the end of the flight) over a ball farther from the camera than they are.
        The net's top band is then drawn in the background too. Off by default (the
        players are then always behind the ball, and the band is not drawn).
    """

    def __init__(self, rig: Rig, shot: Shot, *, fps: float = 340.0, exposure_s: float = 1e-3,
                 blur_steps: int = 6, noise_std: float = 2.5, distractors: bool = True,
                 seed: int = 0, offsets_frames: Mapping[str, float] | None = None,
                 exposures_s: Mapping[str, float] | None = None,
                 exposure_changes: Mapping[str, tuple[int, float]] | None = None,
                 occlusion: bool = False) -> None:
        self.rig, self.shot, self.fps = rig, shot, float(fps)
        self.exposure_s, self.blur_steps = exposure_s, blur_steps
        self.offsets_frames = {c.name: float((offsets_frames or {}).get(c.name, 0.0))
                               for c in rig.cameras}
        self.exposures_s = {c.name: float((exposures_s or {}).get(c.name, exposure_s))
                            for c in rig.cameras}
        self.exposure_changes = {str(k): (int(f), float(e))
                                 for k, (f, e) in (exposure_changes or {}).items()}
        for name, (_, e) in self.exposure_changes.items():
            if name not in self.exposures_s or not e > 0:
                raise ValueError(f"an exposure change needs a camera of the rig and a "
                                 f"positive shutter time, got {name!r}: {e}")
        self.noise_std, self.distractors = noise_std, distractors
        self.occlusion = bool(occlusion)
        self.rng = np.random.default_rng(seed)
        self.background = {c.name: _render_background(c) for c in rig.cameras}
        self._net = {c.name: _net_layer(c) for c in rig.cameras} if occlusion else {}
        end = shot.positions(np.array([shot.t_end]))[0]
        self._receiver = np.array([end[0], end[1] + 0.6, 0.9])  # a racket's reach beside
        for name, (alpha, colour) in self._net.items():
            band = (alpha[..., 0] > 0.5) & (colour[..., 0] > 128)
            self.background[name][band] = colour[band]
        # Sensor noise from a bank of frames, cycled: drawing 1280x720x3 normals per frame
        # would cost more than the rest of the rendering.
        w, h = rig.cameras[0].camera.image_size
        self._noise = [self.rng.normal(0, noise_std, (h, w, 3)).astype(np.float32)
                       for _ in range(7)]
        self.n_frames = int(np.floor((shot.t_end - shot.t_start) * self.fps))

    def _project(self, pc: PosedCamera, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        Xc = X @ pc.R_cam_world.T + pc.t_cam_world
        # the synth's own lens, not the camera model the tracker projects with
        uv, _ = project_points(pc.camera, pc.R_cam_world, pc.t_cam_world, X)
        r = pc.camera.fx * BALL_RADIUS / Xc[:, 2]
        return uv, r

    @staticmethod
    def _draw_disc(img: np.ndarray, uv: np.ndarray, r: np.ndarray, colour: np.ndarray
                   ) -> tuple[tuple[slice, slice], np.ndarray] | None:
        """Composite a ball imaged at positions ``uv`` (K, 2) with radii ``r`` (K,) over the
        exposure: the coverage of each pixel is averaged over the K positions (motion
        blur), each disc anti-aliased by 4x supersampling within the region it touches.
        Returns the region drawn and its coverage (h, w, 1), or None off the image."""
        h, w = img.shape[:2]
        x0 = int(np.floor(np.min(uv[:, 0] - r) - 2))
        x1 = int(np.ceil(np.max(uv[:, 0] + r) + 2))
        y0 = int(np.floor(np.min(uv[:, 1] - r) - 2))
        y1 = int(np.ceil(np.max(uv[:, 1] + r) + 2))
        if x1 < 0 or y1 < 0 or x0 >= w or y0 >= h or not np.all(np.isfinite(uv)):
            return None
        x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w - 1), min(y1, h - 1)
        s = 4
        ys = y0 + (np.arange((y1 - y0 + 1) * s) + 0.5) / s - 0.5
        xs = x0 + (np.arange((x1 - x0 + 1) * s) + 0.5) / s - 0.5
        cover = np.zeros((len(ys), len(xs)))
        for (u, v), rr in zip(uv, r, strict=True):
            cover += ((xs[None, :] - u) ** 2 + (ys[:, None] - v) ** 2) <= rr * rr
        cover /= len(uv)
        a = cover.reshape(y1 - y0 + 1, s, x1 - x0 + 1, s).mean(axis=(1, 3))[..., None]
        roi = img[y0:y1 + 1, x0:x1 + 1]
        img[y0:y1 + 1, x0:x1 + 1] = (1 - a) * roi + a * colour[None, None, :]
        return (slice(y0, y1 + 1), slice(x0, x1 + 1)), a

    def _exposure(self, name: str, i: int) -> tuple[float, float]:
        """Shutter time and noise scale of camera ``name`` at frame ``i``."""
        e = self.exposures_s[name]
        change = self.exposure_changes.get(name)
        if change is not None and i >= change[0]:
            return change[1], float(np.sqrt(e / change[1]))
        return e, 1.0

    def frames(self) -> Iterator[tuple[dict[str, np.ndarray], RallyFrameTruth]]:
        """Yield ``({camera: BGR uint8 frame}, truth)`` for every frame."""
        offsets = (np.arange(self.blur_steps) + 0.5) / self.blur_steps - 0.5
        span = (self.shot.t_start, self.shot.t_end)
        for i in range(self.n_frames):
            t = self.shot.t_start + i / self.fps  # mid-exposure; frame i is at i / fps
            Xmid = self.shot.positions(np.array([t]))[0]
            out, uvs, vis, occ = {}, {}, {}, {}
            for pc in self.rig.cameras:
                tc = t - self.offsets_frames[pc.name] / self.fps   # this camera's instant
                exposure, gain = self._exposure(pc.name, i)
                ts = np.clip(tc + offsets * exposure, *span)
                X = self.shot.positions(ts)
                img = self.background[pc.name].copy()
                front = None
                if self.distractors:
                    front = self._distract(img, pc, i, X.mean(axis=0))
                uv, r = self._project(pc, X)
                drawn = self._draw_disc(img, uv, r, BALL_BGR)
                uvm, _ = self._project(
                    pc, self.shot.positions(np.array([np.clip(tc, *span)])))
                covered = False
                if self.occlusion:
                    covered = self._occlude(img, pc, X.mean(axis=0), drawn, uvm[0], front)
                if self.noise_std > 0 and img.shape == self._noise[0].shape:
                    noise = self._noise[(i + len(out)) % len(self._noise)]
                    img += noise if gain == 1.0 else gain * noise
                out[pc.name] = np.clip(img, 0, 255).astype(np.uint8)
                uvs[pc.name] = uvm[0]
                w, h = pc.camera.image_size
                vis[pc.name] = bool(0 <= uvm[0, 0] < w and 0 <= uvm[0, 1] < h)
                occ[pc.name] = covered
            yield out, RallyFrameTruth(i, t, Xmid, uvs, vis, occ)

    def idle_frames(self, first: int, count: int) -> Iterator[dict[str, np.ndarray]]:
        """Frames ``first`` to ``first + count - 1`` of the same scene without the ball in
        view (the court between two rallies, before ``first`` = 0 or after the last frame
        of :meth:`frames`): the players and the spare ball as in the rally, the noise and
        the exposures as at those frames. Yields ``{camera: BGR uint8 frame}``."""
        far = np.array([0.0, 0.0, -1e6])     # a ball no camera sees
        for i in range(first, first + count):
            out = {}
            for pc in self.rig.cameras:
                _, gain = self._exposure(pc.name, max(i, 0))
                img = self.background[pc.name].copy()
                if self.distractors:
                    self._distract(img, pc, i, far)
                if self.noise_std > 0 and img.shape == self._noise[0].shape:
                    noise = self._noise[(i + len(out)) % len(self._noise)]
                    img += noise if gain == 1.0 else gain * noise
                out[pc.name] = np.clip(img, 0, 255).astype(np.uint8)
            yield out

    def _occlude(self, img: np.ndarray, pc: PosedCamera, X: np.ndarray,
                 drawn: tuple[tuple[slice, slice], np.ndarray] | None, centre: np.ndarray,
                 front: np.ndarray | None) -> bool:
        """Draw the net and the players nearer the camera than the ball ``X`` over the
        ball ``drawn`` (its region and coverage, :meth:`_draw_disc`); whether its centre is
        covered. The background already holds the net, so the net covers only the ball's
        share of each pixel: ``(1 - a) bg + a ((1 - alpha) ball + alpha net)``."""
        if drawn is None:
            return False
        roi, a = drawn
        h, w = img.shape[:2]
        cu = int(np.clip(round(centre[0]), 0, w - 1))
        cv = int(np.clip(round(centre[1]), 0, h - 1))
        covered = False
        if np.sign(X[0]) != np.sign(pc.centre_world[0]):       # beyond the net
            alpha, colour = self._net[pc.name]
            img[roi] += a * alpha[roi] * (colour[roi] - BALL_BGR[None, None, :])
            covered = bool(alpha[cv, cu, 0] >= 0.75)
        if front is not None:
            m = front[roi] > 0
            img[roi][m] = PLAYER_BGR
            covered = covered or bool(front[cv, cu] > 0)
        return covered

    def write(self, folder, *, progress=None) -> int:
        """Write the frames as image folders (``<folder>/<camera>/00000.png`` ...) and the
        ground truth (every frame's ball centre, every bounce) as ``ground_truth.json``;
        returns the number of frames."""
        from pathlib import Path

        from ..files.json_writing import write_json

        root = Path(folder)
        for pc in self.rig.cameras:
            (root / pc.name).mkdir(parents=True, exist_ok=True)
        truth = []
        for frames, tr in self.frames():
            for name, img in frames.items():
                cv2.imwrite(str(root / name / f"{tr.frame:05d}.png"), img)
            truth.append({"frame": tr.frame, "t": tr.t, "xyz": [float(v) for v in tr.xyz],
                          "uv": {k: [float(x) for x in v] for k, v in tr.uv.items()}})
            if progress is not None and tr.frame % 50 == 0:
                progress(tr.frame / max(self.n_frames, 1), f"rendering frame {tr.frame}")
        write_json(root / "ground_truth.json", {
            "format": "courtside.synthetic-rally/1", "fps": self.fps, "frames": truth,
            "bounces": [{"t": b.t, "xy": [float(v) for v in b.xy],
                         "v_in": [float(v) for v in b.v_in]} for b in self.shot.bounces]})
        return len(truth)

    def _distract(self, img: np.ndarray, pc: PosedCamera, i: int, ball: np.ndarray
                  ) -> np.ndarray | None:
        """Draw the distractors; with :attr:`occlusion`, the mask (h, w) of the players
        nearer the camera than ``ball``, to draw over it (else None)."""
        # a player: a tall dark blob moving along the baseline
        y = -3.0 + 6.0 * ((i / max(self.n_frames, 1)) % 1.0)
        bodies = [np.array([-13.0, y, 0.9])]
        if self.occlusion:
            bodies.append(self._receiver)   # beside the end of the flight
        front = None
        depth_ball = float((pc.R_cam_world @ ball + pc.t_cam_world)[2])
        for body in bodies:
            uv, r = self._project(pc, body[None])
            if not np.all(np.isfinite(uv)) or r[0] <= 0:
                continue
            axes = (max(int(r[0] * 7), 3), max(int(r[0] * 26), 6))
            centre = (int(uv[0, 0]), int(uv[0, 1]))
            depth = float((pc.R_cam_world @ body + pc.t_cam_world)[2])
            if self.occlusion and depth < depth_ball:
                if front is None:
                    front = np.zeros(img.shape[:2], np.uint8)
                cv2.ellipse(front, centre, axes, 0, 0, 360, 255, -1)
            cv2.ellipse(img, centre, axes, 0, 0, 360, PLAYER_BGR, -1, cv2.LINE_AA)
        # a spare ball lying by the net post: ball-coloured, never moving
        uv, r = self._project(pc, np.array([[-0.5, NET_POST_Y_M + 0.4, BALL_RADIUS]]))
        self._draw_disc(img, uv, r, BALL_BGR)
        return front
