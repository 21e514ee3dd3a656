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

import realdata as R
from granvid.io import open_source
from granvid.io.groundtruth import read_mot
from granvid.metrics.mot import MOTAccumulator
from granvid.outputs.tracks import TrackBoxes
from granvid.synth import make_scene
from granvid.track.baselines import MOG2NorfairTracker
from granvid.track.nrft import NRFTConfig, NRFTTracker
from granvid.track.registry import backfills
from granvid.types import Frame, iou_matrix

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"
SCENES = ("occlusion", "overlap", "appear", "stop-go", "sudden-change", "random-motion", "multi")
KEYS = ("MOTA", "IDF1", "IDSW", "MT", "ML", "Rcll", "Prcn")


def _row(name: str, m: dict, ms: float) -> str:
    vals = " | ".join(f"{m[k]:.3f}" if isinstance(m[k], float) else str(m[k]) for k in KEYS)
    return f"| {name} | {vals} | {ms:.1f} |"


def _matched(gt: np.ndarray, det: np.ndarray) -> np.ndarray:
    """Which boxes of ``gt`` a box of ``det`` matches one to one (maximum total IoU) at
    IoU ≥ 0.5 (boolean, one per ``gt`` box)."""
    hit = np.zeros(len(gt), bool)
    if len(gt) and len(det):
        iou = iou_matrix(gt, det)
        r, c = linear_sum_assignment(-iou)
        hit[r[iou[r, c] >= 0.5]] = True
    return hit


def _isolated(gt: np.ndarray, gap: float) -> np.ndarray:
    """Which boxes of ``gt`` (x y w h) have no other box within ``gap`` pixels: the book's
    assumption (i) for initial labelling (§4.5.1, "no moving object should get occluded or
    overlapped"), with NRFT's ``join`` as the gap (closer regions are one object)."""
    near = iou_matrix(gt + np.array([-gap, -gap, 2 * gap, 2 * gap]), gt) > 0
    np.fill_diagonal(near, False)
    return ~near.any(axis=1)


def _run(
    make,
    frames,
    gt_at,
    det_quality: list | None = None,
    prime: int | None = None,
    *,
    backfill: bool,
) -> tuple[dict, float]:
    """Run a tracker, its background primed by the first ``prime`` frames as ``granvid
    track`` primes it (:func:`realdata.primed`), and measure the boxes ``granvid track``
    writes (``backfill``: a confirmed track's from where it was first seen,
    :class:`granvid.outputs.tracks.TrackBoxes`); with ``det_quality`` (a list) also append,
    per frame, the ground-truth boxes, how many detections the tracker had (its object map's
    regions), and which ground-truth boxes a detection and a track reported in that frame
    match one to one at IoU ≥ 0.5."""
    tr = R.primed(make(), frames, prime)
    got = TrackBoxes(backfill)
    t0 = time.perf_counter()
    for f in frames:
        ts = tr.update(f)
        got.add(f.index, ts)
        if det_quality is not None:
            tb = np.array([t.box.as_array() for t in ts]).reshape(-1, 4)
            ob = gt_at(f.index)[1]
            det_quality.append(
                (ob, len(tr.detections), _matched(ob, tr.detections), _matched(ob, tb))
            )
    ms = 1000 * (time.perf_counter() - t0) / len(frames)
    acc = MOTAccumulator()
    for f in frames:
        acc.update(*gt_at(f.index), *got.at(f.index))
    return acc.summary(), ms


def table_4_1(out: Path) -> str:
    """Book Table 4.1, per object: ``P``, the NRS filter's window (frames of history) when the
    object was labelled, and the frames from its appearance to its label; ``RMSE_L``, the corner
    RMSE of the box when labelled; ``RMSE_P``, as the book defines it, the corner RMSE of the
    location predicted for the next frame (``L̃``, the track's ``predicted_box`` there)
    against that frame's ground truth; and, beside them, the mean corner RMSE while tracked
    (what this table called RMSE_P before). Plus a frame strip like Fig. 4.7."""
    import cv2

    from granvid.io.writers import annotate
    from granvid.metrics.tracking import corner_rmse

    lines = [
        "| scene | object | P | frames to label | RMSE_L (px) | RMSE_P (px) | mean corner RMSE "
        "tracked (px) | frames tracked |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for sc in ("occlusion", "overlap", "appear"):
        s = make_scene(sc, frames=150, seed=1)
        tr = NRFTTracker()
        hist: dict[int, dict[int, np.ndarray]] = {}
        pred: dict[int, dict[int, np.ndarray]] = {}
        window: dict[int, int] = {}  # the filter's P when the track was first reported
        strip = []
        for t in range(150):
            img = s.render(t)[0]
            ts = tr.update(Frame(t, t / 15, img))
            for k in ts:
                hist.setdefault(k.id, {})[t] = k.box.as_array()
                window.setdefault(k.id, tr.P)
                if k.predicted_box is not None:
                    pred.setdefault(k.id, {})[t] = k.predicted_box.as_array()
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
                lines.append(f"| {sc} | {obj.id} | — | — | — | — | — | 0 |")
                continue
            first = common[0]
            e = corner_rmse(
                np.array([hist[best][t] for t in common]), np.array([gt[t] for t in common])
            )
            nxt = next((t for t in sorted(pred.get(best, {})) if t > first and t in gt), None)
            rp = ("—" if nxt is None
                  else f"{corner_rmse(pred[best][nxt][None], gt[nxt][None])[0]:.1f}")  # fmt: skip
            lines.append(
                f"| {sc} | {obj.id} | {window[best]} | {first - min(gt)} | {e[0]:.1f} | {rp} "
                f"| {e.mean():.1f} | {len(common)} |"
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
            m, ms = _run(make, frames, _synthetic_gt(s), backfill=backfills(name))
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
        m, _ = _run(trackers["nrft (crowd)"], frames, _synthetic_gt(s), backfill=backfills("nrft"))
        print(f"| {sc} | {m['MOTA']:.3f} | {m['IDF1']:.3f} |")
    root = DATA / "mot" / "TUD-Campus"
    if root.is_dir():
        src = open_source(root, height=240)
        gt = read_mot(root / "gt" / "gt.txt", zero_based=True).scaled(*src.scale)
        frames = list(src)
        quality, split = {}, {}
        print("\n" + head + "\n|---|" + "---:|" * (len(KEYS) + 1))
        for name, make in trackers.items():
            q: list = []
            bf = backfills(name.split()[0])
            m, ms = _run(make, frames, lambda i: gt.at(i + 1), q, backfill=bf)
            print(_row(f"TUD-Campus / {name}", m, ms))
            iso = np.concatenate([_isolated(g, NRFTConfig.join) for g, *_ in q])
            det = np.concatenate([d for *_, d, _ in q])
            trk = np.concatenate([k for *_, k in q])
            n_det = sum(n for _, n, *_ in q)
            quality[name] = (det.mean(), det.sum() / max(n_det, 1), n_det / len(frames))
            split[name] = [x[s].mean() for s in (iso, ~iso) for x in (det, trk)]
        print("\nTUD-Campus detections (the object map's regions, IoU >= 0.5 one to one):")
        print("| tracker | recall | precision | regions/frame |\n|---|---:|---:|---:|")
        for name, (r, p, k) in quality.items():
            print(f"| {name} | {r:.3f} | {p:.3f} | {k:.1f} |")
        print(
            f"\nTUD-Campus, the book's assumption (i): {iso.sum()} of {iso.size} person-frames"
            f" have no other person within {NRFTConfig.join} px (recall at IoU >= 0.5):"
        )
        print(
            "| tracker | isolated: detections | isolated: tracks | others: detections "
            "| others: tracks |\n|---|---:|---:|---:|---:|"
        )
        for name, vals in split.items():
            print(f"| {name} | " + " | ".join(f"{v:.3f}" for v in vals) + " |")
        tud_strip(frames, gt, trackers)
        isolated_walker_strip(frames, gt)
        separability(frames, gt)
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


def isolated_walker_strip(frames, gt, pid: int = 1, at=(4, 6, 8, 9, 11, 12)) -> None:
    """The defaults where the book's assumption (i) holds: TUD-Campus person ``pid`` (no other
    person near it over frames 0–23) at frames ``at``, cropped around it; top its ground-truth
    box, bottom NRFT's object map (lower approximation filled, upper outlined) and the map's
    regions (the detections a tentative track follows), numbered per frame."""
    import cv2

    from granvid.io.writers import annotate
    from granvid.types import Approximation, Box, Track

    tr = NRFTTracker()
    cols = []
    for f in frames[: max(at) + 1]:
        tr.update(f)
        if f.index not in at:
            continue
        ids, boxes = gt.at(f.index + 1)
        g = Box(*boxes[list(ids).index(pid)])
        low, upp = tr.filter_maps[0]
        regions = []
        for k, d in enumerate(tr.detections):
            inside = np.zeros_like(low)
            inside[Box(*d).pixel_slices(low.shape[1], low.shape[0])] = True
            regions.append(Track(k + 1, Box(*d), approx=Approximation(low & inside, upp & inside)))
        top = annotate(f.image, [Track(pid, g)], frame_index=f.index, color_by="id")
        bottom = annotate(f.image, regions, color_by="id", alpha=0.5)
        x0 = int(np.clip(g.x + g.w / 2 - 60, 0, f.image.shape[1] - 120))
        cols.append(np.vstack([top, bottom])[:, x0 : x0 + 120])
    cv2.imwrite(
        "docs/results/ch4_tud_isolated.png", cv2.cvtColor(np.hstack(cols), cv2.COLOR_RGB2BGR)
    )


def separability(frames, gt, pid: int = 1, thrs=(30.0, 15.0)) -> None:
    """The book's assumption (ii) (§4.5.1, object and background well separable in RGB) for
    TUD-Campus person ``pid`` at each spatio-colour ``Thr``: the share of the pixels down the
    middle third of his box (jacket: 15–50 % of its height, trousers: 55–95 %) whose granule
    lies mostly (> 50 %) outside the box, i.e. is shared with the background; mean over the
    frames he is in."""
    from granvid.granules import SpatioColor

    print(f"\nTUD-Campus person {pid}, pixels in granules shared with the background:")
    print("| Thr | jacket | trousers |\n|---|---:|---:|")
    for thr in thrs:
        granulate = SpatioColor(thr)
        shares: dict[str, list[float]] = {"jacket": [], "trousers": []}
        for f in frames:
            ids, boxes = gt.at(f.index + 1)
            if pid not in list(ids):
                continue
            x, y, w, h = np.round(boxes[list(ids).index(pid)]).astype(int)
            x, y = max(x, 0), max(y, 0)
            lab = granulate(f.image).labels
            n = int(lab.max()) + 1
            inside = np.bincount(lab[y : y + h, x : x + w].ravel(), minlength=n)
            outside = 1 - inside / np.maximum(np.bincount(lab.ravel(), minlength=n), 1)
            for part, (a, b) in {"jacket": (0.15, 0.5), "trousers": (0.55, 0.95)}.items():
                mid = lab[y + int(a * h) : y + int(b * h), x + w // 3 : x + 2 * w // 3]
                shares[part].append(float((outside[mid] > 0.5).mean()))
        print(f"| {thr:g} | {np.mean(shares['jacket']):.2f} | {np.mean(shares['trousers']):.2f} |")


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
            k = int(_matched(g, d).sum())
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
