import numpy as np
import pytest

from granvid.errors import ParameterError
from granvid.granules.motion import MotionGranulator, choose_P, displacements


def _square_video(n=10, v=(0, 3), size=(60, 80), side=12):
    """A bright textured square moving by v = (dy, dx) pixels per frame on a flat background."""
    rng = np.random.default_rng(0)
    tex = rng.integers(150, 256, (side, side)).astype(np.float32)
    out = []
    for t in range(n):
        f = np.full(size, 40, np.float32)
        y, x = 20 + v[0] * t, 5 + v[1] * t
        f[y : y + side, x : x + side] = tex
        out.append(f)
    return out


def test_one_moving_square_is_one_motion_granule_with_its_velocity():
    mg = MotionGranulator(P_max=4)
    g = None
    for f in _square_video():
        g = mg.update(f)
    assert g is not None and g.P == 4
    big = int(np.argmax(g.size))  # texture may leave small fragments; the tube is one granule
    assert g.size[big] >= 0.9 * g.size.sum() and np.all(g.count[big] > 0)
    d = displacements(g.centroid[big])
    # every pair's changed region moves right with the square (the centroid of a textured
    # change jitters; the conceptualizer's default reference, the extent, is exact: see
    # tests/concept)
    assert np.all(d[:, 1] > 0) and np.all(np.abs(d[:, 0]) <= 1)
    x0, y0, x1, y1 = g.extents[big]
    assert y0 >= 20 and y1 <= 32 and x1 <= 5 + 3 * 9 + 12
    b = g.boxes()[big]  # the public convention: x, y, w, h
    assert (b.x, b.y, b.x1, b.y1) == (x0, y0, x1, y1)


def test_second_layer_joins_overlapping_pairs_only():
    mg = MotionGranulator(P_max=3, min_size=1)
    tv = np.zeros((3, 20, 20), np.float32)
    tv[0, 2:5, 2:5] = 50  # pair 1 ...
    tv[1, 4:7, 4:7] = 50  # ... overlaps pair 2 at (4, 4)
    tv[2, 15:18, 15:18] = 50  # an unrelated change
    g = mg.granulate(tv, 10.0)
    assert len(g) == 2
    big = int(np.argmax(g.size))
    assert list(g.count[big]) == [9, 9, 0]
    assert np.isnan(g.centroid[big, 2]).all()


def test_first_layer_splits_dissimilar_changes():
    mg = MotionGranulator(P_max=3, min_size=1)
    tv = np.zeros((3, 10, 10), np.float32)
    tv[0, 2:5, 2:5] = 30
    tv[0, 2:5, 5:8] = 90  # adjacent but |90 − 30| > Thr_t
    g = mg.granulate(tv, 20.0)
    assert len(g) == 2


def test_choose_P_stops_when_the_union_stops_growing():
    tau = np.zeros((6, 10, 10), bool)
    tau[0, :, 0:2] = tau[1, :, 2:4] = tau[2, :, 2:4] = True  # pair 3 adds nothing
    assert choose_P(tau) == 2
    tau[2, :, 4:6] = True
    assert choose_P(tau) == 3
    assert choose_P(np.ones((6, 4, 4), bool)) == 2


def test_still_video_and_bad_input():
    mg = MotionGranulator()
    f = np.full((30, 40), 100, np.float32)
    results = [mg.update(f) for _ in range(8)]
    assert results[:3] == [None] * 3
    assert all(len(r) == 0 for r in results[3:])
    with pytest.raises(ParameterError):
        mg.update(np.zeros((31, 40)))
    with pytest.raises(ParameterError):
        MotionGranulator(P_max=2)
    with pytest.raises(ParameterError):
        MotionGranulator(pairs="all")


def test_granule_counts_centroids_and_extents_are_their_pixels():
    # each motion granule's per-slice count, centroid and extent equal those of its pixels
    # (labels, motion_of), on a video with many fragments: three movers and sensor noise
    rng = np.random.default_rng(3)
    mg = MotionGranulator(P_max=5, min_size=1)
    g = None
    for t in range(9):
        f = 40 + rng.normal(0, 6, (60, 90)).astype(np.float32)
        for y, x, v in ((5, 2, 3), (30, 70, -2), (44, 10, 4)):
            f[y : y + 10, x + v * t : x + v * t + 9] = rng.integers(120, 256, (10, 9))
        g = mg.update(np.clip(f, 0, 255))
    assert g is not None and len(g) > 5
    for m in range(len(g)):
        for p in range(g.P):
            lab = g.labels[p]
            ys, xs = np.nonzero((lab >= 0) & (g.motion_of[np.maximum(lab, 0)] == m))
            assert g.count[m, p] == ys.size
            if ys.size:
                np.testing.assert_allclose(g.centroid[m, p], [ys.mean(), xs.mean()])
                assert list(g.slice_extents[m, p]) == [
                    xs.min(),
                    ys.min(),
                    xs.max() + 1,
                    ys.max() + 1,
                ]
            else:
                assert np.isnan(g.centroid[m, p]).all()
        assert g.size[m] == g.count[m].sum()


def test_a_change_over_the_whole_frame_is_one_granule_per_slice():
    # every pixel of every slice joins the granule of its slice's first pixel: the growth's
    # queue fills to its last entry (H·W, one past the pixels) without running over
    mg = MotionGranulator(P_max=3, min_size=1)
    tv = np.full((3, 12, 17), 50, np.float32)
    g = mg.granulate(tv, 5.0)
    assert len(g) == 1  # the three slices share every position: one motion granule
    assert list(g.count[0]) == [12 * 17] * 3
    assert list(g.extents[0]) == [0, 0, 17, 12]
