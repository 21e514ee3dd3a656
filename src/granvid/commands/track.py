"""``granvid track SOURCE --method M -o OUT``: follow objects.

* ``re-sptmp`` (book ch. 2) starts from a box (``--init-box`` or ``--init-gt``); ``--gt`` is an
  OTB ``groundtruth_rect.txt``; measures: OTB one-pass evaluation.
* ``nrft`` (book ch. 4, experimental) and ``mog2-norfair`` (the usual baseline) need no box;
  ``--gt`` is a MOTChallenge ``gt.txt`` (rows with consider = 0 are ignored); measures: CLEAR MOT
  and identity (IoU 0.5), as py-motmetrics computes them.

Tracks go to ``tracks.txt`` (MOTChallenge, 1-based frames and pixels) or ``tracks.jsonl``, their
boxes in the source video's pixels whatever ``--height`` (as ``--init-box`` and ``--gt`` are
read), so the file compares directly with the sequence's own ground truth.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from granvid.cli import command


@command("track", "track objects (nrft and baselines unsupervised; re-sptmp, csrt, kcf from a box)")
def configure(p: argparse.ArgumentParser) -> None:
    from granvid.commands._common import add_source_args, add_tracker_args
    from granvid.track.registry import FROM_BOX, METHODS, UNSUPERVISED

    add_source_args(p, height=240)
    p.add_argument(
        "--method",
        choices=METHODS,
        default=None,
        help=f"unsupervised: {', '.join(UNSUPERVISED)}; from a box: {', '.join(FROM_BOX)} "
        "(default: re-sptmp when a box is given, else nrft)",
    )
    p.add_argument("--init-box", help="x,y,w,h of the target on the first frame (source pixels)")
    p.add_argument("--init-gt", help="OTB ground truth whose first box starts the tracker")
    p.add_argument(
        "--gt",
        help="ground truth to evaluate against (OTB for re-sptmp, MOTChallenge gt.txt otherwise)",
    )
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--save-video", action="store_true", help="write tracks.mp4")
    p.add_argument(
        "--format",
        choices=("mot", "json"),
        default="mot",
        help="track file format (tracks.txt or tracks.jsonl)",
    )
    add_tracker_args(p)
    p.add_argument(
        "--stabilize",
        action="store_true",
        help="register every frame onto the first (camera motion from sparse features + "
        "RANSAC) before tracking, boxes mapped back to the frame; without it a moving camera "
        "is only reported (camera_motion_frames in summary.json)",
    )
    p.add_argument(
        "--self-correct",
        type=float,
        metavar="B_MAX",
        help="re-sptmp: re-track frames whose b-index exceeds B_MAX (book Fig. 5.3)",
    )


def run(args: argparse.Namespace) -> int:

    from granvid.commands._common import (
        base_summary,
        camera_note,
        init_box,
        mot_rows,
        parse_frames,
        parse_params,
        progress,
        tracker_summary,
    )
    from granvid.io import open_source
    from granvid.io.sources import to_source
    from granvid.io.writers import (
        CSVWriter,
        JSONLinesWriter,
        MOTWriter,
        VideoWriter,
        annotate,
        write_summary,
    )
    from granvid.segment.camera import Stabilized
    from granvid.track.registry import make_tracker, needs_box, param_defaults

    t0 = time.perf_counter()
    if args.method is None:  # a box means one target from it; no box, every moving object
        args.method = "re-sptmp" if args.init_box or args.init_gt else "nrft"
    single = needs_box(args.method)
    params = parse_params(param_defaults(args.method), args.param)
    start, stop = parse_frames(args.frames)
    height = args.height or None  # 0: the source's own size
    src = open_source(args.source, start=start, stop=stop, step=args.step, height=height)
    sx, sy = src.scale
    init = init_box(args, src.scale, start)
    tracker = Stabilized(
        make_tracker(args.method, args.preset, params, init, self_correct=args.self_correct),
        register=args.stabilize,
    )
    evaluator = _Evaluator(args, single, sx, sy) if args.gt else None
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    writer = (
        MOTWriter(out / "tracks.txt")
        if args.format == "mot"
        else JSONLinesWriter(out / "tracks.jsonl")
    )
    per_frame = CSVWriter(out / "frames.csv", ["frame", "tracks", "ms"])
    files = {"tracks": str(writer.path), "frames_csv": str(out / "frames.csv")}
    video = None
    seconds = 0.0
    n = 0
    ids: set[int] = set()
    moving = 0  # frames in which nrft's object map held a region
    interrupted = False
    try:
        for f in progress(src, total=src.frame_count, desc=args.method):
            t1 = time.perf_counter()
            tracks = tracker.update(f)
            dt = time.perf_counter() - t1
            seconds += dt
            n += 1
            ids |= {t.id for t in tracks}
            moving += len(getattr(tracker, "detections", ())) > 0
            if args.format == "mot":
                writer.write(f.index, mot_rows(tracks, src.scale))
            else:
                for t in tracks:
                    writer.write(
                        {
                            "frame": f.index,
                            "id": t.id,
                            "box": to_source(t.box, src.scale),
                            "state": t.state.value,
                            **t.diagnostics,
                        }
                    )
            per_frame.write({"frame": f.index, "tracks": len(tracks), "ms": 1000 * dt})
            if evaluator is not None:
                evaluator.add(f.index, tracks)
            if args.save_video:
                if video is None:
                    video = VideoWriter(out / "tracks.mp4", src.fps, src.size)
                    files["video"] = str(out / "tracks.mp4")
                video.write(
                    annotate(
                        f.image, tracks, frame_index=f.index, color_by="state" if single else "id"
                    )
                )
    except KeyboardInterrupt:
        interrupted = True
    finally:
        src.close()
        writer.close()
        per_frame.close()
        if video is not None:
            video.close()
        summary = base_summary(
            "track", args.source, n, seconds, t0, src.size, files, interrupted, src.frame_count
        )
        summary["tracks"] = len(ids)
        summary.update(tracker_summary(tracker, args.method))
        summary["stabilized"] = bool(args.stabilize)
        if evaluator is not None and n:
            summary.update(evaluator.summary(out))
        write_summary(out, summary)
    if interrupted:
        raise KeyboardInterrupt
    import sys

    if not args.stabilize:
        camera_note("track", tracker.camera_motion_frames, n, "rerun with --stabilize")
    if not single:
        need = tracker.config.P + 1 if args.method == "nrft" else 4
        if n < need:
            print(
                f"granvid track: note: {n} frame(s) read; {args.method} needs at least {need} "
                f"to label an object, so no track could be made",
                file=sys.stderr,
            )
        elif args.method == "nrft" and not ids and moving:
            hint = "" if args.preset == "crowd" else "; for pedestrian crowds try --preset crowd"
            print(
                f"granvid track: note: nrft saw moving regions in {moving} of {n} frames but "
                f"confirmed no track (no region's corners moved consistently for P frames: "
                f"see docs/results/ch4.md){hint}",
                file=sys.stderr,
            )
        elif not ids and not moving:
            print(
                f"granvid track: note: nothing moves in the {n} frames ({args.method} found no "
                "moving region), so there is no track",
                file=sys.stderr,
            )
    line = f"{args.method}: {n} frames, {len(ids)} track ids -> {out}"
    for k in ("mean_iou", "success_auc", "precision_20", "MOTA", "IDF1", "IDSW"):
        if k in summary:
            line += (
                f"  {k}={summary[k]:.3f}"
                if isinstance(summary[k], float)
                else f"  {k}={summary[k]}"
            )
    print(line)
    return 0


class _Evaluator:
    """Ground-truth measures for the CLI: OTB for one object, CLEAR MOT/identity otherwise."""

    def __init__(self, args: argparse.Namespace, single: bool, sx: float, sy: float) -> None:
        from granvid.io.groundtruth import read_mot, read_otb, scale_boxes

        self.single, self.path = single, args.gt
        if single:
            self.gt = scale_boxes(read_otb(args.gt), sx, sy)
            self.rows: list = []
        else:
            table = read_mot(args.gt, zero_based=True)
            self.gt = table.select(table.conf != 0).scaled(sx, sy)
            from granvid.metrics.hota import HOTAAccumulator
            from granvid.metrics.mot import MOTAccumulator

            self.acc = MOTAccumulator()
            self.hota = HOTAAccumulator()

    def add(self, index: int, tracks: list) -> None:
        import numpy as np

        if self.single:
            self.rows.append((index, tracks[0].box.as_array() + np.array([1.0, 1.0, 0, 0])))
            return
        oi, ob = self.gt.at(index + 1)
        hb = np.array([t.box.as_array() for t in tracks]).reshape(-1, 4)
        self.acc.update(oi, ob, [t.id for t in tracks], hb)
        self.hota.update(oi, ob, [t.id for t in tracks], hb)

    def summary(self, out: Path) -> dict:
        import json

        import numpy as np

        from granvid.errors import ParameterError

        if self.single:
            from granvid.metrics.tracking import otb_ope

            idx = np.array([i for i, _ in self.rows])
            if idx.max() >= len(self.gt):
                raise ParameterError(
                    f"{self.path} has {len(self.gt)} boxes but the video has "
                    f"frame {idx.max()}; ground truth shorter than the video"
                )
            res = otb_ope(np.array([b for _, b in self.rows]), self.gt[idx])
            full = res.summary()
            (out / "otb.json").write_text(json.dumps(full, indent=2) + "\n")
            return {
                k: round(v, 6)
                for k, v in full.items()
                if k in ("mean_iou", "success_auc", "precision_20")
            }
        m = self.acc.summary()
        h = self.hota.summary()
        m.update({k: float(h[f"{k}_AUC"]) for k in ("HOTA", "DetA", "AssA", "LocA")})
        (out / "mot.json").write_text(json.dumps(m, indent=2, default=float) + "\n")
        return {
            "MOTA": round(float(m["MOTA"]), 6),
            "IDF1": round(float(m["IDF1"]), 6),
            "IDSW": int(m["IDSW"]),
            "HOTA": round(float(m["HOTA"]), 6),
        }
