"""The built-in demo: the whole pipeline on rendered data with known ground truth, headless.

:func:`run_demo` runs four sections and writes one report:

1. Calibration (:mod:`core.demo_calibration`). It renders (once, then from the cache) a
   stereo checkerboard capture of a rig like the seed paper's: two 640x480 cameras with f
   about 485 px and the paper's Table 2 distortion, 13 cm apart (its Section 4.1), the right
   camera turned slightly inwards. In one pair the right camera was knocked, so the
   rig-consistency check has something to find. It detects the board, calibrates the pair
   with the default and the refined method and checks the refined left camera by split
   halves.
2. Court registration (:mod:`core.demo_registration`): the rally's rig registered to the
   court from noisy clicked keypoints, against the true rig.
3. A rally (:mod:`core.demo_rally`): the review demo's bounce 4 mm outside the near
   baseline (:func:`core.review.demo.review_demo`, cached), its call against the truth.
4. Beacons (:mod:`core.demo_beacons`): DV-Hop, MB-DV-Hop and TMB-DV-Hop over R, and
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

import contextlib
import hashlib
import json
import os
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import __version__
from .board_spec import BoardSpec
from .calibration.pipeline import METHODS
from .camera import CameraModel
from .errors import CourtsideError
from .geometry import rotation_from_rvec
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




# --- the demo ------------------------------------------------------------------------------------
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
        Networks per beacon setting (default :data:`core.demo_beacons.TRIALS`).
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
    from . import demo_beacons as db
    from . import demo_calibration as dc
    from . import demo_rally as dr
    from . import demo_registration as dg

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
        cap = _load_capture(folder)
    except CourtsideError:  # a cache damaged on disk: render it again, once
        folder, cached = demo_data(scene, cache_dir, refresh=True, progress=data_progress,
                                   cancelled=cancelled)
        cap = _load_capture(folder)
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
    from .demo_report import publish, report_page
    from .io import save_camera, save_rig, write_bytes_atomic, write_text_atomic
    from .io.camera_file import camera_from_dict, camera_to_dict
    from .io.json_files import dumps_json
    from .io.rig_file import rig_from_dict, rig_to_dict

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
        rig_from_dict(rig_to_dict(rig), out_dir / name)
    for name, res in cameras.items():
        camera_from_dict(camera_to_dict(res), out_dir / name)
    check(cancelled)  # the last chance: nothing has been written yet
    report(progress, 0.97, "writing the report")

    def write(folder: Path) -> list[str]:
        for name, data in figures:
            write_bytes_atomic(folder / name, data)
        write_text_atomic(folder / "summary.json", summary_text)
        for name, rig in rigs.items():
            save_rig(folder / name, rig)
        for name, res in cameras.items():
            save_camera(folder / name, res)
        write_text_atomic(folder / "report.html", page)
        return [*files, "report.html"]  # report.html last: its presence means done

    path = publish(out_dir, write)
    report(progress, 1.0, f"demo report written to {path}")
    return path


__all__ = ["DEMO_PAIRS", "DemoScene", "default_cache_dir", "demo_data", "demo_scene",
           "run_demo"]
