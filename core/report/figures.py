"""Figures of a calibration report, drawn with matplotlib into PNG bytes.

Each function takes what ``core`` computed and returns the PNG file's bytes; the caller
writes them (atomically, with :func:`courtside.core.io.write_bytes_atomic`). The figures are drawn
on :class:`matplotlib.figure.Figure` objects with the Agg canvas, never through pyplot's
global state, so they can be made from a worker thread of the desktop application.

- :func:`residual_scatter_png`: the reprojection-error scatter of the seed paper's Figs. 4
  and 5, default and refined side by side on the same axes.
- :func:`view_rms_png`: the RMS reprojection error of every view, both methods.
- :func:`split_halves_png`: where in the image two halves of the views disagree.
- :func:`pair_consistency_png`: how far each stereo pair's own relative pose is from the rig.
"""

from __future__ import annotations

import io
import sys
import textwrap
from collections.abc import Mapping, Sequence

import numpy as np

from courtside.resources import read_json

from ..calibration.result import CalibrationResult
from ..calibration.split_halves import ENOUGH_PX, SplitHalvesReport
from ..calibration.stereo import StereoCalibration

DPI = 110


# The colours the report shares with the application's widgets.
_PALETTE = read_json("palette.json")
#: One colour per view, cycled (matplotlib's tab20), as in the application.
VIEW_COLOURS: tuple[str, ...] = tuple(_PALETTE["views"])
METHOD_COLOURS: dict[str, str] = dict(_PALETTE["methods"])
FLAGGED_COLOURS: dict[str, str] = dict(_PALETTE["methods_flagged"])
LIMIT_COLOUR: str = _PALETTE["limit"]
DIFFERENCE_MAP: str = _PALETTE["difference_map"]
METHOD_TITLES = {
    "default": "default: Zhang + LM, full 5-term distortion",
    "refined": "refined: model selection, control points, outliers",
}


def _figure(width_in: float, height_in: float):
    """A new figure on the Agg canvas (no GUI backend, no pyplot state)."""
    import matplotlib

    if "matplotlib.pyplot" not in sys.modules:
        # Nothing here needs a GUI backend. A host that already runs pyplot (a notebook)
        # keeps its own: the Agg canvas below does not depend on the backend.
        matplotlib.use("Agg")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, facecolor="white")
    return buf.getvalue()


def agg_figure(width_in: float, height_in: float):
    """A new matplotlib figure on the Agg canvas, for the demo's other figures."""
    return _figure(width_in, height_in)


def png_bytes(fig) -> bytes:
    """The PNG bytes of a figure made by :func:`agg_figure`."""
    return _png(fig)


def _view_colours(names: Sequence[str]) -> dict[str, str]:
    """One colour per view, the same in every panel (:data:`VIEW_COLOURS`, cycling)."""
    return {n: VIEW_COLOURS[i % len(VIEW_COLOURS)] for i, n in enumerate(names)}


def _short(image: str) -> str:
    """``left12.png`` -> ``12``: the view's number, for tick labels and legends."""
    stem = image.rsplit(".", 1)[0]
    digits = stem[len(stem.rstrip("0123456789")):]
    return digits or stem


def residual_scatter_png(default: CalibrationResult, refined: CalibrationResult, *,
                         camera: str = "left") -> bytes:
    """The reprojection residuals of one camera, as in the seed paper's Figs. 4 and 5.

    Parameters
    ----------
    default, refined : CalibrationResult
        The same camera calibrated by both methods (with their residuals).
    camera : str
        The camera's name, for the title.

    Returns
    -------
    bytes
        A PNG image: two panels, residual x against residual y in pixels, one colour per
        view, the same axis limits in both.
    """
    names = [v.image for v in default.views]
    names += [v.image for v in refined.views if v.image not in names]
    colours = _view_colours(names)
    results = {"default": default, "refined": refined}
    extent = 0.0
    for res in results.values():
        for r in res.residuals:
            finite = r[np.all(np.isfinite(r), axis=1)]
            if len(finite):
                extent = max(extent, float(np.abs(finite).max()))
    lim = 1.08 * extent if extent > 0 else 1.0
    fig = _figure(10.0, 5.6)
    axes = fig.subplots(1, 2, sharex=True, sharey=True)
    for ax, (method, res) in zip(axes, results.items(), strict=True):
        own = 0.0
        for name, r in zip(res.used_images, res.residuals, strict=True):
            ok = np.all(np.isfinite(r), axis=1)
            ax.plot(r[ok, 0], r[ok, 1], "+", ms=4, mew=0.8, color=colours[name],
                    label=_short(name))
            if ok.any():
                own = max(own, float(np.abs(r[ok]).max()))
        if 0 < own < lim / 4:  # a tight cloud: show it magnified too, in a corner
            zoom = ax.inset_axes((0.61, 0.1, 0.36, 0.36))
            for name, r in zip(res.used_images, res.residuals, strict=True):
                ok = np.all(np.isfinite(r), axis=1)
                zoom.plot(r[ok, 0], r[ok, 1], "+", ms=3, mew=0.6, color=colours[name])
            zl = 1.1 * own
            zoom.set_xlim(-zl, zl)
            zoom.set_ylim(-zl, zl)
            zoom.set_aspect("equal")
            zoom.tick_params(labelsize=6.5)
            zoom.set_title(f"magnified {lim / zl:.0f}×, px", fontsize=7.5, pad=2)
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.axhline(0.0, color="0.7", lw=0.6, zorder=0)
        ax.axvline(0.0, color="0.7", lw=0.6, zorder=0)
        ax.set_title(METHOD_TITLES[method], fontsize=10, pad=8)
        ax.set_xlabel("residual x (px)")
        ax.text(0.02, 0.98, f"RMS {res.rms_px:.3f} px\nerr [{res.err_px[0]:.3f}, "
                f"{res.err_px[1]:.3f}] px\n{sum(v.used for v in res.views)} of "
                f"{len(res.views)} views used", transform=ax.transAxes, va="top",
                fontsize=8.5, bbox={"boxstyle": "round", "fc": "white", "ec": "0.8"})
    axes[0].set_ylabel("residual y (px)")
    handles = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
    order = sorted(handles, key=lambda s: (len(s), s))
    fig.legend([handles[k] for k in order], order, loc="outside lower center",
               ncol=min(len(order), 16), fontsize=8, title="view (image number)",
               title_fontsize=8, markerscale=2.0, handletextpad=0.2, columnspacing=0.9)
    fig.suptitle(f"{camera.capitalize()} camera: reprojection error, detected minus "
                 "projected corner (cf. the paper's Figs. 4 and 5)", fontsize=11)
    fig.get_layout_engine().set(h_pad=0.08)
    return _png(fig)


def view_rms_png(results: Mapping[str, Mapping[str, CalibrationResult]]) -> bytes:
    """The RMS reprojection error of each view, per camera and method.

    Parameters
    ----------
    results : mapping
        ``{camera name: {"default": CalibrationResult, "refined": CalibrationResult}}``.

    Returns
    -------
    bytes
        A PNG image: one panel per camera, grouped bars per view; views a method rejected
        are marked with a cross.
    """
    fig = _figure(10.0, 2.6 + 2.3 * len(results))
    axes = np.atleast_1d(fig.subplots(len(results), 1, sharey=True))
    for ax, (camera, by_method) in zip(axes, results.items(), strict=True):
        names = [v.image for v in next(iter(by_method.values())).views]
        x = np.arange(len(names))
        width = 0.8 / len(by_method)
        for k, (method, res) in enumerate(by_method.items()):
            rms = {v.image: v.rms_px for v in res.views}
            pos = x - 0.4 + width * (k + 0.5)
            values = [rms.get(n) for n in names]
            ax.bar(pos, [np.nan if v is None else v for v in values], width,
                   color=METHOD_COLOURS.get(method, f"C{k}"), label=method)
            bad = [p for p, v in zip(pos, values, strict=True) if v is None]
            if bad:
                ax.plot(bad, np.zeros(len(bad)), "x", color="#c00000", ms=8, mew=2,
                        clip_on=False, zorder=5,
                        label=f"view rejected by {method}")
        ax.set_xticks(x, [_short(n) for n in names])
        ax.set_xlim(-0.6, len(names) - 0.4)
        ax.set_ylabel("RMS error (px)")
        ax.set_title(f"{camera.capitalize()} camera", fontsize=10)
        ax.grid(axis="y", color="0.9")
        ax.set_axisbelow(True)
        ax.legend(fontsize=8, loc="upper right", ncol=3)
    axes[-1].set_xlabel("view (image number)")
    top = axes[0].get_ylim()[1]
    axes[0].set_ylim(0.0, 1.25 * top)  # room for the legend above the bars
    fig.suptitle("Reprojection error of each view, default and refined", fontsize=11)
    return _png(fig)


def split_halves_png(report: SplitHalvesReport, image_size: tuple[int, int], *,
                     camera: str = "left", method: str = "refined") -> bytes:
    """The split-halves difference map: where two halves of the views disagree.

    Parameters
    ----------
    report : SplitHalvesReport
    image_size : tuple of int
        ``(width, height)`` of the camera's images.
    camera, method : str
        For the title.

    Returns
    -------
    bytes
        A PNG image: the projection difference over the image (px, colour bar), the
        ``ENOUGH_PX`` contour, and the verdict as title.
    """
    w, h = image_size
    u, v, diff = report.u, report.v, report.difference_px
    du = (u[-1] - u[0]) / max(len(u) - 1, 1)
    dv = (v[-1] - v[0]) / max(len(v) - 1, 1)
    fig = _figure(7.6, 5.7)
    ax = fig.subplots()
    im = ax.imshow(diff, cmap=DIFFERENCE_MAP, origin="upper", interpolation="bilinear",
                   extent=(u[0] - du / 2, u[-1] + du / 2, v[-1] + dv / 2, v[0] - dv / 2),
                   vmin=0.0, vmax=max(1.02 * float(diff.max()), 1.5 * ENOUGH_PX))
    if diff.min() < ENOUGH_PX < diff.max():
        cs = ax.contour(u, v, diff, levels=[ENOUGH_PX], colors="white", linewidths=1.2)
        ax.clabel(cs, fmt=f"{ENOUGH_PX:g} px", fontsize=8)
    ax.set_xlim(0, w - 1)
    ax.set_ylim(h - 1, 0)
    ax.set_aspect("equal")
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
    bar = fig.colorbar(im, ax=ax, shrink=0.8)
    bar.set_label("projection difference between the halves (px)")
    bar.ax.axhline(ENOUGH_PX, color=LIMIT_COLOUR, lw=2.0)
    bar.ax.text(-0.2, ENOUGH_PX, "limit", transform=bar.ax.get_yaxis_transform(),
                va="center", ha="right", fontsize=8.5, color=LIMIT_COLOUR)
    ax.set_title("\n".join(textwrap.wrap(report.verdict.capitalize(), 80)), fontsize=9.5, pad=8,
                 color="#1a6e1a" if report.enough_views else "#b35c00")
    fig.suptitle(f"{camera.capitalize()} camera ({method}): the views dealt into two "
                 "halves, each calibrated alone", fontsize=11)
    return _png(fig)


def pair_consistency_png(stereo: Mapping[str, StereoCalibration], *,
                         bumped_pairs: Sequence[int] = ()) -> bytes:
    """Each stereo pair's own relative pose against the rig's, per method.

    Parameters
    ----------
    stereo : mapping
        ``{"default": StereoCalibration, "refined": StereoCalibration}`` (any methods).
    bumped_pairs : sequence of int
        Pairs known to be bad (the demo's ground truth), shaded for comparison.

    Returns
    -------
    bytes
        A PNG image: rotation deviation (degrees) and translation deviation (mm) per pair,
        on log axes; flagged pairs in red.
    """
    pairs = sorted({p.pair for st in stereo.values() for p in st.pairs})
    index = {p: k for k, p in enumerate(pairs)}
    fig = _figure(10.0, 6.4)
    axes = fig.subplots(2, 1, sharex=True)
    width = 0.8 / max(len(stereo), 1)
    quantities = (("rotation_deg", 1.0, "rotation deviation (deg)"),
                  ("translation_m", 1000.0, "translation deviation (mm)"))
    for ax, (attr, scale, label) in zip(axes, quantities, strict=True):
        lowest, highest = np.inf, 0.0
        for k, (method, st) in enumerate(stereo.items()):
            pos = np.array([index[p.pair] for p in st.pairs]) - 0.4 + width * (k + 0.5)
            val = np.array([scale * getattr(p, attr) for p in st.pairs])
            flagged = np.array([p.flagged for p in st.pairs])
            if len(val):
                lowest = min(lowest, float(val[val > 0].min(initial=np.inf)))
                highest = max(highest, float(val.max()))
            ax.bar(pos[~flagged], val[~flagged], width, color=METHOD_COLOURS.get(method),
                   label=method)
            if flagged.any():
                ax.bar(pos[flagged], val[flagged], width, color=FLAGGED_COLOURS.get(method),
                       label=f"{method}: flagged, left out of the solve")
            seen = {p.pair for p in st.pairs}
            missing = [index[p] - 0.4 + width * (k + 0.5) for p in pairs if p not in seen]
            if missing:  # a view of the pair was rejected: the pair gave no pose
                ax.plot(missing, np.zeros(len(missing)), "x", color="0.35", ms=7, mew=1.8,
                        transform=ax.get_xaxis_transform(), clip_on=False, zorder=5,
                        label=f"{method}: pair not used (a view was rejected)")
        for b in bumped_pairs:
            if b in index:
                ax.axvspan(index[b] - 0.5, index[b] + 0.5, color="0.88", zorder=0,
                           label="bumped when rendered" if b == bumped_pairs[0] else None)
        ax.set_yscale("log")
        if np.isfinite(lowest):
            ax.set_ylim(lowest / 2.0, highest * 2.5)
        ax.set_ylabel(label)
        ax.grid(axis="y", color="0.9", which="major")
        ax.set_axisbelow(True)
    handles, labels = axes[0].get_legend_handles_labels()
    methods = list(stereo)

    def rank(i: int) -> tuple:  # each method's entries together, the shading last
        lab = labels[i]
        owner = next((k for k, m in enumerate(methods) if lab.startswith(m)), len(methods))
        return (owner, "not used" in lab, len(lab))

    order = sorted(range(len(labels)), key=rank)
    fig.legend([handles[i] for i in order], [labels[i] for i in order],
               loc="outside lower center", ncol=3, fontsize=8)
    axes[1].set_xticks(np.arange(len(pairs)), [str(p) for p in pairs])
    axes[1].set_xlim(-0.6, len(pairs) - 0.4)
    axes[1].set_xlabel("pair index (0-based, as in the flagged-pair list; pair i shows "
                       "images left/right i + 1)")
    fig.suptitle("Rig consistency: each pair's relative pose against the rig's", fontsize=11)
    return _png(fig)


__all__ = ["agg_figure", "pair_consistency_png", "png_bytes", "residual_scatter_png",
           "split_halves_png", "view_rms_png"]
