"""Registering cameras on the painted lines of rendered courts: from a few rough clicks to a
pose, line widths and a covariance that hold against the truth; stereo priors, moved
cameras, and bad input refused with a message and no output file."""

import json

import cv2
import numpy as np
import pytest

from courtside.core.cli.main import main
from courtside.core.court.clicked_pose import ClickError
from courtside.core.court.installation import (
    moved_since,
    register_camera,
    register_installation,
)
from courtside.core.court.line_fit import LineFitError, refine_on_lines
from courtside.core.court.rig_fusion import BUMP_SIGMAS, fuse_with_stereo
from courtside.core.errors import CourtsideError
from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.rig import PosedCamera, Rig, StereoReport
from courtside.core.geometry.rotations import (
    log_rotation,
    look_at,
    rotation_angle,
    rotation_from_rvec,
)
from courtside.core.io.rig_file import load_rig, save_rig
from courtside.core.synth.court_layout import standard_court
from courtside.core.synth.court_scene import render_court_image
from courtside.core.synth.installation import (
    clicked_points,
    random_installation,
    render_installation_images,
)


@pytest.fixture(scope="module")
def scene():
    """One installation (a corner and a sideline camera), rendered once."""
    inst = random_installation(np.random.default_rng(1))
    return inst, render_installation_images(inst, supersample=2)


def _pose_error(reg, cam):
    rot = np.degrees(rotation_angle(reg.R_cam_court @ cam.R_cam_court.T))
    pos = np.linalg.norm(-reg.R_cam_court.T @ reg.t_cam_court - cam.position)
    return rot, pos


def _mahalanobis(reg, cam) -> float:
    d = np.concatenate([
        log_rotation(cam.R_cam_court @ reg.R_cam_court.T),
        cam.t_cam_court - reg.t_cam_court])
    return float(np.sqrt(d @ np.linalg.solve(reg.pose_cov, d)))


def test_four_rough_clicks_and_the_lines_give_the_pose(scene):
    inst, images = scene
    rng = np.random.default_rng(5)
    for cam in inst.cameras:
        r = images[cam.name]
        clicks = clicked_points(r, rng, 4, 3.0, wrong_corner=True)
        reg = register_camera(cam.name, cam.camera, image=r.image, points=clicks)
        rot, pos = _pose_error(reg, cam)
        assert rot < 0.02 and pos < 0.02, (cam.placement, rot, pos)
        assert reg.start == "clicks" and reg.line_fit is not None
        assert set(reg.click_residuals_px) == set(clicks)
        # the covariance covers the error: a 6-dof Mahalanobis distance this large is rare
        assert _mahalanobis(reg, cam) < 6.0


def test_the_widths_of_well_seen_lines_are_measured(scene):
    inst, images = scene
    cam = inst.cameras[0]
    r = images[cam.name]
    reg = register_camera(cam.name, cam.camera, image=r.image,
                          points=clicked_points(r, np.random.default_rng(2), 4, 1.0))
    measured = {n: ln for n, ln in reg.lines.items() if ln.width_measured}
    assert measured, "no line had both edges measured"
    for name, ln in measured.items():
        true = inst.court.line_widths_m[name]
        assert abs(ln.width_m - true) < ln.width_3sigma_m + 0.003, (name, ln.width_m, true)


def test_a_start_far_off_is_refused_not_fitted_to_the_wrong_lines(scene):
    inst, images = scene
    cam = inst.cameras[0]
    R = rotation_from_rvec(np.array([0.0, 0.0, 0.25])) @ cam.R_cam_court   # 14 degrees off
    noise = np.random.default_rng(0).integers(0, 255, images[cam.name].image.shape, np.uint8)
    with pytest.raises(LineFitError, match="not found near"):
        refine_on_lines(cam.camera, cv2.GaussianBlur(noise, (0, 0), 2), R, cam.t_cam_court)


def test_a_court_image_of_another_size_is_refused(scene):
    inst, images = scene
    cam = inst.cameras[0]
    small = cv2.resize(images[cam.name].image, (640, 360))
    with pytest.raises(CourtsideError, match="640x360 but the camera was calibrated at"):
        register_camera(cam.name, cam.camera, image=small,
                        points={"near_baseline_centre": (1, 1)})


def test_clicks_that_contradict_the_lines_are_named(scene):
    inst, images = scene
    cam = inst.cameras[0]
    r = images[cam.name]
    clicks = clicked_points(r, np.random.default_rng(3), 6, 0.5)
    name = list(clicks)[2]
    u, v = clicks[name]
    clicks[name] = (u + 25.0, v)                                 # a slip of the mouse
    with pytest.raises(ClickError, match=f"contradict.*{name}"):
        register_camera(cam.name, cam.camera, image=r.image, points=clicks,
                        point_sigma_px=0.5)


def test_a_camera_that_sees_one_alley_is_told_which_lines_it_needs():
    cam = CameraModel(700.0, 700.0, 320.0, 180.0, 0.0, np.zeros(5), (640, 360))
    R, t = look_at(np.array([-3.0, 4.8, 6.0]), np.array([-3.0, 4.8, 0.0]),
                   up=np.array([1.0, 0.0, 0.0]))
    img = render_court_image(cam, R, t, court=standard_court(), seed=1, supersample=1,
                             player=False).image
    with pytest.raises(LineFitError, match="needs at least one line across"):
        refine_on_lines(cam, img, R, t)


@pytest.fixture(scope="module")
def registered(scene):
    """Both cameras of the scene registered on their own, from 4 clicks at 2 px."""
    inst, images = scene
    rng = np.random.default_rng(4)
    return register_installation(
        [(c.name, c.camera) for c in inst.cameras],
        images={c.name: images[c.name].image for c in inst.cameras},
        points={c.name: clicked_points(images[c.name], rng, 4, 2.0) for c in inst.cameras})


def test_the_pose_response_to_the_intrinsics_is_reported_only_for_a_line_fit_pose(scene):
    """A camera refined on the lines with its intrinsics' sigmas reports how its pose moves
    with them; once fused with a stereo calibration its pose is no longer the line fit's,
    and it reports none."""
    inst, images = scene
    rng = np.random.default_rng(4)
    sig = np.array([2.0, 2.0, 0.5, 0.5, 1e-3, 1e-3, 1e-4, 1e-4, 0.0])
    kwargs = dict(images={c.name: images[c.name].image for c in inst.cameras},
                  points={c.name: clicked_points(images[c.name], rng, 4, 2.0)
                          for c in inst.cameras},
                  intrinsics_sigma={c.name: sig for c in inst.cameras})
    cams = [(c.name, c.camera) for c in inst.cameras]
    alone = register_installation(cams, **kwargs).cameras[0].report()
    S, used = alone.intrinsics_response()
    assert S.shape == (6, 9) and np.any(S[:, 2] != 0) and used[2] == 0.5
    # its share of the pose covariance is S S^T
    assert np.all(np.linalg.eigvalsh(alone.pose_covariance() - S @ S.T) > -1e-15)
    a, b = inst.cameras
    posed = tuple(PosedCamera(c.name, c.camera, c.R_cam_court, c.t_cam_court) for c in (a, b))
    stereo = Rig(posed, "court", StereoReport(0.1, 0.1, 10.0, 0.001, True,
                                              relative_pose_cov=np.diag([1e-10] * 3 +
                                                                        [1e-8] * 3)))
    fused = register_installation(cams, stereo_rig=stereo, **kwargs).cameras[0].report()
    assert fused.intrinsics_response() is None


def test_a_stereo_prior_tightens_both_poses_and_a_bumped_pair_is_detected(scene, registered):
    inst, _ = scene
    a, b = inst.cameras

    def stereo(R_b):
        posed = (PosedCamera(a.name, a.camera, a.R_cam_court, a.t_cam_court),
                 PosedCamera(b.name, b.camera, R_b, b.t_cam_court))
        cov = np.diag([1e-10] * 3 + [1e-8] * 3)
        return Rig(posed, "court", StereoReport(0.1, 0.1, 10.0, 0.001, True,
                                                relative_pose_cov=cov))

    alone = registered.cameras
    fused, moved = fuse_with_stereo(alone[0], alone[1], stereo(b.R_cam_court))
    for k in range(2):
        assert np.trace(fused[k][2]) < np.trace(alone[k].pose_cov)
        assert np.degrees(rotation_angle(fused[k][0] @ inst.cameras[k].R_cam_court.T)) < 0.02
    assert moved.sigmas < BUMP_SIGMAS
    _, bumped = fuse_with_stereo(alone[0], alone[1], stereo(
        rotation_from_rvec(np.array([0.0, 0.004, 0.0])) @ b.R_cam_court))
    assert bumped.sigmas > BUMP_SIGMAS and bumped.degrees > 0.02


def test_a_camera_moved_since_the_previous_registration_is_reported(registered):
    first = registered.rig
    assert moved_since(registered.cameras, first) == []
    c = first.cameras[1]
    moved = Rig((first.cameras[0], PosedCamera(
        c.name, c.camera, rotation_from_rvec(np.array([0.002, 0, 0])) @ c.R_cam_world,
        c.t_cam_world)), "court", None, first.registration)
    warned = moved_since(registered.cameras, moved)
    assert len(warned) == 1 and repr(c.name) in warned[0]
    assert "moved since the previous registration" in warned[0]


def _camera_file(path, cam):
    doc = {"format": "courtside.camera/1", "method": "refined",
           "image_size": list(cam.image_size), "camera_matrix": cam.K.tolist(),
           "dist_coeffs": [float(v) for v in cam.dist],
           "uncertainty_3sigma": {"fx": 0.3, "fy": 0.3, "cx": 0.3, "cy": 0.3, "skew": 0.0,
                                  "dist_coeffs": [1e-4, 1e-4, 0.0, 0.0, 0.0]},
           "rms_px": 0.05, "err_px": [0.05, 0.05], "views": [],
           "board": {"cols": 9, "rows": 6, "square_m": 0.08}}
    path.write_text(json.dumps(doc))
    return path


def test_register_court_poses_independent_cameras_from_the_command_line(scene, tmp_path,
                                                                         capsys):
    inst, images = scene
    rng = np.random.default_rng(7)
    args = ["register-court"]
    points = {}
    for c in inst.cameras:
        args += ["--camera", f"{c.name}={_camera_file(tmp_path / f'{c.name}.json', c.camera)}"]
        cv2.imwrite(str(tmp_path / f"{c.name}.png"), images[c.name].image)
        args += ["--court-image", f"{c.name}={tmp_path / f'{c.name}.png'}"]
        points[c.name] = clicked_points(images[c.name], rng, 4, 3.0)
    (tmp_path / "points.json").write_text(json.dumps(points))
    out = tmp_path / "rig.json"
    assert main(args + ["--points", str(tmp_path / "points.json"), "--out", str(out)]) == 0
    rig = load_rig(out)
    assert rig.frame == "court" and [c.name for c in rig.cameras] == ["cam1", "cam2"]
    assert rig.registration.method == "lines"
    for pc, true in zip(rig.cameras, inst.cameras, strict=True):
        assert np.linalg.norm(pc.centre_world - true.position) < 0.02
        reg = rig.registration.camera(pc.name)
        assert reg.edge_rms_px < 0.5 and reg.lines and np.all(np.array(reg.position_3sigma_m)
                                                              > 0)
    text = capsys.readouterr().out
    assert "refined on the lines" in text and "width mm" in text


@pytest.mark.parametrize("change, message", [
    (lambda p, imgs: imgs.__setitem__("cam1", "small.png"), "but the camera was calibrated"),
    (lambda p, imgs: p["cam1"].__setitem__("near_baseline_corner", [1, 2]),
     "unknown keypoint name"),
    (lambda p, imgs: p.__setitem__("cam9", p["cam1"]), "not registered here"),
])
def test_bad_registration_input_fails_with_a_message_and_no_file(scene, tmp_path, capsys,
                                                                change, message):
    inst, images = scene
    rng = np.random.default_rng(8)
    points, imgs = {}, {}
    for c in inst.cameras:
        _camera_file(tmp_path / f"{c.name}.json", c.camera)
        cv2.imwrite(str(tmp_path / f"{c.name}.png"), images[c.name].image)
        imgs[c.name] = f"{c.name}.png"
        points[c.name] = clicked_points(images[c.name], rng, 4, 3.0)
    cv2.imwrite(str(tmp_path / "small.png"), np.zeros((360, 640, 3), np.uint8))
    change(points, imgs)
    (tmp_path / "points.json").write_text(json.dumps(points))
    out = tmp_path / "rig.json"
    args = ["register-court", "--points", str(tmp_path / "points.json"), "--out", str(out)]
    for c in inst.cameras:
        args += ["--camera", f"{c.name}={tmp_path / (c.name + '.json')}",
                 "--court-image", f"{c.name}={tmp_path / imgs[c.name]}"]
    assert main(args) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_a_points_only_stereo_registration_records_its_covariance(scene, tmp_path):
    inst, images = scene
    a, b = inst.cameras
    posed = (PosedCamera(a.name, a.camera, a.R_cam_court, a.t_cam_court),
             PosedCamera(b.name, b.camera, b.R_cam_court, b.t_cam_court))
    save_rig(tmp_path / "stereo.json", Rig(posed, "court"))
    rng = np.random.default_rng(9)
    points = {c.name: clicked_points(images[c.name], rng, 6, 0.5) for c in inst.cameras}
    (tmp_path / "points.json").write_text(json.dumps(points))
    out = tmp_path / "rig.json"
    assert main(["register-court", "--rig", str(tmp_path / "stereo.json"), "--points",
                 str(tmp_path / "points.json"), "--out", str(out)]) == 0
    reg = load_rig(out).registration
    assert reg.method == "points"
    assert all(c.edge_rms_px is None and c.lines == () for c in reg.cameras)
    assert all(np.all(np.diag(c.pose_covariance()) > 0) for c in reg.cameras)


def test_a_principal_point_off_is_pulled_back_by_the_lines(scene):
    inst, images = scene
    cam = inst.cameras[0]
    c = cam.camera
    off = type(c)(c.fx, c.fy, c.cx + 1.5, c.cy - 1.5, c.skew, c.dist, c.image_size)
    r = images[cam.name]
    reg = register_camera(cam.name, off, image=r.image,
                          points=clicked_points(r, np.random.default_rng(12), 4, 1.0))
    fit = refine_on_lines(off, r.image, reg.R_cam_court, reg.t_cam_court,
                          refine_principal_point=True)
    assert fit.refined == ("cx", "cy")
    assert np.hypot(fit.camera.cx - c.cx, fit.camera.cy - c.cy) < 0.7 * np.hypot(1.5, 1.5)
