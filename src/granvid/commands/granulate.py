"""``granvid granulate SOURCE --method M -o OUT``: see the granules of a frame (book Fig. 3.2)."""

from __future__ import annotations

import argparse

from granvid.cli import command
from granvid.granules.draw import METHODS


@command("granulate", "draw the granules of an image or video frames")
def configure(p: argparse.ArgumentParser) -> None:
    from granvid.commands._common import add_output_args

    p.add_argument("source", help="image file, video file, frame folder")
    p.add_argument("--method", choices=METHODS, default="spatio-color", help="the granulation")
    p.add_argument(
        "--thr",
        default="30",
        help="threshold(s), comma separated (spatio-color Thr, quadtree GrTh, "
        "spatio-temporal Thr_t, windows side); one panel each. "
        "'auto' = the method's own rule (quadtree, spatio-temporal)",
    )
    p.add_argument("--overlap", action="store_true", help="overlapping spatio-color granules")
    p.add_argument(
        "--connectivity",
        type=int,
        choices=(4, 8),
        default=4,
        help="pixel connectivity of spatio-color and spatio-temporal granules",
    )
    p.add_argument("--P", type=int, default=6, help="previous frames for spatio-temporal")
    p.add_argument("--frames", metavar="A:B", default="0:1",
                   help="frame range to draw (0-based, B exclusive)")  # fmt: skip
    p.add_argument("--height", type=int, help="processing height in pixels")
    add_output_args(p)
    p.add_argument(
        "--save-video",
        action="store_true",
        help="also write granules.mp4 (first threshold) over the selected frames",
    )


def _thresholds(text: str) -> list[float | None]:
    from granvid.errors import ParameterError

    out: list[float | None] = []
    for t in text.split(","):
        t = t.strip()
        if t == "auto":
            out.append(None)
            continue
        try:
            v = float(t)
        except ValueError:
            raise ParameterError(f"--thr takes numbers or 'auto', got {t!r}") from None
        if v <= 0:
            raise ParameterError(f"--thr values must be > 0, got {v}")
        out.append(v)
    return out


def run(args: argparse.Namespace) -> int:
    from granvid import outputs as o
    from granvid.commands._common import output_folder, parse_frames
    from granvid.errors import ParameterError, SourceError
    from granvid.granules.draw import GranulePanels
    from granvid.io import open_source
    from granvid.run import run as run_loop

    thrs = _thresholds(args.thr)
    if args.method in ("windows", "spatio-color") and None in thrs:
        raise ParameterError(f"--thr auto is not defined for {args.method}")
    start, stop = parse_frames(args.frames)
    need = args.P if args.method == "spatio-temporal" else 0  # the frames before it remembers
    src = open_source(args.source, start=max(0, start - need), stop=stop, height=args.height)
    if args.method == "spatio-temporal" and src.frame_count == 1:
        src.close()
        raise ParameterError("spatio-temporal granules need a video, not one image")
    out = output_folder(args)
    pictures = o.PictureFiles(out, lambda s: s.result and s.result[0], prefix="granules_")
    outs = [
        o.Table(out / "granules.csv", ["frame", "thr", "granules", "ms"],
                lambda s: s.result and s.result[2], key="table"),
        pictures,
    ]  # fmt: skip
    if args.save_video:
        video = o.AnnotatedVideo(out / "granules.mp4", 10.0, lambda s: s.result and s.result[1])
        outs.append(video)
    stage = GranulePanels(args.method, thrs, start=start, connectivity=args.connectivity,
                          overlap=args.overlap, P=args.P)  # fmt: skip
    run_loop(src, stage, outs, command="granulate", out=out,
             name=args.source)  # fmt: skip
    if not pictures.n:
        raise SourceError(f"{args.source}: no frame to draw in the range {args.frames}")
    print(f"wrote {pictures.n} picture(s) to {out}")
    return 0
