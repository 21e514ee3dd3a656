"""Book ch. 6 (SPEC §6.1): GrDLODT, the minimum-roughness threshold and the clutter filter."""

import numpy as np
import pytest

from granvid.errors import ParameterError
from granvid.metrics.mot import MOTAccumulator
from granvid.synth import make_scene
from granvid.track.grdl import GrDLConfig, GrDLTracker, minimum_roughness_threshold
from granvid.types import Frame, TrackState, iou_matrix


def _frames(scene, n):
    return [Frame(t, t / 15, scene.render(t)[0]) for t in range(n)]


def _mota(tracker, scene, n, skip=5):
    acc = MOTAccumulator()
    for f in _frames(scene, n):
        ts = tracker.update(f)
        if f.index < skip:
            continue
        recs = [r for r in scene.records[f.index] if r["visibility"] >= 0.5]
        acc.update(
            [r["id"] for r in recs],
            np.array([r["visible"] for r in recs]).reshape(-1, 4),
            [t.id for t in ts],
            np.array([t.box.as_array() for t in ts]).reshape(-1, 4),
        )
    return acc.summary()


def test_minimum_roughness_threshold_candidates_and_ties():
    # granule (min δ, max δ): one still, one edge (2..50), one wholly changed (40..60)
    lo, hi, n = np.array([0, 2, 40]), np.array([1, 50, 60]), np.array([10, 10, 10])
    t = minimum_roughness_threshold(lo, hi, n)
    assert t in (30, 25, 20, 15, 10, 5)
    # at every candidate: low(O) = {G3}, upp(O) = {G2, G3}, low(B) = {G1}, upp(B) = {G1, G2}:
    # the same roughness, so the start value (the highest) wins the tie
    assert t == 30
    # lowered while the object set is empty: the largest change is 12 -> only T <= 10 admissible
    assert minimum_roughness_threshold(np.array([0, 0]), np.array([1, 12]), np.ones(2)) == 10
    assert minimum_roughness_threshold(np.array([0, 0]), np.array([1, 5]), np.ones(2)) is None
    # a candidate of lower roughness below the start is taken: at T = 30 the changed granule
    # straddles (boundary), at T <= 25 it is wholly object
    assert minimum_roughness_threshold(np.array([0, 26]), np.array([1, 40]), np.ones(2)) == 25


@pytest.mark.parametrize(
    "evidence,granules,mota",
    [("granular", "spatio-color", 0.9), ("difference", "spatio-color", 0.85),
     ("difference", "windows", 0.35), ("difference", "quadtree", 0.0)],
)  # fmt: skip
def test_grdl_tracks_the_synthetic_objects(evidence, granules, mota):
    """Measured on ``appear`` seed 3: MOTA 0.980 / 0.932 / 0.459 / 0.088 — arbitrary
    (spatio-color) granules best, as the book finds."""
    s = make_scene("appear", frames=80, seed=3)
    tr = GrDLTracker(GrDLConfig(evidence=evidence, granules=granules, weights="none"))
    m = _mota(tr, s, 80)
    assert m["MOTA"] >= mota
    assert tr.labels is None and tr.object_mask.shape == (240, 320)


def test_grdl_track_tells_the_matches_before_it_was_reported():
    """A track is reported from its ``min_hits``-th consecutive match; that first report's
    ``tentative`` diagnostic holds the ``min_hits − 1`` matches before it (consecutive frames,
    each box that frame's detection), and no later report repeats it."""
    s = make_scene("appear", frames=80, seed=3)
    tr = GrDLTracker(GrDLConfig(weights="none"))
    told, dets = {}, {}
    for f in _frames(s, 80):
        for t in tr.update(f):
            assert ("tentative" in t.diagnostics) == (t.id not in told)
            told.setdefault(t.id, (f.index, t.diagnostics.get("tentative")))
        dets[f.index] = tr.detections.copy()
    assert told
    for i, seen in told.values():
        assert [f for f, _ in seen] == list(range(i - 2, i + 1))  # min_hits 3, this frame too
        for f, box in seen:
            assert any(np.allclose(box.as_array(), d) for d in dets[f])


def test_grdl_difference_evidence_uses_the_threshold_of_minimum_roughness():
    s = make_scene("multi", frames=12, seed=3)
    tr = GrDLTracker(GrDLConfig(evidence="difference", weights="none"))
    thresholds = []
    for f in _frames(s, 12):
        tr.update(f)
        thresholds.append(tr.threshold)
    assert thresholds[0] is None  # no previous frame
    assert all(t in (5, 10, 15, 20, 25, 30) for t in thresholds[1:])
    boxes = np.array([r["visible"] for r in s.records[11]])
    assert len(tr.detections) >= 1  # the frame's moving objects, each on a true object
    assert all(iou_matrix(d[None], boxes).max() >= 0.3 for d in tr.detections)


def test_grdl_recognizes_its_tracks_with_the_shipped_weights():
    pytest.importorskip("torch", reason="the dl extra (torch) is not installed")
    s = make_scene("multi", frames=60, seed=3)  # seed 3 is held back from training
    tr = GrDLTracker()
    kinds = {}
    for f in _frames(s, 60):
        for t in tr.update(f):
            recs = s.records[f.index]
            ious = [t.box.iou(type(t.box)(*r["visible"])) for r in recs]
            if ious and max(ious) >= 0.5:
                kinds[t.id] = (recs[int(np.argmax(ious))]["kind"], t.diagnostics["label"])
    expect = {"person": "person", "car": "vehicle"}
    right = [lab == expect.get(kind) for kind, lab in kinds.values()]
    assert len(right) >= 3 and np.mean(right) >= 0.6, kinds


def test_grdl_static_hold_keeps_a_stopped_object():
    s = make_scene("stop-go", frames=150, seed=1)
    stops = [t for t in range(150) if s.records[t] and s.records[t][0]["state"] == "stopped"]
    assert stops
    hold = GrDLTracker(GrDLConfig(hold_static=True, evidence="difference", weights="none"))
    plain = GrDLTracker(GrDLConfig(hold_static=False, evidence="difference", weights="none"))
    held, lost, static = 0, 0, 0
    for f in _frames(s, 150):
        a, b = hold.update(f), plain.update(f)
        if f.index in stops[5:]:  # the frame difference sees nothing once it has stopped
            held += any(t.box.iou(type(t.box)(*s.records[f.index][0]["visible"])) > 0.3
                        for t in a)  # fmt: skip
            static += any(t.state is TrackState.STOPPED for t in a)
            lost += not any(t.box.iou(type(t.box)(*s.records[f.index][0]["visible"])) > 0.3
                            for t in b)  # fmt: skip
    n = len(stops[5:])
    assert held >= 0.8 * n and static >= 0.8 * n  # held, as a static object
    assert lost >= 0.8 * n  # without the hold the stopped object is lost


def test_grdl_bad_input_and_parameters():
    with pytest.raises(ParameterError, match="granules"):
        GrDLConfig(granules="hexagons")
    with pytest.raises(ParameterError, match="t_step"):
        GrDLConfig(t_start=3, t_step=5)
    with pytest.raises(ParameterError, match="beta"):
        GrDLConfig(beta=1.5)
    tr = GrDLTracker(GrDLConfig(weights="none"))
    with pytest.raises(ParameterError, match="RGB"):
        tr.update(np.zeros((20, 30), np.uint8))
    tr.update(np.zeros((20, 30, 3), np.uint8))
    with pytest.raises(ParameterError, match="size changed"):
        tr.update(np.zeros((21, 30, 3), np.uint8))
