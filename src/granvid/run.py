"""The one frame loop: source → stage → outputs, used by every per-frame verb and by ``watch``.

The shape is PySceneDetect's controller: a verb only gathers its parameters, builds a *stage*
(a callable ``frame -> result``: a tracker's update, a segmenter's apply, the main job's
:class:`~granvid.pipeline.Analyzer`) and a list of *outputs*
(:mod:`granvid.outputs`: track files, masks, an annotated video, concept files, measures, a
report, alerts), and calls :func:`run`. The loop owns what every verb needs the same way:

* a progress bar on a terminal (quiet when stderr is piped);
* the timing: the stage's own seconds per frame (:attr:`Step.seconds`), the wall clock of
  the whole loop, and the first frame apart (it carries numba's one-off compile or cache load);
* Ctrl-C and SIGTERM (:class:`KeyboardInterrupt`, see :mod:`granvid.cli`): the frames done so
  far are kept, every output is closed, ``summary.json`` says ``"interrupted": true``, and the
  interrupt goes on to the caller;
* an error: every output is still closed and ``summary.json`` written with an ``error`` line
  before the exception goes on — partial results are never lost;
* a source that gives fewer frames than its container announces (``truncated``).

An output is any object with ``write(step)`` and ``close() -> dict`` (the ``summary.json`` keys
it contributes; its files under ``"files"``), and optionally ``finish(summary) -> dict``, called
once the summary is assembled (a report that shows the run's numbers).

>>> import numpy as np
>>> class Bright:                             # the smallest output: counts bright frames
...     def __init__(self): self.n = 0
...     def write(self, step): self.n += int(step.result > 100)
...     def close(self): return {"events": self.n}
>>> frames = [Frame(i, i / 15, np.full((4, 4, 3), 40 * i, np.uint8)) for i in range(5)]
>>> stats = run_frames(frames, lambda f: f.image.mean(), [Bright()], show_progress=False)
>>> stats.frames, stats.keys
(5, {'files': {}, 'events': 2})
"""

from __future__ import annotations

import shutil
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, TypeVar

from granvid.errors import ParameterError
from granvid.types import Frame

__all__ = [
    "Step", "Output", "RunStats", "run", "run_frames", "prepare_output", "progress", "prime",
]  # fmt: skip

#: frames of a file that prime the background models by default (``--prime``)
PRIME_FRAMES = 60
#: at most this many bytes of frames are read ahead to prime (fewer frames at large sizes:
#: 60 frames of 4K video would hold 1.5 GB)
PRIME_BYTES = 512 * 2**20

T = TypeVar("T")


@dataclass
class Step:
    """One frame through the stage: the frame, what the stage returned, its seconds."""

    frame: Frame
    result: Any
    seconds: float


class Output(Protocol):
    def write(self, step: Step) -> None: ...

    def close(self) -> dict[str, Any]: ...


@dataclass
class RunStats:
    """What :func:`run_frames` measured. ``keys``: the outputs' summary keys (``files``
    merged)."""

    frames: int = 0
    stage_seconds: float = 0.0
    wall_seconds: float = 0.0
    first_frame_seconds: float | None = None
    interrupted: bool = False
    error: str | None = None
    keys: dict[str, Any] = field(default_factory=lambda: {"files": {}})

    @property
    def fps(self) -> float | None:
        """Wall-clock frames per second of the loop (reading, the stage and the outputs),
        the first frame left out: it carries the one-off compile (``first_frame_s``)."""
        if self.frames > 1 and self.first_frame_seconds is not None:
            rest = self.wall_seconds - self.first_frame_seconds
            return round((self.frames - 1) / rest, 2) if rest > 0 else None
        return round(self.frames / self.wall_seconds, 2) if self.wall_seconds > 0 else None


def progress(it: Iterable[T], *, total: int | None = None, desc: str = "", unit: str = "frame"):
    """tqdm progress bar on a terminal, silent when stderr is piped."""
    from tqdm import tqdm

    return iter(
        tqdm(it, total=total, desc=desc, unit=unit, disable=not sys.stderr.isatty(), leave=False)
    )


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


def run_frames(
    frames: Iterable[Frame],
    stage: Callable[[Frame], Any],
    outputs: Sequence[Any],
    *,
    total: int | None = None,
    desc: str = "",
    show_progress: bool = True,
    stats: RunStats | None = None,
) -> RunStats:
    """Push every frame through ``stage`` and hand each :class:`Step` to every output, in
    order; close every output whatever happens (see the module docstring). A
    :class:`KeyboardInterrupt` is caught and marked (``interrupted``); any other exception is
    recorded (``error``) and re-raised after the outputs are closed. ``stats``: fill this one
    (so a caller sees the counts also when an exception goes on)."""
    stats = RunStats() if stats is None else stats
    t0 = time.perf_counter()
    it: Iterator[Frame] = (
        progress(frames, total=total, desc=desc) if show_progress else iter(frames)
    )
    try:
        for frame in it:
            t1 = time.perf_counter()
            result = stage(frame)
            step = Step(frame, result, time.perf_counter() - t1)
            for o in outputs:
                o.write(step)
            stats.frames += 1
            stats.stage_seconds += step.seconds
            if stats.first_frame_seconds is None:
                stats.first_frame_seconds = time.perf_counter() - t0
    except KeyboardInterrupt:
        stats.interrupted = True
    except BaseException as exc:
        stats.error = _one_line(exc)
        raise
    finally:
        stats.wall_seconds = time.perf_counter() - t0
        for o in outputs:
            try:
                keys = o.close() or {}
            except Exception as exc:
                if stats.error is None:  # the run's own failure
                    stats.error = _one_line(exc)
                    raise
                continue  # an earlier error is being reported; closing the rest goes on
            stats.keys["files"].update(keys.pop("files", {}))
            stats.keys.update(keys)
    return stats


def prime(target: Any, images: Sequence[Any], *more: Any) -> bool:
    """Hand ``images`` — the first frames of a file — to ``target.prime`` when it has one (a
    tracker, segmenter or stage whose background model starts from them; see
    :meth:`granvid.segment.GranularSegmenter.prime`), and to each of ``more`` likewise; True
    when something was primed. Wrappers (a stage around a tracker and a trust scorer, a filter
    around a tracker) pass them on with this function: ``prime(tracker, images, scorer)``."""
    done = False
    for t in (target, *more):
        fn = getattr(t, "prime", None)
        done = (bool(fn(images)) if callable(fn) else False) or done
    return done


def run(
    source: Any,
    stage: Callable[[Frame], Any],
    outputs: Sequence[Any],
    *,
    command: str,
    out: str | Path,
    name: str | None = None,
    extra: Callable[[], dict[str, Any]] | None = None,
    desc: str | None = None,
    prime_frames: int | None = None,
    primer: Any = None,
) -> dict[str, Any]:
    """Run ``stage`` over an opened :class:`~granvid.io.VideoSource` with ``outputs``, then
    write ``out/summary.json`` (also after an interrupt or an error) and return it.

    ``name``: the source as given by the user (default ``source.description``); ``extra``:
    more summary keys, asked for after the loop (a tracker's configuration and the camera
    frames it measured). The keys every verb shares (README, "summary.json"): ``command``,
    ``source``, ``frames``, ``fps`` (wall clock, first frame apart), ``first_frame_s``,
    ``method_fps`` (the stage alone), ``seconds`` (whole run), ``size``, ``files``,
    ``interrupted`` / ``error`` / ``truncated`` + ``frames_expected`` when they apply.
    A :class:`KeyboardInterrupt` is re-raised once the summary is written.

    ``prime_frames``: **[decision]** the first that many frames of a file (not of a live
    camera or stream) are read ahead and given to :func:`prime` with ``primer`` (default: the
    stage), so background models start from their median rather than from the first frame;
    then every frame, those included, goes through the stage as usual. ``primed_frames`` in
    ``summary.json`` says how many primed a model (0: off, a live source, or nothing to
    prime); ``None`` (a verb without ``--prime``): no priming and no such key.
    """
    from granvid.io.writers import write_summary

    if prime_frames is not None and prime_frames < 0:
        raise ParameterError(f"prime_frames (--prime) must be >= 0, got {prime_frames}")
    t0 = time.perf_counter()
    stats = RunStats()
    try:
        with source:
            frames: Iterable[Frame] = source
            if prime_frames is not None:
                stats.keys["primed_frames"] = 0
                if prime_frames > 0 and not getattr(source, "live", False):
                    target = stage if primer is None else primer
                    frames = _primed(source, prime_frames, target, stats)
            run_frames(
                frames, stage, outputs, total=source.frame_count, desc=desc or command,
                stats=stats,
            )  # fmt: skip
    except BaseException as exc:  # run_frames names its own; this is closing the source's
        stats.error = stats.error or _one_line(exc)
        raise
    finally:
        summary = _summary(command, name or source.description, source, stats, t0)
        if stats.error is None and extra is not None:
            summary.update(extra())
        for o in outputs:
            if stats.error is None and stats.frames and hasattr(o, "finish"):
                files = o.finish(summary) or {}
                summary["files"].update(files)
        write_summary(out, summary)
    if stats.interrupted:
        raise KeyboardInterrupt
    return summary


def _primed(frames: Iterable[Frame], n: int, target: Any, stats: RunStats) -> Iterator[Frame]:
    """``frames`` with the first ``n`` read ahead and given to :func:`prime` first (inside
    :func:`run_frames`' loop, so an interrupt there is handled as any other), as many as fit
    in :data:`PRIME_BYTES`. A source that fails within those ``n`` (a corrupt frame) primes
    with the frames read before it, which are then processed as they would have been, before
    its error goes on."""
    it = iter(frames)
    ahead: list[Frame] = []
    held = 0
    failed: Exception | None = None
    try:
        while len(ahead) < n and held < PRIME_BYTES:
            ahead.append(next(it))
            held += ahead[-1].image.nbytes
    except StopIteration:
        pass
    except Exception as exc:  # the frames before it are still results to keep
        failed = exc
    done = bool(ahead) and prime(target, [f.image for f in ahead])
    stats.keys["primed_frames"] = len(ahead) if done else 0
    yield from ahead
    if failed is not None:
        raise failed
    yield from it


def _summary(command: str, name: str, source: Any, stats: RunStats, t0: float) -> dict:
    out: dict[str, Any] = {
        "command": command,
        "source": str(name),
        "frames": stats.frames,
        "fps": stats.fps,
        "method_fps": round(stats.frames / stats.stage_seconds, 2)
        if stats.stage_seconds > 0
        else None,
        "first_frame_s": None
        if stats.first_frame_seconds is None
        else round(stats.first_frame_seconds, 3),
        "seconds": round(time.perf_counter() - t0, 3),
        "size": list(source.size),
    }
    keys = dict(stats.keys)
    out["files"] = keys.pop("files")
    out.update(keys)
    expected = getattr(source, "frame_count", None)
    if stats.interrupted:
        out["interrupted"] = True
    elif stats.error is not None:
        out["error"] = stats.error
    elif expected and stats.frames < expected:
        out["truncated"], out["frames_expected"] = True, int(expected)
        print(
            f"granvid {command}: warning: {name}: {stats.frames} of the {expected} frames its "
            "container announces could be read (truncated or corrupt); the results cover those",
            file=sys.stderr,
        )
    return out


def prepare_output(path: str | Path, *, force: bool = False, reuse: bool = False) -> Path:
    """Make the output folder before any work, so a bad ``-o`` fails in one line at once.

    A folder holding another run's results (its ``summary.json``) is refused — stale files of
    an earlier run would mix with the new ones — unless ``force``: then the files that run
    listed in its summary (inside the folder) and the summary itself are removed first.
    ``reuse``: the folder may hold an earlier run's summary, which the run replaces (``watch``,
    a service restarted in place, writes only its summary there).
    """
    import json

    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ParameterError(f"-o {out}: exists and is not a folder")
    old = out / "summary.json"
    if old.exists() and not reuse:
        if not force:
            raise ParameterError(
                f"-o {out}: holds another run's results (summary.json); choose a new folder "
                "or add --force to replace them"
            )
        try:
            listed = json.loads(old.read_text(encoding="utf-8")).get("files", {})
        except (ValueError, OSError, AttributeError):
            listed = {}
        root = out.resolve()
        for p in listed.values() if isinstance(listed, dict) else ():
            target = Path(str(p)).resolve()
            if target == root or root not in target.parents:
                continue  # only what the run wrote inside its folder
            if target.is_dir():
                shutil.rmtree(target, ignore_errors=True)
            else:
                target.unlink(missing_ok=True)
        old.unlink(missing_ok=True)
    probe = out / ".granvid-write-test"
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise ParameterError(f"-o {out}: cannot write there ({exc.strerror or exc})") from None
    return out
