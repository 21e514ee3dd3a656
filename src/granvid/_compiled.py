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


@njit(cache=True)
def iou_xywh(a, b, out):  # pragma: no cover - compiled
    """``out[i, j]`` = IoU of boxes ``a[i]`` and ``b[j]`` (``x y w h`` float64 rows), in
    :func:`granvid.types.iou_matrix`'s order of operations: the overlap's sides and the areas
    clipped at 0, the union ``(area_a + area_b) − inter``, 0 where the union is not positive."""
    for i in range(a.shape[0]):
        ax0, ay0 = a[i, 0], a[i, 1]
        ax1, ay1 = ax0 + a[i, 2], ay0 + a[i, 3]
        area_a = max(a[i, 2], 0.0) * max(a[i, 3], 0.0)
        for j in range(b.shape[0]):
            bx0, by0 = b[j, 0], b[j, 1]
            bx1, by1 = bx0 + b[j, 2], by0 + b[j, 3]
            iw = max(min(ax1, bx1) - max(ax0, bx0), 0.0)
            ih = max(min(ay1, by1) - max(ay0, by0), 0.0)
            inter = iw * ih
            union = area_a + max(b[j, 2], 0.0) * max(b[j, 3], 0.0) - inter
            out[i, j] = inter / union if union > 0 else 0.0
