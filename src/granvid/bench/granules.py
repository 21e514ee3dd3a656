"""Per-frame cost of every granulation, and of the rough-entropy threshold, vs MOG2 on the same
frames, each row paired with MOG2 (:func:`granvid.bench.paired_ms`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from granvid.bench import Row, paired_ms, single_thread, suite

DATA = Path(__file__).resolve().parents[3] / ".." / "shared" / "data"


def bench_frames(size: tuple[int, int], n: int) -> tuple[list[np.ndarray], str]:
    """Real frames when ``../shared/data`` is there (CDnet highway at 320×240, TUD-Campus at
    640×480), else a synthetic ``multi+noise`` scene; returns the frames and their origin."""
    from granvid.io import open_source

    real = {
        (320, 240): (DATA / "cdnet_highway_dev", 470),
        (640, 480): (DATA / "mot" / "TUD-Campus", 0),
    }
    if size in real and real[size][0].is_dir():
        root, start = real[size]
        with open_source(root, start=start, stop=start + n) as src:
            frames = [f.image for f in src]
        if len(frames) == n and frames[0].shape[1::-1] == size:
            return frames, root.name
    from granvid.synth import make_scene

    s = make_scene("multi+noise", frames=n, size=size, seed=5)
    return [s.render(t)[0] for t in range(n)], "synthetic multi+noise"


def _rows_for(size: tuple[int, int], n: int) -> list[Row]:
    from granvid.granules import Quadtree, SpatioColor, SpatioTemporal, windows
    from granvid.rough import optimal_threshold
    from granvid.types import to_gray

    frames, origin = bench_frames(size, n)
    tag = f"{size[0]}x{size[1]}"
    rows: list[Row] = []
    qt = Quadtree()
    sc = SpatioColor(30.0)
    sco = SpatioColor(30.0, overlap=True)
    first = qt(to_gray(frames[0]))
    for f in frames[:2]:  # load compiled kernels outside the timings
        sc(f)
        sco(f)

    def run(fn, name: str) -> None:
        ms, mog = paired_ms(lambda: [fn(f) for f in frames], frames, repeat=3)
        rows.append(Row("granules", name, tag, len(frames), ms, mog, origin))

    prev = [128]

    def qt_reuse(f: np.ndarray) -> int:
        lo, hi = first.minmax(to_gray(f))
        r = optimal_threshold(
            lo.astype(np.int64),
            hi.astype(np.int64),
            first.size,
            window=(prev[0] - 16, prev[0] + 16),
        )
        prev[0] = r.threshold
        return r.threshold

    def full_re(f: np.ndarray) -> int:
        lo, hi = first.minmax(to_gray(f))
        return optimal_threshold(lo.astype(np.int64), hi.astype(np.int64), first.size).threshold

    stg = SpatioTemporal(6, adapt=True)
    for f in frames[:7]:
        stg.update(f)
    run(lambda f: windows(f.shape[:2], 4, image=f).mean, "windows 4x4 (+ means)")
    run(lambda f: qt(to_gray(f)), "quadtree decomposition (first frame)")
    run(qt_reuse, "quadtree reuse + RE threshold (±16 window)")
    run(full_re, "quadtree reuse + RE threshold (all 256)")
    run(sc, "spatio-color Thr 30 (non-overlapping)")
    run(sco, "spatio-color Thr 30 (overlapping)")
    run(stg.update, "spatio-temporal P=6 (adaptive Thr_t)")
    return rows


@suite("granules")
def bench_granules(n: int = 40) -> list[Row]:
    with single_thread():
        return _rows_for((320, 240), n) + _rows_for((640, 480), n)
