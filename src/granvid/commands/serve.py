"""``granvid serve [--db FILE] [--results DIR] [--host 127.0.0.1] [--port 8000]``: the web
dashboard — the cameras ``granvid watch --db FILE`` runs (their latest annotated frame, current
objects and classes), the event timeline with snapshots and filters (camera, type, class, time),
each event's frames, and the result folders of ``analyze`` / ``batch`` with their reports; a
JSON API under ``/api/`` (``/api/events``, ``/api/cameras``, ...; ``/api/docs`` lists it).

It binds 127.0.0.1 by default; another address needs ``--token`` (or ``$GRANVID_SERVE_TOKEN``).
An event database that does not exist yet is created empty, so the dashboard can be started
before the cameras.
"""

from __future__ import annotations

import argparse

from granvid.cli import command


@command("serve", "web dashboard: live cameras, event timeline, results (FastAPI + uvicorn)")
def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("--db", help="event database written by watch/analyze --db")
    p.add_argument("--results", metavar="DIR", help="folder of result folders (analyze, batch)")
    add_bind_args(p)


def add_bind_args(p: argparse.ArgumentParser, prefix: str = "") -> None:
    """``--host``, ``--port``, ``--token`` (``--serve-host`` … for ``watch``)."""
    p.add_argument(
        f"--{prefix}host",
        default="127.0.0.1",
        help="address to listen on (default 127.0.0.1; another needs a token)",
    )
    p.add_argument(f"--{prefix}port", type=int, default=8000, help="port (default 8000)")
    p.add_argument(
        f"--{prefix}token",
        default=None,
        help="access token (default $GRANVID_SERVE_TOKEN); required off loopback",
    )


def ensure_db(path: str) -> None:
    """Create an empty event database at ``path`` when there is none (a clear error when its
    folder is missing or read-only)."""
    from pathlib import Path

    from granvid.store import EventStore

    if not Path(path).is_file():
        EventStore(path).close()


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from granvid.errors import ParameterError
    from granvid.serve import check_bind, serve

    if args.db is None and args.results is None:
        raise ParameterError("granvid serve needs --db FILE and/or --results DIR")
    if args.results is not None and not Path(args.results).is_dir():
        raise ParameterError(f"--results {args.results}: no such folder")
    check_bind(args.host, args.port, args.token)
    if args.db is not None:
        ensure_db(args.db)
    print(f"serve: http://{args.host}:{args.port}/ (Ctrl-C stops)", flush=True)
    serve(args.db, args.results, host=args.host, port=args.port, token=args.token)
    return 0
