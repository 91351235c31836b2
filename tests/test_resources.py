"""The application's resources load through importlib.resources, as an installed courtside
reads them: the icon, the style sheet, the desktop entry and the demo manifest (whose
numbers make the demo, and name its cache)."""

from __future__ import annotations

import configparser
import json
import xml.etree.ElementTree as ET
from importlib import resources

import pytest

from courtside.core.board.spec import BoardSpec
from courtside.core.demo import scene
from courtside.core.errors import FormatError

PACKAGE = "courtside.resources"
SVG = "{http://www.w3.org/2000/svg}"


def read(name: str) -> str:
    return resources.files(PACKAGE).joinpath(name).read_text(encoding="utf-8")


def test_the_icon_is_a_square_svg_of_a_ball_over_a_line():
    root = ET.fromstring(read("courtside.svg"))
    assert root.tag == f"{SVG}svg"
    assert root.get("viewBox") == "0 0 256 256"
    assert root.find(f"{SVG}title").text == "courtside"
    assert root.findall(f"{SVG}circle"), "no ball"
    assert len(root.findall(f"{SVG}rect")) >= 2, "no court and line"


def test_the_style_sheet_styles_the_workspace_list_and_nothing_it_does_not_name():
    qss = read("courtside.qss")
    assert "QListWidget#workspaceList" in qss and "QListWidget#wizardSteps" in qss
    assert qss.count("{") == qss.count("}")
    for widget in ("QTableWidget", "QGraphicsView", "PlotWidget", "QLabel"):
        assert widget not in qss     # plots, tables and images keep their own look


def test_the_desktop_entry_starts_the_gui_with_the_courtside_icon():
    entry = configparser.ConfigParser(interpolation=None)
    entry.optionxform = str
    entry.read_string(read("courtside.desktop"))
    d = entry["Desktop Entry"]
    assert d["Type"] == "Application" and d["Name"] == "courtside"
    assert d["Exec"] == "courtside gui %f"
    assert d["Icon"] == "courtside" and d["Terminal"] == "false"
    assert d["Categories"].endswith(";") and d["Keywords"].endswith(";")


def test_the_demo_manifest_is_what_the_demo_is_made_of():
    doc = json.loads(read("demo.json"))
    assert doc["format"] == "courtside.demo/1"
    m = scene.demo_manifest()
    assert m == scene.MANIFEST
    assert (m.pairs, m.seed, m.bumped_pair, m.bump_deg) == (16, 2017, 11, 2.0)
    assert (m.baseline_m, m.toe_in_deg) == (0.13, 3.0)
    assert m.board == BoardSpec(9, 6, 0.03)
    s = scene.demo_scene()
    assert (s.n_pairs, s.seed, s.bumped_pairs, s.bump_rotation_deg) == (16, 2017, (11,), 2.0)
    assert s.board == m.board


def test_the_demo_keeps_its_cache_key():
    # the key hashes every parameter of the rendering: the demo's data and results are
    # the ones cached before the parameters moved into the manifest
    assert scene.demo_scene().key == "3771db3c1072"
    assert scene.demo_scene(10).key == "bf352d910d40"


@pytest.mark.parametrize("change, what", [
    ({"format": "courtside.demo/2"}, "format"),
    ({"pairs": 16.5}, "'pairs' must be a whole number, got 16.5"),
    ({"seed": "2017"}, "'seed'"),
    ({"bump_deg": True}, "'bump_deg'"),
    ({"board": {"cols": 9, "rows": 6}}, "board is malformed"),
    ({"board": [9, 6]}, "'board' must be an object"),
])
def test_a_damaged_manifest_is_refused_with_what_is_wrong(change, what):
    doc = {**json.loads(read("demo.json")), **change}
    with pytest.raises(FormatError, match=what) as info:
        scene.parse_manifest(doc)
    assert "reinstall courtside" in str(info.value)
