"""Tennis-ball detection in one camera's frames, streamed one frame at a time.

Two stages keep it fast enough for 1280x720 frames at 340 fps on one core:

1. **Motion**, on a copy downscaled ``downscale`` times (320x180 for the default 4): the
   absolute difference to a running-average background (``cv2.accumulateWeighted``),
   largest over the three colour channels (grey levels alone barely separate a yellow
   ball from a white line; the blue channel does), is thresholded and dilated, and the
   bounding boxes of its outer contours give regions of interest.
   Anything that does not move (a ball lying on the court, the lines, a still player) is
   absorbed into the background and never reaches the second stage.
   With ``full_search_every`` above 1, only one frame in that many is searched whole; the
   frames in between search windows round the last frames' candidates, each moved on by its
   own velocity (:meth:`BallDetector._windows`), which skips the downscaling of the whole
   frame, most of a frame's cost (live calling, where two cameras share a machine in real
   time). A ball entering the view, or reappearing far from where it was hidden, is then
   found at the next whole search.
2. **Colour and shape**, at full resolution but only inside those regions: an HSV gate for
   optic yellow, connected components gated by size, circularity ``4 pi A / P^2`` (relaxed
   for motion-blurred streaks, whose minor axis must fit the radius range instead) and the
   fraction of the blob that moved. The sub-pixel centre comes from each pixel's coverage
   by the ball, over the blob grown by two pixels, read against the same pixels a few
   frames earlier, when the ball was elsewhere (:func:`_temporal_centroid`), or where no
   such frame is at hand, against the colours of a ring round the blob
   (:func:`_coverage_centroid`). The coverage's centroid is unbiased (partially covered
   edge pixels weigh in proportion to their coverage; for a streak it is the mid-exposure
   position) and starts a fit of a motion-blurred disc to the coverage map
   (:mod:`~.ball_template`, with ``subpixel="template"``), which weighs the edge pixels,
   where the position shows: on the tracking benchmark's rendered rallies it halves the
   centre's error losslessly and takes a third off it on H.264. On frames whose colour is
   at half resolution (:mod:`~.colour_resolution`) the coverage read against an earlier
   frame weighs the colour difference's chroma by ``reduced_chroma_weight`` against its
   luma: the codec's chroma is coarser, and its errors are most of a centre's there.

Several candidates per frame are kept, best first; choosing among them is the job of the
stereo association and the trajectory fit. Pixel (0, 0) is the centre of the top-left
pixel (OpenCV); coordinates are distorted full-resolution pixels.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import cv2
import numpy as np

from ..errors import CourtsideError, ImageError
from . import colour_resolution
from .ball_template import fit_ball_centre

_KERNEL3 = np.ones((3, 3), np.uint8)
_GROW = 2   # pixels by which a blob is grown for the weighted centroid
_RING = 4   # and the ring beyond that which shows the background round it
_HISTORY = 6   # frames kept for the temporal background (the last one 6 frames back)
_MIN_GAP = 2   # the background frame is at least this many frames before
_RING_RMS_MAX = 6.0   # grey levels: a background frame whose ring differs more is not used
_COLOUR_EVERY = 64    # frames between two measurements of the colour's resolution
_COLOUR_KEPT = 32     # the measurements kept (the latest)
_WINDOW_PX = 24       # a window's half-size beyond the candidate's own extent and motion
_WINDOW_FROM = 3      # the last frames whose candidates open windows
_MAX_STEP_PX = 80     # a candidate moving further in a frame is not taken for the same
_BGR_TO_YCBCR = np.array([[0.114, 0.587, 0.299],      # ITU-R BT.601, from B, G, R
                          [0.5, -0.331264, -0.168736],
                          [-0.081312, -0.418688, 0.5]])
SUBPIXEL_METHODS = ("template", "centroid")


class FrameError(ImageError):
    """A frame handed to the detector has the wrong type, shape or size."""


@dataclass(frozen=True)
class DetectorConfig:
    """Settings of :class:`BallDetector`.

    Attributes
    ----------
    hue_range : (int, int)
        Ball hue in OpenCV's 0-180 scale. Optic yellow is ~30-35; 25-45 tolerates white
        balance errors while excluding skin and clay (hue < 20) and green courts (> 50).
    min_saturation, min_value : int
        HSV gate floors (0-255): a washed-out or dark yellow is not the ball. White lines
        fail the saturation floor, shadows the value floor.
    min_radius_px, max_radius_px : float
        Expected ball radius at full resolution (for a streak: its half-width).
    min_circularity : float
        Minimum ``4 pi A / P^2`` (perimeter corrected by half a pixel) of a round blob.
    max_elongation : float
        Longest accepted streak, major / minor axis.
    min_fill : float
        A streak's area over that of its moment ellipse: rejects ragged shapes.
    diff_threshold : int
        Difference in any colour channel, grey levels, to the background that counts as motion.
    downscale : int
        Reduction of the motion stage (2 or 4: 640x360 or 320x180 for 1280x720).
    background_alpha : float
        Weight of a new frame in the running background (0.05: time constant ~20 frames).
    min_motion_fraction : float
        Fraction of a blob's downscaled footprint that must have moved.
    yellowness_ref : float
        ``min(R, G) - B`` of a well-lit ball, for the colour part of the score.
    max_candidates : int
        Candidates kept per frame.
    max_regions : int
        Motion regions examined per frame (smallest first), bounding the cost of a frame
        in which much moves (a camera bump).
    full_search_every : int
        One frame in this many is searched whole (1: every frame); the others only in
        windows round the last frames' candidates (see the module). Where the ball is found
        in both, it is the same blob; the windows miss new objects until the next whole
        search (a ball entering the view: up to ``full_search_every - 1`` frames). Frames
        whose width or height is not a multiple of ``downscale`` are all searched whole.
    subpixel : {"template", "centroid"}
        How the sub-pixel centre is read from the coverage: a fitted motion-blurred disc
        (:mod:`~.ball_template`), or the coverage's centroid alone (0.3-0.5 ms a ball
        cheaper, with up to twice the error).
    reduced_chroma_weight : float
        On frames whose colour is at half resolution, the weight of the chroma (BT.601 Cb,
        Cr) against the luma in the coverage read against an earlier frame (1: the colour
        difference as it is, in B, G, R). Full-resolution colour is always read in B, G, R.
    """

    hue_range: tuple[int, int] = (25, 45)
    min_saturation: int = 80
    min_value: int = 90
    min_radius_px: float = 2.0
    max_radius_px: float = 12.0
    min_circularity: float = 0.6
    max_elongation: float = 6.0
    min_fill: float = 0.65
    diff_threshold: int = 18
    downscale: int = 4
    background_alpha: float = 0.05
    min_motion_fraction: float = 0.2
    yellowness_ref: float = 100.0
    max_candidates: int = 8
    max_regions: int = 32
    full_search_every: int = 1
    subpixel: Literal["template", "centroid"] = "template"
    reduced_chroma_weight: float = 0.5

    def __post_init__(self) -> None:
        if self.subpixel not in SUBPIXEL_METHODS:
            raise CourtsideError(f"subpixel {self.subpixel!r} must be one of "
                                 f"{', '.join(SUBPIXEL_METHODS)}")
        if not 0.0 < self.reduced_chroma_weight <= 1.0:
            raise CourtsideError(f"reduced_chroma_weight {self.reduced_chroma_weight} must be "
                                 "in (0, 1]")
        h0, h1 = self.hue_range
        if not 0 <= h0 <= h1 <= 180:
            raise CourtsideError(f"hue_range {self.hue_range} must satisfy 0 <= lo <= hi "
                                 "<= 180 (OpenCV hue scale)")
        if not 0 < self.min_radius_px <= self.max_radius_px:
            raise CourtsideError(f"radius range ({self.min_radius_px}, {self.max_radius_px})"
                                 " must be positive and increasing")
        if int(self.downscale) != self.downscale or self.downscale < 1:
            raise CourtsideError(f"downscale {self.downscale} must be a positive integer")
        if not 0 < self.background_alpha <= 1:
            raise CourtsideError(f"background_alpha {self.background_alpha} must be in (0, 1]")
        if self.max_candidates < 1 or self.max_regions < 1:
            raise CourtsideError("max_candidates and max_regions must be at least 1")
        if int(self.full_search_every) != self.full_search_every or self.full_search_every < 1:
            raise CourtsideError(f"full_search_every {self.full_search_every} must be a "
                                 "positive integer (1: search every frame whole)")


@dataclass(frozen=True)
class Candidate:
    """One ball candidate in one frame.

    Attributes
    ----------
    u, v : float
        Sub-pixel centre, full-resolution distorted pixels, (0, 0) at the centre of the
        top-left pixel.
    radius_px : float
        Ball radius (for a streak: half its width).
    score : float
        0..1, the product of colour strength, shape (circularity or streak fill), size fit
        and the fraction of the blob that moved.
    area_px : int
        Pixels passing the colour gate.
    elongation : float
        Major over minor axis of the blob's moment ellipse (1 for a round ball, larger for
        a motion-blur streak).
    angle_rad : float
        Direction of the major axis (the blur direction), from the +u axis towards +v, in
        (-pi/2, pi/2].
    frame_index : int
        The frame it was found in.
    """

    u: float
    v: float
    radius_px: float
    score: float
    area_px: int
    elongation: float
    angle_rad: float
    frame_index: int


class BallDetector:
    """Streaming tennis-ball detector for one camera; memory stays constant.

    It holds one downscaled background image (and scratch buffers of that size) and copies
    of the last six frames at full resolution with their candidates, for the temporal
    background of the sub-pixel centre, in buffers it reuses. The first frame after
    construction, :meth:`reset` or a backwards jump of ``frame_index`` only initializes the
    background and yields no candidates.

    Parameters
    ----------
    config : DetectorConfig
    image_size : (width, height)
        Size of every frame, full resolution.
    frames_kept : bool
        The caller never writes into a frame once it has passed it (each frame is an array
        of its own, as ``cv2.VideoCapture.read`` returns them): the last frames are then
        kept by reference, not copied. A copy is a third of a frame's memory traffic, which
        is what limits two cameras at 340 fps on one machine. Off by default, for callers
        that reuse one buffer.
    """

    def __init__(self, config: DetectorConfig | None = None, *,
                 image_size: tuple[int, int], frames_kept: bool = False) -> None:
        self.config = config if config is not None else DetectorConfig()
        self.frames_kept = bool(frames_kept)
        w, h = (int(x) for x in image_size)
        if w < 16 or h < 16:
            raise CourtsideError(f"image_size {image_size} is too small (width, height)")
        self.image_size = (w, h)
        f = int(self.config.downscale)
        self._small_size = (max(w // f, 1), max(h // f, 1))
        self._sx = w / self._small_size[0]
        self._sy = h / self._small_size[1]
        self._halvings = f.bit_length() - 1 if f & (f - 1) == 0 else -1
        # windows are downscaled block for block as the whole frame is only when its size is
        # a multiple of the factor; otherwise every frame is searched whole
        self._windowed = self.config.full_search_every > 1 and w % f == 0 and h % f == 0
        self._background: np.ndarray | None = None
        self._last_index: int | None = None
        # the last frames at full resolution (copies, in preallocated buffers) with their
        # candidates, for the temporal background of the sub-pixel centre
        self._history: deque[tuple[int, np.ndarray, list[Candidate] | None]] = deque()
        self._spare: list[np.ndarray] = []
        # the last frames' candidates, for the windows between whole searches
        self._recent: deque[tuple[int, list[Candidate]]] = deque(maxlen=_WINDOW_FROM)
        self._since_full = 0      # frames since the last whole search
        self._background_age = 0  # frames since the background was last updated
        self._seen = 0
        self._colour: deque[float] = deque(maxlen=_COLOUR_KEPT)
        self._full_colour: bool | None = None     # from _colour, renewed as it grows
        c = self.config
        self._hsv_lo = np.array([c.hue_range[0], c.min_saturation, c.min_value], np.uint8)
        self._hsv_hi = np.array([c.hue_range[1], 255, 255], np.uint8)
        self._pad = math.ceil(c.max_radius_px) + 2 + _GROW
        self._template = c.subpixel == "template"

    @property
    def full_colour(self) -> bool | None:
        """Whether the frames seen carry their colour at full resolution (lossless frames
        of a three-colour sensor), not at half (4:2:0 video, demosaiced Bayer frames):
        :mod:`~.colour_resolution`, on every 64th frame. None before any colour was seen."""
        return self._full_colour

    def reset(self) -> None:
        """Forget the background (after a cut or a seek)."""
        self._background = None
        self._last_index = None
        self._recent.clear()
        while self._history:
            old = self._history.popleft()[1]
            if not self.frames_kept:
                self._spare.append(old)

    def _remember(self, frame: np.ndarray, frame_index: int,
                  found: list[Candidate] | None) -> None:
        if found is not None:
            self._recent.append((frame_index, found))
        if len(self._history) >= _HISTORY:
            old = self._history.popleft()[1]
            if not self.frames_kept:
                self._spare.append(old)
        if self.frames_kept:
            self._history.append((frame_index, frame, found))
            return
        buf = self._spare.pop() if self._spare else np.empty_like(frame)
        np.copyto(buf, frame)
        self._history.append((frame_index, buf, found))

    def _background_frames(self, frame_index: int, u: float, v: float,
                           clearance: float) -> Iterator[np.ndarray]:
        """Recent earlier frames, newest first, searched without a candidate within
        ``clearance`` pixels of ``(u, v)`` (a frame searched in windows only is taken as
        clear elsewhere: :func:`_temporal_centroid` refuses a background window holding any
        of the ball's colour)."""
        for j, img, cands in reversed(self._history):
            if not _MIN_GAP <= frame_index - j <= 2 * _HISTORY or cands is None:
                continue
            if all((q.u - u) ** 2 + (q.v - v) ** 2 > (clearance + q.radius_px
                                                      * q.elongation) ** 2 for q in cands):
                yield img

    # -- stage 1 -----------------------------------------------------------------------
    def _downscaled(self, frame: np.ndarray, size: tuple[int, int] | None = None
                    ) -> np.ndarray:
        # Area averaging, by halvings when the factor is a power of two (3x faster than
        # OpenCV's general area path). Bilinear would be 3x faster again, but it samples
        # only the central 2x2 pixels of each block, and balls of 2-3 px radius slip
        # between the samples (recall 98.4% against 99.7% on rendered rallies).
        size = self._small_size if size is None else size
        g = frame
        if self._halvings >= 0:
            for _ in range(self._halvings):
                g = cv2.resize(g, (g.shape[1] // 2, g.shape[0] // 2),
                               interpolation=cv2.INTER_AREA)
            if (g.shape[1], g.shape[0]) == size:
                return g
        return cv2.resize(g, size, interpolation=cv2.INTER_AREA)

    def _moving_regions(self, small: np.ndarray, at: tuple[int, int]
                        ) -> tuple[np.ndarray, np.ndarray]:
        """What moved in ``small``, the downscaled frame or a window of it whose top-left
        corner is ``at`` (downscaled pixels): the bounding boxes of its moving regions,
        shape (R, 4) ``(x, y, w, h)`` in downscaled pixels of the whole frame, and its
        motion mask (255 where it moved), shape of ``small``."""
        x, y = at
        h, w = small.shape[:2]
        background = self._background[y:y + h, x:x + w]
        db, dg, dr = cv2.split(cv2.absdiff(small, cv2.convertScaleAbs(background)))
        diff = cv2.max(cv2.max(db, dg), dr)
        _, moving = cv2.threshold(diff, self.config.diff_threshold, 255, cv2.THRESH_BINARY)
        grown = cv2.dilate(moving, _KERNEL3)
        # bounding boxes of the moving regions (contours: ~20x cheaper than labelling)
        contours, _ = cv2.findContours(grown, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        regions = np.array([cv2.boundingRect(ct) for ct in contours], int).reshape(-1, 4)
        regions[:, :2] += (x, y)
        return regions, moving

    def _windows(self, frame_index: int) -> list[tuple[int, int, int, int]]:
        """Where to search a frame between whole searches: round each candidate of the last
        :data:`_WINDOW_FROM` frames, moved on to ``frame_index`` by its velocity (from the
        nearest candidate of an earlier frame, when one lies within a plausible step),
        ``(x0, y0, x1, y1)`` in downscaled pixels, overlapping windows merged."""
        f = self._sx, self._sy
        sw, sh = self._small_size
        boxes: list[list[int]] = []
        recent = list(self._recent)
        for k, (j, cands) in enumerate(recent):
            earlier = [(i, q) for i, cs in recent[:k] for q in cs]
            for q in cands:
                vel, speed = np.zeros(2), float(_MAX_STEP_PX)   # unknown: as fast as any
                if earlier:
                    i, p = min(earlier, key=lambda e: (e[1].u - q.u) ** 2 + (e[1].v - q.v) ** 2
                               + 1e-6 * (j - e[0]))
                    step = np.array([q.u - p.u, q.v - p.v]) / (j - i)
                    if float(np.hypot(*step)) <= _MAX_STEP_PX:
                        vel, speed = step, 2.0 * float(np.hypot(*step))
                ahead = frame_index - j
                centre = np.array([q.u, q.v]) + ahead * vel
                half = _WINDOW_PX + ahead * speed + q.radius_px * q.elongation
                x0 = max(int((centre[0] - half) // f[0]), 0)
                y0 = max(int((centre[1] - half) // f[1]), 0)
                x1 = min(math.ceil((centre[0] + half) / f[0]), sw)
                y1 = min(math.ceil((centre[1] + half) / f[1]), sh)
                if x1 > x0 and y1 > y0:
                    boxes.append([x0, y0, x1, y1])
        merged = sorted(boxes)
        while True:       # until no two overlap (a merged window may reach another)
            out: list[list[int]] = []
            for b in merged:
                for m in out:
                    if b[0] <= m[2] and m[0] <= b[2] and b[1] <= m[3] and m[1] <= b[3]:
                        m[:] = [min(m[0], b[0]), min(m[1], b[1]), max(m[2], b[2]),
                                max(m[3], b[3])]
                        break
                else:
                    out.append(b)
            if len(out) == len(merged):
                return [(x0, y0, x1, y1) for x0, y0, x1, y1 in out]
            merged = out

    def _moving_in_windows(self, frame: np.ndarray, windows: list[tuple[int, int, int, int]]
                           ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_moving_regions` of the windows only (downscaled pixels): each window of
        the frame is downscaled as the whole frame is (the same pixels, block for block),
        and the motion mask is 0 outside them."""
        sw, sh = self._small_size
        moving = np.zeros((sh, sw), np.uint8)
        found = [np.zeros((0, 4), int)]
        fx, fy = round(self._sx), round(self._sy)
        for x0, y0, x1, y1 in windows:
            crop = frame[y0 * fy:y1 * fy, x0 * fx:x1 * fx]
            regions, mask = self._moving_regions(self._downscaled(crop, (x1 - x0, y1 - y0)),
                                                 (x0, y0))
            moving[y0:y1, x0:x1] = mask
            found.append(regions)
        return np.concatenate(found), moving

    def _check(self, frame: np.ndarray) -> None:
        w, h = self.image_size
        if not isinstance(frame, np.ndarray):
            raise FrameError(f"a frame must be a numpy array, got {type(frame).__name__}")
        if frame.dtype != np.uint8:
            raise FrameError(f"a frame must be uint8 BGR, got dtype {frame.dtype}; convert "
                             "it with cv2.convertScaleAbs or read it with cv2")
        if frame.shape != (h, w, 3):
            raise FrameError(f"a frame must have shape ({h}, {w}, 3) (BGR, {w}x{h}), got "
                             f"{frame.shape}")

    # -- stage 2 -----------------------------------------------------------------------
    def detect(self, frame_bgr: np.ndarray, frame_index: int) -> list[Candidate]:
        """Find ball candidates in one frame.

        Parameters
        ----------
        frame_bgr : ndarray, shape (height, width, 3), uint8
            The frame as ``cv2.VideoCapture`` delivers it.
        frame_index : int
            Its index in the stream; a backwards jump resets the background.

        Returns
        -------
        list of Candidate
            At most ``max_candidates``, sorted by score, best first.

        Raises
        ------
        FrameError
            The frame is not a uint8 BGR array of the configured size.
        """
        self._check(frame_bgr)
        c = self.config
        frame_index = int(frame_index)
        if self._last_index is not None and frame_index <= self._last_index:
            self.reset()
        if self._seen % _COLOUR_EVERY == 0:
            self._colour.append(colour_resolution.chroma_detail(frame_bgr))
            self._full_colour = colour_resolution.full_colour(self._colour)
        self._seen += 1
        whole = (self._background is None or not self._windowed
                 or frame_index - self._last_index != 1
                 or self._since_full >= c.full_search_every - 1)
        self._last_index = frame_index
        if whole:
            self._since_full = 0
            small = self._downscaled(frame_bgr)
            if self._background is None:
                self._background = small.astype(np.float32)
                self._background_age = 0
                self._since_full = c.full_search_every   # nothing to window: search whole
                self._remember(frame_bgr, frame_index, None)     # not searched
                return []
            regions, moving = self._moving_regions(small, (0, 0))
            # the background is updated on whole searches only: as often as every frame
            # with the weight of the frames since
            age = self._background_age + 1
            alpha = c.background_alpha if age == 1 else 1.0 - (1.0 - c.background_alpha) ** age
            cv2.accumulateWeighted(small, self._background, alpha)
            self._background_age = 0
        else:
            self._since_full += 1
            self._background_age += 1
            regions, moving = self._moving_in_windows(frame_bgr, self._windows(frame_index))
        if not len(regions):
            self._remember(frame_bgr, frame_index, [])
            return []
        if len(regions) > c.max_regions:
            regions = regions[np.argsort(regions[:, 2] * regions[:, 3])[: c.max_regions]]
        w, h = self.image_size
        found: list[Candidate] = []
        for lx, ly, lw, lh in regions.tolist():
            x0 = max(int(lx * self._sx) - self._pad, 0)
            y0 = max(int(ly * self._sy) - self._pad, 0)
            x1 = min(math.ceil((lx + lw) * self._sx) + self._pad, w)
            y1 = min(math.ceil((ly + lh) * self._sy) + self._pad, h)
            found.extend(self._blobs_in(frame_bgr, x0, y0, x1, y1, moving, frame_index))
        kept = _best_distinct(found, c.max_candidates)
        self._remember(frame_bgr, frame_index, found)
        return kept

    def _blobs_in(self, frame: np.ndarray, x0: int, y0: int, x1: int, y1: int,
                  moving: np.ndarray, frame_index: int) -> list[Candidate]:
        c = self.config
        roi = frame[y0:y1, x0:x1]
        mask = cv2.inRange(cv2.cvtColor(roi, cv2.COLOR_BGR2HSV), self._hsv_lo, self._hsv_hi)
        if not cv2.countNonZero(mask):     # most regions (players, shadows): 10x cheaper
            return []
        n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if n <= 1:
            return []
        rmin, rmax = c.min_radius_px, c.max_radius_px
        min_area = 0.5 * math.pi * rmin * rmin
        max_area = math.pi * rmax * rmax * c.max_elongation
        keep = [k for k in range(1, n) if min_area <= stats[k, cv2.CC_STAT_AREA] <= max_area]
        if not keep:
            return []
        b, g, r = cv2.split(roi)
        yellow = cv2.subtract(cv2.min(g, r), b)
        basis = _reduced_colour_basis(c.reduced_chroma_weight) \
            if self._full_colour is False else None
        out = []
        for k in keep:
            bx, by, bw, bh, area = (int(s) for s in stats[k])
            comp = (labels[by:by + bh, bx:bx + bw] == k).astype(np.uint8)
            m = cv2.moments(comp, binaryImage=True)
            mu20, mu02, mu11 = m["mu20"] / area, m["mu02"] / area, m["mu11"] / area
            half = 0.5 * (mu20 + mu02)
            dev = math.sqrt(max(0.25 * (mu20 - mu02) ** 2 + mu11 * mu11, 0.0))
            major = 2.0 * math.sqrt(max(half + dev, 1e-12))
            minor = 2.0 * math.sqrt(max(half - dev, 1.0 / 12.0))
            elongation = major / minor
            contours, _ = cv2.findContours(comp, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
            perim = sum(cv2.arcLength(ct, True) for ct in contours) + math.pi
            circularity = min(1.0, 4.0 * math.pi * area / (perim * perim))
            if circularity >= c.min_circularity:
                radius = math.sqrt(area / math.pi)
                shape = circularity
            elif elongation > 1.3 and elongation <= c.max_elongation:
                fill = area / (math.pi * major * minor)
                if fill < c.min_fill:
                    continue
                radius = minor
                shape = min(1.0, fill)
            else:
                continue
            if not 0.75 * rmin <= radius <= 1.25 * rmax:
                continue
            # motion: fraction of the blob's downscaled footprint that moved
            gx0, gy0 = x0 + bx, y0 + by
            lx0, ly0 = int(gx0 / self._sx), int(gy0 / self._sy)
            lx1 = max(math.ceil((gx0 + bw) / self._sx), lx0 + 1)
            ly1 = max(math.ceil((gy0 + bh) / self._sy), ly0 + 1)
            foot = moving[ly0:ly1, lx0:lx1]
            motion = cv2.countNonZero(foot) / max(foot.size, 1)
            if motion < c.min_motion_fraction:
                continue
            # sub-pixel centre: yellowness-weighted centroid over the blob grown by _GROW px
            # (a window of the whole frame, wider than the blob by the ring that shows the
            # background round it)
            fh, fw = frame.shape[:2]
            pad = _GROW + _RING
            fx0, fy0 = max(x0 + bx - pad, 0), max(y0 + by - pad, 0)
            fx1, fy1 = min(x0 + bx + bw + pad, fw), min(y0 + by + bh + pad, fh)
            core_mask = np.zeros((fy1 - fy0, fx1 - fx0), bool)
            core_mask[y0 + by - fy0:y0 + by + bh - fy0, x0 + bx - fx0:x0 + bx + bw - fx0] = \
                labels[by:by + bh, bx:bx + bw] == k
            win_mask = cv2.dilate(core_mask.astype(np.uint8), _KERNEL3, iterations=_GROW)
            win = frame[fy0:fy1, fx0:fx1]
            centre = None
            clearance = 0.5 * math.hypot(fx1 - fx0, fy1 - fy0)
            for bg in self._background_frames(frame_index, 0.5 * (fx0 + fx1 - 1),
                                             0.5 * (fy0 + fy1 - 1), clearance):
                centre = _temporal_centroid(win, bg[fy0:fy1, fx0:fx1], core_mask, win_mask,
                                            self._hsv_lo, self._hsv_hi, basis,
                                            self._template)
                if centre is not None:
                    break
            if centre is None:
                wb, wg, wr = cv2.split(win)
                centre = _coverage_centroid(win, core_mask, win_mask,
                                            cv2.subtract(cv2.min(wg, wr), wb),
                                            self._template)
            if centre is None:
                continue
            u, v = fx0 + centre[0], fy0 + centre[1]
            colour = min(1.0, cv2.mean(yellow[by:by + bh, bx:bx + bw], mask=comp)[0]
                         / c.yellowness_ref)
            size = 1.0 if rmin <= radius <= rmax else 0.5
            score = colour * shape * size * min(1.0, motion / 0.5)
            angle = 0.5 * math.atan2(2.0 * mu11, mu20 - mu02)
            out.append(Candidate(u=float(u), v=float(v), radius_px=float(radius),
                                 score=float(score), area_px=area,
                                 elongation=float(elongation), angle_rad=float(angle),
                                 frame_index=frame_index))
        return out


def _temporal_centroid(win: np.ndarray, background: np.ndarray, core: np.ndarray,
                       grown: np.ndarray, hsv_lo: np.ndarray, hsv_hi: np.ndarray,
                       colour_basis: np.ndarray | None = None, template: bool = False
                       ) -> tuple[float, float] | None:
    """The ball's sub-pixel centre, its coverage read against an earlier frame.

    A pixel the ball covers by a fraction ``a`` has the colour ``c = a ball + (1 - a) b``,
    where ``b`` is the same pixel without the ball: the same window of a frame taken a few
    frames earlier, when the ball was elsewhere. Then ``a = (c - b) . (ball - b) / |ball -
    b|^2`` pixel by pixel, whatever lies beneath: court, a line, its blurred edges, the net's
    mesh. A ring round the blob cannot say which of two background colours a pixel under
    the ball has, and on compressed video (colour at half resolution, in blocks) reading it
    from the ring biases the centre by a few tenths of a pixel beside a line, the same way
    frame after frame.

    Parameters
    ----------
    win, background : ndarray, shape (h, w, 3), uint8
        BGR windows round the blob, now and in the earlier frame.
    core, grown : ndarray, shape (h, w)
        The blob, and the blob grown by a few pixels (the weighted region).
    hsv_lo, hsv_hi : ndarray, shape (3,), uint8
        The ball's colour gate.
    colour_basis : ndarray, shape (3, 3), or None
        The colour basis the coverage is read in, from B, G, R (colour at half resolution:
        BT.601 luma and chroma, the chroma scaled down); None reads B, G, R.
    template : bool
        Refine the coverage's centroid by a fit of a motion-blurred disc.

    Returns
    -------
    centre : (float, float) or None
        ``(u, v)`` in window pixels, or None when the earlier frame cannot serve: the ball's
        colour is in its weighted region, or the ring round it has changed (a shadow, a
        player, a camera move), or nothing weighs.
    """
    grown_b = grown.astype(bool)
    ring = ~grown_b
    if np.count_nonzero(ring) < 8 or not np.any(core):
        return None
    gate = cv2.inRange(cv2.cvtColor(background, cv2.COLOR_BGR2HSV), hsv_lo, hsv_hi)
    if cv2.countNonZero(cv2.bitwise_and(gate, gate, mask=grown)):
        return None
    c = win.reshape(-1, 3).astype(np.float64)
    b = background.reshape(-1, 3).astype(np.float64)
    d = c - b
    ring_f = ring.ravel()
    level = d[ring_f].mean(axis=0)        # a change of light or exposure over the window
    d -= level
    b += level
    # The earlier frame must show the ring as it is now: within a few grey levels, or (with
    # noisy frames) at least far better than one flat colour does.
    change = float(np.sqrt(np.mean(d[ring_f] ** 2)))
    spread = float(np.sqrt(np.mean((c[ring_f] - c[ring_f].mean(axis=0)) ** 2)))
    if change > _RING_RMS_MAX and change > 0.5 * spread:
        return None
    inside = core.ravel().astype(bool)
    dd = np.einsum("ij,ij->i", d, d)
    strong = inside & (dd >= np.percentile(dd[inside], 75))
    e = c[strong].mean(axis=0) - b
    ee = np.einsum("ij,ij->i", e, e)
    if float(np.median(ee[inside])) < 100.0:     # the ball hardly differs from beneath
        return None
    if colour_basis is not None:
        d, e = d @ colour_basis.T, e @ colour_basis.T
        ee = np.einsum("ij,ij->i", e, e)
    a = np.einsum("ij,ij->i", d, e) / np.maximum(ee, 1.0) * grown_b.ravel()
    return _centre(a, grown_b, template)


@lru_cache(maxsize=8)
def _reduced_colour_basis(chroma_weight: float) -> np.ndarray | None:
    """BT.601 luma and chroma from B, G, R, the chroma scaled by ``chroma_weight`` (None
    at 1: the colour difference is read as it is)."""
    if chroma_weight == 1.0:
        return None
    return np.diag([1.0, chroma_weight, chroma_weight]) @ _BGR_TO_YCBCR


def _centre(coverage: np.ndarray, grown: np.ndarray, template: bool
            ) -> tuple[float, float] | None:
    """The centre from a coverage map, shape (h * w,), zero off ``grown`` (h, w): its
    centroid, refined by :func:`~.ball_template.fit_ball_centre` when ``template``."""
    centre = _weighted_centre(coverage, grown.shape)
    if centre is None or not template:
        return centre
    return fit_ball_centre(coverage.reshape(grown.shape), grown, centre)


def _weighted_centre(weights: np.ndarray, shape: tuple[int, int]) -> tuple[float, float] | None:
    """The centroid ``(u, v)`` of a window of ``shape`` (h, w) under per-pixel ``weights``,
    shape (h * w,); None when they do not sum to more than 0."""
    total = weights.sum()
    if total <= 0:
        return None
    ys, xs = np.mgrid[0:shape[0], 0:shape[1]]
    return float(weights @ xs.ravel() / total), float(weights @ ys.ravel() / total)


def _coverage_centroid(win: np.ndarray, core: np.ndarray, grown: np.ndarray,
                       yellow: np.ndarray, template: bool = False
                       ) -> tuple[float, float] | None:
    """The ball's sub-pixel centre in a window around its blob, weighted by coverage.

    A pixel the ball covers by a fraction ``a`` has the colour ``a ball + (1 - a) bg``. Its
    coverage is read by a linear functional of the colour that is 0 on the background and 1
    on the ball. The background round a ball on a court is often two colours, the court and
    a line, mixed at the line's edges: the functional is taken orthogonal to the ring's main
    direction of colour spread when it spreads (so the court, the line and any mix of them all
    read 0), else along the ball's difference to the ring's mean colour. Weighting by the
    ``min(R, G) - B`` yellowness instead counts a partly covered pixel over a white line more
    than one over the court, and pulls the centre towards the line by a tenth of a pixel.
    Falls back to that yellowness when the ring is too small to read the background.

    Parameters
    ----------
    win : ndarray, shape (h, w, 3), uint8
        BGR window round the blob.
    core, grown : ndarray, shape (h, w)
        The blob, and the blob grown by a few pixels (the weighted region).
    yellow : ndarray, shape (h, w), uint8
        The window's yellowness, for the ball's own colour and the fallback.
    template : bool
        Refine the coverage's centroid by a fit of a motion-blurred disc (not the
        yellowness fallback's).

    Returns
    -------
    (u, v) in window pixels, or None when nothing weighs.
    """
    col = win.reshape(-1, 3).astype(np.float64)
    ring = ~grown.ravel().astype(bool)
    inside = core.ravel()
    yv = yellow.ravel().astype(np.float64)
    if np.count_nonzero(inside) >= 1:
        yi = yv[inside]
        y_ball = float(np.percentile(yi, 75))
        ring &= yv < 0.25 * y_ball        # not the ball's own blurred rim
    if np.count_nonzero(ring) >= 8 and np.count_nonzero(inside) >= 1:
        bg = col[ring]
        m = bg.mean(axis=0)
        evals, evecs = np.linalg.eigh(np.cov((bg - m).T) + 1e-9 * np.eye(3))
        ball = col[inside][yi >= y_ball].mean(axis=0)
        e = ball - m
        d = evecs[:, -1]
        if evals[-1] > 16.0 * max(evals[0], 1.0) and \
                abs(e @ d) < 0.8 * np.sqrt(e @ e):     # two background colours: a line
            e = e - (e @ d) * d
        if e @ e > 100.0:                              # the ball stands out of the ring
            a = (col - m) @ (e / (e @ e))
            centre = _centre(a * grown.ravel(), grown.astype(bool), template)
            if centre is not None:
                return centre
    outside = cv2.bitwise_not(grown * 255)
    level = cv2.mean(yellow, mask=outside)[0] if cv2.countNonZero(outside) else 0.0
    weights = cv2.subtract(yellow, level + 4.0)
    weights = cv2.bitwise_and(weights, weights, mask=grown)
    mw = cv2.moments(weights)
    if mw["m00"] <= 0:
        return None
    return mw["m10"] / mw["m00"], mw["m01"] / mw["m00"]


def _best_distinct(found: list[Candidate], limit: int) -> list[Candidate]:
    """Sort by score and drop duplicates (overlapping regions see the same blob)."""
    found.sort(key=lambda cand: cand.score, reverse=True)
    kept: list[Candidate] = []
    for cand in found:
        if all((cand.u - k.u) ** 2 + (cand.v - k.v) ** 2 > max(k.radius_px, 2.0) ** 2
               for k in kept):
            kept.append(cand)
            if len(kept) == limit:
                break
    return kept
