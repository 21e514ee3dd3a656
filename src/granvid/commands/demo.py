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
    from granvid.commands._common import add_length_arg

    p.add_argument("-o", "--output", default="out/demo",
                   help="output folder (an earlier demo there is replaced)")  # fmt: skip
    add_length_arg(p, 150, "frames of the demo scene")
    # the combined occlusion + sudden-change scene is ch. 7's hardest case: the car stops half
    # behind the pillar, where NRFT coasts it; from the tracks both changes are found on seeds
    # 0-7 (docs/results/ch7.md has the rates)
    p.add_argument("--seed", type=int, default=0, help="the scene's random seed")


def run(args: argparse.Namespace) -> int:
    from granvid.cli import build_parser
    from granvid.commands import analyze
    from granvid.commands._common import check_length
    from granvid.errors import ParameterError
    from granvid.io.writers import write_summary
    from granvid.run import prepare_output
    from granvid.synth import make_scene
    from granvid.synth.overlay import write_videos

    check_length(args)
    out = Path(args.output)
    old = out / "summary.json"
    if old.exists() and json.loads(old.read_text()).get("command") != "demo":
        raise ParameterError(f"-o {out}: holds another command's results; choose a new folder")
    prepare_output(out, force=True)  # an earlier demo's files go
    scene = make_scene(DEMO_SCENARIO, frames=args.length, seed=args.seed)
    scene_dir = scene.write(out / "scene")
    videos = write_videos(scene, out)
    gt = str(scene_dir / "gt" / "gt.txt")
    analyze.run(
        build_parser().parse_args(
            ["analyze", str(scene_dir), "-o", str(out), "--report", "--gt", gt,
             "--gt-events", str(scene_dir / "gt.json")]
        )
    )  # fmt: skip
    summary = json.loads((out / "summary.json").read_text())
    labelled = summary["labelled_events"]  # the report says how many were found, too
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
