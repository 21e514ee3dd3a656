"""The trackers a user would pick instead of the book's, built by name through the registry."""

import numpy as np
import pytest

from granvid.errors import ParameterError
from granvid.synth import make_scene
from granvid.track.registry import (
    FROM_BOX,
    METHODS,
    UNSUPERVISED,
    FromBox,
    make_tracker,
    needs_box,
    param_defaults,
)
from granvid.types import Box, Frame, iou_matrix
from tests.conftest import data_path


def _frames(scene, n):
    return [Frame(t, t / 15, scene.render(t)[0]) for t in range(n)]


def _walker_iou(tracker, scene, frames, skip=10):
    """Per frame after ``skip``, the best IoU of a reported box with the walker's amodal box."""
    out = []
    for f in frames:
        ts = tracker.update(f)
        recs = scene.records[f.index]
        if f.index < skip or not recs or recs[0]["visibility"] < 0.9:
            continue  # the walker steps in from the edge
        g = np.array([recs[0]["amodal"]], float)
        tb = np.array([t.box.as_array() for t in ts]).reshape(-1, 4)
        out.append(iou_matrix(g, tb).max() if len(tb) else 0.0)
    return np.array(out)


@pytest.mark.parametrize("name", ["mog2-norfair", "granular-norfair"])
def test_foreground_baselines_follow_the_walker(name):
    s = make_scene("single", frames=60, seed=1)
    ious = _walker_iou(make_tracker(name), s, _frames(s, 60))
    assert np.mean(ious >= 0.5) >= 0.8  # covered on most frames once Norfair initialised


def test_a_norfair_track_tells_where_it_was_seen_while_initializing():
    """On the first frame Norfair reports a track, its ``tentative`` diagnostic holds the
    detections it was built from during the initialization delay (frames before this one,
    from its ``first_frame``), each box a detection of that frame; never again after."""
    s = make_scene("single", frames=40, seed=1)
    tr = make_tracker("mog2-norfair")
    dets, told, again = {}, [], []
    for f in _frames(s, 40):
        for t in tr.update(f):
            (told if "tentative" in t.diagnostics else again).append((f.index, t))
        dets[f.index] = tr.detections.copy()
    assert told and len(told) == len({t.id for _, t in told})
    for i, t in told:
        seen = t.diagnostics["tentative"]
        assert seen and seen[0][0] == t.diagnostics["first_frame"] and seen[-1][0] < i
        for f, box in seen:
            assert any(np.allclose(box.as_array(), d) for d in dets[f])
    assert all(t.id in {k.id for _, k in told} for _, t in again)
    # every other frame given (``--step 2``): Norfair counts updates, the frames are the given
    tr, given = make_tracker("mog2-norfair"), []
    for f in _frames(s, 40)[::2]:
        given.append(f.index)
        for t in tr.update(f):
            assert t.diagnostics["first_frame"] in given
            assert all(k in given for k, _ in t.diagnostics.get("tentative", ()))


@pytest.mark.parametrize("name", ["csrt", "kcf"])
def test_opencv_single_trackers_from_a_box(name):
    """Both start from the box and report one track a frame, inside the frame; CSRT follows
    the synthetic walker, KCF loses it within a few frames (it is reported, not hidden)."""
    s = make_scene("single", frames=60, seed=1)
    k = next(i for i, r in enumerate(s.records) if r and r[0]["visibility"] >= 0.9)
    tr = make_tracker(name, init=Box(*s.records[k][0]["amodal"]))
    assert isinstance(tr, FromBox)
    frames = _frames(s, 60)[k:]
    ious = _walker_iou(tr, s, frames, skip=0)
    assert ious[0] >= 0.8  # the first box is the given one, clipped to the frame
    t = tr.update(frames[-1])
    assert len(t) == 1 and t[0].box.clip(320, 240) == t[0].box
    if name == "csrt":
        assert ious.mean() >= 0.5


def test_registry_names_checks_and_parameters():
    assert set(METHODS) == set(UNSUPERVISED) | set(FROM_BOX)
    assert needs_box("re-sptmp") and needs_box("kcf") and not needs_box("hog-norfair")
    assert {"min_area", "distance_threshold"} <= set(param_defaults("granular-norfair"))
    assert {"detect_height", "min_weight"} <= set(param_defaults("hog-norfair"))
    assert "thr" in param_defaults("nrft") and "kind" not in param_defaults("csrt")
    tr = make_tracker("mog2-norfair", params={"min_area": 55})
    assert tr.min_area == 55
    assert make_tracker("nrft", "crowd", {"join": 9}).config.join == 9
    with pytest.raises(ParameterError, match="no parameter P"):
        make_tracker("mog2-norfair", params={"P": 3})
    with pytest.raises(ParameterError, match="starts from a box"):
        make_tracker("csrt")
    with pytest.raises(ParameterError, match="unsupervised"):
        make_tracker("nrft", init=Box(0, 0, 5, 5))
    with pytest.raises(ParameterError, match="presets: book, literal"):
        make_tracker("re-sptmp", "crowd", init=Box(0, 0, 5, 5))
    with pytest.raises(ParameterError, match="method"):
        make_tracker("yolo")
    with pytest.raises(ParameterError, match="not inside"):
        make_tracker("kcf", init=Box(900, 900, 5, 5)).update(
            Frame(0, 0.0, np.zeros((60, 80, 3), np.uint8))
        )


@pytest.mark.slow
def test_hog_people_detector_finds_tud_campus_pedestrians():
    """OpenCV's pretrained HOG people detector on real pedestrians (TUD-Campus at 240 px):
    a real detector, so most of its boxes lie on annotated people."""
    from granvid.io import open_source
    from granvid.io.groundtruth import read_mot

    root = data_path("mot", "TUD-Campus")
    tr = make_tracker("hog-norfair")
    hits = dets = 0
    with open_source(root / "img1", height=240, stop=20) as src:
        gt = read_mot(root / "gt" / "gt.txt", zero_based=True).scaled(*src.scale)
        for f in src:
            tr.update(f)
            _, gb = gt.at(f.index + 1)
            d = tr.detections
            dets += len(d)
            if len(d) and len(gb):
                hits += int((iou_matrix(d, gb).max(axis=1) >= 0.3).sum())
    assert dets >= 20 and hits / dets >= 0.5
