"""Chapter 4 tracking numbers: NRFT and the mog2-norfair baseline in one run.

    .venv/bin/python benchmarks/ch4_tracking.py

Synthetic scenes (150 frames, seed 1, 320×240; amodal ground truth, distractors ignored) and
TUD-Campus (../shared/data/mot, processed at 240 px height, ground truth scaled alike); CLEAR MOT
and identity measures at IoU 0.5 (granvid.metrics.mot, py-motmetrics' rules). Then whether the
crowd setting carries over: CDnet highway (detection measures) and OTB Crossing (one walker).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from scipy.optimize import linear_sum_assignment

from granvid.io import open_source
from granvid.io.groundtruth import read_mot
from granvid.metrics.mot import MOTAccumulator
from granvid.synth import make_scene
from granvid.track.baselines import MOG2NorfairTracker
from granvid.track.nrft import NRFTConfig, NRFTTracker
from granvid.types import Frame, iou_matrix

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"
SCENES = ("occlusion", "overlap", "appear", "stop-go", "sudden-change", "random-motion", "multi")
KEYS = ("MOTA", "IDF1", "IDSW", "MT", "ML", "Rcll", "Prcn")


def _row(name: str, m: dict, ms: float) -> str:
    vals = " | ".join(f"{m[k]:.3f}" if isinstance(m[k], float) else str(m[k]) for k in KEYS)
    return f"| {name} | {vals} | {ms:.1f} |"


def _matched(gt: np.ndarray, det: np.ndarray) -> int:
    """Boxes of ``det`` matched one to one (maximum total IoU) to ``gt`` at IoU ≥ 0.5."""
    if not len(gt) or not len(det):
        return 0
    iou = iou_matrix(gt, det)
    r, c = linear_sum_assignment(-iou)
    return int((iou[r, c] >= 0.5).sum())


def _run(make, frames, gt_at, det_quality: list | None = None) -> tuple[dict, float]:
    """Run a tracker; with ``det_quality`` (a list) also append, per frame, the ground-truth
    boxes, the tracker's detections (its object map's regions) and how many of them match a
    ground-truth box one to one at IoU ≥ 0.5."""
    tr = make()
    acc = MOTAccumulator()
    t0 = time.perf_counter()
    for f in frames:
        ts = tr.update(f)
        oi, ob = gt_at(f.index)
        acc.update(
            oi, ob, [t.id for t in ts], np.array([t.box.as_array() for t in ts]).reshape(-1, 4)
        )
        if det_quality is not None:
            det_quality.append((len(ob), len(tr.detections), _matched(ob, tr.detections)))
    return acc.summary(), 1000 * (time.perf_counter() - t0) / len(frames)


def table_4_1(out: Path) -> str:
    """Book Table 4.1 style, per object: frames NRFT needed to label it (its P), the corner RMSE
    of the box when labelled (RMSE_L) and the mean corner RMSE while tracked (RMSE_P); plus a
    frame strip like Fig. 4.7."""
    import cv2

    from granvid.io.writers import annotate
    from granvid.metrics.tracking import corner_rmse

    lines = [
        "| scene | object | P (frames to label) | RMSE_L (px) | RMSE_P (px) | frames tracked |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for sc in ("occlusion", "overlap", "appear"):
        s = make_scene(sc, frames=150, seed=1)
        tr = NRFTTracker()
        hist: dict[int, dict[int, np.ndarray]] = {}
        strip = []
        for t in range(150):
            img = s.render(t)[0]
            ts = tr.update(Frame(t, t / 15, img))
            for k in ts:
                hist.setdefault(k.id, {})[t] = k.box.as_array()
            if sc == "occlusion" and t in (40, 52, 58, 70):
                strip.append(annotate(img, ts, frame_index=t))
        if strip:
            cv2.imwrite(
                str(out / "ch4_occlusion_strip.png"),
                cv2.cvtColor(np.hstack(strip), cv2.COLOR_RGB2BGR),
            )
        for obj in s.objects:
            gt = {
                t: np.array(r["amodal"])
                for t, recs in enumerate(s.records)
                for r in recs
                if r["id"] == obj.id
            }
            if not gt:
                continue
            from granvid.types import Box

            def hits(i: int, gt=gt, hist=hist) -> list[int]:
                return [
                    t
                    for t in sorted(set(hist[i]) & set(gt))
                    if Box(*hist[i][t]).iou(Box(*gt[t])) >= 0.3
                ]

            best = max(hist, key=lambda i: len(hits(i)), default=None)
            common = hits(best) if best is not None else []
            if not common:
                lines.append(f"| {sc} | {obj.id} | — | — | — | 0 |")
                continue
            first = common[0]
            e = corner_rmse(
                np.array([hist[best][t] for t in common]), np.array([gt[t] for t in common])
            )
            lines.append(
                f"| {sc} | {obj.id} | {first - min(gt)} | {e[0]:.1f} | {e.mean():.1f} "
                f"| {len(common)} |"
            )
    return "\n".join(lines)


def main() -> None:
    out = Path("docs/results")
    out.mkdir(parents=True, exist_ok=True)
    print(table_4_1(out) + "\n")
    head = "| run | " + " | ".join(KEYS) + " | ms/frame |"
    print(head + "\n|---|" + "---:|" * (len(KEYS) + 1))
    for sc in SCENES:
        s = make_scene(sc, frames=150, seed=1)
        frames = [Frame(t, t / 15, s.render(t)[0]) for t in range(150)]
        for name, make in (("nrft", NRFTTracker), ("mog2-norfair", MOG2NorfairTracker)):
            m, ms = _run(make, frames, _synthetic_gt(s))
            print(_row(f"{sc} / {name}", m, ms))
    trackers = {
        "nrft": NRFTTracker,
        "nrft (crowd)": lambda: NRFTTracker(NRFTConfig.crowd()),
        "mog2-norfair": MOG2NorfairTracker,
    }
    print("\n| the crowd setting on the synthetic scenes | MOTA | IDF1 |\n|---|---:|---:|")
    for sc in SCENES:
        s = make_scene(sc, frames=150, seed=1)
        frames = [Frame(t, t / 15, s.render(t)[0]) for t in range(150)]
        m, _ = _run(trackers["nrft (crowd)"], frames, _synthetic_gt(s))
        print(f"| {sc} | {m['MOTA']:.3f} | {m['IDF1']:.3f} |")
    root = DATA / "mot" / "TUD-Campus"
    if root.is_dir():
        src = open_source(root, height=240)
        gt = read_mot(root / "gt" / "gt.txt", zero_based=True).scaled(*src.scale)
        frames = list(src)
        quality = {}
        print("\n" + head + "\n|---|" + "---:|" * (len(KEYS) + 1))
        for name, make in trackers.items():
            q: list = []
            m, ms = _run(make, frames, lambda i: gt.at(i + 1), q)
            print(_row(f"TUD-Campus / {name}", m, ms))
            n_gt, n_det, tp = np.array(q).sum(axis=0)
            quality[name] = (tp / n_gt, tp / max(n_det, 1), n_det / len(frames))
        print("\nTUD-Campus detections (the object map's regions, IoU >= 0.5 one to one):")
        print("| tracker | recall | precision | regions/frame |\n|---|---:|---:|---:|")
        for name, (r, p, k) in quality.items():
            print(f"| {name} | {r:.3f} | {p:.3f} | {k:.1f} |")
        tud_strip(frames, gt, trackers)
    cdnet_check(trackers)
    crossing_check(trackers)


def _synthetic_gt(s):
    def gt_at(i: int):
        recs = [r for r in s.records[i] if r["kind"] != "distractor"]
        return [r["id"] for r in recs], np.array([r["amodal"] for r in recs]).reshape(-1, 4)

    return gt_at


def tud_strip(frames, gt, trackers) -> None:
    """Frames 20, 40, 60: ground truth, NRFT (crowd setting) and mog2-norfair, one row each."""
    import cv2

    from granvid.io.writers import annotate
    from granvid.types import Box, Track

    names = ("nrft (crowd)", "mog2-norfair")
    live = {n: trackers[n]() for n in names}
    cols = []
    for f in frames:
        out = {n: tr.update(f) for n, tr in live.items()}
        if f.index in (20, 40, 60):
            ids, boxes = gt.at(f.index + 1)
            gts = [Track(int(i), Box(*b)) for i, b in zip(ids, boxes)]
            rows = [
                annotate(f.image, gts, frame_index=f.index, label="ground truth", color_by="id")
            ]
            rows += [annotate(f.image, out[n], label=n, color_by="id") for n in names]
            cols.append(np.vstack(rows))
    cv2.imwrite("docs/results/ch4_tud_strip.png", cv2.cvtColor(np.hstack(cols), cv2.COLOR_RGB2BGR))


def cdnet_check(trackers) -> None:
    """Does the crowd setting carry over to other real video? CDnet highway (cars), frames
    470–900 at 240 px: boxes of the ground-truth mask's components (≥ 50 px, no identities),
    so detection measures only — recall, precision and MODA = 1 − (FN + FP)/GT at IoU 0.5."""
    from granvid.io.groundtruth import CDnetGroundTruth

    root = DATA / "cdnet_highway_dev"
    if not root.is_dir():
        return
    frames = list(open_source(root / "input", height=240))
    cd = CDnetGroundTruth(root)
    a, b = cd.temporal_roi
    size = frames[0].image.shape[1::-1]
    print("\n| CDnet highway 470–900 | recall | precision | MODA |\n|---|---:|---:|---:|")
    for name, make in trackers.items():
        tr = make()
        tp = fp = fn = 0
        for f in frames:
            ts = tr.update(f)
            if not a <= f.index + 1 <= b:
                continue
            g = cd.boxes(f.index + 1, size=size)
            d = np.array([t.box.as_array() for t in ts]).reshape(-1, 4)
            k = _matched(g, d)
            tp, fp, fn = tp + k, fp + len(d) - k, fn + len(g) - k
        print(
            f"| {name} | {tp / (tp + fn):.3f} | {tp / max(tp + fp, 1):.3f} | "
            f"{1 - (fp + fn) / (tp + fn):.3f} |"
        )


def crossing_check(trackers) -> None:
    """Does the crowd setting carry over to another pedestrian sequence? OTB *Crossing* (static
    camera, 360×240, 120 frames) annotates one walker among several, so only that walker is
    scored: the share of frames where a track given out covers it at IoU ≥ 0.5, how many ids
    did, and how many tracks a frame holds (the others are unannotated, not known false)."""
    from granvid.io.groundtruth import read_otb

    root = DATA / "otb" / "data" / "Crossing"
    if not root.is_dir():
        return
    frames = list(open_source(root / "img"))
    gt = read_otb(root / "groundtruth_rect.txt")
    print("\n| OTB Crossing (one annotated walker) | frames found | ids on it | tracks/frame |")
    print("|---|---:|---:|---:|")
    for name, make in trackers.items():
        tr = make()
        found, ids, rows = 0, set(), 0
        for f, g in zip(frames, gt):
            ts = tr.update(f)
            rows += len(ts)
            if ts:
                io = iou_matrix(g[None], np.array([t.box.as_array() for t in ts]))[0]
                k = int(np.argmax(io))
                if io[k] >= 0.5:
                    found += 1
                    ids.add(ts[k].id)
        print(f"| {name} | {found / len(gt):.3f} | {len(ids)} | {rows / len(gt):.2f} |")


if __name__ == "__main__":
    main()
