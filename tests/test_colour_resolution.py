"""Whether frames carry their colour at full resolution: lossless renders do, the same frames
through JPEG's 4:2:0 do not, a grey frame says nothing; the detector and its process report
it."""

import queue

import cv2
import numpy as np

from courtside.core.synth.ball_frames import iter_ball_frames
from courtside.core.tracking.colour_resolution import (
    FULL_COLOUR_ABOVE,
    chroma_detail,
    full_colour,
)
from courtside.core.tracking.detection import BallDetector
from courtside.core.tracking.parallel import detect_worker

SIZE = (640, 360)


def _frames(n: int):
    return [f for f, _, _ in iter_ball_frames(n, image_size=SIZE, seed=4)]


def _court(seed: int = 0) -> np.ndarray:
    """A court with a line, textured, and a sensor's noise in each colour."""
    rng = np.random.default_rng(seed)
    w, h = SIZE
    img = np.empty((h, w, 3))
    img[:] = (140.0, 110.0, 70.0)
    img[:, 300:306] = 235.0
    img += rng.normal(0, 4.0, (h, w, 1)) + rng.normal(0, 3.0, (h, w, 3))
    return np.clip(np.round(img), 0, 255).astype(np.uint8)


def _jpeg(frame: np.ndarray, factor: int = cv2.IMWRITE_JPEG_SAMPLING_FACTOR_420) -> np.ndarray:
    _, buf = cv2.imencode(".jpg", frame, [cv2.IMWRITE_JPEG_QUALITY, 95,
                                          cv2.IMWRITE_JPEG_SAMPLING_FACTOR, factor])
    return cv2.imdecode(buf, cv2.IMREAD_COLOR)


def test_lossless_colour_is_full_and_4_2_0_or_4_2_2_colour_is_not():
    frame = _court()
    assert chroma_detail(frame) > 1.2 * FULL_COLOUR_ABOVE
    for factor in (cv2.IMWRITE_JPEG_SAMPLING_FACTOR_420, cv2.IMWRITE_JPEG_SAMPLING_FACTOR_422):
        assert chroma_detail(_jpeg(frame, factor)) < 0.8 * FULL_COLOUR_ABOVE
    grey = cv2.cvtColor(cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY), cv2.COLOR_GRAY2BGR)
    assert np.isnan(chroma_detail(grey))
    assert full_colour([np.nan, np.nan]) is None
    assert full_colour([]) is None


def test_the_detector_reports_the_colour_of_its_frames():
    noise = _court(1).astype(np.int16) - _court(2).astype(np.int16)   # a sensor's, per colour
    frames = [np.clip(f + noise, 0, 255).astype(np.uint8) for f in _frames(70)]
    for convert, expected in ((lambda f: f, True), (_jpeg, False)):
        det = BallDetector(image_size=SIZE)
        assert det.full_colour is None
        for i, f in enumerate(frames):
            det.detect(convert(f), i)
        assert det.full_colour is expected


def test_the_detector_process_sends_the_colour_before_its_end():
    frames = _frames(3)

    def source():
        return enumerate(frames)

    q: queue.Queue = queue.Queue()
    threads = cv2.getNumThreads()
    try:
        detect_worker(source, 0, SIZE, None, q)
    finally:
        cv2.setNumThreads(threads)   # the worker sets one thread for its own process
    messages = []
    while not q.empty():
        messages.append(q.get())
    kinds = [k for k, _ in messages]
    assert kinds[-1] == "end" and "colour" in kinds
