"""Every lens model in every export format: written exactly where the format has the model
(the file's own coefficients, handed to OpenCV, project as the camera does), refit over the
whole image where it has not (the reported figure is the real largest difference), and read
back as the model it was written as."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from courtside.core.calibration.rectify import rectify
from courtside.core.errors import CourtsideError, FormatError
from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.rig import PosedCamera, Rig
from courtside.core.io import (
    export_camera,
    export_rig,
    import_colmap_cameras,
    import_kalibr_yaml,
    import_opencv_yaml,
    import_ros_yaml,
)
from courtside.core.io.exports import refit_lens
from courtside.core.io.exports.lens_refit import image_grid, largest_difference, pixel_difference
from courtside.core.io.exports.ros import EQUIDISTANT, RATIONAL_POLYNOMIAL
from courtside.core.io.exports.stereo import rectify_pair
from tests.test_io_files import LEFT, RIGHT, make_rig

K_LEFT = (LEFT.fx, LEFT.fy, LEFT.cx, LEFT.cy)
OPENCV5 = LEFT.with_dist(np.append(LEFT.dist[:4], -0.0345))
OPENCV8 = CameraModel(*K_LEFT, 0.0, [-0.281234, 0.0912345, 0.00123456, -0.000456789, -0.02,
                                     0.03, 0.004, -0.001], (640, 480), "pinhole-opencv8")
# Thin-prism terms of a well-made lens: a few thousandths of a pixel at the corners.
OPENCV12 = CameraModel(*K_LEFT, 0.0, [*OPENCV8.dist, 2e-5, -5e-6, -1.5e-5, 3e-6], (640, 480),
                       "pinhole-opencv12")
FISHEYE = CameraModel(300.5, 301.25, 321.125, 239.875, 0.0, [-0.013, 0.02, -0.01, 0.002],
                      (640, 480), "fisheye-kb4")
# A wide 12-term lens: fx 720 at 1280x720, about 90 degrees across.
WIDE12 = CameraModel(720.0, 720.0, 639.5, 359.5, 0.0,
                     [-0.12, 0.012, 2e-4, -1e-4, -0.001, 0.01, 0.002, 2e-4,
                      6e-4, -1e-4, -4e-4, 5e-5], (1280, 720), "pinhole-opencv12")
READERS = {"opencv": import_opencv_yaml, "ros": import_ros_yaml, "kalibr": import_kalibr_yaml,
           "colmap": lambda p: import_colmap_cameras(p)[1]}


# --- what the written file says, read without courtside -------------------------------------

def file_lens(fmt: str, path: Path) -> tuple[bool, np.ndarray, np.ndarray]:
    """``(fisheye, K, D)`` as OpenCV's functions take them, parsed from the file itself."""
    if fmt == "opencv":
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
        node = fs.getNode("distortion_model")
        fisheye = not node.isNone() and node.string() == "fisheye"
        K, D = fs.getNode("camera_matrix").mat(), fs.getNode("distortion_coefficients").mat()
        fs.release()
        return fisheye, K, D.ravel()
    if fmt == "ros":
        doc = yaml.safe_load(path.read_text())
        K = np.reshape(doc["camera_matrix"]["data"], (3, 3))
        D = np.asarray(doc["distortion_coefficients"]["data"], float)
        assert len(D) == {"plumb_bob": 5, "rational_polynomial": 8,
                          "equidistant": 4}[doc["distortion_model"]]
        return doc["distortion_model"] == "equidistant", K, D
    if fmt == "kalibr":
        cam = yaml.safe_load(path.read_text())["cam0"]
        assert cam["camera_model"] == "pinhole"
        fx, fy, cx, cy = cam["intrinsics"]
        K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
        return (cam["distortion_model"] == "equidistant", K,
                np.asarray(cam["distortion_coeffs"], float))
    [line] = [ln for ln in path.read_text().splitlines() if not ln.startswith("#")]
    _, model, _, _, fx, fy, cx, cy, *dist = line.split()
    K = np.array([[float(fx), 0.0, float(cx) - 0.5], [0.0, float(fy), float(cy) - 0.5],
                  [0.0, 0.0, 1.0]])
    return model == "OPENCV_FISHEYE", K, np.asarray(dist, float)


def opencv_project(fisheye: bool, K: np.ndarray, D: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Camera-frame points projected by ``cv2.projectPoints`` or ``cv2.fisheye``'s."""
    if fisheye:
        uv, _ = cv2.fisheye.projectPoints(X.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), K, D,
                                          alpha=K[0, 1] / K[0, 0])
    else:
        uv, _ = cv2.projectPoints(X, np.zeros(3), np.zeros(3), K, D)
    return uv.reshape(-1, 2)


def pixels_over(camera: CameraModel, n: int = 4000, seed: int = 1) -> np.ndarray:
    """Random pixels over the whole image, its four corners included."""
    w, h = camera.image_size
    rng = np.random.default_rng(seed)
    corners = [[0.0, 0.0], [w - 1.0, 0.0], [0.0, h - 1.0], [w - 1.0, h - 1.0]]
    return np.vstack([rng.uniform([0.0, 0.0], [w - 1.0, h - 1.0], size=(n, 2)), corners])


def points_seen_over_the_image(camera: CameraModel) -> np.ndarray:
    """Camera-frame points, 0.5 to 30 m away, that the camera sees all over its image."""
    uv = pixels_over(camera)
    depth = np.random.default_rng(2).uniform(0.5, 30.0, len(uv))
    return camera.rays(uv) * depth[:, None]


def file_projects_like(fmt: str, path: Path, camera: CameraModel) -> float:
    """Largest distance, px, between the file's projection (by OpenCV) and the camera's."""
    X = points_seen_over_the_image(camera)
    return float(np.abs(opencv_project(*file_lens(fmt, path), X) - camera.project(X)).max())


# --- formats that hold the model: the file projects as the camera does ----------------------

EXACT = [
    ("opencv", OPENCV5), ("opencv", OPENCV8), ("opencv", OPENCV12), ("opencv", FISHEYE),
    ("ros", OPENCV5), ("ros", OPENCV8), ("ros", FISHEYE),
    ("kalibr", LEFT), ("kalibr", FISHEYE),
    ("colmap", LEFT), ("colmap", OPENCV5), ("colmap", OPENCV8), ("colmap", FISHEYE),
]


@pytest.mark.parametrize("fmt, camera", EXACT, ids=[f"{f}-{c.model}-{c.dist.size}"
                                                     for f, c in EXACT])
def test_a_format_that_has_the_model_writes_it_exactly(tmp_path, fmt, camera):
    written = export_camera(camera, fmt, tmp_path / "out")
    assert written.refits == ()
    assert file_projects_like(fmt, written[0], camera) < 1e-9


@pytest.mark.parametrize("fmt, camera", EXACT, ids=[f"{f}-{c.model}-{c.dist.size}"
                                                     for f, c in EXACT])
def test_a_camera_written_exactly_reads_back_as_its_model(tmp_path, fmt, camera):
    [path] = export_camera(camera, fmt, tmp_path / "out")
    back = READERS[fmt](path)
    assert back.model == camera.model
    np.testing.assert_allclose(back.dist, camera.dist, rtol=0, atol=1e-15)
    np.testing.assert_allclose(back.K, camera.K, rtol=0, atol=1e-12)
    assert back.image_size == camera.image_size


@pytest.mark.parametrize("fmt, model_name", [
    ("ros", "rational_polynomial"), ("colmap", "FULL_OPENCV"), ("kalibr", "radtan")])
def test_each_format_names_the_eight_term_model_its_own_way(tmp_path, fmt, model_name):
    [path] = export_camera(OPENCV8, fmt, tmp_path / "out")
    assert model_name in path.read_text()


def test_the_fisheye_is_named_as_each_ecosystem_names_it(tmp_path):
    names = {}
    for fmt in READERS:
        [path] = export_camera(FISHEYE, fmt, tmp_path / fmt)
        names[fmt] = path.read_text()
    assert "distortion_model: fisheye" in names["opencv"]
    assert "distortion_model: equidistant" in names["ros"]
    assert "distortion_model: equidistant" in names["kalibr"]
    assert "camera_model: pinhole" in names["kalibr"]
    assert " OPENCV_FISHEYE 640 480 " in names["colmap"]


# --- formats that lack the model: a refit whose figure is the real largest difference -------

REFITS = [("ros", OPENCV12, "rational_polynomial", "pinhole-opencv8"),
          ("colmap", OPENCV12, "FULL_OPENCV", "pinhole-opencv8"),
          ("kalibr", OPENCV5, "radtan", "pinhole-opencv5"),
          ("kalibr", OPENCV8, "radtan", "pinhole-opencv5"),
          ("kalibr", OPENCV12, "radtan", "pinhole-opencv5")]


def largest_difference_by_opencv(fmt: str, path: Path, camera: CameraModel,
                                 step: float = 2.0) -> float:
    """The file's largest pixel difference from the camera, found by OpenCV on a dense grid
    (every ``step`` px, every border pixel) rather than by the refit's own search."""
    w, h = camera.image_size
    u, v = np.meshgrid(np.arange(0.0, w, step), np.arange(0.0, h, step))
    border = np.vstack([np.column_stack([np.arange(w), np.zeros(w)]),
                        np.column_stack([np.arange(w), np.full(w, h - 1.0)]),
                        np.column_stack([np.zeros(h), np.arange(h)]),
                        np.column_stack([np.full(h, w - 1.0), np.arange(h)])])
    uv = np.vstack([np.column_stack([u.ravel(), v.ravel()]), border])
    X = camera.rays(uv)
    assert np.abs(camera.project(X) - uv).max() < 1e-9  # the rays the camera sees there
    return float(np.linalg.norm(opencv_project(*file_lens(fmt, path), X) - uv, axis=1).max())


@pytest.mark.parametrize("fmt, camera, name, model", REFITS,
                         ids=[f"{f}-{c.model}" for f, c, _, _ in REFITS])
def test_a_refit_reports_the_real_largest_difference_and_it_is_small(tmp_path, fmt, camera,
                                                                     name, model):
    written = export_camera(camera, fmt, tmp_path / "out", name="left")
    [refit] = written.refits
    assert (refit.name, refit.source_model, refit.lens.name, refit.target_model) == (
        "left", camera.model, name, model)
    assert 0.0 < refit.max_px < 0.05 and refit.rms_px < refit.max_px
    dense = largest_difference_by_opencv(fmt, written[0], camera)
    assert dense <= refit.max_px + 1e-9
    assert dense == pytest.approx(refit.max_px, rel=1e-3)


@pytest.mark.parametrize("fmt, camera, name, model", REFITS,
                         ids=[f"{f}-{c.model}" for f, c, _, _ in REFITS])
def test_a_refit_camera_reads_back_as_the_model_written(tmp_path, fmt, camera, name, model):
    written = export_camera(camera, fmt, tmp_path / "out")
    [refit] = written.refits
    back = READERS[fmt](written[0])
    assert back.model == model == refit.camera.model
    np.testing.assert_allclose(back.dist, refit.camera.dist, rtol=0, atol=1e-15)
    np.testing.assert_allclose(back.K, camera.K, rtol=0, atol=1e-12)


def test_no_pixel_of_a_wide_lens_moves_by_more_than_its_refit_figure():
    refit = refit_lens(WIDE12, RATIONAL_POLYNOMIAL)
    uv = pixels_over(WIDE12, n=40000, seed=5)
    assert pixel_difference(WIDE12, refit.camera, uv).max() <= refit.max_px + 1e-9


def test_a_difference_that_peaks_between_grid_points_is_found():
    # k1 and k2 chosen so that the difference is zero at the corners and peaks on a ring
    # through the image's interior, between the grid's points.
    source = CameraModel(500.0, 500.0, 319.5, 239.5, 0.0, np.zeros(5), (640, 480))
    other = source.with_dist([0.01, -0.01 / 0.8 ** 2, 0.0, 0.0, 0.0])
    u, v = np.meshgrid(np.arange(640.0), np.arange(480.0))
    every_pixel = pixel_difference(source, other, np.column_stack([u.ravel(), v.ravel()]))
    on_the_grid = pixel_difference(source, other, image_grid((640, 480))).max()
    figure = largest_difference(source, other)
    assert on_the_grid < every_pixel.max() - 1e-8
    assert every_pixel.max() <= figure <= every_pixel.max() + 1e-9


def test_the_rational_refit_keeps_the_denominator_and_stays_near_the_calibration():
    refit = refit_lens(OPENCV12, RATIONAL_POLYNOMIAL)
    assert refit.fitted == ("k1", "k2", "p1", "p2", "k3")
    np.testing.assert_array_equal(refit.camera.dist[5:], OPENCV12.dist[5:8])
    np.testing.assert_allclose(refit.camera.dist[:5], OPENCV12.dist[:5], atol=1e-4)
    assert "(k1, k2, p1, p2, k3 fitted, k4, k5, k6 kept)" in refit.summary()


@pytest.mark.parametrize("camera, lens", [(OPENCV8, RATIONAL_POLYNOMIAL), (FISHEYE, EQUIDISTANT)])
def test_a_camera_the_model_holds_refits_to_itself(camera, lens):
    refit = refit_lens(camera, lens)
    assert refit.max_px < 1e-9 and refit.dropped == ()
    np.testing.assert_allclose(refit.camera.dist, camera.dist, rtol=0, atol=1e-12)


def test_the_summary_names_the_source_model_the_dropped_terms_and_the_target(tmp_path):
    [refit] = export_camera(OPENCV12, "ros", tmp_path / "cam.yaml", name="left").refits
    assert refit.summary().startswith(
        "camera 'left': pinhole-opencv12 with s1 = 2e-05, s2 = -5e-06, s3 = -1.5e-05, "
        "s4 = 3e-06 refit into rational_polynomial (")
    assert (tmp_path / "cam.yaml").read_text().splitlines()[0] == f"# {refit.summary()}"


def test_colmap_writes_the_refit_as_a_comment_above_the_camera(tmp_path):
    rig = Rig((PosedCamera("left", LEFT, np.eye(3), np.zeros(3)),
               PosedCamera("right", OPENCV12, np.eye(3), np.array([-0.1, 0.0, 0.0]))))
    written = export_rig(rig, "colmap", tmp_path)
    [refit] = written.refits
    lines = written[0].read_text().splitlines()
    assert lines[3].startswith("1 OPENCV ")
    assert lines[4] == f"# camera 2, {refit.summary()}"
    assert lines[5].startswith("2 FULL_OPENCV ")
    assert list(import_colmap_cameras(written[0])) == [1, 2]


def test_a_wide_lens_refit_beyond_the_tolerance_is_refused_naming_what_is_missing(tmp_path):
    figure = refit_lens(WIDE12, RATIONAL_POLYNOMIAL).max_px
    assert 0.05 < figure < 1.0
    with pytest.raises(FormatError) as err:
        export_camera(WIDE12, "ros", tmp_path / "wide.yaml", name="wide")
    message = str(err.value)
    assert "ROS's rational_polynomial model has no s1, s2, s3, s4" in message
    assert "camera 'wide' (pinhole-opencv12)" in message and f"{figure:.4f} px" in message
    assert "export to opencv (which keep them)" in message
    assert list(tmp_path.iterdir()) == []
    [refit] = export_camera(WIDE12, "ros", tmp_path / "wide.yaml", max_refit_px=1.0).refits
    assert refit.max_px == figure


# --- ROS: the projection matrix each model gets ------------------------------------------------

def ros_matrix(path: Path, key: str, shape: tuple[int, int]) -> np.ndarray:
    return np.reshape(yaml.safe_load(path.read_text())[key]["data"], shape)


def test_ros_projects_a_pinhole_camera_to_opencvs_new_camera_matrix_of_its_own_lens(tmp_path):
    [path] = export_camera(OPENCV8, "ros", tmp_path / "cam.yaml")
    newK, _ = cv2.getOptimalNewCameraMatrix(OPENCV8.K, OPENCV8.dist, (640, 480), 0.0)
    np.testing.assert_allclose(ros_matrix(path, "projection_matrix", (3, 4))[:, :3], newK,
                               rtol=0, atol=1e-9)


def test_ros_projects_a_fisheye_to_its_own_camera_matrix(tmp_path):
    [path] = export_camera(FISHEYE, "ros", tmp_path / "cam.yaml")
    np.testing.assert_array_equal(ros_matrix(path, "projection_matrix", (3, 4)),
                                  np.column_stack([FISHEYE.K, np.zeros(3)]))
    np.testing.assert_array_equal(ros_matrix(path, "rectification_matrix", (3, 3)), np.eye(3))


def test_ros_refuses_a_fisheye_with_skew_which_cv2_fisheye_would_drop(tmp_path):
    skewed = CameraModel(300.5, 301.25, 321.125, 239.875, 0.5, FISHEYE.dist, (640, 480),
                         "fisheye-kb4")
    with pytest.raises(FormatError, match="skew") as err:
        export_camera(skewed, "ros", tmp_path / "cam.yaml")
    assert "export to opencv" in str(err.value)
    [path] = export_camera(skewed, "opencv", tmp_path / "camera.yaml")
    assert file_projects_like("opencv", path, skewed) < 1e-9  # alpha = K[0, 1] / K[0, 0]


# --- stereo pairs ------------------------------------------------------------------------------

def pair_of(left: CameraModel, right: CameraModel) -> Rig:
    a, b = make_rig().cameras
    return Rig((PosedCamera("left", left, a.R_cam_world, a.t_cam_world),
                PosedCamera("right", right, b.R_cam_world, b.t_cam_world)), frame="left")


def test_rectifying_a_five_term_pair_is_what_the_calibration_rectifies():
    rig = make_rig()
    ours = rectify_pair(LEFT, RIGHT, rig.R_right_left, rig.t_right_left)
    r = rectify(rig, alpha=0.0)
    for a, b in zip(ours, (r.R1, r.R2, r.P1, r.P2, r.Q), strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def test_a_ros_pair_of_eight_term_cameras_is_rectified_with_their_own_lenses(tmp_path):
    right8 = RIGHT.with_dist([*RIGHT.dist, 0.02, 0.001, 0.0], "pinhole-opencv8")
    rig = pair_of(OPENCV8, right8)
    paths = export_rig(rig, "ros", tmp_path)
    R1, R2, P1, P2, _, _, _ = cv2.stereoRectify(
        OPENCV8.K, OPENCV8.dist, right8.K, right8.dist, (640, 480), rig.R_right_left,
        rig.t_right_left.reshape(3, 1), flags=cv2.CALIB_ZERO_DISPARITY, alpha=0.0)
    for path, cam, R, P in zip(paths, (OPENCV8, right8), (R1, R2), (P1, P2), strict=True):
        assert yaml.safe_load(path.read_text())["distortion_model"] == "rational_polynomial"
        np.testing.assert_allclose(ros_matrix(path, "rectification_matrix", (3, 3)), R,
                                   atol=1e-12)
        np.testing.assert_allclose(ros_matrix(path, "projection_matrix", (3, 4)), P, atol=1e-9)
        back = import_ros_yaml(path)
        assert back.model == "pinhole-opencv8"
        np.testing.assert_array_equal(back.dist, cam.dist)


def test_an_opencv_pair_of_fisheyes_round_trips_with_fisheye_rectification(tmp_path):
    right = CameraModel(299.0, 300.0, 318.5, 242.25, 0.0, [-0.01, 0.018, -0.009, 0.0015],
                        (640, 480), "fisheye-kb4")
    rig = pair_of(FISHEYE, right)
    [path] = export_rig(rig, "opencv", tmp_path / "stereo.yaml")
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    assert fs.getNode("distortion_model").string() == "fisheye"
    got = {k: fs.getNode(k).mat() for k in ("D1", "D2", "R1", "R2", "P1", "P2")}
    fs.release()
    expected = cv2.fisheye.stereoRectify(
        FISHEYE.K, FISHEYE.dist, right.K, right.dist, (640, 480), rig.R_right_left,
        rig.t_right_left.reshape(3, 1), cv2.CALIB_ZERO_DISPARITY, newImageSize=(640, 480),
        balance=0.0, fov_scale=1.0)
    for key, value in zip(("R1", "R2", "P1", "P2"), expected[:4], strict=True):
        np.testing.assert_allclose(got[key], value, atol=1e-9)
    assert got["D1"].shape == (4, 1)
    back = import_opencv_yaml(path)
    for a, b in zip(back.cameras, rig.cameras, strict=True):
        assert a.camera.model == "fisheye-kb4"
        np.testing.assert_array_equal(a.camera.dist, b.camera.dist)


@pytest.mark.parametrize("fmt", ["opencv", "ros"])
def test_a_pair_of_a_pinhole_and_a_fisheye_camera_is_refused(tmp_path, fmt):
    with pytest.raises(CourtsideError, match="rectifies a pair of pinhole cameras or a pair "
                                             "of fisheye cameras only"):
        export_rig(pair_of(LEFT, FISHEYE), fmt, tmp_path / "out")
    assert list(tmp_path.iterdir()) == []


def test_kalibr_chains_a_pinhole_and_a_fisheye_camera(tmp_path):
    [path] = export_rig(pair_of(LEFT, FISHEYE), "kalibr", tmp_path)
    back = import_kalibr_yaml(path)
    assert [c.camera.model for c in back.cameras] == ["pinhole-opencv5", "fisheye-kb4"]
    np.testing.assert_array_equal(back.cameras[1].camera.dist, FISHEYE.dist)


# --- the readers, on files other tools wrote ---------------------------------------------------

def opencv_file(path: Path, dist: list[float], extra: str = "") -> Path:
    data = ", ".join(repr(float(v)) for v in dist)
    path.write_text(
        "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n" + extra +
        "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
        "   data: [ 530., 0., 320., 0., 530., 240., 0., 0., 1. ]\n"
        f"distortion_coefficients: !!opencv-matrix\n   rows: {len(dist)}\n   cols: 1\n"
        f"   dt: d\n   data: [ {data} ]\n")
    return path


@pytest.mark.parametrize("dist, model, size", [
    ([-0.28, 0.09, 0.001, -0.0002, 0.1, 0.0, 0.0, 0.0], "pinhole-opencv5", 5),
    ([-0.28, 0.09, 0.001, -0.0002, 0.1, 0.02, 0.0, 0.0], "pinhole-opencv8", 8),
    ([-0.28, 0.09, 0.001, -0.0002, 0.1, 0.02, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 0.0],
     "pinhole-opencv12", 12),
])
def test_opencv_reads_each_vector_as_the_smallest_model_that_holds_it(tmp_path, dist, model,
                                                                      size):
    cam = import_opencv_yaml(opencv_file(tmp_path / "camera.yaml", dist))
    assert cam.model == model
    np.testing.assert_array_equal(cam.dist, dist[:size])


def test_opencv_reads_the_calibration_samples_fisheye_flag(tmp_path):
    path = opencv_file(tmp_path / "out_camera_data.yml", [-0.01, 0.02, -0.01, 0.002],
                       "fisheye_model: 1\n")
    cam = import_opencv_yaml(path)
    assert cam.model == "fisheye-kb4" and cam.dist.tolist() == [-0.01, 0.02, -0.01, 0.002]


@pytest.mark.parametrize("extra, dist, problem", [
    ("distortion_model: division\n", [0.1, 0, 0, 0, 0], "'distortion_model' is 'division'"),
    ("distortion_model: fisheye\n", [0.1, 0, 0, 0, 0], "must hold 4 distortion terms"),
    ("", [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.01, 0], "tilted-sensor"),
])
def test_opencv_refuses_what_it_cannot_read(tmp_path, extra, dist, problem):
    with pytest.raises(FormatError, match=problem):
        import_opencv_yaml(opencv_file(tmp_path / "camera.yaml", dist, extra))


def ros_file(path: Path, model: str, dist: list[float]) -> Path:
    path.write_text(
        "image_width: 640\nimage_height: 480\ncamera_name: cam\n"
        "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [800, 0, 320, 0, 800, 240, 0, 0, 1]\n"
        f"distortion_model: {model}\n"
        f"distortion_coefficients:\n  rows: 1\n  cols: {len(dist)}\n  data: {dist}\n")
    return path


def test_ros_reads_each_distortion_model_as_its_lens_model(tmp_path):
    cams = {m: import_ros_yaml(ros_file(tmp_path / f"{m}.yaml", m, d)) for m, d in [
        ("plumb_bob", [-0.2, 0.1, 0.0, 0.0, 0.01]),
        ("rational_polynomial", [-0.2, 0.1, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0]),
        ("equidistant", [-0.01, 0.02, -0.01, 0.002])]}
    assert {m: c.model for m, c in cams.items()} == {
        "plumb_bob": "pinhole-opencv5", "rational_polynomial": "pinhole-opencv8",
        "equidistant": "fisheye-kb4"}


def test_ros_refuses_plumb_bob_with_rational_terms(tmp_path):
    path = ros_file(tmp_path / "cam.yaml", "plumb_bob", [-0.2, 0.1, 0, 0, 0.01, 0.3, 0, 0])
    with pytest.raises(FormatError, match="non-zero terms beyond k3, which plumb_bob"):
        import_ros_yaml(path)


def test_kalibr_refuses_a_model_it_cannot_read(tmp_path):
    [path] = export_camera(FISHEYE, "kalibr", tmp_path / "camchain.yaml")
    path.write_text(path.read_text().replace("equidistant", "fov"))
    with pytest.raises(FormatError, match="courtside reads radtan, equidistant"):
        import_kalibr_yaml(path)


@pytest.mark.parametrize("line, model, dist", [
    ("1 FULL_OPENCV 640 480 800 800 320.5 240.5 -0.2 0.1 0 0 0.01 0 0 0",
     "pinhole-opencv5", [-0.2, 0.1, 0, 0, 0.01]),
    ("1 FULL_OPENCV 640 480 800 800 320.5 240.5 -0.2 0.1 0 0 0.01 0.03 0 0",
     "pinhole-opencv8", [-0.2, 0.1, 0, 0, 0.01, 0.03, 0, 0]),
    ("1 OPENCV_FISHEYE 640 480 300 300 320.5 240.5 -0.01 0.02 -0.01 0.002",
     "fisheye-kb4", [-0.01, 0.02, -0.01, 0.002]),
])
def test_colmap_reads_full_opencv_and_opencv_fisheye(tmp_path, line, model, dist):
    path = tmp_path / "cameras.txt"
    path.write_text(line + "\n")
    cam = import_colmap_cameras(path)[1]
    assert cam.model == model and cam.dist.tolist() == dist
    assert (cam.cx, cam.cy) == (320.0, 240.0)
