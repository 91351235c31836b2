"""The ball's path over the court, in 3D: :class:`Court3DView`.

The scene is drawn in the court frame (origin on the ground at the centre of the net, x
along the court towards the far baseline, y across, z up, metres): a blue court inside a
green surround, the painted lines in white, the net, the ball path coloured by speed (with
a colour bar in km/h under the view), the bounce marks (green IN, red OUT), the camera
frusta and the ball at the current frame. Preset viewpoints (:data:`PRESETS`) frame it
for a broadcast view, a top view, a side view or a close-up of a line; the mouse orbits
(drag), zooms (wheel) and pans (middle-drag or Ctrl-drag).

Without OpenGL the widget shows a top view (x-y) and a side view (x-z) of the same data
instead and says so (:data:`FALLBACK_NOTE`); :attr:`Court3DView.is_3d` tells which.
The widget draws what it is given: every position, speed and call comes from the caller.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import QBrush, QColor, QFont, QImage, QLinearGradient, QPainter, QPen
from PySide6.QtWidgets import (
    QGraphicsPolygonItem,
    QGraphicsRectItem,
    QLabel,
    QSizePolicy,
    QVBoxLayout,
    QWidget,
)

from .gl_fallback import FALLBACK_NOTE, opengl_available, render_with_gl, style_projection_plot
from .residual_plot import TICK_FONT_PT, style_plot_item

PRESETS: tuple[str, ...] = ("broadcast", "top", "side", "line")

#: Slow to fast: the ball path's colours (each drawn over a dark edge, so that they read on
#: the blue court and on a light background alike).
SPEED_COLOURS: tuple[str, ...] = ("#fff23a", "#ffa21a", "#f0452a", "#b3126e")
NO_SPEED_COLOUR = "#9a9a9a"
IN_COLOUR = "#1fb141"
OUT_COLOUR = "#e0221b"
BALL_COLOUR = "#d7f23c"            # tennis-ball yellow
CAMERA_COLOUR = "#202020"
NET_COLOUR = "#2a2a2a"
COURT_COLOUR_3D, SURROUND_COLOUR_3D = "#3b6aa0", "#4a7c59"
COURT_COLOUR_2D, SURROUND_COLOUR_2D = "#a9c4e2", "#c2dab8"
#: Run-off around the court drawn as the surround (m): behind the baselines, beside the
#: sidelines (the ITF's recommended minimum).
RUNOFF_M = (6.40, 3.66)
#: The doubles court (m), framed when no lines are given.
DEFAULT_HALF_COURT_M = (11.885, 5.485)
FRUSTUM_DEPTH_M = 1.4
KMH_PER_MPS = 3.6
_N_COLOUR_BINS = 48


# ------------------------------------------------------------- plain helpers
def _as_xyz(a: np.ndarray | None, name: str) -> np.ndarray:
    if a is None:
        return np.zeros((0, 3))
    p = np.asarray(a, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3), got {p.shape}")
    return p


def _nice_range_kmh(speeds_mps: np.ndarray) -> tuple[float, float]:
    """The colour bar's range: the finite speeds in km/h, rounded out to 10 km/h."""
    kmh = speeds_mps[np.isfinite(speeds_mps)] * KMH_PER_MPS
    if not len(kmh):
        return 0.0, 200.0
    lo, hi = 10.0 * np.floor(kmh.min() / 10.0), 10.0 * np.ceil(kmh.max() / 10.0)
    return float(lo), float(max(hi, lo + 10.0))


def _speed_rgba(speeds_mps: np.ndarray, lo_kmh: float, hi_kmh: float) -> np.ndarray:
    """RGBA in [0, 1], shape (N, 4), of each speed; NaN speeds grey."""
    stops = np.array([QColor(c).getRgbF()[:4] for c in SPEED_COLOURS])
    f = (np.asarray(speeds_mps, dtype=float) * KMH_PER_MPS - lo_kmh) / (hi_kmh - lo_kmh)
    pos = np.clip(np.nan_to_num(f, nan=0.0), 0.0, 1.0) * (len(stops) - 1)
    k = np.minimum(pos.astype(int), len(stops) - 2)
    t = (pos - k)[:, None]
    rgba = stops[k] * (1.0 - t) + stops[k + 1] * t
    rgba[~np.isfinite(f)] = QColor(NO_SPEED_COLOUR).getRgbF()[:4]
    return rgba


def _segments(path: np.ndarray, speeds: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Start indices of the drawable path segments and each one's speed.

    A segment joins frames ``i`` and ``i + 1`` when both positions are finite (a NaN
    position breaks the line); its speed is the mean of its ends, NaN when either is.
    """
    if len(path) < 2:
        return np.zeros(0, dtype=int), np.zeros(0)
    ok = np.all(np.isfinite(path), axis=1)
    start = np.flatnonzero(ok[:-1] & ok[1:])
    if speeds is None:
        return start, np.full(len(start), np.nan)
    return start, 0.5 * (speeds[start] + speeds[start + 1])


def _frustum(centre: np.ndarray, R_cam_world: np.ndarray, depth: float) -> np.ndarray:
    """Segment end points (pairwise) of a camera frustum in the world, shape (2S, 3).

    The rows of ``R_cam_world`` are the camera's x (right), y (down) and z (forward) axes
    in the world; a small triangle marks the image's top edge.
    """
    right, down, fwd = (np.asarray(R_cam_world, dtype=float)[k] for k in range(3))
    hw, hh = 0.5 * depth, 0.375 * depth
    c = [centre + depth * fwd + sx * hw * right + sy * hh * down
         for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    tip = centre + depth * fwd - 1.45 * hh * down
    seg = [(centre, p) for p in c] + [(c[k], c[(k + 1) % 4]) for k in range(4)]
    seg += [(c[0] * 0.65 + c[1] * 0.35, tip), (tip, c[0] * 0.35 + c[1] * 0.65)]
    return np.array([p for s in seg for p in s])


def _font(points: int, *, bold: bool = False, italic: bool = False) -> QFont:
    font = QFont()
    font.setPointSize(points)
    font.setBold(bold)
    font.setItalic(italic)
    return font


class _SpeedLegend(QWidget):
    """The key under the view: the speed colour bar (km/h) and the marks' meanings."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.range_kmh = (0.0, 200.0)
        self.has_speeds = False
        self.hint = ""
        self.setFixedHeight(46)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Fixed)

    def paintEvent(self, event) -> None:
        p = QPainter(self)
        p.setRenderHint(QPainter.RenderHint.Antialiasing)
        p.fillRect(self.rect(), QColor("white"))
        p.setFont(_font(TICK_FONT_PT))
        fm = p.fontMetrics()
        x, y_bar, bar_h = 10, 6, 12
        p.setPen(QColor("black"))
        caption = "ball speed (km/h)"
        p.drawText(QPointF(x, y_bar + bar_h - 1), caption)
        x += fm.horizontalAdvance(caption) + 10
        bar_w = max(120, min(260, self.width() // 3))
        bar = QRectF(x, y_bar, bar_w, bar_h)
        if self.has_speeds:
            grad = QLinearGradient(bar.topLeft(), bar.topRight())
            for k, c in enumerate(SPEED_COLOURS):
                grad.setColorAt(k / (len(SPEED_COLOURS) - 1), QColor(c))
            p.fillRect(bar, QBrush(grad))
            p.setPen(QPen(QColor("#404040"), 1))
            p.drawRect(bar)
            lo, hi = self.range_kmh
            step = next(s for s in (10, 20, 25, 50, 100, 200, 500) if (hi - lo) / s <= 5)
            v = np.ceil(lo / step) * step
            while v <= hi + 1e-9:
                tx = bar.left() + (v - lo) / (hi - lo) * bar_w
                p.drawLine(QPointF(tx, bar.bottom()), QPointF(tx, bar.bottom() + 3))
                label = f"{v:g}"
                p.drawText(QPointF(tx - fm.horizontalAdvance(label) / 2,
                                   bar.bottom() + 4 + fm.ascent()), label)
                v += step
        else:
            p.setPen(QColor("#606060"))
            p.drawText(bar, Qt.AlignmentFlag.AlignVCenter, "no speeds given")
        x = bar.right() + 18
        swatches = ((NO_SPEED_COLOUR, "no speed", "line"), (IN_COLOUR, "bounce IN", "dot"),
                    (OUT_COLOUR, "bounce OUT", "dot"), (BALL_COLOUR, "ball now", "dot"))
        for colour, text, kind in swatches:
            cy = y_bar + bar_h / 2
            if kind == "line":
                p.setPen(QPen(QColor(colour), 4))
                p.drawLine(QPointF(x, cy), QPointF(x + 16, cy))
                x += 20
            else:
                p.setPen(QPen(QColor("#202020"), 1.2))
                p.setBrush(QColor(colour))
                p.drawEllipse(QPointF(x + 6, cy), 6, 6)
                x += 16
            p.setPen(QColor("black"))
            p.drawText(QPointF(x, cy + fm.ascent() / 2 - 1), text)
            x += fm.horizontalAdvance(text) + 14
        if self.hint:
            p.setPen(QColor("#505050"))
            p.setFont(_font(TICK_FONT_PT - 1, italic=True))
            p.drawText(QRectF(0, 0, self.width() - 8, self.height() - 3),
                       Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignBottom, self.hint)
        p.end()


class Court3DView(QWidget):
    """The court, the ball path, bounces and cameras: in 3D with OpenGL, else top + side.

    Parameters
    ----------
    parent : QWidget, optional
    prefer_3d : bool
        False shows the top and side views even where OpenGL works.
    """

    def __init__(self, parent: QWidget | None = None, *, prefer_3d: bool = True) -> None:
        super().__init__(parent)
        self._is_3d = bool(prefer_3d) and opengl_available()
        self.note_label = QLabel(FALLBACK_NOTE, self)
        self.note_label.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.note_label.setFont(_font(TICK_FONT_PT, italic=True))
        self.note_label.setStyleSheet("QLabel { background: white; color: #8a4b00; "
                                      "padding: 4px; }")
        self.note_label.setVisible(not self._is_3d)
        self.legend = _SpeedLegend(self)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(0)
        layout.addWidget(self.note_label)
        self.gl_view = None
        self.top_plot: pg.PlotItem | None = None
        self.side_plot: pg.PlotItem | None = None
        if self._is_3d:
            import pyqtgraph.opengl as gl

            self.gl_view = gl.GLViewWidget(self)
            self.gl_view.setBackgroundColor("#dfe6ee")
            self.gl_view.setMinimumSize(200, 150)
            layout.addWidget(self.gl_view, 1)
            self.legend.hint = "drag: orbit · wheel: zoom · middle- or Ctrl-drag: pan"
        else:
            self.graphics = pg.GraphicsLayoutWidget(self)
            self.graphics.setBackground("w")
            self.graphics.setAntialiasing(True)
            self.top_plot = self.graphics.addPlot(row=0, col=0)
            self.side_plot = self.graphics.addPlot(row=1, col=0)
            style_plot_item(self.top_plot, title="Top view", x_label="x, along the court (m)",
                            y_label="y, across (m)")
            style_plot_item(self.side_plot, title="Side view",
                            x_label="x, along the court (m)", y_label="z, up (m)")
            self.graphics.ci.layout.setRowStretchFactor(0, 3)
            self.graphics.ci.layout.setRowStretchFactor(1, 2)
            for plot in (self.top_plot, self.side_plot):
                style_projection_plot(plot, grid_alpha=0.12)
            # One x axis for both: a point along the court sits above itself.
            self.side_plot.setXLink(self.top_plot)
            layout.addWidget(self.graphics, 1)
            self.legend.hint = "drag: pan · wheel: zoom"
        layout.addWidget(self.legend)
        self._lines: list[np.ndarray] = []
        self._net = np.zeros((0, 3))
        self._path = np.zeros((0, 3))
        self._speeds: np.ndarray | None = None
        self._bounces = np.zeros((0, 3))
        self._bounce_in = np.zeros(0, dtype=bool)
        self._cameras: list[tuple[np.ndarray, np.ndarray]] = []
        self._current: np.ndarray | None = None
        self._current_items: list = []
        self._preset = "broadcast"
        self._target: np.ndarray | None = None
        self._framed = False
        self._draw()

    @property
    def is_3d(self) -> bool:
        """True when the OpenGL 3D view is shown, False for the top and side views."""
        return self._is_3d

    @property
    def preset(self) -> str:
        """The name of the last preset applied (one of :data:`PRESETS`)."""
        return self._preset

    # ------------------------------------------------------------------ data
    def set_scene(self, *, lines: list[np.ndarray], net: np.ndarray | None = None,
                  path: np.ndarray | None = None, speeds: np.ndarray | None = None,
                  bounces: np.ndarray | None = None, bounce_in: np.ndarray | None = None,
                  cameras: list[tuple[np.ndarray, np.ndarray]] | None = None) -> None:
        """Show a rally over the court.

        The first call frames the scene with the current preset; later calls keep the
        viewpoint the user chose.

        Parameters
        ----------
        lines : list of ndarray, shape (K, 3)
            The painted lines' outlines on the ground, court frame (m); an outline of three
            or more corners is closed and filled (a rectangle, as painted).
        net : ndarray, shape (M, 3), optional
            A polyline along the net's top and down its posts.
        path : ndarray, shape (N, 3), optional
            Ball positions frame by frame; a row of NaN breaks the line.
        speeds : ndarray, shape (N,), optional
            The ball's speed at each position (m/s), for the path's colour; NaN is grey.
        bounces : ndarray, shape (B, 3), optional
            Where the ball bounced.
        bounce_in : ndarray of bool, shape (B,), optional
            The call of each bounce (True IN, green; False OUT, red). All IN if omitted.
        cameras : list of (ndarray (3,), ndarray (3, 3)), optional
            ``(centre_world, R_cam_world)`` of each camera; the frustum points along the
            camera's +z axis, ``R_cam_world[2]`` in the world.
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
        self._lines, self._net, self._path, self._speeds = lines_, _as_xyz(net, "net"), \
            path_, speeds_
        self._bounces, self._bounce_in, self._cameras = bounces_, bin_, cams
        self._draw()
        if not self._framed:
            self._framed = True
            self.set_preset(self._preset, self._target)

    def set_current(self, xyz: np.ndarray | None) -> None:
        """Highlight the ball at the current frame (None, or NaN, hides it).

        Parameters
        ----------
        xyz : ndarray, shape (3,), optional
        """
        p = None if xyz is None else np.asarray(xyz, dtype=float).reshape(-1)
        if p is not None and p.shape != (3,):
            raise ValueError(f"xyz must have shape (3,), got {p.shape}")
        self._current = p if p is not None and np.all(np.isfinite(p)) else None
        self._draw_current()

    def set_preset(self, name: str, target: np.ndarray | None = None) -> None:
        """Move the viewpoint to a preset.

        Parameters
        ----------
        name : {"broadcast", "top", "side", "line"}
            "broadcast": high behind the near baseline, looking down the court; "top":
            straight down; "side": from beside the court (from -y); "line": low and close
            to ``target``, looking along the nearest line.
        target : ndarray, shape (2,) or (3,), optional
            The point for "line" (a bounce, usually); the last bounce when omitted.
        """
        if name not in PRESETS:
            raise ValueError(f"unknown preset {name!r}: choose one of {', '.join(PRESETS)}")
        t = None
        if target is not None:
            t = np.zeros(3)
            tt = np.asarray(target, dtype=float).reshape(-1)
            t[: min(3, len(tt))] = tt[:3]
        self._preset, self._target = name, t
        if name == "line" and t is None:
            t = self._bounces[-1].copy() if len(self._bounces) else np.zeros(3)
        if self.gl_view is not None:
            self._preset_3d(name, t)
        else:
            self._preset_2d(name, t)

    def render_image(self) -> QImage:
        """The widget as an image, with the OpenGL scene read from its framebuffer.

        Returns
        -------
        QImage
            (``QWidget.grab`` alone may leave the OpenGL area black.)
        """
        return render_with_gl(self, self.gl_view)

    # -------------------------------------------------------------- geometry
    def _court_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Corners (lo, hi) of the court on the ground: the lines' extent."""
        pts = [a[:, :2] for a in self._lines if len(a)]
        if pts:
            allp = np.vstack(pts)
            allp = allp[np.all(np.isfinite(allp), axis=1)]
            if len(allp):
                return allp.min(axis=0), allp.max(axis=0)
        h = np.array(DEFAULT_HALF_COURT_M)
        return -h, h

    def _surround_box(self) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = self._court_box()
        return lo - np.array(RUNOFF_M), hi + np.array(RUNOFF_M)

    def _line_azimuth(self, t: np.ndarray) -> float:
        """Azimuth (deg) looking along the line nearest ``t``, from its outer side."""
        best, along_y = np.inf, True
        for a in self._lines:
            if len(a) < 2:
                continue
            lo, hi = a[:, :2].min(axis=0), a[:, :2].max(axis=0)
            d = float(np.linalg.norm(np.maximum(0.0, np.maximum(lo - t[:2], t[:2] - hi))))
            if d < best:
                best, along_y = d, (hi[1] - lo[1]) >= (hi[0] - lo[0])
        if along_y:       # a baseline or service line: stand beside the court, look across
            return 90.0 if t[1] >= 0 else -90.0
        return 180.0 if t[0] <= 0 else 0.0

    # ------------------------------------------------------------- presets
    def _preset_3d(self, name: str, t: np.ndarray | None) -> None:
        lo, hi = self._surround_box()
        clo, chi = self._court_box()
        centre = (lo + hi) / 2
        if name == "line":
            self.gl_view.setCameraPosition(pos=pg.Vector(float(t[0]), float(t[1]), 0.0),
                                           elevation=35.0, azimuth=self._line_azimuth(t),
                                           distance=2.2)
            return
        if name == "broadcast":    # the court and a little of the run-off, from behind
            elev, azim, look = 24.0, 180.0, np.array([centre[0] - 2.0, centre[1], 0.0])
            box_lo, box_hi = clo - [2.0, 1.0], chi + [2.0, 1.0]
        elif name == "top":
            elev, azim, look = 90.0, -90.0, np.array([centre[0], centre[1], 0.0])
            box_lo, box_hi = lo, hi
        else:
            elev, azim, look = 8.0, -90.0, np.array([centre[0], centre[1], 1.2])
            box_lo, box_hi = clo - [0.5, 0.0], chi + [0.5, 0.0]
        corners = np.array([[x, y, 0.0] for x in (box_lo[0], box_hi[0])
                            for y in (box_lo[1], box_hi[1])])
        dist = self._fit_distance(look, elev, azim, corners)
        self.gl_view.setCameraPosition(pos=pg.Vector(*look), elevation=elev, azimuth=azim,
                                       distance=dist)

    def _fit_distance(self, look: np.ndarray, elev: float, azim: float,
                      points: np.ndarray) -> float:
        """The smallest camera distance (m) at which ``points`` are all in the picture."""
        aspect = max(self.gl_view.width(), 1) / max(self.gl_view.height(), 1)
        tan_x = np.tan(np.radians(0.5 * self.gl_view.opts["fov"]))   # horizontal
        tan_y = tan_x / aspect
        e, a = np.radians(elev), np.radians(azim)
        back = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
        fwd = -back
        right = np.cross(fwd, [0.0, 0.0, 1.0])
        if np.linalg.norm(right) < 1e-6:          # straight down: right follows azimuth
            right = np.array([-np.sin(a), np.cos(a), 0.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, fwd)
        dist = 1.0
        while dist < 1e4:
            d = points - (look + dist * back)
            z = d @ fwd
            if np.all(z > 0) and np.all(np.abs(d @ right) <= 0.97 * tan_x * z) and \
                    np.all(np.abs(d @ up) <= 0.95 * tan_y * z):
                return dist
            dist *= 1.03
        return dist

    def _preset_2d(self, name: str, t: np.ndarray | None) -> None:
        lo, hi = self._surround_box()
        zmax = 3.0
        if len(self._path):
            z = self._path[:, 2]
            if np.any(np.isfinite(z)):
                zmax = max(zmax, float(np.nanmax(z)) + 0.5)
        if name == "line":
            w = 0.6
            # The side view first: the x axes are linked, and the top view's range wins.
            self.side_plot.setRange(xRange=(t[0] - w, t[0] + w), yRange=(-0.1, 0.5),
                                    padding=0)
            self.top_plot.setRange(xRange=(t[0] - w, t[0] + w), yRange=(t[1] - w, t[1] + w),
                                   padding=0)
            return
        if name == "broadcast":      # everything, the cameras too
            pts = [np.array([[lo[0], lo[1], 0.0], [hi[0], hi[1], zmax]])]
            pts += [c[None, :] for c, _ in self._cameras]
            allp = np.vstack(pts)
            lo, hi = allp[:, :2].min(axis=0), allp[:, :2].max(axis=0)
            zmax = max(zmax, float(allp[:, 2].max()) + 0.5)
        self.side_plot.setRange(xRange=(lo[0], hi[0]), yRange=(-0.5, zmax), padding=0.02)
        self.top_plot.setRange(xRange=(lo[0], hi[0]), yRange=(lo[1], hi[1]), padding=0.02)

    # ------------------------------------------------------------- drawing
    def _draw(self) -> None:
        lo_kmh, hi_kmh = _nice_range_kmh(self._speeds if self._speeds is not None
                                         else np.zeros(0))
        self.legend.range_kmh = (lo_kmh, hi_kmh)
        self.legend.has_speeds = self._speeds is not None and bool(
            np.any(np.isfinite(self._speeds)))
        self.legend.update()
        start, seg_speed = _segments(self._path, self._speeds)
        rgba = _speed_rgba(seg_speed, lo_kmh, hi_kmh)
        if self.gl_view is not None:
            self._draw_3d(start, rgba)
        else:
            self._draw_2d(start, seg_speed, lo_kmh, hi_kmh)
        self._draw_current()

    def _draw_3d(self, start: np.ndarray, rgba: np.ndarray) -> None:
        import pyqtgraph.opengl as gl
        from OpenGL import GL

        flat = {GL.GL_DEPTH_TEST: False, GL.GL_BLEND: True, GL.GL_CULL_FACE: False,
                "glBlendFunc": (GL.GL_SRC_ALPHA, GL.GL_ONE_MINUS_SRC_ALPHA)}
        view = self.gl_view
        view.clear()
        self._current_items = []
        order = iter(range(-100, 100))

        def add(item, depth: int | None = None) -> None:
            item.setDepthValue(next(order) if depth is None else depth)
            view.addItem(item)

        def quad(lo: np.ndarray, hi: np.ndarray, colour: str) -> gl.GLMeshItem:
            v = np.array([[lo[0], lo[1], 0], [hi[0], lo[1], 0], [hi[0], hi[1], 0],
                          [lo[0], hi[1], 0]], dtype=float)
            return gl.GLMeshItem(vertexes=v, faces=np.array([[0, 1, 2], [0, 2, 3]]),
                                 color=QColor(colour), smooth=False, glOptions=flat)

        # The ground and its lines are drawn first without depth test: nothing lies under
        # them, and a shared depth would make them flicker (z-fighting).
        add(quad(*self._surround_box(), SURROUND_COLOUR_3D))
        add(quad(*self._court_box(), COURT_COLOUR_3D))
        for a in self._lines:
            a = a[np.all(np.isfinite(a), axis=1)]
            if len(a) >= 3:
                faces = np.array([[0, i, i + 1] for i in range(1, len(a) - 1)])
                add(gl.GLMeshItem(vertexes=a, faces=faces, color=QColor("white"),
                                  smooth=False, glOptions=flat))
                ring = np.vstack([a, a[:1]])
            else:
                ring = a
            if len(ring) >= 2:
                add(gl.GLLinePlotItem(pos=ring, mode="line_strip", width=1.5,
                                      color=QColor("white"), antialias=True, glOptions=flat))
        if len(self._net) >= 2:
            net = self._net
            ok = np.all(np.isfinite(net), axis=1)
            faces, verts = [], []
            for i in np.flatnonzero(ok[:-1] & ok[1:]):
                a, b = net[i], net[i + 1]
                k = len(verts)
                verts += [a, b, [b[0], b[1], 0.0], [a[0], a[1], 0.0]]
                faces += [[k, k + 1, k + 2], [k, k + 2, k + 3]]
            if faces:
                add(gl.GLMeshItem(vertexes=np.array(verts, float), faces=np.array(faces),
                                  color=QColor(20, 20, 20, 70), smooth=False,
                                  glOptions="translucent"), depth=10)
            add(gl.GLLinePlotItem(pos=net, mode="line_strip", width=3, color=QColor(NET_COLOUR),
                                  antialias=True, glOptions="translucent"), depth=11)
        for k, (c, R) in enumerate(self._cameras):
            add(gl.GLLinePlotItem(pos=_frustum(c, R, FRUSTUM_DEPTH_M), mode="lines", width=2,
                                  color=QColor(CAMERA_COLOUR), antialias=True,
                                  glOptions="translucent"), depth=12)
            add(gl.GLTextItem(pos=c + np.array([0.0, 0.0, 0.35]), text=f"camera {k + 1}",
                              color=QColor(CAMERA_COLOUR), font=_font(TICK_FONT_PT)), depth=13)
        if len(start):
            seg = np.empty((2 * len(start), 3))
            seg[0::2], seg[1::2] = self._path[start], self._path[start + 1]
            colours = np.repeat(rgba, 2, axis=0)
            # The path is always visible: a dark edge, then its speed colour, on top.
            add(gl.GLLinePlotItem(pos=seg, mode="lines", width=6,
                                  color=(0.08, 0.08, 0.08, 0.85), antialias=True,
                                  glOptions=flat), depth=20)
            add(gl.GLLinePlotItem(pos=seg, mode="lines", width=3.5, color=colours,
                                  antialias=True, glOptions=flat), depth=21)
        if len(self._bounces):
            b = self._bounces.copy()
            cols = np.array([QColor(IN_COLOUR if i else OUT_COLOUR).getRgbF()[:4]
                             for i in self._bounce_in])
            add(gl.GLScatterPlotItem(pos=b, size=19, color=(1, 1, 1, 1), pxMode=True,
                                     glOptions=flat), depth=30)
            add(gl.GLScatterPlotItem(pos=b, size=13, color=cols, pxMode=True,
                                     glOptions=flat), depth=31)
        drop = gl.GLLinePlotItem(pos=np.zeros((2, 3)), mode="lines", width=1.5,
                                 color=(0.1, 0.1, 0.1, 0.9), antialias=True, glOptions=flat)
        shadow = gl.GLScatterPlotItem(pos=np.zeros((1, 3)), size=9, color=(0, 0, 0, 0.6),
                                      pxMode=True, glOptions=flat)
        edge = gl.GLScatterPlotItem(pos=np.zeros((1, 3)), size=22, color=(0.05, 0.05, 0.05, 1),
                                    pxMode=True, glOptions=flat)
        ball = gl.GLScatterPlotItem(pos=np.zeros((1, 3)), size=16,
                                    color=QColor(BALL_COLOUR).getRgbF()[:4], pxMode=True,
                                    glOptions=flat)
        for depth, item in enumerate((drop, shadow, edge, ball), start=40):
            add(item, depth=depth)
        self._current_items = [drop, shadow, edge, ball]

    def _draw_2d(self, start: np.ndarray, seg_speed: np.ndarray, lo_kmh: float,
                 hi_kmh: float) -> None:
        slo, shi = self._surround_box()
        clo, chi = self._court_box()
        self._current_items = []
        for plot, (h, v) in ((self.top_plot, (0, 1)), (self.side_plot, (0, 2))):
            plot.clear()
            if v == 1:
                rects = ((slo, shi, SURROUND_COLOUR_2D), (clo, chi, COURT_COLOUR_2D))
            else:   # the ground seen edge-on: a strip under z = 0
                rects = ((np.array([slo[0], -0.25]), np.array([shi[0], 0.0]),
                          SURROUND_COLOUR_2D),
                         (np.array([clo[0], -0.25]), np.array([chi[0], 0.0]), COURT_COLOUR_2D))
            for lo, hi, colour in rects:
                r = QGraphicsRectItem(QRectF(lo[0], lo[1], hi[0] - lo[0], hi[1] - lo[1]))
                r.setBrush(QColor(colour))
                r.setPen(QPen(Qt.PenStyle.NoPen))
                r.setZValue(-20)
                plot.addItem(r)
            if v == 1:
                for a in self._lines:
                    a = a[np.all(np.isfinite(a), axis=1)]
                    if len(a) >= 3:
                        poly = QGraphicsPolygonItem(pg.QtGui.QPolygonF(
                            [QPointF(float(x), float(y)) for x, y in a[:, :2]]))
                        pen = QPen(QColor("white"), 1.2)
                        pen.setCosmetic(True)
                        poly.setPen(pen)
                        poly.setBrush(QColor("white"))
                        poly.setZValue(-10)
                        plot.addItem(poly)
                    elif len(a) == 2:
                        plot.addItem(pg.PlotDataItem(a[:, 0], a[:, 1],
                                                     pen=pg.mkPen("w", width=2)))
            if len(self._net) >= 2:
                plot.addItem(pg.PlotDataItem(self._net[:, h], self._net[:, v],
                                             pen=pg.mkPen(NET_COLOUR, width=3),
                                             connect="finite", antialias=True))
            for k, (c, R) in enumerate(self._cameras):
                fr = _frustum(c, R, FRUSTUM_DEPTH_M)
                plot.addItem(pg.PlotDataItem(fr[:, h], fr[:, v], connect="pairs",
                                             pen=pg.mkPen(CAMERA_COLOUR, width=1.5),
                                             antialias=True))
                if v != 1:
                    continue                 # seen from the side, the labels would overlap
                tag = pg.TextItem(f"camera {k + 1}", color=CAMERA_COLOUR, anchor=(0.5, 1.2))
                tag.setFont(_font(TICK_FONT_PT))
                tag.setPos(float(c[h]), float(c[v]))
                plot.addItem(tag, ignoreBounds=True)
            if len(start):
                a, b = self._path[start], self._path[start + 1]
                xs = np.column_stack([a[:, h], b[:, h]]).reshape(-1)
                ys = np.column_stack([a[:, v], b[:, v]]).reshape(-1)
                plot.addItem(pg.PlotDataItem(xs, ys, connect="pairs", antialias=True,
                                             pen=pg.mkPen((25, 25, 25, 220), width=5)))
                f = (seg_speed * KMH_PER_MPS - lo_kmh) / (hi_kmh - lo_kmh)
                bins = np.where(np.isfinite(f), np.clip(
                    (np.nan_to_num(f) * _N_COLOUR_BINS).astype(int), 0, _N_COLOUR_BINS - 1),
                    -1)
                for k in np.unique(bins):
                    sel = np.flatnonzero(bins == k)
                    idx = np.column_stack([2 * sel, 2 * sel + 1]).reshape(-1)
                    speed = np.nan if k < 0 else (lo_kmh + (k + 0.5) / _N_COLOUR_BINS
                                                  * (hi_kmh - lo_kmh)) / KMH_PER_MPS
                    colour = _speed_rgba(np.array([speed]), lo_kmh, hi_kmh)[0]
                    plot.addItem(pg.PlotDataItem(xs[idx], ys[idx], connect="pairs",
                                                 antialias=True, pen=pg.mkPen(
                                                     QColor.fromRgbF(*colour), width=2.5)))
            if len(self._bounces):
                brushes = [pg.mkBrush(IN_COLOUR if i else OUT_COLOUR) for i in self._bounce_in]
                plot.addItem(pg.ScatterPlotItem(self._bounces[:, h], self._bounces[:, v],
                                                size=12, pen=pg.mkPen("w", width=2),
                                                brush=brushes))
            ball = pg.ScatterPlotItem(size=15, pen=pg.mkPen("#101010", width=2),
                                      brush=pg.mkBrush(BALL_COLOUR))
            ball.setZValue(50)
            plot.addItem(ball)
            self._current_items.append((ball, h, v))

    def _draw_current(self) -> None:
        p = self._current
        if self.gl_view is not None:
            if not self._current_items:
                return
            drop, shadow, edge, ball = self._current_items
            for item in self._current_items:
                item.setVisible(p is not None)
            if p is not None:
                ground = np.array([p[0], p[1], 0.0])
                drop.setData(pos=np.vstack([p, ground]))
                shadow.setData(pos=ground[None, :])
                edge.setData(pos=p[None, :])
                ball.setData(pos=p[None, :])
            return
        for ball, h, v in self._current_items:
            if p is None:
                ball.setData([], [])
            else:
                ball.setData([p[h]], [p[v]])


__all__ = ["FALLBACK_NOTE", "PRESETS", "SPEED_COLOURS", "Court3DView", "opengl_available"]
