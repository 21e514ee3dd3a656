"""Per-frame cost of conceptualization (ch. 7) at 320×240 vs MOG2 on the same frames, and the
pipeline of ``granvid analyze`` (NRFT + conceptualization + trust); each row paired with MOG2
(:func:`granvid.bench.paired_ms`)."""

from __future__ import annotations

from granvid.bench import Row, paired_ms, single_thread, suite


@suite("concept")
def bench_concept(n: int = 120) -> list[Row]:
    from granvid.concept import Conceptualizer
    from granvid.pipeline import Analyzer
    from granvid.synth import make_scene
    from granvid.types import Frame

    rows: list[Row] = []
    with single_thread():
        for scenario in ("sudden-change", "random-motion"):
            scene = make_scene(scenario, frames=n, seed=0)
            frames = [Frame(t, t / 15, scene.render(t)[0]) for t in range(n)]

            def concept(frames=frames) -> None:
                cz = Conceptualizer()
                for f in frames:
                    cz.update(f)

            concept()  # compile / load the numba cache
            ms, mog = paired_ms(concept, [f.image for f in frames])
            rows.append(Row("concept", "conceptualizer", "320x240", n, ms, mog,
                            f"synthetic {scenario}"))  # fmt: skip
        scene = make_scene("occlusion+sudden-change", frames=n, seed=6)
        frames = [Frame(t, t / 15, scene.render(t)[0]) for t in range(n)]

        def pipeline() -> None:
            a = Analyzer()
            for f in frames:
                a.update(f)

        pipeline()
        ms, mog = paired_ms(pipeline, [f.image for f in frames])
        rows.append(Row("concept", "analyze (nrft+concept+trust)", "320x240", n, ms, mog,
                        "synthetic occlusion+sudden-change"))  # fmt: skip
        rows += _real_rows()
    return rows


def _real_rows() -> list[Row]:
    """The main job on CDnet highway frames 470-589 at 240 px (real), when ``../shared/data``
    is there: its default (the conceptualizer classes NRFT's tracks) and with the book's
    motion granules."""
    from granvid.bench.granules import DATA
    from granvid.concept import Conceptualizer
    from granvid.io import open_source
    from granvid.pipeline import Analyzer

    root = DATA / "cdnet_highway_dev" / "input"
    if not root.is_dir():
        return []
    with open_source(root, height=240, start=469, stop=589) as src:
        frames = list(src)
    size = f"{frames[0].image.shape[1]}x{frames[0].image.shape[0]}"
    rows = []
    for what, make in (("analyze (nrft+concept+trust)", Analyzer),
                       ("analyze --objects motion", lambda: Analyzer(
                           conceptualizer=Conceptualizer()))):  # fmt: skip

        def pipeline(make=make) -> None:
            a = make()
            for f in frames:
                a.update(f)

        pipeline()
        ms, mog = paired_ms(pipeline, [f.image for f in frames])
        rows.append(Row("concept", what, size, len(frames), ms, mog, "CDnet highway (real)"))
    return rows
