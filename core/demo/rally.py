"""The demo's rally: a bounce a few millimetres outside the near baseline, and its call.

:func:`run_rally` takes the review demo (:func:`courtside.core.demo.review.review_demo`: a rendered
1280x720, 340 fps groundstroke tracked by the tracking engine, with its ground truth) and
reports the bounce the engine found: its call, the margin and its uncertainty, the
confidence, against the true margin and the true bounce point. :func:`rally_figures` draws
the close-up of the line (footprint and 95% ellipse) and the ball's path, top and side.
"""

from __future__ import annotations

import html
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..progress import Cancelled, Progress, check, report, sub_progress


@dataclass(frozen=True)
class RallyDemo:
    """The disputed bounce, as called and as it was.

    Attributes
    ----------
    call, true_call : {"IN", "OUT"}
    line : str
        The deciding line.
    margin_mm, sigma_mm : float
        Signed margin of the footprint to the line's outside edge (positive inside) and its
        standard deviation, mm.
    confidence : float
        Probability that the call is right.
    too_close : bool
        ``|margin| < 2 sigma``.
    true_margin_mm : float
    bounce_error_mm : float
        Distance of the called bounce point from the true one, mm.
    xy_m, true_xy_m : list of 2 float
        Bounce point (court frame), called and true.
    sigma_xy_mm : list of 2 float
    footprint_radius_mm : float
    t_s, true_t_s : float
    speed_in_kmh, speed_out_kmh : float
    points, frames : int
        3D track points, and frames in the rally.
    from_cache : bool
    folder : str
    """

    call: str
    true_call: str
    line: str
    margin_mm: float
    sigma_mm: float
    confidence: float
    too_close: bool
    true_margin_mm: float
    bounce_error_mm: float
    xy_m: list[float]
    true_xy_m: list[float]
    sigma_xy_mm: list[float]
    footprint_radius_mm: float
    t_s: float
    true_t_s: float
    speed_in_kmh: float
    speed_out_kmh: float
    points: int
    frames: int
    from_cache: bool
    folder: str

    def as_dict(self) -> dict:
        return dict(self.__dict__)

    @property
    def sentence(self) -> str:
        """The finding in one sentence, as the report says it."""
        side = "outside" if self.true_margin_mm < 0 else "inside"
        line = self.line.replace("_", " ")
        verdict = ("too close to call with confidence; the call stands" if self.too_close
                   else "a confident call")
        right = "right" if self.call == self.true_call else "WRONG"
        return (f"The bounce was {abs(self.true_margin_mm):.1f} mm {side} the {line}; "
                f"called {self.call} by {self.margin_mm:+.1f} mm ± {self.sigma_mm:.1f} mm "
                f"(1 sigma), {verdict} (confidence {100 * self.confidence:.0f} %). The call "
                f"is {right}, and the called bounce point is {self.bounce_error_mm:.1f} mm "
                "from the true one.")


@dataclass(frozen=True)
class _Loaded:
    track: object
    truth: dict


def run_rally(cache_dir: Path | None = None, *, progress: Progress | None = None,
              cancelled: Cancelled | None = None) -> tuple[RallyDemo, _Loaded]:
    """The review demo's bounce and call, against the truth.

    Parameters
    ----------
    cache_dir : Path, optional
        The cache root of the review demo (default: the user's courtside cache). The first
        build renders and tracks the rally (about 25 s), later runs load it.

    Returns
    -------
    RallyDemo
        The numbers.
    loaded
        The track and truth, for :func:`rally_figures`.
    """
    from ..io.track_file import load_track
    from ..review.closeup import bounce_closeup
    from .review import DATA_VERSION as REVIEW_VERSION
    from .review import demo_from, review_demo

    check(cancelled)
    root = Path(cache_dir) if cache_dir is not None else None
    from .cache import default_cache_dir

    cached = demo_from((root or default_cache_dir()) / f"review-demo-v{REVIEW_VERSION}")
    report(progress, 0.0, "loading the demo rally" if cached else
           "rendering and tracking the demo rally (first run only)")
    demo = review_demo(root, progress=sub_progress(progress, 0.0, 0.95), cancelled=cancelled)
    check(cancelled)
    track = load_track(demo.track_path)
    truth = json.loads(Path(demo.truth_path).read_text(encoding="utf-8"))
    if not track.bounces:
        from ..errors import CourtsideError

        raise CourtsideError(f"the demo rally's track ({demo.track_path}) has no bounce; "
                             "build the review demo again (delete that folder)")
    tb = np.array(truth["bounce"]["xy"], dtype=float)
    b = min(track.bounces, key=lambda x: float(np.linalg.norm(np.asarray(x.xy) - tb)))
    c = bounce_closeup(b)
    report(progress, 1.0, "demo rally loaded")
    r = RallyDemo(
        call=c.call, true_call=str(truth["call"]), line=c.line, margin_mm=c.margin_mm,
        sigma_mm=c.sigma_mm, confidence=c.confidence, too_close=c.too_close,
        true_margin_mm=1000.0 * float(truth["true_margin_m"]),
        bounce_error_mm=float(1000 * np.linalg.norm(c.xy - tb)),
        xy_m=[float(v) for v in c.xy], true_xy_m=[float(v) for v in tb],
        sigma_xy_mm=[float(1000 * v) for v in b.sigma_m],
        footprint_radius_mm=1000 * c.footprint_radius_m, t_s=c.t,
        true_t_s=float(truth["bounce"]["t"]), speed_in_kmh=c.speed_in_kmh,
        speed_out_kmh=c.speed_out_kmh, points=len(track.points), frames=int(track.frames),
        from_cache=cached is not None, folder=str(Path(demo.track_path).parent))
    return r, _Loaded(track, truth)


def _closeup_png(r: RallyDemo, loaded: _Loaded) -> bytes:
    from matplotlib.patches import Circle, Ellipse, Polygon

    from ..report.figures import agg_figure, png_bytes
    from ..review.closeup import bounce_closeup

    tb = np.array(r.true_xy_m)
    b = min(loaded.track.bounces, key=lambda x: float(np.linalg.norm(np.asarray(x.xy) - tb)))
    c = bounce_closeup(b, window_m=0.05)
    o = c.xy
    mm = 1000.0
    fig = agg_figure(7.0, 5.6)
    ax = fig.add_subplot()
    ax.set_facecolor("#4f7f4f")   # the court surface (the rendering's colours, roughly)
    for poly in c.line_polygons:
        ax.add_patch(Polygon((poly - o) * mm, closed=True, facecolor="#f2f2f2",
                             edgecolor="#333333", lw=0.8))
    ax.add_patch(Circle(((tb - o) * mm), c.footprint_radius_m * mm, fill=False, lw=2.0,
                        ls="--", edgecolor="#ffd21f", label="true footprint"))
    ax.add_patch(Circle((0, 0), c.footprint_radius_m * mm, facecolor="#d8e84a", alpha=0.55,
                        edgecolor="#1f3f8f", lw=1.6, label="called footprint"))
    ax.add_patch(Ellipse((0, 0), 2 * c.ellipse_axes_m[0] * mm, 2 * c.ellipse_axes_m[1] * mm,
                         angle=np.degrees(c.ellipse_angle_rad), fill=False, lw=1.8,
                         edgecolor="#c00000", label="95 % ellipse of the bounce point"))
    # The gap between the footprint and the deciding line's outside edge (core's edge point
    # and normal), along the axis of that normal, drawn below the footprint.
    if c.line in c.line_names and r.margin_mm < 0 and c.edge_point_m is not None:
        n = np.abs(c.edge_normal)
        off = np.array([-n[1], -n[0]]) * 32.0
        edge = float((c.edge_point_m - o) @ n * mm)
        foot = float(c.edge_normal @ n) * c.footprint_radius_m * mm
        ax.annotate("", xy=tuple(edge * n + off), xytext=tuple(foot * n + off),
                    arrowprops=dict(arrowstyle="<->", color="black", lw=1.2,
                                    shrinkA=0, shrinkB=0))
        ax.text(*(edge * n + 1.3 * off + 2.0 * n), f"gap {abs(r.margin_mm):.1f} mm: {r.call}",
                fontsize=9, va="top")
    ax.plot([0], [0], "+", color="#1f3f8f", ms=10, mew=2)
    w = c.window_m * mm
    ax.set_xlim(-w, w)
    ax.set_ylim(-w, w)
    ax.set_aspect("equal")
    ax.set_xlabel("x along the court (mm from the called bounce point; the net is to the right)")
    ax.set_ylabel("y across the court (mm)")
    ax.set_title(f"{r.line.replace('_', ' ')}: called {r.call}, margin {r.margin_mm:+.1f} mm "
                 f"± {r.sigma_mm:.1f} mm (true {r.true_margin_mm:+.1f} mm)", fontsize=10)
    ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
    ax.text(0.02, 0.02, "green: outside the court\nlight grey: the painted "
            f"{r.line.replace('_', ' ')}\n(a ball touching the line is IN)",
            transform=ax.transAxes, fontsize=8, color="white", va="bottom")
    return png_bytes(fig)


def _path_png(r: RallyDemo, loaded: _Loaded) -> bytes:
    from ..court.model import HALF_LENGTH_M, court_lines
    from ..report.figures import agg_figure, png_bytes

    xyz = np.array([p.xyz for p in loaded.track.points])
    fig = agg_figure(9.0, 6.4)
    top, side = fig.subplots(2, 1, height_ratios=[1.6, 1.0])
    for line in court_lines():
        top.fill([line.x0, line.x1, line.x1, line.x0], [line.y0, line.y0, line.y1, line.y1],
                 color="#888888", lw=0)
    top.plot(xyz[:, 0], xyz[:, 1], ".-", color="#1f4e79", ms=3, lw=0.8, label="tracked ball")
    top.plot(*r.xy_m, "o", color="#c00000", ms=7, label=f"bounce, called {r.call}")
    top.plot(*r.true_xy_m, "x", color="#e0a000", ms=8, mew=2, label="true bounce")
    top.set_aspect("equal")
    x0, x1 = xyz[:, 0].min() - 1.0, xyz[:, 0].max() + 1.0
    top.set_xlim(x0, x1)
    top.set_ylim(-6.0, 6.0)
    top.set_xlabel("x along the court (m; the near baseline's outside edge at -11.885 m, the "
                   "net at 0; the ball travels from right to left)")
    top.set_ylabel("y (m)")
    top.set_title("the ball's 3D path seen from above (grey: the court lines)", fontsize=10)
    top.legend(loc="upper right", fontsize=8)
    side.plot(xyz[:, 0], xyz[:, 2], ".-", color="#1f4e79", ms=3, lw=0.8)
    side.plot(r.xy_m[0], 0.0, "o", color="#c00000", ms=7)
    side.axhline(0.0, color="#888888", lw=1)
    if x0 < 0 < x1:
        side.plot([0, 0], [0, 0.914], color="#444444", lw=3, label="net")
    side.axvline(-HALF_LENGTH_M, color="#888888", lw=1, ls=":", label="near baseline")
    side.set_xlim(x0, x1)
    side.set_ylim(bottom=-0.1)
    side.set_xlabel("x along the court (m)")
    side.set_ylabel("height z (m)")
    side.set_title("seen from the side", fontsize=10)
    side.legend(loc="upper right", fontsize=8)
    return png_bytes(fig)


def rally_figures(r: RallyDemo, loaded: _Loaded) -> dict[str, tuple[str, bytes]]:
    """``{"closeup": ("rally-closeup.png", png), "path": ("rally-path.png", png)}``."""
    return {"closeup": ("rally-closeup.png", _closeup_png(r, loaded)),
            "path": ("rally-path.png", _path_png(r, loaded))}


def rally_html(r: RallyDemo, figures: dict[str, str]) -> str:
    """The report's rally section. ``figures``: file names by :func:`rally_figures` key."""
    rows = [("call", r.call, r.true_call),
            ("margin to the line's outside edge (mm; positive inside)",
             f"{r.margin_mm:+.1f} ± {r.sigma_mm:.1f} (1 sigma)", f"{r.true_margin_mm:+.1f}"),
            ("confidence that the call is right", f"{100 * r.confidence:.1f} %", ""),
            ("too close to call (|margin| under 2 sigma)", "yes" if r.too_close else "no", ""),
            ("bounce point x, y (m)", f"{r.xy_m[0]:.4f}, {r.xy_m[1]:.4f}",
             f"{r.true_xy_m[0]:.4f}, {r.true_xy_m[1]:.4f}"),
            ("bounce point sigma x, y (mm)", f"{r.sigma_xy_mm[0]:.1f}, {r.sigma_xy_mm[1]:.1f}",
             ""),
            ("bounce point error (mm)", f"{r.bounce_error_mm:.1f}", ""),
            ("time of the bounce (s)", f"{r.t_s:.5f}", f"{r.true_t_s:.5f}"),
            ("footprint radius (mm)", f"{r.footprint_radius_mm:.1f}", ""),
            ("speed before / after (km/h)", f"{r.speed_in_kmh:.1f} / {r.speed_out_kmh:.1f}", "")]
    table = "".join(f'<tr><th>{html.escape(a)}</th><td class="num">{html.escape(b)}</td>'
                    f'<td class="num">{html.escape(c)}</td></tr>' for a, b, c in rows)
    captions = {
        "closeup": "Close-up of the line: the called footprint (filled), the true one "
                   "(dashed), and the 95 % uncertainty ellipse of the called bounce point "
                   "(red). The footprint is the ball's contact patch; it must touch the "
                   "white line for the ball to be IN.",
        "path": "The tracked 3D path of the ball over the court, from above and from the "
                "side, with the called and the true bounce point.",
    }
    figs = "".join(f'<figure><img src="{html.escape(figures[k])}" alt="{html.escape(v)}">'
                   f"<figcaption>{html.escape(v)}</figcaption></figure>"
                   for k, v in captions.items() if k in figures)
    cls = "ok" if r.call == r.true_call else "bad"
    src = "loaded from the cache" if r.from_cache else "rendered, tracked and cached"
    return f"""<h2 id="rally">3. A rally with a disputed bounce</h2>
<div class="box"><p><b>What the demo did.</b> A groundstroke from the far baseline at
27 m/s with backspin (a slice), aimed so that the ball's footprint lands 4 mm beyond the
outside edge of the near baseline, rendered by the rig of section 2 at 1280x720 and 340 frames per
second ({r.frames} frames, {src}: {html.escape(r.folder)}). The tracking engine detected
the ball in both views, triangulated {r.points} 3D points, fitted the flight, found the
bounce and called it.</p>
<p><b>Findings.</b> <span class="{cls}">{html.escape(r.sentence)}</span></p></div>
<table><tr><th></th><th>called by courtside</th><th>ground truth</th></tr>{table}</table>
{figs}
"""


__all__ = ["RallyDemo", "rally_figures", "rally_html", "run_rally"]
