"""``granvid segment SOURCE --method M -o OUT``: foreground masks, per-frame CSV, CDnet table."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from granvid.cli import command


@command("segment", "segment every frame (rough entropy, Otsu, TPE, LDD, MOG2, KNN, granular)")
def configure(p: argparse.ArgumentParser) -> None:
    from granvid.commands._common import add_source_args
    from granvid.segment.registry import SEGMENTERS

    add_source_args(p)
    p.add_argument("--method", choices=list(SEGMENTERS), default="granular")
    p.add_argument("--window-size", type=int, default=4, help="window side for re-window")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--gt", help="CDnet-style ground-truth folder (groundtruth/, temporalROI.txt)")
    p.add_argument("--save-video", action="store_true", help="write segmentation.mp4")
    p.add_argument("--no-masks", action="store_true", help="do not write the PNG masks")


def run(args: argparse.Namespace) -> int:
    import cv2
    import numpy as np

    from granvid.commands._common import base_summary, parse_frames, progress
    from granvid.errors import ParameterError
    from granvid.io import open_source
    from granvid.io.groundtruth import CDnetGroundTruth
    from granvid.io.writers import CSVWriter, MaskWriter, VideoWriter, write_summary
    from granvid.metrics import CDnetAccumulator
    from granvid.segment.quality import beta_index, davies_bouldin
    from granvid.segment.registry import make_segmenter
    from granvid.types import to_gray

    t0 = time.perf_counter()
    start, stop = parse_frames(args.frames)
    kw = {"size": args.window_size} if args.method == "re-window" else {}
    seg = make_segmenter(args.method, **kw)
    gt = CDnetGroundTruth(args.gt) if args.gt else None
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    acc = CDnetAccumulator(gt.roi if gt is not None else None) if gt is not None else None
    masks = None if args.no_masks else MaskWriter(out / "masks", prefix="bin")
    table = CSVWriter(out / "frames.csv", ["frame", "threshold", "beta", "db", "foreground", "ms"])
    files = {"frames_csv": str(out / "frames.csv")}
    if masks is not None:
        files["masks"] = str(masks.folder)
    video = None
    n = 0
    seconds = 0.0
    interrupted = False
    src = open_source(args.source, start=start, stop=stop, step=args.step, height=args.height)
    try:
        if gt is not None:
            gh, gw = gt.labels(gt.frames[0]).shape
            if src.size != (gw, gh):
                raise ParameterError(
                    f"ground truth is {gw}x{gh} but frames are "
                    f"{src.size[0]}x{src.size[1]}; drop --height"
                )
        for f in progress(src, total=src.frame_count, desc=args.method):
            t1 = time.perf_counter()
            m = seg.apply(f)
            dt = time.perf_counter() - t1
            seconds += dt
            n += 1
            g = to_gray(f.image)
            fg = int(np.count_nonzero(m))
            both = 0 < fg < m.size
            table.write(
                {
                    "frame": f.index,
                    "threshold": getattr(seg, "threshold", None),
                    "beta": beta_index(g, m) if both else float("nan"),
                    "db": davies_bouldin(g, m) if both else float("nan"),
                    "foreground": fg,
                    "ms": 1000 * dt,
                }
            )
            if masks is not None:
                masks.write(f.index + 1, m)
            if acc is not None and gt is not None:
                a, b = gt.temporal_roi
                if a <= f.index + 1 <= b and f.index + 1 in gt.frames:
                    acc.update(m, gt.labels(f.index + 1))
            if args.save_video:
                if video is None:
                    video = VideoWriter(out / "segmentation.mp4", src.fps, src.size)
                    files["video"] = str(out / "segmentation.mp4")
                vis = f.image.copy()
                vis[m] = (0.45 * vis[m] + 0.55 * np.array([255, 40, 40])).astype(np.uint8)
                cv2.putText(
                    vis,
                    f"{args.method} frame {f.index}",
                    (4, 12),
                    cv2.FONT_HERSHEY_SIMPLEX,
                    0.4,
                    (255, 255, 255),
                    1,
                    cv2.LINE_AA,
                )
                video.write(vis)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        src.close()
        table.close()
        if video is not None:
            video.close()
        summary = base_summary(
            "segment", args.source, n, seconds, t0, src.size, files, interrupted, src.frame_count
        )
        if acc is not None and acc.per_frame:
            res = acc.summary()
            summary.update({k: round(float(res[k]), 6) for k in ("F", "Re", "Pr", "PWC")})
            import json

            (out / "cdnet.json").write_text(
                json.dumps({"method": args.method, **res}, indent=2) + "\n"
            )
            files["cdnet"] = str(out / "cdnet.json")
        write_summary(out, summary)
    if interrupted:
        raise KeyboardInterrupt
    line = f"{args.method}: {n} frames -> {out}"
    if "F" in summary:
        line += (
            f"  F={summary['F']:.4f} Re={summary['Re']:.4f} Pr={summary['Pr']:.4f} "
            f"PWC={summary['PWC']:.3f}"
        )
    print(line)
    return 0
