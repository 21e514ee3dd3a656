"""Chapter 5: do the ground-truth-free indices agree with ground truth? (numbers for
docs/results/ch5.md)

    .venv/bin/python benchmarks/ch5_trust.py

On OTB *Crossing* (static camera, 120 frames), for RE-SpTmp (run here), OpenCV CSRT and KCF (run
here) and the shipped MEEM / MUSTer / STRUCK results: per frame the trust indices k, f, b
(TrustScorer: previous box = target model, current box = tracked region) and the OTB overlap.
Reports (a) Spearman rank correlation of each index with the overlap, (b) how well the index
flags (k < 0.7, f > 25, b > 0.5) find the frames with overlap < 0.5 (precision / recall),
(c) the method ranking by mean index against the ranking by mean overlap. Nothing is tuned.
Then the same per (frame, track) on TUD-Campus and CDnet highway (NRFT and MOG2+Norfair), and
the Fig. 5.3 self-correction of RE-SpTmp on Crossing.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
from scipy.stats import spearmanr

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
    print(
        "| method | mean IoU | mean k | mean f | mean b | ρ(k, IoU) | ρ(f, IoU) | ρ(b, IoU) "
        "| flags P | flags R |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    summary = {}
    for name, b1 in methods.items():
        sc = TrustScorer()
        ks, fs, bs, ious, flags = [], [], [], [], []
        for f, box in zip(frames, b1):
            rows = sc.update(f.image, {1: Box(*(box - [1, 1, 0, 0]))})
            if rows:
                r = rows[0]
                ks.append(r["k"])
                fs.append(r["f"])
                bs.append(r["b"])
                flags.append(r["flagged"])
                ious.append(float(otb_overlap(box[None], gt1[f.index][None])[0]))
        ks, fs, bs, ious, flags = map(np.array, (ks, fs, bs, ious, flags))
        bad = ious < 0.5
        tp = int(np.sum(flags & bad))
        prec = tp / flags.sum() if flags.sum() else float("nan")
        rec = tp / bad.sum() if bad.sum() else float("nan")

        def rho(x, y=ious):
            return spearmanr(x, y).statistic if np.ptp(x) > 0 and np.ptp(y) > 0 else np.nan

        summary[name] = (ious.mean(), ks.mean(), fs.mean(), bs.mean())
        print(
            f"| {name} | {ious.mean():.3f} | {ks.mean():.3f} | {fs.mean():.2f} | "
            f"{bs.mean():.3f} | {rho(ks):.2f} | {rho(fs):.2f} | {rho(bs):.2f} | "
            f"{prec:.2f} | {rec:.2f} |"
        )
    by = {
        "IoU": sorted(summary, key=lambda n: -summary[n][0]),
        "k": sorted(summary, key=lambda n: -summary[n][1]),
        "f": sorted(summary, key=lambda n: summary[n][2]),
        "b": sorted(summary, key=lambda n: summary[n][3]),
    }
    print()
    for k, order in by.items():
        print(f"ranking by {k}: {' > '.join(order)}")


def _study(name: str, frames, tracker, gt_boxes_at) -> tuple[str, tuple[float, ...]]:
    """Per (frame, track) rows of k/f/b beside the track's best IoU with a ground-truth box
    (0 for a false positive); the row of the Markdown table and the means for the ranking."""
    from granvid.types import iou_matrix

    sc = TrustScorer()
    ks, fs, bs, ious, flags = [], [], [], [], []
    for f in frames:
        tracks = [t for t in tracker.update(f) if t.state.value != "occluded"]
        rows = sc.update(f.image, {t.id: t.box for t in tracks})
        if not rows:
            continue
        g = gt_boxes_at(f.index)
        by_id = {t.id: t.box for t in tracks}
        for r in rows:
            b = by_id[r["id"]].as_array()[None]
            iou = float(iou_matrix(b, g).max()) if len(g) else 0.0
            ks.append(r["k"])
            fs.append(r["f"])
            bs.append(r["b"])
            flags.append(r["flagged"])
            ious.append(iou)
    if not ious:
        return f"| {name} | – | no track rows | | | | | | | |", (np.nan,) * 4
    ks, fs, bs, ious, flags = map(np.array, (ks, fs, bs, ious, flags))
    bad = ious < 0.5
    tp = int(np.sum(flags & bad))
    prec = tp / flags.sum() if flags.sum() else float("nan")
    rec = tp / bad.sum() if bad.sum() else float("nan")

    def rho(x):
        return spearmanr(x, ious).statistic if np.ptp(x) > 0 and np.ptp(ious) > 0 else np.nan

    row = (
        f"| {name} | {len(ious)} | {ious.mean():.3f} | {ks.mean():.3f} | {fs.mean():.2f} | "
        f"{bs.mean():.3f} | {rho(ks):.2f} | {rho(fs):.2f} | {rho(bs):.2f} | "
        f"{prec:.2f} | {rec:.2f} |"
    )
    return row, (ious.mean(), ks.mean(), fs.mean(), bs.mean())


def multi_object() -> None:
    """TUD-Campus (MOT ground truth) and CDnet highway (boxes of the ground-truth mask's
    connected components, ≥ 50 px at 240 px height) with NRFT and MOG2+Norfair at 240 px."""
    from granvid.io.groundtruth import CDnetGroundTruth, read_mot
    from granvid.track.baselines import MOG2NorfairTracker
    from granvid.track.nrft import NRFTTracker

    print(
        "\n| sequence / method | rows | mean IoU | mean k | mean f | mean b | ρ(k, IoU) "
        "| ρ(f, IoU) | ρ(b, IoU) | flags P | flags R |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    root = DATA / "mot" / "TUD-Campus"
    if root.is_dir():
        src = open_source(root, height=240)
        gt = read_mot(root / "gt" / "gt.txt", zero_based=True).scaled(*src.scale)
        frames = list(src)
        for name, make in (("NRFT", NRFTTracker), ("MOG2+Norfair", MOG2NorfairTracker)):
            row, _ = _study(f"TUD-Campus / {name}", frames, make(), lambda i: gt.at(i + 1)[1])
            print(row)
    root = DATA / "cdnet_highway_dev"
    if root.is_dir():
        src = open_source(root / "input", height=240)
        cd = CDnetGroundTruth(root)
        frames = list(src)

        def gt_boxes(i: int) -> np.ndarray:
            return cd.boxes(i + 1, size=frames[0].image.shape[1::-1])

        a, b = cd.temporal_roi
        roi = [f for f in frames if a <= f.index + 1 <= b]
        for name, make in (("NRFT", NRFTTracker), ("MOG2+Norfair", MOG2NorfairTracker)):
            row, _ = _study(f"CDnet highway / {name}", roi, make(), gt_boxes)
            print(row)


def self_correction() -> None:
    """RE-SpTmp on Crossing with the Fig. 5.3 wrapper at several b_max."""
    from granvid.track import SelfCorrecting

    seq = DATA / "otb" / "data" / "Crossing"
    gt = read_otb(seq / "groundtruth_rect.txt", zero_based=True)
    frames = list(open_source(seq))
    print("\n| b_max | frames re-tracked | alternative kept | mean IoU | min IoU |")
    print("|---:|---:|---:|---:|---:|")
    for b_max in (None, 0.5, 0.2, 0.02, 0.01, 0.0):
        tr = RESpTmpTracker() if b_max is None else SelfCorrecting(RESpTmpTracker(), b_max=b_max)
        out = []
        for f in frames:
            t = tr.init(f, Box(*gt[0])) if f.index == 0 else tr.update(f)
            out.append(t.box.as_array())
        ov = otb_overlap(np.array(out), gt)
        n, k = getattr(tr, "corrections", 0), getattr(tr, "improved", 0)
        print(
            f"| {b_max if b_max is not None else 'off'} | {n} | {k} | {ov.mean():.3f} | "
            f"{ov.min():.3f} |"
        )


if __name__ == "__main__":
    main()
    multi_object()
    self_correction()
