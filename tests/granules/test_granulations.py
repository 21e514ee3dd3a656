import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granvid.errors import ParameterError
from granvid.granules import (
    Quadtree,
    SpatioColor,
    SpatioTemporal,
    color_granules,
    quadtree_threshold,
    spatio_color,
    temporal_differences,
    windows,
)
from granvid.types import to_gray
from tests.conftest import data_path
from tests.granules.reference import quadtree_ref, spatio_color_ref, volume_ref


@pytest.fixture(scope="module")
def real_frame():
    p = data_path("cdnet_highway_dev", "input", "in000500.jpg")
    return cv2.cvtColor(cv2.imread(str(p)), cv2.COLOR_BGR2RGB)


def test_windows_cover_and_crop():
    g = windows((10, 7), 4, 3)
    assert g.n == 3 * 3
    assert g.labels.min() == 0 and g.labels.max() == 8
    np.testing.assert_array_equal(g.size.reshape(3, 3), [[12, 12, 4], [12, 12, 4], [6, 6, 2]])
    np.testing.assert_array_equal(g.bbox[8], [6, 8, 7, 10])
    np.testing.assert_array_equal(g.boxes()[8], [6, 8, 1, 2])  # x, y, w, h
    img = np.arange(70, dtype=np.uint8).reshape(10, 7)
    gw = windows((10, 7), 4, 3, image=img)
    assert gw.mean[0, 0] == pytest.approx(img[:4, :3].mean())
    with pytest.raises(ParameterError):
        windows((10, 7), 0)


def test_stats_match_numpy(rng):
    img = rng.integers(0, 255, (13, 17, 3)).astype(np.uint8)
    g = spatio_color(img, 40, connectivity=8)
    st_ = g.stats(img)
    for k in range(0, g.n, max(1, g.n // 20)):
        px = img[g.labels == k].astype(float)
        np.testing.assert_allclose(st_.mean[k], px.mean(0), rtol=1e-5)
        np.testing.assert_array_equal(st_.min[k], px.min(0))
        np.testing.assert_array_equal(st_.max[k], px.max(0))
    lo, hi = g.minmax(to_gray(img))
    gray = to_gray(img)
    k = int(np.argmax(g.size))
    assert lo[k] == pytest.approx(gray[g.labels == k].min())
    assert hi[k] == pytest.approx(gray[g.labels == k].max())
    indptr, pixels = g.csr()
    assert sorted(pixels[indptr[k] : indptr[k + 1]]) == sorted(np.flatnonzero(g.labels == k))


def test_granule_means_of_two_frames_and_the_background_in_one_pass(rng):
    from granvid.granules._kernels import mean_labels_tpe

    x, y = (rng.integers(0, 256, (30, 40, 3)).astype(np.uint8) for _ in range(2))
    g = spatio_color(x, 30)
    b = rng.uniform(0, 255, (1200, 3)).astype(np.float32)
    a, c = b + rng.uniform(0, 9, b.shape).astype(np.float32), b - 3
    flat = [v.reshape(-1, 3) for v in (x, y)]
    got = mean_labels_tpe(g.labels.ravel(), g.n, *flat, a, b, c, True)  # 8-bit sums in ints
    assert np.array_equal(got, mean_labels_tpe(g.labels.ravel(), g.n, *flat, a, b, c))
    mu = (a + np.float32(4) * b + c).astype(np.float64)
    for k in range(0, g.n, max(1, g.n // 25)):
        m = g.labels.ravel() == k
        np.testing.assert_array_equal(got[0, k], flat[0][m].mean(0))
        np.testing.assert_array_equal(got[1, k], flat[1][m].mean(0))
        np.testing.assert_allclose(got[2, k], mu[m].sum(0) / (6 * m.sum()), rtol=1e-12)


@settings(max_examples=40, deadline=None)
@given(
    st.integers(2, 12),
    st.integers(2, 12),
    st.sampled_from([1, 2, 3]),
    st.integers(0, 2**31 - 1),
    st.sampled_from([5.0, 30.0, 90.0]),
)
def test_quadtree_matches_reference_and_split_rule(h, w, mb, seed, thr):
    gray = np.random.default_rng(seed).integers(0, 255, (h, w)).astype(np.float32)
    g = Quadtree(min_block=mb, threshold=thr)(gray)
    leaves = quadtree_ref(gray, thr, mb)
    assert g.n == len(leaves)
    for k, (y0, x0, bh, bw) in enumerate(leaves):
        assert np.all(g.labels[y0 : y0 + bh, x0 : x0 + bw] == k)
        np.testing.assert_array_equal(g.bbox[k], [x0, y0, x0 + bw, y0 + bh])
        blk = gray[y0 : y0 + bh, x0 : x0 + bw]
        # split rule: a leaf is homogeneous or cannot be split further
        assert blk.max() - blk.min() <= thr or (bh < 2 * mb and bw < 2 * mb)
    assert (g.labels >= 0).all()


def test_quadtree_threshold_rules_and_reuse(real_frame):
    gray = to_gray(real_frame)
    q1, q3 = np.percentile(gray, [25, 75])
    assert quadtree_threshold(gray) == pytest.approx((q3 - q1) / 2)
    assert quadtree_threshold(gray, "mid-quartile") == pytest.approx((q1 + q3) / 2)
    g = Quadtree()(gray)
    assert g.params["threshold"] == pytest.approx((q3 - q1) / 2)
    # reuse on a later frame: per-block min/max equal a brute-force computation
    nxt = to_gray(
        cv2.cvtColor(
            cv2.imread(str(data_path("cdnet_highway_dev", "input", "in000510.jpg"))),
            cv2.COLOR_BGR2RGB,
        )
    )
    lo, hi = g.minmax(nxt)
    for k in range(0, g.n, 97):
        x0, y0, x1, y1 = g.bbox[k]
        blk = nxt[y0:y1, x0:x1]
        assert lo[k] == pytest.approx(blk.min()) and hi[k] == pytest.approx(blk.max())
    with pytest.raises(ParameterError):
        Quadtree(rule="median")


@settings(max_examples=40, deadline=None)
@given(
    st.integers(1, 9),
    st.integers(1, 9),
    st.integers(0, 2**31 - 1),
    st.sampled_from([4, 8]),
    st.booleans(),
    st.sampled_from([20.0, 60.0, 120.0, 12.5, 0.5]),
)
def test_spatio_color_matches_reference(h, w, seed, conn, overlap, thr):
    img = np.random.default_rng(seed).integers(0, 255, (h, w, 3)).astype(np.uint8)
    g = spatio_color(img, thr, connectivity=conn, overlap=overlap)
    ref, seeds = spatio_color_ref(img, thr, conn8=conn == 8, overlap=overlap)
    assert g.n == len(ref)
    np.testing.assert_array_equal(g.seeds, seeds)
    for k in range(g.n):
        assert set(np.flatnonzero(g.granule_mask(k))) == ref[k]
    if not overlap:  # 8-bit RGB is compared in integers, float input in floats: the same
        f = spatio_color(img.astype(np.float32), thr, connectivity=conn)
        np.testing.assert_array_equal(f.labels, g.labels)


@pytest.mark.parametrize("conn", [4, 8])
@pytest.mark.parametrize("thr", [8.0, 30.0, 90.0])
def test_run_fill_is_the_pixel_growth_on_a_real_frame(real_frame, conn, thr):
    # 8-bit RGB is filled run by run, any other input pixel by pixel: on a whole real frame
    # (spirals, holes and concave granules the 9×9 images above cannot have) the two give the
    # same granules, in the same order, from the same seeds
    g = spatio_color(real_frame, thr, connectivity=conn)
    f = spatio_color(real_frame.astype(np.float32), thr, connectivity=conn)
    assert g.n == f.n > 100
    np.testing.assert_array_equal(g.labels, f.labels)
    np.testing.assert_array_equal(g.seeds, f.seeds)


def _connected_within(mask, seed_yx, conn):
    n, lab = cv2.connectedComponents(mask.astype(np.uint8), connectivity=conn)
    return lab[seed_yx] > 0 and np.all(lab[mask] == lab[seed_yx])


@pytest.mark.parametrize("conn", [4, 8])
@pytest.mark.parametrize("overlap", [False, True])
def test_spatio_color_properties_on_real_frame(real_frame, conn, overlap):
    img = real_frame[60:140, 100:220]
    thr = 30
    g = spatio_color(img, thr, connectivity=conn, overlap=overlap)
    assert (g.membership_count() >= 1).all()  # every pixel covered
    if overlap:
        assert (g.membership_count() > 1).any()  # overlaps occur
    else:
        assert g.size.sum() == img.shape[0] * img.shape[1]  # exactly one granule per pixel
    seeds = g.seed_coords
    for k in range(0, g.n, max(1, g.n // 60)):
        m = g.granule_mask(k)
        sy, sx = seeds[k]
        diff = np.abs(img[m].astype(int) - img[sy, sx].astype(int)).max()
        assert diff < thr
        assert _connected_within(m, (sy, sx), conn)


def test_granule_count_falls_as_thr_rises(real_frame):
    counts = [spatio_color(real_frame, t).n for t in (10, 30, 50)]
    assert counts[0] > counts[1] > counts[2]
    qt = [Quadtree(threshold=t)(to_gray(real_frame)).n for t in (10, 30, 50)]
    assert qt[0] > qt[1] > qt[2]


def test_spatio_color_buffers_reused_across_frames(real_frame):
    sc = SpatioColor(30, overlap=True)
    a = sc(real_frame)
    b = sc(real_frame[::-1].copy())
    c = sc(real_frame)
    np.testing.assert_array_equal(a.labels, c.labels)
    np.testing.assert_array_equal(a.pixels, c.pixels)
    assert b.n > 0


@settings(max_examples=30, deadline=None)
@given(
    st.integers(1, 4),
    st.integers(1, 6),
    st.integers(1, 6),
    st.integers(0, 2**31 - 1),
    st.sampled_from([4, 8]),
)
def test_volume_matches_reference(P, h, w, seed, conn):
    vol = np.random.default_rng(seed).integers(0, 40, (P, h, w)).astype(np.float32)
    g = SpatioTemporal(P, connectivity=conn).granulate(vol, 12.0)
    ref = volume_ref(vol, 12.0, conn8=conn == 8)
    np.testing.assert_array_equal(g.labels, ref)


def test_spatio_temporal_stream_and_threshold_rule():
    from granvid.synth import make_scene

    s = make_scene("single", frames=12, seed=0)
    frames = [s.render(t)[0] for t in range(12)]
    stg = SpatioTemporal(P=6, adapt=False)
    outs = [stg.update(f) for f in frames]
    assert all(o is None for o in outs[:6]) and outs[6] is not None
    tau = temporal_differences(frames[6], frames[5::-1])
    assert tau.shape == (6, 240, 320)
    assert stg.thr_t == pytest.approx(0.2 * np.median(tau, axis=0).max())
    g = outs[6]
    assert g.shape == (6, 240, 320) and (g.labels >= 0).all()
    # the moving person yields granules with high τ; the static background a granule with τ≈0
    assert g.mean[:, 0].max() > stg.thr_t and g.mean[g.labels[0, 0, 0], 0] < 1.0


def test_spatio_temporal_adaptation():
    stg = SpatioTemporal(P=1, thr_t=10.0)
    rng = np.random.default_rng(0)
    base = np.zeros((20, 20), np.float32)
    stg.update(base)
    stg.update(base)  # no motion at all: no moving granule -> Thr_t *= 1.5
    assert stg.thr_t == pytest.approx(15.0)
    assert stg.moving_count is None  # baseline restarts after a change
    moved = base.copy()
    moved[rng.random((20, 20)) < 0.3] = 200.0  # scattered changes: many moving granules
    stg.update(moved)
    assert stg.thr_t == pytest.approx(15.0) and stg.moving_count > 2
    stg.update(moved)  # nothing moves now: the moving count swings down -> Thr_t *= 0.5
    assert stg.thr_t == pytest.approx(7.5)
    for _ in range(6):  # repeated halving/raising is bounded to [Thr_0 / 4, 4 Thr_0]
        stg.update(moved)
        stg.update(base)
    assert 2.5 <= stg.thr_t <= 40.0


def test_color_granules():
    vals = np.array([[10, 0], [12, 100], [16, 101], [17, 106], [30, 107], [13, 104]], np.float32)
    cg = color_granules(vals, 5)
    # channel 0: seed 10 -> {10, 12}, seed 16 -> {16, 17}, seed 30 -> {30}
    np.testing.assert_array_equal(cg.bins[:, 0], [0, 0, 1, 1, 2, 0])
    np.testing.assert_array_equal(cg.seeds[0], [10, 16, 30])
    # channel 1: seed 0 -> {0}, seed 100 -> {100, 101, 104}, seed 106 -> {106, 107}
    np.testing.assert_array_equal(cg.bins[:, 1], [0, 1, 1, 2, 2, 1])
    # joint granules (0,0), (0,1), (1,1), (1,2), (2,2); the last pixel (0,1) joins the second
    assert cg.n == 5 and cg.labels[5] == cg.labels[1]
    for c in range(2):
        seeds = cg.seeds[c][cg.bins[:, c]]
        assert np.all((vals[:, c] - seeds >= 0) & (vals[:, c] - seeds <= 5))


def test_spatio_temporal_keeps_its_own_copy_of_a_reused_gray_buffer():
    rng = np.random.default_rng(2)
    frames = rng.uniform(0, 255, (5, 24, 32)).astype(np.float32)
    fresh, reused = SpatioTemporal(P=2, adapt=False), SpatioTemporal(P=2, adapt=False)
    buf = np.empty_like(frames[0])
    for f in frames:
        buf[...] = f
        a, b = fresh.update(f.copy()), reused.update(buf)
        assert (a is None) == (b is None)
        if a is not None:
            np.testing.assert_array_equal(a.labels, b.labels)
