"""The command line: contracts of docs/design.md, one-line errors with exit code 2, no output
written on failure."""

import json

import cv2
import numpy as np
import pytest

from courtside.core.cli.main import main
from courtside.core.io import load_camera, load_rig
from courtside.core.synth import render_stereo_capture, write_stereo_capture
from tests.test_stereo import BOARD, LEFT, R_RL, RIGHT, T_RL

from .conftest import real_set


@pytest.fixture(scope="module")
def stereo_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("pairs")
    cap = render_stereo_capture(LEFT, RIGHT, R_RL, T_RL, BOARD, 8, seed=3)
    write_stereo_capture(cap, folder)
    return folder


def _run(capsys, *args):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_calibrate_prints_the_paper_table_and_writes_the_camera_file(tmp_path, capsys):
    src = real_set("opencv-left")
    out = tmp_path / "left.json"
    code, stdout, _ = _run(capsys, "calibrate", src, "--board", "9x6", "--square", "0.03",
                           "--method", "default", "--out", out)
    assert code == 0
    for key in ("fc", "cc", "alpha_c", "kc", "err"):
        assert key in stdout
    doc = json.loads(out.read_text())
    assert doc["format"] == "courtside.camera/1" and doc["method"] == "default"
    assert doc["image_size"] == [640, 480] and len(doc["views"]) == 13
    assert abs(load_camera(out).camera.fx - 532) < 3


def test_calibrate_measures_a_bowed_board_and_warns_when_told_it_is_flat(tmp_path, capsys):
    from courtside.core.synth import random_board_poses, render_checkerboard
    from courtside.core.synth.board_shape import BentBoard

    rng = np.random.default_rng(8)
    views = tmp_path / "views"
    views.mkdir()
    for k, (R, t) in enumerate(random_board_poses(LEFT, BOARD, 12, rng)):
        img = render_checkerboard(LEFT, BOARD, R, t, rng=rng,
                                  shape=BentBoard(BOARD, (1.2e-3, -0.5e-3))).image
        cv2.imwrite(str(views / f"view{k:02d}.png"), img)
    args = ["calibrate", views, "--board", "9x6", "--square", "0.03"]
    code, stdout, _ = _run(capsys, *args, "--out", tmp_path / "bowed.json")
    assert code == 0 and "warp    =" in stdout and "warning:" not in stdout
    bowed = load_camera(tmp_path / "bowed.json")
    assert np.allclose(bowed.warp.warp_m, (1.2e-3, -0.5e-3), atol=0.05e-3)
    code, stdout, _ = _run(capsys, *args, "--board-shape", "flat", "--out", tmp_path / "flat.json")
    assert code == 0 and "warp    =" not in stdout
    assert "warning: the model is wrong" in stdout and "not flat" in stdout
    flat = json.loads((tmp_path / "flat.json").read_text())
    assert "warp_m" not in flat["board"]
    assert any(n.startswith("warning:") for n in flat["notes"])


def test_stereo_calibrate_writes_a_rig_in_the_left_frame(tmp_path, capsys, stereo_folder):
    out = tmp_path / "rig.json"
    code, stdout, _ = _run(capsys, "stereo-calibrate",
                           "--left", *sorted(stereo_folder.glob("left*.png")),
                           "--right", *sorted(stereo_folder.glob("right*.png")),
                           "--board", "9x6", "--square", "0.03", "--method", "default",
                           "--out", out)
    assert code == 0 and "baseline" in stdout
    rig = load_rig(out)
    assert rig.frame == "left" and rig.stereo is not None
    assert abs(rig.stereo.baseline_m - np.linalg.norm(T_RL)) < 2e-3
    doc = json.loads(out.read_text())
    assert set(doc["stereo"]) >= {"rms_px", "epipolar_px", "baseline_m", "baseline_3sigma_m",
                                  "rigid", "flagged_pairs"}


def test_export_to_opencv_reads_back_with_filestorage(tmp_path, capsys, stereo_folder):
    rig_path = tmp_path / "rig.json"
    assert _run(capsys, "stereo-calibrate", "--left", *sorted(stereo_folder.glob("left*.png")),
                "--right", *sorted(stereo_folder.glob("right*.png")), "--board", "9x6",
                "--square", "0.03", "--method", "default", "--out", rig_path)[0] == 0
    out = tmp_path / "stereo.yaml"
    assert _run(capsys, "export", rig_path, "--to", "opencv", "--out", out)[0] == 0
    fs = cv2.FileStorage(str(out), cv2.FILE_STORAGE_READ)
    assert fs.getNode("M1").mat().shape == (3, 3) and fs.getNode("T").mat().size == 3
    fs.release()


@pytest.mark.parametrize("args, message", [
    (["--board", "9x7", "--square", "0.03"], "no 9x7 board found"),
    (["--board", "nine", "--square", "0.03"], "COLSxROWS"),
    (["--board", "9x6", "--square", "-1"], "positive"),
])
def test_bad_board_arguments_exit_2_with_one_line(tmp_path, capsys, args, message):
    out = tmp_path / "cam.json"
    three = sorted(real_set("opencv-left").glob("*.jpg"))[:3]   # a failed search is slow
    code, _, err = _run(capsys, "calibrate", *three, *args, "--out", out)
    assert code == 2
    assert message in err and "Traceback" not in err
    assert err.strip().count("\n") == 0 or err.strip().splitlines()[-1].startswith("courtside")
    assert not out.exists()


def test_corrupt_and_mixed_images_are_refused(tmp_path, capsys):
    bad = tmp_path / "bad.jpg"
    bad.write_bytes(b"\xff\xd8\xff\xe0 not really a jpeg")
    code, _, err = _run(capsys, "calibrate", bad, "--board", "9x6", "--square", "0.03",
                        "--out", tmp_path / "c.json")
    assert code == 2 and "bad.jpg" in err and "JPEG" in err
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), np.zeros((100, 120), np.uint8))
    src = sorted(real_set("opencv-left").glob("*.jpg"))[:3]
    code, _, err = _run(capsys, "calibrate", *src, small, "--board", "9x6", "--square", "0.03",
                        "--out", tmp_path / "c.json")
    assert code == 2 and "mixed sizes" in err


def test_too_few_views_is_refused(tmp_path, capsys):
    src = sorted(real_set("opencv-left").glob("*.jpg"))[:2]
    out = tmp_path / "c.json"
    code, _, err = _run(capsys, "calibrate", *src, "--board", "9x6", "--square", "0.03",
                        "--out", out)
    assert code == 2 and "at least 3" in err and not out.exists()


def test_malformed_rig_file_is_refused_by_export(tmp_path, capsys):
    bad = tmp_path / "rig.json"
    bad.write_text('{"format": "courtside.rig/1", "frame": "left", "cameras": [{"name": 1}]')
    code, _, err = _run(capsys, "export", bad, "--to", "opencv", "--out", tmp_path / "x.yaml")
    assert code == 2 and "rig.json" in err
    nan = tmp_path / "nan.json"
    nan.write_text('{"format": "courtside.rig/1", "frame": "left", "cameras": NaN}')
    code, _, err = _run(capsys, "export", nan, "--to", "opencv", "--out", tmp_path / "y.yaml")
    assert code == 2 and not (tmp_path / "y.yaml").exists()


def test_help_lists_the_commands(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    for cmd in ("calibrate", "stereo-calibrate", "export", "demo", "gui"):
        assert cmd in text
