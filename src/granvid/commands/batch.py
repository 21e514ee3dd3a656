"""``granvid batch SOURCES VERB [the verb's options] -o OUT [--scheduler ADDR] [--workers N]
[--resume] [--force]``: one verb over many sources on Dask distributed (:mod:`granvid.batch`).

``SOURCES`` is a glob (quote it), a folder of videos and sequence folders, a list file (one
source per line) or one path. Each source gets ``OUT/NAME/`` with the verb's usual files;
``OUT/batch.csv`` has one row per source (status ``ok``, ``failed`` with its one-line error, or
``skipped`` by ``--resume``) and its headline numbers; ``OUT/summary.json`` the totals. By
default an embedded cluster runs one worker process per core (``--workers N``);
``--scheduler tcp://HOST:PORT`` uses a running one (``dask scheduler`` and ``dask worker``,
``docs/batch.md``). Exit 1 when any source failed. Needs the batch extra (Dask distributed).
"""

from __future__ import annotations

import argparse

from granvid.cli import command


def _own_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("-o", "--output", metavar="DIR", help="the batch's folder (required)")
    p.add_argument("--scheduler", metavar="ADDR",
                   help="a running Dask scheduler, tcp://HOST:PORT (default: an embedded "
                   "LocalCluster)")  # fmt: skip
    p.add_argument("--workers", type=int, help="worker processes of the embedded cluster "
                   "(default: one per core)")  # fmt: skip
    p.add_argument(
        "--resume",
        action="store_true",
        help="skip the sources whose results are complete; redo the others",
    )
    p.add_argument(
        "--force", action="store_true", help="replace results already in the sources' folders"
    )


@command("batch", "run one verb over many videos on Dask (a glob, a folder, a list)")
def configure(p: argparse.ArgumentParser) -> None:
    from granvid.batch import VERBS

    p.add_argument("sources", help="a glob (quoted), a folder, a list file or one path")
    # not "verb": that is the name of granvid's own command in the namespace
    p.add_argument("task", metavar="VERB", choices=VERBS, help="the verb to run on each source")
    _own_options(p)
    p.add_argument("verb_args", nargs=argparse.REMAINDER,
                   help="the verb's own options, as granvid VERB takes them (not -o)")  # fmt: skip


def run(args: argparse.Namespace) -> int:
    import sys
    import time

    from tqdm import tqdm

    from granvid.batch import expand_sources, run_batch
    from granvid.cli import _Parser
    from granvid.errors import ParameterError
    from granvid.io.writers import write_summary
    from granvid.run import prepare_output

    own = _Parser(prog="granvid batch", add_help=False)
    _own_options(own)
    rest, verb_args = own.parse_known_args(args.verb_args)
    for k in ("output", "scheduler", "workers"):  # after the verb, or before it
        if getattr(rest, k) is not None:
            setattr(args, k, getattr(rest, k))
    args.resume, args.force = args.resume or rest.resume, args.force or rest.force
    if not args.output:
        raise ParameterError("granvid batch needs -o OUT")
    if args.workers is not None and args.workers < 1:
        raise ParameterError(f"--workers must be >= 1, got {args.workers}")
    if args.scheduler and args.workers:
        raise ParameterError("--workers sizes the embedded cluster; not with --scheduler")
    t0 = time.perf_counter()
    sources = expand_sources(args.sources)
    out = prepare_output(args.output, reuse=True)
    bar = tqdm(total=len(sources), desc=f"batch {args.task}", unit="source", file=sys.stderr,
               disable=None)  # fmt: skip

    def progress(done: int, total: int, row: dict) -> None:
        bar.update(done - bar.n)
        if row["status"] == "failed":
            tqdm.write(f"granvid batch: {row['source']}: {row['error']}", file=sys.stderr)

    try:
        rows = run_batch(sources, args.task, verb_args, out, scheduler=args.scheduler,
                         workers=args.workers, resume=args.resume, force=args.force,
                         progress=progress)  # fmt: skip
    finally:
        bar.close()
    counts = {s: sum(r["status"] == s for r in rows) for s in ("ok", "failed", "skipped")}
    frames = sum(int(r.get("frames") or 0) for r in rows)
    write_summary(out, {
        "command": "batch", "source": args.sources, "output": str(out), "verb": args.task,
        "sources": len(rows), **counts, "frames": frames,
        "scheduler": args.scheduler or "LocalCluster",
        "seconds": round(time.perf_counter() - t0, 3),
        "files": {"batch": str(out / "batch.csv")},
    })  # fmt: skip
    print(f"batch {args.task}: {counts['ok']} ok, {counts['failed']} failed, "
          f"{counts['skipped']} skipped of {len(rows)} sources -> {out / 'batch.csv'}")  # fmt: skip
    return 1 if counts["failed"] else 0
