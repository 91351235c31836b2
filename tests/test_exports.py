"""Exports that meet their users: files unchanged for cameras the formats always held,
COLMAP's FULL_OPENCV for a camera with k3, and Kalibr's radtan refit of k3 with the pixel
difference it costs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from courtside.core.cli.main import main
from courtside.core.errors import CourtsideError, FormatError
from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.rig import PosedCamera, Rig
from courtside.core.io import (
    ExportResult,
    export_camera,
    export_rig,
    import_colmap_cameras,
    import_kalibr_yaml,
    save_camera,
    save_rig,
)
from courtside.core.io.exports import refit_radtan
from tests.test_io_files import LEFT, RIGHT, assert_same_camera, make_result, make_rig

DATA = Path(__file__).parent / "data" / "exports"


def with_k3(camera: CameraModel, k3: float) -> CameraModel:
    return camera.with_dist(np.append(camera.dist[:4], k3))


def rig_of(left: CameraModel, right: CameraModel) -> Rig:
    a, b = make_rig().cameras
    return Rig((PosedCamera("left", left, a.R_cam_world, a.t_cam_world),
                PosedCamera("right", right, b.R_cam_world, b.t_cam_world)), frame="left")


def pixels_moved(full: CameraModel, approx: CameraModel, uv: np.ndarray) -> np.ndarray:
    """How far ``approx`` puts the rays that ``full`` sees at ``uv``, shape (N,)."""
    xn = full.undistort_normalized(uv)
    return np.linalg.norm(approx.normalized_to_pixels(approx.distort(xn)) - uv, axis=1)


# --- the same bytes as before the split -----------------------------------------------------

@pytest.mark.parametrize("stored, export", [
    ("opencv-camera.yaml", lambda p: export_camera(make_result(LEFT), "opencv", p)),
    ("kalibr-rig.yaml", lambda p: export_rig(make_rig(), "kalibr", p)),
    ("colmap-rig.txt", lambda p: export_rig(make_rig(), "colmap", p)),
])
def test_exports_write_the_bytes_the_old_module_wrote(tmp_path, stored, export):
    [path] = export(tmp_path / stored)
    assert path.read_bytes() == (DATA / stored).read_bytes()


def test_an_export_result_is_the_files_it_wrote(tmp_path):
    written = export_rig(make_rig(), "ros", tmp_path)
    assert isinstance(written, ExportResult) and written.refits == ()
    assert list(written) == [tmp_path / "left.yaml", tmp_path / "right.yaml"]
    assert len(written) == 2 and written[-1] == tmp_path / "right.yaml"


# --- COLMAP: OPENCV, or FULL_OPENCV with k3 -------------------------------------------------

def colmap_models(path: Path) -> list[str]:
    return [line.split()[1] for line in path.read_text().splitlines()
            if line and not line.startswith("#")]


def test_colmap_writes_full_opencv_for_a_camera_with_k3_and_reads_it_back(tmp_path):
    cam = with_k3(LEFT, -0.0345)
    [path] = export_camera(cam, "colmap", tmp_path)
    [line] = [ln for ln in path.read_text().splitlines() if not ln.startswith("#")]
    fields = line.split()
    assert fields[:4] == ["1", "FULL_OPENCV", "640", "480"] and len(fields) == 4 + 12
    assert [float(v) for v in fields[12:]] == [-0.0345, 0.0, 0.0, 0.0]  # k3, k4, k5, k6
    assert_same_camera(import_colmap_cameras(path)[1], cam, tol=1e-12)


def test_colmap_chooses_the_model_camera_by_camera(tmp_path):
    rig = rig_of(LEFT, with_k3(RIGHT, 0.012))
    [path] = export_rig(rig, "colmap", tmp_path)
    assert colmap_models(path) == ["OPENCV", "FULL_OPENCV"]
    back = import_colmap_cameras(path)
    assert_same_camera(back[1], LEFT, tol=1e-12)
    assert_same_camera(back[2], rig.cameras[1].camera, tol=1e-12)


# --- Kalibr: k3 refit into radtan -----------------------------------------------------------

def test_kalibr_refits_a_small_k3_and_the_file_reprojects_within_the_figure(tmp_path):
    cam = with_k3(LEFT, 0.02)
    written = export_camera(cam, "kalibr", tmp_path, name="left")
    [refit] = written.refits
    assert refit.name == "left" and refit.dropped == (("k3", 0.02),)
    assert 0.0 < refit.max_px < 0.05 and refit.rms_px < refit.max_px
    back = import_kalibr_yaml(written[0])
    assert_same_camera(back, refit.camera, tol=1e-15)
    assert (back.fx, back.fy, back.cx, back.cy) == (cam.fx, cam.fy, cam.cx, cam.cy)
    # Pixels anywhere in the image, not the grid the fit used, land within the figure.
    rng = np.random.default_rng(3)
    uv = rng.uniform([0.0, 0.0], [639.0, 479.0], size=(20000, 2))
    corners = np.array([[0.0, 0.0], [639.0, 0.0], [0.0, 479.0], [639.0, 479.0]])
    moved = pixels_moved(cam, back, np.vstack([uv, corners]))
    assert moved.max() <= refit.max_px + 1e-9
    assert moved[-4:].max() == pytest.approx(refit.max_px, rel=1e-6)  # the worst: a corner
    # The refit earns its keep: dropping k3 alone would move the corners by far more.
    assert pixels_moved(cam, with_k3(cam, 0.0), corners).max() > 5 * refit.max_px


def test_kalibr_writes_the_refit_as_a_comment_and_keeps_other_cameras_as_they_are(tmp_path):
    rig = rig_of(LEFT, with_k3(RIGHT, 0.01))
    written = export_rig(rig, "kalibr", tmp_path)
    [refit] = written.refits
    assert refit.name == "right"
    text = written[0].read_text()
    assert text.splitlines()[0] == f"# cam1, {refit.summary()}"
    doc = yaml.safe_load(text)
    assert doc["cam0"]["distortion_coeffs"] == list(LEFT.dist[:4])
    assert doc["cam1"]["distortion_coeffs"] == list(refit.camera.dist[:4])


def test_kalibr_refuses_a_large_k3_naming_the_camera_and_the_figure(tmp_path):
    cam = with_k3(LEFT, 0.3)
    figure = refit_radtan(cam).max_px
    assert figure > 0.05
    with pytest.raises(FormatError) as err:
        export_camera(PosedCamera("near-left", cam, np.eye(3), np.zeros(3)), "kalibr",
                      tmp_path / "camchain.yaml")
    message = str(err.value)
    assert "camera 'near-left'" in message and f"{figure:.4f} px" in message
    assert "0.05 px allowed" in message and "k3 = 0.3" in message
    assert list(tmp_path.iterdir()) == []


def test_kalibr_tolerance_is_the_callers_to_choose(tmp_path):
    cam = with_k3(LEFT, 0.05)  # about 0.06 px
    with pytest.raises(FormatError, match=r"more than the 0\.05 px allowed"):
        export_camera(cam, "kalibr", tmp_path / "a.yaml")
    [refit] = export_camera(cam, "kalibr", tmp_path / "b.yaml", max_refit_px=0.1).refits
    assert 0.05 < refit.max_px < 0.1
    with pytest.raises(CourtsideError, match="zero or more"):
        export_camera(LEFT, "kalibr", tmp_path / "c.yaml", max_refit_px=math.nan)


def test_a_camera_without_k3_refits_to_itself():
    refit = refit_radtan(LEFT)
    assert refit.max_px < 1e-9
    np.testing.assert_allclose(refit.camera.dist, LEFT.dist, rtol=0, atol=1e-12)


# --- the command line -----------------------------------------------------------------------

def test_cli_prints_the_refit_on_one_line(tmp_path, capsys):
    src = tmp_path / "rig.json"
    left = with_k3(LEFT, 0.02)
    save_rig(src, rig_of(left, RIGHT))
    out = tmp_path / "camchain.yaml"
    assert main(["export", str(src), "--to", "kalibr", "--out", str(out)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines == [f"kalibr: {refit_radtan(left, 'left').summary()}", f"wrote {out}"]
    assert "camera 'left': pinhole-opencv5 with k3 = 0.02 refit into radtan" in lines[0]
    assert " px (RMS " in lines[0]


def test_cli_refuses_a_large_k3_with_exit_2_and_writes_nothing(tmp_path, capsys):
    src = tmp_path / "camera.json"
    save_camera(src, make_result(with_k3(LEFT, 0.3)))
    out = tmp_path / "camchain.yaml"
    assert main(["export", str(src), "--to", "kalibr", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "camera 'camera'" in err and " px over the 640x480" in err
    assert not out.exists()
    assert main(["export", str(src), "--to", "kalibr", "--out", str(out),
                 "--max-refit-px", "1"]) == 0
    assert out.exists() and "up to 0.3" in capsys.readouterr().out


@pytest.mark.parametrize("line, fx, fy, dist", [
    ("1 SIMPLE_PINHOLE 640 480 800 320.5 240.5", 800, 800, [0, 0, 0, 0, 0]),
    ("1 PINHOLE 640 480 800 790 320.5 240.5", 800, 790, [0, 0, 0, 0, 0]),
    ("1 SIMPLE_RADIAL 640 480 800 320.5 240.5 -0.1", 800, 800, [-0.1, 0, 0, 0, 0]),
    ("1 RADIAL 640 480 800 320.5 240.5 -0.1 0.02", 800, 800, [-0.1, 0.02, 0, 0, 0]),
])
def test_colmap_reads_the_simple_models_cameras_txt_holds(tmp_path, line, fx, fy, dist):
    path = tmp_path / "cameras.txt"
    path.write_text("# Camera list\n" + line + "\n")
    cam = import_colmap_cameras(path)[1]
    assert (cam.fx, cam.fy, cam.cx, cam.cy) == (fx, fy, 320.0, 240.0)
    assert list(cam.dist) == dist
