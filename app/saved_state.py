"""Each workspace's state as a session stores it (:mod:`courtside.core.session_file`), and back.

Media are stored by path relative to the session's folder; computed results (calibrations,
the stereo rig, tracks, beacon sweeps) are stored whole (:mod:`courtside.core.io.codec`), so
reopening needs no recomputation. ``locate(path)`` is asked where a missing medium went;
it returns the new path or None (that medium is then left out, everything else kept).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from courtside.core.errors import FormatError
from courtside.core.io.codec import from_jsonable, to_jsonable
from courtside.core.session_file import relative_media, resolve_media

from .calibration.steps import STEPS

Locate = Callable[[Path], Path | None]


def _found(stored: str, folder: Path, locate: Locate, moved: dict[Path, Path | None]
           ) -> Path | None:
    p = resolve_media(stored, folder)
    if p.exists():
        return p
    for old, new in moved.items():   # a folder already located explains its files too
        if new is not None and old in p.parents:
            q = new / p.relative_to(old)
            if q.exists():
                return q
    if p not in moved:
        moved[p] = locate(p)
    return moved[p]


# --- calibration --------------------------------------------------------------------------
def calibration_state(ws, folder: Path) -> dict:
    s = ws.model
    cams = []
    for cam in s.cameras:
        keep = [i for i, p in enumerate(cam.paths) if p is not None]
        cams.append({"name": cam.name,
                     "names": [cam.names[i] for i in keep],
                     "paths": [relative_media(cam.paths[i], folder) for i in keep],
                     "accepted": [bool(cam.accepted[i]) for i in keep],
                     "detections": to_jsonable([cam.detections[i] for i in keep]),
                     "live_views_not_saved": len(cam) - len(keep)})
    row = ws.steps.currentRow()
    out = {"board": to_jsonable(s.board), "cameras": cams, "step": row,
           "step_name": STEPS[row].split(maxsplit=1)[-1] if 0 <= row < len(STEPS) else ""}
    court = ws.court_page.state(folder)
    if court is not None:
        out["court"] = court
    o = s.outcome
    if o is not None and not s.stale:
        out["outcome"] = {"results": to_jsonable(o.results), "split": to_jsonable(o.split),
                          "stereo": to_jsonable(o.stereo), "stereo_error": o.stereo_error}
    return out


def restore_calibration(ws, state: dict, folder: Path, locate: Locate) -> list[str]:
    """Put a stored calibration state back; returns notes for the user."""
    from courtside.app.calibration.view_model import CalibrationOutcome

    s = ws.model
    notes: list[str] = []
    board = from_jsonable(state.get("board"), where="calibration.board")
    cams = state.get("cameras", [])
    if not isinstance(cams, list) or not cams:
        raise FormatError("calibration: 'cameras' must be a non-empty list")
    ws.capture_page.pair.setChecked(len(cams) == 2)
    s.set_camera_count(len(cams))
    ws.court_page.clear()
    s.set_board(board)
    ws.board_page.cols.setValue(board.cols)
    ws.board_page.rows.setValue(board.rows)
    ws.board_page.square.setValue(board.square_m * 1000)
    moved: dict[Path, Path | None] = {}
    dropped = 0
    for cam, st in zip(s.cameras, cams, strict=False):
        dets = from_jsonable(st.get("detections", []), where="calibration.detections")
        for name, path, ok, det in zip(st.get("names", []), st.get("paths", []),
                                       st.get("accepted", []), dets, strict=False):
            p = _found(path, folder, locate, moved)
            if p is None:
                dropped += 1
                continue
            i = cam.add(str(name), None, p)
            cam.accepted[i] = bool(ok)
            cam.detections[i] = det
        if st.get("live_views_not_saved"):
            notes.append(f"{cam.name}: {st['live_views_not_saved']} live-captured views were "
                         "not in the session (only views from files are)")
    if dropped:
        notes.append(f"{dropped} calibration images could not be found and were left out")
    s.viewsChanged.emit()
    out = state.get("outcome")
    if out is not None and not dropped:
        s.set_outcome(CalibrationOutcome(
            from_jsonable(out["results"], where="calibration.results"),
            from_jsonable(out["split"], where="calibration.split"),
            from_jsonable(out["stereo"], where="calibration.stereo"),
            out.get("stereo_error")))
    elif out is not None:
        notes.append("the stored calibration was dropped because images are missing; "
                     "calibrate again")
    notes += ws.court_page.restore(state.get("court"), folder,
                                   lambda stored: _found(stored, folder, locate, moved))
    ws.go(_saved_step(state))
    return notes


def _saved_step(state: dict) -> int:
    """The wizard step a session was saved on: by its name, or by its number in a session
    written before the Court step was inserted (Export was step 6 then, 0-based)."""
    names = [label.split(maxsplit=1)[-1] for label in STEPS]
    name = state.get("step_name")
    if isinstance(name, str) and name in names:
        return names.index(name)
    step = state.get("step", 0)
    if not isinstance(step, int) or not 0 <= step < len(STEPS) - 1:
        return 0
    return step + 1 if step >= names.index("Court") else step


# --- review -------------------------------------------------------------------------------
def review_state(ws, folder: Path) -> dict | None:
    s = ws.model
    inp = s.inputs
    if inp is None or ws.source is None:
        return None
    rig_path, left, right, offset = ws.source
    return {"rig": to_jsonable(inp.rig), "rig_path": relative_media(rig_path, folder)
            if rig_path else None, "left": relative_media(left, folder),
            "right": relative_media(right, folder), "offset": int(offset),
            "track": to_jsonable(inp.track), "frame": int(s.frame),
            "bounce": int(s.bounce_index)}


def restore_review(ws, state: dict, folder: Path, locate: Locate) -> list[str]:
    moved: dict[Path, Path | None] = {}
    left = _found(state["left"], folder, locate, moved)
    right = _found(state["right"], folder, locate, moved)
    if left is None or right is None:
        return ["the review's videos could not be found; the review was not reopened"]
    rig = from_jsonable(state["rig"], where="review.rig")
    track = from_jsonable(state.get("track"), where="review.track")
    frame, bounce = state.get("frame", 0), state.get("bounce", -1)

    def reopened() -> None:
        if isinstance(bounce, int) and bounce >= 0:
            ws.model.select_bounce(bounce)
        if isinstance(frame, int):
            ws.model.set_frame(frame)

    ws.open(rig, str(left), str(right), track, int(state.get("offset", 0)),
            then=reopened)
    return []


# --- beacons ------------------------------------------------------------------------------
def beacons_state(ws, folder: Path) -> dict:
    s = ws.model
    out: dict = {"panel": ws.panel.state()}
    r = s.request
    if r is not None and s.outcomes:
        out["sweep"] = {"base": to_jsonable(r.base), "algorithms": list(r.algorithms),
                        "vary": r.vary, "values": to_jsonable(r.values),
                        "trials": r.trials, "executor": r.executor, "dask": r.dask,
                        "outcomes": to_jsonable(s.outcomes), "partial": s.partial}
    return out


def restore_beacons(ws, state: dict, folder: Path, locate: Locate) -> list[str]:
    from courtside.app.beacons.view_model import SweepRequest

    ws.panel.set_state(state.get("panel", {}))
    sw = state.get("sweep")
    if sw:
        req = SweepRequest(from_jsonable(sw["base"], where="beacons.sweep.base"),
                           tuple(sw["algorithms"]), sw["vary"],
                           from_jsonable(sw["values"], where="beacons.sweep.values"),
                           int(sw["trials"]), sw["executor"], sw.get("dask"))
        outcomes = from_jsonable(sw["outcomes"], where="beacons.sweep.outcomes")
        ws.model.restore_sweep(req, outcomes, sw.get("partial") or None)
    ws.run_one()
    return []
