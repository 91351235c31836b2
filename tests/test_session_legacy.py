"""A session written by courtside 0.1 (modules at the top level, types stored as
``core.…:Class``) opens exactly after the move to the ``courtside`` namespace."""

from __future__ import annotations

import json
from pathlib import Path

from courtside.core.io.codec import from_jsonable, to_jsonable
from courtside.core.io.result_types import LEGACY_TAGS
from courtside.core.session_file import load_session

LEGACY = Path(__file__).parent / "data" / "session-v1-legacy"
EXPECTED = json.loads((LEGACY / "expected.json").read_text(encoding="utf-8"))


def _tags(doc, out: set[str]) -> set[str]:
    if isinstance(doc, dict):
        if "__dataclass__" in doc:
            out.add(doc["__dataclass__"])
        for v in doc.values():
            _tags(v, out)
    elif isinstance(doc, list):
        for v in doc:
            _tags(v, out)
    return out


def _retagged(doc):
    """The old document with each legacy type name replaced by its tag."""
    if isinstance(doc, dict):
        return {k: (LEGACY_TAGS[v] if k == "__dataclass__" else _retagged(v))
                for k, v in doc.items()}
    if isinstance(doc, list):
        return [_retagged(v) for v in doc]
    return doc


def test_every_legacy_type_name_in_the_old_file_has_an_alias():
    doc = json.loads((LEGACY / "session.json").read_text(encoding="utf-8"))
    tags = _tags(doc, set())
    assert tags == set(EXPECTED["dataclass_tags"])
    assert tags <= set(LEGACY_TAGS)


def test_the_old_results_decode_and_encode_back_identically():
    session = load_session(LEGACY / "session.json")
    for name in ("calibration", "beacons"):
        state = session.workspaces[name]
        stored = state["outcome"] if name == "calibration" else state["sweep"]
        decoded = {k: from_jsonable(v, where=k) for k, v in stored.items()}
        assert {k: to_jsonable(v) for k, v in decoded.items()} == _retagged(stored)


def test_the_old_calibration_figures_are_exactly_those_it_was_saved_with():
    session = load_session(LEGACY / "session.json")
    out = session.workspaces["calibration"]["outcome"]
    results = from_jsonable(out["results"])
    for cam, methods in EXPECTED["cameras"].items():
        for method, want in methods.items():
            r = results[cam][method]
            assert (r.camera.fx, r.camera.fy, r.camera.cx, r.camera.cy) == (
                want["fx"], want["fy"], want["cx"], want["cy"])
            assert list(r.camera.dist) == want["dist_coeffs"]
            assert r.rms_px == want["rms_px"]
            assert [v.rms_px for v in r.views] == want["views_rms_px"]
    stereo = from_jsonable(out["stereo"])
    for method, want in EXPECTED["stereo"].items():
        st = stereo[method]
        assert st.rig.stereo.rms_px == want["rms_px"]
        assert st.rig.stereo.baseline_m == want["baseline_m"]
        assert st.rig.stereo.rigid == want["rigid"]
