"""``granvid bench SUITE -o OUT``: throughput as ratios to MOG2 on the same frames."""

from __future__ import annotations

import argparse
import time

from granvid.cli import command


@command("bench", "run benchmarks (per-frame cost as a ratio to OpenCV MOG2)")
def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("suite", nargs="?", default="all", help="suite name or 'all'")
    p.add_argument(
        "-o",
        "--output",
        default="out/bench",
        help="output folder (bench.md and summary.json there are replaced)",
    )


def run(args: argparse.Namespace) -> int:
    from granvid.bench import SUITES, load_suites, markdown_table
    from granvid.errors import ParameterError
    from granvid.io.writers import write_summary
    from granvid.run import prepare_output, progress

    load_suites()
    names = sorted(SUITES) if args.suite == "all" else [args.suite]
    for n in names:
        if n not in SUITES:
            raise ParameterError(
                f"unknown benchmark suite {n!r}; choose from: "
                + ", ".join(sorted(SUITES))
                + ", all"
            )
    out = prepare_output(args.output, reuse=True)  # a bad -o fails before minutes of work
    t0 = time.perf_counter()
    rows = []
    for n in progress(names, total=len(names), desc="bench", unit="suite"):
        rows.extend(SUITES[n]())
    table = markdown_table(rows)
    (out / "bench.md").write_text(table + "\n")
    write_summary(
        out,
        {
            "command": "bench",
            "seconds": round(time.perf_counter() - t0, 3),
            "benchmarks": [r.to_dict() for r in rows],
            "files": {"table": str(out / "bench.md")},
        },
    )
    print(table)
    return 0
