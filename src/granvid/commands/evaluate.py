"""``granvid evaluate --gt GT --pred PRED [--format mot|otb|masks] -o OUT``: measures against
ground truth.

* ``mot``: MOTChallenge files; CLEAR MOT and identity (py-motmetrics' rules, IoU 0.5) and HOTA
  (TrackEval's rules; with ``--mot17`` its MOT17 preprocessing: distractor classes and the
  consider flag). Without ``--mot17``, ground-truth rows with consider = 0 are dropped.
* ``otb``: OTB rectangle files (one object); OTB one-pass evaluation.
* ``masks``: a CDnet-style ground-truth folder (``groundtruth/``, ``temporalROI.txt``) and a
  folder of predicted binary masks (``bin%06d.png``, as ``granvid segment`` writes; frames are
  1-based like CDnet's); CDnet measures.

Prints a table, writes ``metrics.json``/``metrics.csv`` and ``summary.json`` (every measure
under its usual name).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from granvid.cli import command


@command("evaluate", "measure predictions against ground truth (MOT, OTB, CDnet masks)")
def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("--gt", required=True, help="ground truth (file or CDnet folder)")
    p.add_argument("--pred", required=True, help="predictions (file or mask folder)")
    p.add_argument("--format", choices=("mot", "otb", "masks"), default="mot",
                   help="mot: MOTChallenge files; otb: one-object rectangles; masks: a CDnet "
                   "ground-truth folder and a folder of predicted masks")  # fmt: skip
    p.add_argument(
        "--mot17",
        action="store_true",
        help="MOT17 preprocessing (distractor classes, consider flag) as TrackEval",
    )
    from granvid.commands._common import add_length_arg, add_output_args

    add_length_arg(p, None, "sequence length in frames (default: the last frame in gt or pred)")
    add_output_args(p, required=False)


def run(args: argparse.Namespace) -> int:
    import csv
    import json

    from granvid.commands._common import check_length, output_folder
    from granvid.io.writers import write_summary

    t0 = time.perf_counter()
    check_length(args)
    out = output_folder(args) if args.output else None
    if args.format == "mot":
        metrics, headline = _mot(args)
    elif args.format == "otb":
        metrics, headline = _otb(args)
    else:
        metrics, headline = _masks(args)
    width = max(len(k) for k in metrics)
    for k, v in metrics.items():
        print(f"{k:>{width}}  {v:.6g}" if isinstance(v, float) else f"{k:>{width}}  {v}")
    if out is not None:
        (out / "metrics.json").write_text(json.dumps(metrics, indent=2, default=float) + "\n")
        with open(out / "metrics.csv", "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["metric", "value"])
            w.writerows(metrics.items())
        write_summary(
            out,
            {
                "command": "evaluate",
                "source": str(args.pred),
                "seconds": round(time.perf_counter() - t0, 3),
                **headline,
                "metrics": metrics,
                "files": {"metrics": str(out / "metrics.json"), "table": str(out / "metrics.csv")},
            },
        )
    return 0


def _mot(args: argparse.Namespace):
    import numpy as np

    from granvid.io.groundtruth import read_mot
    from granvid.metrics.hota import HOTAAccumulator, mot_preprocess
    from granvid.metrics.mot import MOTAccumulator

    gt = read_mot(args.gt)
    pred = read_mot(args.pred)
    n = args.length or int(max(gt.frame.max(initial=0), pred.frame.max(initial=0)))
    if args.mot17:
        frames = mot_preprocess(gt, pred, n)
    else:
        g = gt.select(gt.conf != 0)
        frames = []
        for t in range(1, n + 1):
            gi, gb = g.at(t)
            pi, pb = pred.at(t)
            frames.append((gi, gb, pi, pb))
    acc, hacc = MOTAccumulator(), HOTAAccumulator()
    for gi, gb, pi, pb in frames:
        acc.update(gi, gb, pi, pb)
        hacc.update(gi, gb, pi, pb)
    m = acc.summary()
    h = hacc.summary()
    out = {k: (float(v) if isinstance(v, float | np.floating) else int(v)) for k, v in m.items()}
    for k in ("HOTA", "DetA", "AssA", "DetRe", "DetPr", "AssRe", "AssPr", "LocA"):
        out[k] = float(h[f"{k}_AUC"])
    headline = {
        "MOTA": out["MOTA"],
        "IDF1": out["IDF1"],
        "IDSW": out["IDSW"],
        "HOTA": out["HOTA"],
        "frames": n,
        "tracks": len(set(pred.id.tolist())),
    }
    return out, headline


def _otb(args: argparse.Namespace):
    from granvid.errors import ParameterError
    from granvid.io.groundtruth import read_otb
    from granvid.metrics.tracking import otb_ope

    gt, pred = read_otb(args.gt), read_otb(args.pred)
    if len(pred) != len(gt):
        raise ParameterError(
            f"{args.pred} has {len(pred)} boxes, {args.gt} has {len(gt)}; "
            "OTB compares the same frames"
        )
    s = otb_ope(pred, gt).summary()
    return s, {k: s[k] for k in ("mean_iou", "success_auc", "precision_20")} | {"frames": len(gt)}


def _masks(args: argparse.Namespace):
    import cv2

    from granvid.errors import SourceError
    from granvid.io.groundtruth import CDnetGroundTruth
    from granvid.io.sources import read_image
    from granvid.metrics import CDnetAccumulator

    gt = CDnetGroundTruth(args.gt)
    pred_dir = Path(args.pred)
    if not pred_dir.is_dir():
        raise SourceError(f"{pred_dir}: not a folder of predicted masks")
    acc = CDnetAccumulator(gt.roi)
    missing = []
    for f in gt.evaluable_frames():
        p = pred_dir / f"bin{f:06d}.png"
        if not p.is_file():
            missing.append(f)
            continue
        m = read_image(p, cv2.IMREAD_GRAYSCALE)
        if m is None:
            raise SourceError(f"{p}: cannot read mask")
        acc.update(m > 127, gt.labels(f))
    if not acc.per_frame:
        raise SourceError(f"{pred_dir}: no bin%06d.png mask for any evaluated frame")
    s = acc.summary()
    s["frames_missing"] = len(missing)
    return s, {k: float(s[k]) for k in ("F", "Re", "Pr", "PWC")} | {"frames": len(acc.per_frame)}
