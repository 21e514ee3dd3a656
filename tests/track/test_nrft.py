import math
from collections import deque

import cv2
import numpy as np
import pytest

from granvid.errors import ParameterError
from granvid.synth import make_scene
from granvid.track.nrft import NRFTConfig, NRFTTracker, intuitionistic_entropy
from granvid.types import Box, Frame, TrackState


def test_intuitionistic_entropy_range_and_values():
    # EI = (NRE + e^NPE)/(e + 1); NRE = NPE = 0 at RO, NPR ∈ {0, 1}: EI = 1/(e + 1)
    assert intuitionistic_entropy(0.0, 0.0) == pytest.approx(1 / (math.e + 1))
    assert intuitionistic_entropy(1.0, 1.0) == pytest.approx(1 / (math.e + 1))
    # maxima at 1/e: NRE = NPE = 1 -> EI = (1 + e)/(e + 1) = 1
    assert intuitionistic_entropy(1 / math.e, 1 / math.e) == pytest.approx(1.0)
    grid = np.linspace(0, 1, 51)
    vals = [intuitionistic_entropy(a, b) for a in grid for b in grid]
    assert min(vals) >= 1 / (math.e + 1) - 1e-12 and max(vals) <= 1 + 1e-12


def test_filter_finds_the_walker_and_logs_snr():
    from granvid.types import Box

    s = make_scene("single", frames=150, seed=1)
    tr = NRFTTracker()
    for t in range(40):
        tracks = tr.update(Frame(t, t / 15, s.render(t)[0]))
    assert len(tracks) == 1 and tracks[0].state == TrackState.MOVING
    assert tracks[0].box.iou(Box(*s.records[39][0]["amodal"])) > 0.8
    assert {"snr", "T1", "T2", "P", "low", "upp"} <= set(tr.log[-1])
    assert len(tr.filter_maps) == tr.log[-1]["P"]  # one lower/upper pair per c = 1..P
    for low, upp in tr.filter_maps:
        assert np.all(low <= upp)


def _occlusion_run(seed, **config):
    from granvid.metrics.tracking import corner_rmse

    s = make_scene("occlusion", frames=150, seed=seed)
    tr = NRFTTracker(NRFTConfig(**config))
    hidden_states, ids, err = [], set(), []
    for t in range(150):
        tracks = tr.update(Frame(t, t / 15, s.render(t)[0]))
        ids |= {k.id for k in tracks}
        rec = [r for r in s.records[t] if r["id"] == 1]
        if rec and rec[0]["visibility"] == 0:
            hidden_states += [k.state for k in tracks]
            err += [
                corner_rmse(np.array([k.box.as_array()]), np.array([rec[0]["amodal"]]))[0]
                for k in tracks
            ]
    return hidden_states, ids, err


@pytest.mark.slow
def test_total_occlusion():
    for seed in (1, 2, 3, 4):
        states, ids, err = _occlusion_run(seed)
        assert states and all(st == TrackState.OCCLUDED for st in states)
        assert len(ids) == 1  # one identity before, through and after the occlusion
        assert max(err) <= 5.0  # corners within 5 px of the truth while hidden
    # measured: 2.7, 2.7, 2.1, 0.8 px on seeds 1-4 (ch. 4 notes)


def test_step_6_with_the_overlapping_cardinality():
    """Eq. 4.14/4.17: ``RO = 1 − ‖O_m − ℵ‖/‖O_m‖`` counts granules (each pixel once) instead
    of pixels; the tracker still holds the occluded object."""
    from granvid.granules import Granulation
    from granvid.track.nrft.entropy import _overlapping_ro, granule_entropies

    # three crisp granules in a row (4, 4 and 2 pixels); the model holds the first wholly and
    # half of the second
    labels = np.array([[0, 0, 0, 0, 1, 1, 1, 1, 2, 2]], np.int32)
    g = Granulation(labels, 3, np.array([0, 4, 8]))
    mask = np.zeros((1, 10), bool)
    mask[0, :6] = True
    ri = np.arange(10)
    gids, inv, size = np.unique(labels.ravel(), return_inverse=True, return_counts=True)
    inside = np.bincount(inv, mask.ravel(), 3)
    np.testing.assert_allclose(_overlapping_ro(inside, size, g.csr(), gids), [0.5, 0.5, 0.0])
    box = Box(0, 0, 10, 1)
    args = (mask, [mask], ri, inv, size, 10, box, np.zeros((4, 2)), 6)
    px, _ = granule_entropies(*args)
    ov, _ = granule_entropies(*args, cardinality="overlapping", csr=g.csr(), gids=gids)
    assert not np.allclose(px, ov)  # RO 4/6, 2/6, 0 by pixels; 1/2, 1/2, 0 by granules
    # overlapping granules: the first two share two pixels, so the one counted last adds only
    # half of itself: ‖O_m‖ = 1 + 1/2, ‖O_m − ℵ‖ = 1, RO = 1/3 for either
    indptr = np.array([0, 4, 8, 10])
    pixels = np.array([0, 1, 2, 3, 2, 3, 4, 5, 8, 9])
    ro = _overlapping_ro(np.array([4, 2, 0]), np.array([4, 4, 2]), (indptr, pixels), gids)
    np.testing.assert_allclose(ro, [1 / 3, 1 / 3, 0.0])
    for seed in (1, 2):
        states, ids, err = _occlusion_run(seed, cardinality="overlapping")
        assert states and all(st == TrackState.OCCLUDED for st in states) and len(ids) == 1


def test_location_roughness_over_eq_3_5_colour_granules():
    """Eq. 4.13's RÕ over Eq. 3.5's granules: colours within thr_c of a seed are one granule
    wherever they fall, while the fixed grid splits 9 | 11 at its bin edge 10."""
    from granvid.track.nrft.tracker import colour_roughness

    model = np.array([[9, 9, 9]] * 3 + [[200, 0, 0]], np.uint8)
    region = np.array([[11, 11, 11]] * 5, np.uint8)
    assert colour_roughness(model, region, 5.0) == pytest.approx(1 / 4)  # only red is missing
    assert colour_roughness(model, region[:0]) == 1.0 and colour_roughness(model[:0], region) == 0
    states, ids, _ = _occlusion_run(1, colour_granules="eq3.5")
    assert states and all(st == TrackState.OCCLUDED for st in states) and len(ids) == 1


def test_no_motion_no_tracks_and_bad_input():
    tr = NRFTTracker()
    still = np.full((40, 50, 3), 90, np.uint8)
    assert all(tr.update(still) == [] for _ in range(10))
    with pytest.raises(ParameterError):
        tr.update(np.zeros((41, 50, 3), np.uint8))
    with pytest.raises(ParameterError):
        tr.update(np.zeros((40, 50), np.uint8))
    with pytest.raises(ParameterError, match="RGB"):
        tr.update(np.zeros((40, 50, 4), np.uint8))
    # float frames are taken as 8-bit values
    fl = NRFTTracker()
    assert all(fl.update(np.full((40, 50, 3), 90.0)) == [] for _ in range(3))
    with pytest.raises(ParameterError):
        NRFTConfig(P=0)
    with pytest.raises(ParameterError):
        NRFTConfig(complement="maybe")
    with pytest.raises(ParameterError, match="object_map"):
        NRFTConfig(object_map="middle")
    with pytest.raises(ParameterError, match="past"):  # a typo no longer changes the method
        NRFTConfig(past="backgroud")
    with pytest.raises(ParameterError, match="partial"):
        NRFTConfig(partial=0)
    with pytest.raises(ParameterError, match="corners"):
        NRFTConfig(corners=5)
    with pytest.raises(ParameterError, match="border"):
        NRFTConfig(border="some")
    with pytest.raises(ParameterError, match="upper_share"):
        NRFTConfig(upper_share=1.5)
    with pytest.raises(ParameterError, match="accel_min"):
        NRFTConfig(accel_min=0)
    with pytest.raises(ParameterError, match="straight"):
        NRFTConfig(straight=1.0)
    with pytest.raises(ParameterError, match="stack_overlap"):
        NRFTConfig(stack_overlap=0)


def test_stacked_pieces_of_an_upright_body_are_one_object():
    from granvid.track.nrft.tracker import stacked_groups

    # label 1: a jacket, 2: the trousers below it (3 px gap), 3: a head far above (30 px),
    # 4: a neighbour beside the jacket (no shared columns), 0: background
    stats = np.array(
        [
            [0, 0, 0, 0, 0],
            [10, 20, 12, 20, 200],
            [11, 43, 10, 22, 180],
            [12, -20, 8, 8, 50],
            [30, 20, 12, 40, 300],
        ]
    )
    root = stacked_groups(stats, 0.8, 0.3)
    assert root.tolist() == [0, 1, 1, 3, 4]
    assert stacked_groups(stats, 0.8, 0.0).tolist() == [0, 1, 2, 3, 4]  # 3 px > 0 px
    # a wide gap is allowed once the pieces are tall enough: 30 px <= 0.75 x 42 px
    assert stacked_groups(stats, 0.8, 0.75).tolist() == [0, 1, 1, 1, 4]
    # fill_gap: a gap up to fill_gap × the taller piece joins only where ``filled`` says what
    # lies between them is the object's too; it is asked about the rows between the pieces
    # over their shared columns
    asked = []

    def between_jacket_and_trousers(rows, cols):
        asked.append((rows.start, rows.stop, cols.start, cols.stop))
        return rows.start >= 40

    got = stacked_groups(stats, 0.8, 0.0, fill_gap=1.0, filled=between_jacket_and_trousers)
    assert got.tolist() == [0, 1, 1, 3, 4]
    # rows 40-43 over columns 11-21; then the head's 32 px gap to the grown 45 px body
    assert asked == [(40, 43, 11, 21), (-12, 20, 12, 20)]
    always = stacked_groups(stats, 0.8, 0.0, fill_gap=1.0, filled=lambda r, c: True)
    assert always.tolist() == [0, 1, 1, 1, 4]
    never = stacked_groups(stats, 0.8, 0.0, fill_gap=1.0, filled=lambda r, c: False)
    assert never.tolist() == [0, 1, 2, 3, 4]
    asked.clear()  # 3 px > 0.1 × 22 px: beyond fill_gap nothing is asked
    got = stacked_groups(stats, 0.8, 0.0, fill_gap=0.1, filled=between_jacket_and_trousers)
    assert got.tolist() == [0, 1, 2, 3, 4] and asked == []


def _stacked_reference(stats, overlap, gap, fill_gap=0.0, filled=None):
    """The greedy joins of ``stacked_groups`` as its docstring states them, pair by pair."""
    root, box = np.arange(len(stats)), stats[:, :4].astype(float)
    alive = [k for k in range(1, len(stats)) if stats[k, 4] > 0]
    while True:
        pairs = ((i, j) for a, i in enumerate(alive) for j in alive[a + 1 :])
        for i, j in pairs:
            (x1, y1, w1, h1), (x2, y2, w2, h2) = box[i], box[j]
            c0, c1 = max(x1, x2), min(x1 + w1, x2 + w2)
            r0, r1, tall = min(y1 + h1, y2 + h2), max(y1, y2), max(h1, h2)
            if c1 - c0 < overlap * min(w1, w2):
                continue
            if r1 - r0 > gap * tall and (
                filled is None
                or r1 - r0 > fill_gap * tall
                or not filled(slice(int(r0), int(r1)), slice(int(c0), int(c1)))
            ):
                continue
            X, Y = min(x1, x2), min(y1, y2)
            box[i] = (X, Y, max(x1 + w1, x2 + w2) - X, max(y1 + h1, y2 + h2) - Y)
            root[root == j] = i
            alive.remove(j)
            break
        else:
            return root


def test_stacked_groups_join_as_the_greedy_pairwise_rule():
    from granvid.track.nrft.tracker import stacked_groups

    rng = np.random.default_rng(7)
    for _ in range(300):
        n = int(rng.integers(1, 30))
        stats = np.column_stack([rng.integers(0, 200, n), rng.integers(0, 150, n),
                                 rng.integers(1, 30, n), rng.integers(1, 50, n),
                                 rng.integers(0, 3, n) * 50])  # fmt: skip
        stats[0] = 0
        ov, gp, fg = rng.uniform(0.3, 1.0), rng.uniform(0.0, 0.5), rng.uniform(0.0, 1.5)

        def filled(rows, cols):  # some gaps filled, a fixed answer per gap
            return (rows.start * 7 + rows.stop * 3 + cols.start * 5 + cols.stop) % 3 == 0

        want = _stacked_reference(stats, ov, gp)
        assert stacked_groups(stats, ov, gp).tolist() == want.tolist()
        want = _stacked_reference(stats, ov, gp, fg, filled)
        assert stacked_groups(stats, ov, gp, fill_gap=fg, filled=filled).tolist() == want.tolist()


def test_consistent_corners_count():
    # two corners move steadily by 2 px/frame, the other two jitter by ±6 px: |ℵ_V| reached by
    # all four corners is the jittering corners' (3 of 5 shifts match the latest), by two
    # corners the steady ones' (all 5)
    from collections import deque

    from granvid.track.nrft.tracker import _Track

    steady = np.arange(6)[:, None] * 2.0
    jitter = np.array([0, 6, 0, 6, 0, 6], float)[:, None]
    hist = []
    for k in range(6):
        hist.append(
            np.array(
                [
                    [steady[k, 0], 10],  # top-left: steady
                    [20 + steady[k, 0], 10],  # top-right: steady
                    [jitter[k, 0], 40],  # bottom-left: jitters
                    [20 + steady[k, 0] + jitter[k, 0], 40],  # bottom-right: jitters
                ]
            )
        )
    t = _Track(1, None, None)
    t.corners = deque(hist)
    four = NRFTTracker(NRFTConfig())._motion(t, acceleration=False)[1]
    two = NRFTTracker(NRFTConfig(corners=2))._motion(t, acceleration=False)[1]
    assert four == 3 and two == 5


@pytest.mark.slow
def test_a_path_held_by_the_frame_s_edge_is_taken_on_its_free_corners():
    """``straight_on="free"`` (the granular preset): a far car coming in at the top edge —
    its box's top held at y = 0, its bottom moving down 0.5 px a frame, its box sliding ±0.5 px
    sideways — goes somewhere on its free (bottom) corners (net / path 0.73), while its
    centre, which moves at half the speed, reads as a jitter (0.48 < ``straight`` 0.5); away
    from the edge the free path is the centre's."""
    from granvid.track.nrft.motion import free_path, goes_somewhere

    dx = (0, 0.5, 0, -0.5, 0, 0.5, 0.5, 0, -0.5, 0, 0.5, 0, -0.5, -0.5, 0, 0.5, 0)
    held = [Box(60 + d, 0, 16, 6 + 0.5 * k).corners for k, d in enumerate(dx)]
    centre = np.array([(b[0] + b[2]) / 2 for b in held])
    assert not goes_somewhere(centre, 0.5) and goes_somewhere(free_path(held, 320, 240), 0.5)
    away = [Box(60 + d, 50, 16, 6 + 0.5 * k).corners for k, d in enumerate(dx)]
    np.testing.assert_allclose(free_path(away, 320, 240), [(b[0] + b[2]) / 2 for b in away])
    assert NRFTConfig.granular().straight_on == "free" and NRFTConfig().straight_on == "centre"
    with pytest.raises(ParameterError, match="straight_on"):
        NRFTConfig(straight_on="bottom")


def test_a_slow_path_is_confirmed_by_its_trend():
    """``trend``: a far car moving 0.3 px/frame whose box wobbles ±1 px fails ``straight``
    (its net move over 17 frames is under half its path's length, ``v / σ`` however long the
    path) while its slope is many standard errors; a jitter about one place has no trend, and
    a path that stands still none either."""
    from granvid.track.nrft.motion import goes_somewhere, trend_strength

    wob = np.array([0, 1, -1, 1, 0, -1, 1, -1, 0, 1, -1, 0, 1, -1, 1, 0, -1], float)
    k = np.arange(17)
    car = np.stack([100 + wob, 20 + 0.3 * k + wob[::-1]], axis=1)
    assert not goes_somewhere(car, 0.5) and trend_strength(car) >= 6
    jitter = np.stack([100 + 2 * wob, 20 + 2 * wob[::-1]], axis=1)
    assert trend_strength(jitter) < 2
    assert trend_strength(np.zeros((9, 2))) == 0.0
    assert trend_strength(np.stack([k, k], axis=1)) == math.inf
    assert NRFTConfig.granular().trend == 6 and NRFTConfig().trend == 0
    with pytest.raises(ParameterError, match="trend"):
        NRFTConfig(trend=-1)


def test_a_box_coming_in_through_the_edge_grows_in_the_prediction():
    """``edge_hold``: a car coming in at the top (its box's top on y = 0, its bottom moving
    down 1 px a frame) is predicted with its top still on the edge and its bottom 1 px lower;
    coasting, its box stays; going out (its bottom moving up) it slides out whole. Off (the
    default), every box slides."""
    from granvid.track.nrft.tracker import _Track

    def predict(edge_hold, step, state=TrackState.MOVING):
        tr = NRFTTracker(NRFTConfig(edge_hold=edge_hold))
        tr._frames.append(np.zeros((240, 320, 3), np.uint8))
        boxes = [Box(100, 0, 16, 10 + step * k) for k in range(5)]
        t = _Track(1, boxes[-1], None, corners=deque(b.corners for b in boxes), state=state)
        return tr._predict(t, 320, 240).as_array()

    np.testing.assert_allclose(predict(True, 1), [100, 0, 16, 15])
    np.testing.assert_allclose(predict(False, 1), [100, 1, 16, 14])
    np.testing.assert_allclose(predict(True, 1, TrackState.OCCLUDED), [100, 0, 16, 14])
    np.testing.assert_allclose(predict(True, -1), [100, -1, 16, 6])


def test_a_tentative_track_spawned_where_one_ended_takes_its_first_frame():
    """``lineage``: a tentative track that ended at frame 30 (first seen at 12) and a region
    found two frames later in its place: the new tentative track is dated 12, with the first
    box of the one before; a region elsewhere, or four frames later, is new. When the one
    before ended by missing its region twice (a flicker), its path and hits go on in the new
    one (so its ``2P`` life still bounds the lineage); when it ended after its ``2P`` hits (a
    noise mover), they do not. Off, every spawn is dated by itself. "Frames" are frames given:
    every other frame read (``--step 2``), frame 34 is two frames after 30."""
    from granvid.track.nrft.tracker import _Track

    def spawn(lineage, at, frame, missing=2, hits=5, given=None):
        tr = NRFTTracker(NRFTConfig(lineage=lineage))
        tr._frames.append(np.zeros((240, 320, 3), np.uint8))
        old = _Track(7, Box(60, 50, 20, 12), None, born=12, first_box=Box(40, 50, 20, 12))
        old.missing, old.hits = missing, hits
        old.tentative = [(12 + k, Box(40 + 4 * k, 50, 20, 12)) for k in range(hits)]
        tr._gone.append((30, old))
        tr.frame_index = frame
        tr._updates = frame if given is None else given  # by default one frame given per index
        region = np.zeros((240, 320), bool)
        region[50:62, at : at + 20] = True
        tr._spawn(region)
        (t,) = tr._tracks
        return t

    t = spawn(True, 62, 32)
    assert (t.born, t.first_box) == (12, Box(40, 50, 20, 12))
    assert t.hits == 6 and len(t.tentative) == 6  # the flicker's path goes on
    t = spawn(True, 62, 32, missing=0, hits=2 * 4)  # ended after its 2P hits (P = 4)
    assert t.born == 12 and t.hits == 1 and len(t.tentative) == 1
    assert spawn(True, 150, 32).born == 32
    assert spawn(True, 62, 34).born == 34
    assert spawn(True, 62, 34, given=32).born == 12  # --step 2: two frames given after 30
    assert spawn(False, 62, 32).born == 32
    assert NRFTConfig.granular().lineage and not NRFTConfig().lineage


def test_a_colour_change_that_lasts_p_frames_is_the_object_s_new_look():
    """``new_look``: the walker's region, of the model's size and at the prediction, takes
    other colours (step 5's test fails there and at its own box). For ``P`` frames the track
    coasts (an occlusion is suspected); then the region is the object, its model relearnt.
    Without it the track coasts on beside its object."""
    s = make_scene("single", frames=150, seed=1)
    for new_look in (True, False):
        tr = NRFTTracker(NRFTConfig(new_look=new_look))
        for t in range(40):
            tr.update(Frame(t, t / 15, s.render(t)[0]))
        (t,) = [k for k in tr._tracks if k.confirmed]
        img, inst = s.render(40)[0].copy(), s.render(40)[2]
        region = inst == s.records[40][0]["id"]
        img[region] = 255 - img[region]
        seen = Box.from_mask(region)
        tr.frame_index = 40
        tr._frames.append(img)
        states = []
        for _ in range(tr.P + 2):
            t.predicted = seen
            tr._assign(img, t, region)
            states.append(t.state)
        assert states[: tr.P] == [TrackState.OCCLUDED] * tr.P
        if new_look:
            assert states[-1] != TrackState.OCCLUDED and t.box.iou(seen) > 0.9
            assert tr._roughness(img, t, seen) <= tr.config.Th_O
        else:
            assert states[-2:] == [TrackState.OCCLUDED] * 2
    assert NRFTConfig.granular().new_look and not NRFTConfig().new_look


def test_crowd_setting_confirms_pedestrians_on_tud_campus():
    # the measured level (docs/results/ch4.md): the book's defaults confirm no track on
    # TUD-Campus; NRFTConfig.crowd() tracks some pedestrians (MOTA -0.031, IDF1 0.284)
    from granvid.io import open_source
    from granvid.io.groundtruth import read_mot
    from granvid.metrics.mot import MOTAccumulator
    from tests.conftest import data_path

    root = data_path("mot", "TUD-Campus")
    src = open_source(root, height=240)
    gt = read_mot(root / "gt" / "gt.txt", zero_based=True).scaled(*src.scale)
    tr = NRFTTracker(NRFTConfig.crowd())
    acc = MOTAccumulator()
    for f in src:
        ts = tr.update(f)
        ids, boxes = gt.at(f.index + 1)
        acc.update(ids, boxes, [k.id for k in ts], np.array([k.box.as_array() for k in ts]))
    m = acc.summary()
    assert m["IDF1"] > 0.178 and m["MOTA"] > -0.852  # the mog2-norfair baseline's


def _scene_mot(scene, seed, look=None):
    """CLEAR MOT / identity summary of NRFT (defaults) over a 150-frame synthetic scene against
    its amodal boxes (distractors are noise, not objects); ``look(tracks)`` sees every frame."""
    from granvid.metrics.mot import MOTAccumulator

    s = make_scene(scene, frames=150, seed=seed)
    tr = NRFTTracker()
    acc = MOTAccumulator()
    for t in range(150):
        tracks = tr.update(Frame(t, t / 15, s.render(t)[0]))
        if look is not None:
            look(tracks)
        recs = [r for r in s.records[t] if r["kind"] != "distractor"]
        acc.update(
            [r["id"] for r in recs],
            np.array([r["amodal"] for r in recs]).reshape(-1, 4),
            [k.id for k in tracks],
            np.array([k.box.as_array() for k in tracks]).reshape(-1, 4),
        )
    return acc.summary()


def test_crossing_walkers_keep_their_ids():

    entropy = []

    def look(tracks):
        assert all("snr" in k.diagnostics for k in tracks)
        entropy.extend(k.diagnostics for k in tracks if "ei_o" in k.diagnostics)

    m = _scene_mot("overlap", 1, look)
    assert m["IDSW"] == 0 and m["IDF1"] > 0.9 and m["MOTA"] > 0.85
    # step 6 ran while the walkers overlapped, and its values are reported per track
    assert entropy and all(1 / (math.e + 1) - 1e-9 <= d["ei_o"] <= 1 for d in entropy)
    assert all(0 <= d["ei_object"] <= d["ei_granules"] for d in entropy)


def _ids_on(scene, seeds, kinds, config=None):
    """For each seed: {ground-truth id: first frame it is visible (> 0.3)} and, per id, the
    frames and track ids of the confirmed tracks on it (IoU ≥ 0.3); ``kinds`` selects."""
    from granvid.types import iou_matrix

    out = []
    for seed in seeds:
        s = make_scene(scene, frames=150, seed=seed)
        tr = NRFTTracker(config)
        first, hits = {}, {}
        for t in range(150):
            ts = tr.update(Frame(t, t / 15, s.render(t)[0]))
            for r in s.records[t]:
                if r["kind"] not in kinds:
                    continue
                if r["visibility"] > 0.3:
                    first.setdefault(r["id"], t)
                if ts:
                    io = iou_matrix(np.array([r["visible"]]), [k.box.as_array() for k in ts])[0]
                    hits.setdefault(r["id"], []).extend(
                        (t, k.id) for k, v in zip(ts, io) if v >= 0.3
                    )
        out.append((first, hits, tr.P))
    return out


@pytest.mark.slow
def test_jittering_distractors_produce_no_tracks():
    # |ℵ_V| = 1 marks a noise mover: no confirmed track ever sits on a distractor
    for first, hits, _ in _ids_on("random-motion", (0, 1, 2, 3), ("distractor",)):
        assert first and not any(hits.values())


@pytest.mark.slow
def test_late_objects_get_new_ids():
    # measured (docs/results/ch4.md): the car entering at frame 41 is labelled within 1 frame;
    # the walker entering from the left border at frame 77 after 6, 3, 4, 3 frames (P = 7, 4,
    # 4, 4: within P on every seed); counting the corners the frame's edge holds too
    # (border="all") it takes 8, 3, 6, 3 (within P on 2 seeds)
    def within_p(config=None):
        n = 0
        for first, hits, P in _ids_on("appear", (0, 1, 2, 3), ("person", "car"), config):
            ids = {i: {k for _, k in hits.get(i, [])} for i in first}
            assert all(ids.values())  # every object is tracked
            assert ids[2].isdisjoint(ids[1]) and ids[3].isdisjoint(ids[1] | ids[2])  # new ids
            lag = {i: min(t for t, _ in hits[i]) - first[i] for i in (2, 3)}
            assert lag[2] <= P and lag[3] <= 10
            n += lag[3] <= P
        return n

    assert within_p() == 4
    assert within_p(NRFTConfig(border="all")) <= 2


@pytest.mark.slow
def test_granular_preset_rejects_jittering_distractors():
    # NRFTConfig.granular() has no noise window: the straight-path test alone keeps every
    # jittering distractor unconfirmed, seeds 0-3 (its net move goes nowhere)
    config = NRFTConfig.granular()
    for first, hits, _ in _ids_on("random-motion", (0, 1, 2, 3), ("distractor",), config):
        assert first and not any(hits.values())
    without = NRFTConfig.granular(straight=0.0)
    assert any(
        any(h.values()) for _, h, _ in _ids_on("random-motion", (1,), ("distractor",), without)
    )


def test_a_reused_frame_buffer_gives_the_same_tracks():
    # NRFT keeps its last P frames; a camera or decoder filling one buffer must not overwrite
    # them
    s = make_scene("overlap", frames=40, seed=1)
    fresh, reused = NRFTTracker(), NRFTTracker()
    buf, rows = None, 0
    for t in range(40):
        img = s.render(t)[0]
        buf = img.copy() if buf is None else buf
        buf[...] = img
        a = fresh.update(Frame(t, t / 15, img.copy()))
        b = reused.update(Frame(t, t / 15, buf))
        assert [(k.id, k.box) for k in a] == [(k.id, k.box) for k in b]
        rows += len(a)
    assert rows  # the scene's walkers were tracked


def _upper_shares(config, scene="appear", frames=100):
    """Over a synthetic scene, the background share (pixels off the three-point background
    just before the frame) of every granule in the upper but not the lower object map."""
    s = make_scene(scene, frames=150, seed=1)
    tr = NRFTTracker(config)
    shares = []
    for t in range(frames):
        img = s.render(t)[0]
        off = tr._bg.changed(img.reshape(-1, 3)) if tr._bg.bands is not None else None
        tr.update(Frame(t, t / 15, img))
        if off is None or not tr.filter_maps:
            continue
        low, upp = tr.filter_maps[0]
        lab = tr._gran.labels.ravel()
        n = tr._gran.n
        share = np.bincount(lab, weights=off, minlength=n) / np.bincount(lab, minlength=n)
        loose = np.unique(lab[(upp & ~low).ravel()])
        shares.extend(share[loose].tolist())
    return np.array(shares)


def test_upper_map_keeps_granules_mostly_off_the_background():
    # variable precision (upper_share): outside I_c a granule joins U_c only when at least that
    # share of its pixels leave the background's band; the literal Eq. 4.6 (0) also takes
    # granules that a moving object merely crossed
    kept = _upper_shares(NRFTConfig())
    literal = _upper_shares(NRFTConfig(upper_share=0.0))
    assert kept.size and kept.min() >= 0.7
    assert (literal < 0.7).sum() > 0


def test_background_share_kernel_matches_the_band_test():
    from granvid.granules import SpatioColor
    from granvid.granules import _kernels as K
    from granvid.segment.granular import ThreePointModel

    rng = np.random.default_rng(0)
    H, W = 48, 64
    base = rng.integers(60, 200, (H, W, 3), dtype=np.uint8)
    bg = ThreePointModel()
    for _ in range(8):
        noisy = (base + rng.integers(0, 4, base.shape)).astype(np.uint8)
        bg.update(noisy.reshape(-1, 3), np.zeros(H * W, bool))
    img = base.copy()
    img[10:30, 20:50] = 255 - img[10:30, 20:50]  # part of the frame leaves the background
    g = SpatioColor(30)(img)
    lab = g.labels.ravel()
    off = bg.changed(img.reshape(-1, 3))
    ref = np.bincount(lab, weights=off, minlength=g.n) / np.bincount(lab, minlength=g.n)
    want = rng.random(g.n) < 0.5
    share = K.band_share(lab, want, img.reshape(-1, 3), *bg.bands, bg.E, bg.sigma_min)
    assert 0.05 < off.mean() < 0.5 and 0 < ref[want].mean() < 1
    np.testing.assert_array_equal(share[want], ref[want])  # the same float32 test
    assert not share[~want].any()  # only the wanted granules are tested
    # the vectorized form (a channel value at a time, then each pixel's flags ORed) is the
    # per-pixel test of off_band exactly: the model's changed() and every granule's share
    x = img.reshape(-1, 3)
    per_pixel = np.array([K.off_band(x, *bg.bands, i, np.float32(bg.E), np.float32(bg.sigma_min))
                          for i in range(H * W)])  # fmt: skip
    np.testing.assert_array_equal(off, per_pixel)
    flag = np.empty(x.size, np.bool_)
    K.band_flags(x, *bg.bands, bg.E, bg.sigma_min, flag)
    np.testing.assert_array_equal(K.granule_off_share(lab, g.n, flag, 3), ref)


@pytest.mark.parametrize(
    "switch",
    [
        {"overlap": True},
        {"past": "frames"},
        {"complement": "one-minus"},
        {"object_maps": 2},
        {"overlap": True, "cardinality": "overlapping"},
    ],
)
def test_switchable_readings_track_the_walker(switch):
    # the documented alternatives (overlapping granules take the general granule-mean and
    # background-share path) still find and follow a lone walker
    from granvid.types import Box

    s = make_scene("single", frames=150, seed=1)
    tr = NRFTTracker(NRFTConfig(**switch))
    for t in range(40):
        tracks = tr.update(Frame(t, t / 15, s.render(t)[0]))
    assert len(tracks) == 1 and tracks[0].box.iou(Box(*s.records[39][0]["amodal"])) > 0.8


@pytest.mark.slow
def test_objects_that_stop_while_hidden_and_walkers_that_pass_behind():
    # the demo's scene (occlusion + sudden change): a walker passes behind a pillar while other
    # objects stop; measured MOTA 0.803 / 0.808 / 0.743 / 0.832 on seeds 0-3, no identity
    # switch. Before the one-frame stop was undone (and tracks coasted 15 frames, not 20) seed
    # 0's second walker, whose region is missing for one frame just before the pillar, coasted
    # too slowly and ended before it came out: a new id (0.741 / 0.755 / 0.743 / 0.818).
    # A coasting track that never stops loses the objects that stop while hidden (0.53-0.60)
    for seed in (0, 1, 2, 3):
        m = _scene_mot("occlusion+sudden-change", seed)
        assert m["MOTA"] > 0.7 and m["IDSW"] == 0, (seed, m["MOTA"], m["IDSW"])


def _moving_track(tr, x0=40.0, step=2.0, frames=6):
    """A confirmed track that moved ``step`` px/frame to the right for ``frames`` frames."""
    from granvid.track.nrft.tracker import _Track

    tr._frames.append(np.zeros((240, 320, 3), np.uint8))
    t = _Track(1, Box(x0 + step * (frames - 1), 100.0, 20.0, 40.0), None, confirmed=True)
    t.corners = deque(Box(x0 + step * k, 100.0, 20.0, 40.0).corners for k in range(frames))
    return t


def _stop_then_coast(tr, t):
    """Stop ``t`` on frame 10 (predicted 2 px on), coast it on frame 11; returns its state and
    x after the stop and the x predicted for frame 11 before coasting."""
    tr.frame_index = tr._updates = 10  # one frame given per index
    t.predicted = t.box.shifted(2.0, 0.0)
    tr._stop(t, 0.0)
    stopped = (t.state, t.box.x)
    tr.frame_index = tr._updates = 11
    t.predicted = tr._predict(t, 320, 240)
    plain = t.predicted.x
    tr._coast(t)
    return stopped, plain


def test_a_lone_one_frame_stop_before_coasting_is_undone():
    # a moving track that "stops" for one frame and is hidden on the next did not stop: it
    # coasts on at its own speed (2 px/frame), not at the speed its zero step would give
    tr = NRFTTracker()
    t = _moving_track(tr)
    stopped, plain = _stop_then_coast(tr, t)
    assert stopped == (TrackState.STOPPED, 50.0)
    assert plain < 52.0  # the zero step slows the plain prediction down
    assert t.state == TrackState.OCCLUDED and t.box.x == pytest.approx(54.0)
    # a second stop within P frames of the first is not lone: kept as a stop (an object found
    # every other frame would otherwise coast on its double steps)
    t2 = _moving_track(tr)
    t2.last_stop = 8
    _, slow = _stop_then_coast(tr, t2)
    assert t2.box.x == pytest.approx(slow) and slow < 52.0


def test_a_stopped_piece_inside_a_larger_track_ends():
    # a stopped track inside (>= 90 %) a confirmed track at least twice its size is a piece of
    # that object; a hidden (occluded) one there, or one of the same size, is kept
    from granvid.track.nrft.tracker import _Track

    def track(i, box, state):
        return _Track(i, Box(*box), None, confirmed=True, state=state)

    tr = NRFTTracker()
    car = track(1, (100, 50, 60, 30), TrackState.STOPPED)
    wheel = track(2, (130, 70, 10, 8), TrackState.STOPPED)
    hidden = track(3, (110, 55, 10, 10), TrackState.OCCLUDED)
    outside = track(4, (155, 70, 10, 8), TrackState.STOPPED)  # half out of the car's box
    twin = track(5, (102, 52, 58, 28), TrackState.STOPPED)
    tr._tracks = [car, wheel, hidden, outside, twin]
    tr._drop_fragments()
    assert [t.id for t in tr._tracks] == [1, 3, 4, 5]


def test_regions_are_the_object_maps_own_pixels():
    # the object map is grouped by a dilation (join), but each region's box and area are
    # those of its object-map pixels: tight boxes, min_area counted without the dilation
    from granvid.granules import _kernels as K

    omap = np.zeros((30, 40), bool)
    omap[5:10, 5:9] = True  # 20 px
    omap[5:10, 12:14] = True  # 10 px, 3 px away: one group with the first
    omap[20:22, 30:32] = True  # 4 px alone
    grouped = cv2.dilate(omap.astype(np.uint8), np.ones((7, 7), np.uint8))
    n, lab = cv2.connectedComponents(grouped, connectivity=8)
    st = K.masked_label_stats(lab, omap, n)
    assert n == 3 and not lab[~omap].any()
    rows = sorted(st[1:].tolist())
    assert rows == [[5, 5, 9, 5, 30], [30, 20, 2, 2, 4]]


def test_object_map_from_the_granular_segmenter_follows_the_walker():
    """``object_map="granular"``: the object map is the granular segmenter's decision on the
    frame's granules (the whole body, not only its changing edges)."""
    s = make_scene("single", frames=60, seed=1)
    tr = NRFTTracker(NRFTConfig(object_map="granular", join=1, min_area=100))
    for t in range(45):
        tracks = tr.update(Frame(t, t / 15, s.render(t)[0]))
    assert len(tracks) == 1 and tracks[0].box.iou(Box(*s.records[44][0]["amodal"])) > 0.7
    for bad in ({"object_map": "granule"}, {"beta": 0.0}, {"pace": -1.0}):
        with pytest.raises(ParameterError):
            NRFTConfig(**bad)


@pytest.mark.parametrize("drift", [True, False])
def test_a_prediction_that_slid_off_its_object_is_corrected_by_the_region(drift):
    # step 5's colour test fails at a prediction that slid off the walker (a full box width
    # behind him); the region the tracker found is the walker, of the model's size and colours.
    # ``drift`` (default) takes it; the literal step 5 coasts on beside it (occluded)
    s = make_scene("single", frames=150, seed=1)
    tr = NRFTTracker(NRFTConfig(drift=drift))
    for t in range(40):
        tr.update(Frame(t, t / 15, s.render(t)[0]))
    (t,) = [k for k in tr._tracks if k.confirmed]
    img, inst = s.render(40)[0], s.render(40)[2]
    region = inst == s.records[40][0]["id"]
    seen = Box.from_mask(region)
    t.predicted = seen.shifted(-seen.w, 0.0)
    assert tr._roughness(img, t, t.predicted) > tr.config.Th_O  # the slid box fails the test
    tr.frame_index = 40
    tr._frames.append(img)
    tr._assign(img, t, region)
    if drift:
        assert t.state == TrackState.MOVING and t.box.iou(seen) > 0.9
        assert t.diag["drifted"] > tr.config.Th_O >= t.diag["roughness"]
    else:
        assert t.state == TrackState.OCCLUDED and t.box.iou(t.predicted) == pytest.approx(1.0)


@pytest.mark.slow
def test_granular_preset_joins_a_walker_whose_jacket_matches_the_wall():
    # occlusion seed 3: the walker's pink jacket falls in a granule of the grey-brown wall, so
    # the granular segmenter finds his head and trousers apart, 12 px apart; its pixels are off
    # the three-point background, so ``fill_gap`` joins them. Measured MOTA 0.880 with one id
    # (without the fill: -0.009, the amodal box never matched)
    from granvid.metrics.mot import MOTAccumulator

    def run(config):
        s = make_scene("occlusion", frames=150, seed=3)
        tr, acc = NRFTTracker(config), MOTAccumulator()
        for t in range(150):
            tracks = tr.update(Frame(t, t / 15, s.render(t)[0]))
            recs = [r for r in s.records[t] if r["kind"] != "distractor"]
            gt = np.array([r["amodal"] for r in recs]).reshape(-1, 4)
            got = np.array([k.box.as_array() for k in tracks]).reshape(-1, 4)
            acc.update([r["id"] for r in recs], gt, [k.id for k in tracks], got)
        return acc.summary()

    m = run(NRFTConfig.granular())
    assert m["MOTA"] > 0.8 and m["IDSW"] == 0, m
    assert run(NRFTConfig.granular(fill_gap=0.0))["MOTA"] < 0.3


def test_a_place_looks_like_the_model_up_to_the_tracks_own_roughness():
    from granvid.track.nrft.tracker import _Track

    t = _Track(1, Box(10.0, 10.0, 20.0, 40.0), None, confirmed=True)
    own, fixed = NRFTTracker(), NRFTTracker(NRFTConfig(alike="fixed"))
    assert own._alike(t) == fixed._alike(t) == 0.25  # Th_O / 2 with no history
    t.seen_ro.extend([0.9, 0.1, 0.35, 0.2, 0.3, 0.1])  # the last P = 4: up to 0.35
    assert own._alike(t) == pytest.approx(0.35) and fixed._alike(t) == 0.25
    t.seen_ro.extend([0.7, 0.8])
    assert own._alike(t) == pytest.approx(0.5)  # never above Th_O
    with pytest.raises(ParameterError):
        NRFTConfig(alike="book")


@pytest.mark.slow
def test_a_walker_who_stops_in_h264_video_is_stopped_not_coasted(tmp_path):
    # stop-go seed 2 through the project's H.264 writer: the colour test of the walker seen in
    # full reads 0.15-0.4 there (0-0.1 on the rendered frames), so with the fixed Th_O / 2 he
    # coasted on past his stop (MOTA 0.232); judged by his own roughness he stops (0.680)
    from granvid.io import open_source
    from granvid.io.writers import VideoWriter

    s = make_scene("stop-go", frames=150, seed=2)
    w = VideoWriter(tmp_path / "s.mp4", 15.0, (320, 240))
    for t in range(150):
        w.write(s.render(t)[0])
    w.close()
    with open_source(tmp_path / "s.mp4") as src:
        frames = [Frame(f.index, f.timestamp, f.image) for f in src]
    box = [tuple(r[0]["amodal"]) if r else None for r in s.records]
    stand = [t for t in range(1, 150) if box[t] is not None and box[t] == box[t - 1]]
    at = stand[len(stand) // 2]  # the middle of his stop (frames 51-87)
    states = {}
    for alike in ("own", "fixed"):
        tr = NRFTTracker(NRFTConfig(alike=alike))
        for f in frames[: at + 1]:
            tracks = tr.update(f)
        (k,) = tracks
        states[alike] = (k.state, k.box.iou(Box(*s.records[at][0]["amodal"])))
    assert states["own"][0] == TrackState.STOPPED and states["own"][1] > 0.7
    assert states["fixed"][0] == TrackState.OCCLUDED and states["fixed"][1] < 0.3


@pytest.mark.slow
def test_a_stop_needs_the_object_still_off_the_background():
    # sudden-change seed 3 (rendered): a piece of a car whose colour model also covers the road
    # "stopped" where the car had been and stayed as a false track; with ``stop_off`` (the
    # granular preset's 0.3) its place is background again, so it coasts and ends, and the
    # car that really stops in that scene is still stopped (measured MOTA 0.443 -> 0.773)
    s = make_scene("sudden-change", frames=150, seed=3)
    runs = {}
    for off in (0.0, 0.3):
        tr = NRFTTracker(NRFTConfig.granular(stop_off=off))
        ghosts = stopped_on_object = 0
        for t in range(150):
            tracks = tr.update(Frame(t, t / 15, s.render(t)[0]))
            objs = [Box(*r["amodal"]) for r in s.records[t] if r["kind"] != "distractor"]
            for k in tracks:
                if k.state != TrackState.STOPPED:
                    continue
                if max((k.box.iou(o) for o in objs), default=0.0) < 0.1:
                    ghosts += 1
                else:
                    stopped_on_object += 1
        runs[off] = (ghosts, stopped_on_object)
    assert runs[0.0][0] >= 60 and runs[0.3][0] <= 10, runs  # measured 114 and 6
    assert runs[0.3][1] >= 0.9 * runs[0.0][1] > 0, runs  # the car's real stop (77 and 77)
    with pytest.raises(ParameterError, match="stop_off"):
        NRFTConfig(stop_off=1.5)


def test_a_confirmed_track_tells_where_it_was_seen_while_tentative():
    """The first frame NRFT reports a track, its ``tentative`` diagnostic lists the frames
    (from its spawn, its ``first_frame``, on) and boxes where it was seen before, each box the
    walker's; later frames do not repeat it (:func:`granvid.outputs.tracks.tentative_boxes`
    backfills the track file from it)."""
    s = make_scene("single", frames=150, seed=1)
    tr = NRFTTracker(NRFTConfig.granular())
    tr.prime([s.render(t)[0] for t in range(60)])
    firsts, later = {}, []
    for t in range(60):
        for k in tr.update(Frame(t, t / 15, s.render(t)[0])):
            if k.id in firsts:
                later.append("tentative" in k.diagnostics)
            else:
                firsts[k.id] = (t, k)
    assert firsts and not any(later)
    for t, k in firsts.values():
        seen = k.diagnostics["tentative"]
        frames = [f for f, _ in seen]
        assert frames[0] == k.diagnostics["first_frame"] and frames == sorted(frames)
        assert frames[-1] == t and len(frames) >= tr.P  # confirmed after P hits
        for f, box in seen:
            assert box.iou(Box(*s.records[f][0]["amodal"])) > 0.5


def test_a_hidden_track_coasts_along_its_observed_line():
    """``coast_fit``: an occluded track moves by the least-squares slope of its last observed
    centres (here 2 px/frame right, a box that jitters ±1 px down and up), not by Eq. 4.12's
    last corner shifts (a jitter's: 1 px down); when the line disagrees with the last few
    centres (it turned back), by Eq. 4.12 as without the switch."""
    from granvid.track.nrft.motion import coast_velocity
    from granvid.track.nrft.tracker import _Track

    def predict(coast_fit, xs, ys):
        tr = NRFTTracker(NRFTConfig(coast_fit=coast_fit))
        tr._frames.append(np.zeros((240, 320, 3), np.uint8))
        boxes = [Box(x, y, 16, 30) for x, y in zip(xs, ys)]
        t = _Track(1, boxes[-1], None, corners=deque(b.corners for b in boxes[-5:]),
                   state=TrackState.OCCLUDED)  # fmt: skip
        t.seen_at.extend((k, b.x + 8, b.y + 15) for k, b in enumerate(boxes))
        p = tr._predict(t, 320, 240)
        return p.x - t.box.x, p.y - t.box.y

    k = np.arange(16.0)
    ys = 100 + np.where(k % 2, 1.0, -1.0)  # the box's jitter
    ys[-1] = 101
    ys[-2] = 100
    v = coast_velocity(np.c_[k, 20 + 2 * k + 8, ys + 15], recent=5)
    np.testing.assert_allclose(predict(16, 20 + 2 * k, ys), v, atol=1e-9)
    assert abs(v[0] - 2) < 0.05 and abs(v[1]) < 0.1
    assert predict(0, 20 + 2 * k, ys)[1] >= 0.5  # Eq. 4.12: the last shift's 1 px down
    back = 20 + 2 * np.minimum(k, 10) - 2 * np.maximum(k - 10, 0)  # turned back at 10
    assert predict(16, back, ys) == predict(0, back, ys)
    assert NRFTConfig.granular().coast_fit == 16 and NRFTConfig().coast_fit == 0
    with pytest.raises(ParameterError, match="coast_fit"):
        NRFTConfig(coast_fit=-1)
