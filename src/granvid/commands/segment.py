"""``granvid segment SOURCE --method M -o OUT``: foreground masks, per-frame CSV, CDnet table.

Writes ``masks/bin%06d.png`` (1-based, CDnet's naming), ``frames.csv`` (threshold, the β and
Davies–Bouldin indices, foreground pixels, ms per frame), ``segmentation.mp4`` with
``--save-video`` and, with ``--gt`` (a CDnet folder), ``cdnet.json`` and F/Re/Pr/PWC in
``summary.json``.
"""

from __future__ import annotations

import argparse

from granvid.cli import command


@command("segment", "segment every frame (rough entropy, Otsu, TPE, LDD, MOG2, KNN, granular)")
def configure(p: argparse.ArgumentParser) -> None:
    from granvid.commands import _common as c
    from granvid.segment.registry import SEGMENTERS

    c.add_source_args(p)
    c.add_output_args(p)
    p.add_argument("--method", choices=list(SEGMENTERS), default="granular",
                   help="the segmenter (granvid.segment.registry)")  # fmt: skip
    p.add_argument("--window-size", type=int, default=4, help="window side for re-window")
    p.add_argument("--gt", help="CDnet-style ground-truth folder (groundtruth/, temporalROI.txt)")
    p.add_argument("--save-video", action="store_true", help="write segmentation.mp4")
    p.add_argument("--no-masks", action="store_true", help="do not write the PNG masks")


def run(args: argparse.Namespace) -> int:
    from granvid import outputs as o
    from granvid.commands import _common as c
    from granvid.io import open_source
    from granvid.outputs.segment import SEGMENT_FIELDS, overlay, segment_row
    from granvid.run import run as run_loop
    from granvid.segment.registry import make_segmenter

    out = c.output_folder(args)
    seg = make_segmenter(args.method, **({"size": args.window_size}
                                         if args.method == "re-window" else {}))  # fmt: skip
    start, stop = c.parse_frames(args.frames)
    src = open_source(args.source, start=start, stop=stop, step=args.step, height=args.height)
    with src:
        outs = [o.Table(out / "frames.csv", SEGMENT_FIELDS, segment_row(seg))]
        if args.gt:
            outs.append(o.CDnetMeasures(args.gt, src.size, out, args.method))
        if not args.no_masks:
            outs.append(o.MaskFiles(out / "masks"))
        if args.save_video:
            outs.append(o.AnnotatedVideo(out / "segmentation.mp4", src.fps, overlay(args.method)))
        s = run_loop(src, seg.apply, outs, command="segment", out=out, name=args.source,
                     desc=args.method, prime_frames=args.prime, primer=seg)  # fmt: skip
    print(c.headline(f"{args.method}: {s['frames']} frames -> {out}", s, ("F", "Re", "Pr", "PWC")))
    return 0
