"""OpenCV's HOG people detector as evidence beside the recognizer (issue ch. 6, item 2;
``granvid.recognize.people``)."""

from pathlib import Path

import numpy as np
import pytest

from granvid.errors import FormatError, ParameterError
from granvid.recognize.people import PeopleEvidence, people_score, people_scores

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"


def test_bayes_fusion_of_the_score():
    ev = PeopleEvidence(mean=[-4.0, -1.0, -4.0, -5.0], sd=[1.0, 1.0, 1.0, 0.5])
    p = np.array([[0.10, 0.40, 0.45, 0.05], [0.10, 0.40, 0.45, 0.05], [0.1, 0.4, 0.45, 0.05]])
    got = ev.fuse(p, np.array([-1.0, -4.0, np.nan]))
    np.testing.assert_allclose(got.sum(axis=1), 1.0, rtol=1e-6)
    assert got[0].argmax() == 1  # a person's score turns a doubtful vehicle into a person
    assert got[1].argmax() == 2  # a car's score keeps it
    np.testing.assert_allclose(got[2], p[2], rtol=1e-6)  # no score: the network alone
    # exactly Bayes' rule: p(c) · N(s; μ_c, σ_c), normalized
    lik = np.exp(-0.5 * ((-1.0 - ev.mean) / ev.sd) ** 2) / ev.sd
    np.testing.assert_allclose(got[0], p[0] * lik / (p[0] * lik).sum(), rtol=1e-5)
    with pytest.raises(ParameterError, match="people scores for"):
        ev.fuse(p, np.zeros(2))


def test_fit_per_class_with_the_pooled_law_for_a_class_without_scores():
    rng = np.random.default_rng(0)
    y = np.repeat([0, 1, 2], 200)
    s = np.concatenate([rng.normal(-4, 1, 200), rng.normal(-1, 0.5, 200), rng.normal(-3, 2, 200)])
    s[:5] = np.nan  # not scored: left out
    ev = PeopleEvidence().fit(s, y, 4)
    np.testing.assert_allclose(ev.mean[:3], [-4, -1, -3], atol=0.3)
    np.testing.assert_allclose(ev.sd[:3], [1, 0.5, 2], rtol=0.15)
    ok = np.isfinite(s)
    assert ev.mean[3] == pytest.approx(s[ok].mean()) and ev.sd[3] == pytest.approx(s[ok].std())
    with pytest.raises(ParameterError, match="fewer than two"):
        PeopleEvidence().fit(np.array([np.nan, 1.0]), np.array([0, 1]), 2)
    with pytest.raises(ParameterError, match="not fitted"):
        PeopleEvidence().log_likelihood(np.zeros(1))
    with pytest.raises(FormatError, match="sd > 0"):
        PeopleEvidence([0.0, 1.0], [1.0, 0.0])


def test_score_of_boxes_at_and_past_the_frame_edge():
    img = np.random.default_rng(1).integers(0, 256, (120, 160, 3), dtype=np.uint8)
    inside = people_score(img, (60, 20, 20, 60))
    edge = people_scores(img, [(-5, -10, 20, 60), (150, 100, 30, 40)])  # the window padded
    tiny = people_scores(img, [(3, 3, 0.5, 0.5), (158.6, 118.6, 1, 1)])  # a window of 2 × 2 px
    assert np.isfinite(inside) and np.isfinite(edge).all() and edge.shape == (2,)
    assert np.isfinite(tiny).all()
    with pytest.raises(ParameterError, match="no area"):
        people_score(img, (10, 10, 0, 30))
    with pytest.raises(ParameterError, match="no pixels"):
        people_score(img, (500, 500, 10, 20))


@pytest.mark.skipif(not (DATA / "mot" / "TUD-Campus").is_dir(), reason="../shared/data absent")
def test_real_walkers_score_above_cars_and_road():
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
    import realdata as R

    tud, hw = R.tud(240), R.cdnet(240)
    walkers = np.concatenate([people_scores(tud.frames[i].image, tud.gt_at(i)[1])
                              for i in range(0, 70, 10)])  # fmt: skip
    cars = np.concatenate([people_scores(hw.frames[i].image,
                                         [b for b in hw.gt_at(i)[1] if b[2] * b[3] >= 100])
                           for i in range(480, 880, 40)])  # fmt: skip
    road = people_scores(hw.frames[500].image, [(x, 150, 30, 40) for x in range(0, 280, 40)])
    # measured: walkers' median -0.02, cars' -4.0, the road's below -2
    assert np.median(walkers) > -1.0 > -3.0 > np.median(cars)
    assert np.median(road) < -2.0
    assert (walkers > -2.5).mean() >= 0.9 and (cars > -2.5).mean() <= 0.1


@pytest.mark.slow
@pytest.mark.skipif(
    not (DATA / "otb" / "data" / "Crossing").is_dir(), reason="../shared/data absent"
)
def test_the_shipped_recognizer_with_and_without_the_people_evidence_held_back():
    torch = pytest.importorskip("torch", reason="the dl extra (torch) is not installed")
    from granvid.commands.train import held_back
    from granvid.recognize.data import real_crops
    from granvid.recognize.network import evaluate, shipped_model

    torch.set_num_threads(1)
    crops = real_crops(DATA)
    crops = crops.select(np.array([held_back(s) for s in crops.source.astype(str)]))
    walker = crops.select((crops.source.astype(str) == "OTB Crossing") & (crops.y == 1))
    model = shipped_model()
    assert model.people is not None and model.people.fitted
    both, walker_both = evaluate(model, crops), evaluate(model, walker)
    model.people = None
    alone, walker_alone = evaluate(model, crops), evaluate(model, walker)
    # measured (the real held-back crops: highway 760-900 and Crossing): 0.878 alone, 0.908
    # with the evidence; the walker 0.233 / 0.533; the highway's vehicles 0.987 both ways
    assert both["accuracy"] >= alone["accuracy"] + 0.02
    assert walker_both["accuracy"] >= 0.5 > 0.3 >= walker_alone["accuracy"]
    assert both["recall"]["vehicle"] >= 0.95 and alone["recall"]["vehicle"] >= 0.95
