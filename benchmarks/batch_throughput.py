"""``granvid batch`` throughput with 1 and 2 worker processes on this machine.

    .venv/bin/python benchmarks/batch_throughput.py [--sources 8] [--frames 90] [--verb track]

Generates ``--sources`` synthetic scenes (``--frames`` frames each, 320×240, different scenes
and seeds) as frame folders, then runs ``granvid batch FOLDER VERB -o OUT --workers N`` for
N = 1, 2, timing the whole command (the embedded LocalCluster's start included) and, from
``batch.csv``, the sum of the per-source seconds. Prints videos per minute, frames per second
and the speed-up of 2 workers over 1 (goal ≥ 1.7× on 2 cores). Run it on an idle machine.
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from granvid.synth import make_scene

SCENES = ("single", "multi", "appear", "occlusion", "overlap", "random-motion", "stop-go",
          "sudden-change")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sources", type=int, default=8)
    ap.add_argument("--frames", type=int, default=90)
    ap.add_argument("--verb", default="track")
    args = ap.parse_args()
    granvid = str(Path(sys.executable).with_name("granvid"))
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "scenes"
        for i in range(args.sources):
            make_scene(SCENES[i % len(SCENES)], frames=args.frames, seed=i).write(root / f"s{i}")
        print(f"{args.sources} sources × {args.frames} frames, granvid batch ... {args.verb}\n")
        print("| workers | wall s | videos / min | frames / s | × 1 worker | sum of per-source s |")
        print("|---:|---:|---:|---:|---:|---:|")
        base = None
        for n in (1, 2):
            out = Path(tmp) / f"out{n}"
            t0 = time.perf_counter()
            subprocess.run([granvid, "batch", str(root), args.verb, "-o", str(out),
                            "--workers", str(n)], check=True, capture_output=True)  # fmt: skip
            wall = time.perf_counter() - t0
            rows = list(csv.DictReader((out / "batch.csv").open()))
            assert all(r["status"] == "ok" for r in rows), rows
            per = sum(float(r["seconds"]) for r in rows)
            base = base or wall
            print(f"| {n} | {wall:.1f} | {60 * len(rows) / wall:.1f} | "
                  f"{len(rows) * args.frames / wall:.0f} | {base / wall:.2f} | {per:.1f} |",
                  flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
