"""``courtside beacons run`` and ``sweep``: the contract of docs/design.md, exit codes 0 and 2."""

import csv
import json

import pytest

from courtside.core.cli.main import main


def _run(capsys, *args):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_run_writes_a_beacons_file_with_the_contract_fields(tmp_path, capsys):
    out = tmp_path / "r.json"
    code, stdout, _ = _run(capsys, "beacons", "run", "--algorithm", "dv-hop", "--dim", 2,
                           "--region", "square", "--side", 100, "--nodes", 100,
                           "--beacons", 20, "--radius", 25, "--seed", 1, "--out", out)
    assert code == 0 and "mean error" in stdout
    doc = json.loads(out.read_text())
    assert doc["format"] == "courtside.beacons/1" and doc["algorithm"] == "dv-hop"
    assert {k: doc["params"][k] for k in ("dim", "region", "side", "nodes", "beacons",
                                          "radius", "seed")} == {
        "dim": 2, "region": "square", "side": 100, "nodes": 100, "beacons": 20,
        "radius": 25, "seed": 1}
    assert len(doc["nodes"]) == 100 and sum(n["beacon"] for n in doc["nodes"]) == 20
    n0 = doc["nodes"][0]
    assert set(n0) >= {"id", "beacon", "true", "estimate"} and len(n0["true"]) == 2
    assert 0 < doc["mean_error_r"] <= doc["max_error_r"] and doc["unlocalized"] == 0


def test_mobile_options_reach_the_result(tmp_path, capsys):
    out = tmp_path / "r.json"
    code, _, _ = _run(capsys, "beacons", "run", "--algorithm", "tmb-dv-hop", "--nodes", 80,
                      "--beacons", 0, "--radius", 25, "--path", "spiral",
                      "--broadcast-spacing", 10, "--out", out)
    assert code == 0
    p = json.loads(out.read_text())["params"]
    assert (p["path"], p["broadcast_spacing"], p["mobile_beacons"]) == ("spiral", 10, 3)


@pytest.mark.parametrize("args, words", [
    (["--nodes", "100", "--beacons", "2", "--radius", "25"], "needs at least 3"),
    (["--nodes", "100", "--beacons", "20", "--radius", "nan"], "finite"),
    (["--nodes", "100", "--beacons", "20", "--radius", "-1"], "radius must be > 0"),
    (["--nodes", "0", "--beacons", "0", "--radius", "25"], "nodes must be >= 2"),
    (["--nodes", "ten", "--beacons", "2", "--radius", "25"], "--nodes must be a number"),
    (["--nodes", "1e9", "--beacons", "1e5", "--radius", "10", "--side", "1e6"], "GiB"),
])
def test_bad_input_prints_one_line_and_exits_2(tmp_path, capsys, args, words):
    out = tmp_path / "r.json"
    code, _, err = _run(capsys, "beacons", "run", "--algorithm", "dv-hop", *args,
                        "--out", out)
    assert code == 2
    last = err.strip().splitlines()[-1]
    assert last.startswith("courtside: error:") and words in last
    assert not out.exists()


def test_sweep_writes_csv_and_json(tmp_path, capsys):
    out, js = tmp_path / "s.csv", tmp_path / "s.json"
    code, stdout, _ = _run(capsys, "beacons", "sweep", "--algorithm", "dv-hop,centroid",
                           "--nodes", 60, "--beacons", 12, "--radius", 30, "--vary",
                           "nodes", "--values", "50,60", "--trials", 2, "--workers", 1,
                           "--out", out, "--json", js)
    assert code == 0 and stdout.count("coverage") == 4
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 4 and rows[0]["vary"] == "nodes" and rows[1]["value"] == "60.0"
    assert json.loads(js.read_text())["format"] == "courtside.beacons-sweep/1"


def test_sweep_with_values_but_nothing_to_vary_exits_2(tmp_path, capsys):
    code, _, err = _run(capsys, "beacons", "sweep", "--algorithm", "dv-hop", "--nodes", 60,
                        "--beacons", 12, "--radius", 30, "--values", "1,2", "--trials", 2,
                        "--out", tmp_path / "s.csv")
    assert code == 2 and "--values needs --vary" in err


def test_an_unreachable_dask_scheduler_is_a_one_line_error(tmp_path, capsys, monkeypatch):
    from courtside.core.beacons import experiments

    monkeypatch.setattr(experiments, "DASK_CONNECT_TIMEOUT", "1s")
    code, _, err = _run(capsys, "beacons", "sweep", "--algorithm", "dv-hop", "--nodes", 60,
                        "--beacons", 12, "--radius", 30, "--trials", 2,
                        "--dask", "tcp://127.0.0.1:9", "--out", tmp_path / "s.csv")
    assert code == 2 and "cannot reach the Dask scheduler" in err
