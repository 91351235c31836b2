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
The scene is checked in :mod:`.court_scene`, drawn by :mod:`.court_gl` or
:mod:`.court_projections`, in the colours of :mod:`.court_colours`, with the key of
:mod:`.court_legend`.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtWidgets import QWidget

from .court_colours import SPEED_COLOURS, nice_range_kmh, speed_rgba
from .court_gl import MOUSE_HINT as GL_MOUSE_HINT
from .court_gl import SKY_COLOUR, draw_scene_gl, preset_gl, show_current_gl
from .court_legend import SpeedLegend
from .court_projections import MOUSE_HINT as PLOT_MOUSE_HINT
from .court_projections import draw_scene_2d, preset_2d, show_current_2d
from .court_scene import CourtScene, court_scene
from .gl_fallback import FALLBACK_NOTE
from .view_3d import View3D

PRESETS: tuple[str, ...] = ("broadcast", "top", "side", "line")


class Court3DView(View3D):
    """The court, the ball path, bounces and cameras: in 3D with OpenGL, else top + side.

    Parameters
    ----------
    parent : QWidget, optional
    prefer_3d : bool
        False shows the top and side views even where OpenGL works.
    """

    def __init__(self, parent: QWidget | None = None, *, prefer_3d: bool = True) -> None:
        super().__init__(parent, prefer_3d=prefer_3d)
        self.legend = SpeedLegend(self)
        self.top_plot: pg.PlotItem | None = None
        self.side_plot: pg.PlotItem | None = None
        if self.opengl_wanted():
            self.add_gl_view(SKY_COLOUR)
            self.legend.hint = GL_MOUSE_HINT
        else:
            graphics = self.add_graphics()
            self.top_plot = self.add_projection(0, 0, title="Top view",
                                                x_label="x, along the court (m)",
                                                y_label="y, across (m)", grid_alpha=0.12)
            self.side_plot = self.add_projection(1, 0, title="Side view",
                                                 x_label="x, along the court (m)",
                                                 y_label="z, up (m)", grid_alpha=0.12)
            graphics.ci.layout.setRowStretchFactor(0, 3)
            graphics.ci.layout.setRowStretchFactor(1, 2)
            # One x axis for both: a point along the court sits above itself.
            self.side_plot.setXLink(self.top_plot)
            self.legend.hint = PLOT_MOUSE_HINT
        self.add_footer(self.legend)
        self.show_3d(self.gl_view is not None)
        self.set_note("" if self.is_3d else FALLBACK_NOTE)
        self._scene: CourtScene = court_scene(lines=[])
        self._current: np.ndarray | None = None
        self._current_items: list = []
        self._preset = "broadcast"
        self._target: np.ndarray | None = None
        self._framed = False
        self._draw()

    @property
    def preset(self) -> str:
        """The name of the last preset applied (one of :data:`PRESETS`)."""
        return self._preset

    @property
    def scene(self) -> CourtScene:
        """What the view draws now."""
        return self._scene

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
        self._scene = court_scene(lines=lines, net=net, path=path, speeds=speeds,
                                  bounces=bounces, bounce_in=bounce_in, cameras=cameras)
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
        bounces = self._scene.bounces
        if name == "line" and t is None:
            t = bounces[-1].copy() if len(bounces) else np.zeros(3)
        if self.gl_view is not None:
            preset_gl(self.gl_view, self._scene, name, t)
        else:
            preset_2d(self.top_plot, self.side_plot, self._scene, name, t)

    # ------------------------------------------------------------- drawing
    def _draw(self) -> None:
        scene = self._scene
        lo_kmh, hi_kmh = nice_range_kmh(scene.speeds if scene.speeds is not None
                                        else np.zeros(0))
        self.legend.range_kmh = (lo_kmh, hi_kmh)
        self.legend.has_speeds = scene.has_speeds()
        self.legend.update()
        start, seg_speed = scene.path_segments()
        if self.gl_view is not None:
            self._current_items = draw_scene_gl(self.gl_view, scene, start,
                                                speed_rgba(seg_speed, lo_kmh, hi_kmh))
        else:
            self._current_items = draw_scene_2d(self.top_plot, self.side_plot, scene, start,
                                                seg_speed, lo_kmh, hi_kmh)
        self._draw_current()

    def _draw_current(self) -> None:
        if self.gl_view is not None:
            show_current_gl(self._current_items, self._current)
        else:
            show_current_2d(self._current_items, self._current)


__all__ = ["FALLBACK_NOTE", "PRESETS", "SPEED_COLOURS", "Court3DView"]
