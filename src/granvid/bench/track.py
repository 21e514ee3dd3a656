"""Per-frame cost of the unsupervised trackers at 320×240 vs MOG2 on the same frames."""

from __future__ import annotations

from granvid.bench import Row, mog2_ms, single_thread, suite, time_ms


@suite("track")
def bench_track(n: int = 90) -> list[Row]:
    from granvid.synth import make_scene
    from granvid.track.nrft import NRFTTracker
    from granvid.types import Frame

    scene = make_scene("occlusion+sudden-change", frames=n, seed=1)
    frames = [Frame(t, t / 15, scene.render(t)[0]) for t in range(n)]
    rows: list[Row] = []
    with single_thread():
        mog = mog2_ms([f.image for f in frames])

        def nrft() -> None:
            tr = NRFTTracker()
            for f in frames:
                tr.update(f)

        nrft()
        rows.append(
            Row(
                "track",
                "nrft",
                "320x240",
                n,
                time_ms(nrft, repeat=2, per=n),
                mog,
                "synthetic occlusion+sudden-change",
            )
        )
        try:
            from granvid.track.baselines import MOG2NorfairTracker

            def base() -> None:
                tr = MOG2NorfairTracker()
                for f in frames:
                    tr.update(f)

            rows.append(
                Row(
                    "track",
                    "mog2-norfair",
                    "320x240",
                    n,
                    time_ms(base, repeat=2, per=n),
                    mog,
                    "synthetic occlusion+sudden-change",
                )
            )
        except Exception as exc:  # noqa: BLE001 - the baseline is optional
            rows.append(
                Row("track", "mog2-norfair", "320x240", 0, float("nan"), mog, f"not run: {exc}")
            )
        rows += _real_rows()
    return rows


def _real_rows() -> list[Row]:
    """NRFT on real video when ``../shared/data`` is there: TUD-Campus (crowded; ≈ 2000
    granules per frame against ≈ 100 in the synthetic scene) and CDnet highway frames 470–589
    (cars), both at 240 px height; and the camera-motion estimate behind ``--stabilize`` and
    ``camera_motion_frames`` on the highway frames."""
    from granvid.bench.granules import DATA
    from granvid.io import open_source
    from granvid.segment.camera import CameraMotion
    from granvid.track.nrft import NRFTTracker

    rows: list[Row] = []
    for root, sel, note in (
        (DATA / "mot" / "TUD-Campus", {}, "TUD-Campus (real)"),
        (DATA / "cdnet_highway_dev" / "input", {"start": 469, "stop": 589}, "CDnet highway (real)"),
    ):
        if not root.is_dir():
            continue
        with open_source(root, height=240, **sel) as src:
            imgs = [f.image for f in src]
        mog = mog2_ms(imgs)

        def nrft(imgs=imgs) -> None:
            tr = NRFTTracker()
            for im in imgs:
                tr.update(im)

        nrft()
        size = f"{imgs[0].shape[1]}x{imgs[0].shape[0]}"
        rows.append(Row("track", "nrft", size, len(imgs), time_ms(nrft, repeat=2, per=len(imgs)),
                        mog, note))  # fmt: skip
        if "highway" in note:

            def camera(imgs=imgs) -> None:
                cm = CameraMotion()
                for im in imgs:
                    cm.update(im)

            rows.append(Row("track", "camera motion (--stabilize)", size, len(imgs),
                            time_ms(camera, repeat=3, per=len(imgs)), mog, note))  # fmt: skip
    return rows
