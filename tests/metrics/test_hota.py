import configparser
import csv

import numpy as np
import pytest

from granvid.io.groundtruth import read_mot
from granvid.metrics.hota import ALPHAS, HOTAAccumulator, hota_from_tables
from tests.conftest import data_path

FIELDS = (
    "HOTA",
    "DetA",
    "AssA",
    "DetRe",
    "DetPr",
    "AssRe",
    "AssPr",
    "LocA",
    "RHOTA",
    "HOTA_TP",
    "HOTA_FN",
    "HOTA_FP",
)


@pytest.mark.slow
@pytest.mark.parametrize("seq", ["02", "04", "05", "09", "10", "11", "13"])
def test_parity_with_trackeval(seq):
    root = data_path("trackeval_reference", "data")
    name = f"MOT17-{seq}-FRCNN"
    tr = root / "trackers" / "mot_challenge" / "MOT17-train" / "PEDES_TRACKER"
    ref = {r["seq"]: r for r in csv.DictReader(open(tr / "pedestrian_detailed.csv"))}[name]
    g = root / "gt" / "mot_challenge" / "MOT17-train" / name
    cp = configparser.ConfigParser()
    cp.read(g / "seqinfo.ini")
    m = hota_from_tables(
        read_mot(g / "gt" / "gt.txt"),
        read_mot(tr / "data" / f"{name}.txt"),
        int(cp["Sequence"]["seqLength"]),
    )
    for k in FIELDS:
        for a, alpha in enumerate(ALPHAS):
            assert m[k][a] == pytest.approx(float(ref[f"{k}___{round(alpha * 100)}"]), abs=1e-6), (
                k,
                alpha,
            )
        assert m[f"{k}_AUC"] == pytest.approx(float(ref[f"{k}___AUC"]), abs=1e-6), k
    for k in ("HOTA(0)", "LocA(0)", "HOTALocA(0)"):
        assert m[k] == pytest.approx(float(ref[k]), abs=1e-6), k


def test_perfect_and_empty_tracking():
    acc = HOTAAccumulator()
    for t in range(5):
        boxes = np.array([[10.0 * t, 0, 10, 10], [50, 50, 10, 10]])
        acc.update([1, 2], boxes, [7, 8], boxes)
    m = acc.summary()
    assert np.allclose(m["HOTA"], 1.0) and np.allclose(m["LocA"], 1.0)
    empty = HOTAAccumulator()
    empty.update([1], [[0, 0, 5, 5]], [], np.zeros((0, 4)))
    e = empty.summary()
    assert np.allclose(e["HOTA"], 0.0) and np.allclose(e["HOTA_FN"], 1)


def test_identity_switch_halves_association():
    acc = HOTAAccumulator()
    box = [[0, 0, 10, 10]]
    for t in range(10):
        acc.update([1], box, [5 if t < 5 else 6], box)
    m = acc.summary()
    # DetA = 1; each id pair covers 5 of 10 gt frames: association Jaccard 5/10 -> AssA 0.5
    assert np.allclose(m["DetA"], 1.0) and np.allclose(m["AssA"], 0.5)
    assert np.allclose(m["HOTA"], np.sqrt(0.5))


def test_random_sequences_match_pypi_trackeval():
    """Cross-check against PyPI TrackEval's HOTA on random inputs (test-only dependency)."""
    trackeval = pytest.importorskip("trackeval", reason="TrackEval (test extra) not installed")
    from granvid.types import iou_matrix

    rng = np.random.default_rng(3)
    for trial in range(5):
        acc = HOTAAccumulator()
        data = {"gt_ids": [], "tracker_ids": [], "similarity_scores": []}
        gt_n, tr_n = 6, 8
        T = 30
        for _ in range(T):
            gi = np.sort(rng.choice(gt_n, rng.integers(0, gt_n), replace=False))
            ti = np.sort(rng.choice(tr_n, rng.integers(0, tr_n), replace=False))
            gb = rng.uniform(0, 60, (gi.size, 4)) + [0, 0, 10, 10]
            tb = np.vstack(
                [
                    gb[: min(gi.size, ti.size)] + rng.normal(0, 3, (min(gi.size, ti.size), 4)),
                    rng.uniform(0, 60, (max(0, ti.size - gi.size), 4)) + [0, 0, 10, 10],
                ]
            )
            tb[:, 2:] = np.abs(tb[:, 2:])
            acc.update(gi, gb, ti, tb)
            data["gt_ids"].append(gi)
            data["tracker_ids"].append(ti)
            data["similarity_scores"].append(iou_matrix(gb, tb))
        data.update(
            num_timesteps=T,
            num_gt_ids=gt_n,
            num_tracker_ids=tr_n,
            num_gt_dets=sum(g.size for g in data["gt_ids"]),
            num_tracker_dets=sum(t.size for t in data["tracker_ids"]),
        )
        ref = trackeval.metrics.HOTA({"PRINT_CONFIG": False}).eval_sequence(data)
        got = acc.summary()
        for k in ("HOTA", "DetA", "AssA", "LocA", "AssRe", "AssPr"):
            np.testing.assert_allclose(got[k], ref[k], atol=1e-9, err_msg=f"{k} trial {trial}")
