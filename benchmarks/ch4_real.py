"""Chapter 4 on real video: NRFT against the trackers a user would pick instead, one run.

    .venv/bin/python benchmarks/ch4_real.py [--heights 240,480,0] [--methods nrft,nrft:crowd,...]
        [--sequences ...] [--synthetic [--h264]] [--strip] [--prime K] [--[no-]backfill]

Every tracker's background model starts from the median of the sequence's first ``--prime``
frames (default: ``granvid track``'s, 60), as the CLI starts it on a file; ``--prime 0``
starts it from the first frame. The boxes measured are those the track file holds: NRFT's
confirmed tracks from the first frame they were seen, the others' from their confirmation
(:data:`granvid.track.registry.BACKFILLED`; ``--backfill`` / ``--no-backfill``: every
method's the one way).

Every unsupervised tracker of :mod:`granvid.track.registry` with its default preset (``nrft``:
``granular``; ``nrft:book`` is the book's reading), on the real
static-camera dev sequences of ``../shared/data`` (:mod:`realdata`: TUD-Campus with its
MOTChallenge ground truth, CDnet highway dev with the MOT ground truth derived from its masks,
OTB Crossing's one annotated walker), at each processing height (0: the source's own size;
``granvid track`` processes at 240 by default). CLEAR MOT / identity / HOTA at IoU 0.5 as
``granvid track --gt`` computes them; Crossing: the share of frames a track covers the walker
at IoU ≥ 0.5, the mean best IoU and the ids that did. ms/frame on one thread. ``hog-norfair``
runs its detector at 480 px whatever the processing height, so it is timed at 240 only, and it
is a pedestrian detector: it is not run on the highway's cars. A method is ``NAME``,
``NAME:PRESET`` or ``NAME:PRESET:KEY=VALUE+KEY=VALUE`` (``nrft:book:drift=false``: the
parameters of ``granvid track --param``). ``--synthetic --h264`` also runs every synthetic seed
through the project's H.264 writer (libx264, CRF 20, 4:2:0, what a camera or a phone gives) and
reports both MOTAs.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import realdata as R
from granvid.bench import single_thread
from granvid.metrics.hota import HOTAAccumulator
from granvid.metrics.mot import MOTAccumulator
from granvid.outputs.tracks import TrackBoxes
from granvid.track.registry import UNSUPERVISED, backfills, make_tracker

SEQUENCES = {"TUD-Campus": R.tud, "CDnet highway": R.cdnet, "OTB Crossing": R.crossing}


def maker(spec: str):  # noqa: ANN201 - a tracker factory
    """``NAME[:PRESET[:KEY=VALUE+...]]`` → a function that builds that tracker (module
    docstring), as ``granvid track --method NAME --preset PRESET --param KEY=VALUE`` does."""
    from granvid.commands._common import parse_params
    from granvid.track.registry import param_defaults

    name, _, rest = spec.partition(":")
    preset, _, kv = rest.partition(":")
    params = parse_params(param_defaults(name), [x for x in kv.split("+") if x])

    def make():  # noqa: ANN202
        return make_tracker(name, preset or None, params=params)

    make.method = name  # whose track file is backfilled by default (:func:`score`)
    return make


def _h264(frames: list) -> list:
    """The frames after an H.264 round trip through :class:`granvid.io.writers.VideoWriter`."""
    import tempfile
    from pathlib import Path

    from granvid.io import open_source
    from granvid.io.writers import VideoWriter
    from granvid.types import Frame

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "scene.mp4"
        h, w = frames[0].image.shape[:2]
        writer = VideoWriter(path, 15.0, (w, h))
        for f in frames:
            writer.write(f.image)
        writer.close()
        with open_source(path) as src:
            return [Frame(f.index, f.timestamp, f.image) for f in src]


def score(seq: R.Sequence, make, prime: int | None = None, backfill: bool | None = None) -> dict:
    """Run one tracker over a sequence and measure it (module docstring); its background
    primed by the first ``prime`` frames (:func:`realdata.primed`; default the CLI's); the
    boxes measured are those ``granvid track`` writes (``backfill``: a confirmed track's from
    where it was first seen, :class:`granvid.outputs.tracks.TrackBoxes`; ``None``: the
    default of the method :func:`maker` built, :func:`granvid.track.registry.backfills`)."""
    if backfill is None:
        backfill = backfills(make.method)
    tr = R.primed(make(), seq.frames, prime)
    got = TrackBoxes(backfill)
    t0 = time.perf_counter()
    for f in seq.frames:
        got.add(f.index, tr.update(f))
    ms = 1000 * (time.perf_counter() - t0) / len(seq.frames)
    acc, hota, cover = MOTAccumulator(), HOTAAccumulator(), []
    for f in seq.frames:
        g = seq.gt_at(f.index)
        if g is None:
            continue
        ids, boxes = g
        tid, tb = got.at(f.index)
        acc.update(ids, boxes, tid, tb)
        hota.update(ids, boxes, tid, tb)
        if len(boxes):
            cover.append((boxes[0], tid, tb))
    if seq.name == "OTB Crossing":
        return {**R.covering(cover), "ms": ms}
    m, h = acc.summary(), hota.summary()
    keys = {"MOTA": m["MOTA"], "IDF1": m["IDF1"], "HOTA": h["HOTA_AUC"], "IDSW": m["IDSW"]}
    return {**keys, "ms": ms}


def _cell(r: dict) -> str:
    if "found" in r:
        return f"{r['found']:.3f} | {r['iou']:.3f} | {r['ids']}"
    return f"{r['MOTA']:.3f} | {r['IDF1']:.3f} | {r['HOTA']:.3f} | {r['IDSW']}"


def highway_strip(at=(520, 640, 760, 880), out="docs/results/ch4_highway_strip.png") -> None:
    """Where NRFT's defaults still fail on the highway: frames ``at`` (0-based) at 240 px, rows
    the derived ground truth, nrft and granular-norfair (boxes coloured by id)."""
    import cv2

    from granvid.io.writers import annotate
    from granvid.types import Box, Track

    seq = R.cdnet(240)
    if seq is None:
        return
    names = ("nrft", "granular-norfair")
    live = {n: R.primed(make_tracker(n), seq.frames) for n in names}
    cols = []
    for f in seq.frames[: max(at) + 1]:
        got = {n: tr.update(f) for n, tr in live.items()}
        if f.index not in at:
            continue
        ids, boxes = seq.gt_at(f.index)
        gts = [Track(int(i), Box(*b)) for i, b in zip(ids, boxes)]
        rows = [annotate(f.image, gts, frame_index=f.index, label="ground truth", color_by="id")]
        rows += [annotate(f.image, got[n], label=n, color_by="id") for n in names]
        cols.append(np.vstack(rows))
    cv2.imwrite(out, cv2.cvtColor(np.hstack(cols), cv2.COLOR_RGB2BGR))
    print(f"\nstrip: {out}")


def synthetic_seeds(
    methods: list[str],
    seeds=(0, 1, 2, 3),
    h264: bool = False,
    prime: int | None = None,
    backfill: bool | None = None,
) -> None:
    """MOTA (and identity switches) of each method on the synthetic scenes of
    ``ch4_tracking.py`` and the demo's ``occlusion+sudden-change``, 150 frames, per seed: a
    setting must hold on every seed, not on the one it was looked at on. ``h264``: each cell
    also after an H.264 round trip (``MOTA/IDSW · H.264 MOTA``)."""
    from ch4_tracking import SCENES, _run, _synthetic_gt
    from granvid.synth import make_scene
    from granvid.types import Frame

    scenes = (*SCENES, "occlusion+sudden-change")
    what = "MOTA/IDSW per seed" + (", then after H.264" if h264 else "")
    print(f"\nsynthetic scenes, seeds {seeds} ({what})")
    print("| tracker | scene | " + " | ".join(f"seed {k}" for k in seeds) + " | mean |")
    print("|---|---|" + "---:|" * (len(seeds) + 1))
    for m in methods:
        make = maker(m)
        bf = backfills(make.method, backfill)
        means, means264 = [], []
        for sc in scenes:
            vals, cells = [], []
            for seed in seeds:
                s = make_scene(sc, frames=150, seed=seed)
                frames = [Frame(t, t / 15, s.render(t)[0]) for t in range(150)]
                with single_thread():
                    r, _ = _run(make, frames, _synthetic_gt(s), prime=prime, backfill=bf)
                    r2 = (_run(make, _h264(frames), _synthetic_gt(s), prime=prime,
                               backfill=bf)[0] if h264 else None)  # fmt: skip
                vals.append((r["MOTA"], r2["MOTA"] if r2 else float("nan")))
                after = f" · {r2['MOTA']:.3f}" if r2 else ""
                cells.append(f"{r['MOTA']:.3f}/{r['IDSW']}{after}")
            mean, mean264 = np.mean(vals, axis=0)
            if sc in SCENES:
                means.append(mean)
                means264.append(mean264)
            tail = f"{mean:.3f}" + (f" · {mean264:.3f}" if h264 else "")
            print(f"| {m} | {sc} | {' | '.join(cells)} | {tail} |", flush=True)
        tail = f"{np.mean(means):.3f}" + (f" · {np.mean(means264):.3f}" if h264 else "")
        print(f"| {m} | mean of the {len(SCENES)} scenes | | | | | {tail} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--heights", default="240,480,0")
    ap.add_argument("--methods", default=",".join((*UNSUPERVISED, "nrft:book", "nrft:crowd")))
    ap.add_argument("--sequences", default=",".join(SEQUENCES),
                    help="comma separated, of: " + ", ".join(SEQUENCES))  # fmt: skip
    ap.add_argument("--strip", action="store_true", help="also write ch4_highway_strip.png")
    ap.add_argument("--synthetic", action="store_true",
                    help="also the synthetic scenes on seeds 0-3 (no hog-norfair)")  # fmt: skip
    ap.add_argument("--h264", action="store_true",
                    help="with --synthetic: each seed also after an H.264 round trip")  # fmt: skip
    ap.add_argument("--prime", type=int, default=None,
                    help="frames that prime the background models (default: the CLI's "
                    "--prime; 0: from the first frame)")  # fmt: skip
    ap.add_argument("--backfill", action=argparse.BooleanOptionalAction, default=None,
                    help="measure every tracker's confirmed tracks from where they were first "
                    "seen (--backfill) or from their confirmation (--no-backfill); default: "
                    "each method's, as the CLI writes its track file")  # fmt: skip
    args = ap.parse_args()
    unknown = [n for n in args.sequences.split(",") if n not in SEQUENCES]
    if unknown:
        ap.error(f"unknown sequence(s) {unknown}; choose from: {', '.join(SEQUENCES)}")
    if args.strip:
        highway_strip()
    methods = [m for m in args.methods.split(",") if m]
    if args.synthetic:
        synthetic_seeds([m for m in methods if m != "hog-norfair"], h264=args.h264,
                        prime=args.prime, backfill=args.backfill)  # fmt: skip
    for h in (int(v) for v in args.heights.split(",")):
        for name in args.sequences.split(","):
            seq = SEQUENCES[name](h or None)
            if seq is None:
                print(f"\n{name}: not in ../shared/data, skipped")
                continue
            w, hh = seq.size
            crossing = name == "OTB Crossing"
            cols = "found | mean IoU | ids" if crossing else "MOTA | IDF1 | HOTA | IDSW"
            print(f"\n{name} at {w}x{hh} ({len(seq.frames)} frames)")
            print(f"| tracker | {cols} | ms/frame |\n|---|" + "---:|" * (cols.count("|") + 2))
            for m in methods:
                if m == "hog-norfair" and (name == "CDnet highway" or h not in (240,)):
                    continue
                with single_thread():
                    r = score(seq, maker(m), args.prime, args.backfill)
                print(f"| {m} | {_cell(r)} | {r['ms']:.1f} |", flush=True)


if __name__ == "__main__":
    main()
