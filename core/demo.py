"""The built-in demo: the whole calibration pipeline on a rendered courtside rig, headless.

:func:`run_demo` renders (once, then from the cache) a stereo checkerboard capture of a rig
like the seed paper's: two 640x480 cameras with f about 485 px and the paper's Table 2
distortion, 13 cm apart (its Section 4.1), the right camera turned slightly inwards. In
one pair the right camera was knocked, so the rig-consistency check has something to find.
It then detects the board, calibrates the pair with the default and the refined method,
checks the refined left camera by split halves, and writes an HTML report with figures,
``summary.json`` (``courtside.demo-report/1``), the rig files and the camera files.
"""

from __future__ import annotations

import contextlib
import hashlib
import html
import json
import os
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import __version__
from .board import detect_views
from .board_spec import BoardSpec
from .calibration.pipeline import METHODS
from .calibration.result import CalibrationResult
from .calibration.split_halves import SplitHalvesReport, split_halves
from .calibration.stereo import StereoCalibration, stereo_calibrate
from .camera import CameraModel
from .errors import CourtsideError
from .geometry import rotation_angle, rotation_from_rvec, rvec_from_rotation
from .progress import Cancelled, Progress, check, report, sub_progress

DEMO_PAIRS = 16
DEMO_SEED = 2017
BUMPED_PAIR = 11
BUMP_DEG = 2.0
BASELINE_M = 0.13
TOE_IN_DEG = 3.0
MIN_PAIRS = 8
DATA_VERSION = 1  # raise when the rendering changes, so old caches are not reused

CAMERAS = ("left", "right")
_STALE_TEMP_S = 3600.0


@dataclass(frozen=True)
class DemoScene:
    """What the demo renders: the true rig, the board and the capture."""

    left: CameraModel
    right: CameraModel
    R_right_left: np.ndarray
    t_right_left: np.ndarray
    board: BoardSpec
    n_pairs: int
    seed: int
    bumped_pairs: tuple[int, ...]
    bump_rotation_deg: float

    def parameters(self) -> dict:
        """Everything that determines the rendered images, as JSON data."""
        def cam(c: CameraModel) -> dict:
            return {"K": c.K.tolist(), "dist": c.dist.tolist(), "size": list(c.image_size)}

        return {"data_version": DATA_VERSION, "left": cam(self.left), "right": cam(self.right),
                "R_right_left": self.R_right_left.tolist(),
                "t_right_left": self.t_right_left.tolist(), "board": self.board.to_dict(),
                "n_pairs": self.n_pairs, "seed": self.seed,
                "bumped_pairs": list(self.bumped_pairs),
                "bump_rotation_deg": self.bump_rotation_deg}

    @property
    def key(self) -> str:
        """A short hash of :meth:`parameters`: the name of the cache folder."""
        text = json.dumps(self.parameters(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:12]


def demo_scene(n_pairs: int = DEMO_PAIRS) -> DemoScene:
    """The demo's courtside rig and capture.

    Parameters
    ----------
    n_pairs : int
        Stereo pairs to render (at least ``MIN_PAIRS``). Pair ``BUMPED_PAIR`` (0-based) is
        bumped; with fewer pairs than that, the second-to-last one is.

    Returns
    -------
    DemoScene
    """
    if n_pairs < MIN_PAIRS:
        raise CourtsideError(f"the demo needs at least {MIN_PAIRS} pairs, got {n_pairs}")
    from .synth import default_paper_camera

    left = default_paper_camera()
    right = CameraModel(487.9, 486.2, 322.4, 238.6, 0.0,
                        np.array([-0.0265, 0.0301, 0.0032, -0.0011, 0.0]), (640, 480))
    # The right camera stands 13 cm to the right and is turned inwards (towards -x).
    R = rotation_from_rvec(np.array([0.0, np.radians(TOE_IN_DEG), 0.0]))
    t = -R @ np.array([BASELINE_M, 0.0, 0.0])
    bumped = (min(BUMPED_PAIR, n_pairs - 2),)
    return DemoScene(left, right, R, t, BoardSpec(9, 6, 0.03), int(n_pairs), DEMO_SEED,
                     bumped, BUMP_DEG)


def default_cache_dir() -> Path:
    """The user's cache folder for courtside (``platformdirs.user_cache_dir``)."""
    import platformdirs

    return Path(platformdirs.user_cache_dir("courtside"))


# --- the demo data, rendered once and cached -----------------------------------------------
def _cache_complete(folder: Path) -> bool:
    try:
        doc = json.loads((folder / "ground_truth.json").read_text(encoding="utf-8"))
        names = [v["image"] for side in CAMERAS for v in doc[side]["views"]]
    except (OSError, ValueError, KeyError, TypeError):
        return False
    return all((folder / n).is_file() for n in names)


def _remove_tree(folder: Path, root: Path) -> None:
    """Move a folder aside (one atomic rename) and delete it."""
    try:
        trash = Path(tempfile.mkdtemp(prefix=".demo-trash-", suffix=".tmp", dir=root))
    except OSError:
        return
    with contextlib.suppress(OSError):
        os.replace(folder, trash / folder.name)
    shutil.rmtree(trash, ignore_errors=True)


def _remove_stale_temps(root: Path) -> None:
    """Delete temporary folders that interrupted runs left behind (older than an hour)."""
    now = time.time()
    for p in root.glob(".demo-*.tmp"):
        with contextlib.suppress(OSError):
            if now - p.stat().st_mtime > _STALE_TEMP_S:
                shutil.rmtree(p, ignore_errors=True)


def demo_data(scene: DemoScene, cache_dir: Path | None = None, *, refresh: bool = False,
              progress: Progress | None = None,
              cancelled: Cancelled | None = None) -> tuple[Path, bool]:
    """The folder holding the scene's rendered images, rendering them if not cached.

    The images are written by :func:`core.synth.write_stereo_capture` into a temporary
    folder beside the cache entry and renamed into place, so an interrupted run never
    leaves a half-written cache. The rendering itself (a few seconds) cannot be
    interrupted; ``cancelled`` is checked before and after it.

    Parameters
    ----------
    scene : DemoScene
    cache_dir : Path, optional
        The cache root (default :func:`default_cache_dir`); the data go to
        ``demo-<scene.key>/`` in it.
    refresh : bool
        Render again even if the cache holds the data.

    Returns
    -------
    folder : Path
    cached : bool
        Whether the data were already in the cache.
    """
    root = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    final = root / f"demo-{scene.key}"
    if not refresh and _cache_complete(final):
        return final, True
    check(cancelled)
    report(progress, 0.0, f"rendering the {scene.n_pairs} demo pairs (first run only)")
    from .synth import render_stereo_capture, write_stereo_capture

    stereo = render_stereo_capture(
        scene.left, scene.right, scene.R_right_left, scene.t_right_left, scene.board,
        scene.n_pairs, seed=scene.seed, bumped_pairs=scene.bumped_pairs,
        bump_rotation_deg=scene.bump_rotation_deg)
    check(cancelled)
    try:
        root.mkdir(parents=True, exist_ok=True)
        _remove_stale_temps(root)
        tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.", suffix=".tmp", dir=root))
    except OSError as exc:
        raise CourtsideError(f"cannot write the demo data into {root}: {exc.strerror or exc}; "
                             "check that the cache folder is writable") from exc
    try:
        write_stereo_capture(stereo, tmp)
        (tmp / "parameters.json").write_text(json.dumps(scene.parameters(), indent=1))
        if final.exists():
            _remove_tree(final, root)
        try:
            os.replace(tmp, final)
        except OSError:
            if not _cache_complete(final):  # not another run's finished copy: a real error
                raise
    except OSError as exc:
        raise CourtsideError(f"cannot write the demo data into {final}: "
                             f"{exc.strerror or exc}; check the free space and permissions"
                             ) from exc
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    report(progress, 1.0, "demo pairs rendered and cached")
    return final, False


@dataclass(frozen=True)
class _Capture:
    left_images: list[np.ndarray]
    right_images: list[np.ndarray]
    left_names: list[str]
    right_names: list[str]
    truth: dict  # the parsed ground_truth.json


def _load_capture(folder: Path) -> _Capture:
    from .io.images import read_images
    from .io.json_files import read_json

    truth = read_json(folder / "ground_truth.json", "synthetic-stereo")
    names = {s: [v["image"] for v in truth[s]["views"]] for s in CAMERAS}
    return _Capture(read_images([folder / n for n in names["left"]]),
                    read_images([folder / n for n in names["right"]]),
                    names["left"], names["right"], truth)


# --- numbers for the report ------------------------------------------------------------------
def _true_camera(truth: dict, side: str) -> CameraModel:
    c = truth[side]
    return CameraModel.from_matrix(np.array(c["camera_matrix"]), np.array(c["dist_coeffs"]),
                                   tuple(c["image_size"]))


def _intrinsics(cam: CameraModel) -> dict:
    return {"fx": cam.fx, "fy": cam.fy, "cx": cam.cx, "cy": cam.cy, "skew": cam.skew,
            "alpha_c": cam.skew / cam.fx, "dist_coeffs": [float(d) for d in cam.dist]}


def _camera_summary(res: CalibrationResult, true: CameraModel) -> dict:
    est, s = _intrinsics(res.camera), res.sigma3
    sigma = {**s.to_dict(), "alpha_c": s.skew / res.camera.fx}
    gt = _intrinsics(true)
    errors = {k: (np.subtract(est[k], gt[k]).tolist()) for k in est}
    within = {k: bool(np.all(np.abs(np.subtract(est[k], gt[k])) <= np.asarray(sigma[k]) + 1e-12))
              for k in est}
    return {**est, "uncertainty_3sigma": sigma, "rms_px": res.rms_px,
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


def _summary(scene: DemoScene, folder: Path, cached: bool, cap: _Capture,
             stereo: dict[str, StereoCalibration], halves: SplitHalvesReport,
             timings: dict[str, float], files: list[str]) -> dict:
    truth = cap.truth
    t_true = np.array(truth["t_right_left"])
    methods = {m: {side: _camera_summary(getattr(st, side), _true_camera(truth, side))
                   for side in CAMERAS} | {"stereo": _stereo_summary(st, truth)}
               for m, st in stereo.items()}
    bumped = [int(b) for b in truth["bumped_pairs"]]
    return {
        "format": "courtside.demo-report/1", "courtside_version": __version__,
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
        "timings_s": timings, "files": files,
    }


# --- the HTML report ---------------------------------------------------------------------------
_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 2em auto;
       max-width: 1100px; padding: 0 1em; color: #222; line-height: 1.45; }
h1 { font-size: 1.7em; margin-bottom: 0.2em; }
h2 { margin-top: 1.8em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: 0.6em 0 1em; font-size: 0.92em; }
th, td { border: 1px solid #ccc; padding: 0.35em 0.6em; vertical-align: top; text-align: left; }
th { background: #f0f3f7; }
td.num { font-family: ui-monospace, Consolas, monospace; white-space: nowrap; }
.err { font-size: 0.85em; color: #555; } .best { font-weight: bold; color: #1a6e1a; }
.outside { color: #c00000; } .diff { background: #fff2a8; }
.ok { color: #1a6e1a; font-weight: bold; } .bad { color: #c00000; font-weight: bold; }
.box { background: #f6f8fa; border: 1px solid #dde3ea; padding: 0.6em 1em; border-radius: 6px; }
figure { margin: 1.2em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { color: #555; font-size: 0.92em; } .small { color: #666; font-size: 0.88em; }
"""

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
            out.append(f"<h3>{m}, {side} camera</h3><ul>{items}</ul>")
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


def _html(summary: dict, figures: dict[str, str]) -> str:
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
    t = summary["timings_s"]
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>courtside demo: stereo calibration of a courtside rig</title>
<style>{_CSS}</style></head><body>
<h1>courtside demo: stereo calibration of a courtside rig</h1>
<p class="small">courtside {html.escape(summary["courtside_version"])}, all data rendered with
known ground truth; every number below can be checked against it.</p>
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

<h2>Intrinsics, the paper's Tables 2 and 3 side by side</h2>
<p class="small">Each value ± 3 sigma, and under it the error against the ground truth.
<span class="diff">Highlighted</span> values differ between the methods by more than their
3 sigma; the <span class="best">green</span> error is the smaller of the two;
a <span class="outside">red</span> error lies outside the method's own 3 sigma. Fixed
parameters have 3 sigma 0.</p>
<h3>Left camera</h3>{_camera_table("left", summary)}
<h3>Right camera</h3>{_camera_table("right", summary)}

<h2>Stereo pair</h2>
{_stereo_table(summary)}
<p><b>Flagged pairs</b></p>{_flagged_list(summary)}

<h2>Figures</h2>{figs}

<h2>Method notes</h2>{_notes(summary)}

<h2>Files</h2><ul>{"".join(f'<li><a href="{html.escape(f)}">{html.escape(f)}</a></li>'
                          for f in summary["files"])}</ul>
<p class="small">Timings: {html.escape(", ".join(f"{k} {v:.1f} s" for k, v in t.items()))}.</p>
</body></html>
"""


# --- the demo ------------------------------------------------------------------------------------
def run_demo(out_dir: Path, *, n_pairs: int = DEMO_PAIRS, cache_dir: Path | None = None,
             progress: Progress | None = None, cancelled: Cancelled | None = None) -> Path:
    """Run the whole calibration pipeline on the built-in demo data and write a report.

    Parameters
    ----------
    out_dir : Path
        Where the report goes (created if missing): ``report.html``, its PNG figures,
        ``summary.json`` (``courtside.demo-report/1``), ``rig-default.json``,
        ``rig-refined.json`` and ``camera-<left|right>-<method>.json``.
    n_pairs : int
        Stereo pairs to render (fewer make a faster, less accurate demo).
    cache_dir : Path, optional
        The cache root for the rendered images (default :func:`default_cache_dir`).
    progress : callable, optional
        ``progress(fraction, message)``.
    cancelled : callable, optional
        ``cancelled() -> bool``, checked between the stages.

    Returns
    -------
    Path
        ``out_dir / "report.html"``.

    Raises
    ------
    CancelledError
        When ``cancelled()`` says so; nothing is written into ``out_dir`` then.
    CourtsideError
        When the cache or ``out_dir`` cannot be written.
    """
    from . import report_figures as rf

    out_dir = Path(out_dir)
    timings: dict[str, float] = {}
    clock = time.perf_counter()

    def lap(name: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        timings[name] = now - clock
        clock = now

    scene = demo_scene(n_pairs)
    report(progress, 0.0, "preparing the demo data")
    data_progress = sub_progress(progress, 0.0, 0.12)
    folder, cached = demo_data(scene, cache_dir, progress=data_progress, cancelled=cancelled)
    try:
        cap = _load_capture(folder)
    except CourtsideError:  # a cache damaged on disk: render it again, once
        folder, cached = demo_data(scene, cache_dir, refresh=True, progress=data_progress,
                                   cancelled=cancelled)
        cap = _load_capture(folder)
    lap("data (cached)" if cached else "data (rendered)")
    board = scene.board
    size = (cap.left_images[0].shape[1], cap.left_images[0].shape[0])
    check(cancelled)
    ld = detect_views(cap.left_images, board, cap.left_names,
                      progress=sub_progress(progress, 0.12, 0.19), cancelled=cancelled)
    rd = detect_views(cap.right_images, board, cap.right_names,
                      progress=sub_progress(progress, 0.19, 0.26), cancelled=cancelled)
    lap("detection")
    stereo: dict[str, StereoCalibration] = {}
    for method, (a, b) in zip(METHODS, ((0.26, 0.32), (0.32, 0.66)), strict=True):
        check(cancelled)
        stereo[method] = stereo_calibrate(
            ld, rd, board, size, size, method=method, left_images=cap.left_images,
            right_images=cap.right_images, progress=sub_progress(progress, a, b),
            cancelled=cancelled)
        lap(f"stereo {method}")
    check(cancelled)
    halves = split_halves(ld, board, size, method="refined", images=cap.left_images,
                          progress=sub_progress(progress, 0.66, 0.92), cancelled=cancelled)
    lap("split halves")
    check(cancelled)
    report(progress, 0.92, "drawing the figures")
    figures = {
        "residuals": ("residuals-left.png", rf.residual_scatter_png(
            stereo["default"].left, stereo["refined"].left, camera="left")),
        "view_rms": ("view-rms.png", rf.view_rms_png(
            {side: {m: getattr(stereo[m], side) for m in METHODS} for side in CAMERAS})),
        "split_halves": ("split-halves-left.png", rf.split_halves_png(halves, size)),
        "pairs": ("rig-consistency.png", rf.pair_consistency_png(
            stereo, bumped_pairs=scene.bumped_pairs)),
    }
    lap("figures")
    from .io import save_camera, save_rig, write_bytes_atomic, write_text_atomic
    from .io.camera_file import camera_from_dict, camera_to_dict
    from .io.json_files import dumps_json
    from .io.rig_file import rig_from_dict, rig_to_dict

    rigs = {f"rig-{m}.json": stereo[m].rig for m in METHODS}
    cameras = {f"camera-{side}-{m}.json": getattr(stereo[m], side)
               for m in METHODS for side in CAMERAS}
    files = ["summary.json", *rigs, *cameras, *(name for name, _ in figures.values())]
    summary = _summary(scene, folder, cached, cap, stereo, halves, timings, files)
    summary_text = dumps_json(summary)
    page = _html(summary, {k: name for k, (name, _) in figures.items()})
    for name, rig in rigs.items():  # what save_rig and save_camera would refuse, refuse now
        rig_from_dict(rig_to_dict(rig), out_dir / name)
    for name, res in cameras.items():
        camera_from_dict(camera_to_dict(res), out_dir / name)
    check(cancelled)  # the last chance: nothing has been written yet
    report(progress, 0.97, "writing the report")
    for name, data in figures.values():
        write_bytes_atomic(out_dir / name, data)
    write_text_atomic(out_dir / "summary.json", summary_text)
    for name, rig in rigs.items():
        save_rig(out_dir / name, rig)
    for name, res in cameras.items():
        save_camera(out_dir / name, res)
    path = write_text_atomic(out_dir / "report.html", page)  # last: its presence means done
    report(progress, 1.0, f"demo report written to {path}")
    return path


__all__ = ["DEMO_PAIRS", "DemoScene", "default_cache_dir", "demo_data", "demo_scene",
           "run_demo"]
