"""Per-frame cost of the unsupervised trackers (NRFT, the rule bases of ch. 3) at 320×240 vs
MOG2 on the same frames, each row paired with MOG2 (:func:`granvid.bench.paired_ms`)."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from granvid.bench import Row, paired_ms, single_thread, suite


def _ms(make: Callable[[], object], frames: Sequence) -> tuple[float, float]:
    """ms/frame of a fresh ``make()`` fed every frame and of MOG2 on the same frames, paired
    (:func:`granvid.bench.paired_ms`; after one untimed pass, so numba's compile or cache load
    is not counted)."""

    def go() -> None:
        stage = make()
        for f in frames:
            stage.update(f)  # type: ignore[attr-defined]

    go()
    images = [getattr(f, "image", f) for f in frames]
    return paired_ms(go, images)


@suite("track")
def bench_track(n: int = 90) -> list[Row]:
    from granvid.synth import make_scene
    from granvid.track.registry import RULE_BASES, make_tracker
    from granvid.types import Frame

    scene = make_scene("occlusion+sudden-change", frames=n, seed=1)
    frames = [Frame(t, t / 15, scene.render(t)[0]) for t in range(n)]
    note = "synthetic occlusion+sudden-change"
    rows: list[Row] = []
    with single_thread():
        rows.append(Row("track", "nrft", "320x240", n, *_ms(lambda: make_tracker("nrft"), frames),
                        note))  # fmt: skip
        for m in RULE_BASES:  # book ch. 3
            rows.append(Row("track", m, "320x240", n, *_ms(lambda m=m: make_tracker(m), frames),
                            note))  # fmt: skip
        try:
            ms, mog = _ms(lambda: make_tracker("mog2-norfair"), frames)
            rows.append(Row("track", "mog2-norfair", "320x240", n, ms, mog, note))
        except Exception as exc:  # noqa: BLE001 - the baseline (Norfair) is optional
            rows.append(Row("track", "mog2-norfair", "320x240", 0, float("nan"), float("nan"),
                            f"not run: {exc}"))  # fmt: skip
        rows += _real_rows()
    return rows


def _real_rows() -> list[Row]:
    """NRFT on real video when ``../shared/data`` is there: TUD-Campus (crowded; ≈ 2000
    granules per frame against ≈ 100 in the synthetic scene) and CDnet highway frames 470–589
    (cars), both at 240 px height; the rule bases on the highway frames; and the camera-motion
    estimate behind ``--stabilize`` and
    ``camera_motion_frames`` on the highway frames."""
    from granvid.bench.granules import DATA
    from granvid.io import open_source
    from granvid.segment.camera import CameraMotion
    from granvid.track.registry import RULE_BASES, make_tracker

    rows: list[Row] = []
    for root, sel, note in (
        (DATA / "mot" / "TUD-Campus", {}, "TUD-Campus (real)"),
        (DATA / "cdnet_highway_dev" / "input", {"start": 469, "stop": 589}, "CDnet highway (real)"),
    ):
        if not root.is_dir():
            continue
        with open_source(root, height=240, **sel) as src:
            imgs = [f.image for f in src]
        size = f"{imgs[0].shape[1]}x{imgs[0].shape[0]}"
        rows.append(Row("track", "nrft", size, len(imgs), *_ms(lambda: make_tracker("nrft"), imgs),
                        note))  # fmt: skip
        if "highway" in note:
            for m in RULE_BASES:
                rows.append(Row("track", m, size, len(imgs),
                                *_ms(lambda m=m: make_tracker(m), imgs), note))  # fmt: skip
            rows.append(Row("track", "camera motion (--stabilize)", size, len(imgs),
                            *_ms(CameraMotion, imgs), note))  # fmt: skip
    return rows
