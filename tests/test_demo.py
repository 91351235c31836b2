"""The built-in demo: one command renders a courtside rig, calibrates it two ways and
writes a report a technician can read, with files the rest of courtside can load."""

from __future__ import annotations

import contextlib
import functools
import io
import json
import time
from pathlib import Path
from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from courtside.core import synth as core_synth
from courtside.core.cli import demo as cli_demo
from courtside.core.cli.main import main
from courtside.core.demo import cache, scene
from courtside.core.demo import run as demo
from courtside.core.errors import CancelledError, CourtsideError
from courtside.core.io import load_camera, load_rig, rig_file

PAIRS = 8  # the CLI's demo renders 16; 8 keep the test quick and still find the bump
FIGURES = ("residuals-left.png", "view-rms.png", "split-halves-left.png", "rig-consistency.png",
           "rally-closeup.png", "rally-path.png", "beacons-error-vs-r.png")
# The review rally (render + track, ~25 s) is shared with the review tests through the
# user's cache: built once, then loaded.
REVIEW_CACHE = cache.default_cache_dir()


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("cache")


def _cache_mtimes(cache_dir: Path) -> dict[str, int]:
    return {str(p.relative_to(cache_dir)): p.stat().st_mtime_ns for p in cache_dir.rglob("*")}


@pytest.fixture(scope="module")
def first_run(tmp_path_factory, cache_dir) -> SimpleNamespace:
    out = tmp_path_factory.mktemp("demo") / "report"  # not there yet: run_demo creates it
    fractions: list[float] = []
    start = time.perf_counter()
    path = demo.run_demo(out, n_pairs=PAIRS, cache_dir=cache_dir, review_cache_dir=REVIEW_CACHE,
                         progress=lambda f, _msg: fractions.append(f))
    seconds = time.perf_counter() - start
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    return SimpleNamespace(out=out, path=path, seconds=seconds, fractions=fractions,
                           summary=summary, cache=_cache_mtimes(cache_dir))


def test_the_report_and_its_files_are_written(first_run):
    assert first_run.path == first_run.out / "report.html"
    page = first_run.path.read_text(encoding="utf-8")
    assert "<h1>" in page and "Table 2" in page and "Table 3" in page
    for name in first_run.summary["files"]:
        assert (first_run.out / name).is_file(), name
        assert f'"{name}"' in page  # linked or shown by a relative path
    assert not list(first_run.out.glob(".*.tmp*"))  # no temporary files left behind


def test_progress_rises_to_one(first_run):
    assert first_run.fractions[-1] == 1.0
    assert all(b >= a - 1e-9 for a, b in zip(first_run.fractions, first_run.fractions[1:],
                                               strict=False))


def test_summary_holds_both_methods_against_the_ground_truth(first_run):
    s = first_run.summary
    assert s["format"] == "courtside.demo-report/1"
    for method in ("default", "refined"):
        for side in ("left", "right"):
            cam = s["methods"][method][side]
            assert {"fx", "fy", "cx", "cy", "dist_coeffs", "uncertainty_3sigma", "rms_px",
                    "err_px", "error_vs_truth"} <= set(cam)
            assert cam["fx"] - s["ground_truth"][side]["fx"] == pytest.approx(
                cam["error_vs_truth"]["fx"])
        stereo = s["methods"][method]["stereo"]
        assert stereo["baseline_m"] == pytest.approx(scene.BASELINE_M, rel=0.02)
        assert {"rms_px", "epipolar_px", "baseline_3sigma_m", "rigid", "flagged_pairs"} <= set(
            stereo)


@pytest.mark.parametrize("name", FIGURES)
def test_figures_are_not_blank(first_run, name):
    image = cv2.imread(str(first_run.out / name), cv2.IMREAD_COLOR)
    assert image is not None and image.shape[0] > 300 and image.shape[1] > 500
    packed = (image[..., 0].astype(np.uint32) << 16) | (image[..., 1].astype(np.uint32) << 8) \
        | image[..., 2]
    assert len(np.unique(packed)) > 20  # drawn on, not a single colour


def test_rig_and_camera_files_load(first_run):
    bumped = first_run.summary["data"]["bumped_pairs"]
    for method in ("default", "refined"):
        rig = load_rig(first_run.out / f"rig-{method}.json")
        assert rig.frame == "left" and [c.name for c in rig.cameras] == ["left", "right"]
        assert rig.stereo is not None and not rig.stereo.rigid
        assert set(bumped) <= {f.pair for f in rig.stereo.flagged_pairs}
        for side in ("left", "right"):
            assert load_camera(first_run.out / f"camera-{side}-{method}.json").method == method


def test_the_bumped_pair_is_flagged(first_run):
    s = first_run.summary
    assert s["data"]["bumped_pairs"] == [PAIRS - 2]  # fewer than 12 pairs: the last but one
    for method in ("default", "refined"):
        flagged = [f["pair"] for f in s["methods"][method]["stereo"]["flagged_pairs"]]
        assert PAIRS - 2 in flagged, method
        assert s["rig_check"][method]["bumped_found"]


def test_refined_left_focal_length_is_within_one_percent(first_run):
    s = first_run.summary
    true_fx = s["ground_truth"]["left"]["fx"]
    assert s["methods"]["refined"]["left"]["fx"] == pytest.approx(true_fx, rel=0.01)


@pytest.fixture(scope="module")
def cli_run(first_run, cache_dir, tmp_path_factory) -> SimpleNamespace:
    """``courtside demo --out DIR`` after the first run: the images are in the cache."""
    out = tmp_path_factory.mktemp("cli") / "demo"
    stdout = io.StringIO()
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(stdout):
        # The command's own defaults (16 pairs, the user's cache) swapped for the test's.
        mp.setattr(cli_demo, "run_demo",
                   functools.partial(demo.run_demo, n_pairs=PAIRS, cache_dir=cache_dir,
                                     review_cache_dir=REVIEW_CACHE))
        code = main(["demo", "--out", str(out)])
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    return SimpleNamespace(out=out, code=code, stdout=stdout.getvalue(), summary=summary,
                           cache=_cache_mtimes(cache_dir))


def test_courtside_demo_command(cli_run):
    assert cli_run.code == 0
    assert f"report: {cli_run.out / 'report.html'}" in cli_run.stdout
    assert (cli_run.out / "report.html").is_file() and (cli_run.out / "rig-refined.json").is_file()


def test_a_second_run_loads_the_cache(first_run, cli_run):
    assert not first_run.summary["data"]["from_cache"]
    assert cli_run.summary["data"]["from_cache"]
    assert cli_run.cache == first_run.cache  # nothing rendered or rewritten
    rendered = first_run.summary["timings_s"]["data (rendered)"]
    assert cli_run.summary["timings_s"]["data (cached)"] < rendered / 3
    # The same images give the same calibration.
    assert cli_run.summary["methods"]["refined"]["left"]["fx"] == pytest.approx(
        first_run.summary["methods"]["refined"]["left"]["fx"], abs=1e-9)


def test_a_cancelled_demo_writes_nothing(first_run, cache_dir, tmp_path):
    out = tmp_path / "cancelled"
    with pytest.raises(CancelledError):
        demo.run_demo(out, n_pairs=PAIRS, cache_dir=cache_dir, review_cache_dir=REVIEW_CACHE,
                      cancelled=lambda: True)
    assert not out.exists()


def test_a_demo_cancelled_in_the_beacon_section_writes_nothing(first_run, cache_dir, tmp_path):
    out = tmp_path / "cancelled"
    messages: list[str] = []

    def cancelled() -> bool:  # the Cancel button, pressed once the beacon section has begun
        return any("beacon" in m for m in messages)

    with pytest.raises(CancelledError):
        demo.run_demo(out, n_pairs=PAIRS, cache_dir=cache_dir, review_cache_dir=REVIEW_CACHE,
                      beacon_trials=2, progress=lambda _f, m: messages.append(m),
                      cancelled=cancelled)
    assert any("registered" in m for m in messages)   # the earlier sections had run
    assert not out.exists()
    assert not list(tmp_path.glob(".*.tmp"))


def test_a_failed_write_leaves_the_output_folder_as_it_was(first_run, cache_dir, tmp_path,
                                                          monkeypatch):
    out = tmp_path / "existing"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    def failing_save(path, rig):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(rig_file, "save_rig", failing_save)
    with pytest.raises(CourtsideError, match="No space left"):
        demo.run_demo(out, n_pairs=PAIRS, cache_dir=cache_dir, review_cache_dir=REVIEW_CACHE,
                      beacon_trials=2)
    assert [p.name for p in out.iterdir()] == ["notes.txt"]
    assert not list(tmp_path.glob(".*.tmp"))


def test_the_report_has_a_section_per_stage(first_run):
    page = first_run.path.read_text(encoding="utf-8")
    for anchor in ("calibration", "registration", "rally", "beacons"):
        assert f'<h2 id="{anchor}">' in page
    assert "too close to call" in page and "TMB-DV-Hop" in page


def test_the_rig_is_registered_to_the_court(first_run):
    reg = first_run.summary["registration"]
    assert reg["rms_px"] < 2.0
    assert len(reg["keypoints"]) >= 6
    assert set(reg["camera_error_mm"]) == {"left", "right"}
    assert max(reg["camera_error_mm"].values()) < 100.0   # 0.1 m
    assert reg["relative_pose"] == "refined jointly" and not reg["warnings"]


def test_the_disputed_bounce_is_called_as_it_was(first_run):
    rally = first_run.summary["rally"]
    assert rally["call"] == rally["true_call"] == "OUT"
    assert rally["line"] == "near_baseline"
    assert rally["bounce_error_mm"] < 10.0
    assert rally["true_margin_mm"] == pytest.approx(-4.0, abs=0.1)
    assert abs(rally["margin_mm"] - rally["true_margin_mm"]) < 3 * rally["sigma_mm"]
    assert 0.5 <= rally["confidence"] <= 1.0
    assert rally["too_close"] == (abs(rally["margin_mm"]) < 2 * rally["sigma_mm"])


def test_the_beacon_table_compares_the_three_algorithms(first_run):
    b = first_run.summary["beacons"]
    assert set(b["table"]) == {"dv-hop", "mb-dv-hop", "tmb-dv-hop"}
    for algorithm, by_r in b["table"].items():
        assert set(by_r) == {"20", "25", "30"}, algorithm
        for row in by_r.values():
            assert np.isfinite(row["mean_error_r"]) and 0 < row["mean_error_r"] < 1
            assert row["trials"] == b["trials"]
    assert set(b["table_3d"]) == {"3d-dv-hop", "hierarchy"}
    assert all(np.isfinite(r["mean_error_r"]) for r in b["table_3d"].values())


def test_a_failed_render_leaves_no_half_cache(tmp_path, monkeypatch):
    real_render = core_synth.render_stereo_capture

    def tiny_render(*args, **kwargs):  # two pairs are enough to start writing
        args = list(args)
        args[5] = 2
        kwargs["bumped_pairs"] = ()
        return real_render(*args, **kwargs)

    def failing_write(stereo, folder):
        (Path(folder) / "left01.png").write_bytes(b"half an image")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(core_synth, "render_stereo_capture", tiny_render)
    monkeypatch.setattr(core_synth, "write_stereo_capture", failing_write)
    with pytest.raises(CourtsideError, match="No space left"):
        cache.demo_data(scene.demo_scene(PAIRS), tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_the_cache_folder_is_named_by_the_parameters():
    assert scene.demo_scene(PAIRS).key == scene.demo_scene(PAIRS).key
    assert scene.demo_scene(PAIRS).key != scene.demo_scene(PAIRS + 1).key
    assert cache.default_cache_dir().name.lower() == "courtside"
