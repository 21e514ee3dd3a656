"""Chapter 6: the granulated first convolution, GrDLODT tracking and the clutter filter.

    .venv/bin/python benchmarks/ch6_grdl.py [--frames 10] [--tracking] [--clutter]

* **First layer** (Book Tables 6.1-6.4 style): on synthetic `multi` frames at 320×240 and on
  CDnet highway / TUD-Campus frames at 240 px (when ``../shared/data`` is there), for first
  layers of 8 filters 3×3, 32 filters 7×7 and 96 filters 11×11 (AlexNet's first layer, with
  stride 1 and "same" padding), one thread: kernel evaluations and ms/frame of the ordinary
  convolution (``torch.nn.Conv2d``) and of the granulated one over equal 3×3 windows, quadtree
  blocks and spatio-color granules (Thr 30). The granulation's own cost is a column of its own
  (MOG2 on the same frames in the same run for scale).
* ``--inference``: the recognizer end to end (granulating each crop, the network, the softmax)
  on the held-back crops of ``granvid train`` (synthetic seed 3, OTB Crossing, CDnet highway
  760-900), for both networks (``small``, the shipped one: a 16 × 3×3 first layer;
  ``alexnet``: the book's 96 × 11×11) at pixel level and over each granulation, one thread,
  best of three: ms per crop and the speed-up over the same network at pixel level. With
  ``--weights DIR`` (folders ``DIR/ARCH-GRANULES`` of ``granvid train -o``) each row also
  prints that network's held-back accuracy from its ``evaluation.json``.
* ``--tracking``: GrDLODT (``granvid track --method grdl``) with its defaults (the granular
  evidence, whose granules are spatio-color), with the book's frame-difference evidence over each
  granulation, without the variable precision (``beta=0``: the upper approximation) and with the
  static hold, beside ``mog2-norfair`` and ``granular-norfair``, on the three real dev
  sequences at 240 px (:mod:`realdata`: CLEAR MOT / identity / HOTA at IoU 0.5; Crossing: the
  annotated walker covered), ms/frame and its ratio to MOG2 on the same frames in the same run.
* ``--clutter``: the clutter filter (:class:`granvid.recognize.clutter.ClutterFilter`) on every
  unsupervised tracker's tracks: a track is *true* when its box matches a ground-truth object at
  IoU ≥ 0.5 in at least half of its scored frames, else *false*; a track is *removed* when the
  filter drops it in more than half of them. Printed: true tracks kept and false tracks removed;
  then the conceptualizer's events (ch. 7) without and with the filter.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

import realdata as R
from ch4_real import score
from granvid.bench import mog2_ms, single_thread
from granvid.granules import Quadtree, SpatioColor, windows
from granvid.recognize.granulated import GranulatedConv2d
from granvid.synth import make_scene

LAYERS = ((8, 3), (32, 7), (96, 11))


def _granulate(name: str, img: np.ndarray):
    gray = img.mean(axis=2)
    if name == "3×3 windows":
        return windows(gray.shape, 3)
    if name == "quadtree":
        return Quadtree()(gray)
    return SpatioColor(30)(img)


def _ms(fn, repeat: int = 3) -> float:
    fn()
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return 1000 * best


def table(name: str, frames: list[np.ndarray]) -> None:
    H, W = frames[0].shape[:2]
    mog = mog2_ms(frames)
    print(f"\n{name}, {W}×{H}, {len(frames)} frames (MOG2 {mog:.2f} ms/frame)")
    print("| first layer | granules | granules / frame | evaluations | × fewer | granulation ms "
          "| layer ms | × pixel level's time |")  # fmt: skip
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    xs = [torch.from_numpy(f.astype(np.float32)).permute(2, 0, 1)[None] / 255 for f in frames]
    for filters, k in LAYERS:
        torch.manual_seed(0)
        conv = torch.nn.Conv2d(3, filters, k, padding=k // 2)
        with torch.no_grad():
            dense = np.mean([_ms(lambda x=x, c=conv: c(x)) for x in xs])
            full = H * W * filters
            print(
                f"| {filters}×{k}×{k} | pixel level | {H * W} | {full} | 1 | — | {dense:.2f} | 1 |"
            )
            layer = GranulatedConv2d(conv)
            for g_name in ("3×3 windows", "quadtree", "spatio-color"):
                grans = [_granulate(g_name, f) for f in frames]
                g_ms = np.mean([_ms(lambda f=f, m=g_name: _granulate(m, f), 1) for f in frames])
                layer.reset()
                for x, g in zip(xs, grans):
                    layer(x, g)
                ev = layer.evaluations / len(xs)
                ms = np.mean([_ms(lambda x=x, g=g, f=layer: f(x, g)) for x, g in zip(xs, grans)])
                n = np.mean([g.n for g in grans])
                print(f"| {filters}×{k}×{k} | {g_name} | {n:.0f} | {ev:.0f} | {full / ev:.0f} "
                      f"| {g_ms:.2f} | {ms:.2f} | {ms / dense:.2f} |")  # fmt: skip


def inference(weights: str | None) -> None:
    import json
    from pathlib import Path

    from granvid.commands.train import held_back
    from granvid.recognize.data import Crops, real_crops, synthetic_crops
    from granvid.recognize.network import ARCHS, GRANULES, GrNet

    parts = [synthetic_crops(seeds=(3,))]
    if R.DATA.is_dir():
        parts.append(real_crops(R.DATA))
    crops = Crops.concat(parts)
    crops = crops.select(np.array([held_back(s) for s in crops.source.astype(str)]))
    print(f"\nthe recognizer end to end on {len(crops)} held-back crops (32×32), one thread")
    print("| network | first layer | ms / crop | × faster than pixel level | held-back accuracy |")
    print("|---|---|---:|---:|---:|")
    for arch in ARCHS:
        best = {g: np.inf for g in GRANULES}
        for _ in range(3):
            for g in GRANULES:
                m = GrNet(g, arch=arch)
                m.probabilities(crops.x[:64], crops.aspect[:64])
                t0 = time.perf_counter()
                m.probabilities(crops.x, crops.aspect)
                best[g] = min(best[g], 1000 * (time.perf_counter() - t0) / len(crops))
        for g in GRANULES:
            acc = "—"
            ev = Path(weights or "") / f"{arch}-{g}" / "evaluation.json"
            if weights and ev.is_file():
                acc = f"{json.loads(ev.read_text())['accuracy']:.3f}"
            print(f"| {arch} | {g} | {best[g]:.3f} | {best['pixels'] / best[g]:.2f} | {acc} |")


SEQUENCES = {"TUD-Campus": R.tud, "CDnet highway": R.cdnet, "OTB Crossing": R.crossing}
TRACKERS = (
    ("grdl", {}),
    ("grdl", {"evidence": "difference"}),
    ("grdl", {"evidence": "difference", "granules": "quadtree"}),
    ("grdl", {"evidence": "difference", "granules": "windows"}),
    ("grdl", {"evidence": "difference", "beta": 0.0}),
    ("grdl", {"hold_static": True}),
    ("mog2-norfair", {}),
    ("granular-norfair", {}),
)


def _cell(r: dict) -> str:
    if "found" in r:
        return f"{r['found']:.3f} | {r['iou']:.3f} | — | {r['ids']}"
    return f"{r['MOTA']:.3f} | {r['IDF1']:.3f} | {r['HOTA']:.3f} | {r['IDSW']}"


def tracking() -> None:
    from granvid.track.registry import backfills, make_tracker

    for name, load in SEQUENCES.items():
        seq = load(240)
        if seq is None:
            print(f"\n{name}: not in ../shared/data, skipped")
            continue
        mog = mog2_ms([f.image for f in seq.frames])
        w, h = seq.size
        cols = ("found | mean IoU | — | ids" if name == "OTB Crossing"
                else "MOTA | IDF1 | HOTA | IDSW")  # fmt: skip
        print(f"\n{name} at {w}×{h}, {len(seq.frames)} frames (MOG2 {mog:.2f} ms/frame)")
        print(f"| tracker | {cols} | ms/frame | × MOG2 |\n|---|---:|---:|---:|---:|---:|---:|")
        for method, params in TRACKERS:
            r = score(
                seq,
                lambda m=method, p=params: make_tracker(m, params=p),
                backfill=backfills(method),
            )  # as granvid track writes its tracks
            label = method + "".join(f" {k}={v}" for k, v in params.items())
            print(f"| {label} | {_cell(r)} | {r['ms']:.1f} | {r['ms'] / mog:.2f} |", flush=True)


def clutter() -> None:
    from collections import Counter

    from granvid.recognize.clutter import ClutterFilter
    from granvid.track.registry import make_tracker
    from granvid.types import iou_matrix

    print("\n| sequence | tracker | true tracks kept | false tracks removed |\n|---|---|---:|---:|")
    for name, load in SEQUENCES.items():
        seq = load(240)
        if seq is None:
            print(f"| {name} | not in ../shared/data | | |")
            continue
        for method in ("grdl", "nrft", "mog2-norfair", "granular-norfair"):
            cf = R.primed(ClutterFilter(make_tracker(method)), seq.frames)  # as `track` does
            seen, hits, kept = Counter(), Counter(), Counter()
            inner_update = cf.inner.update

            def record(f, up=inner_update):  # noqa: ANN001, ANN202 - the unfiltered tracks
                record.tracks = up(f)
                return record.tracks

            cf.inner.update = record
            for f in seq.frames:
                out = {t.id for t in cf.update(f)}
                g = seq.gt_at(f.index)
                if g is None:
                    continue
                boxes = g[1][:1] if name == "OTB Crossing" else g[1]  # one annotated walker
                for t in record.tracks:
                    seen[t.id] += 1
                    hits[t.id] += bool(len(boxes)) and iou_matrix(
                        t.box.as_array()[None], boxes).max() >= 0.5  # fmt: skip
                    kept[t.id] += t.id in out
            true = {i for i in seen if hits[i] >= seen[i] / 2}
            tk = sum(kept[i] >= seen[i] / 2 for i in true)
            fr = sum(kept[i] < seen[i] / 2 for i in seen if i not in true)
            print(f"| {name} | {method} | {tk} of {len(true)} | {fr} of {len(seen) - len(true)} |",
                  flush=True)  # fmt: skip
    events()


def events() -> None:
    """The conceptualizer's events (book ch. 7) on each real sequence, without and with the
    clutter filter (:class:`~granvid.recognize.clutter.ConceptClutterFilter`). None of the
    three sequences has a sudden change, so every sudden-change event is false."""
    from granvid.concept import Conceptualizer
    from granvid.recognize.clutter import ConceptClutterFilter

    print("\n| sequence | events | events with --drop-clutter |\n|---|---:|---:|")
    for name, load in SEQUENCES.items():
        seq = load(240)
        if seq is None:
            continue
        counts = []
        for cz in (Conceptualizer(), ConceptClutterFilter(Conceptualizer())):
            R.primed(cz, seq.frames)  # as `conceptualize` does (motion granules: nothing)
            n = sum(e.type == "new" for f in seq.frames for e in cz.update(f).events)
            counts.append(n)
        print(f"| {name} | {counts[0]} | {counts[1]} |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=10)
    ap.add_argument("--tracking", action="store_true", help="GrDLODT on the real sequences")
    ap.add_argument("--clutter", action="store_true", help="the clutter filter's effect")
    ap.add_argument("--inference", action="store_true", help="the recognizer end to end")
    ap.add_argument("--weights", metavar="DIR", help="with --inference: DIR/ARCH-GRANULES runs")
    args = ap.parse_args()
    torch.set_num_threads(1)
    with single_thread():
        if args.inference:
            inference(args.weights)
            return
        if args.tracking or args.clutter:
            if args.tracking:
                tracking()
            if args.clutter:
                clutter()
            return
        s = make_scene("multi", frames=150, seed=1)
        table("synthetic multi", [s.render(t)[0] for t in range(30, 30 + args.frames)])
        for name, load in (("CDnet highway dev", R.cdnet), ("TUD-Campus", R.tud)):
            seq = load(240)
            if seq is None:
                print(f"\n{name}: not in ../shared/data, skipped")
                continue
            table(name, [f.image for f in seq.frames[20 : 20 + args.frames]])


if __name__ == "__main__":
    main()
