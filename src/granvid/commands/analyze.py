"""``granvid analyze SOURCE -o OUT [--report] [--gt GT]``: the main job — unsupervised tracking
(NRFT, ch. 4), conceptualization (ch. 7) and ground-truth-free trust (ch. 5) in one pass.

Writes ``analysis.mp4`` (tracks coloured by id and labelled with their motion class, ``EVENT``
on frames with a new event), ``tracks.txt`` (MOTChallenge, 1-based), ``trust.csv`` (k, f, b per
track and frame), ``stages.csv`` (per-frame timing of the three stages), the files of
``granvid conceptualize`` (``events.jsonl``, ``frames.csv``, ``objects.csv``, ``highlights/``),
``report.html`` with ``--report`` and ``summary.json``; with ``--gt`` (MOT ``gt.txt``) the
tracking measures too; with ``--db FILE`` the events, their snapshots and the track summaries
go into the SQLite event database that ``granvid serve`` shows (``--camera`` names the camera);
the conceptualizer classes this run's own tracks (motion classes from their boxes, and each
track's ``new`` / ``end`` event; ``--objects motion``: the book's motion granules instead, as
``granvid conceptualize`` does by default). **[decision]** Tracks are the main job's default:
on the demo scene they find both labelled changes (motion granules one), on CDnet highway they
class 69 % of the vehicle object-frames ContMov (motion granules 4 %) with no false event
(motion granules: 5.6 per 1000 frames), on the synthetic sudden-change scenes they find more
(16/16 at precision 0.94 against 13/16 at 1.00; ``docs/results/ch7.md``). The tracker is
NRFT with its default preset (``granular``; ``--preset book`` for the book's reading).
"""

from __future__ import annotations

import argparse

from granvid.cli import command


@command("analyze", "the main job: track (NRFT), conceptualize and score trust in one pass")
def configure(p: argparse.ArgumentParser) -> None:
    from granvid.commands import _common as c

    c.add_source_args(p, height=240)
    c.add_output_args(p)
    c.add_tracker_args(p)
    p.add_argument("--report", action="store_true", help="write report.html")
    p.add_argument("--gt", help="MOTChallenge gt.txt to evaluate the tracks against")
    c.add_events_gt_arg(p)
    p.add_argument("--no-video", action="store_true", help="skip analysis.mp4")
    p.add_argument("--db", help="also store events, snapshots and tracks in this event database")
    p.add_argument("--camera", help="camera name in the event database (default: the source's)")
    p.add_argument("--objects", choices=("motion", "tracks"), default="tracks",
                   help="what the conceptualizer classes: this run's tracks (default; their "
                   "new / end events too) or the book's motion granules")  # fmt: skip


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from granvid import outputs as o
    from granvid.commands import _common as c
    from granvid.io.writers import annotate
    from granvid.outputs.report import StageTimes
    from granvid.pipeline import Analyzer
    from granvid.run import run as run_loop

    store = None
    if args.db:  # a bad database path fails before any work
        from granvid.store import EventStore

        store = EventStore(args.db)
    src, tracker, _ = c.open_tracking(args)
    out = c.output_folder(args)
    from granvid.concept import ConceptConfig, Conceptualizer

    concept = (
        Conceptualizer(ConceptConfig.tracks(), tracks_from=tracker)  # classes the tracks below
        if args.objects == "tracks"
        else Conceptualizer()
    )
    if args.drop_clutter:  # the events of clutter objects go too, labelled by the same network
        from granvid.recognize.clutter import ConceptClutterFilter

        concept = ConceptClutterFilter(concept, tracker.tracker.labels.model)
    analyzer = Analyzer(tracker=tracker, conceptualizer=concept)

    def draw(s):  # noqa: ANN001, ANN202
        event = any(e.type == "new" for e in s.result.events)
        return annotate(s.frame.image, s.result.tracks, frame_index=s.frame.index,
                        color_by="id", label="EVENT" if event else None)  # fmt: skip

    concept = c.concept_files(args, out, src, analyzer.concept, end=analyzer.concept.close,
                              draw=draw)  # fmt: skip
    trust, lives, stages = o.TrustFiles(out), o.TrackLives(), StageTimes(out)
    outs = [o.TrackFile(out, src.scale, backfill=args.backfill),
            o.TrackerInfo(tracker, args.method), trust, stages, concept, lives]  # fmt: skip
    if args.gt:
        outs.append(o.MOTMeasures(args.gt, src.scale, out, args.backfill))
    if not args.no_video:
        outs.append(o.AnnotatedVideo(out / "analysis.mp4", src.fps, draw))
    db = None
    if store is not None:
        from granvid.iot.runner import default_camera_name

        db = o.EventDB(store, camera=args.camera or default_camera_name(args.source),
                       source=str(args.source), scale=src.scale, draw=draw, lives=lives,
                       size=src.native_size, fps=src.fps)  # fmt: skip
        outs.append(db)
    if args.report:
        title = f"granvid analyze — {Path(str(args.source)).name}"
        outs.append(o.Report(out / "report.html", title, [lives, trust, concept, stages],
                             footer=f"Source: {args.source}"))  # fmt: skip
    s = run_loop(src, analyzer, outs, command="analyze", out=out, name=args.source,
                 extra=lambda: {"source_fps": src.fps}, prime_frames=args.prime)  # fmt: skip
    line = (
        f"analyze: {s['frames']} frames, {s['tracks']} tracks, {s['events']} events, "
        f"{s['highlights']} highlight frames, {len(s['flagged_frames'])} frames flagged"
    )
    print(c.headline(line, s, ("MOTA", "IDF1")) + f" -> {out}")  # fmt: skip
    c.camera_note("analyze", tracker.camera_motion_frames, s["frames"],
                  "granvid track --stabilize registers the frames")  # fmt: skip
    if "report" in s["files"]:
        print(f"report: {s['files']['report']}")
    return 0
