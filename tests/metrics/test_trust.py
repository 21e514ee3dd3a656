import numpy as np
import pytest

from granvid.errors import ParameterError
from granvid.metrics.trust import (
    b_index,
    ed_index,
    f_index,
    k_index,
    region_pixels,
)
from granvid.synth import make_scene
from granvid.types import Box


def test_k_f_b_by_hand():
    model = np.array([[10, 10, 10], [10, 10, 10], [200, 0, 0]], float)
    same = model.copy()
    assert k_index(model, same) == 1.0
    assert f_index(model, same) == 0.0
    assert b_index(model, same) == pytest.approx(0.0, abs=1e-12)
    # region: one model colour and one unseen colour (30 away from the nearest model colour)
    roi = np.array([[10, 10, 10], [10, 10, 40]], float)
    # U = 3 model + 2 region elements; the grey granule is on both sides (2 + 1 elements), the
    # red one only in the model, the blue-grey one only in the region
    assert k_index(model, roi) == pytest.approx(3 / 5)
    # the reading before put every model pixel in the positive region
    assert k_index(model, roi, positive="model", granules="grid") == pytest.approx(4 / 5)
    assert f_index(model, roi) == pytest.approx((0 + 30) / 2)
    assert 0 < b_index(model, roi) <= 1


def test_k_index_is_zero_on_disjoint_colours_and_uses_eq_3_5_granules():
    rng = np.random.default_rng(0)
    model = rng.integers(0, 100, (200, 3)).astype(float)
    other = rng.integers(150, 256, (300, 3)).astype(float)
    assert k_index(model, other) == 0.0  # nothing of the region is explained by the model
    assert k_index(model, other, positive="model") == pytest.approx(200 / 500)  # the old floor
    # Eq. 3.5 granules follow the colours: 12 and 16 are one granule (within 5 of the seed 12),
    # while the fixed 8-wide grid splits them (bins 1 and 2)
    m, r = np.array([[12.0, 0, 0]]), np.array([[16.0, 0, 0]])
    assert k_index(m, r) == 1.0 and k_index(m, r, granules="grid") == 0.0
    with pytest.raises(ParameterError):
        k_index(m, r, positive="both")


def test_indices_rank_a_good_region_above_a_bad_one():
    s = make_scene("single", frames=40, seed=0)
    prev, _, inst_prev = s.render(29)
    cur, _, inst = s.render(30)
    model = region_pixels(prev, inst_prev == 1)
    good = region_pixels(cur, inst == 1)
    box = Box(*s.records[30][0]["visible"])
    bad = region_pixels(cur, Box(box.x - 40, box.y, box.w, box.h))  # beside the walker
    assert k_index(model, good) > k_index(model, bad)
    assert f_index(model, good) < f_index(model, bad)
    assert b_index(model, good) < b_index(model, bad)


def test_ed_index_conventions_mirror_and_rank():
    k = make_scene("occlusion", frames=30, seed=0, depth_mode="kinect")
    ir = make_scene("occlusion", frames=30, seed=0, depth_mode="ir")
    _, dk, inst = k.render(10)
    _, di, _ = ir.render(10)
    good = inst == 1
    shifted = np.roll(good, 6, axis=1)
    e_k = ed_index(dk, good, convention="kinect")
    e_ir = ed_index(di, good, convention="ir")
    assert e_k == pytest.approx(e_ir)  # IR = 255 − Kinect: mirrored comparisons, same score
    assert e_k < ed_index(dk, shifted, convention="kinect")
    with pytest.raises(ParameterError):
        ed_index(dk, np.zeros_like(good))
    with pytest.raises(ParameterError):
        ed_index(dk, good, convention="sonar")


def test_ed_index_by_hand():
    d = np.full((5, 5), 100.0)
    d[1:4, 1:4] = 50.0  # a near square (Kinect: smaller = nearer)
    fs = np.zeros((5, 5), bool)
    fs[1:4, 1:4] = True
    # exact segment: no pixel of FS is farther than an edge pixel, none outside is as near
    assert ed_index(d, fs, window=3) == 0.0
    grown = np.zeros((5, 5), bool)
    grown[1:4, 1:5] = True  # includes a far column
    assert ed_index(d, grown, window=3) > 0


def test_bad_input():
    with pytest.raises(ParameterError):
        k_index(np.zeros((0, 3)), np.zeros((2, 3)))
    with pytest.raises(ParameterError):
        f_index(np.zeros((2, 3)), np.zeros((2, 2)))
    with pytest.raises(ParameterError):
        region_pixels(np.zeros((4, 4, 3)), np.zeros((3, 3), bool))


def test_aleph_i_prefers_the_moving_region():
    from granvid.metrics.trust import aleph_i_index

    for scene in ("single", "noise"):
        s = make_scene(scene, frames=150, seed=0)
        frames = [s.render(t)[0] for t in range(54, 61)]
        inst = s.render(60)[2]
        good = inst == 1
        wrong = np.zeros_like(good)
        wrong[10:60, 200:240] = True  # static background
        shifted = np.roll(good, 40, axis=1)
        a_good = aleph_i_index(frames, good)
        assert a_good < aleph_i_index(frames, wrong)
        assert a_good < aleph_i_index(frames, shifted)
        # one value per granule (SPEC to the letter): right on the clean scene, wrong where
        # sensor noise makes many small background granules (measured 0.40 against 0.13)
        per_granule = aleph_i_index(frames, good, weight="granules")
        if scene == "single":
            assert per_granule < aleph_i_index(frames, wrong, weight="granules")
        else:
            assert per_granule > aleph_i_index(frames, wrong, weight="granules")
    with pytest.raises(ParameterError):
        aleph_i_index(frames[-1:], good)
    with pytest.raises(ParameterError, match="weight"):
        aleph_i_index(frames, good, weight="area")


def test_8bit_fast_paths_equal_the_general_definitions():
    # f: brute-force nearest model colour; b: the same colours shifted off whole numbers take
    # the general (np.histogram, k-d tree) path, and a common shift changes neither index
    rng = np.random.default_rng(3)
    for hi in (4, 40, 256):
        m = rng.integers(0, hi, (300, 3)).astype(np.uint8)
        r = rng.integers(0, hi, (250, 3)).astype(np.uint8)
        brute = np.sqrt(((r[:, None, :].astype(float) - m[None].astype(float)) ** 2).sum(2))
        assert f_index(m, r) == pytest.approx(brute.min(axis=1).mean(), abs=1e-12)
        assert f_index(m, r) == pytest.approx(f_index(m + 0.25, r + 0.25), abs=1e-9)
        assert b_index(m, r) == pytest.approx(b_index(m + 0.25, r + 0.25), abs=1e-12)


def test_scorer_keeps_its_own_copy_of_a_reused_frame_buffer():
    from granvid.metrics.trust import TrustScorer

    rng = np.random.default_rng(6)
    frames = rng.integers(0, 256, (3, 40, 50, 3), dtype=np.uint8)
    boxes = {1: Box(5, 5, 20, 20)}
    fresh, reused = TrustScorer(), TrustScorer()
    buf = np.empty_like(frames[0])
    for f in frames:
        buf[...] = f
        assert fresh.update(f.copy(), boxes) == reused.update(buf, boxes)


def test_support_index_puts_a_box_left_on_the_background_last():
    """s (not the book's): the share of the box the granular foreground finds moving. A box on
    the walker keeps s high; the same box left where the walker was is flagged."""
    from granvid.metrics.trust import TrustScorer, support_index

    s = make_scene("single", frames=60, seed=1)
    sc = TrustScorer(support=True)
    stuck = None
    on, off = [], []
    for t in range(40):
        img = s.render(t)[0]
        walker = Box(*s.records[t][0]["visible"]) if s.records[t] else None
        if walker is not None and stuck is None and t >= 20:
            stuck = walker  # a tracker that stops following at frame 20
        boxes = {1: walker} if walker is not None else {}
        if stuck is not None:
            boxes[2] = stuck
        for r in sc.update(img, boxes):
            (on if r["id"] == 1 else off).append((r["s"], r["flagged"]))
    assert on and off
    assert np.mean([v for v, _ in on[-10:]]) > 0.3  # measured 0.73 on the walker, 0 off it
    assert np.mean([v for v, _ in off[-10:]]) < 0.1 and all(f for _, f in off[-10:])
    rows = sc.update(s.render(40)[0], {1: Box(*s.records[40][0]["visible"]), 2: stuck})
    ks = {r["id"]: (r["k"], r["ks"]) for r in rows}
    assert ks[1][1] == ks[1][0] > 0 and ks[2][1] == 0.0  # k gated by the support
    with pytest.raises(ParameterError):
        TrustScorer(support=True, s_min=2)
    with pytest.raises(ParameterError):
        support_index(np.zeros((2, 2, 3)), Box(0, 0, 1, 1))
