"""``granvid describe SOURCE -o OUT``: what is in this video, in words whose reliability is
stated (book ch. 6, SPEC §6.3, Z-numbers).

Tracks are found and recognized by GrDLODT (``--method grdl``, the default; any other
unsupervised tracker's tracks are recognized by the same network), each region described as a
Z-number ``(category, certainty)``, the scene as ``(scene, certainty)`` by the rule bases
(``--rules FILE`` replaces the shipped ``zrules.json``), over ``--window`` frames too, and as
sentences ("a vehicle is very likely moving on a street"). Writes ``descriptions.jsonl``,
``descriptions.csv``, ``windows.csv``, ``tracks.txt``, ``report.html`` with ``--report``,
``described.mp4`` with ``--save-video`` and ``summary.json`` (``described_frames``,
``scenes``). Needs the dl extra.
"""

from __future__ import annotations

import argparse

from granvid.cli import command


@command("describe", "describe the scene in words with Z-numbers (ch. 6; needs the dl extra)")
def configure(p: argparse.ArgumentParser) -> None:
    from granvid.commands import _common as c

    c.add_source_args(p, height=240)
    c.add_output_args(p)
    c.add_tracker_args(p)
    p.set_defaults(method="grdl")
    p.add_argument("--weights", metavar="FILE",
                   help="the recognizer's weights (granvid train's; default: the shipped ones)",
                   )  # fmt: skip
    p.add_argument("--rules", metavar="FILE", help="Z-number rule bases (JSON, as zrules.json)")
    p.add_argument("--window", type=int, default=15, help="frames per windowed Z-number")
    p.add_argument("--report", action="store_true", help="write report.html")
    p.add_argument("--save-video", action="store_true", help="write described.mp4")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from granvid import outputs as o
    from granvid.commands import _common as c
    from granvid.io.writers import annotate
    from granvid.pipeline import Tracking
    from granvid.recognize import ZRules, require_torch
    from granvid.recognize.clutter import ClutterFilter, default_model
    from granvid.run import run as run_loop

    require_torch()
    rules = ZRules.load(args.rules)  # a bad rule file fails before the video is opened
    model = default_model(args.weights)
    if args.method == "grdl" and args.weights:
        args.param = [*(args.param or []), f"weights={args.weights}"]
    src, tracker, _ = c.open_tracking(args)
    if not isinstance(tracker.tracker, ClutterFilter):  # recognize every track, drop none
        tracker.tracker = ClutterFilter(tracker.tracker, model, drop=())  # (GrDLODT's own labels)
    out = c.output_folder(args)
    desc = o.Descriptions(out, rules, window=args.window, scale=src.scale)
    outs: list = [
        o.TrackFile(out, src.scale, backfill=args.backfill),
        o.TrackerInfo(tracker, args.method),
        desc,
    ]
    if args.save_video:

        def draw(s):  # noqa: ANN001, ANN202 - the recognized tracks, labelled
            tracks = [t for t in s.result.tracks if t.diagnostics.get("label")]
            return annotate(s.frame.image, tracks, frame_index=s.frame.index, color_by="id")

        outs.append(o.AnnotatedVideo(out / "described.mp4", src.fps, draw))
    if args.report:
        title = f"granvid describe — {Path(str(args.source)).name}"
        outs.append(o.Report(out / "report.html", title, [desc], footer=f"Source: {args.source}"))
    s = run_loop(src, Tracking(tracker), outs, command="describe", out=out, name=args.source,
                 desc=args.method, prime_frames=args.prime)  # fmt: skip
    scenes = ", ".join(f"{k} {v}" for k, v in sorted(s["scenes"].items(), key=lambda kv: -kv[1]))
    print(f"describe: {s['frames']} frames, {s['described_frames']} described "
          f"(scenes: {scenes or 'none'}) -> {out}")  # fmt: skip
    return 0
