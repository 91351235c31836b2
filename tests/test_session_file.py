"""Session files: round trip, schema versions, media paths, autosave sidecars, and the
result codec that stores computed results without pickle."""

from __future__ import annotations

import json
import os
import time

import numpy as np
import pytest

import courtside.core.session_file as cs
from courtside.core.errors import FormatError
from courtside.core.io.codec import from_jsonable, to_jsonable
from courtside.core.synth.rally import courtside_rig
from courtside.core.tracking.pipeline import Gap, Track, TrackPoint


def test_a_session_round_trips_atomically(tmp_path):
    s = cs.SessionFile({"beacons": {"panel": {"nodes": 120}}})
    path = cs.save_session(tmp_path / "s.json", s)
    back = cs.load_session(path)
    assert back.workspaces == s.workspaces and back.path == path
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp left


def test_a_newer_schema_is_refused_and_left_untouched(tmp_path):
    p = tmp_path / "new.json"
    p.write_text(json.dumps({"format": cs.FORMAT, "schema": cs.SCHEMA_VERSION + 1,
                             "workspaces": {}}))
    before = p.read_bytes()
    with pytest.raises(FormatError, match="newer courtside"):
        cs.load_session(p)
    assert p.read_bytes() == before


@pytest.mark.parametrize("schema", [0, -1, "1", 1.5, None, True])
def test_a_bad_schema_is_a_clear_error(tmp_path, schema):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps({"format": cs.FORMAT, "schema": schema, "workspaces": {}}))
    with pytest.raises(FormatError, match="schema"):
        cs.load_session(p)


def test_older_schemas_migrate_forward_one_step_at_a_time(monkeypatch, tmp_path):
    # schema 1 is the first layout; the mechanism is tested with a made-up schema 2
    def v1_to_v2(doc):
        doc["workspaces"] = {k: {**v, "migrated": True} for k, v in doc["workspaces"].items()}
        doc["schema"] = 2
        return doc

    monkeypatch.setattr(cs, "SCHEMA_VERSION", 2)
    monkeypatch.setitem(cs.MIGRATIONS, 1, v1_to_v2)
    p = tmp_path / "old.json"
    p.write_text(json.dumps({"format": cs.FORMAT, "schema": 1,
                             "workspaces": {"review": {"frame": 3}}}))
    s = cs.load_session(p)
    assert s.workspaces == {"review": {"frame": 3, "migrated": True}}
    assert cs.MIGRATIONS == {1: v1_to_v2}


def test_media_paths_are_relative_to_the_session(tmp_path):
    folder = tmp_path / "session"
    folder.mkdir()
    media = tmp_path / "media" / "left"
    media.mkdir(parents=True)
    stored = cs.relative_media(media, folder)
    assert stored == "../media/left"
    assert cs.resolve_media(stored, folder).resolve() == media.resolve()
    for bad in ("", None, 3, "a\x00b"):
        with pytest.raises(FormatError):
            cs.resolve_media(bad, folder)


def test_autosave_is_a_sidecar_offered_only_when_newer(tmp_path):
    data = tmp_path / "data"
    s = cs.SessionFile({"review": {"frame": 7}})
    assert cs.find_recovery(None, data) is None
    side = cs.write_autosave(s, data)          # never saved: under the data folder
    assert side.parent == data / "autosave"
    rec = cs.find_recovery(None, data)
    assert rec is not None and cs.load_recovery(rec).workspaces == s.workspaces
    path = cs.save_session(tmp_path / "work.json", s)
    side = cs.write_autosave(s, data)          # beside the session
    assert side == tmp_path / "work.autosave.json"
    assert cs.find_recovery(path, data) is not None
    t = time.time() + 5
    os.utime(path, (t, t))                     # the session is newer: nothing to recover
    assert cs.find_recovery(path, data) is None
    cs.clear_autosave(path, data)
    assert not side.exists()
    side.write_text("{ damaged")                # a damaged sidecar is not offered
    assert cs.find_recovery(path.with_name("x.json"), data) is None


def test_the_codec_stores_core_results_exactly():
    rig = courtside_rig()
    track = Track(340.0, (TrackPoint(3, 3 / 340, np.array([1.0, 2.0, 0.5]),
                                     np.array([0.1, np.nan])),), (),
                  (Gap(4, 9, "the ball was seen by the left camera only"),), 10, ("w",))
    for obj in (rig, track, {"a": (1, 2.5, None)}, {3: "x"}, [np.arange(6).reshape(2, 3)],
                float("inf")):
        text = json.dumps(to_jsonable(obj), allow_nan=False)   # strict JSON
        back = from_jsonable(json.loads(text))
        assert repr(back) == repr(obj) or _same(back, obj)


def _same(a, b) -> bool:
    return json.dumps(to_jsonable(a), sort_keys=True) == json.dumps(to_jsonable(b),
                                                                      sort_keys=True)


@pytest.mark.parametrize("doc", [
    {"__dataclass__": "os:system", "fields": {}},
    {"__dataclass__": "builtins:eval", "fields": {}},
    {"__dataclass__": "core.io.codec:to_jsonable", "fields": {}},      # not a dataclass
    {"__dataclass__": "core.rig:Rig", "fields": {"nonsense": 1}},
    {"__ndarray__": [1, 2, 3], "dtype": "object", "shape": [3]},
    {"__ndarray__": [1, 2, 3], "dtype": "float64", "shape": [2, 2]},
    {"__float__": "1e999"},
])
def test_the_codec_refuses_what_it_would_not_write(doc):
    with pytest.raises(FormatError):
        from_jsonable(doc)


def test_an_autosave_written_at_exit_says_so(tmp_path):
    data = tmp_path / "data"
    cs.write_autosave(cs.SessionFile({"beacons": {}}), data, at_exit=True)
    rec = cs.find_recovery(None, data)
    assert rec is not None and rec.at_exit
    cs.write_autosave(cs.SessionFile({"beacons": {}}), data)
    assert not cs.find_recovery(None, data).at_exit
