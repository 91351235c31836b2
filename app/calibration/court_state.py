"""The Court page's state as a session stores it, and back.

A session keeps, per camera: its name, its calibration, the wizard capture it came from,
its court image (by path, relative to the session's folder, and the frame of a video), its
clicks, the court found and its registration (line fit included, so the edge residuals
redraw without refitting); and the registered rig with the path it was saved to. A session
without a ``"court"`` entry (every session written before the Court page) opens as before,
with no camera registered.

The registration results are core's frozen dataclasses; the ones the session codec
(:mod:`courtside.core.io.codec`) does not know are stored here under a tag of their own and
rebuilt only as one of :data:`STORED_TYPES`, through their constructor.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

from courtside.core.court.court_finder import CourtDetection
from courtside.core.court.installation import RegisteredCamera
from courtside.core.court.line_fit import FittedEdges, LineFit, LineReport
from courtside.core.errors import CourtsideError, FormatError
from courtside.core.io.codec import from_jsonable, to_jsonable
from courtside.core.session_file import relative_media, resolve_media

from .court_model import METHOD, CourtCamera
from .court_tasks import read_court_image

#: tag -> the core result types the Court page stores besides the codec's own.
STORED_TYPES: dict[str, type] = {"registered-camera/1": RegisteredCamera,
                                 "line-fit/1": LineFit, "line-report/1": LineReport,
                                 "fitted-edges/1": FittedEdges,
                                 "court-detection/1": CourtDetection}
_TAG_OF = {cls: tag for tag, cls in STORED_TYPES.items()}
_RESULT = "__court_result__"
_MAP = "__court_map__"

#: Where a stored media path is now (None: not found; the user was asked).
Find = Callable[[str], Path | None]


def encode(obj):
    """``obj`` as JSON values: :data:`STORED_TYPES` here, everything else by the codec."""
    tag = _TAG_OF.get(type(obj))
    if tag is not None:
        return {_RESULT: tag, "fields": {f.name: encode(getattr(obj, f.name))
                                         for f in dataclasses.fields(obj)}}
    if isinstance(obj, dict) and any(type(v) in _TAG_OF for v in obj.values()):
        return {_MAP: [[str(k), encode(v)] for k, v in obj.items()]}
    return to_jsonable(obj)


def decode(doc, *, where: str):
    """What :func:`encode` wrote.

    Raises
    ------
    FormatError
        An unknown tag, fields the type does not take or values its constructor refuses,
        and whatever the codec refuses.
    """
    if isinstance(doc, dict) and _RESULT in doc:
        cls = STORED_TYPES.get(doc[_RESULT]) if isinstance(doc[_RESULT], str) else None
        fields = doc.get("fields")
        if cls is None or not isinstance(fields, dict):
            raise FormatError(f"{where}: {str(doc[_RESULT])[:60]!r} is not a stored court "
                              "result")
        kwargs = {k: decode(v, where=f"{where}.{k}") for k, v in fields.items()}
        try:
            return cls(**kwargs)
        except Exception as exc:     # the constructor's own checks, or a wrong field
            raise FormatError(f"{where}: a stored {cls.__name__} is invalid ({exc})") from None
    if isinstance(doc, dict) and _MAP in doc:
        items = doc[_MAP]
        if not isinstance(items, list) or not all(
                isinstance(i, list) and len(i) == 2 and isinstance(i[0], str) for i in items):
            raise FormatError(f"{where}: a stored mapping must be a list of [name, value]")
        return {k: decode(v, where=f"{where}.{k}") for k, v in items}
    return from_jsonable(doc, where=where)


def court_state(page, folder: Path) -> dict | None:
    """The page's state for a session (None when there is nothing to keep)."""
    m = page.court
    if not m.cameras and m.rig is None:
        return None
    captures = page.ws.model.cameras
    cams = []
    for c in m.cameras:
        cams.append({
            "name": c.name, "origin": c.origin, "calibration": to_jsonable(c.calibration),
            "capture": c.capture.name if any(c.capture is k for k in captures) else None,
            "image": None if c.image_path is None else relative_media(c.image_path, folder),
            "frame": c.frame,
            "clicks": {k: [float(u), float(v)] for k, (u, v) in c.clicks.items()},
            "found": encode(c.found), "registration": encode(c.registration)})
    return {"cameras": cams, "current": page.camera.currentIndex(),
            "point_sigma_px": float(page.noise.value()),
            "refine_distortion": bool(page.distortion.isChecked()),
            "refine_principal_point": bool(page.principal.isChecked()),
            "rig": to_jsonable(m.rig),
            "rig_path": None if m.rig_path is None else relative_media(m.rig_path, folder),
            "previous_rig": to_jsonable(m.previous_rig if m.previous_rig is not m.rig
                                        else None),
            "warnings": list(m.warnings)}


def _clicks(stored, where: str) -> dict[str, tuple[float, float]]:
    if not isinstance(stored, dict):
        raise FormatError(f"{where}: clicks must be an object of keypoint: [u, v]")
    out = {}
    for k, uv in stored.items():
        if not (isinstance(uv, list) and len(uv) == 2
                and all(isinstance(v, int | float) and not isinstance(v, bool) for v in uv)):
            raise FormatError(f"{where}: the click of {k!r} must be [u, v], two numbers")
        out[str(k)] = (float(uv[0]), float(uv[1]))
    return out


def restore_court(page, state: dict, folder: Path, find: Find) -> list[str]:
    """Put a stored Court page back (after the calibration it belongs to); returns notes
    for the user. The court images are read again from their files (``find`` says where a
    stored path is now, asking the user when it moved)."""
    if not isinstance(state, dict) or not isinstance(state.get("cameras", []), list):
        raise FormatError("calibration.court: 'cameras' must be a list")
    notes: list[str] = []
    wizard = page.ws.model
    outcome = wizard.outcome
    cameras: list[CourtCamera] = []
    for k, st in enumerate(state.get("cameras", [])):
        where = f"calibration.court.cameras[{k}]"
        if not isinstance(st, dict) or not isinstance(st.get("name"), str):
            raise FormatError(f"{where}: a camera needs a name")
        capture = next((c for c in wizard.cameras if c.name == st.get("capture")), None)
        calibration = from_jsonable(st.get("calibration"), where=f"{where}.calibration")
        if capture is not None and outcome is not None and METHOD in outcome.results.get(
                capture.name, {}):
            calibration = outcome.results[capture.name][METHOD]   # the wizard's own object
        else:
            capture = None
        cam = CourtCamera(st["name"], calibration, capture, str(st.get("origin", "")))
        cam.clicks = _clicks(st.get("clicks", {}), f"{where}.clicks")
        try:
            cam.found = decode(st.get("found"), where=f"{where}.found")
            cam.registration = decode(st.get("registration"), where=f"{where}.registration")
        except FormatError as exc:        # e.g. a result of another courtside version
            cam.found = cam.registration = None
            notes.append(f"{cam.name}: its stored registration could not be read ({exc}); "
                         "its clicks are kept: refine on the lines again")
        frame = st.get("frame")
        cam.frame = frame if isinstance(frame, int) and not isinstance(frame, bool) else None
        if st.get("image"):
            path = find(st["image"])
            if path is None:
                notes.append(f"{cam.name}: its court image {st['image']} could not be found; "
                             "open it again")
            else:
                try:
                    cam.image = read_court_image(path, cam.frame)
                    cam.image_path = path
                except CourtsideError as exc:
                    notes.append(f"{cam.name}: {exc}")
        cameras.append(cam)
    m = page.court
    rig = from_jsonable(state.get("rig"), where="calibration.court.rig")
    previous = from_jsonable(state.get("previous_rig"), where="calibration.court.previous_rig")
    rig_path = None
    if rig is not None and state.get("rig_path"):
        rig_path = resolve_media(state["rig_path"], folder)
        if not rig_path.is_file():
            notes.append(f"the registered rig {rig_path} is no longer there; save it again to "
                         "open it in the Review workspace")
            rig_path = None
    m.restore(cameras, rig, rig_path, previous or rig,
              tuple(str(w) for w in state.get("warnings", []) if isinstance(w, str)))
    sigma = state.get("point_sigma_px")
    if isinstance(sigma, int | float) and not isinstance(sigma, bool):
        page.noise.setValue(float(sigma))
    page.distortion.setChecked(bool(state.get("refine_distortion", False)))
    page.principal.setChecked(bool(state.get("refine_principal_point", False)))
    current = state.get("current", 0)
    if isinstance(current, int) and 0 <= current < len(cameras):
        page.camera.setCurrentIndex(current)
    return notes


__all__ = ["STORED_TYPES", "court_state", "decode", "encode", "restore_court"]
