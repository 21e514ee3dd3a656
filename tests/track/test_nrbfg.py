"""Book ch. 3 (SPEC §3): the rule-base trackers PRB, NGrRB, RU and NRBFG."""

import numpy as np
import pytest

from granvid.errors import ParameterError
from granvid.synth import make_scene
from granvid.track.nrbfg import (
    RuleBase,
    RuleBaseConfig,
    RuleBaseTracker,
    granule_relations,
    label_objects,
)
from granvid.track.nrbfg.rulebase import PIXEL_VALUES
from granvid.types import Frame, iou_matrix

H, W = 60, 80


def _square_scene(t: int, colours=((30, 30, 160), (230, 200, 30))) -> np.ndarray:
    """A 12 × 12 two-coloured square moving right by 3 px/frame over uniform grass."""
    rng = np.random.default_rng(0)
    tex = rng.integers(0, 2, (12, 12))
    sq = np.where(tex[..., None] == 1, np.array(colours[0]), np.array(colours[1]))
    f = np.zeros((H, W, 3), np.uint8)
    f[:] = (40, 140, 40)
    x = 5 + 3 * t
    f[20:32, x : x + 12] = sq
    return f


def test_initial_labelling_eq_3_6_3_7():
    # a bar moving right by 2 px/frame over 3 frames: τ_p = pixels changed against f_{t-p}
    tau = np.zeros((3, 1, 12), bool)
    tau[0, 0, [2, 3, 8, 9]] = True  # against f_{t-1}: the bar's leading and trailing edges
    tau[1, 0, [0, 1, 2, 3, 8, 9]] = True
    tau[2, 0, [0, 1, 2, 3, 4, 5, 8, 9]] = True
    low, upp = label_objects(tau)
    assert np.flatnonzero(low[0]).tolist() == [2, 3, 8, 9]  # changed against every frame
    assert np.flatnonzero(upp[0]).tolist() == [0, 1, 2, 3, 4, 5, 8, 9]  # low ∪ τ_P


@pytest.mark.parametrize("channels", [1, 3])
def test_the_trackers_differences_are_eq_3_6_3_7(channels):
    """The tracker's differences taken together (grey, or RGB with a fourth constant channel)
    give :func:`label_objects`'s ``low`` / ``upp`` of the thresholded differences (L∞ over the
    channels, a non-integer threshold included), ``τ_1`` and their union."""
    import cv2

    from granvid.track.nrbfg import differences

    rng = np.random.default_rng(3)
    P, th = 4, 30.5
    cur = rng.integers(0, 256, (20, 25, channels), dtype=np.uint8)
    prev = np.where(rng.random((P, 20, 25, 1)) < 0.5, cur, rng.integers(0, 256, (P, 20, 25, 1)))
    prev = np.clip(prev.astype(int) + rng.integers(-31, 32, prev.shape) * (prev == cur), 0, 255)
    prev = prev.astype(np.uint8)
    tau = np.abs(cur.astype(int) - prev.astype(int)).max(axis=3) > th
    low, upp = label_objects(tau)
    if channels == 1:
        got = differences(cur[..., 0], list(prev[..., 0]), th)
    else:
        rgba = [cv2.cvtColor(f, cv2.COLOR_RGB2RGBA) for f in (cur, *prev)]
        got = differences(rgba[0], rgba[1:], th)
    assert 0 < low.sum() < upp.sum() < low.size
    for a, b in zip(got, (low, upp, tau[0], tau.any(axis=0))):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(ParameterError, match="previous frame"):
        differences(cur[..., 0], [], th)


def test_granule_relations_be_pb_nb_cc():
    lab = np.repeat(np.array([[0, 0, 0, 0, 1, 1, 2, 2, 3, 3]]), 2, axis=0)
    region = np.zeros_like(lab, bool)
    region[:, 4:6] = True  # granule 1 wholly inside: Be
    region[0, 6] = True  # a quarter of granule 2, touching granule 1's piece: PB
    region[1, 1] = True  # a piece wholly inside granule 0 (1 of its 8 px): CC
    assert granule_relations(lab, 4, region, 0.9, 0.1).tolist() == [3, 2, 1, 0]


def test_book_table_3_1_through_the_rule_base():
    # SPEC §3.2's twelve cases as labelled objects: the rule base's table is the book's
    rows = [
        (0, 0, "Ou", "Ou", "Ou", "B"), (0, 0, "W", "W", "Ou", "B"), (0, 0, "W", "W", "Ou", "O"),
        (1, 0, "W", "W", "W", "B"), (1, 1, "Ou", "Ou", "W", "O"), (1, 1, "W", "Ou", "W", "O"),
        (1, 0, "Ou", "W", "W", "B"), (1, 1, "Ou", "Ou", "Ou", "O"), (1, 1, "Ou", "Ou", "Ou", "B"),
        (0, 1, "W", "Ou", "W", "O"), (1, 1, "W", "W", "Ou", "O"), (1, 1, "W", "W", "W", "O"),
    ]  # fmt: skip
    values = [PIXEL_VALUES[k] for k in "TTVVV"]
    codes = np.array([[values[j].index(v) for j, v in enumerate(r[:5])] for r in rows])
    rb = RuleBase.learn(
        ("T_RGB", "T_D", "RGB_V", "D_V", "Sp_L"), values, codes, [r[5] == "O" for r in rows]
    )
    t = rb.table()
    assert t.n_objects == 12 and t.dependency() == pytest.approx(8 / 12)
    assert set(rb.reducts()) == {
        frozenset({"T_D", "RGB_V", "Sp_L"}),
        frozenset({"T_D", "D_V", "Sp_L"}),
    }
    assert rb.core() == frozenset({"T_D", "Sp_L"})
    # each inconsistent pair is one class, decided by neither (a tie is background), certainty ½
    dec, cer, cov = rb.apply(codes[[1, 7]])
    assert not dec.any() and cer.tolist() == [0.5, 0.5] and cov.all()


@pytest.mark.parametrize("variant", ["prb", "ngrrb"])
def test_rule_base_learnt_on_a_hand_made_scene(variant):
    # the square's colours are in the model, the grass's are not: the rules need RGB_V
    # (ℵRGB) alone to decide; the square is found where it is on every frame after learning
    tr = RuleBaseTracker(RuleBaseConfig(variant=variant, min_area=20))
    boxes = [tr.update(_square_scene(t)) for t in range(14)]
    assert tr.trained_at == 6  # the labelling needs P = 6 earlier frames
    rb = tr.rules
    assert rb.dependency() == 1.0
    colour = "RGB_V" if variant == "prb" else "RGB"
    assert frozenset({colour}) in rb.reducts()
    for t in range(8, 14):  # tracks are given out from their third frame
        assert len(boxes[t]) == 1 and boxes[t][0].box.as_array().tolist() == [5 + 3 * t, 20, 12, 12]
    obj = [r for r in rb.rules() if r.decision == "O"]
    assert obj and all(r.conditions[colour] in ("W", "Be") for r in obj)


def test_gray_and_colour_differences():
    # a red square on green grass: 11 gray levels apart, below th = 20, so the gray difference
    # does not see it; the largest channel difference (160) does
    scene = lambda t: _square_scene(t, ((200, 40, 40), (200, 40, 40)))  # noqa: E731
    got = {}
    for diff in ("gray", "rgb"):
        tr = RuleBaseTracker(RuleBaseConfig(variant="ngrrb", min_area=20, diff=diff))
        for t in range(12):
            got[diff] = tr.update(scene(t))
    assert not got["gray"] and len(got["rgb"]) == 1


@pytest.mark.slow
def test_flow_graph_updates_when_objects_appear():
    # appear, seeds 0-2: objects enter at frames 41 and 77 (a third of them visible); NRBFG's
    # Algorithm 1 updates within 3 frames of each (seed 1: at 39-43 and 76-78), in under 30 %
    # of the frames, where RU relearns on every frame
    for seed in (0, 1, 2):
        s = make_scene("appear", frames=150, seed=seed)
        trs = {v: RuleBaseTracker(RuleBaseConfig(variant=v)) for v in ("nrbfg", "ru")}
        enters: dict[int, int] = {}
        for t in range(100):
            f = Frame(t, t / 15, s.render(t)[0])
            for tr in trs.values():
                tr.update(f)
            for r in s.records[t]:
                if r["visibility"] > 0.3:
                    enters.setdefault(r["id"], t)
        ups = [r["frame"] for r in trs["nrbfg"].log if r.get("updated")]
        late = sorted(t for t in enters.values() if t > 10)
        assert len(late) == 2
        for t0 in late:
            assert any(t0 - 3 <= u <= t0 + 3 for u in ups), (seed, t0, ups)
        assert trs["nrbfg"].updates < 0.3 * trs["ru"].updates
        assert trs["ru"].updates == 100 - 1 - trs["ru"].trained_at


@pytest.mark.slow
def test_flow_graph_updates_when_the_walker_stops_and_starts_and_not_otherwise():
    # stop-go, seeds 0-3: the walker stops at frame 51 and walks on at 88. Algorithm 1 updates
    # at 51 and 89 on every seed, never while he stands (60-85), and on at most 2 of the 11
    # frames he walks steadily before the stop (36-46; seed 3: at 45 and 46, none on the others)
    for seed in (0, 1, 2, 3):
        s = make_scene("stop-go", frames=150, seed=seed)
        tr = RuleBaseTracker(RuleBaseConfig(variant="nrbfg"))
        states = []
        for t in range(150):
            tr.update(Frame(t, t / 15, s.render(t)[0]))
            states.append(s.records[t][0]["state"] if s.records[t] else None)
        assert states[50] == "moving" and states[51] == "stopped" and states[88] == "moving"
        ups = {r["frame"] for r in tr.log if r.get("updated")}
        assert ups & set(range(51, 55)) and ups & set(range(88, 92)), (seed, sorted(ups))
        assert not ups & set(range(60, 86)), (seed, sorted(ups))
        assert len(ups & set(range(36, 47))) <= 2, (seed, sorted(ups))


def test_spatio_temporal_model_region_from_3d_granules():
    # sptmp="granules": the model region is the moving 3-D granules of Eq. 3.2-3.4 (any of the
    # P planes) inside Sp_L; the square's pixels lie in it
    import cv2

    from granvid.granules import SpatioTemporal

    tr = RuleBaseTracker(RuleBaseConfig(variant="nrbfg", min_area=20, sptmp="granules"))
    st = SpatioTemporal(6)
    for t in range(12):
        f = _square_scene(t)
        tr.update(f)
        g = st.update(cv2.cvtColor(f, cv2.COLOR_RGB2GRAY))
    region = tr._history[-1]["sptmp"]
    moving = (g.mean[:, 0] >= g.params["thr_t"])[g.labels].any(axis=0)
    square = np.zeros_like(region)
    square[20:32, 38:50] = True  # the square at frame 11
    assert region.any() and not (region & ~moving).any()
    assert (region & square).sum() == square.sum()
    with pytest.raises(ParameterError, match="sptmp"):
        RuleBaseConfig(sptmp="volume")


@pytest.mark.slow
def test_update_of_ranges_keeps_the_rules_and_relearns_the_models():
    # appear, seed 1 (objects enter at 41 and 77): update="ranges" relearns only the colour
    # model on Algorithm 1's updates, the rules and the training flow graph stay those of the
    # first learning; update="rules" (the default) relearns them too
    s = make_scene("appear", frames=150, seed=1)
    frames = [Frame(t, t / 15, s.render(t)[0]) for t in range(60)]
    kept = {}
    for mode in ("ranges", "rules"):
        tr = RuleBaseTracker(RuleBaseConfig(variant="nrbfg", update=mode))
        first = None
        for f in frames:
            tr.update(f)
            if first is None and tr.rules is not None:
                first = (tr.rules, tr.graph, tr.models.colors)
        assert tr.updates >= 1, mode
        kept[mode] = (tr.rules is first[0], tr.graph is first[1], tr.models.colors is first[2])
    assert kept["ranges"] == (True, True, False)
    assert kept["rules"] == (False, False, False)


def test_flow_graph_of_coded_granules_is_pawlaks_graph_of_their_rows():
    # the tracker sums the branches with numpy; FlowGraph.from_table over the granules' rows
    # (input → sp-tmp → RGB → decision correct / wrong) gives the same graph
    from granvid.rough import FlowGraph
    from granvid.track.nrbfg.rulebase import GRANULE_VALUES

    rng = np.random.default_rng(3)
    codes = rng.integers(0, 4, (500, 2))
    codes[:, 1] = np.minimum(codes[:, 1], 2)  # CC never occurs for RGB here: a missing node
    labels = rng.random(500) < 0.3
    tr = RuleBaseTracker(RuleBaseConfig(variant="nrbfg"))
    tr.rules = RuleBase.learn(("sp-tmp", "RGB"), [GRANULE_VALUES] * 2, codes, labels)
    got = tr._flow_graph(codes, labels)
    dec = tr.rules.apply(codes)[0]
    rows = [[("input", "BO"[int(y)]), ("sp-tmp", GRANULE_VALUES[a]), ("RGB", GRANULE_VALUES[b]),
             ("decision", "correct" if d == y else "wrong")]
            for (a, b), y, d in zip(codes, labels, dec)]  # fmt: skip
    want = FlowGraph.from_table(rows)
    assert [set(x) for x in got.layers] == [set(x) for x in want.layers]
    assert got.flows == want.flows and ("RGB", "CC") not in got.layers[2]


def test_book_table_3_2_through_the_rule_base():
    # SPEC §3.3's twelve granule cases: dependency 10/12 (only the noise pair 8/9), core
    # {sp-tmp, D} (tests/rough), and which classes the rule base covers
    from granvid.track.nrbfg.rulebase import GRANULE_VALUES
    from tests.rough.test_pawlak import TABLE_32

    codes = np.array([[GRANULE_VALUES.index(v) for v in r[:3]] for r in TABLE_32])
    rb = RuleBase.learn(
        ("sp-tmp", "RGB", "D"), [GRANULE_VALUES] * 3, codes, [r[3] == "O" for r in TABLE_32]
    )
    assert rb.dependency() == pytest.approx(10 / 12)  # over the twelve labelled granules
    # the table of distinct cases merges the identical rows 11 and 12: 9 of 11 consistent
    assert rb.table().dependency() == pytest.approx(9 / 11)
    assert rb.core() == frozenset({"sp-tmp", "D"}) and rb.reducts() == [rb.core()]
    assert rb.covered.sum() == 10  # ten distinct classes of 64 (rows 8/9 and 11/12 share one)
    unseen = np.array([[3, 0, 0], [0, 0, 0]])  # CC NB NB is not in the table; NB NB NB is
    assert rb.apply(unseen)[2].tolist() == [False, True]


@pytest.mark.slow
def test_ru_and_nrbfg_agree_where_no_update_is_needed():
    # one walker crossing (single, seeds 0-2): on the frames where NRBFG's flow graph asks for
    # no update, RU's rule base (relearnt every frame) finds the walker's box where NRBFG's
    # does (IoU >= 0.9) on most of them (measured: 0.88, 0.74, 1.00)
    for seed in (0, 1, 2):
        s = make_scene("single", frames=150, seed=seed)
        ru, nb = (RuleBaseTracker(RuleBaseConfig(variant=v)) for v in ("ru", "nrbfg"))
        agree = []
        for t in range(150):
            f = Frame(t, t / 15, s.render(t)[0])
            a, b = ru.update(f), nb.update(f)
            if nb.log[-1].get("updated") != [] or not (a or b):
                continue
            if a and b:
                iou = iou_matrix(
                    np.array([x.box.as_array() for x in a]), np.array([x.box.as_array() for x in b])
                ).max()
                agree.append(iou >= 0.9)
            else:
                agree.append(False)
        assert len(agree) > 80 and np.mean(agree) >= 0.7, (seed, np.mean(agree))


def test_depth_attributes_and_bad_input():
    s = make_scene("appear", frames=20, seed=1)
    rgbd = RuleBaseTracker(RuleBaseConfig(variant="nrbfg"))
    for t in range(20):
        img, depth, _ = s.render(t)
        rgbd.update(Frame(t, t / 15, img, depth=depth))
    assert rgbd.has_depth and rgbd.rules.attributes == ("sp-tmp", "RGB", "D")
    prb = RuleBaseTracker(RuleBaseConfig(variant="prb"))
    for t in range(10):
        img, depth, _ = s.render(t)
        prb.update(img, depth)
    assert prb.rules.attributes == ("T_RGB", "T_D", "RGB_V", "D_V", "Sp_L")
    with pytest.raises(ParameterError, match="depth map with every frame"):
        prb.update(s.render(10)[0])
    with pytest.raises(ParameterError, match="frame size changed"):
        prb.update(np.zeros((10, 10, 3), np.uint8), np.zeros((10, 10), np.uint8))
    with pytest.raises(ParameterError, match="RGB frames"):
        RuleBaseTracker().update(np.zeros((10, 10), np.uint8))
    # nothing moves in the first P frames: no result yet, and a note in the log
    still = RuleBaseTracker()
    for _ in range(9):
        assert still.update(np.full((40, 50, 3), 90, np.uint8)) == []
    assert still.rules is None and "no moving object yet" in still.log[-1]["note"]
    for bad, match in (
        ({"variant": "rbf"}, "variant"),
        ({"P": 0}, "P must be"),
        ({"nb": 0.95}, "nb < be"),
        ({"spread": 0.5}, "spread"),
        ({"min_hits": 0}, "min_hits"),
        ({"diff": "hsv"}, "diff"),
    ):
        with pytest.raises(ParameterError, match=match):
            RuleBaseConfig(**bad)


def test_track_command_with_depth_and_a_too_short_video(tmp_path, capsys):
    import json

    from granvid.cli import main

    make_scene("appear", frames=30, seed=1).write(tmp_path / "s")
    src = str(tmp_path / "s")
    argv = ["track", src, "--method", "nrbfg", "--depth", f"{src}/depth",
            "--gt", f"{src}/gt/gt.txt", "-o", str(tmp_path / "a")]  # fmt: skip
    assert main(argv) == 0
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert summary["method"] == "nrbfg" and summary["config"]["variant"] == "nrbfg"
    assert 0.5 < summary["coverage"] <= 1 and summary["updates"] >= 0 and summary["tracks"] >= 1
    # P = 6 needs 7 frames: a 5-frame video gives no track and says why
    capsys.readouterr()
    short = ["track", src, "--method", "ngrrb", "--frames", "0:5", "-o", str(tmp_path / "b")]
    assert main(short) == 0
    assert "needs at least 7 to label an object" in capsys.readouterr().err
    assert main([*argv[:6], "--stabilize", "-o", str(tmp_path / "c")]) == 2
    assert "--depth and --stabilize" in capsys.readouterr().err  # depth is not registered
