"""``granvid trust SOURCE --tracks PRED -o OUT``: how far can tracks be trusted, without ground
truth (book ch. 5).

For every track present in two consecutive frames, the target model ``TMod`` is its box's pixels
in the previous frame and ``ROI_t`` its box's pixels now; ``k``, ``f`` and ``b`` are computed
per track and frame (:mod:`granvid.metrics.trust`). A frame is flagged when any track has
``k < --k-min``, ``f > --f-max`` or ``b > --b-max`` (book Figs. 5.5–5.8: low k, high f or b
mark mis-tracked frames). With ``--depth`` (a paired depth video or folder, Kinect or IR
convention) every track also gets the ED index (its box as the foreground segment, Eq. 5.7–5.8)
and every frame the ℵI index of the union of its boxes over the last three depth maps (Eq.
5.9–5.11). ``--support`` adds ``s``, the share of each box that the granular foreground finds
moving (not the book's index; ``docs/results/ch5.md``), flagged below ``--s-min``. Writes
``trust.csv`` (per track and frame), ``frames.csv`` (per frame
means and flags), ``trust.png`` (the three curves) and ``summary.json``.
"""

from __future__ import annotations

import argparse

from granvid.cli import command


@command("trust", "score tracks without ground truth (k, f, b indices, book ch. 5)")
def configure(p: argparse.ArgumentParser) -> None:
    from granvid.commands import _common as c

    p.add_argument("source", help="the video the tracks were made on")
    p.add_argument("--tracks", required=True, help="MOTChallenge track file (1-based)")
    p.add_argument("--height", type=int,
                   help="processing height (tracks are read in the source's pixels, as granvid "
                   "writes them)")  # fmt: skip
    c.add_output_args(p)
    p.add_argument("--depth", help="paired depth video/folder: adds the ED and ℵI indices "
                   "(book §5.3.2)")  # fmt: skip
    p.add_argument("--depth-convention", choices=("kinect", "ir"), default="kinect",
                   help="kinect: nearer is darker; ir: nearer is brighter")  # fmt: skip
    p.add_argument("--k-min", type=float, default=0.7, help="flag a track with k below (0..1)")
    p.add_argument("--f-max", type=float, default=25.0, help="flag a track with f above (≥ 0)")
    p.add_argument("--b-max", type=float, default=0.5, help="flag a track with b above (0..1)")
    p.add_argument("--support", action="store_true",
                   help="add s, the share of each box the granular foreground finds moving (not "
                   "the book's; ranks trackers that sit on the wrong thing last), and flag s below "
                   "--s-min")  # fmt: skip
    p.add_argument("--s-min", type=float, default=0.1, help="flag a track with s below (0..1)")
    c.add_prime_arg(p)  # --support's segmenter


def run(args: argparse.Namespace) -> int:
    from granvid import outputs as o
    from granvid.commands import _common as c
    from granvid.errors import ParameterError
    from granvid.io import open_source
    from granvid.io.groundtruth import read_mot
    from granvid.metrics.trust import TrustScorer
    from granvid.pipeline import Scoring
    from granvid.run import run as run_loop

    if (not 0 <= args.k_min <= 1 or not 0 <= args.b_max <= 1 or args.f_max < 0
            or not 0 <= args.s_min <= 1):  # fmt: skip
        raise ParameterError("--k-min, --b-max and --s-min lie in 0..1 and --f-max is >= 0; got "
                             f"{args.k_min}, {args.b_max}, {args.s_min}, {args.f_max}")  # fmt: skip
    out = c.output_folder(args)
    tracks = read_mot(args.tracks, zero_based=True)
    scorer = TrustScorer(k_min=args.k_min, f_max=args.f_max, b_max=args.b_max,
                         support=args.support, s_min=args.s_min)  # fmt: skip
    src = open_source(args.source, height=args.height, depth=args.depth)
    cols = (("ed",) if args.depth else ()) + (("s",) if args.support else ())
    files = o.TrustFiles(out, columns=cols, per_frame=True,
                         frame_columns=("aleph_i",) if args.depth else (),
                         limits=(args.k_min, args.f_max, args.b_max))  # fmt: skip
    depth = args.depth_convention if args.depth else None
    stage = Scoring(tracks.scaled(*src.scale), scorer, depth=depth)
    s = run_loop(src, stage, [files], command="trust", out=out, name=args.source,
                 prime_frames=args.prime)  # fmt: skip
    print(f"trust: {s['frames']} frames, {len(files.series)} scored, "
          f"{len(s['flagged_frames'])} flagged -> {out}")  # fmt: skip
    return 0
