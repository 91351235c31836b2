"""The review demo: a rendered rally whose bounce is a close call, built once and cached."""

from __future__ import annotations

import json
import time

import numpy as np

from courtside.core.demo.cache import default_cache_dir
from courtside.core.demo.review import (
    DATA_VERSION,
    demo_from,
    remove_earlier_versions,
    review_demo,
)
from courtside.core.review import open_review


def test_review_demo_builds_a_close_call_and_reuses_its_cache():
    # The user's cache, shared with the other tests that open the demo: built once a run
    # (the build itself is locked, so parallel test workers wait for one another).
    root = default_cache_dir()
    demo = review_demo()
    assert demo.rig_path.parent == root / f"review-demo-v{DATA_VERSION}"
    truth = json.loads(demo.truth_path.read_text())
    assert truth["line"] == "near_baseline"
    assert abs(demo.true_margin_mm) < 10.0

    s = open_review(demo.rig_path, demo.left_dir, demo.right_dir, demo.track_path)
    try:
        assert len(s.track.bounces) >= 1
        b = min(s.track.bounces, key=lambda x: abs(x.t - truth["bounce"]["t"]))
        assert np.linalg.norm(b.xy - np.array(truth["bounce"]["xy"])) < 0.010
        assert s.left.size == (1280, 720) and len(s.left) == s.track.frames
    finally:
        s.close()

    t0 = time.perf_counter()
    again = review_demo()
    assert time.perf_counter() - t0 < 3.0
    assert again == demo
    assert not list(root.glob(f".review-demo-v{DATA_VERSION}.*.tmp"))                # no temp left


def test_an_incomplete_review_demo_is_not_reused(tmp_path):

    folder = tmp_path / f"review-demo-v{DATA_VERSION}"
    (folder / "left").mkdir(parents=True)
    (folder / "truth.json").write_text('{"true_margin_m": -0.004}')
    assert demo_from(folder) is None


def test_earlier_versions_of_the_demo_are_removed(tmp_path):
    # run after a build: each earlier version is some 450 MB nobody reads any more
    for name in (f"review-demo-v{DATA_VERSION - 1}", "review-demo-v1", "review-demo-vX"):
        (tmp_path / name / "left").mkdir(parents=True)
    current = tmp_path / f"review-demo-v{DATA_VERSION}"
    current.mkdir()
    (tmp_path / "review-demo-v9999").write_text("a file, not a demo")
    remove_earlier_versions(tmp_path)
    left = sorted(p.name for p in tmp_path.iterdir() if not p.name.startswith("."))
    assert left == sorted([current.name, "review-demo-v9999", "review-demo-vX"])
    assert not list(tmp_path.glob(".demo-trash-*"))
