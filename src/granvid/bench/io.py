"""Decode throughput: MP4 at 320×240 and 640×480 and a JPG folder, vs MOG2 on the same frames,
each row paired with MOG2 (:func:`granvid.bench.paired_ms`)."""

from __future__ import annotations

import tempfile
from pathlib import Path

import cv2
import numpy as np

from granvid.bench import Row, paired_ms, single_thread, suite


def _clip(size: tuple[int, int], frames: int) -> list[np.ndarray]:
    from granvid.synth import make_scene

    scene = make_scene("multi+noise", frames=frames, size=size, seed=3)
    return [scene.render(t)[0] for t in range(frames)]


def _decode_row(name: str, size: tuple[int, int], spec: Path) -> Row:
    """Time reading every frame of ``spec``; MOG2 runs on exactly the frames read (one
    untimed read first gives them), paired with each timed read."""
    from granvid.io import open_source

    decoded: list[np.ndarray] = []

    def decode() -> None:
        decoded.clear()
        with open_source(spec) as src:
            decoded.extend(f.image for f in src)

    decode()
    frames = list(decoded)
    ms, mog = paired_ms(decode, frames, repeat=3)
    return Row("io", name, f"{size[0]}x{size[1]}", len(frames), ms, mog)


@suite("io")
def bench_io(frames: int = 120) -> list[Row]:
    from granvid.io.writers import VideoWriter

    rows: list[Row] = []
    with single_thread(), tempfile.TemporaryDirectory() as tmp:
        for size in ((320, 240), (640, 480)):
            imgs = _clip(size, frames)
            mp4 = Path(tmp) / f"clip{size[0]}.mp4"
            with VideoWriter(mp4, 15.0, size) as vw:
                for im in imgs:
                    vw.write(im)
            rows.append(_decode_row("decode mp4 (h264)", size, mp4))
            if size == (320, 240):
                folder = Path(tmp) / "jpg"
                folder.mkdir()
                for i, im in enumerate(imgs):
                    cv2.imwrite(
                        str(folder / f"{i + 1:06d}.jpg"), cv2.cvtColor(im, cv2.COLOR_RGB2BGR)
                    )
                rows.append(_decode_row("read JPG folder", size, folder))
    return rows
