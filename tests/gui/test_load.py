"""Under load (issue 8), fast enough for CI: a 500-image session opens without reading
every image, a long video streams through the review's frame reader in bounded memory, and
a 100,000-node network is drawn decimated, quickly, and says so. The full figures are
``bench/load_test.py``'s."""

from __future__ import annotations

import os
import shutil
import time
from dataclasses import replace

import cv2
import numpy as np
import pytest

from courtside.core.board.detection import detect_corners
from courtside.core.board.spec import BoardSpec
from courtside.core.files.images import read_gray
from courtside.core.synth import default_paper_camera, render_capture, write_capture

BOARD = BoardSpec(9, 6, 0.03)


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


@pytest.fixture
def env(tmp_path, monkeypatch):
    monkeypatch.setenv("COURTSIDE_DATA_DIR", str(tmp_path / "data"))
    return tmp_path


def window(qtbot):
    from courtside.app.main import build_window

    w = build_window(demo=False)
    w.errors = []
    w.show_error = lambda title, msg: w.errors.append((title, msg))
    w.ask_recover = lambda rec: False
    w.locate_media = lambda p: None
    qtbot.addWidget(w)
    w.resize(1400, 900)
    w.show()
    return w


def test_500_image_session_opens_quickly_without_reading_every_image(qtbot, env):
    src = write_capture(render_capture(default_paper_camera(), BOARD, 3, seed=4), env / "r")
    dets = [detect_corners(read_gray(p), BOARD, name=p.name) for p in src]
    folder = env / "images"
    folder.mkdir()
    w = window(qtbot)
    cal = w.calibration
    cal.model.set_board(BOARD)
    cam = cal.model.camera("left")
    for k in range(500):
        p = folder / f"view{k:03d}.png"
        shutil.copyfile(src[k % 3], p)
        cam.detections[cam.add(p.name, None, p)] = replace(dets[k % 3], image=p.name)
    cal.model.viewsChanged.emit()
    cal.go(2)
    path = w.sessions.save_as(str(env / "session.json"))
    assert path is not None

    w2 = window(qtbot)
    t0 = time.perf_counter()
    assert w2.sessions.open(str(path))
    strip = w2.calibration.review_page.strip
    qtbot.waitUntil(lambda: 0 in strip.model()._cache, timeout=10_000)
    seconds = time.perf_counter() - t0
    cam2 = w2.calibration.model.camera("left")
    assert len(cam2) == 500 and w2.errors == []
    assert seconds < 5.0, f"opening 500 images took {seconds:.1f} s (about 0.3 s here)"
    held = sum(im is not None for im in cam2.images)
    assert held <= 20, f"{held} full images were read to open the session"
    bar = strip.horizontalScrollBar()
    bar.setValue(bar.maximum())           # scroll to the end: thumbnails are not kept as
    qtbot.waitUntil(lambda: 499 in strip.model()._cache, timeout=10_000)   # full images
    assert sum(im is not None for im in cam2.images) <= 20


def test_long_video_streams_through_the_frame_reader_in_bounded_memory(tmp_path):
    from courtside.core.review.frames import FrameReader

    path = tmp_path / "long.avi"
    frames = []
    for k in range(8):                         # a ball moving over a grey court
        img = np.full((240, 320, 3), 90, np.uint8)
        cv2.circle(img, (40 + 30 * k, 120), 6, (40, 220, 230), -1)
        frames.append(img)
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 340.0, (320, 240))
    n = 2000                                   # 460 MB if every frame were kept
    for i in range(n):
        out.write(frames[i % len(frames)])
    out.release()
    with FrameReader(path) as reader:
        assert len(reader) == n
        reader.read(0)
        before = rss_mb()
        for slot in range(n):
            assert reader.read(slot) is not None
        for slot in (1999, 10, 1000, 1990):   # jumps back and far ahead
            assert reader.read(slot).shape == (240, 320, 3)
        grown = rss_mb() - before
        assert len(reader._cache) <= reader.cache_frames
    assert grown < 60, f"resident memory grew {grown:.0f} MB over {n} frames"


def test_100000_node_network_is_drawn_decimated_quickly_and_says_so(qtbot):
    from courtside.widgets.network_view import LINK_BUDGET, NODE_BUDGET, NetworkPicture, NetworkView

    rng = np.random.default_rng(1)
    n = 100_000
    pos = rng.uniform(0, 3162, (n, 2))
    beacon = np.zeros(n, bool)
    beacon[:300] = True
    est = pos + rng.normal(0, 5, (n, 2))
    est[beacon] = np.nan
    est[300:1300] = np.nan                     # 1,000 unlocalized nodes
    err = np.where(np.isfinite(est[:, 0]), rng.uniform(0, 1, n), np.nan)
    links = rng.integers(0, n, (500_000, 2))
    view = NetworkView()
    qtbot.addWidget(view)
    view.resize(1000, 800)
    view.show()
    qtbot.wait(20)
    t0 = time.perf_counter()
    view.set_picture(NetworkPicture(pos, beacon, est, err, links, title="100,000 nodes"))
    view.repaint()
    seconds = time.perf_counter() - t0
    assert seconds < 3.0, f"drawing 100,000 nodes took {seconds:.1f} s (about 0.2 s here)"
    assert view.decimated
    assert view.nodes_shown == NODE_BUDGET and view.links_shown == LINK_BUDGET
    note = view.note_label.text()
    assert view.note_label.isVisibleTo(view)
    assert f"showing {NODE_BUDGET:,} of {n - 300:,} unknown nodes" in note
    assert "links decimated" in note
    assert len(view._unloc_item.data) > 0     # unlocalized nodes still shown, sampled
