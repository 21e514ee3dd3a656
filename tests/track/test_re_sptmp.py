import json

import numpy as np
import pytest

from granvid.errors import ParameterError
from granvid.metrics.segmentation import pixel_prf
from granvid.synth import make_scene
from granvid.track import RESpTmpTracker
from granvid.types import Box, Frame, TrackState
from tests.conftest import data_path


def _run_single(seed, config=None):
    s = make_scene("single", frames=150, seed=seed)
    tr = RESpTmpTracker(config)
    ious, prf = [], []
    for t in range(150):
        rgb, _, inst = s.render(t)
        rec = next(r for r in s.records[t] if r["id"] == 1) if s.records[t] else None
        f = Frame(t, t / 15, rgb)
        if t == 0:
            tr.init(f, Box(*rec["visible"]))
            continue
        tk = tr.update(f)
        assert np.all(tk.approx.lower <= tk.approx.upper)
        if rec is not None and rec["visibility"] > 0.99:
            ious.append(tk.box.iou(Box(*rec["visible"])))
            prf.append(pixel_prf(tk.approx.upper, inst == 1))
    return np.array(ious), np.nanmean(np.array(prf), axis=0)


@pytest.mark.parametrize("seed", [0, 1])
def test_follows_the_synthetic_walker(seed):
    # issue 4's goal, the book's Table 2.1 level: IoU >= 0.7 on every frame and pixel P, R, F
    # >= 0.85 (measured, seeds 0 / 1: min IoU 0.78 / 0.75, P 0.99, R 0.95 / 0.92, F 0.97 /
    # 0.95; seed 2 min IoU 0.702; seeds 3, 5, 6 fall short of the box part, ch2.md)
    ious, (p, r, f) = _run_single(seed)
    assert ious.min() >= 0.7
    assert min(p, r, f) >= 0.85


@pytest.mark.slow
def test_reconstruction_reaches_table_2_1_on_every_seed():
    # pixel P, R, F >= 0.85 on seeds 0-6 (measured R 0.86-0.96, P >= 0.97); without the
    # granule fill of the other-side parts the recall is 0.69-0.91
    from granvid.track.re_sptmp import RESpTmpConfig

    for seed in range(7):
        _, prf = _run_single(seed)
        assert min(prf) >= 0.85, (seed, prf)
    _, (_, r, _) = _run_single(5, RESpTmpConfig(part_fill=0.0))
    assert r < 0.8  # measured 0.69


def test_the_head_needs_the_other_gray_side():
    # without the moving parts of the other side of the threshold (parts="none") the
    # skin-coloured head is never object: the box's top sits below it (measured min IoU 0.59,
    # R 0.83 on seed 0)
    from granvid.track.re_sptmp import RESpTmpConfig

    ious, (_, r, _) = _run_single(0, RESpTmpConfig(parts="none"))
    assert ious.min() < 0.65 and r < 0.85


def test_background_test_removes_the_trail():
    # step 3 with the long-horizon background: TPE's trail (where the walker was a frame ago)
    # is no longer object, so the reconstruction's precision rises from the literal step's
    from granvid.track.re_sptmp import RESpTmpConfig

    literal = RESpTmpConfig(temporal="tpe", search_from="trimmed", step_min=2.0)
    _, (p_tpe, _, _) = _run_single(0, literal)
    _, (p_bg, _, _) = _run_single(0)
    assert p_tpe < 0.8 < 0.95 < p_bg


@pytest.mark.slow
def test_never_loses_the_target_on_crossing():
    from granvid.io import open_source
    from granvid.io.groundtruth import read_otb
    from granvid.metrics.tracking import otb_ope

    seq = data_path("otb", "data", "Crossing")
    gt1 = read_otb(seq / "groundtruth_rect.txt")
    tr = RESpTmpTracker()
    boxes = []
    for f in open_source(seq):
        t = tr.init(f, Box(*(gt1[0] - [1, 1, 0, 0]))) if f.index == 0 else tr.update(f)
        boxes.append(t.box.as_array() + [1, 1, 0, 0])
    r = otb_ope(np.array(boxes), gt1)
    assert r.overlaps.min() > 0  # IoU > 0 on every frame
    assert r.precision_20 > 0.9
    # issue 4's goal: at least STRUCK's mean IoU on the sequence (measured 0.687 vs 0.677)
    struck = json.loads(data_path("otb", "results", "OPE", "STRUCK", "Crossing.json").read_text())
    assert r.mean_iou >= otb_ope(np.array(struck[0]["res"], float), gt1).mean_iou


def _passing_behind(config):
    """A dark textured target walking left while a dark textured car (60×24) drives right
    behind it, overlapping its upper half: IoU per frame and how many car pixels the track's
    lower approximation took."""
    rng = np.random.default_rng(1)
    bg = np.clip(rng.normal(150, 4, (120, 200, 3)), 0, 255).astype(np.uint8)
    target = np.clip(rng.normal(50, 12, (36, 14, 3)), 0, 255).astype(np.uint8)
    car = np.clip(rng.normal(45, 12, (24, 60, 3)), 0, 255).astype(np.uint8)
    tr = RESpTmpTracker(config)
    ious, car_pixels = [], 0
    for t in range(40):
        im = bg.copy()
        cx = -60 + 6 * t
        cols = np.arange(cx, cx + 60)
        ok = (cols >= 0) & (cols < 200)
        im[40:64, cols[ok]] = car[:, ok]
        tx = int(round(100 - 1.5 * t))
        im[50:86, tx : tx + 14] = target
        gt = Box(tx, 50, 14, 36)
        tk = tr.init(Frame(t, t / 15, im), gt) if t == 0 else tr.update(Frame(t, t / 15, im))
        ious.append(tk.box.iou(gt))
        on_car = np.zeros(im.shape[:2], bool)
        on_car[40:64, cols[ok]] = True
        on_car[50:86, tx : tx + 14] = False
        car_pixels += int((tk.approx.lower & on_car).sum())
    return np.array(ious), car_pixels


def test_motion_test_keeps_a_passing_object_out():
    # step 5's flow test (motion="flow"): the car moving the other way behind the target is
    # not object; without it (the book's step) the car's pixels pass every other test
    from granvid.track.re_sptmp import RESpTmpConfig

    iou_flow, car_flow = _passing_behind(RESpTmpConfig())
    iou_none, car_none = _passing_behind(RESpTmpConfig(motion="none"))
    assert iou_flow.mean() > 0.75 and iou_none.mean() < 0.5  # measured 0.80 and 0.43
    assert car_flow < 0.1 * car_none  # measured 661 vs 11837 pixels over 40 frames


def test_bad_input():
    img = np.zeros((40, 50, 3), np.uint8)
    tr = RESpTmpTracker()
    with pytest.raises(ParameterError, match="init"):
        tr.update(img)
    with pytest.raises(ParameterError, match="positive size"):
        tr.init(img, (5, 5, 0, 10))
    with pytest.raises(ParameterError, match="outside"):
        tr.init(img, (100, 100, 10, 10))
    with pytest.raises(ParameterError, match="RGB"):
        tr.init(np.zeros((40, 50), np.uint8), (5, 5, 10, 10))
    tr.init(img, (5, 5, 10, 10))
    with pytest.raises(ParameterError, match="size changed"):
        tr.update(np.zeros((41, 50, 3), np.uint8))
    from granvid.track.re_sptmp import RESpTmpConfig

    for bad, msg in (
        ({"temporal": "x"}, "temporal"),
        ({"search_from": "x"}, "search_from"),
        ({"bg_freeze": 0.5}, "bg_freeze"),
        ({"unseen": "x"}, "unseen"),
        ({"motion": "x"}, "motion"),
        ({"flow_tol": 0}, "flow_tol"),
        ({"flow_margin": -1}, "flow_margin"),
        ({"parts": "x"}, "parts"),
        ({"part_fill": 1.5}, "part_fill"),
    ):
        with pytest.raises(ParameterError, match=msg):
            RESpTmpTracker(RESpTmpConfig(**bad))


def test_lost_when_nothing_is_found():
    img = np.full((40, 50, 3), 100, np.uint8)
    img[10:20, 10:20] = 200
    tr = RESpTmpTracker()
    tr.init(img, (10, 10, 10, 10))
    blank = np.full((40, 50, 3), 100, np.uint8)  # the object vanished
    states = [tr.update(blank).state for _ in range(12)]
    assert states[-1] == TrackState.LOST


def test_literal_steps_flood_the_search_box():
    # the book's steps as printed (RESpTmpConfig.literal): step 6 takes the background of the
    # target's gray side into the object and the box swells (measured P 0.06, mean IoU 0.09)
    from granvid.track.re_sptmp import RESpTmpConfig

    ious, (p, r, _) = _run_single(0, RESpTmpConfig.literal())
    assert p < 0.2 and r > 0.8 and ious.mean() < 0.2


def test_a_reused_frame_buffer_gives_the_same_track():
    # cameras and decoders often fill one buffer per frame: the tracker keeps its own copy of
    # what it needs from the previous frame (the flow test compares two frames)
    s = make_scene("single", frames=20, seed=0)
    frames = [s.render(t)[0] for t in range(20)]
    box = Box(*s.records[0][0]["visible"])
    fresh, reused = RESpTmpTracker(), RESpTmpTracker()
    buf = np.empty_like(frames[0])
    for t, img in enumerate(frames):
        buf[...] = img
        if t == 0:
            fresh.init(img.copy(), box)
            reused.init(buf, box)
            continue
        a, b = fresh.update(img.copy()), reused.update(buf)
        assert a.box == b.box


def _resptmp_run(scenario, n):
    from granvid.track.registry import make_tracker

    s = make_scene(scenario, frames=n, seed=1)
    k = next(i for i, r in enumerate(s.records) if r and r[0]["visibility"] >= 0.9)
    tr = make_tracker("re-sptmp", init=Box(*s.records[k][0]["visible"]))
    return s, [(t, tr.update(Frame(t, t / 15, s.render(t)[0]))[0]) for t in range(k, n)]


def test_a_target_that_leaves_is_lost_and_its_box_stays_in_the_frame():
    """The walker of ``single`` walks out on the right at frame ~156: the track is reported
    ``lost`` from then on, its box held inside the frame where he was last seen (it used to be
    extrapolated to y = −400 and beyond)."""
    s, run = _resptmp_run("single", 200)
    for t, tk in run:
        x0, y0, x1, y1 = tk.box.as_xyxy()
        assert 0 <= x0 < x1 <= 320 and 0 <= y0 < y1 <= 240, (t, tk.box)
    gone = [tk.state for t, tk in run if not s.records[t]]
    assert gone and all(st == TrackState.LOST for st in gone[1:])
    assert len({tk.box for t, tk in run if not s.records[t]}) <= 2  # held, not extrapolated


def test_no_motion_test_while_lost(monkeypatch):
    """While lost the target's motion is unknown (its held box's median flow is the
    background's): the flow test is skipped, the frame still kept for the next flow — the
    widened search box's flow cost 4× the rest of the frame. The walker of ``single`` leaves at
    frame ~117 of 150."""
    s = make_scene("single", frames=150, seed=0)
    tr = RESpTmpTracker()
    calls = []
    flow = tr._flow_agree
    monkeypatch.setattr(tr, "_flow_agree", lambda img, box: calls.append(1) or flow(img, box))
    tr.init(Frame(100, 100 / 15, s.render(100)[0]), Box(*s.records[100][0]["visible"]))
    states = []
    for t in range(101, 150):
        n = len(calls)
        k = tr.update(Frame(t, t / 15, s.render(t)[0]))
        states.append((k.state, len(calls) - n))
    lost = [c for st, c in states if st == TrackState.LOST]
    seen = [c for st, c in states if st == TrackState.MOVING]
    assert len(lost) >= 20 and seen and all(c == 1 for c in seen)
    assert sum(lost) <= 1  # the frame that finds it lost still ran the test


def test_a_lost_target_is_reacquired_when_it_shows_again():
    """Behind ``occlusion``'s pillar the walker is mostly hidden for longer than ``max_lost``
    frames (frames 52-62 at seed 1): lost, then found again (moving, on him) once he steps
    out."""
    s, run = _resptmp_run("occlusion", 150)
    states = {t: tk.state for t, tk in run}
    low = [t for t, _ in run if s.records[t] and s.records[t][0]["visibility"] < 0.4]
    hidden = [t for k, t in enumerate(low) if t - k == low[0]]  # behind the pillar (first run)
    assert len(hidden) > 10  # longer than max_lost
    assert any(states[t] == TrackState.LOST for t in hidden)
    after = [(t, tk) for t, tk in run if t > hidden[-1] + 5 and s.records[t]]
    ok = [tk.state == TrackState.MOVING and tk.box.iou(Box(*s.records[t][0]["amodal"])) >= 0.5
          for t, tk in after]  # fmt: skip
    assert np.mean(ok) >= 0.8
