"""Every file loader, fed damaged and hostile files: it returns a valid object or raises a
:class:`courtside.core.errors.CourtsideError` naming the file, never another exception, never a
hang.

Each loader gets three families of input: random bytes; a valid document written by
courtside's own saver or exporter, then mutated (wrong types, NaN and infinity, huge
numbers, missing keys, nested garbage, wrong shapes, empty lists, recursive YAML aliases,
Python tags) and encoded (UTF-8, a byte-order mark, UTF-16, Latin-1, truncated); and, for
the text formats, the same document damaged at the text level (a number replaced by
``1e999`` or a 5000-digit integer, a line dropped or repeated, deep nesting).

The budget is ``COURTSIDE_FUZZ_EXAMPLES`` examples a test (60 by default, for CI);
``make fuzz`` runs a longer campaign.
"""

from __future__ import annotations

import contextlib
import copy
import faulthandler
import json
import math
import os
import re
import signal
import tempfile
from collections.abc import Callable, Iterator
from datetime import timedelta
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from courtside.core.beacons.result import BeaconRun, read_run_summary
from courtside.core.calibration.result import CalibrationResult
from courtside.core.court.model import KEYPOINTS
from courtside.core.court.registration import load_points
from courtside.core.errors import CourtsideError
from courtside.core.geometry.camera import CameraModel
from courtside.core.geometry.rig import Rig
from courtside.core.io import (
    camera_to_dict,
    export_camera,
    export_rig,
    import_colmap_cameras,
    import_kalibr_yaml,
    import_opencv_yaml,
    import_ros_yaml,
    load_camera,
    load_rig,
    rig_to_dict,
)
from courtside.core.io.track_file import load_track, track_to_dict
from courtside.core.tracking.pipeline import Gap, Track
from tests.test_io_files import LEFT, make_result, make_rig
from tests.test_review_core import make_track

EXAMPLES = int(os.environ.get("COURTSIDE_FUZZ_EXAMPLES", "60"))
HANG_S = 10.0   # one example taking longer than this is a hang, and fails the test

FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=timedelta(seconds=10),
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                           HealthCheck.filter_too_much, HealthCheck.large_base_example],
)


class LoaderHang(AssertionError):
    """A loader ran past the per-example watchdog."""


@contextlib.contextmanager
def watchdog(seconds: float) -> Iterator[None]:
    """Fail an example that runs longer than ``seconds``.

    SIGALRM interrupts Python code; a hang inside C code (an OpenCV parser) cannot be
    interrupted, so faulthandler dumps the stacks and ends the run at three times the
    limit rather than let CI wait forever.
    """
    def on_alarm(signum, frame):
        raise LoaderHang(f"the loader ran for more than {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    faulthandler.dump_traceback_later(3 * seconds, exit=True)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        faulthandler.cancel_dump_traceback_later()
        signal.signal(signal.SIGALRM, previous)


# --- what each loader returns when it accepts a file ------------------------------------

def _finite(*arrays) -> bool:
    return all(np.all(np.isfinite(np.asarray(a, dtype=float))) for a in arrays)


def _valid_camera_model(cam) -> bool:
    return (isinstance(cam, CameraModel) and _finite(cam.K, cam.dist)
            and cam.fx > 0 and cam.fy > 0 and min(cam.image_size) > 0)


def _valid_rig(rig) -> bool:
    return (isinstance(rig, Rig) and len(rig.cameras) >= 2
            and len({c.name for c in rig.cameras}) == len(rig.cameras)
            and all(_valid_camera_model(c.camera) and _finite(c.R_cam_world, c.t_cam_world)
                    for c in rig.cameras))


def _valid_result(r) -> bool:
    return isinstance(r, CalibrationResult) and _valid_camera_model(r.camera)


def _valid_track(t) -> bool:
    return (isinstance(t, Track) and t.fps > 0 and math.isfinite(t.fps)
            and all(_finite(p.xyz, p.reproj_px) for p in t.points)
            and all(b.call.call in ("IN", "OUT") for b in t.bounces)
            and all(isinstance(g, Gap) for g in t.gaps))


def _valid_points(d) -> bool:
    return isinstance(d, dict) and bool(d) and all(
        isinstance(pts, dict) and all(
            isinstance(uv, tuple) and len(uv) == 2 and _finite(uv) for uv in pts.values())
        for pts in d.values())


def _valid_colmap(d) -> bool:
    return isinstance(d, dict) and bool(d) and all(
        isinstance(k, int) and _valid_camera_model(v) for k, v in d.items())


def _valid_camera_or_rig(x) -> bool:
    return _valid_camera_model(x) or _valid_rig(x)


def _valid_summary(s) -> bool:
    return (isinstance(s, dict) and isinstance(s["algorithm"], str)
            and isinstance(s["params"], dict) and isinstance(s["nodes"], list)
            and all(s[k] is None or (math.isfinite(s[k]) and s[k] >= 0)
                    for k in ("mean_error_r", "max_error_r")))


# --- valid documents, as courtside writes them ------------------------------------------

def _beacon_run() -> BeaconRun:
    rng = np.random.default_rng(3)
    pos = rng.uniform(0, 100, (8, 2))
    est = pos + rng.normal(0, 2, pos.shape)
    est[5] = np.nan
    is_beacon = np.array([True, True, True, False, False, False, False, False])
    params = {"dim": 2, "region": "square", "side": 100.0, "nodes": 8, "beacons": 3,
              "radius": 25.0, "seed": 1}
    return BeaconRun("dv-hop", params, pos, is_beacon, est, np.zeros(8, bool),
                     np.zeros((0, 2)))


def _exported(export: Callable[[Path], list[Path]], name: str) -> str:
    with tempfile.TemporaryDirectory() as d:
        return export(Path(d) / name)[0].read_text(encoding="utf-8")


def _points_doc() -> dict:
    names = list(KEYPOINTS)[:6]
    return {"format": "courtside.points/1",
            "left": {n: [100.0 + 10 * i, 200.5 - 3 * i] for i, n in enumerate(names)},
            "right": {n: [110.0 + 10 * i, 190.5 + 2 * i] for i, n in enumerate(names)}}


def _session_doc() -> dict:
    from courtside.core.io.codec import to_jsonable
    from courtside.core.session_file import SessionFile, session_to_dict

    return session_to_dict(SessionFile({
        "review": {"rig": to_jsonable(make_rig(frame="court", stereo=False)),
                   "track": to_jsonable(make_track(n=6)), "left": "media/left",
                   "right": "media/right", "offset": 0, "frame": 3, "bounce": -1},
        "beacons": {"panel": {"dim": 2, "nodes": 120, "algorithms": ["dv-hop"]}}}))


def _load_session_whole(path):
    """A session and every result it stores, decoded as the application decodes them."""
    from courtside.core.io.codec import from_jsonable
    from courtside.core.session_file import load_session

    s = load_session(path)
    for name, state in s.workspaces.items():
        from_jsonable(state, where=f"{path}: {name}")
    return s


def _valid_session(s) -> bool:
    from courtside.core.session_file import SessionFile

    return isinstance(s, SessionFile) and all(isinstance(v, dict) for v in s.workspaces.values())


JSON_DOCS: dict[str, list[dict]] = {
    "session": [_session_doc()],
    "camera": [camera_to_dict(make_result())],
    "rig": [rig_to_dict(make_rig()), rig_to_dict(make_rig(frame="court", stereo=False))],
    "track": [track_to_dict(make_track(n=12, gaps=(Gap(4, 5, "occluded"),)))],
    "points": [_points_doc()],
    "beacons": [_beacon_run().to_document()],
}
YAML_TEXTS: dict[str, list[str]] = {
    "ros": [_exported(lambda p: export_camera(make_result(), "ros", p), "cam.yaml"),
            _exported(lambda p: export_rig(make_rig(), "ros", p), "rig.yaml")],
    "kalibr": [_exported(lambda p: export_rig(make_rig(), "kalibr", p), "camchain.yaml"),
               _exported(lambda p: export_camera(LEFT, "kalibr", p), "camchain.yaml")],
}
TEXTS: dict[str, list[str]] = {
    "opencv": [_exported(lambda p: export_camera(make_result(), "opencv", p), "camera.yaml"),
               _exported(lambda p: export_rig(make_rig(), "opencv", p), "stereo.yaml")],
    "colmap": [_exported(lambda p: export_rig(make_rig(), "colmap", p), "cameras.txt")],
    **YAML_TEXTS,
    **{k: [json.dumps(d, indent=1) for d in docs] for k, docs in JSON_DOCS.items()},
}

# loader, file name, what an accepted file must give
LOADERS: dict[str, tuple[Callable, str, Callable[[object], bool]]] = {
    "camera": (load_camera, "camera.json", _valid_result),
    "rig": (load_rig, "rig.json", _valid_rig),
    "track": (load_track, "track.json", _valid_track),
    "session": (_load_session_whole, "session.json", _valid_session),
    "points": (load_points, "points.json", _valid_points),
    "beacons": (read_run_summary, "run.json", _valid_summary),
    "opencv": (import_opencv_yaml, "camera.yaml", _valid_camera_or_rig),
    "ros": (import_ros_yaml, "camera.yaml", _valid_camera_model),
    "kalibr": (import_kalibr_yaml, "camchain.yaml", _valid_camera_or_rig),
    "colmap": (import_colmap_cameras, "cameras.txt", _valid_colmap),
}

TRIED: dict[str, int] = {}


def check_loader(kind: str, payload: bytes) -> None:
    """Write ``payload`` where loader ``kind`` reads it and check what the loader does."""
    loader, name, valid = LOADERS[kind]
    TRIED[kind] = TRIED.get(kind, 0) + 1
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / name
        path.write_bytes(payload)
        with watchdog(HANG_S):
            try:
                out = loader(path)
            except CourtsideError as exc:
                message = str(exc)
                assert name in message, f"the message does not name the file: {message}"
                return
        assert valid(out), f"{kind} accepted the file but returned {out!r}"
    assert not Path("PWNED").exists(), "a YAML tag ran code"


# --- mutations ----------------------------------------------------------------------------

HUGE_INT = 10 ** 400
SPECIAL_VALUES = [math.nan, math.inf, -math.inf, HUGE_INT, -HUGE_INT, 1e308, -1e308, 5e-324,
                  2 ** 63, -(2 ** 64) - 1, 0, -1, 1, 0.5, -0.0, "", "nan", "1e5", "x" * 300,
                  "\u0000", "\ud7ff\u202e", None, True, False, [], {}, [[]], [[[[[]]]]],
                  [1, 2], [[1, 2], [3]], [None] * 3, {"": None}, [math.nan] * 3]
SCALARS = st.one_of(
    st.sampled_from(SPECIAL_VALUES), st.none(), st.booleans(),
    st.integers(min_value=-(10 ** 30), max_value=10 ** 30),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12))
GARBAGE = st.recursive(
    SCALARS, lambda inner: st.lists(inner, max_size=4)
    | st.dictionaries(st.text(max_size=8), inner, max_size=4), max_leaves=10)

OPS = ("replace", "delete", "wrap", "empty", "duplicate", "truncate", "rename", "nest")


def _paths(node, prefix=()) -> Iterator[tuple]:
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*prefix, i))


def _get(doc, path):
    for k in path:
        doc = doc[k]
    return doc


@st.composite
def mutated_tree(draw, docs: list) -> object:
    """A valid document with one to four of its nodes damaged."""
    doc = copy.deepcopy(draw(st.sampled_from(docs)))
    for _ in range(draw(st.integers(1, 4))):
        paths = [p for p in _paths(doc) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, key = _get(doc, path[:-1]), path[-1]
        op = draw(st.sampled_from(OPS))
        node = parent[key]
        if op == "replace":
            parent[key] = copy.deepcopy(draw(GARBAGE))  # SPECIAL_VALUES holds lists
        elif op == "delete":
            del parent[key]
        elif op == "wrap":
            parent[key] = [node]
        elif op == "empty":
            parent[key] = type(node)() if isinstance(node, list | dict | str) else None
        elif op == "duplicate" and isinstance(node, list) and node:
            node.extend(node[:draw(st.integers(1, len(node)))])
        elif op == "truncate" and isinstance(node, list | str):
            parent[key] = node[:draw(st.integers(0, max(len(node) - 1, 0)))]
        elif op == "rename" and isinstance(parent, dict):
            parent[draw(st.text(max_size=10))] = parent.pop(key)
        elif op == "nest":
            parent[key] = {"value": node, str(key): copy.deepcopy(draw(GARBAGE))}
    return doc


@st.composite
def encoded(draw, text: str) -> bytes:
    """``text`` as bytes: UTF-8, with a BOM, UTF-16, Latin-1, or cut short."""
    how = draw(st.sampled_from(["utf-8", "utf-8", "bom", "utf-16", "latin-1", "cut", "nul"]))
    if how == "bom":
        return b"\xef\xbb\xbf" + text.encode("utf-8", "surrogatepass")
    if how == "utf-16":
        return text.encode("utf-16", "surrogatepass")
    if how == "latin-1":
        return (text + "\u00e9\u00ff").encode("latin-1", "replace")
    data = text.encode("utf-8", "surrogatepass")
    if how == "cut":
        return data[:draw(st.integers(0, max(len(data) - 1, 0)))]
    if how == "nul":
        at = draw(st.integers(0, len(data)))
        return data[:at] + b"\x00" + data[at:]
    return data


NUMBER = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?(?![\w.])")
BAD_TOKENS = ["9" * 5000, "1" + "0" * 400, "1e999", "-1e999", "1e-400", "NaN", "Infinity",
              "-Infinity", ".nan", ".inf", "-.inf", "null", "~", '"x"', "[]", "{}", "-0",
              "0x1F", "1_000", "true", "0", "-1", "1000000000", "2147483648", "1e308",
              "[" * 3000 + "]" * 3000, "{" * 500, "!!python/object/apply:os.system ['touch PWNED']",
              "&a [*a]", "*undefined", "'", '"', "\t", "%YAML:1.0"]


@st.composite
def damaged_text(draw, texts: list[str]) -> bytes:
    """A valid file damaged at the text level, then encoded."""
    text = draw(st.sampled_from(texts))
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["token", "token", "cut", "drop", "repeat", "insert", "swap"]))
        lines = text.splitlines(keepends=True)
        if op == "token":
            spans = [m.span() for m in NUMBER.finditer(text)]
            if spans:
                a, b = draw(st.sampled_from(spans))
                text = text[:a] + draw(st.sampled_from(BAD_TOKENS)) + text[b:]
        elif op == "cut":
            text = text[:draw(st.integers(0, len(text)))]
        elif op in ("drop", "repeat", "swap") and lines:
            i = draw(st.integers(0, len(lines) - 1))
            if op == "drop":
                del lines[i]
            elif op == "repeat":
                lines.insert(i, lines[i])
            else:
                j = draw(st.integers(0, len(lines) - 1))
                lines[i], lines[j] = lines[j], lines[i]
            text = "".join(lines)
        elif op == "insert":
            i = draw(st.integers(0, len(lines)))
            lines.insert(i, draw(st.sampled_from(BAD_TOKENS)) + draw(st.text(max_size=20)) + "\n")
            text = "".join(lines)
    return draw(encoded(text))


def json_bytes(docs: list[dict]) -> st.SearchStrategy[bytes]:
    """Mutated JSON documents (NaN and Infinity written as JavaScript writes them)."""
    return mutated_tree(docs).map(lambda d: json.dumps(d, allow_nan=True)).flatmap(encoded)


YAML_TAGS = [
    "!!python/object/apply:os.system ['touch PWNED']",
    "!!python/object/new:os.system ['touch PWNED']",
    "!!python/name:os.system",
    "!!python/object:core.camera.CameraModel {fx: 1}",
    "!!python/tuple [1, 2]",
    "!!binary aGVsbG8=",
    "!!set {a, b}",
    "!!timestamp 2001-12-14t21:59:43.10-05:00",
    "!!float nan",
    "!!int 99999999999999999999999999999999",
    "!!str 640",
    "!<tag:yaml.org,2002:python/object/apply:subprocess.check_call> [[touch, PWNED]]",
    "!opencv-matrix {rows: 3, cols: 3, dt: d, data: [1, 0, 0, 0, 1, 0, 0, 0, 1]}",
    "&a [*a]",
    "&b {k: *b}",
]


@st.composite
def yaml_documents(draw, texts: list[str]) -> bytes:
    """A valid YAML export with nodes damaged: garbage values, Python tags, aliases."""
    doc = draw(mutated_tree([yaml.safe_load(t) for t in texts]))
    text = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, allow_unicode=True)
    if draw(st.booleans()):   # put a tag or a self-referencing alias in place of a value
        values = [m.span() for m in re.finditer(r"(?<=: ).+$", text, re.MULTILINE)]
        if values:
            a, b = draw(st.sampled_from(values))
            text = text[:a] + draw(st.sampled_from(YAML_TAGS)) + text[b:]
    return draw(encoded(text))


YAML_FILES = st.recursive(
    SCALARS.filter(lambda v: not isinstance(v, str) or "\x00" not in v),
    lambda inner: st.lists(inner, max_size=4)
    | st.dictionaries(st.one_of(st.text(max_size=8), st.sampled_from(["cam0", "cam1", "cam2"])),
                      inner, max_size=4), max_leaves=12,
).map(lambda v: yaml.safe_dump(v, allow_unicode=True).encode("utf-8"))


# --- the tests ----------------------------------------------------------------------------

ALL = sorted(LOADERS)


@pytest.mark.parametrize("kind", ALL)
def test_loader_survives_random_bytes(kind):
    @FUZZ
    @given(st.binary(max_size=4096))
    def run(payload):
        check_loader(kind, payload)
    run()


@pytest.mark.parametrize("kind", ALL)
def test_loader_survives_a_damaged_valid_file(kind):
    @FUZZ
    @given(damaged_text(TEXTS[kind]))
    def run(payload):
        check_loader(kind, payload)
    run()


@pytest.mark.parametrize("kind", sorted(JSON_DOCS))
def test_json_loader_survives_mutated_documents(kind):
    @FUZZ
    @given(json_bytes(JSON_DOCS[kind]))
    def run(payload):
        check_loader(kind, payload)
    run()


@pytest.mark.parametrize("kind", sorted(YAML_TEXTS))
def test_yaml_loader_survives_mutated_documents_and_tags(kind):
    @FUZZ
    @given(yaml_documents(YAML_TEXTS[kind]))
    def run(payload):
        check_loader(kind, payload)
    run()


@pytest.mark.parametrize("kind", ["ros", "kalibr", "opencv"])
def test_yaml_loader_survives_random_yaml(kind):
    @FUZZ
    @given(YAML_FILES)
    def run(payload):
        check_loader(kind, payload)
    run()


# --- the inputs found by fuzzing, kept as plain regression tests ------------------------

REGRESSIONS = [
    ("camera", "deep nesting",
     '{"format": "courtside.camera/1", "x": ' + "[" * 5000 + "]" * 5000 + "}"),
    ("rig", "a 5000-digit integer",
     '{"format": "courtside.rig/1", "frame": "left", "cameras": ' + "9" * 5000 + "}"),
    ("points", "deep nesting", '{"left": ' + "[" * 5000 + "]" * 5000 + "}"),
    ("points", "a 5000-digit integer", '{"left": {"a": [' + "9" * 5000 + ", 1]}}"),
    ("points", "an integer too large for a float", '{"left": {"a": [1' + "0" * 400 + ", 1]}}"),
    ("ros", "deep nesting", "image_width: " + "[" * 5000 + "]" * 5000 + "\n"),
    ("kalibr", "a list that contains itself", "cam0:\n  intrinsics: &a [*a]\n"),
    ("kalibr", "a mapping that contains itself", "cam0: &a {camera_model: pinhole, x: *a}\n"),
    ("kalibr", "billion laughs", "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
        for p, c in zip("abcdefgh", "bcdefghi", strict=True)) + "cam0: *i\n"),
    ("ros", "a !!timestamp that is not a date (PyYAML raises AttributeError)",
     "image_width: !!timestamp 2001-12-14t21:59:43.10-05:00\n  0.0, 1.0]\n"),
    ("ros", "a !!timestamp that is not a date", "image_width: !!timestamp nope\n"),
    ("opencv", "a key that is not UTF-8", b"\x80:"),
    ("opencv", "a matrix whose data does not fill rows x cols (OpenCV aborts)",
     "%YAML:1.0\n---\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 1" + "0" * 40
     + "\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\n"),
    ("opencv", "a matrix of 5 rows and 5 values but 2 cols",
     "%YAML:1.0\n---\nD1: !!opencv-matrix\n   rows: 5\n   cols: 2\n   dt: d\n"
     "   data: [ 1., 0., 0., 0., 1. ]\n"),
]


@pytest.mark.parametrize("kind, what, text", REGRESSIONS,
                         ids=[f"{k}-{w}" for k, w, _ in REGRESSIONS])
def test_loader_refuses_what_fuzzing_found(kind, what, text):
    check_loader(kind, text if isinstance(text, bytes) else text.encode("utf-8"))


@pytest.mark.parametrize("tag", YAML_TAGS[:4] + YAML_TAGS[11:12])
@pytest.mark.parametrize("kind", sorted(YAML_TEXTS))
def test_yaml_python_tags_are_refused(kind, tag, tmp_path):
    _, name, _ = LOADERS[kind]
    text = YAML_TEXTS[kind][0]
    text, n = re.subn(r"(?m)^(\s*)(image_width|camera_model):.*$", rf"\1\2: {tag}", text, count=1)
    assert n == 1
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    with pytest.raises(CourtsideError):
        LOADERS[kind][0](path)
    assert not (tmp_path / "PWNED").exists() and not Path("PWNED").exists()
