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
    from granvid.evaluate import evaluate_masks, evaluate_mot, evaluate_otb

    if args.format == "mot":
        metrics, headline = evaluate_mot(args.gt, args.pred, length=args.length, mot17=args.mot17)
    elif args.format == "otb":
        metrics, headline = evaluate_otb(args.gt, args.pred)
    else:
        metrics, headline = evaluate_masks(args.gt, args.pred)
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
