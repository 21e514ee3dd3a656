"""``granvid analyze SOURCE -o OUT [--report] [--gt GT]``: the main job — unsupervised tracking
(NRFT, ch. 4), conceptualization (ch. 7) and ground-truth-free trust (ch. 5) in one pass.

Writes ``analysis.mp4`` (tracks coloured by id, labelled with their motion class; ``EVENT`` on
the frames where a sudden change is found), ``tracks.txt`` (MOTChallenge, 1-based),
``trust.csv`` (k, f, b per track and frame), ``stages.csv`` (per-frame timing of the three
stages), the conceptualization files of ``granvid conceptualize`` (``events.jsonl``,
``frames.csv``, ``objects.csv``, ``highlights/``), ``report.html`` with ``--report``, and
``summary.json``. With ``--gt`` (a MOTChallenge ``gt.txt``) the tracking measures too.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from granvid.cli import command


@command("analyze", "the main job: track (NRFT), conceptualize and score trust in one pass")
def configure(p: argparse.ArgumentParser) -> None:
    from granvid.commands._common import add_source_args, add_tracker_args
    from granvid.track.registry import UNSUPERVISED

    add_source_args(p, height=240)
    p.add_argument(
        "--method", choices=UNSUPERVISED, default="nrft", help="the tracker (default nrft)"
    )
    add_tracker_args(p)
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--report", action="store_true", help="write report.html")
    p.add_argument("--gt", help="MOTChallenge gt.txt to evaluate the tracks against")
    p.add_argument("--no-video", action="store_true", help="skip analysis.mp4")


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from granvid.commands._common import (
        base_summary,
        camera_note,
        mot_rows,
        parse_frames,
        parse_params,
        progress,
        tracker_summary,
    )
    from granvid.concept.record import ConceptRecorder
    from granvid.io import open_source
    from granvid.io.writers import CSVWriter, MOTWriter, VideoWriter, annotate, write_summary
    from granvid.pipeline import Analyzer
    from granvid.segment.camera import Stabilized
    from granvid.track.registry import make_tracker, param_defaults

    t0 = time.perf_counter()
    start, stop = parse_frames(args.frames)
    tracker = Stabilized(  # measures the camera's motion only: the book's methods assume none
        make_tracker(
            args.method, args.preset, parse_params(param_defaults(args.method), args.param)
        ),
        register=False,
    )
    height = args.height or None  # 0: the source's own size
    src = open_source(args.source, start=start, stop=stop, step=args.step, height=height)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    gt = None
    if args.gt:
        from granvid.io.groundtruth import read_mot
        from granvid.metrics.hota import HOTAAccumulator
        from granvid.metrics.mot import MOTAccumulator

        table = read_mot(args.gt, zero_based=True)
        gt = table.select(table.conf != 0).scaled(*src.scale)
        acc, hacc = MOTAccumulator(), HOTAAccumulator()
    analyzer = Analyzer(tracker=tracker)
    rec = ConceptRecorder(out, scale=src.scale)
    mot = MOTWriter(out / "tracks.txt")
    trust = CSVWriter(out / "trust.csv", ["frame", "id", "k", "f", "b", "flagged"])
    stages = CSVWriter(
        out / "stages.csv", ["frame", "tracks", "objects", "events", "ms_track", "ms_concept",
                             "ms_trust"],
    )  # fmt: skip
    files = {
        "tracks": str(out / "tracks.txt"),
        "trust": str(out / "trust.csv"),
        "stages": str(out / "stages.csv"),
        **rec.files,
    }
    video = None
    seconds = 0.0
    stage_s = {"track": 0.0, "concept": 0.0, "trust": 0.0}
    track_life: dict[int, dict] = {}
    trust_series: list[tuple[int, float, float, float, bool]] = []
    interrupted = False
    last = None
    try:
        for f in progress(src, total=src.frame_count, desc="analyze"):
            r = analyzer.update(f)
            last = f
            seconds += sum(r.timings.values())
            for k, v in r.timings.items():
                stage_s[k] += v
            mot.write(
                f.index,
                mot_rows(r.tracks, src.scale),
            )
            for row in r.trust:
                trust.write({"frame": f.index, **row, "flagged": int(row["flagged"])})
            if r.trust:
                trust_series.append(
                    (f.index, *(float(np.mean([x[c] for x in r.trust])) for c in "kfb"),
                     any(x["flagged"] for x in r.trust))
                )  # fmt: skip
            for t in r.tracks:
                life = track_life.setdefault(
                    t.id, {"first": f.index, "frames": 0, "classes": {}, "k": [], "b": []}
                )
                life["last"] = f.index
                life["frames"] += 1
                if t.motion_class:
                    life["classes"][t.motion_class] = life["classes"].get(t.motion_class, 0) + 1
                if "k" in t.diagnostics:
                    life["k"].append(t.diagnostics["k"])
                    life["b"].append(t.diagnostics["b"])
            stages.write(
                {
                    "frame": f.index,
                    "tracks": len(r.tracks),
                    "objects": len(r.concept.objects),
                    "events": sum(e.type == "new" for e in r.events),
                    **{f"ms_{k}": 1000 * v for k, v in r.timings.items()},
                }
            )
            event = any(e.type == "new" for e in r.events)
            shown = None
            if not args.no_video or event:
                shown = annotate(
                    f.image, r.tracks, frame_index=f.index, color_by="id",
                    label="EVENT" if event else None,
                )  # fmt: skip
            rec.add(f, r.concept, shown)
            if not args.no_video:
                if video is None:
                    video = VideoWriter(out / "analysis.mp4", src.fps, src.size)
                    files["video"] = str(out / "analysis.mp4")
                video.write(shown)
            if gt is not None:
                oi, ob = gt.at(f.index + 1)
                hb = np.array([t.box.as_array() for t in r.tracks]).reshape(-1, 4)
                acc.update(oi, ob, [t.id for t in r.tracks], hb)
                hacc.update(oi, ob, [t.id for t in r.tracks], hb)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        src.close()
        if last is not None:
            rec.add_end_events(analyzer.concept.close(), last.index, last.timestamp)
        for w in (rec, mot, trust, stages, video):
            if w is not None:
                w.close()
        files.update(rec.files)
        summary = base_summary("analyze", args.source, rec.n, seconds, t0, src.size, files,
                               interrupted, src.frame_count)  # fmt: skip
        summary["source_fps"] = src.fps
        summary["tracks"] = len(track_life)
        summary.update(tracker_summary(tracker, args.method))
        summary.update(rec.summary())
        summary["flagged_frames"] = [s[0] for s in trust_series if s[4]]
        measures = {}
        if gt is not None and rec.n:
            m, h = acc.summary(), hacc.summary()
            measures = {
                "MOTA": round(float(m["MOTA"]), 6),
                "IDF1": round(float(m["IDF1"]), 6),
                "IDSW": int(m["IDSW"]),
                "HOTA": round(float(h["HOTA_AUC"]), 6),
            }
            summary.update(measures)
        if args.report and rec.n:
            summary["files"]["report"] = str(
                _report(out, args, rec, summary, stage_s, track_life, trust_series, measures)
            )
        write_summary(out, summary)
    if interrupted:
        raise KeyboardInterrupt
    line = (
        f"analyze: {rec.n} frames, {len(track_life)} tracks, {rec.event_count} events, "
        f"{rec.highlights} highlight frames, {len(summary['flagged_frames'])} frames flagged"
    )
    if measures:
        line += f", MOTA {measures['MOTA']:.3f} IDF1 {measures['IDF1']:.3f}"
    print(line + f" -> {out}")
    camera_note(
        "analyze", tracker.camera_motion_frames, rec.n,
        "granvid track --stabilize registers the frames",
    )  # fmt: skip
    if "report" in summary["files"]:
        print(f"report: {summary['files']['report']}")
    return 0


def _report(out, args, rec, summary, stage_s, track_life, trust_series, measures) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from granvid.io.report import figure_img, table_html, write_report

    n = rec.n
    kpis = {
        "frames": n,
        "tracks": summary["tracks"],
        "events": summary["events"],
        "highlight frames": summary["highlights"],
        "no further processing": f"{100 * summary['reduction']:.1f} %",
        "frames flagged by trust": len(summary["flagged_frames"]),
        "fps": summary["fps"],
        **{k: (f"{v:.3f}" if isinstance(v, float) else v) for k, v in measures.items()},
    }
    rows = []
    for tid, life in sorted(track_life.items()):
        cls = max(life["classes"], key=life["classes"].get) if life["classes"] else "–"
        rows.append(
            [tid, life["first"], life["last"], life["frames"], cls,
             float(np.mean(life["k"])) if life["k"] else float("nan"),
             float(np.mean(life["b"])) if life["b"] else float("nan")]
        )  # fmt: skip
    sections = [
        (
            "Tracks (NRFT, book ch. 4)",
            table_html(
                [
                    "track",
                    "first frame",
                    "last frame",
                    "frames",
                    "main motion class",
                    "mean k (↑)",
                    "mean b (↓)",
                ],
                rows,
            )
            if rows
            else "<p>No track was confirmed.</p>",
        ),  # fmt: skip
    ]
    if trust_series:
        s = np.array([x[:4] for x in trust_series], float)
        fig, axes = plt.subplots(3, 1, figsize=(10, 4.5), sharex=True)
        for ax, col, name in zip(axes, (1, 2, 3), ("k (↑)", "f (↓)", "b (↓)")):
            ax.plot(s[:, 0], s[:, col], lw=1)
            ax.set_ylabel(name, fontsize=8)
            for x in summary["flagged_frames"]:
                ax.axvspan(x - 0.5, x + 0.5, color="r", alpha=0.15, lw=0)
        axes[-1].set_xlabel("frame")
        fig.suptitle("Trust without ground truth (mean over tracks; flagged frames shaded)",
                     fontsize=9)  # fmt: skip
        fig.tight_layout()
        sections.append(("Trustability (book ch. 5)", figure_img(fig, alt="k, f, b over frames")))
    sections += rec.report_sections(summary["fps"])
    sections.append(
        (
            "Time per stage",
            table_html(
                ["stage", "ms / frame"],
                [[k, 1000 * v / n] for k, v in stage_s.items()]
                + [["total", 1000 * sum(stage_s.values()) / n]],
            ),
        )
    )
    return write_report(
        out / "report.html",
        f"granvid analyze — {Path(str(args.source)).name}",
        kpis,
        sections,
        footer=f"Source: {args.source}",
    )
