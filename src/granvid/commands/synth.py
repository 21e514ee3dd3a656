"""``granvid synth OUT --scenario S``: write a synthetic scene with exact ground truth."""

from __future__ import annotations

import argparse
import time

from granvid.cli import command


@command("synth", "render a synthetic scene with exact ground truth")
def configure(p: argparse.ArgumentParser) -> None:
    from granvid.synth import SCENARIOS

    p.add_argument("output", help="output folder")
    p.add_argument(
        "--scenario", default="single", help="one of " + ", ".join(SCENARIOS) + "; combine with '+'"
    )
    from granvid.commands._common import add_length_arg

    add_length_arg(p, 150, "frames to render")
    p.add_argument("--seed", type=int, default=0, help="random seed (same seed, same scene)")
    p.add_argument("--size", default="320x240", help="WIDTHxHEIGHT")
    p.add_argument("--fps", type=float, default=15.0, help="frame rate of the scene")
    p.add_argument("--noise", type=float, help="sensor noise sigma (gray levels)")
    p.add_argument(
        "--depth-mode",
        choices=("kinect", "ir"),
        default="kinect",
        help="depth convention: kinect (nearer is darker) or ir (nearer is brighter)",
    )
    p.add_argument(
        "--save-video",
        action="store_true",
        help="also write video.mp4 and the ground-truth overlay gt_overlay.mp4",
    )
    p.add_argument("--force", action="store_true",
                   help="replace the scene already in the output folder")  # fmt: skip


def run(args: argparse.Namespace) -> int:
    from granvid.commands._common import check_length, parse_size
    from granvid.io.writers import write_summary
    from granvid.run import prepare_output
    from granvid.synth import make_scene

    t0 = time.perf_counter()
    check_length(args)
    prepare_output(args.output, force=args.force)
    scene = make_scene(
        args.scenario,
        frames=args.length,
        size=parse_size(args.size),
        fps=args.fps,
        seed=args.seed,
        noise=args.noise,
        depth_mode=args.depth_mode,
    )
    import sys

    root = scene.write(args.output, progress=sys.stderr.isatty())
    files = {
        "frames": str(root / "img1"),
        "gt_json": str(root / "gt.json"),
        "gt_mot": str(root / "gt" / "gt.txt"),
        "masks": str(root / "groundtruth"),
    }
    if args.save_video:
        from granvid.synth.overlay import write_videos

        files.update(write_videos(scene, root))
    write_summary(
        root,
        {
            "command": "synth",
            "scenario": scene.scenario,
            "seed": args.seed,
            "frames": len(scene),
            "size": [scene.cfg.width, scene.cfg.height],
            "source_fps": scene.cfg.fps,
            "objects": len(scene.objects),
            "events": len(scene.events),
            "event_frames": sorted({e["frame"] for e in scene.sudden_events}),
            "seconds": round(time.perf_counter() - t0, 3),
            "files": files,
        },
    )
    print(f"wrote {len(scene)} frames of '{scene.scenario}' to {root}")
    return 0
