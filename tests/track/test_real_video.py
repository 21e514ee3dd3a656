"""What holds on the real dev sequences (``docs/results/ch4.md``), so it cannot regress
silently. The issue's goal — NRFT's defaults (since 2026-12-18 the preset ``granular``) ahead of
every baseline on TUD-Campus and the highway — holds on TUD-Campus since every background
model starts from a file's first 60 frames (``--prime``; asserted below), not on the highway
(its measured standings are asserted instead). Every tracker is primed as ``granvid track``
primes it on a file."""

import sys

import numpy as np
import pytest

from granvid.metrics.mot import MOTAccumulator
from granvid.track.registry import make_tracker
from tests.conftest import ROOT, data_path

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def realdata():
    data_path("cdnet_highway_dev")
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import realdata

    return realdata


def _mota(seq, method):
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import realdata

    tr, acc = realdata.primed(make_tracker(method), seq.frames), MOTAccumulator()
    for f in seq.frames:
        ts = tr.update(f)
        g = seq.gt_at(f.index)
        if g is not None:
            tb = np.array([t.box.as_array() for t in ts]).reshape(-1, 4)
            acc.update(g[0], g[1], [t.id for t in ts], tb)
    m = acc.summary()
    return m["MOTA"], m["IDF1"]


def test_derived_highway_ground_truth_links_cars_over_frames(realdata):
    seq = realdata.cdnet(240)
    scored = [seq.gt_at(i) for i in range(len(seq.frames)) if seq.gt_at(i) is not None]
    assert len(scored) == 431  # frames 470-900
    ids = {i for g in scored for i in g[0]}
    boxes = sum(len(g[0]) for g in scored)
    assert 1000 < boxes < 3000 and 20 < len(ids) < boxes / 5  # a car keeps its id for frames


def test_highway_standings(realdata):
    """At 240 px: granular-norfair 0.59 / 0.69, nrft (its default preset, granular) 0.51 /
    0.63, mog2-norfair −0.03 / 0.48 (the goal, nrft ahead of every baseline, is not met
    here)."""
    seq = realdata.cdnet(240)
    nrft, mog, gran = (_mota(seq, m) for m in ("nrft", "mog2-norfair", "granular-norfair"))
    assert nrft[0] >= 0.47 and nrft[1] >= 0.6 and nrft[0] > mog[0] + 0.35
    assert gran[0] >= 0.5 and gran[1] >= 0.62  # the granular foreground's lead carries over


def test_tud_campus_nrft_is_ahead_of_every_baseline(realdata):
    """The issue's goal on TUD-Campus, at 240 px: NRFT's defaults ≥ every baseline on MOTA and
    on IDF1 — measured nrft 0.089 / 0.285, hog-norfair −0.167 / 0.243, mog2-norfair −0.741 /
    0.224, granular-norfair −0.939 / 0.145 (before the background's start from the first
    frames, nrft 0.003 / 0.148 was below HOG's IDF1)."""
    seq = realdata.tud(240)
    nrft = _mota(seq, "nrft")
    for m in ("hog-norfair", "mog2-norfair", "granular-norfair"):
        base = _mota(seq, m)
        assert nrft[0] >= base[0] and nrft[1] >= base[1], (m, nrft, base)
    assert nrft[0] > 0.05 and nrft[1] > 0.26


def test_granular_preset_holds_on_every_real_sequence(realdata):
    """NRFT's default preset, ``granular`` (NRFTConfig.granular), against the book's reading
    (``--preset book``), at 240 px, both primed as the CLI primes them (the book reading is
    not), measured: TUD-Campus 0.089 / 0.285 (book 0 / 0: no track), highway 0.510 / 0.631
    (0.271 / 0.468), OTB Crossing found 0.133 (0.117) — why it is the default. It is still
    below the best baseline on the highway (granular-norfair 0.592 / 0.686)."""
    from ch4_real import score

    def run(seq, preset):
        return score(seq, lambda: make_tracker("nrft", preset))

    tud, hwy, cross = realdata.tud(240), realdata.cdnet(240), realdata.crossing(240)
    t, h, c = run(tud, None), run(hwy, None), run(cross, None)
    t0, h0, c0 = run(tud, "book"), run(hwy, "book"), run(cross, "book")
    assert t["IDF1"] >= 0.26 and t["MOTA"] > 0.05 and t["IDF1"] > t0["IDF1"] + 0.1
    assert h["MOTA"] >= 0.44 and h["IDF1"] >= 0.59 and h["MOTA"] > h0["MOTA"] + 0.1
    assert c["found"] >= 0.1 and c["found"] > c0["found"]
