"""Step 4: velocity and acceleration granules of a track's box corners (Eq. 4.8–4.12)."""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "granule_shift",
    "free_corners",
    "free_path",
    "goes_somewhere",
    "reach",
    "trend_strength",
    "coast_velocity",
]

ALL_CORNERS = np.ones(4, bool)


@njit(cache=True)
def granule_shift(cs, ThV, ThA, acceleration, min_a):  # pragma: no cover - compiled
    """Eq. 4.8–4.12 for the corner history ``cs`` (``k × 4 × 2``, ``k ≥ 2``): per corner the
    velocity granule ``ℵ_V`` (shifts within ``ThV`` of the latest, L∞), the acceleration
    granule ``ℵ_A`` likewise with ``ThA``; returns the predicted shift ``mean(ℵ_V)`` (+
    ``mean(ℵ_A)`` when ``acceleration``, ``k ≥ 3`` and ``|ℵ_A| ≥ min_a``), ``4 × 2``, and the
    four ``|ℵ_V|`` in corner order."""
    k = cs.shape[0]
    shift = np.zeros((4, 2))
    counts = np.zeros(4, np.int64)
    for q in range(4):
        lx = cs[k - 1, q, 0] - cs[k - 2, q, 0]
        ly = cs[k - 1, q, 1] - cs[k - 2, q, 1]
        n = 0
        sx = 0.0
        sy = 0.0
        for i in range(1, k):
            vx = cs[i, q, 0] - cs[i - 1, q, 0]
            vy = cs[i, q, 1] - cs[i - 1, q, 1]
            if max(abs(vx - lx), abs(vy - ly)) <= ThV:
                n += 1
                sx += vx
                sy += vy
        shift[q, 0] = sx / n
        shift[q, 1] = sy / n
        counts[q] = n
        if acceleration and k >= 3:
            ax_l = lx - (cs[k - 2, q, 0] - cs[k - 3, q, 0])
            ay_l = ly - (cs[k - 2, q, 1] - cs[k - 3, q, 1])
            m = 0
            sx = 0.0
            sy = 0.0
            for i in range(2, k):
                ax = (cs[i, q, 0] - cs[i - 1, q, 0]) - (cs[i - 1, q, 0] - cs[i - 2, q, 0])
                ay = (cs[i, q, 1] - cs[i - 1, q, 1]) - (cs[i - 1, q, 1] - cs[i - 2, q, 1])
                if max(abs(ax - ax_l), abs(ay - ay_l)) <= ThA:
                    m += 1
                    sx += ax
                    sy += ay
            if m >= min_a:
                shift[q, 0] += sx / m
                shift[q, 1] += sy / m
    return shift, counts


def reach(counts: np.ndarray, corners: int) -> int:
    """The ``|ℵ_V|`` that ``corners`` of the given corners reach (fewer if fewer count)."""
    ranked = np.sort(counts)
    return int(ranked[ranked.size - min(corners, ranked.size)])


def free_corners(history, W: int, H: int) -> np.ndarray:  # noqa: ANN001 - corner arrays
    """Which of the four corners (TL, TR, BR, BL) carry the object's motion: those that did not
    lie on the frame's edge anywhere in the corner ``history`` (a corner held by the edge moves
    with the frame, not the object); all four when none is free."""
    left = top = right = bottom = False
    for c in history:  # TL, TR, BR, BL: (x0, y0) first, (x1, y1) third
        x0, y0, _, _, x1, y1, _, _ = c.ravel().tolist()
        left, top = left or x0 <= 0.5, top or y0 <= 0.5
        right, bottom = right or x1 >= W - 0.5, bottom or y1 >= H - 0.5
    free = ~np.array([left or top, right or top, right or bottom, left or bottom], dtype=bool)
    return free if free.any() else ALL_CORNERS


def goes_somewhere(pts: np.ndarray, straight: float) -> bool:
    """The path (``k × 2`` points) goes somewhere: its net move is at least ``straight`` × the
    sum of its steps (a jitter's steps cancel out however long it lasts; a path with no step
    at all passes, and is left to the pace test)."""
    pts = np.asarray(pts, np.float64)
    steps = float(np.hypot(*np.diff(pts, axis=0).T).sum())
    return float(np.hypot(*(pts[-1] - pts[0]))) >= straight * steps


def free_path(history, W: int, H: int) -> np.ndarray:  # noqa: ANN001 - corner arrays
    """The path (``k × 2``) of the mean of the corners that carry the object's motion over the
    corner ``history`` (:func:`free_corners`): the box's centre when no corner touched the
    frame's edge; for a car coming in at the top edge, whose top corners the edge holds, the
    path of its bottom corners — the object's motion, not half of it."""
    cs = np.asarray(history, np.float64)
    return cs[:, free_corners(cs, W, H)].mean(axis=1)


def trend_strength(pts: np.ndarray) -> float:
    """How surely the path (``k × 2`` points, one per frame) drifts: the least-squares line's
    slope (px/frame, both axes) over its standard error, ``|b| / (σ / √Σ(t − t̄)²)``, with
    ``σ`` the residuals' spread about the line (pooled over the two axes). A mover's grows
    with the path's length whatever its speed (its drift adds up, its jitter does not), a
    jitter about one place has none (``inf`` for a path without residuals that moves, ``0``
    for one that does not move)."""
    pts = np.asarray(pts, np.float64)
    k = len(pts)
    if k < 3:
        return 0.0
    t = np.arange(k, dtype=np.float64) - (k - 1) / 2
    stt = float(t @ t)
    c = pts - pts.mean(axis=0)
    b = (t @ c) / stt  # slopes, x and y
    res = c - np.outer(t, b)
    var = float((res * res).sum()) / (2 * (k - 2))
    slope = float(np.hypot(*b))
    if var <= 1e-12:
        return float("inf") if slope > 1e-9 else 0.0
    return slope / np.sqrt(var / stt)


def _line(t: np.ndarray, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares slopes of ``xy`` (``k × 2``) against ``t`` and their standard errors,
    per axis."""
    t = t - t.mean()
    stt = float(t @ t)
    c = xy - xy.mean(axis=0)
    b = (t @ c) / stt
    res = c - np.outer(t, b)
    var = (res * res).sum(axis=0) / max(len(t) - 2, 1)
    return b, np.sqrt(var / stt)


def coast_velocity(
    seen: np.ndarray, recent: int, z: float = 2.0, jitter: float = 0.5
) -> np.ndarray | None:
    """The velocity (px per frame given, x and y) to coast a hidden object along: the
    least-squares slope of its last observed centres ``seen`` (``k × 3``: the update's
    number, x, y), when it agrees on both axes, within ``z`` standard errors, with the slope
    over the last ``recent`` of them; ``None`` when it does not (the object changed its
    motion within the window: the long line would carry it on the way it went before) or
    when fewer than ``recent + 2`` centres were seen. The recent slope's standard error is
    taken with a residual spread of at least ``jitter`` px, so a noise-free path is tested
    as one that jitters by that much.

    >>> t = np.arange(12.0)
    >>> coast_velocity(np.c_[t, 2 * t + (-1) ** t, 0 * t], recent=5).round(2).tolist()
    [1.96, 0.0]
    >>> coast_velocity(np.c_[t, np.abs(t - 8), 0 * t], recent=4) is None  # it turned back
    True
    """
    seen = np.asarray(seen, np.float64)
    if len(seen) < recent + 2 or recent < 3:
        return None
    b, _ = _line(seen[:, 0], seen[:, 1:])
    r = seen[-recent:]
    br, se = _line(r[:, 0], r[:, 1:])
    u = r[:, 0] - r[:, 0].mean()
    se = np.maximum(se, jitter / np.sqrt(float(u @ u)))
    return b if bool(np.all(np.abs(b - br) <= z * se)) else None
