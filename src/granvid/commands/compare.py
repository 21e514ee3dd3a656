"""``granvid compare SOURCE --methods nrft,mog2-norfair,re-sptmp -o OUT``: run several trackers
on one video and tabulate how far each can be trusted (book Tables 5.2–5.8 style).

Per method: its tracks (``OUT/<method>/tracks.txt``), the ground-truth-free indices k, f, b
averaged over tracks and frames and the share of flagged frames (:class:`TrustScorer`), the time
per frame, and with ``--gt`` (MOTChallenge ``gt.txt``) MOTA, IDF1 and HOTA. ``re-sptmp`` needs
``--init-gt`` (OTB file) or ``--init-box``. Writes ``trust.md``, ``trust.csv`` and
``summary.json``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from granvid.cli import command


@command("compare", "run several trackers and write the trustability table")
def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("source", help="video file or frame folder")
    p.add_argument(
        "--methods",
        default="nrft,mog2-norfair",
        help="comma separated: nrft, mog2-norfair, granular-norfair, hog-norfair, re-sptmp, "
        "csrt, kcf (the last three start from --init-gt / --init-box)",
    )
    p.add_argument("--gt", help="MOTChallenge gt.txt for the ground-truth columns")
    p.add_argument("--init-gt", help="from-box methods: OTB ground truth; its first box starts")
    p.add_argument("--init-box", help="from-box methods: x,y,w,h of the target, first frame")
    p.add_argument("--height", type=int, help="processing height")
    p.add_argument("-o", "--output", required=True, help="output folder")


def run(args: argparse.Namespace) -> int:
    import csv

    import numpy as np

    from granvid.commands._common import init_box, mot_rows
    from granvid.errors import ParameterError
    from granvid.io import open_source
    from granvid.io.groundtruth import read_mot
    from granvid.io.writers import MOTWriter, write_summary
    from granvid.metrics.hota import HOTAAccumulator
    from granvid.metrics.mot import MOTAccumulator
    from granvid.metrics.trust import TrustScorer
    from granvid.track.registry import METHODS, make_tracker, needs_box

    t0 = time.perf_counter()
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    bad = [m for m in methods if m not in METHODS]
    if bad or not methods:
        raise ParameterError(f"--methods takes {', '.join(METHODS)}; got {args.methods!r}")
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for method in methods:
        src = open_source(args.source, height=args.height)
        sx, sy = src.scale
        gt = None
        if args.gt:
            table = read_mot(args.gt, zero_based=True)
            gt = table.select(table.conf != 0).scaled(sx, sy)
        init = init_box(args, src.scale) if needs_box(method) else None
        tracker = make_tracker(method, init=init)
        scorer = TrustScorer()
        acc, hacc = MOTAccumulator(), HOTAAccumulator()
        ks, fs, bs, flagged, scored, n, secs, ids = [], [], [], 0, 0, 0, 0.0, set()
        (out / method).mkdir(exist_ok=True)
        with src, MOTWriter(out / method / "tracks.txt") as w:
            for f in src:
                t1 = time.perf_counter()
                tracks = tracker.update(f)
                secs += time.perf_counter() - t1
                n += 1
                ids |= {t.id for t in tracks}
                w.write(
                    f.index,
                    mot_rows(tracks, src.scale),
                )
                res = scorer.update(f.image, {t.id: t.box for t in tracks})
                if res:
                    scored += 1
                    flagged += any(r["flagged"] for r in res)
                    ks += [r["k"] for r in res]
                    fs += [r["f"] for r in res]
                    bs += [r["b"] for r in res]
                if gt is not None:
                    oi, ob = gt.at(f.index + 1)
                    hb = np.array([t.box.as_array() for t in tracks]).reshape(-1, 4)
                    acc.update(oi, ob, [t.id for t in tracks], hb)
                    hacc.update(oi, ob, [t.id for t in tracks], hb)

        def mean(v: list[float]) -> float:
            return float(np.mean(v)) if v else float("nan")

        row = {
            "method": method,
            "frames": n,
            "tracks": len(ids),
            "k": mean(ks),
            "f": mean(fs),
            "b": mean(bs),
            "flagged_share": flagged / scored if scored else float("nan"),
            "ms_per_frame": 1000 * secs / max(n, 1),
        }
        if gt is not None:
            m, h = acc.summary(), hacc.summary()
            row.update(
                {"MOTA": float(m["MOTA"]), "IDF1": float(m["IDF1"]), "HOTA": float(h["HOTA_AUC"])}
            )
        rows.append(row)
    keys = list(rows[0])
    with open(out / "trust.csv", "w", newline="") as fh:
        wr = csv.DictWriter(fh, keys)
        wr.writeheader()
        wr.writerows(rows)
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in rows:
        lines.append(
            "| "
            + " | ".join(f"{r[k]:.3f}" if isinstance(r[k], float) else str(r[k]) for k in keys)
            + " |"
        )
    (out / "trust.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    write_summary(
        out,
        {
            "command": "compare",
            "source": str(args.source),
            "frames": rows[0]["frames"],
            "seconds": round(time.perf_counter() - t0, 3),
            "files": {"table": str(out / "trust.md"), "csv": str(out / "trust.csv")},
        },
    )
    return 0
