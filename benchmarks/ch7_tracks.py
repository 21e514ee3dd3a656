"""Chapter 7: motion classes and events of *tracked* objects (``ConceptConfig.tracks()``)
against the motion-granule objects (the default), on CDnet highway and the synthetic
sudden-change scenes; the numbers of ``docs/results/ch7.md``, "Objects from tracks".

    .venv/bin/python benchmarks/ch7_tracks.py [--objects motion|tracks] [--tracker nrft]
        [--stable 0.75] [--jitter 2] [--run 3] [--only highway|synthetic]

``--objects tracks`` is :meth:`granvid.concept.ConceptConfig.tracks` with the options given
(``--stable 0`` keeps every box shift, ``--run`` is ``reversal_run``); ``--objects motion`` the
default conceptualizer.

Highway (``../shared/data/cdnet_highway_dev``, 240 px): the classes of the objects on
ground-truth vehicles (≥ 30 % of the box, frames 470-900) and elsewhere, and the sudden-change
events over the 900 frames (the sequence has none: every one is false). Synthetic (seeds 0-7,
150 frames): labelled sudden changes found within ±2 frames of an event's change frame, and the
events' precision, as ``ch7_concept.py`` measures them.
"""

from __future__ import annotations

import argparse
import collections
import sys
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import realdata as R  # noqa: E402
from granvid.concept import CONT_MOV, RND_MOV, SUDD_CHNG, ConceptConfig, Conceptualizer  # noqa: E402


def config(args) -> ConceptConfig:  # noqa: ANN001
    if args.objects == "motion":
        return ConceptConfig()
    return ConceptConfig.tracks(tracker=args.tracker, stable=args.stable, jitter=args.jitter,
                                reversal_run=args.run)  # fmt: skip


def highway(args) -> dict | None:  # noqa: ANN001
    from granvid.io import open_source
    from granvid.io.groundtruth import CDnetGroundTruth

    root = R.DATA / "cdnet_highway_dev"
    if not (root / "input").is_dir():
        print("CDnet highway not in ../shared/data: skipped", file=sys.stderr)
        return None
    cd = CDnetGroundTruth(root)
    a, b = cd.temporal_roi
    cz = Conceptualizer(config(args))
    stat = {"vehicle": collections.Counter(), "other": collections.Counter()}
    events, n, spent = [], 0, 0.0
    with open_source(root / "input", height=240) as src:
        for f in src:
            n += 1
            fc = cz.update(f)
            spent += fc.seconds
            events += [e.info["change_frame"] for e in fc.events if e.type == "new"]
            if not a <= f.index + 1 <= b:
                continue
            m = cv2.resize((cd.labels(f.index + 1) == 255).astype(np.uint8), src.size,
                           interpolation=cv2.INTER_NEAREST)  # fmt: skip
            for o in fc.objects:
                rs, cs = o.box.pixel_slices(*src.size)
                sub = m[rs, cs]
                stat["vehicle" if sub.size and sub.mean() >= 0.3 else "other"][o.motion_class] += 1
    ms = 1000 * spent / n  # the conceptualizer's own time (its tracker included)
    for k, c in stat.items():
        tot = sum(c.values()) or 1
        print(
            f"highway {k}: {sum(c.values())} object-frames, "
            + ", ".join(f"{x} {100 * c[x] / tot:.0f} %" for x in (CONT_MOV, RND_MOV, SUDD_CHNG))
        )
    print(f"highway: {len(events)} sudden-change events in {n} frames "
          f"({1000 * len(events) / n:.1f} per 1000) at {events}; {ms:.1f} ms/frame")  # fmt: skip
    return {"classes": stat, "events": events, "frames": n, "ms": ms}


def synthetic(args) -> dict:  # noqa: ANN001
    from ch7_concept import sudden

    res = sudden(config(args))
    for sc, (tp, n, good, m) in res.items():
        prec = f"{good / m:.2f}" if m else "–"
        print(f"{sc}: found {tp}/{n}, precision {prec} ({m} events)")
    return res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", choices=("motion", "tracks"), default="tracks")
    ap.add_argument("--tracker", default="nrft")
    ap.add_argument("--stable", type=float, default=0.75)
    ap.add_argument("--jitter", type=float, default=2.0)
    ap.add_argument("--run", type=int, default=3)
    ap.add_argument("--only", choices=("highway", "synthetic"))
    args = ap.parse_args()
    what = "motion granules (the default)" if args.objects == "motion" else (
        f"tracks of {args.tracker}, stable {args.stable}, jitter {args.jitter}, reversal run "
        f"{args.run}")  # fmt: skip
    print(f"# objects: {what}")
    if args.only != "synthetic":
        highway(args)
    if args.only != "highway":
        synthetic(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
