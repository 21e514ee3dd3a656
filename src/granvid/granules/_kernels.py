"""Compiled hot loops of every granulation (numba, ``cache=True``).

All kernels work on flat (raveled, C-order) arrays and take their scratch buffers as arguments so
callers can reuse them across frames. Nothing here allocates per pixel; the only growth is the
CSR pixel buffer of overlapping granulations, doubled when full.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# ruff: noqa: N803, N806 - loop-level names follow the maths (H, W, P)


@njit(cache=True)
def quadtree_leaves(gray, thr, min_block, labels, bbox):  # pragma: no cover - compiled
    """Split blocks into four while ``max − min > thr`` (book ch. 2, SPEC §1.4.2).

    A block is split along an axis only while that side is at least ``2·min_block`` long, so
    leaves are at least ``min_block`` pixels a side (or the whole image side). Writes the leaf id
    of every pixel into ``labels`` (H × W int32) and leaf boxes ``x0, y0, x1, y1`` into ``bbox``
    (capacity rows); returns the number of leaves.
    """
    H, W = gray.shape
    cap = H * W + 4
    stack = np.empty((cap, 4), np.int32)
    top = 0
    stack[0, 0], stack[0, 1], stack[0, 2], stack[0, 3] = 0, 0, H, W
    top = 1
    n = 0
    while top > 0:
        top -= 1
        y0, x0, h, w = stack[top, 0], stack[top, 1], stack[top, 2], stack[top, 3]
        lo = gray[y0, x0]
        hi = lo
        for y in range(y0, y0 + h):
            for x in range(x0, x0 + w):
                v = gray[y, x]
                if v < lo:
                    lo = v
                elif v > hi:
                    hi = v
        split_y = h >= 2 * min_block
        split_x = w >= 2 * min_block
        if hi - lo > thr and (split_y or split_x):
            hs = h // 2 if split_y else h
            ws = w // 2 if split_x else w
            # push in reverse so the top-left child is processed first
            for cy in range(1 if split_y else 0, -1, -1):
                for cx in range(1 if split_x else 0, -1, -1):
                    yy = y0 + (hs if cy == 1 else 0)
                    xx = x0 + (ws if cx == 1 else 0)
                    hh = (h - hs) if cy == 1 else hs
                    ww = (w - ws) if cx == 1 else ws
                    stack[top, 0], stack[top, 1], stack[top, 2], stack[top, 3] = yy, xx, hh, ww
                    top += 1
        else:
            for y in range(y0, y0 + h):
                for x in range(x0, x0 + w):
                    labels[y, x] = n
            bbox[n, 0], bbox[n, 1], bbox[n, 2], bbox[n, 3] = x0, y0, x0 + w, y0 + h
            n += 1
    return n


_DY = np.array([-1, 1, 0, 0, -1, -1, 1, 1], np.int64)
_DX = np.array([0, 0, -1, 1, -1, 1, -1, 1], np.int64)


@njit(cache=True)
def grow_color_crisp(img, H, W, thr, conn8, labels, qp, seeds, plab, imgp):  # pragma: no cover
    """Non-overlapping spatio-color granules (Eq. 3.1, ``overlap=False``).

    ``img`` is ``(H·W) × C`` uint8 or float32; ``labels`` (H·W int32) receives the granule of
    every pixel. Seeds are taken in raster order among pixels in no granule; a granule grows
    through 4/8-connected pixels in no granule whose L∞ colour distance to the seed is < ``thr``.
    Scratch: ``plab`` ((H+2)·(W+2) int32) holds the labels with a one-pixel border marked taken,
    so the growth needs no bounds test, and ``imgp`` ((H+2)·(W+2) × C, ``img``'s dtype) the
    image in the same padded layout, so one index serves both; ``qp`` (H·W int32) is the queue.
    A pixel that fails the test against a granule's seed is marked so (``−2 − granule``) and is
    not tested again by that granule's other pixels (the test depends on the seed alone).
    8-bit RGB has a faster fill of the same granules, :func:`grow_color_crisp_rgb8`.
    """
    C = img.shape[1]
    nk = 8 if conn8 else 4
    Wp = W + 2
    _pad(img, H, W, plab, imgp)
    offp = np.array([-Wp, Wp, -1, 1, -Wp - 1, -Wp + 1, Wp - 1, Wp + 1], np.int64)
    sv = np.empty(C, np.float32)
    n = 0
    for y in range(H):
        row = (y + 1) * Wp + 1
        for x in range(W):
            ps = row + x
            if plab[ps] >= 0:
                continue
            plab[ps] = n
            seeds[n] = y * W + x
            rej = np.int32(-2 - n)
            for c in range(C):
                sv[c] = imgp[ps, c]
            head = 0
            tail = 1
            qp[0] = ps
            while head < tail:
                p = qp[head]
                head += 1
                for k in range(nk):
                    r = p + offp[k]
                    v = plab[r]
                    if v >= 0 or v == rej:  # taken, the border, or failed this seed already
                        continue
                    ok = True
                    for c in range(C):
                        if abs(imgp[r, c] - sv[c]) >= thr:
                            ok = False
                            break
                    if ok:
                        plab[r] = n
                        qp[tail] = r
                        tail += 1
                    else:
                        plab[r] = rej
            n += 1
    _unpad(plab, H, W, labels)
    return n


@njit(cache=True)
def _pad(img, H, W, plab, imgp):  # pragma: no cover - compiled
    """The padded layout of the crisp growths: ``plab`` free (−1) inside and taken on a
    one-pixel border, ``imgp`` the image at the same indices."""
    C = img.shape[1]
    Wp = W + 2
    taken = np.int32(2147483647)
    # the border taken, the inside free and the image copied in one pass (a pass that marks
    # everything taken first, and a copy over a run-time channel count, took 3× as long)
    for i in range(Wp):
        plab[i] = taken
        plab[(H + 1) * Wp + i] = taken
    for y in range(H):
        row = (y + 1) * Wp
        plab[row] = taken
        plab[row + W + 1] = taken
        for x in range(W):
            plab[row + 1 + x] = -1
        base = y * W
        if C == 3:
            for x in range(W):
                imgp[row + 1 + x, 0] = img[base + x, 0]
                imgp[row + 1 + x, 1] = img[base + x, 1]
                imgp[row + 1 + x, 2] = img[base + x, 2]
        else:
            for x in range(W):
                for c in range(C):
                    imgp[row + 1 + x, c] = img[base + x, c]


@njit(cache=True)
def _unpad(plab, H, W, labels):  # pragma: no cover - compiled
    Wp = W + 2
    for y in range(H):
        row = (y + 1) * Wp + 1
        for x in range(W):
            labels[y * W + x] = plab[row + x]


@njit(cache=True)
def grow_color_crisp_rgb8(
    img, H, W, thr, conn8, labels, stack, seeds, plab, imgp
):  # pragma: no cover - compiled
    """:func:`grow_color_crisp` for 8-bit RGB (every video frame): the same granules, labels and
    seeds, filled run by run (a scanline flood fill) instead of pixel by pixel.

    From the seed, the run of passing pixels along its row is filled, then the ranges of the
    rows above and below it (one pixel wider each side when 8-connected) are scanned in memory
    order, each passing pixel starting a run of its own. The region is the same connected set
    the pixel growth finds (membership depends on the seed's colour and the pixels still free,
    not on the order of the visit); measured on TUD-Campus and CDnet highway frames at 240 px,
    about 20 % faster. The colour test is written out in integers (``|d| < thr ⇔ |d| < ⌈thr⌉``):
    through a helper function the fill ran slower than the pixel growth. ``stack`` (≥ 4·H·W + 4
    int64) holds the ranges still to scan: at most two per filled run.
    """
    Wp = W + 2
    _pad(img, H, W, plab, imgp)
    ti = np.int32(np.ceil(thr))
    ext = 1 if conn8 else 0
    n = 0
    for y in range(H):
        row = (y + 1) * Wp + 1
        for x in range(W):
            ps = row + x
            if plab[ps] >= 0:
                continue
            seeds[n] = y * W + x
            rej = np.int32(-2 - n)
            s0 = np.int32(imgp[ps, 0])
            s1 = np.int32(imgp[ps, 1])
            s2 = np.int32(imgp[ps, 2])
            stack[0] = ps  # the first range: the seed (it passes its own test, ⌈thr⌉ ≥ 1)
            stack[1] = ps
            top = 2
            while top > 0:
                top -= 2
                lo = stack[top]
                hi = stack[top + 1]
                p = lo
                while p <= hi:
                    v = plab[p]
                    if v >= 0 or v == rej:  # taken, the border, or failed this seed already
                        p += 1
                        continue
                    if not (
                        abs(np.int32(imgp[p, 0]) - s0) < ti
                        and abs(np.int32(imgp[p, 1]) - s1) < ti
                        and abs(np.int32(imgp[p, 2]) - s2) < ti
                    ):
                        plab[p] = rej
                        p += 1
                        continue
                    plab[p] = n
                    a = p
                    b = p
                    # the run through p: leftwards only from the range's first pixel (inside
                    # the range, the pixel before failed, is taken, or is this granule's),
                    # then rightwards
                    for d in range(0 if p == lo else 1, 2):
                        step = 2 * d - 1
                        e = p
                        while True:
                            r = e + step
                            v = plab[r]
                            if v >= 0 or v == rej:
                                break
                            if (
                                abs(np.int32(imgp[r, 0]) - s0) < ti
                                and abs(np.int32(imgp[r, 1]) - s1) < ti
                                and abs(np.int32(imgp[r, 2]) - s2) < ti
                            ):
                                plab[r] = n
                                e = r
                            else:
                                plab[r] = rej
                                break
                        if d == 0:
                            a = e
                        else:
                            b = e
                    # the rows above and below (the one the range came from too: this
                    # granule's pixels there are skipped as taken)
                    stack[top] = a - Wp - ext
                    stack[top + 1] = b - Wp + ext
                    stack[top + 2] = a + Wp - ext
                    stack[top + 3] = b + Wp + ext
                    top += 4
                    p = b + 2  # b + 1 failed or is taken
            n += 1
    _unpad(plab, H, W, labels)
    return n


@njit(cache=True)
def grow_color_overlap(img, H, W, thr, conn8, owner, stamp, qy_, qx_, seeds, indptr, pixels):
    """Overlapping spatio-color granules (Eq. 3.1, ``overlap=True``).

    Like :func:`grow_color_crisp`, but growth passes through pixels already in other granules,
    which then belong to several granules. ``owner`` (−1 filled) receives the first granule of
    each pixel; ``stamp`` (−1 filled) marks membership in the granule being grown. Membership is
    written as CSR into ``indptr`` (H·W + 1) and ``pixels``. Returns the number of granules, or
    −1 when ``pixels`` is too small (the caller enlarges it and calls again).
    """
    C = img.shape[1]
    nk = 8 if conn8 else 4
    cap = pixels.size
    n = 0
    nnz = 0
    indptr[0] = 0
    for s in range(H * W):
        if owner[s] >= 0:
            continue
        if nnz >= cap:
            return -1
        seeds[n] = s
        owner[s] = n
        stamp[s] = n
        pixels[nnz] = s
        nnz += 1
        head = 0
        tail = 1
        qy_[0] = s // W
        qx_[0] = s - (s // W) * W
        while head < tail:
            qy = qy_[head]
            qx = qx_[head]
            head += 1
            for k in range(nk):
                y = qy + _DY[k]
                x = qx + _DX[k]
                if y < 0 or y >= H or x < 0 or x >= W:
                    continue
                r = y * W + x
                if stamp[r] == n:
                    continue
                ok = True
                for c in range(C):
                    d = img[r, c] - img[s, c]
                    if d < 0:
                        d = -d
                    if d >= thr:
                        ok = False
                        break
                if ok:
                    if nnz >= cap:
                        return -1
                    stamp[r] = n
                    if owner[r] < 0:
                        owner[r] = n
                    qy_[tail] = y
                    qx_[tail] = x
                    tail += 1
                    pixels[nnz] = r
                    nnz += 1
        n += 1
        indptr[n] = nnz
    return n


@njit(cache=True)
def grow_volume(vol, P, H, W, thr, conn8, labels, qp_, qy_, qx_, seeds):  # pragma: no cover
    """3-D spatio-temporal granules over ``vol`` (flat P·H·W float32), Eq. 3.4.

    Voxels are connected in-plane (4/8) and to the same pixel in the neighbouring layers
    ``p ± 1``; a granule grows through voxels in no granule with ``|τ(x_j) − τ(x_i)| < thr``
    (``x_i`` the seed). ``labels`` (P·H·W int32) must be −1 filled.
    """
    HW = H * W
    nk = 8 if conn8 else 4
    n = 0
    for sp in range(P):
        for sy in range(H):
            for sx in range(W):
                s = sp * HW + sy * W + sx
                if labels[s] >= 0:
                    continue
                labels[s] = n
                seeds[n] = s
                ref = vol[s]
                head = 0
                tail = 1
                qp_[0] = sp
                qy_[0] = sy
                qx_[0] = sx
                while head < tail:
                    qp = qp_[head]
                    qy = qy_[head]
                    qx = qx_[head]
                    head += 1
                    for k in range(nk + 2):
                        if k < nk:
                            p = qp
                            y = qy + _DY[k]
                            x = qx + _DX[k]
                        else:
                            p = qp - 1 if k == nk else qp + 1
                            y = qy
                            x = qx
                        if p < 0 or p >= P or y < 0 or y >= H or x < 0 or x >= W:
                            continue
                        r = p * HW + y * W + x
                        if labels[r] >= 0:
                            continue
                        d = vol[r] - ref
                        if d < 0:
                            d = -d
                        if d < thr:
                            labels[r] = n
                            qp_[tail] = p
                            qy_[tail] = y
                            qx_[tail] = x
                            tail += 1
                n += 1
    return n


@njit(cache=True)
def stats_labels(labels, vals, n):  # pragma: no cover - compiled
    """Per-granule count, sum, min, max of ``vals`` (N × C float32) under flat ``labels``."""
    C = vals.shape[1]
    cnt = np.zeros(n, np.int64)
    s = np.zeros((n, C), np.float64)
    lo = np.full((n, C), np.inf, np.float32)
    hi = np.full((n, C), -np.inf, np.float32)
    for i in range(labels.size):
        g = labels[i]
        if g < 0:
            continue
        cnt[g] += 1
        for c in range(C):
            v = vals[i, c]
            s[g, c] += v
            if v < lo[g, c]:
                lo[g, c] = v
            if v > hi[g, c]:
                hi[g, c] = v
    return cnt, s, lo, hi


@njit(cache=True)
def mean_labels(labels, vals, n):  # pragma: no cover - compiled
    """Per-granule means of ``k`` images at once: ``vals`` is ``k × N × C`` (any real dtype)
    under flat ``labels``; returns ``k × n × C`` float64 (0 for an empty granule)."""
    k, N, C = vals.shape
    cnt = np.zeros(n, np.int64)
    s = np.zeros((k, n, C), np.float64)
    for i in range(N):
        g = labels[i]
        if g < 0:
            continue
        cnt[g] += 1
        for f in range(k):
            for c in range(C):
                s[f, g, c] += vals[f, i, c]
    out = np.zeros((k, n, C), np.float64)
    for g in range(n):
        if cnt[g]:
            for f in range(k):
                for c in range(C):
                    out[f, g, c] = s[f, g, c] / cnt[g]
    return out


@njit(cache=True, inline="always")
def _add_run(s, g, s0, s1, s2, s3, s4, s5):  # pragma: no cover - compiled
    """Add one pixel run's six sums to row ``g`` of ``s`` (:func:`mean_labels_tpe`)."""
    s[g, 0] += s0
    s[g, 1] += s1
    s[g, 2] += s2
    s[g, 3] += s3
    s[g, 4] += s4
    s[g, 5] += s5


@njit(cache=True)
def mean_labels_tpe(labels, n, x, y, a, b, c, ints=False):  # pragma: no cover - compiled
    """Per-granule means of two 3-channel images ``x``, ``y`` (``N × 3``, any real dtype) and
    of the three-point background ``μ = (a + 4b + c)/6`` (Eq. 2.6; ``a``, ``b``, ``c``
    ``N × 3`` float32) under flat ``labels`` (all ≥ 0) in one pass; ``3 × n × 3`` float64.
    Sums run in registers along a granule's pixel runs and go to memory only when the label
    changes (a granule's pixels are mostly consecutive in raster order). ``ints`` (the
    caller's: ``x`` and ``y`` are integers, e.g. 8-bit frames): their sums are kept in
    integers, exact and 16 % faster; the same means."""
    N = labels.size
    four = np.float32(4.0)
    cnt = np.zeros(n, np.int64)
    s = np.zeros((n, 9), np.float64)
    si = np.zeros((n, 6) if ints else (0, 6), np.int64)
    out = np.zeros((3, n, 3), np.float64)
    if N == 0:
        return out
    g0 = labels[0]
    r = 0
    s0 = s1 = s2 = s3 = s4 = s5 = 0  # x's and y's type (integers for 8-bit frames)
    s6 = s7 = s8 = 0.0
    for i in range(N + 1):
        g = labels[i] if i < N else -1
        if g != g0:
            cnt[g0] += r
            if ints:
                _add_run(si, g0, s0, s1, s2, s3, s4, s5)
            else:
                _add_run(s, g0, s0, s1, s2, s3, s4, s5)
            s[g0, 6] += s6
            s[g0, 7] += s7
            s[g0, 8] += s8
            s0 = s1 = s2 = s3 = s4 = s5 = 0
            s6 = s7 = s8 = 0.0
            r = 0
            g0 = g
            if i == N:
                break
        r += 1
        s0 += x[i, 0]
        s1 += x[i, 1]
        s2 += x[i, 2]
        s3 += y[i, 0]
        s4 += y[i, 1]
        s5 += y[i, 2]
        s6 += a[i, 0] + four * b[i, 0] + c[i, 0]
        s7 += a[i, 1] + four * b[i, 1] + c[i, 1]
        s8 += a[i, 2] + four * b[i, 2] + c[i, 2]
    if ints:
        for g in range(n):
            for k in range(6):
                s[g, k] = si[g, k]
    for g in range(n):
        if cnt[g]:
            for f in range(3):
                d = cnt[g] * (6.0 if f == 2 else 1.0)
                for k in range(3):
                    out[f, g, k] = s[g, 3 * f + k] / d
    return out


@njit(cache=True, inline="always")
def off_band(x, a, b, c, i, E, sigma_min):  # pragma: no cover - compiled
    """Pixel ``i`` of ``x`` (``N × C``) leaves its three-point band on some channel:
    ``|x − μ| > E·σ`` with ``μ = (a + 4b + c)/6``, ``σ = max((a − c)/6, sigma_min)``
    (Eq. 2.6–2.8; ``a``, ``b``, ``c`` ``N × C`` float32, ``E`` and ``sigma_min`` float32),
    branch-free over the channels. The one band test of the model and of :func:`band_share`."""
    sixth = np.float32(1.0 / 6.0)
    four = np.float32(4.0)
    worst = np.float32(-1.0)
    for k in range(x.shape[1]):
        mu = (a[i, k] + four * b[i, k] + c[i, k]) * sixth
        s = max((a[i, k] - c[i, k]) * sixth, sigma_min)
        worst = max(worst, abs(x[i, k] - mu) - E * s)
    return worst > 0


@njit(cache=True)
def band_flags(x, a, b, c, E, sigma_min, flag):  # pragma: no cover - compiled
    """``flag`` (``N·C`` bool) = each value of ``x`` (``N × C``) leaves its three-point band:
    the test of :func:`off_band` a channel value at a time, in one flat loop the compiler
    vectorizes (2× faster than a pixel at a time; a pixel is off when any of its ``C`` flags
    is)."""
    sixth = np.float32(1.0 / 6.0)
    four = np.float32(4.0)
    E = np.float32(E)
    sigma_min = np.float32(sigma_min)
    xf, af, bf, cf = x.ravel(), a.ravel(), b.ravel(), c.ravel()
    for j in range(xf.size):
        mu = (af[j] + four * bf[j] + cf[j]) * sixth
        s = max((af[j] - cf[j]) * sixth, sigma_min)
        flag[j] = abs(xf[j] - mu) - E * s > 0


@njit(cache=True)
def pixels_off(flag, C, out):  # pragma: no cover - compiled
    """``out[i]`` (``N`` bool) = some of pixel ``i``'s ``C`` flags (:func:`band_flags`) is set."""
    for i in range(out.size):
        o = False
        for k in range(C):
            o |= flag[i * C + k]
        out[i] = o


@njit(cache=True)
def granule_off_share(labels, n, flag, C):  # pragma: no cover - compiled
    """Each of the ``n`` granules' share of pixels off the background from the flags of
    :func:`band_flags` (``n`` float64): :func:`band_share` for every granule at once. The
    counts run in registers along a granule's pixel runs (as :func:`mean_labels_tpe`)."""
    off = np.zeros(n, np.int64)
    cnt = np.zeros(n, np.int64)
    share = np.zeros(n, np.float64)
    N = labels.size
    if N == 0:
        return share
    g0 = labels[0]
    r = 0
    o_run = 0
    for i in range(N + 1):
        g = labels[i] if i < N else -1
        if g != g0:
            cnt[g0] += r
            off[g0] += o_run
            r = 0
            o_run = 0
            g0 = g
            if i == N:
                break
        r += 1
        if C == 3:
            o_run += flag[3 * i] | flag[3 * i + 1] | flag[3 * i + 2]
        else:
            o = False
            for k in range(C):
                o |= flag[i * C + k]
            o_run += o
    for g in range(n):
        if cnt[g]:
            share[g] = off[g] / cnt[g]
    return share


@njit(cache=True)
def band_share(labels, want, x, a, b, c, E, sigma_min):  # pragma: no cover - compiled
    """For the granules flagged in ``want`` (``n`` bool) under flat ``labels``: the share of
    their pixels of ``x`` (``N × C``) off the three-point background (:func:`off_band`);
    ``n`` float64, 0 elsewhere. Only the wanted granules' pixels are tested."""
    n = want.size
    off = np.zeros(n, np.int64)
    cnt = np.zeros(n, np.int64)
    E = np.float32(E)
    sigma_min = np.float32(sigma_min)
    for i in range(labels.size):
        g = labels[i]
        if want[g]:
            cnt[g] += 1
            off[g] += off_band(x, a, b, c, i, E, sigma_min)
    share = np.zeros(n, np.float64)
    for g in range(n):
        if cnt[g]:
            share[g] = off[g] / cnt[g]
    return share


def colour_code_table(step: int) -> np.ndarray:
    """``3 × 256`` int64: ``table[c, v]`` is channel ``c``'s part of the colour-granule code of
    value ``v`` (Eq. 3.5 bins ``⌊v/step⌋``, ``nb = 255 // step + 1`` per channel), so a pixel's
    code is ``table[0, r] + table[1, g] + table[2, b]`` — three lookups instead of three integer
    divisions by a run-time step (most of the kernels' time)."""
    nb = 255 // step + 1
    b = np.arange(256, dtype=np.int64) // step
    return np.stack([b * nb * nb, b * nb, b])


@njit(cache=True)
def color_granule_counts(img, mask, codes, table):  # pragma: no cover - compiled
    """The colour granules (Eq. 3.5 bins, :func:`colour_code_table` ``codes``) of the pixels of
    ``img`` (``N × 3`` uint8) where ``mask`` (``N`` bool) is set: their codes (sorted) and
    pixel counts. ``table`` (``nb³`` int64 zeros) is scratch and is left zeroed."""
    m = 0
    for i in range(mask.size):
        if mask[i]:
            m += 1
    keys = np.empty(m, np.int64)
    u = 0
    for i in range(mask.size):
        if mask[i]:
            code = codes[0, img[i, 0]] + codes[1, img[i, 1]] + codes[2, img[i, 2]]
            if table[code] == 0:
                keys[u] = code
                u += 1
            table[code] += 1
    keys = np.sort(keys[:u])
    counts = np.empty(u, np.int64)
    for j in range(u):
        counts[j] = table[keys[j]]
        table[keys[j]] = 0
    return keys, counts


@njit(cache=True)
def color_granules_cover(img, r0, r1, c0, c1, codes, keys, counts, seen, stamp):  # pragma: no cover
    """Pixel weight of the colour granules ``keys`` (with ``counts``) that also occur in the
    window ``[r0, r1) × [c0, c1)`` of ``img`` (``H × W × 3`` uint8): the intersection of
    Eq. 4.13. ``codes`` as :func:`color_granule_counts`'s; ``seen`` (``nb³`` int64) is scratch
    marked with ``stamp``, which must differ from every earlier call's (no clearing pass)."""
    for y in range(r0, r1):
        for x in range(c0, c1):
            seen[codes[0, img[y, x, 0]] + codes[1, img[y, x, 1]] + codes[2, img[y, x, 2]]] = stamp
    w = 0
    for j in range(keys.size):
        if seen[keys[j]] == stamp:
            w += counts[j]
    return w


@njit(cache=True)
def lower_upper_inputs(labels, low_g, upp_g, low, upp):  # pragma: no cover - compiled
    """Per-pixel ``low = low_g[label]``, ``upp = upp_g[label]`` (uint8 0/1) from granule flags;
    returns whether any pixel is in ``low``."""
    anyl = False
    for i in range(labels.size):
        g = labels[i]
        lo = low_g[g]
        low[i] = lo
        upp[i] = upp_g[g]
        anyl = anyl or lo
    return anyl


@njit(cache=True)
def regions_meeting(lab, low, n, out):  # pragma: no cover - compiled
    """``out`` = pixels of the connected regions (``lab``, ``n`` labels, 0 = none) that hold a
    ``low`` pixel — the "granules of U that meet I" of Eq. 4.6."""
    keep = np.zeros(n, np.bool_)
    for i in range(lab.size):
        if low[i]:
            keep[lab[i]] = True
    keep[0] = False
    for i in range(lab.size):
        out[i] = keep[lab[i]]


@njit(cache=True)
def minmax_labels(labels, vals, n):  # pragma: no cover - compiled
    """Per-granule min and max of a 1-D ``vals`` under flat ``labels`` (the RE hot path)."""
    lo = np.full(n, np.inf, np.float32)
    hi = np.full(n, -np.inf, np.float32)
    for i in range(labels.size):
        g = labels[i]
        v = vals[i]
        if v < lo[g]:
            lo[g] = v
        if v > hi[g]:
            hi[g] = v
    return lo, hi


@njit(cache=True)
def stats_csr(indptr, pixels, vals):  # pragma: no cover - compiled
    """Per-granule count, sum, min, max of ``vals`` over a CSR membership."""
    n = indptr.size - 1
    C = vals.shape[1]
    cnt = np.zeros(n, np.int64)
    s = np.zeros((n, C), np.float64)
    lo = np.full((n, C), np.inf, np.float32)
    hi = np.full((n, C), -np.inf, np.float32)
    for g in range(n):
        cnt[g] = indptr[g + 1] - indptr[g]
        for j in range(indptr[g], indptr[g + 1]):
            i = pixels[j]
            for c in range(C):
                v = vals[i, c]
                s[g, c] += v
                if v < lo[g, c]:
                    lo[g, c] = v
                if v > hi[g, c]:
                    hi[g, c] = v
    return cnt, s, lo, hi


@njit(cache=True)
def bbox_labels(labels, H, W, n):  # pragma: no cover - compiled
    """``x0, y0, x1, y1`` (exclusive) of each granule of a flat H·W (or P·H·W) label map."""
    out = np.empty((n, 4), np.int32)
    out[:, 0] = W
    out[:, 1] = H
    out[:, 2] = 0
    out[:, 3] = 0
    HW = H * W
    for i in range(labels.size):
        g = labels[i]
        if g < 0:
            continue
        rem = i % HW
        y = rem // W
        x = rem - y * W
        if x < out[g, 0]:
            out[g, 0] = x
        if y < out[g, 1]:
            out[g, 1] = y
        if x + 1 > out[g, 2]:
            out[g, 2] = x + 1
        if y + 1 > out[g, 3]:
            out[g, 3] = y + 1
    return out


@njit(cache=True)
def bbox_csr(indptr, pixels, W):  # pragma: no cover - compiled
    n = indptr.size - 1
    out = np.empty((n, 4), np.int32)
    for g in range(n):
        x0 = 1 << 30
        y0 = 1 << 30
        x1 = 0
        y1 = 0
        for j in range(indptr[g], indptr[g + 1]):
            p = pixels[j]
            y = p // W
            x = p - y * W
            x0 = min(x0, x)
            y0 = min(y0, y)
            x1 = max(x1, x + 1)
            y1 = max(y1, y + 1)
        out[g, 0], out[g, 1], out[g, 2], out[g, 3] = x0, y0, x1, y1
    return out


@njit(cache=True)
def greedy_bins_1d(sorted_vals, thr):  # pragma: no cover - compiled
    """Seed-relative 1-D bins over sorted values: the smallest uncovered value seeds a bin
    holding every value within ``thr`` above it (Eq. 3.5 in one channel). Returns the bin of
    each sorted value and the seeds."""
    m = sorted_vals.size
    out = np.empty(m, np.int32)
    seeds = np.empty(m, sorted_vals.dtype)
    k = -1
    seed = 0.0
    for i in range(m):
        v = sorted_vals[i]
        if k < 0 or v - seed > thr:
            k += 1
            seed = v
            seeds[k] = v
        out[i] = k
    return out, seeds[: k + 1]


@njit(cache=True)
def inclusion_masks(labels, member, n, beta, lower, upper):  # pragma: no cover - compiled
    """Rough approximations of a pixel set by crisp granules, in one pass each way.

    ``κ(G) = |G ∩ X| / |G|``; ``lower`` = pixels of granules with ``κ ≥ beta``, ``upper`` = pixels
    of granules with ``κ > 0``. Returns ``κ`` per granule.
    """
    tot = np.zeros(n, np.int64)
    hit = np.zeros(n, np.int64)
    for i in range(labels.size):
        g = labels[i]
        tot[g] += 1
        if member[i]:
            hit[g] += 1
    kappa = np.empty(n, np.float64)
    for g in range(n):
        kappa[g] = hit[g] / tot[g] if tot[g] > 0 else 0.0
    for i in range(labels.size):
        k = kappa[labels[i]]
        lower[i] = k >= beta
        upper[i] = k > 0.0
    return kappa


@njit(cache=True)
def grow_motion_layers(tv, P, H, W, thr, low, labels, layer, qy_, qx_, stats):  # pragma: no cover
    """First layer of motion granules (Eq. 7.2) over ``tv`` (flat P·H·W float32).

    In each layer ``p`` separately, a granule grows from a seed through 8-connected pixels with
    ``tv > low`` and ``|tv(x_j) − tv(x_i)| ≤ thr`` (``x_i`` the seed). ``labels`` (P·H·W int32)
    must be −1 filled; ``layer[g]`` receives granule ``g``'s layer and ``stats[g]`` its pixel
    count, coordinate sums and bounding box ``(n, Σy, Σx, x0, y0, x1, y1)``. Returns the
    granule count, or −1 when ``stats`` has too few rows (call again with more). The queue
    ``qy_``, ``qx_`` needs H·W + 1 entries: a neighbour is written at the queue's end whether or
    not it joins, and the queue's end moves only when it does (a test without a branch: on
    TUD-Campus's crowd the branch mispredicted on most neighbours, 30 % of the growth's time).
    """
    HW = H * W
    n = 0
    cap = stats.shape[0]
    for sp in range(P):
        base = sp * HW
        for sy in range(H):
            for sx in range(W):
                s = base + sy * W + sx
                if labels[s] >= 0 or tv[s] <= low:
                    continue
                if n >= cap:
                    return -1
                labels[s] = n
                layer[n] = sp
                ref = tv[s]
                head = 0
                tail = 1
                qy_[0] = sy
                qx_[0] = sx
                cnt = 0
                sumy = 0
                sumx = 0
                x0 = sx
                y0 = sy
                x1 = sx
                y1 = sy
                while head < tail:
                    qy = qy_[head]
                    qx = qx_[head]
                    head += 1
                    cnt += 1
                    sumy += qy
                    sumx += qx
                    if qx < x0:
                        x0 = qx
                    if qx > x1:
                        x1 = qx
                    if qy < y0:
                        y0 = qy
                    if qy > y1:
                        y1 = qy
                    inside = 0 < qy < H - 1 and 0 < qx < W - 1
                    for k in range(8):
                        y = qy + _DY[k]
                        x = qx + _DX[k]
                        if not inside and (y < 0 or y >= H or x < 0 or x >= W):
                            continue
                        r = base + y * W + x
                        was = labels[r]
                        v = tv[r]
                        joins = (was < 0) & (v > low) & (abs(v - ref) <= thr)
                        labels[r] = n if joins else was
                        qy_[tail] = y
                        qx_[tail] = x
                        tail += np.int64(joins)
                stats[n, 0] = cnt
                stats[n, 1] = sumy
                stats[n, 2] = sumx
                stats[n, 3] = x0
                stats[n, 4] = y0
                stats[n, 5] = x1 + 1
                stats[n, 6] = y1 + 1
                n += 1
    return n


@njit(cache=True)
def _find(parent, a):  # pragma: no cover - compiled
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@njit(cache=True)
def merge_motion_layers(labels, P, HW, n, parent):  # pragma: no cover - compiled
    """Second layer (Eq. 7.3): first-layer granules that share a pixel position in any two
    layers are one motion granule (transitive closure by union–find). ``parent`` (n int32) is
    overwritten with each granule's motion-granule index, numbered 0..m−1; returns m."""
    for g in range(n):
        parent[g] = g
    # every set's root is its smallest granule (the larger root is linked under the smaller), so
    # the result does not depend on the order of the unions; a position's first granule is
    # looked up only when a second one shares the position (most positions have one or none)
    for i in range(HW):
        first = -1
        root = -1
        for p in range(P):
            g = labels[p * HW + i]
            if g < 0:
                continue
            if first < 0:
                first = g
                continue
            if root < 0:
                root = _find(parent, first)
            r = _find(parent, g)
            if r != root:
                if r < root:
                    parent[root] = r
                    root = r
                else:
                    parent[r] = root
    m = 0
    root_id = np.full(n, -1, np.int32)
    roots = np.empty(n, np.int32)
    for g in range(n):
        r = _find(parent, g)
        roots[g] = r
        if root_id[r] < 0:
            root_id[r] = m
            m += 1
    for g in range(n):
        parent[g] = root_id[roots[g]]
    return m


@njit(cache=True)
def motion_layer_stats(motion_of, layer, stats, m, P, H, W):  # pragma: no cover - compiled
    """Per motion granule and layer, from the first-layer granules' ``stats`` (rows of
    :func:`grow_motion_layers`) and their motion granule ``motion_of`` and ``layer``: the pixel
    count (``m × P`` int64), coordinate sums (``m × P`` float64, y and x) and bounding box
    (``m × P × 4`` int64, ``(W, H, 0, 0)`` where the layer has none of it)."""
    count = np.zeros((m, P), np.int64)
    sy = np.zeros((m, P))
    sx = np.zeros((m, P))
    bb = np.empty((m, P, 4), np.int64)
    for g in range(m):
        for p in range(P):
            bb[g, p, 0] = W
            bb[g, p, 1] = H
            bb[g, p, 2] = 0
            bb[g, p, 3] = 0
    for k in range(motion_of.size):
        g = motion_of[k]
        p = layer[k]
        count[g, p] += stats[k, 0]
        sy[g, p] += stats[k, 1]
        sx[g, p] += stats[k, 2]
        bb[g, p, 0] = min(bb[g, p, 0], stats[k, 3])
        bb[g, p, 1] = min(bb[g, p, 1], stats[k, 4])
        bb[g, p, 2] = max(bb[g, p, 2], stats[k, 5])
        bb[g, p, 3] = max(bb[g, p, 3], stats[k, 6])
    return count, sy, sx, bb


@njit(cache=True)
def masked_label_stats(lab, mask, n):  # pragma: no cover - compiled
    """Sets ``lab`` (``H × W`` labels ``0..n−1``) to 0 outside ``mask`` in place and returns,
    per label, the tight box and the number of its pixels inside ``mask``: ``n × 5`` int64
    ``(x, y, w, h, area)``, zeros for a label with no such pixel."""
    H, W = lab.shape
    x0 = np.full(n, W, np.int64)
    y0 = np.full(n, H, np.int64)
    x1 = np.full(n, -1, np.int64)
    y1 = np.full(n, -1, np.int64)
    cnt = np.zeros(n, np.int64)
    for y in range(H):
        for x in range(W):
            if not mask[y, x]:
                lab[y, x] = 0
                continue
            g = lab[y, x]
            if g == 0:
                continue
            cnt[g] += 1
            if x < x0[g]:
                x0[g] = x
            if x > x1[g]:
                x1[g] = x
            if y < y0[g]:
                y0[g] = y
            y1[g] = y
    out = np.zeros((n, 5), np.int64)
    for g in range(1, n):
        if cnt[g]:
            out[g, 0] = x0[g]
            out[g, 1] = y0[g]
            out[g, 2] = x1[g] - x0[g] + 1
            out[g, 3] = y1[g] - y0[g] + 1
            out[g, 4] = cnt[g]
    return out
