"""Recording a live session: segments that the review and track readers number as the
session did (dropped frames left as holes), the ring, a full disk, a folder that cannot be
written, and clips cut around a bounce whose frames are the recorded ones."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

from courtside.core.live.recording import (
    Recorder,
    RecordingError,
    check_record_folder,
    extract_clip,
    read_manifest,
    recorded_slots,
    write_manifest,
)
from courtside.core.review.frames import FrameReader
from courtside.core.tracking.frames import FrameStream

FPS = 100.0
SIZE = (64, 48)


def frame(slot: int) -> np.ndarray:
    """A frame that says its slot: a flat grey level (JPEG keeps it to a level or two)."""
    return np.full((SIZE[1], SIZE[0], 3), (slot * 7) % 200 + 20, np.uint8)


def level(img: np.ndarray) -> int:
    return round(float(img.mean()))


def record(folder, camera: int, slots, **kw) -> Recorder:
    rec = Recorder(folder, camera, FPS, SIZE, start_at=time.monotonic(), blocking=True, **kw)
    for s in slots:
        rec.offer(s, time.monotonic(), frame(s))
    rec.close()
    return rec


def new_recording(tmp_path, segment_s: float = 30.0):
    folder = check_record_folder(tmp_path / "rec", FPS)
    write_manifest(folder, FPS, keep_minutes=None, started="now", segment_s=segment_s)
    return folder


def test_the_readers_number_recorded_frames_as_the_session_did(tmp_path):
    folder = new_recording(tmp_path)
    slots = [s for s in range(120) if s not in (5, 6, 40, 41, 42, 99)]
    rec = record(folder, 0, slots)
    assert rec.recorded == len(slots) and rec.skipped == 0 and rec.warning is None
    video = folder / "left" / "segment_000000.mkv"
    assert video.exists() and not list((folder / "left").glob("*.part"))
    reader = FrameReader(video)
    assert reader.slots.tolist() == slots
    assert reader.fps == pytest.approx(FPS)
    for s in (0, 7, 43, 119):
        assert abs(level(reader.read(s)) - level(frame(s))) <= 2
    assert reader.read(41) is None
    for s in slots[::-7] + slots[3::11]:      # jumps back and far ahead land on the slot
        reader.clear_cache()
        assert abs(level(reader.read(s)) - level(frame(s))) <= 2, s
    reader.close()
    stream = FrameStream(video)
    assert [s for s, _ in stream] == slots
    assert stream.truncation is None        # the holes are drops, not a truncated file
    rows = (folder / "left" / "segment_000000.csv").read_text().splitlines()
    assert rows[0] == "slot,t_s" and [int(r.split(",")[0]) for r in rows[1:]] == slots


def test_segments_roll_over_and_the_ring_keeps_the_last_minutes(tmp_path):
    folder = new_recording(tmp_path, segment_s=1.0)
    record(folder, 0, range(1000), keep_minutes=3.0 / 60.0, segment_s=1.0)
    kept = sorted(p.name for p in (folder / "left").glob("*.mkv"))
    # 3 s kept, plus the segment being written when the oldest went
    assert kept == [f"segment_{k:06d}.mkv" for k in range(6, 10)]
    assert len(list((folder / "left").glob("*.csv"))) == 4
    assert recorded_slots(folder) == (600, 999)
    with FrameReader(folder / "left" / "segment_000009.mkv") as reader:   # not from slot 0
        assert reader.slots.tolist() == list(range(100))
        assert abs(level(reader.read(37)) - level(frame(937))) <= 2


def test_without_a_ring_every_segment_is_kept(tmp_path):
    folder = new_recording(tmp_path, segment_s=1.0)
    record(folder, 0, range(350), segment_s=1.0)
    assert len(list((folder / "left").glob("*.mkv"))) == 4


def test_a_full_disk_stops_the_recording_with_a_warning(tmp_path):
    folder = new_recording(tmp_path)
    rec = record(folder, 0, range(50), reserve_bytes=2**62)
    assert rec.recorded == 0 and rec.skipped == 50
    assert rec.warning is not None and "full" in rec.warning and "calling goes on" in \
        rec.warning


def test_a_ring_on_a_full_disk_deletes_before_it_stops(tmp_path):
    folder = new_recording(tmp_path, segment_s=1.0)
    rec = record(folder, 0, range(250), keep_minutes=1.0, segment_s=1.0,
                 reserve_bytes=2**62)
    assert rec.warning is not None and "full" in rec.warning


def test_the_detector_behind_means_frames_are_skipped_not_queued(tmp_path):
    folder = new_recording(tmp_path)
    rec = Recorder(folder, 0, FPS, SIZE, start_at=time.monotonic(), busy=lambda: True)
    for s in range(30):
        rec.offer(s, time.monotonic(), frame(s))
    rec.close()
    assert rec.recorded == 0 and rec.skipped == 30


def test_a_folder_that_cannot_be_written_or_holds_a_recording_is_refused(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    with pytest.raises(RecordingError, match="cannot be written"):
        check_record_folder(blocker / "rec", FPS)
    folder = new_recording(tmp_path)
    with pytest.raises(RecordingError, match="already holds a recording"):
        check_record_folder(folder, FPS)
    with pytest.raises(RecordingError, match="fps"):
        check_record_folder(tmp_path / "fast", 600.0)
    with pytest.raises(RecordingError, match="not a courtside recording"):
        read_manifest(tmp_path)


def test_a_clip_starts_at_a_slot_both_cameras_hold(tmp_path):
    folder = new_recording(tmp_path, segment_s=1.0)
    record(folder, 0, [s for s in range(300) if s != 151], segment_s=1.0)
    record(folder, 1, [s for s in range(300) if s not in (150, 152)], segment_s=1.0)
    clip = extract_clip(folder, 150, 260, tmp_path / "clip")
    assert clip.first_slot == 153       # 150: right dropped; 151: left; 152: right
    assert clip.frames == 260 - 153 + 1
    for path in (clip.left, clip.right):
        with FrameReader(path) as reader:
            assert reader.slots[0] == 0 and reader.last_slot == 260 - 153
            for s in (0, 50, 107):    # across the segment boundary at 200
                assert abs(level(reader.read(s)) - level(frame(153 + s))) <= 2
    with pytest.raises(RecordingError, match="no frame of both cameras"):
        extract_clip(folder, 400, 500, tmp_path / "none")


def test_the_manifest_says_what_was_recorded(tmp_path):
    folder = new_recording(tmp_path, segment_s=2.0)
    doc = json.loads((folder / "recording.json").read_text())
    assert doc["format"] == "courtside.recording/1" and doc["fps"] == FPS
    assert doc["segment_s"] == 2.0 and doc["cameras"] == ["left", "right"]


def test_under_pressure_both_cameras_record_the_same_slots(tmp_path):
    """A recorder that must skip frames raises the stride both share: the two cameras then
    keep the same slots (stereo pairs at a lower rate), not two unrelated halves."""
    import multiprocessing

    folder = new_recording(tmp_path)
    stride = multiprocessing.Value("i", 1)
    pressed = {"on": True}
    t0 = time.monotonic()
    recs = [Recorder(folder, 0, FPS, SIZE, start_at=t0, busy=lambda: pressed["on"],
                     stride=stride),
            Recorder(folder, 1, FPS, SIZE, start_at=t0, stride=stride)]
    for s in range(600):
        pressed["on"] = s < 300                  # the left detector is behind for 3 s
        for rec in recs:
            rec.offer(s, t0 + s / FPS, frame(s))  # (the frames' clock: 1 s = 100 slots)
        for rec in recs:     # each frame handled before the next (a busy machine in CI
            deadline = time.monotonic() + 5.0    # would otherwise fill the queue)
            while rec.recorded + rec.skipped <= s and time.monotonic() < deadline:
                time.sleep(0.0005)
    for rec in recs:
        rec.close()
    k = stride.value
    assert k > 1
    kept = []
    for cam in ("left", "right"):
        rows = (folder / cam / "segment_000000.csv").read_text().splitlines()[1:]
        slots = [int(r.split(",")[0]) for r in rows]
        with FrameReader(folder / cam / "segment_000000.mkv") as reader:
            assert (reader.slots + slots[0]).tolist() == slots    # as the session numbered
        kept.append({s for s in slots if s >= 400})
    assert kept[1] and all(s % k == 0 for s in kept[1])
    assert kept[0] == kept[1]
