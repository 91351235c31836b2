"""The truth renderer's cameras as they film a match: the net and the players in front of the
ball, and an auto exposure stepping mid-rally."""

import numpy as np
import pytest

from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.rig import PosedCamera, Rig
from courtside.core.geometry.rotations import look_at
from courtside.core.synth.ball_truth import simulate_true_shot
from courtside.core.synth.rally import PLAYER_BGR, TAPE_BGR, RallyRenderer

SIZE = (320, 180)


def _rig(centre, target) -> Rig:
    cam = CameraModel(400.0, 400.0, 159.5, 89.5, 0.0, np.zeros(5), SIZE)
    R, t = look_at(np.asarray(centre, float), np.asarray(target, float))
    other = look_at(np.array([-19.0, -6.5, 6.5]), np.array([-8.5, 0.0, 0.0]))
    return Rig((PosedCamera("low", cam, R, t), PosedCamera("high", cam, *other)), "court")


def _pixel(img, uv):
    u, v = np.round(uv).astype(int)
    return img[v, u].astype(float)


def _frames(rend):
    return list(rend.frames())


def test_a_ball_behind_the_receiver_is_hidden_in_the_view_it_is_behind():
    # a flat ball flying towards a low camera on the court's axis; the receiver stands
    # 0.6 m beside where the flight ends, between the camera and the ball's early frames
    shot = simulate_true_shot([5.0, 0.0, 1.0], [-20.0, 0.0, 3.0], [0.0, 0.0, 0.0], 0.9,
                              n_bounces_max=0)
    end = shot.positions(np.array([shot.t_end]))[0]
    rig = _rig([end[0] - 5.0, end[1] + 0.6, 0.9], [end[0] + 10.0, end[1] + 0.6, 0.9])
    shown = _frames(RallyRenderer(rig, shot, noise_std=0.0, occlusion=True, blur_steps=2))
    plain = _frames(RallyRenderer(rig, shot, noise_std=0.0, blur_steps=2))
    hidden = [k for k, (_, tr) in enumerate(shown) if tr.occluded["low"]]
    assert 10 < len(hidden) < len(shown) - 10
    for k in hidden:
        imgs, tr = shown[k]
        assert tr.xyz[0] > end[0] + 3.0           # only while the ball is far behind him
        assert np.abs(_pixel(imgs["low"], tr.uv["low"]) - PLAYER_BGR).max() <= 2
        # without occlusion the ball is drawn over him, ball-coloured
        assert np.abs(_pixel(plain[k][0]["low"], tr.uv["low"]) - PLAYER_BGR).max() > 50
        assert not any(plain[k][1].occluded.values())
    for imgs, tr in shown[-5:]:                  # nearer the camera than he is: in front
        assert not tr.occluded["low"]
        assert np.abs(_pixel(imgs["low"], tr.uv["low"]) - PLAYER_BGR).max() > 50


def test_a_ball_beyond_the_net_is_hidden_by_its_tape():
    # a low camera behind the near baseline; the ball on the far side, its line of sight
    # crossing the net's white top band (0.89 m high at x = 0, the band 0.864-0.914 m)
    shot = simulate_true_shot([6.0, -0.5, 0.84], [0.0, 2.0, 0.0], [0.0, 0.0, 0.0], 0.05,
                              n_bounces_max=0)
    rig = _rig([-12.0, 0.0, 1.0], [6.0, 0.0, 0.84])
    imgs, tr = _frames(RallyRenderer(rig, shot, noise_std=0.0, occlusion=True,
                                     distractors=False))[5]
    assert tr.occluded["low"] and not tr.occluded["high"]
    assert np.abs(_pixel(imgs["low"], tr.uv["low"]) - TAPE_BGR).max() <= 3
    # the band is drawn in the background too, where no ball is
    rend = RallyRenderer(rig, shot, noise_std=0.0, occlusion=True, distractors=False)
    assert np.abs(_pixel(rend.background["low"], tr.uv["low"] + [30, 0]) - TAPE_BGR).max() <= 3


def _streak_px(img, background) -> float:
    ink = np.abs(img.astype(float) - background).sum(axis=2) > 30
    cols = np.flatnonzero(ink.any(axis=0))
    return float(cols.max() - cols.min() + 1) if cols.size else 0.0


def test_an_exposure_change_mid_rally_lengthens_the_blur_from_that_frame():
    # a fast ball crossing the low camera's view; its shutter goes from 0.5 to 2 ms at
    # frame 6
    shot = simulate_true_shot([-6.0, -0.8, 1.0], [0.0, 40.0, 0.0], [0.0, 0.0, 0.0], 0.06,
                              n_bounces_max=0)
    rig = _rig([-9.0, 0.0, 1.0], [-6.0, 0.0, 1.0])
    rend = RallyRenderer(rig, shot, noise_std=0.0, distractors=False, exposure_s=0.5e-3,
                         exposure_changes={"low": (6, 2e-3)})
    bg = rend.background["low"]
    frames = _frames(rend)
    before = [_streak_px(f["low"], bg) for f, _ in frames[2:6]]
    after = [_streak_px(f["low"], bg) for f, _ in frames[6:10]]
    assert min(after) > max(before) + 5   # 40 m/s for 1.5 ms more, 3 m away: 8 px


@pytest.mark.parametrize("change, match", [({"nobody": (3, 1e-3)}, "nobody"),
                                           ({"low": (3, 0.0)}, "positive")])
def test_an_exposure_change_of_no_camera_or_no_time_is_refused(change, match):
    shot = simulate_true_shot([-6.0, 0.0, 1.0], [0.0, 4.0, 0.0], [0.0, 0.0, 0.0], 0.02,
                              n_bounces_max=0)
    with pytest.raises(ValueError, match=match):
        RallyRenderer(_rig([-14.0, 0.0, 1.0], [-6.0, 0.0, 1.0]), shot,
                      exposure_changes=change)
