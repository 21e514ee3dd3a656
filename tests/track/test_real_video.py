"""What holds on the real dev sequences (``docs/results/ch4.md``), so it cannot regress
silently. The issue's goal — NRFT's defaults (since 2026-12-18 the preset ``granular``) ahead of
every baseline on MOTA and IDF1 (and HOTA, the stretch goal), on TUD-Campus and the highway — is
asserted on both: on TUD-Campus it holds since every background model starts from a file's
first 60 frames (``--prime``), on the highway since NRFT's track file holds a confirmed track
from the first frame it was seen (``--backfill``) and a hidden track coasts along its observed
line (``coast_fit``); the HOTA since the latter. Every tracker is primed and measured as
``granvid track --gt`` primes and measures it on a file (:func:`ch4_real.score`)."""

import sys

import pytest

from tests.conftest import ROOT, data_path

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def realdata():
    data_path("cdnet_highway_dev")
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import realdata

    return realdata


def _mota(seq, method, backfill=None):
    from ch4_real import maker, score

    r = score(seq, maker(method), backfill=backfill)  # None: as granvid track writes it
    return r["MOTA"], r["IDF1"], r["HOTA"]


def test_derived_highway_ground_truth_links_cars_over_frames(realdata):
    seq = realdata.cdnet(240)
    scored = [seq.gt_at(i) for i in range(len(seq.frames)) if seq.gt_at(i) is not None]
    assert len(scored) == 431  # frames 470-900
    ids = {i for g in scored for i in g[0]}
    boxes = sum(len(g[0]) for g in scored)
    assert 1000 < boxes < 3000 and 20 < len(ids) < boxes / 5  # a car keeps its id for frames


def test_highway_nrft_is_ahead_of_every_baseline(realdata):
    """The issue's goal on the highway, at 240 px, each tracker's file as ``granvid track``
    writes it: NRFT's defaults ≥ every baseline on MOTA and on IDF1, and on HOTA (the stretch
    goal) — measured nrft 0.636 / 0.715 / 0.507 (its tracks from their first frame, hidden
    ones coasting along their line), granular-norfair 0.592 / 0.686 / 0.467, mog2-norfair
    −0.030 / 0.475 / 0.305 (from their confirmation, their default; backfilled too, 0.602 /
    0.688 and −0.046 / 0.472, still behind). Without ``coast_fit`` 0.616 / 0.701, without the
    backfill too 0.581 / 0.682, below granular-norfair: NRFT waits longer before it confirms
    (``P`` hits and the path test; Norfair 3 frames)."""
    seq = realdata.cdnet(240)
    nrft = _mota(seq, "nrft")
    for m in ("mog2-norfair", "granular-norfair"):
        for backfill in (None, True):
            base = _mota(seq, m, backfill)
            assert nrft[0] >= base[0] and nrft[1] >= base[1], (m, backfill, nrft, base)
        assert nrft[2] >= _mota(seq, m)[2]
    assert nrft[0] >= 0.61 and nrft[1] >= 0.7
    late = _mota(seq, "nrft", backfill=False)
    assert late[0] >= 0.55 and late[1] >= 0.66 and late[0] < nrft[0] - 0.02


def test_tud_campus_nrft_is_ahead_of_every_baseline(realdata):
    """The issue's goal on TUD-Campus, at 240 px: NRFT's defaults ≥ every baseline on MOTA and
    on IDF1, each file as ``granvid track`` writes it, and on HOTA (the stretch goal) —
    measured nrft 0.095 / 0.328 / 0.245 (before its coasting along the observed line 0.097 /
    0.283 / 0.223; from confirmation 0.089 / 0.285), hog-norfair −0.167 / 0.243 / 0.232,
    mog2-norfair −0.741 / 0.224, granular-norfair −0.939 / 0.145 (from confirmation, their
    default; backfilled −0.167 / 0.252 / 0.245, −0.861 / 0.219, −1.078 / 0.137; before the
    background's start from the first frames, nrft 0.003 / 0.148 was below HOG's IDF1)."""
    seq = realdata.tud(240)
    nrft = _mota(seq, "nrft")
    for m in ("hog-norfair", "mog2-norfair", "granular-norfair"):
        for backfill in (None, True):
            base = _mota(seq, m, backfill)
            assert nrft[0] >= base[0] and nrft[1] >= base[1], (m, backfill, nrft, base)
        assert nrft[2] >= _mota(seq, m)[2]
    assert nrft[0] > 0.05 and nrft[1] > 0.3


def test_granular_preset_holds_on_every_real_sequence(realdata):
    """NRFT's default preset, ``granular`` (NRFTConfig.granular), against the book's reading
    (``--preset book``), at 240 px, both primed as the CLI primes them (the book reading is
    not), measured: TUD-Campus 0.095 / 0.328 (book 0 / 0: no track), highway 0.636 / 0.715
    (0.281 / 0.483), OTB Crossing found 0.283 (0.175) — why it is the default."""
    from ch4_real import maker, score

    def run(seq, preset):
        return score(seq, maker(f"nrft:{preset or ''}"))

    tud, hwy, cross = realdata.tud(240), realdata.cdnet(240), realdata.crossing(240)
    t, h, c = run(tud, None), run(hwy, None), run(cross, None)
    t0, h0, c0 = run(tud, "book"), run(hwy, "book"), run(cross, "book")
    assert t["IDF1"] >= 0.26 and t["MOTA"] > 0.05 and t["IDF1"] > t0["IDF1"] + 0.1
    assert h["MOTA"] >= 0.6 and h["IDF1"] >= 0.69 and h["MOTA"] > h0["MOTA"] + 0.1
    assert c["found"] >= 0.1 and c["found"] > c0["found"]
