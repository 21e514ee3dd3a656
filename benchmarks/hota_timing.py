"""HOTA on the 7 MOT17 FRCNN training sequences: granvid against TrackEval, same files, one core.

Both sides do the whole job — read the MOTChallenge text files, apply the MOT17 preprocessing
(distractor removal, zero-marked boxes), match and accumulate HOTA over the 19 α thresholds.
Run ``python benchmarks/hota_timing.py`` after ``make test`` (TrackEval 1.3.0 comes with the test
extras); the numbers go into ``benchmarks/README.md``.
"""

from __future__ import annotations

import configparser
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

ROOT = (
    Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "trackeval_reference" / "data"
)
SEQS = [f"MOT17-{s}-FRCNN" for s in ("02", "04", "05", "09", "10", "11", "13")]


def granvid_hota() -> dict[str, float]:
    from granvid.io.groundtruth import read_mot
    from granvid.metrics.hota import hota_from_tables

    tr = ROOT / "trackers" / "mot_challenge" / "MOT17-train" / "PEDES_TRACKER" / "data"
    out = {}
    for name in SEQS:
        g = ROOT / "gt" / "mot_challenge" / "MOT17-train" / name
        cp = configparser.ConfigParser()
        cp.read(g / "seqinfo.ini")
        m = hota_from_tables(
            read_mot(g / "gt" / "gt.txt"),
            read_mot(tr / f"{name}.txt"),
            int(cp["Sequence"]["seqLength"]),
        )
        out[name] = float(m["HOTA_AUC"])
    return out


def trackeval_hota() -> dict[str, float]:
    import trackeval

    quiet = {"PRINT_CONFIG": False}
    ev = trackeval.Evaluator(
        {
            **quiet,
            "USE_PARALLEL": False,
            "PRINT_RESULTS": False,
            "TIME_PROGRESS": False,
            "OUTPUT_SUMMARY": False,
            "OUTPUT_DETAILED": False,
            "PLOT_CURVES": False,
        }
    )
    ds = trackeval.datasets.MotChallenge2DBox(
        {
            **quiet,
            "GT_FOLDER": str(ROOT / "gt" / "mot_challenge"),
            "TRACKERS_FOLDER": str(ROOT / "trackers" / "mot_challenge"),
            "BENCHMARK": "MOT17",
            "SPLIT_TO_EVAL": "train",
            "SEQMAP_FILE": str(ROOT / "gt" / "mot_challenge" / "seqmaps" / "MOT17-train-FRCNN.txt"),
            "TRACKERS_TO_EVAL": ["PEDES_TRACKER"],
        }
    )
    res, _ = ev.evaluate([ds], [trackeval.metrics.HOTA(quiet)])
    r = res["MotChallenge2DBox"]["PEDES_TRACKER"]
    return {n: float(r[n]["pedestrian"]["HOTA"]["HOTA"].mean()) for n in SEQS}


def best_of(fn, repeat: int = 3) -> tuple[float, dict[str, float]]:
    best, out = float("inf"), {}
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def main() -> int:
    if not ROOT.is_dir():
        print(f"skipped: {ROOT} not found", file=sys.stderr)
        return 0
    tg, g = best_of(granvid_hota)
    tt, t = best_of(trackeval_hota)
    worst = max(abs(g[n] - t[n]) for n in SEQS)
    print(f"granvid   {tg:7.3f} s   (7 sequences, read + preprocess + HOTA)")
    print(f"TrackEval {tt:7.3f} s")
    print(f"ratio granvid/TrackEval = {tg / tt:.2f}   max |ΔHOTA| = {worst:.1e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
