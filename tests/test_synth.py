import numpy as np
import pytest

from granvid.errors import ParameterError
from granvid.synth import SCENARIOS, make_scene
from granvid.types import Box


def test_deterministic_by_seed():
    a = make_scene("multi+noise", frames=10, seed=7)
    b = make_scene("multi+noise", frames=10, seed=7)
    c = make_scene("multi+noise", frames=10, seed=8)
    np.testing.assert_array_equal(a.render(9)[0], b.render(9)[0])
    assert a.records == b.records and a.events == b.events
    assert not np.array_equal(a.render(9)[0], c.render(9)[0])


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_masks_agree_with_visible_boxes(name):
    scene = make_scene(name, frames=60, seed=3)
    assert scene.objects, name
    for t in range(0, 60, 7):
        _, _, inst = scene.render(t)
        for r in scene.records[t]:
            m = inst == r["id"]
            if r["visible"] is None:
                assert not m.any()
            else:
                assert Box.from_mask(m) == Box(*r["visible"])
            total = scene._sprites[r["id"]][1].sum() * scene.view(t)[0, 0] ** 2  # pan zooms
            assert r["visibility"] == pytest.approx(min(1.0, m.sum() / total), abs=1e-6)


def test_textured_not_flat():
    rgb, _, inst = make_scene("single", frames=60, seed=0).render(30)
    obj = rgb[inst == 1]
    assert obj.std(axis=0).max() > 8  # texture inside the object
    assert rgb[inst == 0].std(axis=0).max() > 8  # textured background


def test_occlusion_hides_object_and_amodal_box_keeps_moving(occlusion_scene):
    s = occlusion_scene
    vis = np.array(
        [next((r["visibility"] for r in recs if r["id"] == 1), np.nan) for recs in s.records]
    )
    hidden = np.flatnonzero(vis == 0)
    assert hidden.size >= 4, "the object must be fully invisible for a stretch of frames"
    assert np.all(np.diff(hidden) == 1), "one contiguous stretch"
    xs = [next(r["amodal"][0] for r in s.records[t] if r["id"] == 1) for t in hidden]
    assert np.all(np.diff(xs) > 0), "amodal box keeps moving while hidden"
    assert all(next(r for r in s.records[t] if r["id"] == 1)["occluded"] for t in hidden)
    before = s.records[hidden[0] - 1]
    assert next(r for r in before if r["id"] == 1)["visibility"] > 0
    types = [(e["frame"], e["type"]) for e in s.events if e["object_id"] == 1]
    assert (hidden[0], "occlusion-start") in types and (hidden[-1] + 1, "occlusion-end") in types


def test_sudden_change_events_where_scenario_puts_them():
    n = 90
    s = make_scene("sudden-change", frames=n, seed=0)
    sudden = {(e["object_id"], e["type"]): e["frame"] for e in s.sudden_events}
    assert sudden[(1, "stop")] == n // 3 + 1
    assert sudden[(2, "direction-change")] == n // 2 + 1
    # the car really stops there; the person really reverses
    x1 = [next(r["amodal"][0] for r in s.records[t] if r["id"] == 1) for t in range(n)]
    assert x1[n // 3 + 1] == x1[n - 1] and x1[n // 3] > x1[n // 3 - 1]
    st = [next(r["state"] for r in s.records[t] if r["id"] == 1) for t in (n // 3, n // 3 + 1)]
    assert st == ["moving", "stopped"]


def test_stop_go_states_and_events():
    n = 120
    s = make_scene("stop-go", frames=n, seed=0)
    states = [next((r["state"] for r in recs if r["id"] == 1), None) for recs in s.records]
    stop, start = n // 3 + 1, n // 3 + 1 + n // 4
    assert states[stop - 1] == "moving" and states[stop] == "stopped"
    assert states[start - 1] == "stopped" and states[start] == "moving"
    assert [(e["type"], e["frame"]) for e in s.sudden_events] == [("stop", stop), ("start", start)]


def test_appear_objects_enter_later():
    s = make_scene("appear", frames=120, seed=0)
    first = {}
    for t, recs in enumerate(s.records):
        for r in recs:
            first.setdefault(r["id"], t)
    assert first[1] == 0 and first[2] >= 30 and first[3] >= 60


def test_overlap_partial_occlusion():
    s = make_scene("overlap", frames=100, seed=0)
    far = [next((r for r in recs if r["id"] == 2), None) for recs in s.records]
    occl = [r["visibility"] for r in far if r and r["occluded"]]
    assert occl and min(occl) < 0.9  # the nearer person covers part of the farther one


def test_illumination_and_noise():
    s = make_scene("illumination", frames=50, seed=0)
    m0, m1 = s.render(0)[0].mean(), s.render(49)[0].mean()
    assert m1 / m0 == pytest.approx(1.25 / 0.75, rel=0.08)
    quiet = make_scene("single", frames=3, seed=0, noise=0)
    noisy = make_scene("single", frames=3, seed=0, noise=10)
    diff = noisy.render(1)[0].astype(float) - quiet.render(1)[0].astype(float)
    assert 8 < diff.std() < 12


def test_random_motion_distractors_jitter():
    s = make_scene("random-motion", frames=40, seed=0)
    d = [o for o in s.objects if o.kind == "distractor"]
    assert len(d) == 3
    for o in d:
        xs = np.array([next(r["amodal"][0] for r in recs if r["id"] == o.id) for recs in s.records])
        assert np.abs(xs - o.pos[0]).max() <= o.jitter
        assert len(np.unique(xs)) > 2
        assert all(
            next(r["state"] for r in recs if r["id"] == o.id) == "random" for recs in s.records
        )


def test_depth_conventions():
    k = make_scene("occlusion", frames=60, seed=0, depth_mode="kinect")
    ir = make_scene("occlusion", frames=60, seed=0, depth_mode="ir")
    _, dk, inst = k.render(10)
    _, di, _ = ir.render(10)
    np.testing.assert_array_equal(di, 255 - dk)
    px = k.cfg.pillar[0]
    # the pillar is the nearest thing: smallest Kinect depth
    assert dk[:, px + 1].max() < dk[inst == 1].min() < dk[0, 0]


def test_composable():
    s = make_scene("occlusion+noise", frames=30, seed=1)
    assert s.cfg.pillar is not None and s.cfg.noise == 10.0


@pytest.mark.parametrize(
    "kw",
    [
        {"scenario": "nope"},
        {"size": (-3, 40)},
        {"frames": 0},
        {"fps": 0},
        {"noise": -1},
        {"depth_mode": "x"},
        {"scenario": ""},
    ],
)
def test_bad_parameters(kw):
    with pytest.raises(ParameterError):
        make_scene(**kw)


def test_pan_moves_the_view_and_its_ground_truth_with_it():
    """``pan``: the camera pans and zooms; the walker's amodal box is in the view's pixels (the
    scene's box mapped by :meth:`Scene.view`), and the background itself moves."""
    s = make_scene("single+pan", frames=90, seed=0)
    still = make_scene("single", frames=90, seed=0)
    m = s.view(45)
    assert m[0, 0] == pytest.approx(1.35, abs=0.01) and abs(m[0, 2] - s.view(0)[0, 2]) > 20
    x, y, w, h = still.records[45][0]["amodal"]
    assert s.records[45][0]["amodal"] == pytest.approx(
        [m[0, 0] * x + m[0, 2], m[1, 1] * y + m[1, 2], m[0, 0] * w, m[1, 1] * h]
    )
    a, b = s.render(0)[0], s.render(89)[0]
    assert np.abs(a.astype(int) - b.astype(int)).mean() > 10  # the whole background moved
