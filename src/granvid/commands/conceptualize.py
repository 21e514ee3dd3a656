"""``granvid conceptualize SOURCE -o OUT [--save-video] [--report]``: what kind of motion is in
this video, and where does something happen? (book ch. 7)

Every moving thing is classed continuous (ContMov, red), random / noise (RndMov, purple) or
suddenly changed (SuddChng, green: a probable event), by motion entropy over two-layer motion
granules (:mod:`granvid.concept`), or with ``--objects tracks`` over the boxes of the tracks
of ``--tracker`` (default NRFT; :mod:`granvid.concept.tracks`). Writes ``events.jsonl``,
``frames.csv``, ``objects.csv``, ``highlights/*.jpg`` + ``highlights.csv`` (timecodes
HH:MM:SS.mmm), ``concept.mp4`` with ``--save-video`` (book Fig. 7.7 colours), ``report.html``
with ``--report`` and ``summary.json`` (``frames``, ``events``, ``event_frames``,
``highlights``, ``reduction``, ``fps``).
"""

from __future__ import annotations

import argparse

from granvid.cli import command


@command("conceptualize", "classify motion, flag probable events and highlight frames (ch. 7)")
def configure(p: argparse.ArgumentParser) -> None:
    from granvid.commands import _common as c

    c.add_source_args(p)
    c.add_output_args(p)
    p.add_argument("--save-video", action="store_true", help="write concept.mp4")
    p.add_argument("--report", action="store_true", help="write report.html")
    c.add_events_gt_arg(p)
    p.add_argument("--P", type=int, default=6, dest="P_max",
                   help="frames of history P_max (book §7.2.1)")  # fmt: skip
    p.add_argument("--objects", choices=("motion", "tracks"), default="motion",
                   help="the moving objects: motion granules (Algorithm 5, default) or the "
                   "tracks of --tracker (ConceptConfig.tracks)")  # fmt: skip
    p.add_argument("--tracker", default="nrft", metavar="METHOD",
                   help="with --objects tracks: a granvid track method that needs no box "
                   "(default nrft)")  # fmt: skip


def run(args: argparse.Namespace) -> int:
    import sys
    from pathlib import Path

    from granvid import outputs as o
    from granvid.commands import _common as c
    from granvid.concept import Conceptualizer
    from granvid.io import open_source
    from granvid.io.writers import annotate
    from granvid.run import run as run_loop

    out = c.output_folder(args)
    from granvid.concept import ConceptConfig

    if args.objects == "tracks":
        cz = Conceptualizer(ConceptConfig.tracks(P_max=args.P_max, tracker=args.tracker))
    else:
        cz = Conceptualizer(P_max=args.P_max)
    start, stop = c.parse_frames(args.frames)
    src = open_source(args.source, start=start, stop=stop, step=args.step, height=args.height)

    def draw(s):  # noqa: ANN001, ANN202
        event = any(e.type == "new" for e in s.result.events)
        return annotate(s.frame.image, s.result.objects, frame_index=s.frame.index,
                        color_by="class", label="EVENT" if event else None)  # fmt: skip

    concept = c.concept_files(args, out, src, cz, end=cz.close, draw=draw)
    outs: list = [concept]
    if args.save_video:
        outs.append(o.AnnotatedVideo(out / "concept.mp4", src.fps, draw))
    if args.report:
        title = f"granvid conceptualize — {Path(str(args.source)).name}"
        outs.append(o.Report(out / "report.html", title, [concept],
                             footer=f"Source: {args.source}"))  # fmt: skip
    s = run_loop(src, cz.update, outs, command="conceptualize", out=out, name=args.source,
                 prime_frames=args.prime, primer=cz)  # fmt: skip
    if s["frames"] < 4:
        print(f"granvid conceptualize: note: {s['frames']} frame(s) read; motion granules need "
              "at least 4, so nothing could be classified", file=sys.stderr)  # fmt: skip
    print(
        f"conceptualize: {s['frames']} frames, {s['events']} events, {s['highlights']} highlight "
        f"frames ({100 * (s['reduction'] or 0):.1f} % need no further processing) -> {out}"
    )
    return 0
