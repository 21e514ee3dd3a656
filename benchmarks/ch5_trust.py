"""Chapter 5: do the ground-truth-free indices agree with ground truth? (numbers for
docs/results/ch5.md)

    .venv/bin/python benchmarks/ch5_trust.py

On OTB *Crossing* (static camera, 120 frames), for RE-SpTmp (run here), OpenCV CSRT and KCF (run
here) and the shipped MEEM / MUSTer / STRUCK results: per frame the trust indices k, f, b
(TrustScorer: previous box = target model, current box = tracked region) and the OTB overlap.
Reports (a) Spearman rank correlation of each index with the overlap, (b) how well the index
flags (k < 0.7, f > 25, b > 0.5) find the frames with overlap < 0.5 (precision / recall),
(c) the method ranking by mean index against the ranking by mean overlap. Nothing is tuned.
Then the same per (frame, track) on TUD-Campus and CDnet highway for every unsupervised
tracker (nrft, mog2-norfair, granular-norfair, grdl; hog-norfair on TUD-Campus), and the
Fig. 5.3 self-correction of RE-SpTmp on Crossing. Beside the book's indices, ``s``
(:func:`granvid.metrics.trust.support_index`, not the book's): the share of the box the granular
foreground finds moving, with its own flags (s < 0.1).
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
from scipy.stats import spearmanr

import realdata as R
from granvid.io import open_source
from granvid.io.groundtruth import read_otb
from granvid.metrics.tracking import otb_overlap
from granvid.metrics.trust import TrustScorer
from granvid.track import RESpTmpTracker
from granvid.types import Box

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"


def boxes_of_methods(frames, gt1):
    """1-based OTB boxes per method."""
    out = {}
    tr = RESpTmpTracker()
    b = []
    for f in frames:
        t = tr.init(f, Box(*(gt1[0] - [1, 1, 0, 0]))) if f.index == 0 else tr.update(f)
        b.append(t.box.as_array() + [1, 1, 0, 0])
    out["RE-SpTmp"] = np.array(b)
    for kind in ("CSRT", "KCF"):
        ocv = cv2.TrackerCSRT_create() if kind == "CSRT" else cv2.TrackerKCF_create()
        b = []
        for f in frames:
            bgr = cv2.cvtColor(f.image, cv2.COLOR_RGB2BGR)
            if f.index == 0:
                x, y, w, h = (gt1[0] - [1, 1, 0, 0]).astype(int)
                ocv.init(bgr, (int(x), int(y), int(w), int(h)))
                b.append(gt1[0])
                continue
            ok, r = ocv.update(bgr)
            b.append(np.array(r, float) + [1, 1, 0, 0] if ok else b[-1])
        out[kind] = np.array(b)
    for name in ("MEEM", "MUSTer", "STRUCK"):
        res = json.loads((DATA / "otb" / "results" / "OPE" / name / "Crossing.json").read_text())
        out[name] = np.array(res[0]["res"], float)
    return out


def main() -> None:
    seq = DATA / "otb" / "data" / "Crossing"
    gt1 = read_otb(seq / "groundtruth_rect.txt")
    frames = list(open_source(seq))
    methods = boxes_of_methods(frames, gt1)
    print(HEAD.replace("sequence / method", "method"))
    print(RULE)
    summary = {}
    for name, b1 in methods.items():
        sc = R.primed(TrustScorer(support=True), frames)  # as `granvid trust --support` does
        rows = []
        for f, box in zip(frames, b1):
            r = sc.update(f.image, {1: Box(*(box - [1, 1, 0, 0]))})
            if r:
                iou = float(otb_overlap(box[None], gt1[f.index][None])[0])
                rows.append((iou, r[0]))
        cells, summary[name] = _cells(rows)
        print(f"| {name} | {cells} |")
    print()
    _rankings(summary)


HEAD = ("| sequence / method | rows | mean IoU | mean k | mean f | mean b | mean s | ρ(k, IoU) "
        "| ρ(f, IoU) | ρ(b, IoU) | ρ(s, IoU) | book flags P / R | s flags P / R |")  # fmt: skip
RULE = "|---|" + "---:|" * (HEAD.count("|") - 2)


def _cells(rows: list) -> tuple[str, tuple[float, ...]]:
    """The table cells of ``(IoU, trust row)`` pairs and the means (IoU, k, f, b, s). The
    book's flags are k < 0.7, f > 25 or b > 0.5; the support flags s < 0.1."""
    ious = np.array([i for i, _ in rows])
    ks, fs, bs, ss, kss = (np.array([r[c] for _, r in rows]) for c in ("k", "f", "b", "s", "ks"))
    bad = ious < 0.5

    def pr(flags: np.ndarray) -> str:
        tp = int(np.sum(flags & bad))
        p = tp / flags.sum() if flags.sum() else float("nan")
        r = tp / bad.sum() if bad.sum() else float("nan")
        return f"{p:.2f} / {r:.2f}"

    def rho(x: np.ndarray) -> float:
        return spearmanr(x, ious).statistic if np.ptp(x) > 0 and np.ptp(ious) > 0 else np.nan

    book = (ks < 0.7) | (fs > 25) | (bs > 0.5)
    cells = (f"{len(ious)} | {ious.mean():.3f} | {ks.mean():.3f} | {fs.mean():.2f} | "
             f"{bs.mean():.3f} | {ss.mean():.3f} | {rho(ks):.2f} | {rho(fs):.2f} | "
             f"{rho(bs):.2f} | {rho(ss):.2f} | {pr(book)} | {pr(ss < 0.1)}")  # fmt: skip
    return cells, (ious.mean(), ks.mean(), fs.mean(), bs.mean(), ss.mean(), kss.mean())


def _rankings(summary: dict, prefix: str = "") -> None:
    by = {
        "IoU": sorted(summary, key=lambda n: -summary[n][0]),
        "k": sorted(summary, key=lambda n: -summary[n][1]),
        "f": sorted(summary, key=lambda n: summary[n][2]),
        "b": sorted(summary, key=lambda n: summary[n][3]),
        "s": sorted(summary, key=lambda n: -summary[n][4]),
        "ks = k·[s ≥ 0.1]": sorted(summary, key=lambda n: -summary[n][5]),
    }
    for k, order in by.items():
        print(f"{prefix}ranking by {k}: {' > '.join(order)}")


def _study(name: str, frames, tracker, gt_boxes_at) -> tuple[str, tuple[float, ...]]:
    """Per (frame, track) rows of k/f/b/s beside the track's best IoU with a ground-truth box
    (0 for a false positive); the row of the Markdown table and the means for the ranking."""
    from granvid.types import iou_matrix

    sc = R.primed(TrustScorer(support=True), frames)  # as `granvid compare --support` does
    rows = []
    for f in frames:
        tracks = [t for t in tracker.update(f) if t.state.value != "occluded"]
        scored = sc.update(f.image, {t.id: t.box for t in tracks})
        g = gt_boxes_at(f.index)
        if g is None:  # a frame that is not scored
            continue
        by_id = {t.id: t.box for t in tracks}
        for r in scored:
            b = by_id[r["id"]].as_array()[None]
            rows.append((float(iou_matrix(b, g).max()) if len(g) else 0.0, r))
    if not rows:
        return f"| {name} | – | no track rows |" + " |" * 10, (np.nan,) * 6
    cells, means = _cells(rows)
    return f"| {name} | {cells} |", means


def multi_object() -> None:
    """TUD-Campus (MOT ground truth) and CDnet highway (boxes of the ground-truth mask's
    connected components, ≥ 50 px at 240 px height) with NRFT and MOG2+Norfair at 240 px."""
    from granvid.io.groundtruth import CDnetGroundTruth, read_mot
    from granvid.track.registry import make_tracker

    print("\n" + HEAD)
    print(RULE)
    methods = ("nrft", "mog2-norfair", "granular-norfair", "grdl", "hog-norfair")
    rankings = {}
    root = DATA / "mot" / "TUD-Campus"
    if root.is_dir():
        src = open_source(root, height=240)
        gt = read_mot(root / "gt" / "gt.txt", zero_based=True).scaled(*src.scale)
        frames = list(src)
        summary = {}
        for m in methods:
            row, summary[m] = _study(f"TUD-Campus / {m}", frames,
                                     R.primed(make_tracker(m), frames),
                                     lambda i: gt.at(i + 1)[1])  # fmt: skip
            print(row, flush=True)
        rankings["TUD-Campus: "] = {m: v for m, v in summary.items() if np.isfinite(v[0])}
    root = DATA / "cdnet_highway_dev"
    if root.is_dir():
        src = open_source(root / "input", height=240)
        cd = CDnetGroundTruth(root)
        frames = list(src)

        def gt_boxes(i: int) -> np.ndarray:
            return cd.boxes(i + 1, size=frames[0].image.shape[1::-1])

        a, b = cd.temporal_roi
        summary = {}
        for m in methods[:4]:  # HOG is a pedestrian detector
            # every frame goes through (background models warm up); only the ROI is scored
            scored = lambda i: gt_boxes(i) if a <= i + 1 <= b else None  # noqa: E731
            tracker = R.primed(make_tracker(m), frames)  # as granvid track starts on a file
            row, summary[m] = _study(f"CDnet highway / {m}", frames, tracker, scored)
            print(row, flush=True)
        rankings["CDnet highway: "] = {m: v for m, v in summary.items() if np.isfinite(v[0])}
    for prefix, summary in rankings.items():
        print()
        _rankings(summary, prefix)


def _longest_track(seq) -> tuple[int, dict[int, np.ndarray]]:  # noqa: ANN001
    """The ground-truth id seen in most frames of a ``realdata`` sequence, its box per frame."""
    import collections

    seen: dict[int, dict[int, np.ndarray]] = collections.defaultdict(dict)
    for i in range(len(seq.frames)):
        g = seq.gt_at(i)
        for tid, box in zip(*(g or ((), ()))):
            seen[int(tid)][i] = np.asarray(box, float)
    tid = max(seen, key=lambda k: len(seen[k]))
    return tid, seen[tid]


def self_correction() -> None:
    """RE-SpTmp with the Fig. 5.3 wrapper, by the book's b-index and by the support index s, on
    the three real dev sequences at 240 px: Crossing's walker from its first box, and on
    TUD-Campus and CDnet highway the ground-truth track seen in most frames, from its first
    box. Mean IoU and the share of frames at IoU ≥ 0.5 against that track."""
    import realdata
    from granvid.track import SelfCorrecting

    configs = [("off", lambda: RESpTmpTracker())]
    configs += [(f"b > {b}", lambda b=b: SelfCorrecting(RESpTmpTracker(), b_max=b))
                for b in (0.5, 0.02)]  # fmt: skip
    configs += [(f"s < {v}", lambda v=v: SelfCorrecting(RESpTmpTracker(), index="s", s_min=v))
                for v in (0.1, 0.3, 0.5)]  # fmt: skip
    print("\n| sequence (track, frames) | self-correction | frames re-tracked | alternative kept "
          "| mean IoU | IoU ≥ 0.5 |")  # fmt: skip
    print("|---|---|---:|---:|---:|---:|")
    for load in (realdata.crossing, realdata.tud, realdata.cdnet):
        seq = load(240)
        if seq is None:
            continue
        tid, gt = _longest_track(seq)
        first = min(gt)
        for name, make in configs:
            tr, ious = realdata.primed(make(), seq.frames), []  # as `granvid track` does
            for f in seq.frames[first:]:
                if f.index == first:
                    tr.init(f, Box(*gt[first]))
                    continue
                t = tr.update(f)
                if f.index in gt:
                    ious.append(t.box.iou(Box(*gt[f.index])))
            iou = np.array(ious)
            n, k = getattr(tr, "corrections", 0), getattr(tr, "improved", 0)
            print(f"| {seq.name} ({tid}, {len(gt)}) | {name} | {n} | {k} | {iou.mean():.3f} | "
                  f"{(iou >= 0.5).mean():.3f} |")  # fmt: skip


if __name__ == "__main__":
    main()
    multi_object()
    self_correction()
