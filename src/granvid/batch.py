"""Many sources, one verb, on Dask distributed (``granvid batch``).

* :func:`expand_sources` — a glob, a folder of videos and sequences, a list file (one source
  per line, ``#`` comments, paths relative to the file), or one path;
* :func:`output_names` — one output folder name per source (its stem; a repeated stem gets
  ``-2``, ``-3``, … in source order), so no two sources write to one folder;
* :func:`run_source` — the task a worker runs: the verb on one source, exactly as
  ``granvid VERB SOURCE … -o OUT/NAME`` would, its stdout and stderr kept, a failure
  returned as its one-line error (a task never raises, so one bad source never stops the
  others);
* :func:`run_batch` — the sources on an embedded ``LocalCluster`` (one worker process per core,
  one thread each) or on an existing cluster (``scheduler="tcp://HOST:PORT"``, started with
  Dask's own ``dask scheduler`` / ``dask worker``), ``resume`` skipping sources whose results
  are complete. Each finished source is appended to ``batch.csv`` at once, so an interrupted
  batch keeps what it did. The sources are handed out largest first (:func:`by_size`: the
  longest-processing-time rule), so a long video does not start last and leave the other
  workers idle while it runs; ``batch.csv`` stays in source order.

A worker that dies mid-task (killed, out of memory) is Dask's to handle: the scheduler runs the
task again on another worker, up to ``distributed.scheduler.allowed-failures`` times (3), and
then reports it — the row says so. A long video is processed whole, not split into chunks:
every method carries state from frame to frame (background models, the P frames of history,
track ids, the conceptualizer's motion granules), so a chunk would need a warm-up overlap and
its track ids reconciled at the seam, and the measured speed-up of a batch comes from running
sources side by side already.
"""

from __future__ import annotations

import contextlib
import glob
import io
import json
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

from granvid.errors import DependencyError, ParameterError, SourceError

__all__ = [
    "VERBS",
    "COLUMNS",
    "expand_sources",
    "output_names",
    "by_size",
    "run_source",
    "run_batch",
]

#: the verbs a batch runs: each takes one source and ``-o``
VERBS = ("analyze", "track", "segment", "conceptualize", "describe", "granulate", "compare")
#: ``batch.csv``'s columns: the source, its result folder, what happened, and the headline
#: numbers of its ``summary.json`` (empty when the verb has none)
COLUMNS = ("source", "output", "status", "error", "seconds", "frames", "tracks", "events",
           "MOTA", "IDF1", "HOTA", "fps")  # fmt: skip
_VIDEO = {".mp4", ".avi", ".mov", ".mkv", ".m4v", ".webm", ".mpg", ".mpeg", ".wmv", ".flv"}
_IMAGE = {".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff"}


def _is_sequence(d: Path) -> bool:
    """A folder of frames, or a benchmark sequence (MOTChallenge ``img1/``, OTB ``img/``,
    CDnet ``input/``, VOT ``imgs/``) — one source."""
    if any((d / sub).is_dir() for sub in ("img1", "img", "input", "imgs")):
        return True
    return any(e.is_file() and e.suffix.lower() in _IMAGE for e in d.iterdir())


def expand_sources(spec: str) -> list[str]:
    """The sources ``spec`` names (module docstring), in a stable order. A folder is one
    sequence when it holds frames (or a benchmark layout), else its videos and sequence
    folders are the sources."""
    p = Path(spec)
    if p.is_dir():
        if _is_sequence(p):
            return [str(p)]
        inner = [e for e in sorted(p.iterdir()) if not e.name.startswith(".")
                 and ((e.is_file() and e.suffix.lower() in _VIDEO)
                      or (e.is_dir() and _is_sequence(e)))]  # fmt: skip
        if not inner:
            raise SourceError(f"{p}: no video file, sequence folder or frames in it")
        return [str(e) for e in inner]
    if p.is_file() and p.suffix.lower() in (".txt", ".lst", ".list"):
        out = []
        for line in p.read_text(encoding="utf-8").splitlines():
            line = line.strip()
            if line and not line.startswith("#"):
                q = Path(line).expanduser()
                out.append(str(q if q.is_absolute() else p.parent / q))
        if not out:
            raise SourceError(f"{p}: the list names no source")
        return out
    if p.exists():
        return [str(p)]
    hits = sorted(glob.glob(spec, recursive=True))
    if not hits:
        raise SourceError(f"{spec}: no source matches")
    return hits


def output_names(sources: Sequence[str]) -> list[str]:
    """One folder name per source: its stem, made unique in source order."""
    seen: dict[str, int] = {}
    out = []
    for s in sources:
        p = Path(s)
        stem = (p.name if p.is_dir() else p.stem) or "source"
        n = seen.get(stem, 0) + 1
        seen[stem] = n
        out.append(stem if n == 1 else f"{stem}-{n}")
    return out


def _size(source: str) -> int:
    """Bytes of a source: a file's size, a folder's files' total (a frame sequence), 0 for
    what is not on this machine (a camera, a URL: a remote worker may still open it)."""
    p = Path(source)
    try:
        if p.is_file():
            return p.stat().st_size
        if p.is_dir():
            return sum(f.stat().st_size for f in p.rglob("*") if f.is_file())
    except OSError:
        pass
    return 0


def by_size(sources: Sequence[str]) -> list[int]:
    """The indices of ``sources``, largest first (ties in source order): the order a batch
    hands them to its workers (the longest-processing-time rule: with the big ones started
    first, the last to finish is a small one)."""
    sizes = [_size(s) for s in sources]
    return sorted(range(len(sources)), key=lambda i: (-sizes[i], i))


def _headline(summary: dict[str, Any]) -> dict[str, Any]:
    return {k: summary[k] for k in COLUMNS[5:] if isinstance(summary.get(k), int | float)}


def complete(out: Path, verb: str) -> dict[str, Any] | None:
    """The ``summary.json`` under ``out`` when it records a whole run of ``verb`` (no error,
    not interrupted, not truncated), else ``None``."""
    try:
        s = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if s.get("command") != verb or s.get("error") or s.get("interrupted") or s.get("truncated"):
        return None
    return s


def _one_thread() -> None:
    """A worker is one thread: OpenCV's and numba's own thread pools (each as large as the
    machine) would make two workers on two cores fight over them."""
    import cv2
    import numba

    cv2.setNumThreads(1)
    numba.set_num_threads(1)


def run_source(verb: str, source: str, out: str, verb_args: Sequence[str], force: bool) -> dict:
    """Run ``granvid VERB SOURCE [verb_args] -o OUT`` in this process (one thread: see
    :func:`_one_thread`); never raises."""
    from granvid.cli import main

    _one_thread()

    argv = [verb, source, *verb_args, "-o", out, *(["--force"] if force else [])]
    err, std = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(std):
            rc = main(argv)
    except SystemExit as e:  # argparse: a bad verb option
        rc = e.code if isinstance(e.code, int) else 2
    except BaseException as e:  # noqa: BLE001 - a task reports, it never takes the batch down
        rc, err = 1, io.StringIO(f"{type(e).__name__}: {e}")
    seconds = round(time.perf_counter() - t0, 3)
    lines = [ln for ln in err.getvalue().splitlines() if ln.strip()]
    error = "" if rc == 0 else (lines[-1] if lines else f"exit {rc}")
    row: dict[str, Any] = {"source": source, "output": out, "seconds": seconds,
                           "status": "ok" if rc == 0 else "failed", "error": error}  # fmt: skip
    try:
        row.update(_headline(json.loads((Path(out) / "summary.json").read_text("utf-8"))))
    except (OSError, ValueError):
        pass
    return row


def _client(scheduler: str | None, workers: int | None) -> tuple[Any, Any]:
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise DependencyError(
            "granvid batch needs Dask distributed: pip install granvid[batch]"
        ) from None
    if scheduler:
        try:
            return Client(scheduler, timeout="5s"), None
        except (OSError, TimeoutError) as e:
            raise SourceError(f"no Dask scheduler answers at {scheduler} ({e})") from None
    import os

    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=50)  # fmt: skip
    return Client(cluster), cluster


def run_batch(
    sources: Sequence[str],
    verb: str,
    verb_args: Sequence[str],
    out: str | Path,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    resume: bool = False,
    force: bool = False,
    progress: Callable[[int, int, dict], None] | None = None,
) -> list[dict[str, Any]]:
    """Run ``verb`` over ``sources`` (module docstring); the rows of ``batch.csv``, in source
    order. ``progress(done, total, row)`` is called as each source finishes."""
    from granvid.io.writers import CSVWriter

    if verb not in VERBS:
        raise ParameterError(f"batch runs one of {', '.join(VERBS)}; got {verb!r}")
    if workers is not None and workers < 1:
        raise ParameterError(f"--workers must be >= 1, got {workers}")
    if not sources:
        raise SourceError("no source to process")
    out = Path(out)
    names = output_names(sources)
    rows: dict[int, dict[str, Any]] = {}
    pending = []
    for i, (src, name) in enumerate(zip(sources, names)):
        dest = out / name
        done = complete(dest, verb) if resume else None
        if done is not None:
            rows[i] = {"source": src, "output": str(dest), "status": "skipped", "error": "",
                       "seconds": 0.0, **_headline(done)}  # fmt: skip
        else:
            pending.append((i, src, str(dest)))
    writer = CSVWriter(out / "batch.csv", COLUMNS)
    try:
        for i in sorted(rows):  # what was there already comes first
            writer.write({c: rows[i].get(c, "") for c in COLUMNS})
            if progress:
                progress(len(rows), len(sources), rows[i])
        if pending:
            _submit(pending, verb, verb_args, resume or force, scheduler, workers, rows, writer,
                    len(sources), progress)  # fmt: skip
    finally:
        writer.close()
    ordered = [rows[i] for i in sorted(rows)]
    writer = CSVWriter(out / "batch.csv", COLUMNS)  # rewritten in source order
    for r in ordered:
        writer.write({c: r.get(c, "") for c in COLUMNS})
    writer.close()
    return ordered


def _submit(
    pending: Iterable[tuple[int, str, str]],
    verb: str,
    verb_args: Sequence[str],
    force: bool,
    scheduler: str | None,
    workers: int | None,
    rows: dict[int, dict[str, Any]],
    writer: Any,
    total: int,
    progress: Callable[[int, int, dict], None] | None,
) -> None:
    from dask.distributed import as_completed

    client, cluster = _client(scheduler, workers)
    try:
        index = {}
        futures = []
        pending = list(pending)
        order = by_size([src for _, src, _ in pending])
        for rank, k in enumerate(order):
            i, src, dest = pending[k]
            # Dask runs higher priorities first: the largest source the highest
            f = client.submit(run_source, verb, src, dest, list(verb_args), force, pure=False,
                              key=f"granvid-{verb}-{i}-{Path(dest).name}",
                              priority=len(order) - rank)  # fmt: skip
            index[f.key] = (i, src, dest)
            futures.append(f)
        for f in as_completed(futures):
            i, src, dest = index[f.key]
            try:
                row = f.result()
            except Exception as e:  # noqa: BLE001 - a worker lost the task for good
                lost = f"the task failed on the cluster: {type(e).__name__}: {e}"
                row = {"source": src, "output": dest, "status": "failed", "seconds": "",
                       "error": lost}  # fmt: skip
            rows[i] = row
            writer.write({c: row.get(c, "") for c in COLUMNS})
            if progress:
                progress(len(rows), total, row)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
