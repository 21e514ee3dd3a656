"""``granvid track SOURCE [--method M] -o OUT``: follow objects.

* ``re-sptmp`` (book ch. 2), ``csrt``, ``kcf`` start from a box (``--init-box`` or
  ``--init-gt``); ``--gt`` is an OTB ``groundtruth_rect.txt``; OTB one-pass evaluation.
* ``nrft`` (book ch. 4), the rule bases ``prb``, ``ngrrb``, ``ru``, ``nrbfg`` (book ch. 3;
  ``--depth`` adds a paired depth source) and the baselines ``mog2-norfair``,
  ``granular-norfair``, ``hog-norfair`` need no box; ``--gt`` is a MOTChallenge ``gt.txt``;
  CLEAR MOT, identity, HOTA.

Tracks go to ``tracks.txt`` (MOTChallenge) or ``tracks.jsonl`` in the source's pixels whatever
``--height``, so they compare directly with the sequence's own ground truth.
"""

from __future__ import annotations

import argparse

from granvid.cli import command


@command(
    "track",
    "track objects (nrft, rule bases, baselines unsupervised; re-sptmp, csrt, kcf from a box)",
)
def configure(p: argparse.ArgumentParser) -> None:
    from granvid.commands import _common as c

    c.add_source_args(p, height=240)
    c.add_output_args(p)
    c.add_tracker_args(p, from_box=True)
    p.add_argument("--gt", help="ground truth: OTB file for a from-box method, else MOT gt.txt")
    p.add_argument("--depth", help="paired depth video/folder (RGB-D): the rule bases' T_D, D_V "
                   "and ℵD attributes (prb, ngrrb, ru, nrbfg)")  # fmt: skip
    p.add_argument("--save-video", action="store_true", help="write tracks.mp4")
    p.add_argument("--format", choices=("mot", "json"), default="mot",
                   help="track file: tracks.txt (MOTChallenge) or tracks.jsonl")  # fmt: skip


def run(args: argparse.Namespace) -> int:
    from granvid import outputs as o
    from granvid.commands import _common as c
    from granvid.io.writers import annotate
    from granvid.pipeline import Tracking
    from granvid.run import run as run_loop

    src, tracker, single = c.open_tracking(args)
    out = c.output_folder(args)
    info = o.TrackerInfo(tracker, args.method)
    outs = [
        o.TrackFile(out, src.scale, args.format, args.backfill),
        info,
        o.Table(
            out / "frames.csv",
            ["frame", "tracks", "ms"],
            lambda s: {
                "frame": s.frame.index,
                "tracks": len(s.result.tracks),
                "ms": 1000 * s.seconds,
            },
        ),
    ]
    if args.gt:
        outs.append(
            o.OTBMeasures(args.gt, src.scale, out, last_index=src.last_index)
            if single
            else o.MOTMeasures(args.gt, src.scale, out, args.backfill)
        )
    if args.save_video:
        by = "state" if single else "id"
        outs.append(
            o.AnnotatedVideo(
                out / "tracks.mp4",
                src.fps,
                lambda s: annotate(
                    s.frame.image, s.result.tracks, frame_index=s.frame.index, color_by=by
                ),
            )
        )
    summary = run_loop(src, Tracking(tracker), outs, command="track", out=out,
                       name=args.source, desc=args.method,
                       extra=lambda: {"stabilized": bool(args.stabilize)},
                       prime_frames=args.prime)  # fmt: skip
    n, ids = summary["frames"], summary["tracks"]
    if not args.stabilize:
        c.camera_note("track", tracker.camera_motion_frames, n, "rerun with --stabilize")
    if not single:
        need = tracker.config.P + 1 if hasattr(tracker.config, "P") else 4
        c.track_notes(args.method, args.preset, n, ids, info.moving, need)
    keys = ("mean_iou", "success_auc", "precision_20", "MOTA", "IDF1", "IDSW")
    print(c.headline(f"{args.method}: {n} frames, {ids} track ids -> {out}", summary, keys))
    return 0
