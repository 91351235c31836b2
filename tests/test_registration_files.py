"""The registration in the rig file and the session, court frames from videos, and the click
test that replaced the fixed pixel limit."""

import json
from dataclasses import replace

import cv2
import numpy as np
import pytest

from courtside.core.court.clicked_pose import (
    ClickError,
    check_camera_points,
    click_limit_sigmas,
    clicks_pose_covariance,
    contradicting_clicks,
    studentized_from_fit,
)
from courtside.core.court.rig_fusion import pose_change_sigmas, whitener
from courtside.core.errors import FormatError, ImageError
from courtside.core.files.court_frame import read_court_frame
from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.rig import (
    CameraRegistration,
    LineWidth,
    PosedCamera,
    RegistrationReport,
    Rig,
)
from courtside.core.geometry.rotations import look_at, rotation_from_rvec
from courtside.core.io.codec import from_jsonable, to_jsonable
from courtside.core.io.rig_file import load_rig, rig_to_dict, save_rig

CAM = CameraModel(1500.0, 1500.0, 640.0, 360.0, 0.0, np.array([-0.1, 0.02, 0, 0, 0]),
                  (1280, 720))


def _registered_rig() -> Rig:
    cams, regs = [], []
    for k, (name, y) in enumerate((("a", 6.0), ("b", -6.0))):
        R, t = look_at(np.array([-20.0, y, 6.0]), np.array([-6.0, 0.0, 0.0]))
        cams.append(PosedCamera(name, CAM, R, t))
        cov = np.diag([1e-9, 2e-9, 1e-9, 1e-6, 2e-6, 1e-6]) * (k + 1)
        regs.append(CameraRegistration(
            name, tuple(map(float, -R.T @ t)), (0.003, 0.002, 0.004), 0.002, 0.08,
            (LineWidth("near_baseline", 420, 0.07, 0.0912, 0.0011),
             LineWidth("left_singles_sideline", 300, 0.09, 0.0502, 0.0015)),
            tuple(tuple(map(float, r)) for r in cov)))
    return Rig(tuple(cams), "court", None, RegistrationReport("lines", tuple(regs)))


def test_the_registration_is_written_in_the_contract_layout(tmp_path):
    doc = rig_to_dict(_registered_rig())
    reg = doc["registration"]
    assert reg["method"] == "lines"
    assert set(reg["cameras"]) == {"a", "b"} and set(reg["pose_cov"]) == {"a", "b"}
    a = reg["cameras"]["a"]
    assert set(a) >= {"position_m", "position_3sigma_m", "rotation_3sigma_deg", "edge_rms_px",
                      "lines"}
    assert a["lines"]["near_baseline"] == {"edge_points": 420, "rms_px": 0.07,
                                           "width_m": 0.0912, "width_3sigma_m": 0.0011}
    assert np.array(reg["pose_cov"]["b"]).shape == (6, 6)


def test_a_registered_rig_reads_back_exactly(tmp_path):
    rig = _registered_rig()
    save_rig(tmp_path / "rig.json", rig)
    back = load_rig(tmp_path / "rig.json")
    assert back.registration == rig.registration
    assert back.registration.camera("b").pose_covariance()[4, 4] == pytest.approx(4e-6)


def _with_response(rig: Rig) -> Rig:
    S = np.zeros((6, 9))
    S[1, 2], S[3, 0] = 3e-4, 1e-3
    sig = (2.0, 2.0, 0.5, 0.5, 1e-3, 1e-3, 0.0, 0.0, 0.0)
    regs = tuple(replace(c, pose_from_intrinsics=tuple(tuple(map(float, r)) for r in S),
                         intrinsics_sigma=sig) for c in rig.registration.cameras)
    return replace(rig, registration=replace(rig.registration, cameras=regs))


def test_the_pose_response_to_the_intrinsics_reads_back_and_is_optional(tmp_path):
    rig = _with_response(_registered_rig())
    doc = rig_to_dict(rig)
    assert set(doc["registration"]["intrinsics_response"]["a"]) == {"sigma", "pose_per_sigma"}
    save_rig(tmp_path / "rig.json", rig)
    back = load_rig(tmp_path / "rig.json").registration.camera("a")
    S, sig = back.intrinsics_response()
    assert S.shape == (6, 9) and S[1, 2] == 3e-4 and sig[2] == 0.5
    assert "intrinsics_response" not in rig_to_dict(_registered_rig())["registration"]
    # the session keeps it too, and a registration without one stays without
    assert from_jsonable(to_jsonable(rig)).registration == rig.registration
    plain = from_jsonable(to_jsonable(_registered_rig())).registration
    assert plain.camera("a").intrinsics_response() is None


@pytest.mark.parametrize("change, message", [
    (lambda r: r["intrinsics_response"]["a"].__setitem__("sigma", [1.0] * 5), "sigma"),
    (lambda r: r["intrinsics_response"]["a"]["sigma"].__setitem__(0, -1.0), "non-negative"),
    (lambda r: r["intrinsics_response"].__setitem__("c", r["intrinsics_response"]["a"]),
     "does not list"),
])
def test_a_damaged_pose_response_is_refused_by_name(tmp_path, change, message):
    doc = rig_to_dict(_with_response(_registered_rig()))
    change(doc["registration"])
    (tmp_path / "bad.json").write_text(json.dumps(doc))
    with pytest.raises(FormatError, match=message):
        load_rig(tmp_path / "bad.json")


def test_a_rig_file_without_registration_still_reads(tmp_path):
    rig = _registered_rig()
    doc = rig_to_dict(rig)
    del doc["registration"]
    (tmp_path / "old.json").write_text(json.dumps(doc))
    assert load_rig(tmp_path / "old.json").registration is None


@pytest.mark.parametrize("change, message", [
    (lambda r: r.__setitem__("method", "guessed"), "method"),
    (lambda r: r["cameras"].__setitem__("c", r["cameras"]["a"]), "does not have"),
    (lambda r: r["pose_cov"].pop("a"), "pose covariance"),
    (lambda r: r["pose_cov"]["a"][0].__setitem__(1, 5.0), "symmetric"),
    (lambda r: r["cameras"]["a"]["lines"]["near_baseline"].__setitem__("width_m", -1), "width"),
])
def test_a_damaged_registration_is_refused_by_name(tmp_path, change, message):
    doc = rig_to_dict(_registered_rig())
    change(doc["registration"])
    (tmp_path / "bad.json").write_text(json.dumps(doc))
    with pytest.raises(FormatError, match=message):
        load_rig(tmp_path / "bad.json")


def test_a_session_stores_the_registration_and_omits_it_when_absent():
    rig = _registered_rig()
    back = from_jsonable(to_jsonable(rig))
    assert back.registration == rig.registration
    assert np.array_equal(back.cameras[1].R_cam_world, rig.cameras[1].R_cam_world)
    plain = Rig(rig.cameras, "left")
    assert "registration" not in to_jsonable(plain)["fields"]
    assert from_jsonable(to_jsonable(plain)).registration is None


def test_a_court_frame_is_read_from_an_image_or_a_video_frame(tmp_path):
    frames = [np.full((48, 64, 3), 40 * k, np.uint8) for k in range(5)]
    path = tmp_path / "court.avi"
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25, (64, 48))
    for f in frames:
        out.write(f)
    out.release()
    assert abs(float(read_court_frame(f"{path}@3").mean()) - 120) < 6
    cv2.imwrite(str(tmp_path / "still.png"), frames[2])
    assert read_court_frame(tmp_path / "still.png").shape == (48, 64, 3)
    with pytest.raises(ImageError, match="frame 9 does not exist"):
        read_court_frame(f"{path}@9")
    with pytest.raises(ImageError, match="no such file"):
        read_court_frame(f"{tmp_path / 'missing.avi'}@1")


def test_the_click_limit_scales_with_the_stated_noise_and_the_count():
    errs = {"a": 2.0, "b": 2.5, "c": 7.0, "d": 1.0, "e": 1.5}
    assert contradicting_clicks(errs, 1.0) == [("c", 7.0)]
    assert contradicting_clicks(errs, 3.0) == []           # rough clicks: 7 px is fine
    assert click_limit_sigmas(20) > click_limit_sigmas(4)  # more clicks, a higher maximum


def test_a_click_is_studentized_by_its_leverage_in_the_whole_fit():
    # a straight-line fit of 12 "clicks" (2 rows each) with a prior row on the slope
    rng = np.random.default_rng(1)
    x = np.linspace(-1, 1, 24)
    J = np.column_stack([np.ones_like(x), x])
    J = np.vstack([J, [[0.0, 3.0]]])                     # the prior, whitened
    r = rng.normal(0, 1, 25)
    r -= J @ np.linalg.lstsq(J, r, rcond=None)[0]        # residuals at the solution
    chi2 = studentized_from_fit(J, r, 12)
    H = J @ np.linalg.pinv(J.T @ J) @ J.T
    for i in (0, 5, 11):
        M = np.eye(2) - H[2 * i:2 * i + 2, 2 * i:2 * i + 2]
        want = r[2 * i:2 * i + 2] @ np.linalg.solve(M, r[2 * i:2 * i + 2])
        assert chi2[i] == pytest.approx(want)
    # the end clicks have the most leverage: the same residual weighs more there
    flat = np.zeros(25)
    flat[0] = flat[12] = 1.0
    s = studentized_from_fit(J, flat, 12)
    assert s[0] > s[6] > 1.0


def test_clicks_are_checked_by_name_count_and_shape():
    with pytest.raises(ClickError, match="unknown keypoint"):
        check_camera_points("a", {"near_baseline_corner": (1, 2), "x": (3, 4)})
    with pytest.raises(ClickError, match="at least 4"):
        check_camera_points("a", {"near_baseline_centre": (1, 2)})
    with pytest.raises(ClickError, match="singles court"):
        check_camera_points("a", {"near_baseline_doubles_left": (1, 2)}, court="singles")


def test_a_clicks_only_covariance_shrinks_with_the_click_noise():
    R, t = look_at(np.array([-20.0, 6.0, 6.0]), np.array([-6.0, 0.0, 0.0]))
    X = np.array([[-11.885, 4.115, 0], [-11.885, -4.115, 0], [-6.4, 4.115, 0],
                  [-6.4, -4.115, 0]])
    c1 = clicks_pose_covariance(CAM, R, t, X, 1.0)
    c3 = clicks_pose_covariance(CAM, R, t, X, 3.0)
    assert np.allclose(c3, 9 * c1, rtol=1e-6)


def test_a_pose_change_is_measured_in_sigmas():
    R, t = look_at(np.array([-20.0, 6.0, 6.0]), np.array([-6.0, 0.0, 0.0]))
    cov = np.diag([1e-8] * 3 + [1e-6] * 3)
    moved = rotation_from_rvec(np.array([0.0, 0.0, 3e-4]))
    change = pose_change_sigmas(R, t, moved @ R, t, cov)
    assert change.sigmas == pytest.approx(3.0, rel=1e-3)
    assert change.degrees == pytest.approx(np.degrees(3e-4), rel=1e-6)
    W = whitener(np.zeros((6, 6)))                  # a zero covariance: finite, very stiff
    assert np.all(np.isfinite(W)) and W[0, 0] > 1e6


def test_good_clicks_are_rarely_refused_and_a_slip_is_caught():
    from courtside.core.court.clicked_pose import pose_from_clicks, studentized_chi2
    from courtside.core.court.model import KEYPOINTS

    R, t = look_at(np.array([-20.0, 6.0, 6.0]), np.array([-6.0, 0.0, 0.0]))
    names = ["near_baseline_singles_left", "near_baseline_singles_right",
             "near_service_line_singles_left", "near_service_line_singles_right",
             "near_service_line_centre"]
    rng = np.random.default_rng(0)
    refused = {4: 0, 5: 0}
    for n in refused:
        X = np.array([KEYPOINTS[k] for k in names[:n]])
        for _ in range(300):
            uv = CAM.project(X, R, t) + rng.normal(0, 1.0, (n, 2))
            Rf, tf = pose_from_clicks("a", CAM, X, uv)
            chi2 = dict(zip(names, studentized_chi2(CAM, Rf, tf, X, uv, 1.0), strict=False))
            errs = {k: 0.0 for k in chi2}
            refused[n] += bool(contradicting_clicks(errs, 1.0, studentized=chi2))
    assert refused[4] <= 3 and refused[5] <= 3          # the nominal rate: 1e-3
    X = np.array([KEYPOINTS[k] for k in names])
    uv = CAM.project(X, R, t) + rng.normal(0, 1.0, (5, 2))
    uv[2] += 12.0                                       # a slip of 12 px at 1 px of noise
    Rf, tf = pose_from_clicks("a", CAM, X, uv)
    chi2 = dict(zip(names, studentized_chi2(CAM, Rf, tf, X, uv, 1.0), strict=True))
    bad = contradicting_clicks({k: 0.0 for k in names}, 1.0, studentized=chi2)
    assert names[2] in [k for k, _ in bad]
