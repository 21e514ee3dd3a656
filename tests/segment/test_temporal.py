import numpy as np
import pytest

from granvid.errors import ParameterError
from granvid.metrics import CDnetAccumulator
from granvid.metrics.segmentation import pixel_prf
from granvid.segment.granular import GranularSegmenter
from granvid.segment.temporal import LDDSegmenter, OpenCVSubtractor, TPESegmenter
from granvid.synth import make_scene
from tests.conftest import data_path


def _rgb(gray):
    return np.repeat(np.asarray(gray, np.uint8)[..., None], 3, axis=2)


def test_tpe_equations():
    tpe = TPESegmenter(3, E=3.0, sigma_min=0.0)
    hist = [10.0, 20.0, 14.0]
    for v in hist:
        tpe.apply(_rgb([[v]]))
    mu, sigma = tpe.model()
    assert mu[0, 0] == pytest.approx((20 + 4 * 14 + 10) / 6)
    assert sigma[0, 0] == pytest.approx(10 / 6)
    fresh = TPESegmenter(3, E=3.0, sigma_min=0.0)
    for v in hist:
        fresh.apply(_rgb([[v]]))
    assert not fresh.apply(_rgb([[19]]))[0, 0]  # |19 − 14.33| = 4.67 ≤ 5
    fresh2 = TPESegmenter(3, E=3.0, sigma_min=0.0)
    for v in hist:
        fresh2.apply(_rgb([[v]]))
    assert fresh2.apply(_rgb([[20]]))[0, 0]  # 5.67 > 5


def test_tpe_sigma_floor_and_book_rule():
    book = TPESegmenter(3, sigma_min=0.0)
    floored = TPESegmenter(3, sigma_min=2.0)
    for _ in range(3):
        book.apply(_rgb([[100]]))
        floored.apply(_rgb([[100]]))
    assert book.apply(_rgb([[101]]))[0, 0]  # σ = 0: any change fires (the book's rule)
    assert not floored.apply(_rgb([[101]]))[0, 0]
    with pytest.raises(ParameterError):
        TPESegmenter(2)


def test_ldd():
    rng = np.random.default_rng(0)
    base = rng.integers(50, 200, (20, 20)).astype(np.uint8)
    ldd = LDDSegmenter(5, 0.05, lag=2)
    assert not ldd.apply(_rgb(base)).any()
    assert not ldd.apply(_rgb(base)).any()
    assert not ldd.apply(_rgb(base)).any()  # identical frames: W = 0 everywhere
    changed = base.copy()
    changed[5:10, 5:10] = 255
    m = ldd.apply(_rgb(changed))
    assert m[7, 7] and not m[18, 18]
    with pytest.raises(ParameterError):
        LDDSegmenter(4)


def test_opencv_wrapper():
    s = make_scene("single", frames=60, seed=0)
    for method in ("mog2", "knn"):
        bs = OpenCVSubtractor(method)
        masks = [bs.apply(s.render(t)[0]) for t in range(41)]
        inst = s.render(40)[2]  # the walker is fully inside the frame here
        assert masks[-1].dtype == bool
        assert pixel_prf(masks[-1], inst == 1)[2] > 0.9
    with pytest.raises(ParameterError):
        OpenCVSubtractor("vibe")


def test_granular_segmenter_on_synthetic():
    s = make_scene("multi", frames=80, seed=2)
    seg = GranularSegmenter()
    scores = []
    for t in range(80):
        rgb, _, inst = s.render(t)
        m = seg.apply(rgb)
        ap = seg.approximation
        assert np.all(ap.lower <= ap.upper)
        assert np.all(ap.lower == m)
        if t >= 40:
            scores.append(pixel_prf(m, inst > 0))
    p, r, f = np.nanmean(np.array(scores), axis=0)
    assert f > 0.97 and p > 0.95 and r > 0.95
    gray = GranularSegmenter(channels="gray")  # the book's gray conversion loses colour
    gs = [pixel_prf(gray.apply(s.render(t)[0]), s.render(t)[2] > 0) for t in range(80)][40:]
    assert np.nanmean(np.array(gs), axis=0)[2] < f


def test_granular_segmenter_needs_rgb_and_fixed_size():
    seg = GranularSegmenter()
    with pytest.raises(ParameterError):
        seg.apply(np.zeros((10, 10), np.uint8))
    seg.apply(np.zeros((10, 10, 3), np.uint8))
    with pytest.raises(ParameterError):
        seg.apply(np.zeros((12, 10, 3), np.uint8))


@pytest.mark.slow
def test_granular_beats_knn_on_cdnet_highway():
    from granvid.io import open_source
    from granvid.io.groundtruth import CDnetGroundTruth

    root = data_path("cdnet_highway_dev")
    gt = CDnetGroundTruth(root)
    segs = {
        "granular": GranularSegmenter(),
        "knn": OpenCVSubtractor("knn"),
        "mog2": OpenCVSubtractor("mog2"),
    }
    accs = {k: CDnetAccumulator(gt.roi) for k in segs}
    with open_source(root) as src:
        for f in src:
            for k, s in segs.items():
                m = s.apply(f)
                if 470 <= f.index + 1 <= 900:
                    accs[k].update(m, gt.labels(f.index + 1))
    f = {k: a.summary()["F"] for k, a in accs.items()}
    assert f["granular"] > f["knn"] > f["mog2"]
    assert f["granular"] > 0.88


def test_three_point_model_window_and_restart():
    from granvid.segment.granular import ThreePointModel

    rng = np.random.default_rng(0)
    bg = rng.integers(0, 256, (30, 40, 3)).astype(np.uint8)
    m = ThreePointModel(warmup=0)
    x = bg.reshape(-1, 3)
    m.update(x, np.zeros(1200, bool))
    img = bg.copy()
    img[10:20, 5:15] = 255 - img[10:20, 5:15]  # an object
    full = m.changed(img.reshape(-1, 3)).reshape(30, 40)
    win = m.changed_window(img, slice(8, 22), slice(0, 20))
    assert np.array_equal(win, full[8:22, 0:20])  # the window test equals the full one
    assert full[12:18, 7:13].all() and not full[:8].any()
    # restart: the object's place takes its current values as the background
    where = np.zeros((30, 40), bool)
    where[10:20, 5:15] = True
    m.restart(img.reshape(-1, 3), where.ravel())
    assert not m.changed(img.reshape(-1, 3)).any()


def _square_leaves(n=40, at=5):
    """Noisy gray background 120; a dark square (30) stands at A on frames 0..at-1, then is
    gone; frames ``n``."""
    rng = np.random.default_rng(2)
    out = []
    for t in range(n):
        img = np.clip(120 + rng.normal(0, 2, (30, 40, 3)), 0, 255).astype(np.uint8)
        if t < at:
            img[5:15, 5:15] = 30
        out.append(img)
    return out


def test_prime_starts_the_three_points_at_the_first_frames_median():
    """Started from frame 0, the square's place keeps a wide band long after it left (the
    optimistic point rises by η·q_lo a frame), so a dark object there again is missed; primed
    with the median of the first frames, the background there is the road's and it is seen."""
    from granvid.segment.granular import ThreePointModel

    frames = _square_leaves()
    x = [f.reshape(-1, 3) for f in frames]
    models = {"first frame": ThreePointModel(), "primed": ThreePointModel()}
    models["primed"].prime(np.stack(x[:20]))
    for m in models.values():
        for v in x:
            m.update(v, np.zeros(v.shape[0], bool))
    again = frames[-1].copy()
    again[5:15, 5:15] = 70  # a dark object where the square stood
    place = np.zeros((30, 40), bool)
    place[5:15, 5:15] = True
    seen = {k: m.changed(again.reshape(-1, 3)).reshape(30, 40) for k, m in models.items()}
    width = {k: (m.bands[0] - m.bands[2]).reshape(30, 40, 3) for k, m in models.items()}
    assert seen["primed"][place].all() and not seen["first frame"][place].any()
    # (the warm-up still takes the square's first frames in, so the band there stays wider
    # than the noise's own, but no longer spans the square's colour)
    assert width["first frame"][place].mean() > 60 > 2 * width["primed"][place].mean()
    np.testing.assert_allclose(models["primed"].mu.reshape(30, 40, 3)[place], 120, atol=6)
    with pytest.raises(ParameterError, match="before its first update"):
        models["primed"].prime(np.stack(x[:3]))
    with pytest.raises(ParameterError, match="K × N × C"):
        ThreePointModel().prime(np.zeros((4, 5)))


def test_the_segmenters_and_nrft_take_the_first_frames():
    """``prime`` on the granular segmenter, OpenCV's MOG2 and NRFT, a square standing at A on
    the first five frames and then gone: started from frame 0, the granular segmenter takes
    the square for background (it never finds it) and MOG2 sees a ghost where it stood as it
    leaves; primed with the first frames, the segmenter finds it from frame 0 and MOG2 sees
    no ghost."""
    from granvid.track.nrft import NRFTConfig, NRFTTracker

    frames = _square_leaves(n=12, at=5)
    place = (slice(5, 15), slice(5, 15))
    got = {}
    for name, make in (("granular", GranularSegmenter), ("mog2", lambda: OpenCVSubtractor())):
        for primed in (False, True):
            seg = make()
            if primed:
                assert seg.prime(frames) is True
            got[name, primed] = [seg.apply(f)[place].mean() for f in frames]
    assert max(got["granular", False]) == 0
    assert min(got["granular", True][:5]) > 0.9 and max(got["granular", True][5:]) == 0
    assert got["mog2", False][5] > 0.9 and max(got["mog2", True][1:]) == 0
    with pytest.raises(ParameterError, match="RGB"):
        GranularSegmenter().prime([f[..., 0] for f in frames])
    assert NRFTTracker().prime(frames) is False  # the book's reading starts from frame 0
    tr = NRFTTracker(NRFTConfig.granular())
    assert tr.prime(frames) is True
    np.testing.assert_allclose(tr.filter.bg.mu.reshape(30, 40, 3)[place], 120, atol=6)
    tr.update(frames[0])
    with pytest.raises(ParameterError, match="before its first frame"):
        tr.prime(frames)
    # GrDLODT's granular evidence is the granular segmenter: primed, it finds the square from
    # frame 0 (its object model, Ob_t); the book's frame-difference evidence has no background
    from granvid.track.grdl import GrDLConfig, GrDLTracker

    assert GrDLTracker(GrDLConfig(evidence="difference", weights="none")).prime(frames) is False
    for primed in (False, True):
        gd = GrDLTracker(GrDLConfig(weights="none"))
        if primed:
            assert gd.prime(frames) is True
        seen = []
        for f in frames[:5]:
            gd.update(f)
            seen.append(gd.object_mask[place].mean())
        assert (min(seen) > 0.9) if primed else (max(seen) == 0)
    with pytest.raises(ParameterError, match="before its first frame"):
        gd.prime(frames)
    # the trust scorer's support s (its own granular segmenter): a box on the square is all
    # foreground when primed, none of it from frame 0; without support nothing to prime
    from granvid.metrics.trust import TrustScorer
    from granvid.types import Box

    assert TrustScorer().prime(frames) is False
    for primed in (False, True):
        sc = TrustScorer(support=True)
        if primed:
            assert sc.prime(frames) is True
        s = [r["s"] for f in frames[:5] for r in sc.update(f, {1: Box(5, 5, 10, 10)})]
        assert (min(s) > 0.9) if primed else (max(s) == 0)


def test_three_point_step_is_the_quantile_rule_on_every_channel_count():
    from granvid.segment.granular import ThreePointModel

    rng = np.random.default_rng(5)
    for C in (1, 3, 4):
        m = ThreePointModel(warmup=0, eta=1.5)
        x0 = rng.integers(0, 256, (500, C)).astype(np.uint8)
        m.update(x0, np.zeros(500, bool))
        for _ in range(5):  # the rule in numpy: x ← x + η(q − [v < x]), c ≤ b ≤ a, frozen kept
            x = rng.integers(0, 256, (500, C)).astype(np.uint8)
            frozen = rng.random(500) < 0.3
            a, b, c = (v.copy() for v in m.bands)
            eta, v = np.float32(1.5), x.astype(np.float32)
            b2 = b + eta * (np.float32(0.5) - (v < b))
            c2 = np.minimum(c + eta * (np.float32(m.q_lo) - (v < c)), b2)
            a2 = np.maximum(a + eta * (np.float32(m.q_hi) - (v < a)), b2)
            m.update(x, frozen)
            for got, new, old in zip(m.bands, (a2, b2, c2), (a, b, c)):
                np.testing.assert_array_equal(got[~frozen], new[~frozen].astype(np.float32))
                np.testing.assert_array_equal(got[frozen], old[frozen])


def test_tpe_window_equals_the_full_frame_test():
    rng = np.random.default_rng(3)
    frames = rng.integers(0, 256, (8, 30, 40), dtype=np.uint8)
    full, win = TPESegmenter(4), TPESegmenter(4)
    rows, cols = slice(5, 21), slice(7, 33)
    for f in frames:
        m = full.apply(f)
        w = win.apply_window(f, rows, cols)
        assert w.shape == (16, 26)
        np.testing.assert_array_equal(w, m[rows, cols])


def test_tpe_keeps_its_own_copy_of_a_reused_gray_buffer():
    rng = np.random.default_rng(4)
    frames = rng.uniform(0, 255, (7, 20, 30)).astype(np.float32)
    fresh, reused = TPESegmenter(3), TPESegmenter(3)
    buf = np.empty_like(frames[0])
    for f in frames:
        buf[...] = f
        np.testing.assert_array_equal(fresh.apply(f.copy()), reused.apply(buf))


def test_tpe_with_fewer_frames_than_n_returns_empty_masks():
    # the documented fallback: no change is claimed until n previous frames are held
    tpe = TPESegmenter(4)
    rng = np.random.default_rng(1)
    for _ in range(4):
        assert not tpe.apply(rng.integers(0, 256, (6, 7, 3), dtype=np.uint8)).any()
    assert tpe.apply(np.full((6, 7, 3), 255, np.uint8)).shape == (6, 7)
