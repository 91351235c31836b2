"""A session saved by courtside 0.1 (before the ``courtside`` namespace) opens in today's
application with every computed result as it was saved, and nothing recomputed."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

LEGACY = Path(__file__).resolve().parents[1] / "data" / "session-v1-legacy"


@pytest.fixture
def legacy_copy(tmp_path, monkeypatch):
    monkeypatch.setenv("COURTSIDE_DATA_DIR", str(tmp_path / "data"))
    folder = tmp_path / "legacy"
    shutil.copytree(LEGACY, folder)   # the app may write an autosave beside the session
    return folder


def test_an_old_session_opens_with_its_results_and_no_recalibration(qtbot, legacy_copy,
                                                                    monkeypatch):
    import courtside.app.calibration.view_model as view_model
    from courtside.app.main import build_window

    monkeypatch.setattr(view_model, "run_calibration",
                        lambda *a, **k: pytest.fail("reopening recalibrated"))
    expected = json.loads((legacy_copy / "expected.json").read_text(encoding="utf-8"))
    w = build_window(demo=False)
    w.errors = []
    w.show_error = lambda title, msg: w.errors.append((title, msg))
    w.locate_media = lambda p: pytest.fail(f"asked where {p} went")
    qtbot.addWidget(w)
    assert w.sessions.open(str(legacy_copy / "session.json"))
    outcome = w.calibration.model.outcome
    assert outcome is not None and not w.errors
    for cam, methods in expected["cameras"].items():
        for method, want in methods.items():
            got = outcome.results[cam][method]
            assert (got.camera.fx, got.camera.fy, got.camera.cx, got.camera.cy) == (
                want["fx"], want["fy"], want["cx"], want["cy"])
            assert list(got.camera.dist) == want["dist_coeffs"]
            assert [v.rms_px for v in got.views] == want["views_rms_px"]
    for method, want in expected["stereo"].items():
        assert outcome.stereo[method].rig.stereo.baseline_m == want["baseline_m"]
    assert len(w.calibration.model.cameras[0]) == 9     # the media were found
    assert w.beacons.panel.nodes.value() == expected["beacons"]["nodes"]
    means = [r.error[0] for r in w.beacons.model.summary.rows]
    assert means == expected["beacons"]["summary_means"]
