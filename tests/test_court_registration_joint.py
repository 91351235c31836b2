"""Court registration refined jointly with the stereo calibration's relative pose.

The rig is :func:`courtside.core.synth.rally.courtside_rig` (two cameras 13 m apart behind the near
baseline). A "stereo calibration" of it is the true relative pose perturbed by a draw from a
stated covariance; the clicks are the true projections of the court keypoints plus pixel
noise. Holding the perturbed relative pose fixed forces both cameras onto a wrong rig; the
joint refinement weighs it against the clicks.
"""

import json

import numpy as np
import pytest

from courtside.core.cli.main import main
from courtside.core.court.model import KEYPOINTS
from courtside.core.court.registration import (
    BUMP_SIGMAS,
    RELATIVE_POSE_FIXED,
    RELATIVE_POSE_JOINT,
    register_court,
)
from courtside.core.errors import CourtsideError
from courtside.core.geometry.rig import PosedCamera, Rig, StereoReport
from courtside.core.geometry.rotations import rotation_angle, rotation_from_rvec, rvec_from_rotation
from courtside.core.io import load_rig, save_rig
from courtside.core.synth.rally import courtside_rig

TRUE = courtside_rig()
R_RL = TRUE.cameras[1].R_cam_world @ TRUE.cameras[0].R_cam_world.T
T_RL = TRUE.cameras[1].t_cam_world - R_RL @ TRUE.cameras[0].t_cam_world

# The stereo calibration's uncertainty: 1.5 mrad per rotation axis, 5 mm per translation
# axis, rotation about y correlated with translation along x (and x with y) as a board
# seen from two sides leaves them.
_SIG = np.array([1.5e-3, 1.5e-3, 1.5e-3, 5e-3, 5e-3, 5e-3])
_CORR = np.eye(6)
_CORR[1, 3] = _CORR[3, 1] = 0.6
_CORR[0, 4] = _CORR[4, 0] = -0.5
COV = _CORR * np.outer(_SIG, _SIG)
NOISE_PX = 0.5
TRIALS = 10


def _clicks(rng: np.random.Generator, noise_px: float = NOISE_PX) -> dict:
    out = {}
    for pc in TRUE.cameras:
        w, h = pc.camera.image_size
        pts = {}
        for name, xyz in KEYPOINTS.items():
            X = np.array([xyz])
            if (X @ pc.R_cam_world.T + pc.t_cam_world)[0, 2] <= 0:
                continue
            uv = pc.camera.project(X, pc.R_cam_world, pc.t_cam_world)[0]
            if 0 <= uv[0] < w and 0 <= uv[1] < h:
                u, v = uv + rng.normal(0.0, noise_px, 2)
                pts[name] = (float(u), float(v))
        out[pc.name] = pts
    return out


def _stereo_rig(delta: np.ndarray, cov: np.ndarray | None, *, report: bool = True) -> Rig:
    """The rig as stereo-calibrate would write it: left at the origin, the relative pose
    off the truth by ``delta`` = [d rvec (rad), d t (m)]."""
    R = rotation_from_rvec(rvec_from_rotation(R_RL) + delta[:3])
    t = T_RL + delta[3:]
    stereo = StereoReport(rms_px=0.3, epipolar_px=0.1, baseline_m=float(np.linalg.norm(t)),
                          baseline_3sigma_m=0.015, rigid=True, pairs_used=12,
                          relative_pose_cov=cov) if report else None
    left, right = TRUE.cameras
    return Rig((PosedCamera("left", left.camera, np.eye(3), np.zeros(3)),
                PosedCamera("right", right.camera, R, t)), frame="left", stereo=stereo)


def _errors(reg) -> dict[str, float]:
    """Errors against the truth: relative pose, and each camera's court pose."""
    rig = reg.rig
    out = {"rel_deg": np.degrees(rotation_angle(rig.R_right_left @ R_RL.T)),
           "rel_mm": 1000 * np.linalg.norm(rig.t_right_left - T_RL)}
    for pc, true in zip(rig.cameras, TRUE.cameras, strict=True):
        out[f"{pc.name}_deg"] = np.degrees(rotation_angle(pc.R_cam_world @ true.R_cam_world.T))
        out[f"{pc.name}_mm"] = 1000 * np.linalg.norm(pc.centre_world - true.centre_world)
    return out


@pytest.fixture(scope="module")
def trials():
    """Joint and fixed registrations of the same clicks and the same perturbed rig."""
    joint, fixed, regs = [], [], []
    for seed in range(TRIALS):
        rng = np.random.default_rng(100 + seed)
        delta = rng.multivariate_normal(np.zeros(6), COV)
        clicks = _clicks(rng)
        j = register_court(_stereo_rig(delta, COV), clicks, point_sigma_px=NOISE_PX)
        # A perturbed rig held fixed often cannot fit 0.5 px clicks within 3 px.
        f = register_court(_stereo_rig(delta, None), clicks, max_px=50.0)
        joint.append(_errors(j))
        fixed.append(_errors(f))
        regs.append(j)
    mean = {k: (float(np.mean([e[k] for e in joint])), float(np.mean([e[k] for e in fixed])))
            for k in joint[0]}
    return joint, fixed, mean, regs


def test_joint_refinement_recovers_the_relative_rotation_better(trials):
    joint, fixed, mean, _ = trials
    # Over these seeds: 0.032 degrees joint against 0.137 held fixed (the ratio stays within
    # 0.21-0.26 over other seed sets, and 8-10 of 10 trials improve).
    j, f = mean["rel_deg"]
    assert j < 0.5 * f
    assert sum(a["rel_deg"] < b["rel_deg"] for a, b in zip(joint, fixed, strict=True)) >= 7


def test_joint_refinement_does_not_worsen_the_relative_translation(trials):
    # The far court says little about a 5 mm shift of a camera; what it says helps
    # (5.9 mm against 9.6 here; a ratio of 0.6-0.8 over other seed sets).
    j, f = trials[2]["rel_mm"]
    assert j < 0.95 * f


def test_joint_refinement_poses_both_cameras_better(trials):
    mean = trials[2]
    for cam in ("left", "right"):
        j, f = mean[f"{cam}_mm"]
        assert j < 0.75 * f, cam  # camera centres: ~6 mm against ~20 mm (ratio 0.24-0.63)
        j, f = mean[f"{cam}_deg"]
        assert j < 0.7 * f, cam  # orientations: ~0.025 against ~0.07 deg (ratio 0.33-0.47)


def test_joint_registration_reports_the_move_and_no_bump(trials):
    for reg in trials[3]:
        assert reg.relative_pose == RELATIVE_POSE_JOINT
        assert reg.relative_pose_moved_sigmas is not None
        assert 0 < reg.relative_pose_moved_sigmas < BUMP_SIGMAS
        assert reg.relative_pose_moved_deg > 0 and reg.relative_pose_moved_mm > 0
        assert reg.warnings == ()
        assert reg.rms_px < 3 * NOISE_PX
        assert reg.rig.frame == "court" and set(reg.camera_positions) == {"left", "right"}


@pytest.mark.parametrize("cov", [COV * 1e-12, np.zeros((6, 6)), -1e-6 * np.eye(6)],
                         ids=["tiny", "zero", "indefinite"])
def test_a_tiny_covariance_reproduces_the_fixed_result(cov):
    rng = np.random.default_rng(7)
    delta = rng.multivariate_normal(np.zeros(6), COV)
    clicks = _clicks(rng)
    stiff = register_court(_stereo_rig(delta, cov), clicks, max_px=50.0)
    fixed = register_court(_stereo_rig(delta, None), clicks, max_px=50.0)
    assert stiff.relative_pose == RELATIVE_POSE_JOINT
    for a, b in zip(stiff.rig.cameras, fixed.rig.cameras, strict=True):
        np.testing.assert_allclose(a.R_cam_world, b.R_cam_world, atol=1e-7)
        np.testing.assert_allclose(a.t_cam_world, b.t_cam_world, atol=1e-6)
    assert stiff.rms_px == pytest.approx(fixed.rms_px, abs=1e-4)
    assert stiff.relative_pose_moved_deg < 1e-5 and stiff.relative_pose_moved_mm < 1e-3


@pytest.mark.parametrize("report", [True, False], ids=["no covariance", "no stereo report"])
def test_a_rig_without_covariance_holds_the_relative_pose_fixed(report):
    rng = np.random.default_rng(3)
    rig = _stereo_rig(np.zeros(6), None, report=report)
    reg = register_court(rig, _clicks(rng))
    assert reg.relative_pose == RELATIVE_POSE_FIXED
    assert reg.relative_pose == "held fixed (no stereo covariance in the rig)"
    assert reg.relative_pose_moved_sigmas is None
    assert reg.relative_pose_moved_deg == 0.0 and reg.relative_pose_moved_mm == 0.0
    np.testing.assert_allclose(reg.rig.R_right_left, rig.R_right_left, atol=1e-9)
    np.testing.assert_allclose(reg.rig.t_right_left, rig.t_right_left, atol=1e-9)


def test_a_bumped_camera_is_warned_about():
    # The right camera turned by 1 degree (11 sigma) after the stereo calibration.
    rng = np.random.default_rng(5)
    delta = np.array([0.0, np.radians(1.0), 0.0, 0.0, 0.0, 0.0])
    reg = register_court(_stereo_rig(delta, COV), _clicks(rng), point_sigma_px=NOISE_PX)
    assert reg.relative_pose_moved_sigmas > BUMP_SIGMAS
    assert reg.relative_pose_moved_deg == pytest.approx(1.0, abs=0.15)
    assert len(reg.warnings) == 1 and "bumped" in reg.warnings[0]
    assert "calibrate the stereo pair again" in reg.warnings[0]
    # The clicks still fit: the refinement found most of where the camera went (the prior
    # still pulls it back a little).
    assert reg.rms_px < 3 * NOISE_PX
    assert _errors(reg)["rel_deg"] < 0.25


def test_only_the_right_camera_clicked_is_posed_through_the_prior():
    rng = np.random.default_rng(11)
    clicks = {"right": _clicks(rng)["right"]}
    reg = register_court(_stereo_rig(np.zeros(6), COV), clicks, point_sigma_px=NOISE_PX)
    assert reg.relative_pose == RELATIVE_POSE_JOINT
    assert reg.relative_pose_moved_sigmas < 1e-3  # nothing pulls it from the prior
    assert set(reg.per_point_px) == {"right"}
    assert _errors(reg)["left_mm"] < 100


# --- the refusals still hold with the joint refinement -------------------------------------

def _joint_rig() -> Rig:
    return _stereo_rig(np.zeros(6), COV)


def test_joint_three_points_are_refused():
    clicks = _clicks(np.random.default_rng(1))
    clicks["left"] = dict(list(clicks["left"].items())[:3])
    with pytest.raises(CourtsideError, match="3 keypoint"):
        register_court(_joint_rig(), clicks)


def test_joint_collinear_points_are_refused():
    clicks = _clicks(np.random.default_rng(1), noise_px=0.0)
    on_baseline = ["near_baseline_singles_left", "near_baseline_centre",
                   "near_baseline_singles_right", "near_baseline_doubles_right"]
    clicks["left"] = {k: clicks["left"][k] for k in on_baseline}
    with pytest.raises(CourtsideError, match="one line"):
        register_court(_joint_rig(), clicks)


def test_joint_a_grossly_wrong_point_is_named():
    clicks = _clicks(np.random.default_rng(1))
    u, v = clicks["right"]["near_service_line_centre"]
    clicks["right"]["near_service_line_centre"] = (u + 50.0, v)
    with pytest.raises(CourtsideError, match=r"do not fit.*right/near_service_line_centre"):
        register_court(_joint_rig(), clicks)


def test_a_non_positive_point_sigma_is_refused():
    with pytest.raises(CourtsideError, match="positive"):
        register_court(_joint_rig(), _clicks(np.random.default_rng(1)), point_sigma_px=0.0)


# --- command line -------------------------------------------------------------------------

def _cli(tmp_path, rig: Rig, clicks: dict, *extra: str) -> int:
    rig_in, pts = tmp_path / "rig.json", tmp_path / "points.json"
    save_rig(rig_in, rig)
    pts.write_text(json.dumps({c: {k: list(uv) for k, uv in d.items()}
                               for c, d in clicks.items()}))
    return main(["register-court", "--rig", str(rig_in), "--points", str(pts),
                 "--out", str(tmp_path / "court.json"), *extra])


def test_cli_says_the_relative_pose_was_refined_jointly(tmp_path, capsys):
    rng = np.random.default_rng(2)
    delta = rng.multivariate_normal(np.zeros(6), COV)
    assert _cli(tmp_path, _stereo_rig(delta, COV), _clicks(rng), "--point-sigma-px",
                "0.5") == 0
    out, err = capsys.readouterr()
    line = next(ln for ln in out.splitlines() if ln.startswith("relative pose"))
    assert "refined jointly" in line and "deg" in line and "mm" in line and "sigma" in line
    assert "warning" not in err
    court = load_rig(tmp_path / "court.json")
    assert court.frame == "court"
    np.testing.assert_array_equal(court.stereo.relative_pose_cov, COV)


def test_cli_says_the_relative_pose_was_held_fixed(tmp_path, capsys):
    assert _cli(tmp_path, _stereo_rig(np.zeros(6), None),
                _clicks(np.random.default_rng(2))) == 0
    out = capsys.readouterr().out
    assert "held fixed (no stereo covariance in the rig)" in out


def test_cli_warns_about_a_bumped_camera(tmp_path, capsys):
    delta = np.array([0.0, np.radians(1.0), 0.0, 0.0, 0.0, 0.0])
    assert _cli(tmp_path, _stereo_rig(delta, COV), _clicks(np.random.default_rng(5)),
                "--point-sigma-px", "0.5") == 0
    err = capsys.readouterr().err
    assert "courtside: warning:" in err and "bumped" in err


def test_cli_refuses_a_zero_point_sigma(tmp_path, capsys):
    assert _cli(tmp_path, _joint_rig(), _clicks(np.random.default_rng(2)),
                "--point-sigma-px", "0") == 2
    assert "positive" in capsys.readouterr().err
    assert not (tmp_path / "court.json").exists()
