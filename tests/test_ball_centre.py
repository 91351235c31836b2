"""The ball's sub-pixel centre where the court beneath it is not one colour: a white line
crossed by the edge of a shadow (four colours round the ball), losslessly and as JPEG."""

import cv2
import numpy as np
import pytest

from courtside.core.errors import CourtsideError
from courtside.core.tracking.detection import BallDetector, DetectorConfig

SIZE = (640, 360)
SS = 4                                       # supersampling of the coverage
COURT = np.array([140.0, 110.0, 70.0])       # BGR
WHITE = np.array([235.0, 235.0, 235.0])
BALL = np.array([40.0, 215.0, 225.0])


def _background(rng: np.random.Generator) -> np.ndarray:
    w, h = SIZE
    xs = (np.arange(w * SS) + 0.5) / SS - 0.5
    line = ((xs >= 300.3) & (xs < 305.5)).reshape(w, SS).mean(axis=1)
    img = COURT * (1 - line[:, None]) + WHITE * line[:, None]
    img = np.broadcast_to(img, (h, w, 3)) + rng.normal(0, 4.0, (h, w, 1))   # texture
    yy, xx = np.mgrid[0:h, 0:w]
    shade = np.clip(0.5 - ((yy - 150) - 0.8 * (xx - 300)) / 1.5, 0, 1)     # a shadow's edge
    return img * (1 - 0.45 * shade)[..., None]


def _frames(jpeg: bool, n: int = 60, radius: float = 3.0):
    """A ball running down the line's left edge, across the shadow's edge; its true centre."""
    rng = np.random.default_rng(1)
    bg = _background(rng)
    for i in range(n):
        cx, cy = 296.13 + 12.0 * i / n, 10.37 + 4.6 * i
        x0, y0, m = int(cx - radius - 2), int(cy - radius - 2), int(2 * radius + 5)
        ys, xs = np.mgrid[0:m * SS, 0:m * SS]
        inside = (x0 + (xs + 0.5) / SS - 0.5 - cx) ** 2 + (y0 + (ys + 0.5) / SS - 0.5 - cy) ** 2
        cov = (inside <= radius * radius).reshape(m, SS, m, SS).mean(axis=(1, 3))[..., None]
        img = bg.copy()
        img[y0:y0 + m, x0:x0 + m] = img[y0:y0 + m, x0:x0 + m] * (1 - cov) + BALL * cov
        frame = np.clip(np.round(img + rng.normal(0, 2.0, img.shape)), 0, 255).astype(np.uint8)
        if jpeg:
            _, buf = cv2.imencode(".jpg", frame, [cv2.IMWRITE_JPEG_QUALITY, 90])
            frame = cv2.imdecode(buf, cv2.IMREAD_COLOR)
        yield frame, (cx, cy)


@pytest.mark.parametrize(("jpeg", "rms_max", "worst_max", "bias_max"),
                         [(False, 0.04, 0.12, 0.02), (True, 0.15, 0.3, 0.05)])
def test_the_centre_is_unbiased_over_a_line_and_a_shadow(jpeg, rms_max, worst_max, bias_max):
    # The ring round the ball shows four colours (court and line, lit and shaded): read
    # against it, the centre was off by up to 0.95 px (1.65 px as JPEG, 0.4 px on average).
    # Read against the same pixels a few frames earlier, it is within 0.04 px (0.2 px as
    # JPEG, whose colour at half resolution still mixes the ball with the line).
    det = BallDetector(image_size=SIZE)
    errs = []
    for i, (frame, (u, v)) in enumerate(_frames(jpeg)):
        found = det.detect(frame, i)
        if i > 8 and found:
            errs.append((found[0].u - u, found[0].v - v))
    e = np.array(errs)
    assert len(e) >= 45
    assert np.sqrt(np.mean(e ** 2, axis=0)).max() < rms_max
    assert np.abs(e).max() < worst_max
    assert np.abs(e.mean(axis=0)).max() < bias_max


def _errors(config: DetectorConfig, jpeg: bool) -> np.ndarray:
    det = BallDetector(config, image_size=SIZE)
    errs = []
    for i, (frame, (u, v)) in enumerate(_frames(jpeg)):
        found = det.detect(frame, i)
        if i > 8 and found:
            errs.append((found[0].u - u, found[0].v - v))
    return np.array(errs)


def test_the_fitted_disc_beats_the_centroid_on_jpeg():
    # JPEG's errors spread over the blocks round the ball: the centroid weighs them by their
    # distance from the centre, the fitted disc only where its edge is (0.024 px against
    # 0.050 px RMS when this was written; losslessly both are about 0.016 px)
    fitted = _errors(DetectorConfig(), jpeg=True)
    centroid = _errors(DetectorConfig(subpixel="centroid"), jpeg=True)
    assert len(fitted) >= 45 and len(centroid) >= 45
    assert np.sqrt(np.mean(fitted ** 2)) < 0.6 * np.sqrt(np.mean(centroid ** 2))
    with pytest.raises(CourtsideError, match="subpixel"):
        DetectorConfig(subpixel="gaussian")


def test_half_resolution_colour_weighs_the_chroma_less():
    # JPEG's chroma is at half resolution and coarser: read with the colour difference as it
    # is, the centroid was 0.073 px RMS; with the chroma weighed half, 0.050 px
    plain = _errors(DetectorConfig(subpixel="centroid", reduced_chroma_weight=1.0), jpeg=True)
    weighed = _errors(DetectorConfig(subpixel="centroid"), jpeg=True)
    assert np.sqrt(np.mean(weighed ** 2)) < 0.85 * np.sqrt(np.mean(plain ** 2))
    # lossless frames carry full colour: the weight is not applied
    assert np.array_equal(_errors(DetectorConfig(reduced_chroma_weight=1.0), jpeg=False),
                          _errors(DetectorConfig(), jpeg=False))
    with pytest.raises(CourtsideError, match="reduced_chroma_weight"):
        DetectorConfig(reduced_chroma_weight=0.0)
