"""``granvid demo -o OUT``: the main job (``granvid analyze``) on a freshly generated scene.

Generates an ``occlusion+sudden-change`` scene with exact ground truth (a walker passes behind
a pillar, a car stops, another walker turns back), runs :mod:`granvid.commands.analyze` on it —
NRFT tracking, conceptualization and trust in one pass — with the ground truth, and writes
everything ``analyze`` writes plus the ground-truth overlay video and ``report.html``; the
summary adds how the found events compare with the labelled ones (±2 frames).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from granvid.cli import command

DEMO_SCENARIO = "occlusion+sudden-change"


@command("demo", "generate a synthetic scene, run the main job on it, and show the report")
def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("-o", "--output", default="out/demo", help="output folder")
    p.add_argument("--frames", type=int, default=150)
    # the combined occlusion + sudden-change scene is ch. 7's hardest case: the car stops half
    # behind the pillar, which reads as occlusion, and only the walker's turn is found on most
    # seeds (docs/results/ch7.md has the rates); seed 0 shows that and tracks well
    p.add_argument("--seed", type=int, default=0)


def run(args: argparse.Namespace) -> int:
    from granvid.commands import analyze
    from granvid.io.writers import write_summary
    from granvid.synth import make_scene
    from granvid.synth.overlay import write_videos

    out = Path(args.output)
    scene = make_scene(DEMO_SCENARIO, frames=args.frames, seed=args.seed)
    scene_dir = scene.write(out / "scene")
    videos = write_videos(scene, out)
    ns = argparse.Namespace(
        source=str(scene_dir), frames=None, step=1, height=None, output=str(out), report=True,
        gt=str(scene_dir / "gt" / "gt.txt"), no_video=False, method="nrft", preset="book",
        param=None,
    )  # fmt: skip
    analyze.run(ns)
    summary = json.loads((out / "summary.json").read_text())
    labelled = sorted({e["frame"] for e in scene.sudden_events})
    found = summary["event_frames"]
    hit = [f for f in labelled if any(abs(g - f) <= 2 for g in found)]
    summary.pop("version", None)
    summary.update(
        command="demo",
        scenario=DEMO_SCENARIO,
        seed=args.seed,
        objects=len(scene.objects),
    )
    summary["files"].update(scene=str(scene_dir), **videos)
    write_summary(out, summary)
    (out / "labelled_events.json").write_text(
        json.dumps({"labelled": labelled, "found": found, "found_within_2": hit}, indent=2) + "\n"
    )
    print(f"demo scene:          {scene_dir}")
    print(f"annotated video:     {out / 'analysis.mp4'}")
    print(f"ground-truth video:  {videos['gt_overlay']}")
    print(
        f"events:              {len(found)} found {found}; labelled sudden changes {labelled} "
        f"({len(hit)} of {len(labelled)} found within ±2 frames)"
    )
    print(f"report:              {summary['files']['report']}")
    return 0
