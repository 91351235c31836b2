"""From rendered rallies seen by two courtside cameras to 3D points and called bounces."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from courtside.core.cli.main import main
from courtside.core.errors import CourtsideError
from courtside.core.geometry.rig import Rig
from courtside.core.io import save_rig
from courtside.core.io.track_file import load_track
from courtside.core.synth.rally import RallyRenderer, courtside_rig
from courtside.core.tracking.physics import simulate_shot
from courtside.core.tracking.pipeline import track_frames

RIG = courtside_rig()


def _rally(v0=(-30.0, -0.8, 3.2), w0=(0.0, -150.0, 0.0), p0=(10.0, 1.0, 1.0), seed=1,
           duration=0.9):
    shot = simulate_shot(np.array(p0), np.array(v0), np.array(w0), duration, n_bounces_max=1)
    frames = list(RallyRenderer(RIG, shot, fps=340, seed=seed).frames())
    return shot, frames


@pytest.fixture(scope="module")
def rally():
    return _rally()


def test_bounce_is_located_within_millimetres_and_called(rally):
    shot, frames = rally
    left = [(t.frame, f["left"]) for f, t in frames]
    right = [(t.frame, f["right"]) for f, t in frames]
    track = track_frames(RIG, left, right, 340.0)
    truth = {t.frame: t.xyz for _, t in frames}
    err = np.array([np.linalg.norm(p.xyz - truth[p.frame]) for p in track.points])
    assert len(track.points) > 0.6 * len(frames)
    assert np.sqrt(np.mean(err ** 2)) < 0.005
    assert len(track.bounces) == 1
    b = track.bounces[0]
    assert np.linalg.norm(b.xy - shot.bounces[0].xy) < 0.005
    assert b.call.call == "IN" and b.sigma_m.max() < 0.02
    assert 40 < b.speed_in_kmh < 120


def test_tracking_refuses_a_rig_not_registered_to_the_court(rally):
    _, _frames = rally
    rig = Rig(RIG.cameras, "left")
    with pytest.raises(CourtsideError, match="register-court"):
        track_frames(rig, [], [], 340.0)


def test_videos_of_different_lengths_are_tracked_with_a_warning(rally):
    _, frames = rally
    left = [(t.frame, f["left"]) for f, t in frames]
    right = [(t.frame, f["right"]) for f, t in frames[:-40]]
    track = track_frames(RIG, left, right, 340.0)
    assert track.warnings and "differ in length" in track.warnings[0]


def test_no_ball_anywhere_is_a_clear_error():
    blank = [(i, np.zeros((720, 1280, 3), np.uint8)) for i in range(10)]
    with pytest.raises(CourtsideError, match="no ball"):
        track_frames(RIG, blank, blank, 340.0)


def test_courtside_track_writes_the_track_file(tmp_path, capsys, rally):
    _, frames = rally
    for side in ("left", "right"):
        (tmp_path / side).mkdir()
        for f, t in frames[120:260]:       # fast PNG compression: the test is the command
            cv2.imwrite(str(tmp_path / side / f"{t.frame:05d}.png"), f[side],
                        [cv2.IMWRITE_PNG_COMPRESSION, 1])
    rig_path = tmp_path / "rig.json"
    save_rig(rig_path, RIG)
    out = tmp_path / "track.json"
    code = main(["track", "--rig", str(rig_path), "--left", str(tmp_path / "left"),
                 "--right", str(tmp_path / "right"), "--fps", "340", "--out", str(out)])
    assert code == 0
    doc = json.loads(out.read_text())
    assert doc["format"] == "courtside.track/1" and doc["fps"] == 340
    assert doc["points"] and set(doc["points"][0]) >= {"frame", "t", "xyz", "reproj_px"}
    assert doc["bounces"] and doc["bounces"][0]["call"] in ("IN", "OUT")
    assert set(doc["bounces"][0]) >= {"t", "xy", "sigma_m", "cov_m2", "call", "line",
                                      "margin_m", "confidence"}
    cov = np.array(doc["bounces"][0]["cov_m2"])
    assert np.allclose(np.sqrt(np.diag(cov)), doc["bounces"][0]["sigma_m"])
    # --offset auto is the default: genlocked renders give an offset of 0
    sync = doc["sync"]
    assert sync["method"] == "estimated" and abs(sync["offset_frames"]) < 0.05
    assert 0 < sync["offset_3sigma_frames"] < 0.1
    printed = capsys.readouterr().out
    assert "bounce at" in printed and "camera offset" in printed
    back = load_track(out)
    assert back.sync.offset_frames == pytest.approx(sync["offset_frames"])
    assert np.allclose(back.bounces[0].cov_xy, cov)


@pytest.mark.parametrize("bad", ["soon", "nan", "inf"])
def test_courtside_track_refuses_an_offset_that_is_not_a_number(tmp_path, capsys, bad):
    rig_path = tmp_path / "rig.json"
    save_rig(rig_path, RIG)
    with pytest.raises(SystemExit) as exc:
        main(["track", "--rig", str(rig_path), "--left", str(tmp_path), "--right",
              str(tmp_path), "--fps", "340", "--offset", bad, "--out", str(tmp_path / "t.json")])
    assert exc.value.code == 2
    assert "auto" in capsys.readouterr().err


def test_courtside_track_refuses_a_corrupt_video(tmp_path, capsys):
    bad = tmp_path / "left.avi"
    bad.write_bytes(b"RIFF not a video")
    rig_path = tmp_path / "rig.json"
    save_rig(rig_path, RIG)
    code = main(["track", "--rig", str(rig_path), "--left", str(bad), "--right", str(bad),
                 "--fps", "340", "--out", str(tmp_path / "t.json")])
    assert code == 2 and "not a readable video" in capsys.readouterr().err
    assert not (tmp_path / "t.json").exists()


def test_a_serve_is_called_against_its_service_box():
    # A serve from the far baseline towards the near-left box: its first bounce is judged
    # against the box's lines, not the whole court's.
    shot = simulate_shot(np.array([11.9, -0.8, 2.7]), np.array([-45.0, 2.1, -4.0]),
                         np.array([0.0, -100.0, 0.0]), 0.55, n_bounces_max=1)
    rend = RallyRenderer(RIG, shot, fps=340, seed=4)
    frames = list(rend.frames())
    left = [(t.frame, f["left"]) for f, t in frames]
    right = [(t.frame, f["right"]) for f, t in frames]
    rally = track_frames(RIG, left, right, 340.0)
    serve = track_frames(RIG, left, right, 340.0, serve_box="near_left")
    assert rally.bounces and serve.bounces
    from courtside.core.court.model import signed_margin
    from courtside.core.tracking.line_call import contact_radius

    b = shot.bounces[0]
    r = contact_radius(abs(b.v_in[2]))
    want, _ = signed_margin(b.xy, "singles", serve_box="near_left", footprint_radius_m=r)
    got = serve.bounces[0].call
    assert got.call == ("IN" if want >= 0 else "OUT")
    assert abs(got.margin_m - want) < 0.01
    assert serve.bounces[0].call.margin_m != rally.bounces[0].call.margin_m


def test_a_rally_is_written_as_image_folders_with_ground_truth(tmp_path):
    shot = simulate_shot(np.array([5.0, 0.0, 1.0]), np.array([-20.0, 0.0, 1.0]),
                         np.zeros(3), 0.05)
    n = RallyRenderer(RIG, shot, fps=340, seed=5).write(tmp_path)
    assert n == len(list((tmp_path / "left").glob("*.png"))) == len(
        list((tmp_path / "right").glob("*.png")))
    doc = json.loads((tmp_path / "ground_truth.json").read_text())
    assert doc["format"] == "courtside.synthetic-rally/1" and len(doc["frames"]) == n


def test_dropped_frames_are_gaps_and_do_not_shift_the_pairing(rally):
    shot, frames = rally
    dropped = {150, 151, 152, 230}
    left = [(t.frame, f["left"]) for f, t in frames]
    right = [(t.frame, f["right"]) for f, t in frames if t.frame not in dropped]
    track = track_frames(RIG, left, right, 340.0)
    assert any("right camera dropped 4 frame(s)" in w for w in track.warnings)
    assert not {p.frame for p in track.points} & dropped
    assert any(g.first_frame <= 150 and g.last_frame >= 152 and "dropped" in g.reason
               for g in track.gaps)
    truth = {t.frame: t.xyz for _, t in frames}
    err = np.array([np.linalg.norm(p.xyz - truth[p.frame]) for p in track.points])
    assert np.sqrt(np.mean(err ** 2)) < 0.005      # every later pair is still in step
    assert np.linalg.norm(track.bounces[0].xy - shot.bounces[0].xy) < 0.005


def test_frame_slots_come_from_file_numbers_and_video_timestamps(tmp_path):
    from courtside.core.tracking.frames import FrameStream

    img = np.full((32, 48, 3), 90, np.uint8)
    for n in (10, 11, 13, 14, 17):
        cv2.imwrite(str(tmp_path / f"cam_{n:06d}.png"), img)
    assert [s for s, _ in FrameStream(tmp_path)] == [0, 1, 3, 4, 7]
    assert [s for s, _ in FrameStream(tmp_path, offset=1)] == [0, 2, 3, 6]
    (tmp_path / "x").mkdir()
    for name in ("a.png", "b.png", "c.png"):      # no numbers: counted in order
        cv2.imwrite(str(tmp_path / "x" / name), img)
    assert [s for s, _ in FrameStream(tmp_path / "x")] == [0, 1, 2]
    video = tmp_path / "v.avi"
    w = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 340, (48, 32))
    for _ in range(6):
        w.write(img)
    w.release()
    assert [s for s, _ in FrameStream(video)] == list(range(6))


def test_pairing_by_slot_reports_drops_and_the_shorter_stream():
    from courtside.core.tracking.sync import SyncReport, pair_by_slot

    rep = SyncReport()
    got = list(pair_by_slot([(0, "a"), (1, "b"), (3, "d"), (4, "e")],
                            [(0, "A"), (2, "C"), (3, "D")], rep))
    assert got == [(0, "a", "A"), (1, "b", None), (2, None, "C"), (3, "d", "D")]
    assert rep.dropped == {"left": [2], "right": [1]}
    assert rep.ended_first == "right"
    text = " ".join(rep.warnings())
    assert "left camera dropped 1 frame(s)" in text and "right video ended first" in text
