import cv2
import numpy as np
import pytest

from granvid.errors import ParameterError
from granvid.segment.quality import beta_index, davies_bouldin
from granvid.segment.spatial import OtsuSegmenter, RESegmenter, threshold_rough_entropy
from granvid.synth import make_scene


def _bimodal(seed=0, lo=60.0, hi=180.0):
    rng = np.random.default_rng(seed)
    img = np.full((120, 160), lo)
    img[30:90, 40:120] = hi
    return np.clip(cv2.GaussianBlur(img, (5, 5), 1.5) + rng.normal(0, 6, img.shape), 0, 255)


@pytest.mark.parametrize("granules", ["quadtree", "windows"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_threshold_between_modes(granules, seed):
    img = _bimodal(seed)
    t, curve = threshold_rough_entropy(img, granules)
    assert 60 < t < 180
    assert curve.entropy.shape == (256,)
    seg = RESegmenter(granules)
    m = seg.apply(img)
    assert seg.threshold == t
    assert m[35:85, 45:115].mean() > 0.99 and m[:20].mean() < 0.05


def test_windowed_search_equals_full_search_when_optimum_inside():
    img = _bimodal(3)
    full, _ = threshold_rough_entropy(img)
    win, _ = threshold_rough_entropy(img, window=(full - 16, full + 16))
    assert win == full
    off, _ = threshold_rough_entropy(img, window=(full + 20, full + 40))
    assert full + 20 <= off <= full + 40


def test_quadtree_reuse_close_to_recomputing():
    # RE-UnEqGr decomposes the first frame once; later frames reuse its blocks. On a scene where
    # objects move, recomputing the quadtree per frame changes only which blocks are
    # homogeneous where objects are, so T* moves by at most two gray levels here.
    s = make_scene("multi", frames=40, seed=1)
    seg = RESegmenter(search=None)
    for t in range(0, 40, 3):
        img = s.render(t)[0]
        seg.apply(img)
        fresh, _ = threshold_rough_entropy(img, "quadtree")
        assert abs(seg.threshold - fresh) <= 2
    # on the frame it was decomposed on, reuse is recomputing
    img0 = s.render(0)[0]
    first = RESegmenter()
    first.apply(img0)
    assert first.threshold == threshold_rough_entropy(img0)[0]


def test_polarity_and_otsu():
    img = 255 - _bimodal(0)
    dark = RESegmenter(polarity="dark").apply(img)
    assert dark[35:85, 45:115].mean() > 0.99
    o = OtsuSegmenter()
    m = o.apply(_bimodal(0))
    assert 80 < o.threshold < 160 and m[35:85, 45:115].all()
    with pytest.raises(ParameterError):
        RESegmenter("hexagons")


def test_beta_and_db_by_hand():
    img = np.array([[0, 2, 10, 12]], float)
    lab = np.array([[0, 0, 1, 1]])
    # means 1 and 11, overall 6: total = 36+16+16+36 = 104, within = 1+1+1+1 = 4
    assert beta_index(img, lab) == pytest.approx(104 / 4)
    # S = mean |x - c| = 1 for both, |c0 - c1| = 10: DB = (1 + 1) / 10
    assert davies_bouldin(img, lab) == pytest.approx(0.2)
    assert np.isnan(davies_bouldin(img, np.zeros_like(lab)))
    # the book's S is the variance (Eq. 2.11): 4 and 1 for (0, 4) and (10, 12), means 2 and 11;
    # the mean absolute deviation (2 and 1) was the reading before
    wide = np.array([[0, 4, 10, 12]], float)
    assert davies_bouldin(wide, lab) == pytest.approx((4 + 1) / 9)
    assert davies_bouldin(wide, lab, scatter="mad") == pytest.approx((2 + 1) / 9)
    good = _bimodal(0)
    assert beta_index(good, good > 120) > beta_index(good, good > 70)
