"""Per-frame cost of the chapter-2 segmenters and RE-SpTmp at 320×240, vs MOG2 on the same
frames, one thread, each row paired with MOG2 (:func:`granvid.bench.paired_ms`)."""

from __future__ import annotations

from granvid.bench import Row, paired_ms, single_thread, suite


@suite("segment")
def bench_segment(n: int = 60) -> list[Row]:
    from granvid.bench.granules import bench_frames
    from granvid.segment.registry import make_segmenter
    from granvid.synth import make_scene
    from granvid.track import RESpTmpTracker
    from granvid.types import Box, Frame

    rows: list[Row] = []
    with single_thread():
        frames, origin = bench_frames((320, 240), n)
        for name in ("re-uneqgr", "re-window", "otsu", "tpe", "ldd", "knn", "granular"):

            def go(name: str = name) -> None:
                seg = make_segmenter(name)
                for f in frames:
                    seg.apply(f)

            go()  # load compiled kernels
            rows.append(
                Row("segment", name, "320x240", n, *paired_ms(go, frames, repeat=3), origin)
            )
        # RE-SpTmp from a box drawn on the walker once he is in full view (a 150-frame scene:
        # about 3 px a frame), over the next n frames; and from his last full view until the
        # scene ends, the frames where he leaves and the tracker searches for him (lost)
        scene = make_scene("single", frames=150, seed=0)
        imgs = [scene.render(t)[0] for t in range(150)]
        vis = [r[0]["visibility"] if r else 0.0 for r in scene.records]
        first = next(t for t, v in enumerate(vis) if v >= 1.0)
        last = max(t for t, v in enumerate(vis) if v >= 1.0)
        for t0, stop, what in (
            (first, min(first + 1 + n, len(imgs)), "re-sptmp (init + updates)"),
            (last, len(imgs), "re-sptmp, target leaving, then lost"),
        ):
            box = Box(*scene.records[t0][0]["visible"])

            def track(t0: int = t0, stop: int = stop, box: Box = box) -> None:
                tr = RESpTmpTracker()
                tr.init(Frame(t0, t0 / 15, imgs[t0]), box)
                for t in range(t0 + 1, stop):
                    tr.update(Frame(t, t / 15, imgs[t]))

            track()
            k = stop - t0 - 1
            note = f"synthetic single, frames {t0 + 1}-{stop - 1}"
            rows.append(Row("segment", what, "320x240", k,
                            *paired_ms(track, imgs[t0 + 1 : stop], repeat=3), note))  # fmt: skip
    return rows
