"""Calibration on OpenCV's own sample photographs (``shared/data/real/opencv-left``)."""

import cv2
import numpy as np
import pytest

from courtside.core.board.detection import detect_views
from courtside.core.board.spec import BoardSpec
from courtside.core.calibration.pipeline import calibrate
from courtside.core.errors import CalibrationError
from courtside.core.files.images import read_images

BOARD = BoardSpec(9, 6, 0.03)


@pytest.fixture(scope="module")
def capture(opencv_left):
    images = read_images(opencv_left)
    return images, detect_views(images, BOARD, [p.name for p in opencv_left])


def test_every_view_of_the_sample_set_is_detected(capture):
    _, dets = capture
    assert all(d.found for d in dets), [d.reason for d in dets if not d.found]


def test_default_method_agrees_with_opencv_on_the_same_corners(capture):
    _images, dets = capture
    ours = calibrate(dets, BOARD, (640, 480), method="default").camera
    obj = [BOARD.object_points().astype(np.float32)] * len(dets)
    img = [d.corners.astype(np.float32) for d in dets]
    _, K, _, _, _ = cv2.calibrateCamera(obj, img, (640, 480), None, None)
    got = np.array([ours.fx, ours.fy, ours.cx, ours.cy])
    want = np.array([K[0, 0], K[1, 1], K[0, 2], K[1, 2]])
    assert np.max(np.abs(got - want)) < 0.05


def test_refined_focal_length_matches_the_published_value(capture):
    images, dets = capture
    res = calibrate(dets, BOARD, (640, 480), method="refined", images=images)
    assert abs(res.camera.fx - 532.8) / 532.8 < 0.005
    assert res.sigma3.fx > 0 and res.sigma3.dist[4] == 0.0  # k3 left out, so fixed
    assert "k3" not in res.estimated
    assert len(res.views) == len(dets) and all(v.rms_px is not None for v in res.views if v.used)


def test_refined_fits_the_corners_better_than_default(capture):
    images, dets = capture
    d = calibrate(dets, BOARD, (640, 480), method="default")
    r = calibrate(dets, BOARD, (640, 480), method="refined", images=images)
    assert r.rms_px < d.rms_px


def test_fewer_than_three_views_is_refused(capture):
    _, dets = capture
    with pytest.raises(CalibrationError, match="at least 3"):
        calibrate(dets[:2], BOARD, (640, 480))


def test_uncertainty_follows_the_matlab_toolbox(capture):
    _, dets = capture
    res = calibrate(dets, BOARD, (640, 480), method="default")
    # 3 sigma of fx for this set, as Bouguet's toolbox reports it, is about 1.7 px.
    assert 0.8 < res.sigma3.fx < 3.0
    assert res.err_px[0] > 0 and res.err_px[1] > 0


def test_a_thin_prism_that_moves_the_principal_point_off_the_lens_is_not_chosen():
    """A narrow capture (f ~1100 px at 640x480, 14 views): OpenCV's 12 terms predict the
    held-out views best only by trading the thin prism against a principal point 280 px
    below the centre; the refined method does not choose it, and says why."""
    from tests.conftest import real_set

    paths = sorted(real_set("stereo-wide").glob("left*.jpg"))
    images = read_images(paths)
    board = BoardSpec(9, 6, 0.024)
    dets = detect_views(images, board)
    w, h = images[0].shape[1], images[0].shape[0]
    res = calibrate(dets, board, (w, h), method="refined", images=images)
    assert abs(res.camera.cx - (w - 1) / 2) < 0.25 * w
    assert abs(res.camera.cy - (h - 1) / 2) < 0.25 * h
    assert "pinhole-opencv12" in res.notes[0] and "(principal point implausible)" in res.notes[0]
