"""Compiled per-frame helpers of :mod:`granvid.types` (kept apart so the types import
without numba)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def gray_u8(img, out):  # pragma: no cover - compiled
    """``out = 0.3 R + 0.59 G + 0.11 B`` in float32, in :func:`granvid.types.to_gray`'s order
    (``(R·0.3 + G·0.59) + B·0.11``, no fused multiply-add), for an ``H × W × 3`` uint8 image."""
    H, W, _ = img.shape
    w0, w1, w2 = np.float32(0.3), np.float32(0.59), np.float32(0.11)
    for y in range(H):
        for x in range(W):
            r = np.float32(img[y, x, 0]) * w0
            g = np.float32(img[y, x, 1]) * w1
            out[y, x] = (r + g) + np.float32(img[y, x, 2]) * w2
