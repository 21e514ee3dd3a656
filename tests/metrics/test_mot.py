import numpy as np
import pytest

from granvid.errors import ParameterError
from granvid.io.groundtruth import read_mot
from granvid.metrics.mot import MOT_METRIC_NAMES, MOTAccumulator, combine, mot_metrics
from tests.conftest import data_path

# py-motmetrics 1.4.0, tests/test_metrics.py::test_motchallenge_files (PROVENANCE.txt there):
# idf1 idp idr recall precision GT_IDs MT PT ML FP FN IDSW FRAG MOTA MOTP
EXPECTED = {
    "TUD-Campus": (
        0.557659,
        0.729730,
        0.451253,
        0.582173,
        0.941441,
        8,
        1,
        6,
        1,
        13,
        150,
        7,
        7,
        0.526462,
        0.277201,
    ),
    "TUD-Stadtmitte": (
        0.644619,
        0.819760,
        0.531142,
        0.608997,
        0.939920,
        10,
        5,
        4,
        1,
        45,
        452,
        7,
        6,
        0.564014,
        0.345904,
    ),
    "OVERALL": (
        0.624296,
        0.799176,
        0.512211,
        0.602640,
        0.940268,
        18,
        6,
        10,
        2,
        58,
        602,
        14,
        13,
        0.555116,
        0.330177,
    ),
}
KEYS = MOT_METRIC_NAMES  # the order of the reference columns above


def _check(got, want):
    for k, v in zip(KEYS, want):
        assert got[k] == pytest.approx(v, abs=1e-6), k


def test_parity_with_py_motmetrics():
    summaries = []
    for seq in ("TUD-Campus", "TUD-Stadtmitte"):
        gt = read_mot(data_path("motmetrics_reference", seq, "gt.txt"))
        ts = read_mot(data_path("motmetrics_reference", seq, "test.txt"))
        m = mot_metrics(gt, ts)
        _check(m, EXPECTED[seq])
        summaries.append(m)
    _check(combine(summaries), EXPECTED["OVERALL"])


def test_switch_miss_fp_by_hand():
    acc = MOTAccumulator()
    box = [0, 0, 10, 10]
    acc.update([1], [box], [5], [box])  # match 1-5
    acc.update([1], [box], [6], [box])  # 1 now matched to 6: a switch
    acc.update([1], [box], [], np.zeros((0, 4)))  # miss
    acc.update([1], [box], [6, 7], [box, [50, 50, 5, 5]])  # match, one false positive
    s = acc.summary()
    assert (s["IDSW"], s["FN"], s["FP"], s["FRAG"]) == (1, 1, 1, 1)
    assert s["MOTA"] == pytest.approx(1 - 3 / 4)
    # identity: object 1 is best assigned to hypothesis 6 (2 frames) -> IDTP 2
    assert s["IDTP"] == 2 and s["IDF1"] == pytest.approx(4 / (4 + 2 + 2))


def test_identity_measures_invariant_to_relabelling():
    rng = np.random.default_rng(0)
    frames = [(rng.uniform(0, 50, (3, 4)) + [0, 0, 10, 10]) for _ in range(20)]
    a, b = MOTAccumulator(), MOTAccumulator()
    for f in frames:
        hyp = f + rng.normal(0, 1, f.shape)
        a.update([1, 2, 3], f, [10, 20, 30], hyp)
        b.update([1, 2, 3], f, [99, 42, 7], hyp)
    sa, sb = a.summary(), b.summary()
    for k in ("IDF1", "MOTA", "IDSW", "MOTP"):
        assert sa[k] == sb[k]
    assert sa["MOTA"] <= 1


def test_bad_input():
    acc = MOTAccumulator()
    with pytest.raises(ParameterError):
        acc.update([1, 1], [[0, 0, 1, 1]] * 2, [], np.zeros((0, 4)))
    with pytest.raises(ParameterError):
        acc.update([1], [[0, 0, -1, 1]], [], np.zeros((0, 4)))
    with pytest.raises(ParameterError):
        MOTAccumulator(iou_threshold=0)


def test_book_section_5_3_measures_by_hand():
    acc = MOTAccumulator()
    a, b = [0, 0, 10, 10], [2, 0, 10, 10]  # IoU 80/120, centres 2 px apart
    acc.update([1, 2], [a, [50, 50, 10, 10]], [7], [b])  # object 2 missed
    acc.update([1], [a], [7, 8], [a, [90, 90, 5, 5]])  # one false positive
    s = acc.summary()
    assert s["TRDR"] == pytest.approx(2 / 3)
    assert s["FAR"] == pytest.approx(1 / 3)
    assert s["OTE"] == pytest.approx((2 + 0) / 2)
    assert s["MODA"] == pytest.approx(1 - (1 + 1) / 3)
    assert s["MODP"] == pytest.approx(((80 / 120) + 1.0) / 2)
    assert s["TDR"] == pytest.approx((1.0 + 0.0) / 2)  # object 1 always, object 2 never


def test_idc_mete_melt_by_hand():
    acc = MOTAccumulator()
    a, b = [0, 0, 10, 10], [2, 0, 10, 10]  # IoU 2/3
    acc.update([1, 2], [a, [50, 50, 10, 10]], [7], [b])
    acc.update([1], [a], [7, 8], [a, [90, 90, 5, 5]])
    s = acc.summary()
    # METE: frame 1 ((1 − 2/3) + |2 − 1|) / 2, frame 2 (0 + |1 − 2|) / 2
    assert s["METE"] == pytest.approx(((1 / 3 + 1) / 2 + 0.5) / 2)
    # MELT: object 1 ↔ 7 with IoUs (2/3, 1): lost for τ ≥ 0.67 in frame 1 only → 34/200;
    # object 2 ↔ 8 never overlaps → 1
    assert s["MELT"] == pytest.approx((34 / 200 + 1.0) / 2)
    assert s["IDC"] == 0


def test_idc_counts_changes_of_system_tracks():
    acc = MOTAccumulator()
    A, B = [0, 0, 10, 10], [40, 0, 10, 10]
    acc.update([1, 2], [A, B], [5], [A])  # 5 follows object 1 ...
    acc.update([1, 2], [A, B], [5], [B])  # ... then jumps to object 2
    s = acc.summary()
    assert s["IDC"] == 1
    assert s["IDSW"] == 0  # object 2 had no earlier hypothesis: no switch from its side
    perfect = MOTAccumulator()
    for _ in range(3):
        perfect.update([1, 2], [A, B], [5, 6], [A, B])
    p = perfect.summary()
    assert (p["IDC"], p["METE"], p["MELT"]) == (0, 0.0, 0.0)
