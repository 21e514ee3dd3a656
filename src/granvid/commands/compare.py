"""``granvid compare SOURCE --methods nrft,mog2-norfair,re-sptmp -o OUT``: run several trackers
on one video and tabulate how far each can be trusted (book Tables 5.2–5.8 style).

Per method, in ``OUT/<method>/``: its tracks, trust rows and ``summary.json`` (each run is the
same loop as ``granvid track``); in ``OUT``: ``trust.md`` / ``trust.csv`` with the
ground-truth-free indices k, f, b averaged over tracks and frames, the share of flagged frames,
the time per frame and, with ``--gt`` (MOT ``gt.txt``), MOTA, IDF1 and HOTA. From-box methods
(``re-sptmp``, ``csrt``, ``kcf``) need ``--init-gt`` or ``--init-box``. ``--support`` adds the
mean ``s`` (:func:`granvid.metrics.trust.support_index`: the share of each box the granular
foreground finds moving; not the book's, ``docs/results/ch5.md``), whose flags (s < 0.1) count
in the flagged share.
"""

from __future__ import annotations

import argparse

from granvid.cli import command


@command("compare", "run several trackers and write the trustability table")
def configure(p: argparse.ArgumentParser) -> None:
    from granvid.commands import _common as c
    from granvid.track.registry import METHODS

    p.add_argument("source", help="video file or frame folder")
    p.add_argument("--methods", default="nrft,mog2-norfair",
                   help=f"comma separated, of {', '.join(METHODS)}")  # fmt: skip
    p.add_argument("--gt", help="MOTChallenge gt.txt for the ground-truth columns")
    p.add_argument("--init-gt", help="from-box methods: OTB ground truth; its first box starts")
    p.add_argument("--init-box", help="from-box methods: x,y,w,h of the target, first frame")
    p.add_argument("--height", type=int, default=240,
                   help="processing height (0: the source's own size)")  # fmt: skip
    c.add_prime_arg(p)
    p.add_argument("--support", action="store_true",
                   help="add s, the share of each box the granular foreground finds moving "
                   "(not the book's index; it ranks a tracker that sits on the wrong thing "
                   "last)")  # fmt: skip
    c.add_output_args(p)


def run(args: argparse.Namespace) -> int:
    import csv

    from granvid import outputs as o
    from granvid.commands import _common as c
    from granvid.errors import ParameterError
    from granvid.io.writers import write_summary
    from granvid.metrics.trust import TrustScorer
    from granvid.pipeline import Tracking
    from granvid.run import prepare_output
    from granvid.run import run as run_loop
    from granvid.track.registry import FROM_BOX, METHODS

    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    if not methods or any(m not in METHODS for m in methods):
        raise ParameterError(f"--methods takes {', '.join(METHODS)}; got {args.methods!r}")
    out = c.output_folder(args)
    rows = []
    for method in methods:
        ns = argparse.Namespace(**{**vars(args), "method": method, "frames": None, "step": 1,
                                   "param": None, "preset": None})  # fmt: skip
        if method not in FROM_BOX:
            ns.init_box = ns.init_gt = None
        src, tracker, _ = c.open_tracking(ns)
        sub = prepare_output(out / method, force=True)
        trust = o.TrustFiles(sub, columns=("s",) if args.support else ())
        outs = [o.TrackFile(sub, src.scale, backfill=ns.backfill), trust]
        if args.gt:
            outs.append(o.MOTMeasures(args.gt, src.scale, sub, ns.backfill))
        scorer = TrustScorer(support=args.support)
        s = run_loop(src, Tracking(tracker, scorer), outs, command="compare", out=sub,
                     name=args.source, desc=method, prime_frames=args.prime)  # fmt: skip
        rows.append({"method": method, "frames": s["frames"], "tracks": s["tracks"],
                     **trust.means(), "ms_per_frame": 1000 / s["method_fps"]
                     if s["method_fps"] else float("nan"),
                     **{k: s[k] for k in ("MOTA", "IDF1", "HOTA") if k in s}})  # fmt: skip
    keys = list(rows[0])
    with open(out / "trust.csv", "w", newline="") as fh:
        wr = csv.DictWriter(fh, keys)
        wr.writeheader()
        wr.writerows(rows)
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(f"{r[k]:.3f}" if isinstance(r[k], float) else str(r[k])
                                for k in keys) + " |" for r in rows]  # fmt: skip
    (out / "trust.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    write_summary(out, {"command": "compare", "source": str(args.source),
                        "frames": rows[0]["frames"],
                        "files": {"table": str(out / "trust.md"), "csv": str(out / "trust.csv"),
                                  **{m: str(out / m) for m in methods}}})  # fmt: skip
    return 0
