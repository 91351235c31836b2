"""The demo's calibration section: the paper's Tables 2 and 3 for both cameras, default and
refined, the stereo pair and the rig-consistency check, as summary numbers and HTML.

:func:`run_calibration` detects the board in the demo capture, calibrates the pair with
both methods, checks the refined left camera by split halves and draws the figures;
:func:`calibration_summary` gives the summary's calibration keys (``data``,
``ground_truth``, ``methods``, ``rig_check``, ``split_halves``) and
:func:`calibration_html` the report's section.
"""

from __future__ import annotations

import html
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..board.detection import detect_views
from ..calibration.pipeline import METHODS
from ..calibration.result import CalibrationResult
from ..calibration.split_halves import SplitHalvesReport, split_halves
from ..calibration.stereo import StereoCalibration, stereo_calibrate
from ..geometry.camera import CameraModel
from ..geometry.rotations import rotation_angle, rvec_from_rotation
from ..progress import Cancelled, Progress, check, report, sub_progress
from .cache import DemoCapture
from .scene import CAMERAS, TOE_IN_DEG, DemoScene


@dataclass(frozen=True)
class CalibrationDemo:
    """What the calibration section computed, for the summary, the report and the files."""

    scene: DemoScene
    folder: Path
    cached: bool
    capture: DemoCapture
    stereo: dict[str, StereoCalibration]  # by method
    halves: SplitHalvesReport
    figures: dict[str, tuple[str, bytes]]  # figure key -> (file name, PNG bytes)


def run_calibration(scene: DemoScene, folder: Path, cached: bool, cap: DemoCapture, *,
                    lap: Callable[[str], None] = lambda _name: None,
                    progress: Progress | None = None,
                    cancelled: Cancelled | None = None) -> CalibrationDemo:
    """Detect, calibrate both ways, check by split halves and draw the figures.

    ``lap(name)`` is called after each stage, for the timings.
    """
    from ..report import figures as rf

    board = scene.board
    size = (cap.left_images[0].shape[1], cap.left_images[0].shape[0])
    check(cancelled)
    ld = detect_views(cap.left_images, board, cap.left_names,
                      progress=sub_progress(progress, 0.0, 0.08), cancelled=cancelled)
    rd = detect_views(cap.right_images, board, cap.right_names,
                      progress=sub_progress(progress, 0.08, 0.16), cancelled=cancelled)
    lap("detection")
    stereo: dict[str, StereoCalibration] = {}
    for method, (a, b) in zip(METHODS, ((0.16, 0.23), (0.23, 0.62)), strict=True):
        check(cancelled)
        stereo[method] = stereo_calibrate(
            ld, rd, board, size, size, method=method, left_images=cap.left_images,
            right_images=cap.right_images, progress=sub_progress(progress, a, b),
            cancelled=cancelled)
        lap(f"stereo {method}")
    check(cancelled)
    halves = split_halves(ld, board, size, method="refined", images=cap.left_images,
                          progress=sub_progress(progress, 0.62, 0.92), cancelled=cancelled)
    lap("split halves")
    check(cancelled)
    report(progress, 0.92, "drawing the calibration figures")
    figures = {
        "residuals": ("residuals-left.png", rf.residual_scatter_png(
            stereo["default"].left, stereo["refined"].left, camera="left")),
        "view_rms": ("view-rms.png", rf.view_rms_png(
            {side: {m: getattr(stereo[m], side) for m in METHODS} for side in CAMERAS})),
        "split_halves": ("split-halves-left.png", rf.split_halves_png(halves, size)),
        "pairs": ("rig-consistency.png", rf.pair_consistency_png(
            stereo, bumped_pairs=scene.bumped_pairs)),
    }
    lap("calibration figures")
    report(progress, 1.0, "calibration done")
    return CalibrationDemo(scene, folder, cached, cap, stereo, halves, figures)



# --- numbers for the summary --------------------------------------------------------------
def _true_camera(truth: dict, side: str) -> CameraModel:
    c = truth[side]
    return CameraModel.from_matrix(np.array(c["camera_matrix"]), np.array(c["dist_coeffs"]),
                                   tuple(c["image_size"]), c.get("model"))


def _intrinsics(cam: CameraModel) -> dict:
    return {"fx": cam.fx, "fy": cam.fy, "cx": cam.cx, "cy": cam.cy, "skew": cam.skew,
            "alpha_c": cam.skew / cam.fx, "dist_coeffs": [float(d) for d in cam.dist]}


def _camera_summary(res: CalibrationResult, true: CameraModel) -> dict:
    est, s = _intrinsics(res.camera), res.sigma3
    sigma = {**s.to_dict(), "alpha_c": s.skew / res.camera.fx}
    gt = _intrinsics(true)
    # Coefficients of different lens models are not comparable term by term.
    keys = [k for k in est if k != "dist_coeffs" or res.camera.model == true.model]
    errors = {k: (np.subtract(est[k], gt[k]).tolist()) for k in keys}
    within = {k: bool(np.all(np.abs(np.subtract(est[k], gt[k])) <= np.asarray(sigma[k]) + 1e-12))
              for k in keys}
    return {**est, "model": res.camera.model, "uncertainty_3sigma": sigma, "rms_px": res.rms_px,
            "err_px": list(res.err_px), "views_used": sum(v.used for v in res.views),
            "views": len(res.views), "estimated_terms": list(res.estimated),
            "rejected_views": [{"image": v.image, "reason": v.rejected_because}
                               for v in res.views if not v.used],
            "notes": list(res.notes), "error_vs_truth": errors, "within_3sigma": within}


def _stereo_summary(st: StereoCalibration, truth: dict) -> dict:
    rep = st.rig.stereo
    assert rep is not None
    R_true = np.array(truth["R_right_left"])
    t_true = np.array(truth["t_right_left"])
    return {
        "rvec_rad": rvec_from_rotation(st.R_right_left).tolist(),
        "rvec_3sigma_rad": list(rep.rotation_3sigma_rad),
        "t_m": st.t_right_left.tolist(), "t_3sigma_m": list(rep.translation_3sigma_m),
        "baseline_m": rep.baseline_m, "baseline_3sigma_m": rep.baseline_3sigma_m,
        "rms_px": rep.rms_px, "epipolar_px": rep.epipolar_px, "pairs_used": rep.pairs_used,
        "rigid": rep.rigid,
        "flagged_pairs": [{"pair": f.pair, "left": f.left, "right": f.right,
                           "reason": f.reason} for f in rep.flagged_pairs],
        "pairs": [{"pair": p.pair, "rotation_deg": p.rotation_deg,
                   "translation_mm": 1000 * p.translation_m, "mahalanobis": p.mahalanobis,
                   "flagged": p.flagged} for p in st.pairs],
        "error_vs_truth": {
            "rotation_deg": float(np.degrees(rotation_angle(st.R_right_left @ R_true.T))),
            "translation_mm": float(1000 * np.linalg.norm(st.t_right_left - t_true)),
            "baseline_mm": float(1000 * (rep.baseline_m - np.linalg.norm(t_true)))},
    }


def _rig_check(stereo: dict, bumped: list[int]) -> dict:
    """Did the rig-consistency check find the bumped pairs, and only them?"""
    flagged = sorted(f["pair"] for f in stereo["flagged_pairs"])
    return {"flagged": flagged, "bumped_found": all(b in flagged for b in bumped),
            "false_alarms": [p for p in flagged if p not in bumped]}


def calibration_summary(cal: CalibrationDemo) -> dict:
    """The summary's calibration keys: data, ground_truth, methods, rig_check, split_halves."""
    scene, folder, cached, cap = cal.scene, cal.folder, cal.cached, cal.capture
    stereo, halves = cal.stereo, cal.halves
    truth = cap.truth
    t_true = np.array(truth["t_right_left"])
    methods = {m: {side: _camera_summary(getattr(st, side), _true_camera(truth, side))
                   for side in CAMERAS} | {"stereo": _stereo_summary(st, truth)}
               for m, st in stereo.items()}
    bumped = [int(b) for b in truth["bumped_pairs"]]
    return {
        "data": {"folder": str(folder), "from_cache": cached, "pairs": scene.n_pairs,
                 "seed": scene.seed, "board": scene.board.to_dict(),
                 "bumped_pairs": bumped, "bump_rotation_deg": scene.bump_rotation_deg},
        "ground_truth": {
            "left": _intrinsics(_true_camera(truth, "left")),
            "right": _intrinsics(_true_camera(truth, "right")),
            "stereo": {"rvec_rad": rvec_from_rotation(np.array(truth["R_right_left"])).tolist(),
                       "t_m": t_true.tolist(), "baseline_m": float(np.linalg.norm(t_true)),
                       "bumped_pairs": bumped}},
        "methods": methods,
        "rig_check": {m: _rig_check(methods[m]["stereo"], bumped) for m in methods},
        "split_halves": {"camera": "left", "method": "refined", "p90_px": halves.p90_px,
                         "max_px": halves.max_px, "worst_region": halves.worst_region,
                         "enough_views": halves.enough_views, "verdict": halves.verdict},
    }



# --- the HTML section --------------------------------------------------------------------
_ROWS = (("fc", ("fx", "fy"), "{:.3f}"), ("cc", ("cx", "cy"), "{:.3f}"),
         ("alpha_c", ("alpha_c",), "{:.5f}"), ("kc", ("dist_coeffs",), "{:.5f}"))


def _vec(values, fmt: str, classes=None) -> str:
    parts = []
    for i, v in enumerate(values):
        text = html.escape(fmt.format(float(v)))
        cls = classes[i] if classes else ""
        parts.append(f'<span class="{cls}">{text}</span>' if cls else text)
    return parts[0] if len(parts) == 1 else "[" + ", ".join(parts) + "]"


def _flat(d: dict, keys) -> np.ndarray:
    return np.concatenate([np.atleast_1d(np.asarray(d[k], float)) for k in keys])


def _camera_table(side: str, summary: dict) -> str:
    ms = {m: summary["methods"][m][side] for m in METHODS}
    gt = summary["ground_truth"][side]
    head = ("<tr><th>parameter</th><th>default (the paper's Table 2)</th>"
            "<th>refined (the paper's Table 3)</th><th>ground truth</th></tr>")
    rows = [head]
    for label, keys, fmt in _ROWS:
        val = {m: _flat(ms[m], keys) for m in METHODS}
        sig = {m: _flat(ms[m]["uncertainty_3sigma"], keys) for m in METHODS}
        err = {m: _flat(ms[m]["error_vs_truth"], keys) for m in METHODS}
        differ = np.abs(val["default"] - val["refined"]) > np.maximum(sig["default"],
                                                                      sig["refined"]) + 1e-12
        cells = []
        for m, other in (("default", "refined"), ("refined", "default")):
            best = np.abs(err[m]) < np.abs(err[other]) - 1e-12
            outside = np.abs(err[m]) > sig[m] + 1e-12
            vcls = ["diff" if d else "" for d in differ]
            ecls = [" ".join(c for c, on in (("best", b), ("outside", o)) if on)
                    for b, o in zip(best, outside, strict=True)]
            cells.append(f'<td class="num">{_vec(val[m], fmt, vcls)} ± {_vec(sig[m], fmt)}'
                         f'<div class="err">error {_vec(err[m], "{:+" + fmt[2:], ecls)}</div>'
                         "</td>")
        rows.append(f"<tr><th>{label}</th>{''.join(cells)}"
                    f'<td class="num">{_vec(_flat(gt, keys), fmt)}</td></tr>')
    errs = "".join(f'<td class="num">{_vec(ms[m]["err_px"], "{:.5f}")}</td>' for m in METHODS)
    rows.append(f"<tr><th>err (px)</th>{errs}<td></td></tr>")
    for label, fn in (("RMS (px)", lambda s: f'{s["rms_px"]:.4f}'),
                      ("views used", lambda s: f'{s["views_used"]} of {s["views"]}'),
                      ("distortion terms", lambda s: ", ".join(s["estimated_terms"]))):
        cells = "".join(f'<td class="num">{html.escape(fn(ms[m]))}</td>' for m in METHODS)
        rows.append(f"<tr><th>{label}</th>{cells}<td></td></tr>")
    return f"<table>{''.join(rows)}</table>"


def _stereo_table(summary: dict) -> str:
    st = {m: summary["methods"][m]["stereo"] for m in METHODS}
    gt = summary["ground_truth"]["stereo"]
    mm = [1000.0] * 3

    def cell(s: dict) -> list[str]:
        e = s["error_vs_truth"]
        verdict = ('<span class="ok">rigid during capture</span>' if s["rigid"] else
                   f'<span class="bad">NOT rigid: {len(s["flagged_pairs"])} pair(s) flagged '
                   "and left out</span>")
        return [f'{_vec(s["rvec_rad"], "{:.5f}")} ± {_vec(s["rvec_3sigma_rad"], "{:.5f}")}'
                f'<div class="err">error {e["rotation_deg"]:.4f}°</div>',
                f'{_vec(np.multiply(s["t_m"], mm), "{:.3f}")} ± '
                f'{_vec(np.multiply(s["t_3sigma_m"], mm), "{:.3f}")}'
                f'<div class="err">error {e["translation_mm"]:.3f} mm</div>',
                f'{1000 * s["baseline_m"]:.3f} ± {1000 * s["baseline_3sigma_m"]:.3f}'
                f'<div class="err">error {e["baseline_mm"]:+.3f} mm</div>',
                f'{s["rms_px"]:.4f}', f'{s["epipolar_px"]:.4f}', str(s["pairs_used"]), verdict]

    truth = [_vec(gt["rvec_rad"], "{:.5f}"), _vec(np.multiply(gt["t_m"], mm), "{:.3f}"),
             f'{1000 * gt["baseline_m"]:.3f}', "", "", "",
             f'pair(s) {", ".join(map(str, gt["bumped_pairs"]))} bumped']
    labels = ["om: R as Rodrigues vector (rad)", "T (mm)", "baseline (mm)", "RMS (px)",
              "epipolar error (px)", "pairs used", "rig"]
    cols = [cell(st[m]) for m in METHODS] + [truth]
    rows = ["<tr><th>right from left</th><th>default</th><th>refined</th>"
            "<th>ground truth</th></tr>"]
    for i, label in enumerate(labels):
        rows.append(f"<tr><th>{html.escape(label)}</th>"
                    + "".join(f'<td class="num">{c[i]}</td>' for c in cols) + "</tr>")
    return f"<table>{''.join(rows)}</table>"


def _flagged_list(summary: dict) -> str:
    items = []
    for m in METHODS:
        flagged = summary["methods"][m]["stereo"]["flagged_pairs"]
        if not flagged:
            items.append(f"<li><b>{m}</b>: no pair flagged</li>")
        for f in flagged:
            items.append(f"<li><b>{m}</b>: pair {f['pair']} ({html.escape(f['left'])} / "
                         f"{html.escape(f['right'])}): {html.escape(f['reason'])}</li>")
    return f"<ul>{''.join(items)}</ul>"


def _notes(summary: dict) -> str:
    out = []
    for m in METHODS:
        for side in CAMERAS:
            s = summary["methods"][m][side]
            notes = list(s["notes"]) + [f"skipped {v['image']}: {v['reason']}"
                                        for v in s["rejected_views"]]
            if not notes:
                notes = ["no notes: this method estimates all five distortion terms on the "
                         "detected corners as they are"]
            items = "".join(f"<li>{html.escape(n)}</li>" for n in notes)
            out.append(f"<h4>{m}, {side} camera</h4><ul>{items}</ul>")
    return "".join(out)


def _rig_finding(method: str, check: dict, bumped: list[int]) -> str:
    b = ", ".join(map(str, bumped))
    found = (f"The {method} method flagged the bumped pair {b}" if check["bumped_found"] else
             f"The {method} method missed the bumped pair {b}")
    alarms = check["false_alarms"]
    if not alarms:
        return found + (" and nothing else." if check["bumped_found"] else ".")
    return (found + f", and also pair{'s' if len(alarms) > 1 else ''} "
            f"{', '.join(map(str, alarms))}, which {'were' if len(alarms) > 1 else 'was'} not "
            "bumped (a false alarm).")


def calibration_html(summary: dict, figures: dict[str, str]) -> str:
    """The report's calibration section (HTML, from its first heading on).

    Parameters
    ----------
    summary : dict
        The demo summary (its calibration keys are read).
    figures : dict of str to str
        Figure key (``residuals``, ``view_rms``, ``split_halves``, ``pairs``) to file name.
    """
    d = summary["data"]
    bumped = d["bumped_pairs"]
    b0 = bumped[0]
    checks = summary["rig_check"]
    fx = {m: summary["methods"][m]["left"]["error_vs_truth"]["fx"] for m in METHODS}
    fx_true = summary["ground_truth"]["left"]["fx"]
    sh = summary["split_halves"]
    finding = " ".join(_rig_finding(m, checks[m], bumped) for m in METHODS)
    cache = "loaded from the cache" if d["from_cache"] else "rendered and cached"
    captions = {
        "residuals": "Reprojection error of the left camera, detected minus projected corner "
                     "position, one colour per view, same axes for both methods (the paper's "
                     "Figs. 4 and 5). The refined method fits the control points it "
                     "re-localized itself, so its residuals are smaller partly by "
                     "construction: the errors against the ground truth in the tables are "
                     "the fair comparison.",
        "view_rms": "RMS reprojection error of every view, both cameras and both methods.",
        "split_halves": "Split halves: the refined left calibration repeated on two halves "
                        "of the views; where they disagree, more views are needed.",
        "pairs": "Rig consistency: the relative pose each pair gives on its own, against "
                 "the rig's. Red pairs were flagged and left out of the stereo solve; the "
                 "shaded pair is the one bumped in the rendering.",
    }
    figs = "".join(f'<figure><img src="{html.escape(src)}" alt="{html.escape(captions[k])}">'
                   f"<figcaption>{html.escape(captions[k])}</figcaption></figure>"
                   for k, src in figures.items())
    return f"""<h2 id="calibration">1. Stereo calibration of a courtside rig</h2>
<div class="box"><p><b>What the demo did.</b> It rendered {d["pairs"]} synchronized stereo
pairs of a {d["board"]["cols"]}x{d["board"]["rows"]} inner-corner checkerboard with
{1000 * d["board"]["square_m"]:.0f} mm squares (colour-asymmetric, so corner 0 is the same in
every view) seen by two 640x480 cameras like the paper's (f about 485 px, its Table 2
distortion on the left, a slightly different one on the right), 13 cm apart as in its
Section 4.1, the right camera turned {TOE_IN_DEG:g}° inwards. In pair {b0} (0-based: images
left{b0 + 1:02d}.png / right{b0 + 1:02d}.png) the right camera was knocked by
{d["bump_rotation_deg"]:g}° between shots, so the rig-consistency check has something to find.
The images were {cache} ({html.escape(d["folder"])}). It then detected the board in every
image, calibrated both cameras and the pair with the <b>default</b> method (Zhang + LM with the
full 5-term distortion, what OpenCV gives) and the <b>refined</b> one (outlier rejection,
control points refined in fronto-parallel views, distortion terms chosen by cross-validation),
and checked the refined left camera by split halves.</p>
<p><b>Findings.</b> {html.escape(finding)} Left camera fx: default
{fx_true + fx["default"]:.3f} px, refined {fx_true + fx["refined"]:.3f} px against the true
{fx_true:.3f} px (errors {fx["default"]:+.3f} and {fx["refined"]:+.3f} px). Split halves:
{html.escape(sh["verdict"])}.</p></div>

<h3>Intrinsics, the paper's Tables 2 and 3 side by side</h3>
<p class="small">Each value ± 3 sigma, and under it the error against the ground truth.
<span class="diff">Highlighted</span> values differ between the methods by more than their
3 sigma; the <span class="best">green</span> error is the smaller of the two;
a <span class="outside">red</span> error lies outside the method's own 3 sigma. Fixed
parameters have 3 sigma 0.</p>
<h4>Left camera</h4>{_camera_table("left", summary)}
<h4>Right camera</h4>{_camera_table("right", summary)}

<h3>Stereo pair</h3>
{_stereo_table(summary)}
<p><b>Flagged pairs</b></p>{_flagged_list(summary)}

<h3>Figures</h3>{figs}

<h3>Method notes</h3>{_notes(summary)}

"""


__all__ = ["CalibrationDemo", "calibration_html", "calibration_summary", "run_calibration"]
