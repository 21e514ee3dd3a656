"""Benchmark harness: per-frame cost as a ratio to OpenCV MOG2 on the same frames, same run.

Machines are noisy, so every number is reported beside MOG2's cost measured in the same process
on the same frames, and the ratio is what targets are stated in. Everything runs on one thread
(:func:`single_thread`). Suites register with :func:`suite`; ``granvid bench NAME`` runs one,
``granvid bench all`` runs them all.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["Row", "suite", "SUITES", "mog2_ms", "time_ms", "single_thread", "markdown_table"]


@dataclass
class Row:
    """One benchmark result: cost per frame of ``name`` and of MOG2 on the same frames."""

    suite: str
    name: str
    size: str
    frames: int
    ms_per_frame: float
    mog2_ms_per_frame: float
    note: str = ""

    @property
    def ratio(self) -> float:
        return self.ms_per_frame / self.mog2_ms_per_frame

    def to_dict(self) -> dict[str, object]:
        d = asdict(self)
        d["ratio_vs_mog2"] = round(self.ratio, 3)
        d["ms_per_frame"] = round(self.ms_per_frame, 4)
        d["mog2_ms_per_frame"] = round(self.mog2_ms_per_frame, 4)
        return d


SUITES: dict[str, Callable[[], list[Row]]] = {}


def suite(name: str):
    """Register a benchmark suite (a function returning rows)."""

    def deco(fn: Callable[[], list[Row]]) -> Callable[[], list[Row]]:
        SUITES[name] = fn
        return fn

    return deco


@contextlib.contextmanager
def single_thread() -> Iterator[None]:
    """Run OpenCV and numba on one thread inside the block."""
    import cv2

    prev_cv = cv2.getNumThreads()
    cv2.setNumThreads(1)
    prev_nb = None
    try:
        import numba

        prev_nb = numba.get_num_threads()
        numba.set_num_threads(1)
    except (ImportError, ValueError):
        pass
    try:
        yield
    finally:
        cv2.setNumThreads(prev_cv)
        if prev_nb is not None:
            import numba

            numba.set_num_threads(prev_nb)


def time_ms(fn: Callable[[], object], *, repeat: int = 3, per: int = 1) -> float:
    """Best-of-``repeat`` wall time of ``fn()`` in ms, divided by ``per`` (frames per call)."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return 1000.0 * best / per


def paired_ms(
    fn: Callable[[], object], frames: Sequence[np.ndarray], *, repeat: int = 5
) -> tuple[float, float]:
    """``fn()``'s and MOG2's cost per frame (ms) on ``frames``, measured in pairs: each of the
    ``repeat`` rounds runs MOG2 (:func:`mog2_ms`, one pass) and then ``fn`` once, and the round
    whose ratio is the median gives both numbers. On a shared host the speed drifts within
    seconds (MOG2 ran at 1.2 and 2.2 ms a frame in two rows of one run), so the two taken a
    minute apart, each as a best of N, can disagree by a third; a pair sees the same host."""
    pairs = []
    for _ in range(repeat):
        mog = mog2_ms(frames, repeat=1)
        t0 = time.perf_counter()
        fn()
        pairs.append((1000.0 * (time.perf_counter() - t0) / len(frames), mog))
    pairs.sort(key=lambda p: p[0] / p[1])
    return pairs[len(pairs) // 2]


def mog2_ms(frames: Sequence[np.ndarray], *, repeat: int = 3) -> float:
    """MOG2's cost per frame (ms) on ``frames`` (RGB or gray), default OpenCV parameters with
    shadow detection off, a fresh model each repeat."""
    import cv2

    def go() -> None:
        m = cv2.createBackgroundSubtractorMOG2(detectShadows=False)
        for f in frames:
            m.apply(f)

    return time_ms(go, repeat=repeat, per=len(frames))


def markdown_table(rows: Sequence[Row]) -> str:
    lines = [
        "| suite | what | size | frames | ms/frame | MOG2 ms/frame | ratio | note |",
        "|---|---|---|---:|---:|---:|---:|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r.suite} | {r.name} | {r.size} | {r.frames} | {r.ms_per_frame:.3f} | "
            f"{r.mog2_ms_per_frame:.3f} | {r.ratio:.2f} | {r.note} |"
        )
    return "\n".join(lines)


def load_suites() -> None:
    """Import the modules that define suites."""
    from granvid.bench import concept as _concept  # noqa: F401
    from granvid.bench import granules as _granules  # noqa: F401
    from granvid.bench import io as _io  # noqa: F401
    from granvid.bench import segment as _segment  # noqa: F401
    from granvid.bench import track as _track  # noqa: F401
