"""The clutter filter (issue ch. 6, item 5): tracks and events the recognizer classes as clutter
or background are dropped; GrDLODT, ``--drop-clutter`` on the verbs."""

import json

import numpy as np
import pytest

from granvid.cli import main
from granvid.concept.conceptualizer import FrameConcept
from granvid.errors import ParameterError
from granvid.recognize.clutter import ClutterFilter, ConceptClutterFilter, TrackLabels
from granvid.recognize.data import CLASSES
from granvid.types import Box, Event, Frame, Track

BRIGHT, DARK = Box(0, 0, 10, 10), Box(20, 0, 10, 10)


class Brightness:
    """A stand-in recognizer: bright crops are clutter (p = 0.9), dark ones persons (0.8)."""

    def __init__(self):
        self.crops = 0

    def probabilities(self, crops, aspects):
        assert len(aspects) == len(crops)  # each crop's box shape goes with it
        self.crops += len(crops)
        p = np.zeros((len(crops), len(CLASSES)), np.float32)
        bright = crops.reshape(len(crops), -1).mean(axis=1) > 128
        p[bright, CLASSES.index("clutter")], p[bright, CLASSES.index("person")] = 0.9, 0.1
        p[~bright, CLASSES.index("person")], p[~bright, CLASSES.index("background")] = 0.8, 0.2
        return p


def _image():
    img = np.zeros((20, 40, 3), np.uint8)
    img[:, :15] = 255  # the bright box's pixels (and its padding)
    return img


class TwoTracks:
    config = "inner's config"

    def update(self, frame):
        return [Track(1, BRIGHT), Track(2, DARK)]


def test_clutter_filter_drops_clutter_tracks_and_labels_the_rest():
    model = Brightness()
    cf = ClutterFilter(TwoTracks(), model, every=5)
    for i in range(12):
        out = cf.update(Frame(i, i / 10, _image()))
        assert [t.id for t in out] == [2]
        assert out[0].diagnostics == {"label": "person", "label_score": 0.8}
    assert cf.ever_dropped == {1} and cf.config == "inner's config"  # attributes pass through
    assert model.crops == 2 * 3  # each track on frames 0, 5 and 10 only
    # a doubtful label keeps the track: "likely" (0.75) is the default bar, 0.95 keeps both
    doubtful = ClutterFilter(TwoTracks(), Brightness(), min_score=0.95)
    assert [t.id for t in doubtful.update(Frame(0, 0, _image()))] == [1, 2]
    with pytest.raises(ParameterError, match="classes"):
        ClutterFilter(TwoTracks(), model, drop=("tree",))
    with pytest.raises(ParameterError, match="min_score"):
        ClutterFilter(TwoTracks(), model, min_score=2)


def test_track_labels_average_over_the_life():
    labels = TrackLabels(Brightness(), every=1)
    img = _image()
    labels.update(img, [(7, BRIGHT)], 0)
    labels.update(img, [(7, BRIGHT)], 1)
    labels.update(img, [(7, DARK)], 2)  # the same id now on a dark crop: the mean decides
    lab, score = labels.label(7)
    assert lab == "clutter" and score == pytest.approx(0.6)  # (0.9 + 0.9 + 0) / 3 vs 1 / 3
    assert labels.label(8) is None
    labels.forget(7)
    assert labels.label(7) is None


class Concepts:
    def update(self, frame):
        objs = [Track(1, BRIGHT), Track(2, DARK)]
        evs = [Event(frame.index, "new", 1), Event(frame.index, "new", 2)]
        return FrameConcept(frame.index, frame.timestamp, objs, evs)

    def close(self, index, timestamp):
        return [Event(index, "end", 1), Event(index, "end", 2)]


def test_concept_clutter_filter_drops_the_objects_and_their_events():
    cz = ConceptClutterFilter(Concepts(), Brightness())
    fc = cz.update(Frame(0, 0.0, _image()))
    assert [o.id for o in fc.objects] == [2]
    assert [e.object_id for e in fc.events] == [2]
    assert [e.object_id for e in cz.close(1, 0.1)] == [2]


def test_grdl_is_not_recognized_twice():
    from granvid.track.grdl import GrDLConfig, GrDLTracker

    model = Brightness()
    tr = GrDLTracker(GrDLConfig(evidence="difference", min_hits=1), model=model)
    cf = ClutterFilter(tr, Brightness())
    assert cf.labels is tr.labels
    img = np.zeros((120, 160, 3), np.uint8)
    img[:] = 40
    for t in range(6):
        f = img.copy()
        f[40:55, 5 + 4 * t : 20 + 4 * t] = 90  # a dark square moving right
        out = cf.update(Frame(t, t / 10, f))
    assert model.crops >= 1 and [t.diagnostics["label"] for t in out] == ["person"]


def test_track_grdl_drop_clutter_cli(scene, tmp_path, capsys):
    pytest.importorskip("torch", reason="the dl extra (torch) is not installed")
    out = tmp_path / "t"
    rc = main(["track", str(scene), "--method", "grdl", "--drop-clutter", "--format", "json",
               "--gt", str(scene / "gt" / "gt.txt"), "-o", str(out)])  # fmt: skip
    assert rc == 0, capsys.readouterr().err
    s = json.loads((out / "summary.json").read_text())
    assert s["method"] == "grdl" and s["config"]["evidence"] == "granular"
    assert s["clutter_dropped"] == 0 and s["MOTA"] >= 0.8  # the appearing persons are kept
    rows = [json.loads(r) for r in (out / "tracks.jsonl").read_text().splitlines()]
    assert rows and {r["label"] for r in rows} <= {"person", "vehicle"}


def test_analyze_drop_clutter_cli(scene, tmp_path, capsys):
    pytest.importorskip("torch", reason="the dl extra (torch) is not installed")
    out = tmp_path / "a"
    rc = main(["analyze", str(scene), "--method", "grdl", "--drop-clutter", "--no-video",
               "-o", str(out)])  # fmt: skip
    assert rc == 0, capsys.readouterr().err
    s = json.loads((out / "summary.json").read_text())
    assert s["tracks"] >= 1 and "clutter_dropped" in s


def test_watch_drop_clutter_keeps_the_real_objects_events(tmp_path):
    pytest.importorskip("torch", reason="the dl extra (torch) is not installed")
    from granvid.iot import JSONLSink, LiveRunner, WatchConfig
    from granvid.synth import make_scene
    from granvid.synth.overlay import write_videos

    scene = make_scene("sudden-change", frames=120, seed=0)  # a car stops, a walker turns
    scene.write(tmp_path)
    write_videos(scene, tmp_path)
    out = {}
    for drop in (False, True):
        jl = JSONLSink(tmp_path / f"events_{drop}.jsonl")
        cfg = WatchConfig(str(tmp_path / "video.mp4"), speed=4, every_frame=True,
                          drop_clutter=drop)  # fmt: skip
        runner = LiveRunner(cfg, [jl])
        assert isinstance(runner.conceptualizer, ConceptClutterFilter) == drop
        out[drop] = runner.run()["event_frames"]
    assert out[True] == out[False] and len(out[True]) == 2  # both changes are real objects'
