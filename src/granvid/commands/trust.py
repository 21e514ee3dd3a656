"""``granvid trust SOURCE --tracks PRED -o OUT``: how far can tracks be trusted, without ground
truth (book ch. 5).

For every track present in two consecutive frames, the target model ``TMod`` is its box's pixels
in the previous frame and ``ROI_t`` its box's pixels now; ``k``, ``f`` and ``b`` are computed
per track and frame (:mod:`granvid.metrics.trust`). A frame is flagged when any track has
``k < --k-min``, ``f > --f-max`` or ``b > --b-max`` (book Figs. 5.5–5.8: low k, high f or b
mark mis-tracked frames). With ``--depth`` (a paired depth video or folder, Kinect or IR
convention) every track also gets the ED index (its box as the foreground segment, Eq. 5.7–5.8)
and every frame the ℵI index of the union of its boxes over the last three depth maps (Eq.
5.9–5.11). Writes ``trust.csv`` (per track and frame), ``frames.csv`` (per frame
means and flags), ``trust.png`` (the three curves) and ``summary.json``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from granvid.cli import command


@command("trust", "score tracks without ground truth (k, f, b indices, book ch. 5)")
def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("source", help="the video the tracks were made on")
    p.add_argument("--tracks", required=True, help="MOTChallenge track file (1-based)")
    p.add_argument(
        "--height",
        type=int,
        help="processing height (tracks are read in the source's pixels, as granvid writes them)",
    )
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument(
        "--depth", help="paired depth video/folder: adds the ED and ℵI indices (book §5.3.2)"
    )
    p.add_argument(
        "--depth-convention",
        choices=("kinect", "ir"),
        default="kinect",
        help="kinect: nearer is darker; ir: nearer is brighter",
    )
    p.add_argument("--k-min", type=float, default=0.7)
    p.add_argument("--f-max", type=float, default=25.0)
    p.add_argument("--b-max", type=float, default=0.5)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from granvid.commands._common import base_summary, progress
    from granvid.io import open_source
    from granvid.io.groundtruth import read_mot
    from granvid.io.writers import CSVWriter, write_summary
    from granvid.metrics.trust import TrustScorer
    from granvid.types import Box

    t0 = time.perf_counter()
    tracks = read_mot(args.tracks, zero_based=True)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    dcols = ["ed"] if args.depth else []
    per = CSVWriter(out / "trust.csv", ["frame", "id", "k", "f", "b", *dcols])
    fr = CSVWriter(
        out / "frames.csv",
        ["frame", "tracks", "k", "f", "b", *(["ed", "aleph_i"] if args.depth else []), "flagged"],
    )
    depths: list[np.ndarray] = []
    files = {"per_track": str(out / "trust.csv"), "per_frame": str(out / "frames.csv")}
    scorer = TrustScorer(k_min=args.k_min, f_max=args.f_max, b_max=args.b_max)
    series: list[tuple[int, float, float, float, bool]] = []
    n = 0
    seconds = 0.0
    interrupted = False
    src = open_source(args.source, height=args.height, depth=args.depth)
    tracks = tracks.scaled(*src.scale)
    try:
        for f in progress(src, total=src.frame_count, desc="trust"):
            t1 = time.perf_counter()
            ids, boxes = tracks.at(f.index + 1)
            bx = {int(i): Box(*b) for i, b in zip(ids, boxes)}
            rows = scorer.update(f.image, bx)
            extra = _depth_indices(f, bx, rows, depths, args) if args.depth else {}
            seconds += time.perf_counter() - t1
            n += 1
            for r in rows:
                per.write({"frame": f.index, **{c: r[c] for c in ("id", "k", "f", "b", *dcols)}})
            if rows:
                k = float(np.mean([r["k"] for r in rows]))
                fv = float(np.mean([r["f"] for r in rows]))
                b = float(np.mean([r["b"] for r in rows]))
                flag = any(r["flagged"] for r in rows)
                series.append((f.index, k, fv, b, flag))
                fr.write(
                    {
                        "frame": f.index,
                        "tracks": len(rows),
                        "k": k,
                        "f": fv,
                        "b": b,
                        **extra,
                        "flagged": int(flag),
                    }
                )
    except KeyboardInterrupt:
        interrupted = True
    finally:
        src.close()
        per.close()
        fr.close()
        if series:
            files["plot"] = str(_plot(series, out / "trust.png", args))
        summary = base_summary(
            "trust", args.source, n, seconds, t0, src.size, files, interrupted, src.frame_count
        )
        summary["flagged_frames"] = [s[0] for s in series if s[4]]
        write_summary(out, summary)
    if interrupted:
        raise KeyboardInterrupt
    flagged = sum(s[4] for s in series)
    print(f"trust: {n} frames, {len(series)} scored, {flagged} flagged -> {out}")
    return 0


def _depth_indices(f, boxes, rows, depths, args) -> dict[str, float]:
    """ED per scored track (its box as the foreground segment) and ℵI of the frame (the union
    of the boxes over the last three depth maps); NaN where a segment is degenerate."""
    import numpy as np

    from granvid.errors import ParameterError
    from granvid.metrics.trust import aleph_i_index, ed_index

    d = np.asarray(f.depth, np.float64)
    depths.append(d)
    del depths[:-3]
    union = np.zeros(d.shape, bool)
    for r in rows:
        seg = np.zeros(d.shape, bool)
        rs, cs = boxes[r["id"]].pixel_slices(d.shape[1], d.shape[0])
        seg[rs, cs] = True
        union |= seg
        try:
            r["ed"] = ed_index(d, seg, convention=args.depth_convention)
        except ParameterError:
            r["ed"] = float("nan")
    if not rows:
        return {}
    try:
        aleph = aleph_i_index(depths, union) if len(depths) >= 2 else float("nan")
    except ParameterError:
        aleph = float("nan")
    return {"ed": float(np.nanmean([r["ed"] for r in rows])), "aleph_i": aleph}


def _plot(series, path: Path, args: argparse.Namespace) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    s = np.array([(a, b, c, d) for a, b, c, d, _ in series], float)
    flags = [a for a, *_, fl in series if fl]
    fig, axes = plt.subplots(3, 1, figsize=(8, 6), sharex=True)
    for ax, col, name, lim in zip(
        axes,
        (1, 2, 3),
        ("k (higher is better)", "f (lower is better)", "b (lower is better)"),
        (args.k_min, args.f_max, args.b_max),
    ):
        ax.plot(s[:, 0], s[:, col], lw=1.2)
        ax.axhline(lim, color="r", ls="--", lw=0.8)
        for x in flags:
            ax.axvspan(x - 0.5, x + 0.5, color="r", alpha=0.12, lw=0)
        ax.set_ylabel(name, fontsize=8)
    axes[-1].set_xlabel("frame")
    fig.suptitle("Trustability without ground truth (flagged frames shaded)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
