"""The review engine: what the official's workspace shows, computed headless."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from courtside.core.court.model import court_lines
from courtside.core.errors import CourtsideError, FormatError, ImageError, InputFileError
from courtside.core.io import save_rig
from courtside.core.io.track_file import load_track, save_track, track_to_dict
from courtside.core.review import (
    DROPPED,
    HIGH_REPROJ,
    NO_BALL,
    ONE_CAMERA,
    TRACKED,
    FrameReader,
    bounce_closeup,
    court_polylines_px,
    epipolar_curve,
    epipolar_distance_px,
    export_scene,
    frame_status,
    health_stretches,
    open_review,
    point_speeds,
    track_px,
    write_replay_clip,
)
from courtside.core.review.inputs import NO_BOUNCE
from courtside.core.synth.rally import courtside_rig
from courtside.core.tracking.line_call import call_bounce
from courtside.core.tracking.pipeline import BounceCall, Gap, Track, TrackPoint

SMALL = (320, 180)


def small_rig():
    return courtside_rig(SMALL, focal_px=325.0)


def make_track(fps=340.0, n=40, *, bounces=True, gaps=()):
    """A ball flying at 10 m/s along -x, one point per frame except in ``gaps``."""
    skip = {f for g in gaps for f in range(g.first_frame, g.last_frame + 1)}
    pts = tuple(TrackPoint(i, i / fps, np.array([-8.0 - 10.0 * i / fps, 0.5, 0.5]),
                           np.array([0.3, 2.0 if i == 5 else 0.4]))
                for i in range(n) if i not in skip)
    bl = ()
    if bounces:
        cov = np.array([[4e-6, 1e-6], [1e-6, 1e-6]])
        xy = np.array([-11.89, 0.3])
        lc = call_bounce(xy, cov, normal_speed_mps=5.0)
        bl = (BounceCall(0.05, xy, np.sqrt(np.diag(cov)), lc, cov, 90.0, 60.0),)
    return Track(fps, pts, bl, tuple(gaps), n, ("a warning",))


def write_frames(folder, n, size=SMALL, skip=()):
    folder.mkdir(parents=True, exist_ok=True)
    for i in range(n):
        if i in skip:
            continue
        img = np.full((size[1], size[0], 3), (i * 5) % 256, np.uint8)
        cv2.imwrite(str(folder / f"{i:05d}.png"), img)
    return folder


def write_video(path, n, size=SMALL, fps=340.0):
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, size)
    assert vw.isOpened()
    for i in range(n):
        img = np.zeros((size[1], size[0], 3), np.uint8)
        cv2.putText(img, str(i), (10, 100), cv2.FONT_HERSHEY_SIMPLEX, 3, (255, 255, 255), 5)
        img[:, :, 2] = i * 4
        vw.write(img)
    vw.release()
    return path


# --- the track file --------------------------------------------------------------------
def test_track_round_trips_through_its_file(tmp_path):
    track = make_track(gaps=(Gap(10, 12, "the ball was seen by the left camera only"),))
    p = save_track(tmp_path / "t.json", track)
    back = load_track(p)
    assert back.fps == track.fps and back.frames == track.frames
    assert [q.frame for q in back.points] == [q.frame for q in track.points]
    assert np.allclose([q.xyz for q in back.points], [q.xyz for q in track.points])
    assert back.gaps == track.gaps and back.warnings == track.warnings
    b, b0 = back.bounces[0], track.bounces[0]
    assert (b.call.call, b.call.line) == (b0.call.call, b0.call.line)
    assert b.call.margin_m == pytest.approx(b0.call.margin_m)
    assert np.allclose(b.cov_xy, b0.cov_xy)      # cov_m2 keeps the correlation
    assert track_to_dict(load_track(save_track(tmp_path / "u.json", back))) == \
        track_to_dict(back)
    # a file without cov_m2 (another tool's) gets the variances of sigma_m
    doc = json.loads(p.read_text())
    del doc["bounces"][0]["cov_m2"]
    p.write_text(json.dumps(doc))
    assert np.allclose(load_track(p).bounces[0].cov_xy, np.diag(b0.sigma_m ** 2))


def test_track_file_without_optional_fields_loads(tmp_path):
    doc = track_to_dict(make_track())
    for key in ("gaps", "warnings", "frames"):
        del doc[key]
    for key in ("contact_radius_m", "speed_in_kmh", "speed_out_kmh"):
        del doc["bounces"][0][key]
    (tmp_path / "t.json").write_text(json.dumps(doc))
    t = load_track(tmp_path / "t.json")
    assert t.gaps == () and t.frames == 40 and np.isnan(t.bounces[0].speed_in_kmh)
    assert t.bounces[0].call.contact_radius_m == 0.0
    save_track(tmp_path / "again.json", t)   # unknown speeds are written as null


@pytest.mark.parametrize("edit, field", [
    (lambda d: d.update(format="courtside.rig/1"), "courtside.rig"),
    (lambda d: d["points"][3].pop("xyz"), "points[3].xyz"),
    (lambda d: d["bounces"][0].pop("margin_m"), "bounces[0].margin_m"),
    (lambda d: d["bounces"][0].update(call="MAYBE"), "bounces[0].call"),
    (lambda d: d.pop("fps"), "'fps'"),
])
def test_bad_track_file_names_the_field(tmp_path, edit, field):
    doc = track_to_dict(make_track())
    edit(doc)
    (tmp_path / "t.json").write_text(json.dumps(doc))
    with pytest.raises(FormatError, match=field.replace("[", r"\[").replace("]", r"\]")):
        load_track(tmp_path / "t.json")


def test_non_finite_and_missing_track_files_are_refused(tmp_path):
    text = json.dumps(track_to_dict(make_track()))
    text = text.replace('"margin_m": ', '"margin_m": NaN, "x":', 1)
    (tmp_path / "t.json").write_text(text)
    with pytest.raises(FormatError, match="non-finite"):
        load_track(tmp_path / "t.json")
    with pytest.raises(InputFileError, match="not found"):
        load_track(tmp_path / "missing.json")


# --- frames ----------------------------------------------------------------------------
def test_folder_reader_keeps_the_holes_of_dropped_frames(tmp_path):
    folder = write_frames(tmp_path / "left", 12, skip={4, 5})
    with FrameReader(folder, cache_frames=3) as r:
        assert r.size == SMALL and r.fps is None and len(r) == 10 and r.last_slot == 11
        assert list(r.slots) == [0, 1, 2, 3, 6, 7, 8, 9, 10, 11]
        assert r.read(4) is None and r.read(99) is None
        img = r.read(7)
        assert img.shape == (SMALL[1], SMALL[0], 3) and img.dtype == np.uint8
        assert int(img[0, 0, 0]) == 35
        img[:] = 0                                  # a copy: the cache is untouched
        assert int(r.read(7)[0, 0, 0]) == 35


def test_video_reader_reads_sequentially_and_by_jumps(tmp_path):
    path = write_video(tmp_path / "v.mp4", 60)
    with FrameReader(path, cache_frames=4) as r:
        assert len(r) == 60 and r.last_slot == 59 and r.fps == pytest.approx(340.0)
        seq = [r.read(s) for s in range(0, 20)]
        jump = r.read(45)
        back = r.read(3)
    assert all(f is not None for f in seq)
    # the red channel holds the frame number * 4 (mp4v is lossy: within a few levels)
    assert abs(int(np.median(jump[:, :, 2])) - 180) <= 6
    assert abs(int(np.median(back[:, :, 2])) - 12) <= 6
    assert abs(int(np.median(seq[19][:, :, 2])) - 76) <= 6


def test_video_reader_offset_shifts_the_slots(tmp_path):
    path = write_video(tmp_path / "v.mp4", 20)
    with FrameReader(path, offset=5) as r:
        assert len(r) == 15 and r.slots[0] == 0
        assert abs(int(np.median(r.read(0)[:, :, 2])) - 20) <= 6


def test_corrupt_and_missing_sources_are_refused(tmp_path):
    bad = tmp_path / "bad.mp4"
    bad.write_bytes(b"this is not a video" * 100)
    with pytest.raises(ImageError, match=r"bad\.mp4"):
        FrameReader(bad)
    with pytest.raises(InputFileError, match="does not exist"):
        FrameReader(tmp_path / "nope.mp4")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ImageError, match="no images"):
        FrameReader(tmp_path / "empty")


# --- the session -----------------------------------------------------------------------
@pytest.fixture
def session_files(tmp_path):
    left = write_frames(tmp_path / "left", 40)
    right = write_frames(tmp_path / "right", 40, skip={7})
    rig_path = save_rig(tmp_path / "rig.json", small_rig())
    track_path = save_track(tmp_path / "track.json", make_track())
    return rig_path, left, right, track_path


def test_open_review_accepts_matching_inputs(session_files):
    rig, left, right, track = session_files
    fractions = []
    s = open_review(rig, left, right, track, progress=lambda f, m: fractions.append(f))
    try:
        assert s.rig.frame == "court" and len(s.track.bounces) == 1
        assert s.left.size == SMALL and s.right.read(7) is None
        assert any("right camera dropped 1 frame" in w for w in s.warnings)
        assert fractions[-1] == 1.0
    finally:
        s.close()


def test_open_review_refuses_a_rig_outside_the_court_frame(session_files):
    _, left, right, track = session_files
    rig = small_rig()
    from dataclasses import replace
    with pytest.raises(CourtsideError, match="register-court"):
        open_review(replace(rig, frame="left"), left, right, track)


def test_open_review_refuses_frames_of_another_size(session_files):
    _, left, right, track = session_files
    with pytest.raises(CourtsideError, match="calibrated at 640x360"):
        open_review(courtside_rig((640, 360), 650.0), left, right, track)


def test_open_review_refuses_a_track_of_other_videos(session_files, tmp_path):
    rig, left, right, _ = session_files
    with pytest.raises(CourtsideError, match="does not match the videos"):
        open_review(rig, left, right, make_track(n=80))
    vl, vr = write_video(tmp_path / "l.mp4", 40, fps=240), write_video(tmp_path / "r.mp4", 40,
                                                                         fps=240)
    with pytest.raises(CourtsideError, match=r"340 fps.*240 fps"):
        open_review(rig, vl, vr, make_track())


def test_open_review_warns_about_a_track_without_bounces_and_unequal_videos(session_files,
                                                                            tmp_path):
    rig, left, _, _ = session_files
    short = write_frames(tmp_path / "short", 30)
    s = open_review(rig, left, short, make_track(n=25, bounces=False))
    s.close()
    assert NO_BOUNCE in s.warnings
    assert any("differ in length" in w for w in s.warnings)


def test_open_review_reports_missing_files(session_files, tmp_path):
    rig, left, right, track = session_files
    with pytest.raises(InputFileError, match="does not exist"):
        open_review(rig, tmp_path / "nowhere", right, track)
    with pytest.raises(InputFileError, match="not found"):
        open_review(tmp_path / "norig.json", left, right, track)


# --- overlays --------------------------------------------------------------------------
def test_court_lines_are_drawn_in_the_image_and_curved_by_distortion():
    rig = courtside_rig()
    cam = rig.cameras[0]
    lines = court_polylines_px(cam)
    assert len(lines) > 20 and all(pl.ndim == 2 and pl.shape[1] == 2 and len(pl) >= 2
                                   for pl in lines)
    w, h = cam.camera.image_size
    allp = np.concatenate(lines)
    assert np.all((allp[:, 0] > -51) & (allp[:, 0] < w + 50) & (allp[:, 1] > -51)
                  & (allp[:, 1] < h + 50))
    # the near baseline's outer edge, a straight line on the ground, bends in the image
    longest = max(lines, key=lambda pl: np.ptp(pl[:, 0]))
    a, b = longest[0], longest[-1]
    e = longest - a
    d = np.abs((b - a)[0] * e[:, 1] - (b - a)[1] * e[:, 0]) / np.linalg.norm(b - a)
    assert d.max() > 0.5


def test_track_px_projects_and_marks_points_behind_the_camera():
    cam = courtside_rig().cameras[0]
    xyz = np.array([[-11.0, 0.0, 0.5], cam.centre_world - 5 * cam.R_cam_world[2]])
    uv = track_px(xyz, cam)
    assert np.allclose(uv[0], cam.camera.project(xyz[:1], cam.R_cam_world, cam.t_cam_world))
    assert np.all(np.isnan(uv[1]))


@pytest.mark.parametrize("view", [0, 1])
def test_a_point_seen_in_both_views_lies_on_the_epipolar_curve(view):
    rig = courtside_rig()
    X = np.array([[-10.3, 1.7, 0.8]])
    uv = [c.camera.project(X, c.R_cam_world, c.t_cam_world)[0] for c in rig.cameras]
    curve = epipolar_curve(rig, view, uv[view])
    assert len(curve) > 100
    q = uv[1 - view]
    seg_a, seg_b = curve[:-1], curve[1:]
    t = np.clip(np.sum((q - seg_a) * (seg_b - seg_a), 1) / np.sum((seg_b - seg_a) ** 2, 1),
                0, 1)
    dist = np.linalg.norm(seg_a + t[:, None] * (seg_b - seg_a) - q, axis=1).min()
    assert dist < 0.05
    assert epipolar_distance_px(rig, view, uv[view], q) < 1e-6
    assert epipolar_distance_px(rig, view, uv[view], q + [0.0, 3.0]) > 1.0


def test_point_speeds_use_close_neighbours_only():
    gap = Gap(10, 19, "no ball seen by either camera")
    track = make_track(gaps=(gap,))
    v = point_speeds(track)
    assert np.allclose(v[np.isfinite(v)], 10.0)
    lone = Track(340.0, (TrackPoint(0, 0.0, np.zeros(3), np.zeros(2)),
                         TrackPoint(9, 9 / 340, np.ones(3), np.zeros(2))), (), (), 10)
    assert np.all(np.isnan(point_speeds(lone)))


# --- the bounce close-up ---------------------------------------------------------------
def test_closeup_ellipse_from_a_known_covariance():
    b = make_track().bounces[0]
    c = bounce_closeup(b)
    vals = np.linalg.eigvalsh(b.cov_xy)
    assert np.allclose(c.ellipse_axes_m, np.sqrt(5.991 * vals[::-1]))
    major = np.array([np.cos(c.ellipse_angle_rad), np.sin(c.ellipse_angle_rad)])
    assert major @ b.cov_xy @ major == pytest.approx(vals[1])
    assert c.margin_mm == pytest.approx(1000 * b.call.margin_m)
    assert c.footprint_radius_m == b.call.contact_radius_m


def test_closeup_too_close_rule_and_the_called_line():
    b = make_track().bounces[0]
    c = bounce_closeup(b)
    assert c.too_close == (abs(b.call.margin_m) < 2 * b.call.sigma_m)
    assert c.line == "near_baseline" and "near_baseline" in c.line_names
    poly = c.line_polygons[c.line_names.index("near_baseline")]
    assert poly.shape == (4, 2)
    assert np.all(np.abs(poly - c.xy) <= c.window_m + 1e-12)
    from dataclasses import replace
    sure = replace(b, call=replace(b.call, margin_m=0.05, sigma_m=0.002))
    close = replace(b, call=replace(b.call, margin_m=0.003, sigma_m=0.002))
    assert not bounce_closeup(sure).too_close and bounce_closeup(close).too_close


def test_closeup_of_a_skidding_ball_draws_every_patch_and_measures_the_nearest():
    """A ball touching down 45 mm beyond the baseline and skidding 60 mm back towards the
    court: the close-up shows the whole footprint, and its deciding patch is the one nearest
    the line, whose edge the margin is measured to."""
    from courtside.core.tracking.line_call import call_skidding_bounce

    touch, lift = np.array([-11.93, 0.3]), np.array([-11.87, 0.3])
    cov4 = np.diag([1e-6] * 4)
    lc = call_skidding_bounce(touch, lift, cov4, normal_speed_mps=8.0)
    b = BounceCall(0.1, touch, np.array([1e-3, 1e-3]), lc, cov4[:2, :2], 60.0, 40.0, lift,
                   0.0045)
    c = bounce_closeup(b)
    assert c.trail_centres_m is not None and len(c.trail_centres_m) == len(c.trail_radii_m)
    assert np.allclose(c.trail_centres_m[0], touch) and np.allclose(c.trail_centres_m[-1], lift)
    assert c.trail_radii_m.max() == pytest.approx(lc.contact_radius_m, rel=1e-6)
    # the deciding patch: its margin to the edge is the call's
    assert (c.xy - c.edge_point_m) @ c.edge_normal + c.footprint_radius_m == \
        pytest.approx(lc.margin_m, abs=1e-6)
    assert c.xy[0] > touch[0]        # nearer the court than the first touch
    still = bounce_closeup(BounceCall(0.1, touch, np.array([1e-3, 1e-3]), lc,
                                      cov4[:2, :2], 60.0, 40.0))
    assert still.trail_centres_m is None and np.allclose(still.xy, touch)


def bounce_at(xy, *, serve_box=None, radius=0.02):
    cov = np.diag([4e-6, 1e-6])
    lc = call_bounce(np.asarray(xy, float), cov, normal_speed_mps=5.0, serve_box=serve_box,
                     contact_radius_m=radius)
    return BounceCall(0.05, np.asarray(xy, float), np.sqrt(np.diag(cov)), lc, cov, 90.0, 60.0)


def outside_edge(line_name, normal):
    """The painted line's side away from the court (the side ``-normal`` points to)."""
    line = next(c for c in court_lines() if c.name == line_name)
    axis = int(np.flatnonzero(normal)[0])
    lo, hi = ((line.x0, line.x1), (line.y0, line.y1))[axis]
    return axis, (lo if normal[axis] > 0 else hi), ((line.y0, line.y1), (line.x0, line.x1))[axis]


@pytest.mark.parametrize("xy, serve_box, line, call", [
    ((-11.89, 0.3), None, "near_baseline", "IN"),             # on the baseline
    ((-11.93, -2.0), None, "near_baseline", "OUT"),           # just behind it
    ((11.70, 1.0), None, "far_baseline", "IN"),               # inside, near the far one
    ((3.0, 4.16), None, "left_singles_sideline", "OUT"),      # wide, to the left
    ((-4.0, -4.10), None, "right_singles_sideline", "IN"),    # on the right sideline
    ((-6.41, 1.5), "near_left", "near_service_line", "IN"),   # a serve on the service line
    ((-3.0, -0.03), "near_left", "centre_service_line", "IN"),   # touching the centre line
    ((-3.0, -0.07), "near_left", "centre_service_line", "OUT"),  # beyond it, to the right
    ((-3.0, 0.03), "near_right", "centre_service_line", "IN"),
    ((4.0, 0.03), "far_right", "centre_service_line", "IN"),
])
def test_closeup_edge_is_the_lines_outside_edge_and_the_margin_runs_along_its_normal(
        xy, serve_box, line, call):
    b = bounce_at(xy, serve_box=serve_box)
    c = bounce_closeup(b)
    assert (c.line, c.call) == (line, call)
    n, e = c.edge_normal, c.edge_point_m
    assert np.linalg.norm(n) == pytest.approx(1.0) and np.count_nonzero(n) == 1
    axis, outside, (along_lo, along_hi) = outside_edge(line, n)
    assert e[axis] == pytest.approx(outside, abs=1e-12)           # on the outside edge ...
    assert along_lo <= e[1 - axis] <= along_hi                    # ... of the painted line
    assert e[1 - axis] == pytest.approx(c.xy[1 - axis])           # the foot of the centre
    # the normal points into the court: from the edge, across the painted line
    line_rect = next(x for x in court_lines() if x.name == line)
    centre = np.array([(line_rect.x0 + line_rect.x1) / 2, (line_rect.y0 + line_rect.y1) / 2])
    assert (centre - e) @ n > 0
    # the margin is the signed distance from the footprint to the edge along the normal
    along = 1000.0 * ((c.xy - e) @ n + c.footprint_radius_m)
    assert c.margin_mm == pytest.approx(along, abs=1e-9)


def test_closeup_edge_of_a_serve_into_the_net_side_and_of_an_unknown_line():
    b = bounce_at((-0.4, 2.0), serve_box="far_left")      # landed on the server's side
    c = bounce_closeup(b)
    assert c.line == "net" and c.call == "OUT"
    assert c.edge_point_m.tolist() == [0.0, 2.0] and c.edge_normal.tolist() == [1.0, 0.0]
    assert c.margin_mm == pytest.approx(1000.0 * ((c.xy - c.edge_point_m) @ c.edge_normal
                                                  + c.footprint_radius_m))
    from dataclasses import replace
    odd = replace(b, call=replace(b.call, line="tramline"))  # a track written elsewhere
    c = bounce_closeup(odd)
    assert c.edge_point_m is None and c.edge_normal is None


# --- health ----------------------------------------------------------------------------
def test_health_strip_shows_every_stretch_that_is_not_clean():
    gaps = (Gap(10, 12, "the ball was seen by the left camera only"),
            Gap(20, 21, "the right camera dropped this frame; no ball seen by either camera"),
            Gap(30, 31, "no ball seen by either camera"))
    track = make_track(gaps=gaps)
    s = frame_status(track, 45)
    assert s.dtype == np.uint8 and s.shape == (45,)
    assert s[0] == TRACKED and s[5] == HIGH_REPROJ
    assert list(s[10:13]) == [ONE_CAMERA] * 3 and list(s[20:22]) == [DROPPED] * 2
    assert s[30] == NO_BALL and list(s[40:]) == [NO_BALL] * 5
    st = health_stretches(track, 45)
    texts = [x.text for x in st]
    assert "frames 10-12: the ball was seen by the left camera only" in texts
    assert any(x.text.startswith("frame 5: reprojection error above 1.5 px") for x in st)
    assert (st[-1].first_frame, st[-1].last_frame, st[-1].status) == (40, 44, NO_BALL)
    assert all(x.status != TRACKED for x in st)


# --- scene export and replay -------------------------------------------------------------
@pytest.mark.parametrize("suffix", [".ply", ".gltf", ".glb"])
def test_scene_exports_read_back_with_open3d(tmp_path, suffix):
    import open3d as o3d

    p = export_scene(tmp_path / f"scene{suffix}", make_track(), rig=courtside_rig())
    mesh = o3d.io.read_triangle_mesh(str(p))
    assert len(mesh.vertices) > 0 and mesh.has_vertex_colors()
    assert sorted(x.name for x in tmp_path.iterdir()) == [f"scene{suffix}"]


def test_scene_export_refuses_an_unknown_suffix(tmp_path):
    with pytest.raises(CourtsideError, match=r"\.ply, \.gltf or \.glb"):
        export_scene(tmp_path / "scene.obj", make_track())


def test_replay_clip_has_one_frame_per_slot(tmp_path):
    left = FrameReader(write_frames(tmp_path / "l", 12))
    right = FrameReader(write_frames(tmp_path / "r", 12, skip={4}))
    uv = {s: (np.array([100.0, 50.0]), None) for s in range(2, 10)}
    p = write_replay_clip(tmp_path / "clip.mp4", left, right, 2, 9, ball_uv=uv,
                          title="bounce 1")
    cap = cv2.VideoCapture(str(p))
    n = 0
    while True:
        ok, img = cap.read()
        if not ok:
            break
        n += 1
        assert img.shape == (SMALL[1], 2 * SMALL[0], 3)
    cap.release()
    assert n == 8
    assert [x.name for x in tmp_path.iterdir() if x.is_file()] == ["clip.mp4"]
    with pytest.raises(CourtsideError, match=r"\.mp4"):
        write_replay_clip(tmp_path / "clip.avi", left, right, 2, 9)
