"""``granvid conceptualize SOURCE -o OUT [--save-video] [--report]``: what kind of motion is in
this video, and where does something happen? (book ch. 7)

Every moving thing is classed continuous (ContMov, red), random / noise (RndMov, purple) or
suddenly changed (SuddChng, green: a probable event), by motion entropy over two-layer motion
granules (:mod:`granvid.concept`). Writes ``events.jsonl``, ``frames.csv``, ``objects.csv``,
``highlights/*.jpg`` + ``highlights.csv`` (timecodes HH:MM:SS.mmm), ``concept.mp4`` with
``--save-video`` (book Fig. 7.7 colours), ``report.html`` with ``--report`` and
``summary.json`` (``frames``, ``events``, ``event_frames``, ``highlights``, ``reduction``,
``fps``).
"""

from __future__ import annotations

import argparse
import time

from granvid.cli import command


@command("conceptualize", "classify motion, flag probable events and highlight frames (ch. 7)")
def configure(p: argparse.ArgumentParser) -> None:
    from granvid.commands._common import add_source_args

    add_source_args(p)
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--save-video", action="store_true", help="write concept.mp4")
    p.add_argument("--report", action="store_true", help="write report.html")
    p.add_argument("--P", type=int, default=6, dest="P_max", help="frames of history (P_max)")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from granvid.commands._common import base_summary, parse_frames, progress
    from granvid.concept import Conceptualizer
    from granvid.concept.record import ConceptRecorder
    from granvid.io import open_source
    from granvid.io.report import write_report
    from granvid.io.writers import VideoWriter, annotate, write_summary

    t0 = time.perf_counter()
    start, stop = parse_frames(args.frames)
    src = open_source(args.source, start=start, stop=stop, step=args.step, height=args.height)
    out = Path(args.output)
    cz = Conceptualizer(P_max=args.P_max)
    rec = ConceptRecorder(out, scale=src.scale)
    files = rec.files
    video = None
    interrupted = False
    last = None
    try:
        for f in progress(src, total=src.frame_count, desc="conceptualize"):
            fc = cz.update(f)
            last = f
            shown = None
            if args.save_video or fc.events:
                shown = annotate(
                    f.image, fc.objects, frame_index=f.index, color_by="class",
                    label="EVENT" if any(e.type == "new" for e in fc.events) else None,
                )  # fmt: skip
            rec.add(f, fc, shown)
            if args.save_video:
                if video is None:
                    video = VideoWriter(out / "concept.mp4", src.fps, src.size)
                    files["video"] = str(out / "concept.mp4")
                video.write(shown)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        src.close()
        if last is not None:
            rec.add_end_events(cz.close(), last.index, last.timestamp)
        rec.close()
        if video is not None:
            video.close()
        files.update(rec.files)
        summary = base_summary(
            "conceptualize", args.source, rec.n, rec.seconds, t0, src.size, files, interrupted,
            src.frame_count,
        )  # fmt: skip
        summary.update(rec.summary())
        if args.report and rec.n:
            path = write_report(
                out / "report.html",
                f"granvid conceptualize — {Path(str(args.source)).name}",
                {
                    "frames": rec.n,
                    "events": rec.event_count,
                    "highlight frames": rec.highlights,
                    "no further processing": f"{100 * summary['reduction']:.1f} %",
                    "fps": summary["fps"],
                },
                rec.report_sections(summary["fps"]),
                footer=f"Source: {args.source}",
            )
            summary["files"]["report"] = str(path)
        write_summary(out, summary)
    if interrupted:
        raise KeyboardInterrupt
    if rec.n < 4:
        import sys

        print(
            f"granvid conceptualize: note: {rec.n} frame(s) read; motion granules need at "
            f"least 4, so nothing could be classified",
            file=sys.stderr,
        )
    print(
        f"conceptualize: {rec.n} frames, {rec.event_count} events, {rec.highlights} highlight "
        f"frames ({100 * (summary['reduction'] or 0):.1f} % need no further processing) -> {out}"
    )
    return 0
