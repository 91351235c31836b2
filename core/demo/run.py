"""The built-in demo: the whole pipeline on rendered data with known ground truth, headless.

:func:`run_demo` runs four sections and writes one report:

1. Calibration (:mod:`.calibration`). It renders (once, then from the cache) a
   stereo checkerboard capture of a rig like the seed paper's: two 640x480 cameras with f
   about 485 px and the paper's Table 2 distortion, 13 cm apart (its Section 4.1), the right
   camera turned slightly inwards. In one pair the right camera was knocked, so the
   rig-consistency check has something to find. It detects the board, calibrates the pair
   with the default and the refined method and checks the refined left camera by split
   halves.
2. Court registration (:mod:`.registration`): the rally's rig registered to the
   court from noisy clicked keypoints, against the true rig.
3. A rally (:mod:`.rally`): the review demo's bounce 4 mm outside the near
   baseline (:func:`.review.review_demo`, cached), its call against the truth.
4. Beacons (:mod:`.beacons`): DV-Hop, MB-DV-Hop and TMB-DV-Hop over R, and
   3D-DV-Hop against the hierarchy, on the same seeded networks.

It writes ``report.html`` with PNG figures, the rig files and the camera files of the
calibration, and ``summary.json`` (``courtside.demo-report/1``) with the keys:

- ``format``, ``courtside_version``;
- ``data``, ``ground_truth``, ``methods`` (per method: ``left``, ``right``, ``stereo``),
  ``rig_check``, ``split_halves``: the calibration section;
- ``registration``: ``keypoints`` clicked, ``click_sigma_px``, ``prior_sigma`` (of the
  relative pose), ``per_point_px[camera][keypoint]``, ``rms_px``, ``camera_error_mm``
  (registered optical centre against the true one), ``camera_positions_m``,
  ``true_positions_m``, ``relative_pose`` (refined jointly or held fixed),
  ``relative_pose_moved_deg`` / ``_mm`` / ``_sigmas``, ``relative_error_vs_truth``
  (``before_deg``, ``before_mm``, ``after_deg``, ``after_mm``), ``warnings``;
- ``rally``: ``call``, ``true_call``, ``line``, ``margin_mm`` and ``sigma_mm`` (signed,
  positive inside, 1 sigma), ``confidence``, ``too_close``, ``true_margin_mm``,
  ``bounce_error_mm``, ``xy_m``, ``true_xy_m``, ``sigma_xy_mm``, ``footprint_radius_mm``,
  ``t_s``, ``true_t_s``, ``speed_in_kmh``, ``speed_out_kmh``, ``points``, ``frames``,
  ``from_cache``, ``folder``;
- ``beacons``: ``trials``, ``first_seed``, ``setting_2d``, ``table[algorithm][R]`` (for
  ``dv-hop``, ``mb-dv-hop``, ``tmb-dv-hop`` at R = ``"20"``, ``"25"``, ``"30"``: ``mean_error_r``,
  ``std_error_r``, ``min_error_r``, ``max_error_r`` as fractions of R, ``coverage``),
  ``setting_3d``, ``table_3d[algorithm]`` (``3d-dv-hop``, ``hierarchy``);
- ``timings_s`` (seconds per stage), ``files`` (every file written, relative to the report).
"""
from __future__ import annotations

import time
from pathlib import Path

from .. import __version__
from ..calibration.pipeline import METHODS
from ..errors import CourtsideError
from ..files.atomic import write_bytes_atomic, write_text_atomic
from ..files.json_writing import dumps_json
from ..io import camera_file, rig_file
from ..progress import Cancelled, Progress, check, report, sub_progress
from ..report.html import publish, report_page
from . import beacons as db
from . import calibration as dc
from . import rally as dr
from . import registration as dg
from .cache import demo_data, load_capture
from .scene import CAMERAS, DEMO_PAIRS, demo_scene


def run_demo(out_dir: Path, *, n_pairs: int = DEMO_PAIRS, cache_dir: Path | None = None,
             review_cache_dir: Path | None = None, beacon_trials: int | None = None,
             progress: Progress | None = None, cancelled: Cancelled | None = None) -> Path:
    """Run the whole pipeline on the built-in demo data and write a report.

    Parameters
    ----------
    out_dir : Path
        Where the report goes (created if missing): ``report.html``, its PNG figures,
        ``summary.json`` (``courtside.demo-report/1``, its keys in the module docstring),
        ``rig-default.json``, ``rig-refined.json`` and ``camera-<left|right>-<method>.json``.
    n_pairs : int
        Stereo pairs to render (fewer make a faster, less accurate demo).
    cache_dir : Path, optional
        The cache root for the rendered images (default :func:`default_cache_dir`).
    review_cache_dir : Path, optional
        The cache root for the review demo's rally (default: ``cache_dir``). Its first
        build renders and tracks the rally, about 25 s.
    beacon_trials : int, optional
        Networks per beacon setting (default :data:`.beacons.TRIALS`).
    progress : callable, optional
        ``progress(fraction, message)``.
    cancelled : callable, optional
        ``cancelled() -> bool``, checked between the stages and the sections.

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
    data_progress = sub_progress(progress, 0.0, 0.08)
    folder, cached = demo_data(scene, cache_dir, progress=data_progress, cancelled=cancelled)
    try:
        cap = load_capture(folder)
    except CourtsideError:  # a cache damaged on disk: render it again, once
        folder, cached = demo_data(scene, cache_dir, refresh=True, progress=data_progress,
                                   cancelled=cancelled)
        cap = load_capture(folder)
    lap("data (cached)" if cached else "data (rendered)")
    cal = dc.run_calibration(scene, folder, cached, cap, lap=lap,
                             progress=sub_progress(progress, 0.08, 0.55), cancelled=cancelled)
    check(cancelled)
    reg = dg.run_registration(progress=sub_progress(progress, 0.55, 0.58), cancelled=cancelled)
    lap("court registration")
    check(cancelled)
    rally, loaded = dr.run_rally(review_cache_dir if review_cache_dir is not None else cache_dir,
                                 progress=sub_progress(progress, 0.58, 0.82),
                                 cancelled=cancelled)
    lap("rally (cached)" if rally.from_cache else "rally (rendered and tracked)")
    check(cancelled)
    beacons = db.run_beacons(trials=beacon_trials or db.TRIALS,
                             progress=sub_progress(progress, 0.82, 0.93), cancelled=cancelled)
    lap("beacons")
    check(cancelled)
    report(progress, 0.93, "drawing the figures")
    rally_figs = dr.rally_figures(rally, loaded)
    beacon_figs = db.beacons_figures(beacons)
    lap("figures")
    stereo = cal.stereo
    rigs = {f"rig-{m}.json": stereo[m].rig for m in METHODS}
    cameras = {f"camera-{side}-{m}.json": getattr(stereo[m], side)
               for m in METHODS for side in CAMERAS}
    figures = [*cal.figures.values(), *rally_figs.values(), *beacon_figs.values()]
    files = ["summary.json", *rigs, *cameras, *(name for name, _ in figures)]
    summary = {"format": "courtside.demo-report/1", "courtside_version": __version__,
               **dc.calibration_summary(cal), "registration": reg.as_dict(),
               "rally": rally.as_dict(), "beacons": beacons.as_dict(),
               "timings_s": timings, "files": files}
    summary_text = dumps_json(summary)

    def names(figs: dict[str, tuple[str, bytes]]) -> dict[str, str]:
        return {k: name for k, (name, _) in figs.items()}

    page = report_page(summary, [dc.calibration_html(summary, names(cal.figures)),
                           dg.registration_html(reg, {}), dr.rally_html(rally, names(rally_figs)),
                           db.beacons_html(beacons, names(beacon_figs))])
    for name, rig in rigs.items():  # what save_rig and save_camera would refuse, refuse now
        rig_file.rig_from_dict(rig_file.rig_to_dict(rig), out_dir / name)
    for name, res in cameras.items():
        camera_file.camera_from_dict(camera_file.camera_to_dict(res), out_dir / name)
    check(cancelled)  # the last chance: nothing has been written yet
    report(progress, 0.97, "writing the report")

    def write(folder: Path) -> list[str]:
        for name, data in figures:
            write_bytes_atomic(folder / name, data)
        write_text_atomic(folder / "summary.json", summary_text)
        for name, rig in rigs.items():
            rig_file.save_rig(folder / name, rig)
        for name, res in cameras.items():
            camera_file.save_camera(folder / name, res)
        write_text_atomic(folder / "report.html", page)
        return [*files, "report.html"]  # report.html last: its presence means done

    path = publish(out_dir, write)
    report(progress, 1.0, f"demo report written to {path}")
    return path
