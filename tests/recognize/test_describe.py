"""``granvid describe`` (SPEC §6.3): Z-number descriptions of recognized tracks, per frame and
per window, as files, a report section and summary keys."""

import csv
import json

import numpy as np
import pytest

from granvid.cli import main
from granvid.errors import ParameterError
from granvid.outputs.describe import Descriptions
from granvid.run import Step
from granvid.types import Box, Frame, Track


def _track(tid, label, score, static=False):
    d = {} if label is None else {"label": label, "label_score": score, "static": static}
    return Track(tid, Box(10, 20, 30, 40), diagnostics=d)


def _step(i, tracks):
    return Step(Frame(i, i / 10, np.zeros((4, 4, 3), np.uint8)), tracks, 0.01)


def test_descriptions_per_frame_and_window(tmp_path):
    d = Descriptions(tmp_path, window=2, scale=(0.5, 0.5))
    d.write(_step(0, [_track(1, "vehicle", 0.95), _track(2, None, None)]))  # 2: not recognized
    d.write(_step(1, [_track(1, "vehicle", 0.95), _track(3, "person", 0.8, static=True)]))
    d.write(_step(2, []))
    s = d.close()
    rows = [json.loads(r) for r in (tmp_path / "descriptions.jsonl").read_text().splitlines()]
    assert [r["frame"] for r in rows] == [0, 1, 2]
    assert rows[0]["sentences"] == ["a vehicle is very likely moving on a street"]
    assert rows[0]["regions"] == [{"id": 1, "box": [20.0, 40.0, 60.0, 80.0], "label": "vehicle",
                                   "score": 0.95, "moving": True, "category": "transport",
                                   "certainty": "very likely"}]  # fmt: skip
    assert "a person is likely standing on a street" in rows[1]["sentences"]
    assert (rows[2]["scene"], rows[2]["sentences"]) == ("outdoor", [])
    assert s["described_frames"] == 2 and s["scenes"] == {"street": 2, "outdoor": 1}
    win = list(csv.DictReader((tmp_path / "windows.csv").open()))
    # frames 0-1: transport in both at 0.95; person in one of two at 0.8 -> 0.4
    assert {(w["first_frame"], w["category"], w["certainty"]) for w in win} == {
        ("0", "transport", "very likely"), ("0", "person", "unlikely")}  # fmt: skip
    assert float(next(w["score"] for w in win if w["category"] == "person")) == 0.4
    (title, body), = d.report_sections(s)  # fmt: skip
    assert "Scene description" in title and "a vehicle is very likely moving" in body
    with pytest.raises(ParameterError, match="window"):
        Descriptions(tmp_path / "x", window=0)


def test_describe_cli(scene, tmp_path, capsys):
    pytest.importorskip("torch", reason="the dl extra (torch) is not installed")
    out = tmp_path / "d"
    rc = main(["describe", str(scene), "--report", "--window", "10", "-o", str(out)])
    assert rc == 0, capsys.readouterr().err
    s = json.loads((out / "summary.json").read_text())
    assert s["command"] == "describe" and s["method"] == "grdl" and s["frames"] == 40
    rows = [json.loads(r) for r in (out / "descriptions.jsonl").read_text().splitlines()]
    assert len(rows) == 40
    said = [x for r in rows for x in r["sentences"]]
    # the scene's appearing walkers, described as persons in most sentences (measured: 37
    # frames described, 57 of 71 sentences on persons; the rest call them vehicles)
    assert s["described_frames"] >= 30 and sum("a person is" in x for x in said) >= 0.7 * len(said)
    assert "Scene description" in (out / "report.html").read_text()
    # another tracker's tracks are recognized by the same network
    rc = main(["describe", str(scene), "--method", "mog2-norfair", "-o", str(tmp_path / "m")])
    assert rc == 0, capsys.readouterr().err
    assert json.loads((tmp_path / "m" / "summary.json").read_text())["described_frames"] >= 30


def test_describe_bad_rules_file(scene, tmp_path, capsys):
    pytest.importorskip("torch", reason="the dl extra (torch) is not installed")
    bad = tmp_path / "rules.json"
    bad.write_text('{"certainty": []}')
    rc = main(["describe", str(scene), "--rules", str(bad), "-o", str(tmp_path / "d")])
    err = capsys.readouterr().err
    assert rc != 0 and "not a Z-number rule file" in err and len(err.strip().splitlines()) == 1
