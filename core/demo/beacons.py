"""The demo's beacon comparison: the DV-Hop family on the same random networks.

:func:`run_beacons` runs, through :func:`courtside.core.beacons.experiments.sweep` with the serial
executor (a few seconds, no process pool), the seed paper's 2D comparison, DV-Hop against
MB-DV-Hop (one mobile beacon) and TMB-DV-Hop (three), 100 nodes with 20 beacons in a
100 m square at R = 20, 25 and 30 m, ``TRIALS`` networks each (trial t uses seed 1 + t for
every algorithm, so the algorithms meet the same networks); and its 3D one, 3D-DV-Hop
against the multi-mobile-beacon hierarchy, 250 nodes with 25 beacons in a 50 m cube at
R = 15 m. ``bench/beacons_reference.py`` runs the same comparison over 100 seeds.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass

import numpy as np

from ..progress import Cancelled, Progress, check, report, sub_progress

TRIALS = 10
RADII = (20.0, 25.0, 30.0)
ALGORITHMS_2D = ("dv-hop", "mb-dv-hop", "tmb-dv-hop")
ALGORITHMS_3D = ("3d-dv-hop", "hierarchy")
NAMES = {"dv-hop": "DV-Hop", "mb-dv-hop": "MB-DV-Hop", "tmb-dv-hop": "TMB-DV-Hop",
         "3d-dv-hop": "3D-DV-Hop", "hierarchy": "hierarchy (3 mobile beacons)"}
COLOURS = {"dv-hop": "#7f7f7f", "mb-dv-hop": "#4f8fcf", "tmb-dv-hop": "#1f4e79"}
SETTING_2D = {"dim": 2, "region": "square", "side": 100.0, "nodes": 100, "beacons": 20}
SETTING_3D = {"dim": 3, "region": "square", "side": 50.0, "nodes": 250, "beacons": 25,
              "radius": 15.0}


@dataclass(frozen=True)
class BeaconRow:
    """One algorithm at one setting, over the trials; errors are fractions of R."""

    algorithm: str
    radius_m: float
    trials: int
    mean_error_r: float
    std_error_r: float
    min_error_r: float
    max_error_r: float
    coverage: float

    def as_dict(self) -> dict:
        def num(v: float) -> float | None:
            return float(v) if math.isfinite(v) else None

        return {"algorithm": self.algorithm, "radius_m": self.radius_m, "trials": self.trials,
                "mean_error_r": num(self.mean_error_r), "std_error_r": num(self.std_error_r),
                "min_error_r": num(self.min_error_r), "max_error_r": num(self.max_error_r),
                "coverage": num(self.coverage)}


@dataclass(frozen=True)
class BeaconsDemo:
    """Both comparisons: ``rows_2d`` (algorithm x R) and ``rows_3d`` (one setting)."""

    rows_2d: tuple[BeaconRow, ...]
    rows_3d: tuple[BeaconRow, ...]
    trials: int
    first_seed: int

    def row(self, algorithm: str, radius_m: float | None = None) -> BeaconRow:
        rows = self.rows_3d if radius_m is None else self.rows_2d
        for r in rows:
            if r.algorithm == algorithm and (radius_m is None or r.radius_m == radius_m):
                return r
        raise KeyError((algorithm, radius_m))

    def as_dict(self) -> dict:
        table = {a: {f"{r:g}": self.row(a, r).as_dict() for r in RADII} for a in ALGORITHMS_2D}
        return {"trials": self.trials, "first_seed": self.first_seed,
                "setting_2d": {**SETTING_2D, "radii_m": list(RADII)}, "table": table,
                "setting_3d": SETTING_3D,
                "table_3d": {a: self.row(a).as_dict() for a in ALGORITHMS_3D}}


def _rows(result, algorithms, radii) -> list[BeaconRow]:
    out = []
    for row in result.rows:
        r = float(row.value) if row.value is not None else float(radii)
        out.append(BeaconRow(row.algorithm, r, row.trials, *map(float, row.error),
                             float(row.coverage[0])))
    order = {a: i for i, a in enumerate(algorithms)}
    return sorted(out, key=lambda x: (order[x.algorithm], x.radius_m))


def run_beacons(*, trials: int = TRIALS, progress: Progress | None = None,
                cancelled: Cancelled | None = None) -> BeaconsDemo:
    """Run both comparisons, serially, on seeds 1 .. trials.

    Returns
    -------
    BeaconsDemo
    """
    from ..beacons import RunSpec
    from ..beacons.experiments import sweep

    check(cancelled)
    report(progress, 0.0, "comparing the beacon algorithms")
    s2 = sweep(RunSpec("dv-hop", SETTING_2D["nodes"], SETTING_2D["beacons"], RADII[0], seed=1),
               algorithms=list(ALGORITHMS_2D), vary="radius", values=list(RADII),
               trials=trials, executor="serial", progress=sub_progress(progress, 0.0, 0.55),
               cancelled=cancelled)
    check(cancelled)
    s3 = sweep(RunSpec("3d-dv-hop", SETTING_3D["nodes"], SETTING_3D["beacons"],
                       SETTING_3D["radius"], dim=3, side=SETTING_3D["side"], seed=1),
               algorithms=list(ALGORITHMS_3D), trials=trials, executor="serial",
               progress=sub_progress(progress, 0.55, 1.0), cancelled=cancelled)
    report(progress, 1.0, "beacon comparison done")
    return BeaconsDemo(tuple(_rows(s2, ALGORITHMS_2D, None)),
                       tuple(_rows(s3, ALGORITHMS_3D, SETTING_3D["radius"])), trials, 1)


def beacons_figures(b: BeaconsDemo) -> dict[str, tuple[str, bytes]]:
    """``{"errors": ("beacons-error-vs-r.png", png)}``: mean error ± std against R."""
    from ..report.figures import agg_figure, png_bytes

    fig = agg_figure(7.5, 4.6)
    ax = fig.add_subplot()
    for i, a in enumerate(ALGORITHMS_2D):
        rows = [b.row(a, r) for r in RADII]
        x = np.array(RADII) + (i - 1) * 0.35   # side by side, so the error bars do not hide
        ax.errorbar(x, [r.mean_error_r for r in rows], yerr=[r.std_error_r for r in rows],
                    marker="o", capsize=4, lw=1.6, color=COLOURS[a], label=NAMES[a])
    ax.set_xticks(RADII, [f"{r:g} m" for r in RADII])
    ax.set_xlabel("radio range R")
    ax.set_ylabel("mean localization error (fraction of R)")
    ax.set_ylim(bottom=0.0)
    ax.grid(axis="y", alpha=0.3)
    ax.set_title(f"100 nodes, 20 beacons, 100 m square: mean ± std over {b.trials} networks",
                 fontsize=10)
    ax.legend()
    return {"errors": ("beacons-error-vs-r.png", png_bytes(fig))}


def _cell(r: BeaconRow) -> str:
    return (f"{r.mean_error_r:.3f} ± {r.std_error_r:.3f} R"
            f'<div class="err">{r.mean_error_r * r.radius_m:.1f} m; range '
            f"{r.min_error_r:.3f}-{r.max_error_r:.3f}; {100 * r.coverage:.0f} % localized</div>")


def beacons_html(b: BeaconsDemo, figures: dict[str, str]) -> str:
    """The report's beacon section. ``figures``: file names by :func:`beacons_figures` key."""
    head = "".join(f"<th>R = {r:g} m</th>" for r in RADII)
    rows = [f"<tr><th>algorithm</th>{head}</tr>"]
    for a in ALGORITHMS_2D:
        rows.append(f"<tr><th>{html.escape(NAMES[a])}</th>"
                    + "".join(f'<td class="num">{_cell(b.row(a, r))}</td>' for r in RADII)
                    + "</tr>")
    rows3 = ["<tr><th>algorithm</th><th>R = 15 m</th></tr>"] + [
        f'<tr><th>{html.escape(NAMES[a])}</th><td class="num">{_cell(b.row(a))}</td></tr>'
        for a in ALGORITHMS_3D]
    mid = RADII[1]
    dv, mb, tmb = (b.row(a, mid).mean_error_r for a in ALGORITHMS_2D)
    h, d3 = b.row("hierarchy"), b.row("3d-dv-hop")
    order = "TMB-DV-Hop < MB-DV-Hop < DV-Hop" if tmb < mb < dv else \
        "not the paper's order TMB-DV-Hop < MB-DV-Hop < DV-Hop"
    fig = figures.get("errors")
    img = (f'<figure><img src="{html.escape(fig)}" alt="mean error against R">'
           "<figcaption>Mean localization error of the unknown nodes against the radio "
           "range, as a fraction of R, with its standard deviation across the networks "
           "(bars); the three algorithms see the same networks.</figcaption></figure>"
           ) if fig else ""
    return f"""<h2 id="beacons">4. Beacon localization: the DV-Hop family compared</h2>
<div class="box"><p><b>What the demo did.</b> {b.trials} random networks (seeds
{b.first_seed} to {b.first_seed + b.trials - 1}) of 100 nodes, 20 of them static beacons,
in a 100 m square, at each radio range R; every algorithm ran on the same networks. MB-DV-Hop
adds one mobile beacon and TMB-DV-Hop three, each broadcasting its position every R/2 along
a lawnmower route. In 3D, 250 nodes with 25 beacons in a 50 m cube at R = 15 m, 3D-DV-Hop
against the multi-mobile-beacon hierarchy (three mobile beacons, anchors chosen against the
common-plane problem). An error of 0.30 R means the estimate is on average 0.3 radio ranges
from the true position.</p>
<p><b>Findings.</b> At R = {mid:g} m the mean errors are DV-Hop {dv:.3f} R, MB-DV-Hop
{mb:.3f} R and TMB-DV-Hop {tmb:.3f} R: {html.escape(order)}. In 3D the hierarchy's error is
{h.mean_error_r:.3f} ± {h.std_error_r:.3f} R against 3D-DV-Hop's {d3.mean_error_r:.3f} ±
{d3.std_error_r:.3f} R. With {b.trials} networks these are indications;
<code>bench/beacons_reference.py</code> repeats them over 100.</p></div>
<h3>2D: mean error ± std over the networks (fraction of R)</h3>
<table>{"".join(rows)}</table>
{img}
<h3>3D: one setting</h3><table>{"".join(rows3)}</table>
"""


__all__ = ["BeaconRow", "BeaconsDemo", "beacons_figures", "beacons_html", "run_beacons"]
