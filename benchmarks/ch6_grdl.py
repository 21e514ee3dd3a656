"""Chapter 6: the granulated first convolution against the same layer at pixel level.

    .venv/bin/python benchmarks/ch6_grdl.py [--frames 10]

Book Tables 6.1-6.4 style, first layer only (the network, its training and GrDLODT are not
built yet; their accuracy columns wait for them). On synthetic `multi` frames at 320×240 and on
CDnet highway / TUD-Campus frames at 240 px (when ``../shared/data`` is there), for first layers
of 8 filters 3×3, 32 filters 7×7 and 96 filters 11×11 (AlexNet's first layer, with stride 1 and
"same" padding), one thread: kernel evaluations and ms/frame of the ordinary convolution
(``torch.nn.Conv2d``) and of the granulated one over equal 3×3 windows, quadtree blocks and
spatio-color granules (Thr 30). The granulation's own cost is a column of its own (MOG2 on the
same frames in the same run for scale).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

import realdata as R
from granvid.bench import mog2_ms, single_thread
from granvid.granules import Quadtree, SpatioColor, windows
from granvid.recognize.granulated import GranulatedConv2d
from granvid.synth import make_scene

LAYERS = ((8, 3), (32, 7), (96, 11))


def _granulate(name: str, img: np.ndarray):
    gray = img.mean(axis=2)
    if name == "3×3 windows":
        return windows(gray.shape, 3)
    if name == "quadtree":
        return Quadtree()(gray)
    return SpatioColor(30)(img)


def _ms(fn, repeat: int = 3) -> float:
    fn()
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return 1000 * best


def table(name: str, frames: list[np.ndarray]) -> None:
    H, W = frames[0].shape[:2]
    mog = mog2_ms(frames)
    print(f"\n{name}, {W}×{H}, {len(frames)} frames (MOG2 {mog:.2f} ms/frame)")
    print("| first layer | granules | granules / frame | evaluations | × fewer | granulation ms "
          "| layer ms | × pixel level's time |")  # fmt: skip
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    xs = [torch.from_numpy(f.astype(np.float32)).permute(2, 0, 1)[None] / 255 for f in frames]
    for filters, k in LAYERS:
        torch.manual_seed(0)
        conv = torch.nn.Conv2d(3, filters, k, padding=k // 2)
        with torch.no_grad():
            dense = np.mean([_ms(lambda x=x, c=conv: c(x)) for x in xs])
            full = H * W * filters
            print(
                f"| {filters}×{k}×{k} | pixel level | {H * W} | {full} | 1 | — | {dense:.2f} | 1 |"
            )
            layer = GranulatedConv2d(conv)
            for g_name in ("3×3 windows", "quadtree", "spatio-color"):
                grans = [_granulate(g_name, f) for f in frames]
                g_ms = np.mean([_ms(lambda f=f, m=g_name: _granulate(m, f), 1) for f in frames])
                layer.reset()
                for x, g in zip(xs, grans):
                    layer(x, g)
                ev = layer.evaluations / len(xs)
                ms = np.mean([_ms(lambda x=x, g=g, f=layer: f(x, g)) for x, g in zip(xs, grans)])
                n = np.mean([g.n for g in grans])
                print(f"| {filters}×{k}×{k} | {g_name} | {n:.0f} | {ev:.0f} | {full / ev:.0f} "
                      f"| {g_ms:.2f} | {ms:.2f} | {ms / dense:.2f} |")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=10)
    args = ap.parse_args()
    torch.set_num_threads(1)
    with single_thread():
        s = make_scene("multi", frames=150, seed=1)
        table("synthetic multi", [s.render(t)[0] for t in range(30, 30 + args.frames)])
        for name, load in (("CDnet highway dev", R.cdnet), ("TUD-Campus", R.tud)):
            seq = load(240)
            if seq is None:
                print(f"\n{name}: not in ../shared/data, skipped")
                continue
            table(name, [f.image for f in seq.frames[20 : 20 + args.frames]])


if __name__ == "__main__":
    main()
