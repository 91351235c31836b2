"""ITF court geometry, the line-call margin, and registering a rig to the court."""

import json

import numpy as np
import pytest

from courtside.core.cli.main import main
from courtside.core.court.model import (
    KEYPOINTS,
    court_image_polylines,
    court_lines,
    list_keypoints,
    signed_margin,
    signed_margins,
)
from courtside.core.court.registration import load_points, register_court
from courtside.core.errors import CourtsideError, FormatError
from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.rig import PosedCamera, Rig
from courtside.core.geometry.rotations import look_at
from courtside.core.io import load_rig, save_rig


def _lines(**kw):
    return {line.name: line for line in court_lines(**kw)}


# --- geometry -----------------------------------------------------------------------------

def test_baselines_outer_edges_are_23_77_apart():
    lines = _lines()
    assert lines["far_baseline"].x1 - lines["near_baseline"].x0 == pytest.approx(23.77)
    assert lines["near_baseline"].width == pytest.approx(0.10)
    assert _lines(baseline_width_m=0.05)["near_baseline"].x1 == pytest.approx(-11.835)


def test_sidelines_outer_edges_give_singles_and_doubles_widths():
    lines = _lines()
    singles = lines["left_singles_sideline"].y1 - lines["right_singles_sideline"].y0
    doubles = lines["left_doubles_sideline"].y1 - lines["right_doubles_sideline"].y0
    assert singles == pytest.approx(8.23)
    assert doubles == pytest.approx(10.97)
    assert lines["left_singles_sideline"].y1 - lines["left_singles_sideline"].y0 == \
        pytest.approx(0.05)


def test_service_lines_outer_edges_are_6_40_from_the_net():
    lines = _lines()
    assert lines["near_service_line"].x0 == pytest.approx(-6.40)
    assert lines["far_service_line"].x1 == pytest.approx(6.40)
    centre = lines["centre_service_line"]
    assert (centre.y0 + centre.y1) / 2 == pytest.approx(0.0)
    assert centre.y1 - centre.y0 == pytest.approx(0.05)
    mark = lines["near_centre_mark"]
    assert mark.x1 - mark.x0 == pytest.approx(0.10)
    assert mark.x0 == pytest.approx(lines["near_baseline"].x1)  # touches the baseline


def test_polylines_and_polygons_are_ground_rectangles():
    poly = court_image_polylines()
    assert poly.shape == (len(court_lines()), 4, 3)
    assert np.all(poly[:, :, 2] == 0.0)
    assert court_lines()[0].polygon().shape == (4, 2)


def test_keypoints_are_outer_corners_and_net_points_are_above_ground():
    assert KEYPOINTS["near_baseline_singles_left"] == pytest.approx((-11.885, 4.115, 0.0))
    assert KEYPOINTS["far_baseline_doubles_right"] == pytest.approx((11.885, -5.485, 0.0))
    assert KEYPOINTS["near_service_line_centre"] == pytest.approx((-6.40, 0.0, 0.0))
    assert KEYPOINTS["net_post_left_top"] == pytest.approx((0.0, 6.399, 1.07))
    assert KEYPOINTS["net_centre_top"][2] == pytest.approx(0.914)
    names = [n for n, _ in list_keypoints()]
    assert names == list(KEYPOINTS)
    assert all(xyz.shape == (3,) for _, xyz in list_keypoints())


# --- line calls ---------------------------------------------------------------------------

def test_ball_centred_on_the_outer_edge_is_in_with_zero_margin():
    margin, line = signed_margin(np.array([-11.885, 1.0]))
    assert margin == 0.0
    assert line == "near_baseline"


def test_ball_one_centimetre_beyond_the_baseline_is_out():
    margin, line = signed_margin(np.array([-11.895, 1.0]))
    assert margin == pytest.approx(-0.01)
    assert line == "near_baseline"


def test_footprint_radius_makes_a_ball_one_centimetre_out_touch_the_line():
    margin, _ = signed_margin(np.array([11.895, 0.0]), footprint_radius_m=0.015)
    assert margin == pytest.approx(0.005)
    margin, _ = signed_margin(np.array([11.895, 0.0]), footprint_radius_m=0.005)
    assert margin < 0


def test_inside_margin_is_the_distance_to_the_nearest_line():
    margin, line = signed_margin(np.array([0.0, 4.0]))
    assert margin == pytest.approx(0.115)
    assert line == "left_singles_sideline"
    margin, line = signed_margin(np.array([0.0, 4.5]), "doubles")
    assert margin == pytest.approx(0.985)
    assert line == "left_doubles_sideline"


def test_beyond_a_corner_the_margin_is_measured_to_the_corner():
    margin, line = signed_margin(np.array([-11.885 - 0.03, -4.115 - 0.04]))
    assert margin == pytest.approx(-0.05)
    assert line == "right_singles_sideline"


def test_service_box_margins():
    margin, line = signed_margin(np.array([-6.38, 2.0]), serve_box="near_left")
    assert margin == pytest.approx(0.02)
    assert line == "near_service_line"
    margin, line = signed_margin(np.array([-3.0, -0.02]), serve_box="near_left")
    assert margin == pytest.approx(0.005)   # on the centre service line: IN
    assert line == "centre_service_line"
    margin, line = signed_margin(np.array([-3.0, -0.03]), serve_box="near_left")
    assert margin < 0
    margin, line = signed_margin(np.array([3.0, -2.0]), serve_box="far_right")
    assert margin > 0
    margin, line = signed_margin(np.array([-3.0, -2.0]), serve_box="far_right")
    assert margin == pytest.approx(-3.0)
    assert line == "net"


def test_vectorized_margins_match_the_scalar_ones():
    rng = np.random.default_rng(0)
    xy = rng.uniform([-13, -6], [13, 6], size=(50, 2))
    m, lines = signed_margins(xy, "doubles", footprint_radius_m=0.03)
    for k in range(len(xy)):
        mk, lk = signed_margin(xy[k], "doubles", footprint_radius_m=0.03)
        assert m[k] == pytest.approx(mk)
        assert lines[k] == lk


# --- registration -------------------------------------------------------------------------

CAM = CameraModel(1400.0, 1400.0, 640.0, 360.0, dist=np.array([-0.08, 0.02, 0, 0, 0]),
                  image_size=(1280, 720))


TRUE_LEFT = look_at([-20.0, 7.0, 8.0], [-4.0, 0.0, 0.0])
TRUE_RIGHT = look_at([-20.0, -7.0, 8.0], [-4.0, 0.0, 0.0])


def _left_frame_rig() -> Rig:
    R_l, t_l = TRUE_LEFT
    R_r, t_r = TRUE_RIGHT
    R_rl = R_r @ R_l.T
    t_rl = t_r - R_rl @ t_l
    return Rig((PosedCamera("left", CAM, np.eye(3), np.zeros(3)),
                PosedCamera("right", CAM, R_rl, t_rl)), frame="left")


def _clicks(seed=1, noise=0.3) -> dict:
    rng = np.random.default_rng(seed)
    out = {}
    for name, (R, t) in (("left", TRUE_LEFT), ("right", TRUE_RIGHT)):
        pts = {}
        for kp, xyz in KEYPOINTS.items():
            X = np.array([xyz])
            if (X @ R.T + t)[0, 2] <= 0:
                continue
            uv = CAM.project(X, R, t)[0] + rng.normal(0, noise, 2)
            if 0 <= uv[0] < 1280 and 0 <= uv[1] < 720:
                pts[kp] = (float(uv[0]), float(uv[1]))
        out[name] = pts
    return out


def test_synthetic_cameras_see_enough_keypoints():
    clicks = _clicks()
    assert len(clicks["left"]) >= 8 and len(clicks["right"]) >= 8


def test_registration_recovers_camera_positions():
    reg = register_court(_left_frame_rig(), _clicks())
    assert reg.rig.frame == "court"
    true_l = -TRUE_LEFT[0].T @ TRUE_LEFT[1]
    true_r = -TRUE_RIGHT[0].T @ TRUE_RIGHT[1]
    assert np.linalg.norm(reg.camera_positions["left"] - true_l) < 0.05
    assert np.linalg.norm(reg.camera_positions["right"] - true_r) < 0.05
    assert max(e for d in reg.per_point_px.values() for e in d.values()) < 1.0
    assert reg.rms_px < 1.0
    # the rig's relative pose is kept exactly
    assert np.allclose(reg.rig.R_right_left, _left_frame_rig().R_right_left, atol=1e-9)
    assert np.allclose(reg.rig.t_right_left, _left_frame_rig().t_right_left, atol=1e-9)


def test_three_points_are_refused():
    clicks = _clicks()
    clicks["left"] = dict(list(clicks["left"].items())[:3])
    with pytest.raises(CourtsideError, match="3 keypoint"):
        register_court(_left_frame_rig(), clicks)


def test_unknown_keypoint_is_refused_with_the_valid_names():
    clicks = _clicks()
    clicks["left"]["baseline_corner"] = (100.0, 100.0)
    with pytest.raises(CourtsideError, match="near_baseline_singles_left"):
        register_court(_left_frame_rig(), clicks)


def test_collinear_points_are_refused():
    clicks = _clicks(noise=0.0)
    on_baseline = ["far_baseline_doubles_left", "far_baseline_singles_left",
                   "far_baseline_centre", "far_baseline_singles_right"]
    clicks["left"] = {k: clicks["left"][k] for k in on_baseline}
    with pytest.raises(CourtsideError, match="one line"):
        register_court(_left_frame_rig(), clicks)


def test_a_grossly_wrong_point_is_named():
    clicks = _clicks()
    u, v = clicks["right"]["near_service_line_centre"]
    clicks["right"]["near_service_line_centre"] = (u + 50.0, v)
    with pytest.raises(CourtsideError, match=r"do not fit.*right/near_service_line_centre"):
        register_court(_left_frame_rig(), clicks)


def test_load_points_refuses_malformed_files(tmp_path):
    good = tmp_path / "points.json"
    good.write_text(json.dumps({"left": {"net_centre_top": [1, 2.5]}}))
    assert load_points(good) == {"left": {"net_centre_top": (1.0, 2.5)}}
    for text in ('{"left": {"net_centre_top": [1, NaN]}}', '{"left": {"net_centre_top": [1]}}',
                 '{"left": [1, 2]}', '[1, 2]', '{"left": {"a": [1, "x"]}}', "{"):
        bad = tmp_path / "bad.json"
        bad.write_text(text)
        with pytest.raises(FormatError):
            load_points(bad)


# --- command line -------------------------------------------------------------------------

def test_cli_lists_keypoints(capsys):
    assert main(["register-court", "--list-keypoints"]) == 0
    out = capsys.readouterr().out
    assert "near_baseline_singles_left" in out and "net_post_left_top" in out
    line = next(ln for ln in out.splitlines() if ln.startswith("near_baseline_singles_left "))
    assert [float(v) for v in line.split()[1:]] == pytest.approx([-11.885, 4.115, 0.0])


def test_cli_registers_a_rig_to_the_court(tmp_path, capsys):
    rig_in, pts, rig_out = tmp_path / "rig.json", tmp_path / "points.json", tmp_path / "c.json"
    save_rig(rig_in, _left_frame_rig())
    pts.write_text(json.dumps({c: {k: list(uv) for k, uv in d.items()}
                               for c, d in _clicks().items()}))
    code = main(["register-court", "--rig", str(rig_in), "--points", str(pts),
                 "--out", str(rig_out)])
    out = capsys.readouterr().out
    assert code == 0
    assert json.loads(rig_out.read_text())["frame"] == "court"
    assert load_rig(rig_out).frame == "court"
    assert "camera left at" in out


def test_cli_bad_points_exit_2_and_write_nothing(tmp_path, capsys):
    rig_in, pts, rig_out = tmp_path / "rig.json", tmp_path / "points.json", tmp_path / "c.json"
    save_rig(rig_in, _left_frame_rig())
    pts.write_text(json.dumps({"left": {"net_centre_top": [1, 2]}}))
    code = main(["register-court", "--rig", str(rig_in), "--points", str(pts),
                 "--out", str(rig_out)])
    assert code == 2
    assert "1 keypoint" in capsys.readouterr().err
    assert not rig_out.exists()
    assert main(["register-court", "--rig", str(rig_in)]) == 2
