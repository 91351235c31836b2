"""``courtside live`` as a user runs it: frame folders played through the detector processes
and the caller, CALLS.jsonl written line by line, the same calls as ``courtside track``; and
each bad input refused with a message before anything runs."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from courtside.core.cli.main import main
from courtside.core.geometry.rig import Rig
from courtside.core.io.rig_file import save_rig
from courtside.core.io.track_file import load_track
from courtside.core.synth.rally import RallyRenderer, courtside_rig
from courtside.core.tracking.physics import simulate_shot

RIG = courtside_rig()


@pytest.fixture(scope="module")
def footage(tmp_path_factory):
    """A rendered rally around its bounce as two PNG folders, and the rig."""
    root = tmp_path_factory.mktemp("live")
    shot = simulate_shot(np.array([10.0, 1.0, 1.0]), np.array([-30.0, -0.8, 3.2]),
                         np.array([0.0, -150.0, 0.0]), 0.9, n_bounces_max=1)
    for side in ("left", "right"):
        (root / side).mkdir()
    for f, t in RallyRenderer(RIG, shot, fps=340, seed=1).frames():
        if 120 <= t.frame < 260:
            for side in ("left", "right"):
                cv2.imwrite(str(root / side / f"{t.frame:05d}.png"), f[side],
                            [cv2.IMWRITE_PNG_COMPRESSION, 1])
    rig = root / "rig.json"
    save_rig(rig, RIG)
    return root, rig


def test_live_calls_the_bounce_as_track_does(footage, capsys):
    root, rig = footage
    calls = root / "calls.jsonl"
    code = main(["live", "--rig", str(rig), "--left", str(root / "left"), "--right",
                 str(root / "right"), "--fps", "340", "--pace", "asap", "--offset", "0",
                 "--calls", str(calls)])
    out = capsys.readouterr().out
    assert code == 0, out
    lines = [json.loads(s) for s in calls.read_text().splitlines()]
    assert lines, out
    for doc in lines:
        assert set(doc) >= {"t", "frame", "xy", "call", "line", "margin_m", "sigma_m",
                            "confidence", "latency_s"}
    assert "provisional" in out and "frame pairs" in out
    track = root / "track.json"
    assert main(["track", "--rig", str(rig), "--left", str(root / "left"), "--right",
                 str(root / "right"), "--fps", "340", "--offset", "0", "--out",
                 str(track)]) == 0
    tracked = load_track(track).bounces
    # the last word on each bounce: a correction replaces the provisional line
    last: dict[int, dict] = {}
    for doc in lines:
        last[doc.get("corrects", doc["frame"])] = doc
    assert len(last) == len(tracked) == 1
    (doc,), (b,) = last.values(), tracked
    assert (doc["call"], doc["line"]) == (b.call.call, b.call.line)
    assert doc["margin_m"] == pytest.approx(b.call.margin_m, abs=2e-3)


def test_a_rig_not_registered_to_the_court_is_refused(footage, tmp_path, capsys):
    root, _ = footage
    rig = tmp_path / "rig.json"
    save_rig(rig, Rig(RIG.cameras, "left"))
    code = main(["live", "--rig", str(rig), "--left", str(root / "left"), "--right",
                 str(root / "right"), "--fps", "340"])
    assert code == 2 and "register-court" in capsys.readouterr().err


def test_a_source_that_cannot_be_opened_is_named(footage, tmp_path, capsys):
    root, rig = footage
    code = main(["live", "--rig", str(rig), "--left", str(tmp_path / "nothing"), "--right",
                 str(root / "right"), "--fps", "340"])
    err = capsys.readouterr().err
    assert code == 2 and "left source" in err and "nothing" in err


def test_a_source_of_another_size_or_frame_rate_is_refused(footage, tmp_path, capsys):
    root, rig = footage
    small = tmp_path / "small.avi"
    w = cv2.VideoWriter(str(small), cv2.VideoWriter_fourcc(*"MJPG"), 100.0, (320, 240))
    for _ in range(5):
        w.write(np.zeros((240, 320, 3), np.uint8))
    w.release()
    code = main(["live", "--rig", str(rig), "--left", str(root / "left"), "--right",
                 str(small), "--fps", "340"])
    err = capsys.readouterr().err
    assert code == 2 and "320x240" in err and "100 fps" in err


def test_a_calls_file_that_cannot_be_written_is_refused(footage, tmp_path, capsys):
    root, rig = footage
    code = main(["live", "--rig", str(rig), "--left", str(root / "left"), "--right",
                 str(root / "right"), "--fps", "340",
                 "--calls", str(tmp_path / "no" / "calls.jsonl")])
    assert code == 2 and "cannot be written" in capsys.readouterr().err


def test_recorded_footage_gives_the_same_calls(footage, tmp_path, capsys):
    """``--record``: both cameras' frames in MJPG segments that track (and the review)
    read as the session numbered them, and that give the same call."""
    root, rig = footage
    rec, calls = tmp_path / "rec", tmp_path / "calls.jsonl"
    code = main(["live", "--rig", str(rig), "--left", str(root / "left"), "--right",
                 str(root / "right"), "--fps", "340", "--pace", "asap", "--offset", "0",
                 "--record", str(rec), "--calls", str(calls)])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "recorded 140 left frames" in out and "recorded 140 right frames" in out
    doc = json.loads((rec / "recording.json").read_text())
    assert doc["format"] == "courtside.recording/1" and doc["fps"] == 340.0
    last: dict[int, dict] = {}
    for line in calls.read_text().splitlines():
        d = json.loads(line)
        last[d.get("corrects", d["frame"])] = d
    track = tmp_path / "track.json"
    assert main(["track", "--rig", str(rig), "--left",
                 str(rec / "left" / "segment_000000.mkv"), "--right",
                 str(rec / "right" / "segment_000000.mkv"), "--fps", "340", "--offset", "0",
                 "--out", str(track)]) == 0
    (b,) = load_track(track).bounces
    (d,) = last.values()
    assert (d["call"], d["line"]) == (b.call.call, b.call.line)
    assert d["margin_m"] == pytest.approx(b.call.margin_m, abs=2e-3)


def test_a_record_folder_that_cannot_be_written_is_refused(footage, tmp_path, capsys):
    root, rig = footage
    (tmp_path / "a-file").write_text("x")
    code = main(["live", "--rig", str(rig), "--left", str(root / "left"), "--right",
                 str(root / "right"), "--fps", "340",
                 "--record", str(tmp_path / "a-file" / "rec")])
    assert code == 2 and "cannot be written" in capsys.readouterr().err
    code = main(["live", "--rig", str(rig), "--left", str(root / "left"), "--right",
                 str(root / "right"), "--fps", "340", "--record-minutes", "5"])
    assert code == 2 and "--record DIR" in capsys.readouterr().err
