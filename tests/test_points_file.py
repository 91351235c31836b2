"""The clicked keypoints of ``register-court`` (POINTS.json), read like every courtside JSON
file: today's files without a "format" still open; repeated keys and other kinds of file
are refused, naming the file and what a POINTS.json file holds."""

from __future__ import annotations

import json

import pytest

from courtside.core.court.registration import load_points
from courtside.core.errors import FormatError, InputFileError
from courtside.core.io import save_rig
from tests.test_io_files import make_rig

CLICKS = {"left": {"net_centre_top": [320.5, 101.25], "near_baseline_centre": [318, 455]},
          "right": {"net_centre_top": [300.0, 99.5]}}
WANT = {"left": {"net_centre_top": (320.5, 101.25), "near_baseline_centre": (318.0, 455.0)},
        "right": {"net_centre_top": (300.0, 99.5)}}


@pytest.mark.parametrize("doc", [CLICKS, {"format": "courtside.points/1", **CLICKS}],
                         ids=["without format", "with format"])
def test_a_points_file_opens_with_or_without_a_format(tmp_path, doc):
    path = tmp_path / "points.json"
    path.write_text(json.dumps(doc, indent=2))
    assert load_points(path) == WANT


@pytest.mark.parametrize("text, where", [
    ('{"left": {"net_centre_top": [1, 2]}, "left": {"net_centre_top": [3, 4]}}', "left"),
    ('{"left": {"net_centre_top": [1, 2], "net_centre_top": [3, 4]}}', "net_centre_top"),
])
def test_a_key_given_twice_is_refused(tmp_path, text, where):
    path = tmp_path / "points.json"
    path.write_text(text)
    with pytest.raises(FormatError, match=f"key {where} appears twice") as err:
        load_points(path)
    assert str(path) in str(err.value) and "a POINTS.json file is {" in str(err.value)


def test_another_courtside_file_is_refused_as_what_it_is(tmp_path):
    rig = save_rig(tmp_path / "rig.json", make_rig())
    with pytest.raises(FormatError, match=r"is a courtside\.rig file, not a courtside\.points"):
        load_points(rig)


@pytest.mark.parametrize("text, problem", [
    ("{", "not valid JSON"),
    ("[1, 2]", "expected a JSON object, got a JSON list"),
    ('{"left": {"net_centre_top": [1, Infinity]}}', "non-finite number Infinity"),
    ('{"format": "courtside.points/2", "left": {}}', "newer courtside"),
])
def test_a_damaged_points_file_says_what_is_wrong_and_what_the_file_holds(tmp_path, text,
                                                                           problem):
    path = tmp_path / "points.json"
    path.write_text(text)
    with pytest.raises(FormatError, match=problem) as err:
        load_points(path)
    assert str(err.value).startswith(str(path)) and "near_baseline_singles_left" in str(err.value)
    assert "\n" not in str(err.value)


def test_a_missing_points_file_is_an_input_error(tmp_path):
    with pytest.raises(InputFileError, match="not found"):
        load_points(tmp_path / "points.json")
