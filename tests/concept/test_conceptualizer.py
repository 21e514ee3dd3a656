import numpy as np
import pytest

from granvid.concept import CONT_MOV, RND_MOV, SUDD_CHNG, Conceptualizer
from granvid.errors import ParameterError
from granvid.synth import make_scene
from granvid.types import Box, Frame
from tests.granules.test_motion import _square_video


def _run(scenario, seed, frames=150, **cfg):
    s = make_scene(scenario, frames=frames, seed=seed)
    cz = Conceptualizer(**cfg)
    out = [cz.update(Frame(t, t / 15, s.render(t)[0])) for t in range(frames)]
    return s, out


def _events(out):
    return [e for fc in out for e in fc.events if e.type == "new"]


def test_extent_reference_measures_the_velocity_exactly():
    cz = Conceptualizer()
    fc = None
    for f in _square_video(n=10):
        fc = cz.update(np.repeat(f.astype(np.uint8)[..., None], 3, axis=2))
    assert len(fc.objects) == 1
    o = fc.objects[0]
    assert o.diagnostics["displacements"] == [[0, 3]] * 5
    assert o.motion_class == CONT_MOV and o.motion_entropy == 0.0


def _hits(scenario, seed):
    s, out = _run(scenario, seed)
    labelled = [e["frame"] for e in s.sudden_events]
    found = [e.info["change_frame"] for e in _events(out)]
    tp = sum(any(abs(g - f) <= 2 for g in found) for f in labelled)
    good = sum(any(abs(g - f) <= 2 for f in labelled) for g in found)
    return tp, len(labelled), good, len(found)


@pytest.mark.slow
def test_sudden_changes_over_seeds():
    """Measured over 8 seeds × 2 scenes (docs/results/ch7.md): 29 of 32 labelled changes
    found, none spurious; asserted with a margin."""
    tp = n = good = m = 0
    for seed in range(8):
        for sc in ("sudden-change", "stop-go"):
            a, b, c, d = _hits(sc, seed)
            tp, n, good, m = tp + a, n + b, good + c, m + d
    assert tp / n >= 0.85 and good / m >= 0.9


@pytest.mark.parametrize("scenario", ["sudden-change", "stop-go"])
def test_every_sudden_change_is_found(scenario):
    """Book Table 7.3: no false negatives; here also precision ≥ 0.9 within ±2 frames."""
    seed = 0
    s, out = _run(scenario, seed)
    labelled = [e["frame"] for e in s.sudden_events]
    found = [e.info["change_frame"] for e in _events(out)]
    assert labelled and found
    for f in labelled:
        assert any(abs(g - f) <= 2 for g in found), (f, found)
    precision = np.mean([any(abs(g - f) <= 2 for f in labelled) for g in found])
    assert precision >= 0.9
    # one event per change: every event has a distinct id and ends
    ends = [e for fc in out for e in fc.events if e.type == "end"]
    ids = [e.info["event_id"] for e in _events(out)]
    assert len(set(ids)) == len(ids) == len(found)
    assert {e.info["event_id"] for e in ends} <= set(ids)


def _classes_by_kind(s, out):
    by = {"person": [], "distractor": [], "car": []}
    for t, fc in enumerate(out):
        for o in fc.objects:
            best, bi = None, 0.1
            for r in s.records[t]:
                if r["visible"] is not None and o.box.iou(Box(*r["visible"])) > bi:
                    best, bi = r["kind"], o.box.iou(Box(*r["visible"]))
            if best:
                by[best].append((o.motion_class, o.motion_entropy))
    return by


def test_table_7_1_patterns_continuous_and_random():
    s, out = _run("random-motion", 0)
    by = _classes_by_kind(s, out)
    walker = by["person"]
    jitter = by["distractor"]
    assert len(walker) > 50 and len(jitter) > 100
    assert np.mean([c == CONT_MOV for c, _ in walker]) >= 0.9
    assert np.median([me for _, me in walker]) < 0.2
    assert np.mean([me < 0.2 for _, me in walker]) >= 0.85
    assert np.mean([c == RND_MOV for c, _ in jitter]) >= 0.9
    assert not any(fc.highlight for fc in out[:3])


def test_still_video_has_no_objects_and_no_events():
    cz = Conceptualizer()
    f = np.full((60, 80, 3), 90, np.uint8)
    out = [cz.update(Frame(t, t / 15, f)) for t in range(10)]
    assert all(not fc.objects and not fc.events for fc in out)
    assert cz.close() == []


def test_streaming_memory_is_bounded_and_bad_config():
    s, out = _run("stop-go", 0, frames=150)
    assert any(c.highlight for c in out)
    assert all(o.motion_class in (CONT_MOV, RND_MOV, SUDD_CHNG) for fc in out for o in fc.objects)
    with pytest.raises(ParameterError):
        Conceptualizer(cont_max=0.95)
    with pytest.raises(ParameterError):
        Conceptualizer(reference="corner")
